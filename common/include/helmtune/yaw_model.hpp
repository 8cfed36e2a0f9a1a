// Yaw model of the vessel, eq. (1) of the paper with the bias term of Section 1.2:
//   I_r r' = -k_rr r|r| - k_r r + n^2 delta + tau
// SI units: r [rad/s], delta [rad], n^2 [V] (propeller command squared, as on Charlie),
// torque [V rad], so I_r [V rad s^2] and k_rr [V rad s^2]; k_r [V rad s].
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

namespace helmtune {

struct YawModel {
  double inertia = 0.0;         // I_r [V rad s^2]
  double quadratic_drag = 0.0;  // k_rr [V rad s^2]
  double linear_drag = 0.0;     // k_r [V rad s], optional (0 for the paper's model)
  double bias_torque = 0.0;     // tau* [V rad], constant disturbance (current, asymmetry)

  // Yaw acceleration [rad/s^2] for yaw rate r and total applied torque (n^2 delta + extra).
  double yaw_acceleration(double yaw_rate_rps, double torque) const {
    const double drag =
        quadratic_drag * yaw_rate_rps * std::abs(yaw_rate_rps) + linear_drag * yaw_rate_rps;
    return (torque + bias_torque - drag) / inertia;
  }

  // Throws std::invalid_argument naming the offending field.
  void validate() const;
};

}  // namespace helmtune
