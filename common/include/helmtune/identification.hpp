// Identification of the yaw model from a self-oscillation (Section 1.2) with the describing
// function of the relay with hysteresis, N(X) = P(X) + j Q(X):
//   P = 4C/(pi X_m) sqrt(1 - (x_a/X_m)^2),  Q = -4C x_a/(pi X_m^2)
// evaluated with the measured (modified) hysteresis x_a*.
#pragma once

#include "helmtune/result.hpp"
#include "helmtune/yaw_model.hpp"

namespace helmtune {

// What a converged experiment measured (SI: rad, s, torque [V rad]).
struct OscillationMeasurement {
  double relay_torque = 0.0;    // C = n^2 delta_relay
  double hysteresis_rad = 0.0;  // x_a*, measured at the switching instants
  double amplitude_rad = 0.0;   // X_m, half the swing between high and low peaks
  double offset_rad = 0.0;      // X_0, mean of the high and low peaks
  double time_high_s = 0.0;     // T_H, mean duration with the relay at +C
  double time_low_s = 0.0;      // T_L, mean duration with the relay at -C
  double mean_rate_sq = 0.0;    // <r|r|> over whole periods [rad^2/s^2]
};

struct IdentifiedParameters {
  double inertia = 0.0;          // I_r, eq. (2)
  double quadratic_drag = 0.0;   // k_rr, eq. (3)
  double linear_drag = 0.0;      // k_r, eq. (14): the linear model's drag, for comparison
  double bias_torque = 0.0;      // tau*, eq. (4) with the drag balance, as a disturbance in (1)
  double bias_torque_eq4 = 0.0;  // tau* of eq. (4) alone
  double omega_rps = 0.0;        // 2 pi / T
  double period_s = 0.0;         // T = T_H + T_L
  double describing_p = 0.0;     // P_N(X_m)
  double describing_q = 0.0;     // Q_N(X_m)

  YawModel model() const { return {inertia, quadratic_drag, 0.0, bias_torque}; }
};

// Eqs. (2), (3), (4), (14). When the oscillation has an offset X_0 the square-root term of
// P is averaged over x_a* + X_0 and x_a* - X_0 (the relay thresholds stay at +-x_a* about the
// reference while the oscillation is centred on X_0).
// Eq. (4) balances the relay torque against the bias over a period; the quadratic drag does
// not average out when the oscillation is asymmetric, so tau* adds k_rr <r|r|> to it (the
// torque balance of eq. (1) over whole periods). Errors name the inconsistent values.
Result<IdentifiedParameters> identify(const OscillationMeasurement& m);

// The oscillation a model should show under a relay: the harmonic balance behind eqs. (2),
// (3), (14) solved for X_m and omega instead of the model,
//   N(X_m) e^{-j omega delay} = I_r omega^2 - j omega (k_r + 8 k_rr X_m omega / (3 pi)).
// `delay_s` lumps what makes the loop lag beyond the relay: compass latency, half a compass
// sample (the switch lands on the first sample past x_a) and the servo's slew. With no delay
// it is the exact inverse of identify() on a symmetric oscillation.
struct PredictedOscillation {
  double amplitude_rad = 0.0;  // X_m
  double omega_rps = 0.0;
  double period_s = 0.0;       // T = 2 pi / omega
  double half_period_s = 0.0;  // T / 2, without bias
};

// Errors when an argument is not finite and > 0 (delay: >= 0) or no steady oscillation
// exists (no drag at all, or a delay beyond a quarter period at every amplitude).
Result<PredictedOscillation> predict_oscillation(const YawModel& model, double relay_torque,
                                                 double hysteresis_rad, double delay_s = 0.0);

}  // namespace helmtune
