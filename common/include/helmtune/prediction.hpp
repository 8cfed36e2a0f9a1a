// Closed-loop predictions on the loop as it runs on the boat, and a design that meets G_m
// there. G_m (eqs. 7-10) assumes the rudder torque acts at once and the heading and yaw rate
// are known continuously; on the boat the servo slews (40 deg/s), the compass samples at 2 Hz
// (and may lag) and the controller runs at the control period with the KF or EB estimate.
// predict_step() simulates exactly that, with the same Autopilot code the boat runs and the
// identified model as the plant (noise-free); design_for_loop() picks the Bessel frequency
// at which eqs. (8)-(10), (12) are evaluated so that the *predicted* loop has G_m's first
// maximum, and designs for a plant lag when that alone overshoots.
#pragma once

#include <string>

#include "helmtune/analysis.hpp"
#include "helmtune/autopilot.hpp"
#include "helmtune/design.hpp"
#include "helmtune/experiment_record.hpp"
#include "helmtune/result.hpp"
#include "helmtune/yaw_model.hpp"

namespace helmtune {

// What a prediction assumes besides the yaw model: the loop as it runs on the boat.
struct LoopSetup {
  double propeller_n2 = 36.0;  // n^2 [V]
  ActuatorModel actuator;      // servo saturation and rate, compass delay
  double compass_rate_hz = 2.0;
  double compass_noise_std_rad = 0.0087;  // KF tuning; the prediction itself is noise-free
  double torque_noise_std = 3.0;          // KF process-noise tuning [V rad]
  double control_period_s = 0.125;
  double step_rad = 0.5236;  // the step predicted (30 deg)
  double duration_s = 90.0;  // record after the step; at least 6 G_m first maxima

