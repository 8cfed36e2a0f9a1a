// I-PD heading controller design (Section 2). The closed loop of eq. (7) is matched to a
// desired model G_m(s) = 1 / (a3 s^3 + a2 s^2 + a1 s + 1) by eqs. (8)-(10), the drag is
// compensated at run time (K_D* = K_D - k_rr |r|) and the derivative channel limited by eq. (12).
#pragma once

#include "helmtune/analysis.hpp"
#include "helmtune/identification.hpp"
#include "helmtune/result.hpp"

namespace helmtune {

struct DesiredModel {
  double a1 = 0.0, a2 = 0.0, a3 = 0.0;

  // Third-order Bessel polynomial scaled so that the geometric mean of its poles is
  // omega (docs/paper-notes.md): a3 = 1/w^3, a2 = 2.4329/w^2, a1 = 2.4662/w.
  static DesiredModel bessel3(double omega_rps);
};

// Gains of the I-PD of eqs. (5) and (13), torque units [V rad].
struct HeadingGains {
  double k_i = 0.0;                 // [V rad / (rad s)]
  double k_p = 0.0;                 // [V rad / rad]
  double k_d = 0.0;                 // [V rad / (rad/s)], before drag compensation
  double drag_compensation = 0.0;   // k_rr used in K_D* = K_D - k_rr |r|
  double yaw_rate_limit_rps = 0.0;  // derivative-channel limit, eq. (12)
  double bias_torque = 0.0;         // tau*, compensated in the output

  // Throws std::invalid_argument naming the field.
  void validate() const;
};

// Eq. (12): the largest |r| for which the loop stays stable when the true inertia and drag
// are `true_inertia` and `true_drag` but the design used the identified ones. Infinite when
// the identified drag is not above the true drag.
double derivative_limit_exact(const DesiredModel& m, double identified_inertia,
                              double identified_drag, double true_inertia, double true_drag);

// The bounded form under stated margins: identified inertia at most `inertia_margin` low
// and identified drag at most `drag_margin` high. With 10 % and 20 % this is the paper's
//   |r| < 2/3 (I_r / k_rr) (9 a1 a2 - 10 a3) / (a1 a3).
double derivative_limit(const DesiredModel& m, double identified_inertia, double identified_drag,
                        double inertia_margin = 0.10, double drag_margin = 0.20);

struct DesignOptions {
  double omega_rps = 0.45;       // Bessel characteristic frequency (Section 4)
  double inertia_margin = 0.10;  // for eq. (12)
  double drag_margin = 0.20;
};

// Eqs. (8)-(10) and (12). Errors name the invalid parameter.
Result<HeadingGains> design_gains(const IdentifiedParameters& id, const DesignOptions& options);
// The same from a known (prior) model, e.g. the configured vessel before any experiment.
Result<HeadingGains> design_gains(const YawModel& model, const DesignOptions& options);

// Unit step response of G_m over [0, duration_s] at step dt_s, and its figures.
struct ModelStepResponse {
  std::vector<double> t_s, y;
  StepMetrics metrics;
};
ModelStepResponse model_step_response(const DesiredModel& m, double duration_s = 60.0,
                                      double dt_s = 0.01);

}  // namespace helmtune
