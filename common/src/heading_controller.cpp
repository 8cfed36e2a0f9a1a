#include "helmtune/heading_controller.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "helmtune/angles.hpp"

namespace helmtune {

HeadingController::HeadingController(double propeller_n2, double rudder_max_rad)
    : n2_(propeller_n2), rudder_max_rad_(rudder_max_rad) {
  if (!(std::isfinite(n2_) && n2_ > 0.0)) {
    std::ostringstream msg;
    msg << "heading controller: propeller n^2 must be > 0, got " << n2_;
    throw std::invalid_argument(msg.str());
  }
  if (!(std::isfinite(rudder_max_rad_) && rudder_max_rad_ > 0.0 && rudder_max_rad_ < kPi / 2)) {
    std::ostringstream msg;
    msg << "heading controller: rudder limit must be in (0, 90) deg, got "
        << rad_to_deg(rudder_max_rad_) << " deg";
    throw std::invalid_argument(msg.str());
  }
}

void HeadingController::set_gains(const HeadingGains& gains) {
  gains.validate();
  // Output = (tau_N - tau*) / n^2 stays the same across the change.
  status_.torque_n += gains.bias_torque - gains_.bias_torque;
  gains_ = gains;
}

bool HeadingController::set_propeller_n2(double propeller_n2) {
  if (!(std::isfinite(propeller_n2) && propeller_n2 > 0.0)) return false;
  n2_ = propeller_n2;
  status_.torque_n = saturate_torque(status_.torque_n);
  status_.rudder_rad = (status_.torque_n - gains_.bias_torque) / n2_;
  return true;
}

void HeadingController::reset(double rudder_rad, double heading_rad, double yaw_rate_rps) {
  const double rudder = std::isfinite(rudder_rad) ? rudder_rad : 0.0;
  status_.torque_n = saturate_torque(n2_ * rudder + gains_.bias_torque);
  status_.rudder_rad = (status_.torque_n - gains_.bias_torque) / n2_;
  primed_ = std::isfinite(heading_rad) && std::isfinite(yaw_rate_rps);
  prev_heading_rad_ = heading_rad;
  prev_rate_rps_ = primed_ ? limit_rate(yaw_rate_rps) : 0.0;
}

double HeadingController::limit_rate(double yaw_rate_rps) const {
  return std::clamp(yaw_rate_rps, -gains_.yaw_rate_limit_rps, gains_.yaw_rate_limit_rps);
}

double HeadingController::saturate_torque(double torque_n) {
  // Anti-wind-up: tau_N is kept where the saturated rudder can deliver it.
  const double lo = -n2_ * rudder_max_rad_ + gains_.bias_torque;
  const double hi = n2_ * rudder_max_rad_ + gains_.bias_torque;
  status_.saturated = torque_n <= lo || torque_n >= hi;
  return std::clamp(torque_n, lo, hi);
}

double HeadingController::update(double reference_rad, double heading_rad, double yaw_rate_rps,
                                 double dt_s) {
  if (dt_s < 0.0) ++status_.rejected_steps;
  if (!(dt_s > 0.0) || !std::isfinite(reference_rad) || !std::isfinite(heading_rad) ||
      !std::isfinite(yaw_rate_rps)) {
    ++status_.held_steps;
    return status_.rudder_rad;
  }
  const double r = limit_rate(yaw_rate_rps);
  if (!primed_) {
    prev_heading_rad_ = heading_rad;
    prev_rate_rps_ = r;
    primed_ = true;
  }
  const double e = heading_error(reference_rad, heading_rad);
  const double dpsi = heading_error(heading_rad, prev_heading_rad_);
  const double kd_star = gains_.k_d - gains_.drag_compensation * std::abs(r);
  const double kd_star_prev = gains_.k_d - gains_.drag_compensation * std::abs(prev_rate_rps_);
  // Eq. (13), with the derivative term taken as the increment of K_D* r: the sum then
  // telescopes to -K_D r + k_rr r|r| and cancels the drag exactly as eq. (7) assumes
  // (K_D* dr alone restores only half of the increment of k_rr r|r|).
  const double torque = status_.torque_n + gains_.k_i * dt_s * e - gains_.k_p * dpsi -
                        (kd_star * r - kd_star_prev * prev_rate_rps_);
  status_.torque_n = saturate_torque(torque);
  status_.error_rad = e;
  status_.kd_star = kd_star;
  status_.rudder_rad = (status_.torque_n - gains_.bias_torque) / n2_;
  prev_heading_rad_ = heading_rad;
  prev_rate_rps_ = r;
  return status_.rudder_rad;
}

}  // namespace helmtune