  void validate() const;  // throws std::invalid_argument naming the field
};

// Built from the agent's configuration pieces (n^2, servo, compass delay, KF tuning).
LoopSetup loop_setup(const AutopilotConfig& autopilot, double compass_rate_hz,
                     double control_period_s);

struct StepPrediction {
  EstimatorKind estimator = EstimatorKind::kKalman;
  bool stable = false;               // settles to the reference within the record
  StepMetrics metrics;               // of the true heading (overshoot, first max, settling)
  double first_max_ratio = 0.0;      // first-max time / G_m(design.omega_rps)'s
  double rise_ratio = 0.0;           // 10-90 % rise time / G_m's
  double gm_first_maximum_s = 0.0;   // G_m's first-max time
  double max_rudder_rate_rps = 0.0;  // largest commanded rudder rate (servo: setup's rate)
  std::string warning;               // empty, or why the loop is unstable or far off G_m
};

// The step of the closed loop: the model as the plant (no noise, no waves), the setup's
// servo and compass (rate, delay), the given gains and estimator in the same Autopilot code
// the boat runs (KF with the model, derivative limit, drag and bias compensation, compass
// sampling). The loop holds the reference first (rudder trimmed against the model's bias,
// for max(10 s, 2 G_m first maxima)), then the reference steps by step_rad. design.omega_rps
// names the G_m the result is compared with: the operator's target. Throws
// std::invalid_argument naming the field for an invalid model, gains, design frequency or
// setup. Noise-free: on the boat compass noise and waves add to the overshoot of a single
// step (+3 % on the shipped plant, docs/identification.md); the rise time stays.
//
// stable is false, with a warning naming it, when the loop diverges, limit-cycles, does not
// settle within 2 % of the step in the record, or the rudder cannot hold the bias. A stable
// loop is warned about when first_max_ratio is outside [0.8, 1.25], the overshoot is above
// 10 % or it never reaches the reference.
StepPrediction predict_step(const YawModel& model, const HeadingGains& gains,
                            const DesignOptions& design, EstimatorKind estimator,
                            const LoopSetup& setup);
// The same loop on a plant other than the model the KF and the compensations are built
// from: the step the boat makes if the truth is `plant` while the agent believes `model`.
StepPrediction predict_step_on(const YawModel& plant, const YawModel& model,
                               const HeadingGains& gains, const DesignOptions& design,
                               EstimatorKind estimator, const LoopSetup& setup);

// The 95 % intervals of the identified I_r and k_rr.
struct ModelBounds {
  double inertia_lo = 0.0, inertia_hi = 0.0;
  double quadratic_drag_lo = 0.0, quadratic_drag_hi = 0.0;
};

// Where the predicted step's figures lie when the plant is anywhere in the model's
// intervals: the range over the nominal prediction and the four corners of `bounds`
// (predict_step_on, the controller on the nominal model). Ratios are to G_m's.
struct StepBand {
  bool available = false;       // every plant gave a stable prediction
  bool from_intervals = false;  // false: the nominal prediction alone (no intervals)
  double overshoot_lo = 0.0, overshoot_hi = 0.0;
  double first_max_ratio_lo = 0.0, first_max_ratio_hi = 0.0;
  double rise_ratio_lo = 0.0, rise_ratio_hi = 0.0;
  std::string warning;  // which corner was unstable, when !available
};
StepBand band_of(const StepPrediction& nominal);  // the nominal prediction alone
StepBand predict_step_band(const YawModel& model, const ModelBounds& bounds,
                           const HeadingGains& gains, const DesignOptions& design,
                           EstimatorKind estimator, const LoopSetup& setup,
                           const StepPrediction& nominal);

// Eqs. (8)-(10), (12) for the plant with a first-order lag T, I_r s^2 (1 + T s) after the
// drag compensation: the I-PD places the closed loop at G_m(omega) / (1 + c s) with
//   c = T a3 / (a3 - T a2),  K_I = I_r / (a3 + c a2),  K_P = K_I (a1 + c),  K_D = K_I (a2 + c a1)
// (the coefficients of s^4 .. s^0 of (1 + c s)(a3 s^3 + a2 s^2 + a1 s + 1) against
// I_r T s^4 + I_r s^3 + (K_D + k_r) s^2 + K_P s + K_I): the model's linear drag k_r, which
// K_D* does not compensate, is taken off K_D. T = 0 with k_r = 0 is design_gains(). Eq. (12)
// is evaluated with the polynomial of the lag-free loop (a3 + c a2, a2 + c a1, a1 + c).
// Errors name the parameter; T must be in [0, a3 / (2 a2)) = [0, 1 / (4.87 omega)).
Result<HeadingGains> design_gains_for_lag(const YawModel& model, const DesignOptions& options,
                                          double lag_s);

struct LoopDesign {
  HeadingGains gains;             // the gains to propose
  double design_omega_rps = 0.0;  // the Bessel frequency eqs. (8)-(10) were evaluated at
  double target_omega_rps = 0.0;  // the G_m the operator asked for (DesignOptions::omega_rps)
  double design_lag_s = 0.0;      // T of design_gains_for_lag(); 0: the paper's design
  StepMetrics desired;            // G_m(target)'s step figures
  StepPrediction eb, kf;          // predicted with these gains
  int predictions = 0;            // predict_step() calls the search made
};

// Gains whose predicted loop with the `target` estimator matches G_m(options.omega_rps):
// first maximum within 5 % of G_m's and overshoot <= 2 %, and the rise time within 20 % (a
// loop that rises fast and creeps to a late first maximum does not match G_m, though its
// first maximum may be at G_m's: the time of a flat maximum is ill-conditioned, the rise time
// is not). The design frequency w_d is
// searched (a scan of 0.5 .. 2.5 times the target, then bisection of each bracket of the
// first-max ratio) for the paper's design first (design_gains_for_lag() with T = 0, i.e.
// eqs. (8)-(10) with the model's k_r taken off K_D); only if no w_d meets both figures with
// the first maximum within 2 % is the lag T raised step by step (0.125 s to 1 s): the
// servo, the compass sampling and delay and the estimator act as a lag that eq. (7) does
// not have, and designing for it restores G_m's damping. Of the candidates that meet both,
// the one with the first maximum closest to G_m's. Errors name why: invalid input, or no
// gains meet it (then the closest candidate, whether a 25 times faster servo would meet it,
// and the G_m that gains with <= 2 % overshoot do meet).
Result<LoopDesign> design_for_loop(const YawModel& model, const DesignOptions& options,
                                   const LoopSetup& setup,
                                   EstimatorKind target = EstimatorKind::kKalman);

}  // namespace helmtune
