// Discrete incremental I-PD heading controller, eq. (13):
//   tau_N(k) = tau_N(k-1) + K_I T_s e(k) - K_P dpsi(k) - [K_D*(k) r(k) - K_D*(k-1) r(k-1)],
//   K_D*(k) = K_D - k_rr |r(k)|,
// (the paper writes the last term K_D*(k) dr(k); see update()),
// with the yaw rate in the derivative channel limited by eq. (12), the bias tau* compensated
// in the output, the rudder saturated without wind-up, and bumpless takeover and gain changes.
#pragma once

#include <cstdint>

#include "helmtune/design.hpp"

namespace helmtune {

struct HeadingControllerStatus {
  double torque_n = 0.0;    // tau_N [V rad]
  double error_rad = 0.0;   // e(k), wrapped
  double kd_star = 0.0;     // K_D*(k)
  double rudder_rad = 0.0;  // last output
  bool saturated = false;
  std::uint64_t held_steps = 0;      // steps that held the output (NaN input, dt <= 0)
  std::uint64_t rejected_steps = 0;  // steps with dt < 0
};

class HeadingController {
 public:
  // Throws std::invalid_argument for n^2 <= 0 or a rudder limit outside (0, pi/2).
  HeadingController(double propeller_n2, double rudder_max_rad);

  // Bumpless: the output is continuous across a gain change (tau_N absorbs the change of
  // the bias compensation). Throws std::invalid_argument for invalid gains.
  void set_gains(const HeadingGains& gains);
  const HeadingGains& gains() const { return gains_; }

  // The torque per rudder angle changes with the propeller (torque = n^2 delta): the torque
  // state carries over, the rudder for it follows. Returns false (and changes nothing) for a
  // value that is not finite and > 0.
  bool set_propeller_n2(double propeller_n2);

  // Bumpless takeover from another source (relay, manual): the next output continues from
  // `rudder_rad` with the current heading and yaw rate as the previous sample.
  void reset(double rudder_rad, double heading_rad, double yaw_rate_rps);

  // One step; returns the rudder command [rad]. Never throws: a non-finite input or dt == 0
  // holds the output, dt < 0 holds it and is counted as rejected.
  double update(double reference_rad, double heading_rad, double yaw_rate_rps, double dt_s);

  const HeadingControllerStatus& status() const { return status_; }

 private:
  double limit_rate(double yaw_rate_rps) const;
  double saturate_torque(double torque_n);

  double n2_;
  double rudder_max_rad_;
  HeadingGains gains_;
  bool primed_ = false;
  double prev_heading_rad_ = 0.0;
  double prev_rate_rps_ = 0.0;
  HeadingControllerStatus status_;
};

}  // namespace helmtune
