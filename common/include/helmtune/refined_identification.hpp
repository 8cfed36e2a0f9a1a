// Identification from the recorded experiment (ExperimentRecord), beyond the paper's
// describing function of the ideal relay (identification.hpp, eqs. 2-4, 14):
//
// 1. Describing function corrected for what was really applied: the first harmonic U of the
//    torque n^2 delta actually applied (the rudder through the servo), the first harmonic
//    Psi of the heading with the compass delay removed (Psi e^{j omega d}), and eq. (1)
//    balanced at the first harmonic, with r|r| replaced by its describing function
//    (8/(3 pi)) omega X r as in eq. (3):
//      U / Psi = -I_r omega^2 + j omega (8/(3 pi)) k_rr omega X
//    so I_r = -Re(U/Psi) / omega^2 (cf. eq. 2), k_rr = 3 pi Im(U/Psi) / (8 X omega^2)
//    (cf. eq. 3), k_r = Im(U/Psi) / omega for the linear model (cf. eq. 14); tau* from the
//    mean torque balance of eq. (1) over whole periods (cf. eq. 4).
//
// 2. Output-error fit of eq. (1) with bias and optional linear drag,
//      I_r r' = -k_rr r|r| - k_r r + n^2 delta + tau*,
//    to the compass samples: the heading is simulated (RK4) from the recorded applied rudder
//    (servo model between control steps), read at stamp - compass delay, and the wrapped
//    residual minimised by Levenberg-Marquardt from a starting model (the DF estimate) with
//    the initial heading and yaw rate as extra parameters. No describing-function
//    approximation is left, so the estimate carries no method bias.
//    Intervals are 95 % from the Newey-West (Bartlett kernel) sandwich covariance, which
//    stays honest when the residuals are coloured (waves drive the heading between samples).
//    k_r is kept only when the data supports it: its 95 % interval excludes 0, the residual
//    sum of squares falls by at least FitOptions::linear_drag_min_ssr_drop (10 %), and that
//    fall passes an F(1, N_eff - 6) test at 5 % on the effective samples. One relay
//    experiment sweeps one yaw-rate amplitude, so the split between k_r and k_rr is weakly
//    determined: what it fixes well is the drag at that amplitude (see docs/identification.md).
#pragma once

#include <string>

#include "helmtune/experiment_record.hpp"
#include "helmtune/identification.hpp"
#include "helmtune/result.hpp"
#include "helmtune/yaw_model.hpp"

namespace helmtune {

struct HarmonicIdentification {
  IdentifiedParameters parameters;     // inertia, quadratic_drag, linear_drag, bias_torque
  double periods = 0.0;                // whole periods in the window
  double window_start_s = 0.0;         // from a relay switch ...
  double window_end_s = 0.0;           // ... to the switch whole periods later
  double heading_amplitude_rad = 0.0;  // |Psi|, delay removed
  double torque_amplitude = 0.0;       // |U| [V rad]
  double torque_phase_rad = 0.0;       // arg(U / Psi): pi for the ideal relay without hysteresis
  double delay_phase_rad = 0.0;        // omega * compass delay, removed from Psi
};

// Errors name what is missing (too few switches, samples, a degenerate heading harmonic).
Result<HarmonicIdentification> identify_harmonic(const ExperimentRecord& record);

struct FitOptions {
  bool try_linear_drag = true;             // fit k_r too and keep it by the stated test
  double linear_drag_min_ssr_drop = 0.10;  // the relative fall in SSR k_r must give
  double max_step_s = 0.025;               // RK4 step
  int max_iterations = 60;
  double poor_nrmse = 0.15;              // a fit worse than this is reported as poor
  double poor_relative_interval = 0.25;  // or an I_r or k_rr half-interval wider than this
  int hac_lags = 0;                      // Newey-West bandwidth; 0: one oscillation period
  double start_s = -1e300;               // fit only the record in [start_s, end_s]
  double end_s = 1e300;
};

struct Estimate {
  double value = 0.0;
  double std_error = 0.0;  // HAC
  double lower95 = 0.0;
  double upper95 = 0.0;
  bool covers(double truth) const { return lower95 <= truth && truth <= upper95; }
};

struct FitQuality {
  int samples = 0;
  double rms_residual_rad = 0.0;
  double nrmse = 0.0;  // rms residual / standard deviation of the heading
  double lag1_autocorrelation = 0.0;
  double ljung_box_q = 0.0;  // over ljung_box_lags lags
  int ljung_box_lags = 0;
  double ljung_box_critical = 0.0;  // chi^2 95 % point for those lags
  bool residuals_white = false;     // q below the critical value
  double effective_samples = 0.0;   // N / (1 + 2 sum of Bartlett-weighted autocorrelations)
  int hac_lags = 0;                 // Newey-West bandwidth
  double critical_value = 1.96;     // of the 95 % intervals: fixed-b, for that bandwidth
};

struct RefinedFit {
  Estimate inertia, quadratic_drag, linear_drag, bias_torque;
  Estimate initial_heading_rad, initial_yaw_rate_rps;
  bool linear_drag_included = false;  // if not, linear_drag.value is 0 and its interval and
                                      // standard error are those of the fit that tried k_r
  double linear_drag_ssr_drop = 0.0;  // relative, of the fit with k_r against without
  FitQuality quality;
  int iterations = 0;
  bool converged = false;
  bool poor = false;    // converged badly or too loosely: do not use unchecked
  std::string warning;  // why it is poor or the residuals are coloured

  YawModel model() const {
    return {inertia.value, quadratic_drag.value, linear_drag_included ? linear_drag.value : 0.0,
            bias_torque.value};
  }
};

// Starts from `start` (its linear drag is ignored: k_r starts at 0). Errors when the record
// is too short or the start is not a valid model; a fit that runs but fits badly is
// returned with `poor` set.
Result<RefinedFit> fit_yaw_model(const ExperimentRecord& record, const YawModel& start,
                                 const FitOptions& options = {});

// The paper's estimate, the corrected DF and the refined fit of one experiment.
struct IdentificationReport {
  Result<IdentifiedParameters> paper = Error{"not run"};
  Result<HarmonicIdentification> corrected = Error{"not run"};
  Result<RefinedFit> refined = Error{"not run"};
};

// The refined fit starts from the corrected DF, or the paper's when that failed.
IdentificationReport identify_experiment(const OscillationMeasurement& measurement,
                                         const ExperimentRecord& record,
                                         const FitOptions& options = {});

}  // namespace helmtune
