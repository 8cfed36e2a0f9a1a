#include "helmtune/estimators.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "helmtune/angles.hpp"

namespace helmtune {

void EulerBackwardEstimator::reset() {
  est_ = HeadingEstimate{};
  last_stamp_s_ = 0.0;
}

HeadingEstimate EulerBackwardEstimator::update(const CompassSample* sample, double, double) {
  if (sample == nullptr || !std::isfinite(sample->heading_rad)) return est_;
  if (est_.valid) {
    const double ts = sample->stamp_s - last_stamp_s_;
    if (ts > 0.0) est_.yaw_rate_rps = heading_error(sample->heading_rad, est_.heading_rad) / ts;
  }
  est_.heading_rad = wrap_2pi(sample->heading_rad);
  est_.valid = true;
  last_stamp_s_ = sample->stamp_s;
  return est_;
}

void KalmanConfig::validate() const {
  model.validate();
  auto check = [](double v, const char* name) {
    if (!(std::isfinite(v) && v > 0.0)) {
      std::ostringstream msg;
      msg << "kalman filter: " << name << " must be finite and > 0, got " << v;
      throw std::invalid_argument(msg.str());
    }
  };
  check(compass_noise_std_rad, "compass_noise_std_rad");
  check(torque_noise_std, "torque_noise_std");
  check(initial_yaw_rate_std_rps, "initial_yaw_rate_std_rps");
}

KalmanYawEstimator::KalmanYawEstimator(const KalmanConfig& config) : config_(config) {
  config_.validate();
}

void KalmanYawEstimator::set_model(const YawModel& model) {
  model.validate();
  config_.model = model;
}

void KalmanYawEstimator::reset() {
  x_.setZero();
  p_.setZero();
  est_ = HeadingEstimate{};
}

void KalmanYawEstimator::predict(double applied_torque, double dt_s) {
  const YawModel& m = config_.model;
  const double r = x_(1);
  const double accel = m.yaw_acceleration(r, applied_torque);
  x_(0) = wrap_pi(x_(0) + r * dt_s + 0.5 * accel * dt_s * dt_s);
  x_(1) = r + accel * dt_s;

  Eigen::Matrix2d f;
  f << 1.0, dt_s, 0.0,
      1.0 - (2.0 * m.quadratic_drag * std::abs(r) + m.linear_drag) * dt_s / m.inertia;
  const double sigma_a = config_.torque_noise_std / m.inertia;  // [rad/s^2]
  Eigen::Vector2d g(0.5 * dt_s * dt_s, dt_s);
  p_ = f * p_ * f.transpose() + sigma_a * sigma_a * g * g.transpose();
}

void KalmanYawEstimator::correct(double measured_heading_rad) {
  const double r_var = config_.compass_noise_std_rad * config_.compass_noise_std_rad;
  const double innovation = heading_error(measured_heading_rad, x_(0));
  const double s = p_(0, 0) + r_var;
  const Eigen::Vector2d k = p_.col(0) / s;
  x_ += k * innovation;
  x_(0) = wrap_pi(x_(0));
  // Joseph form keeps P symmetric and positive.
  Eigen::Matrix2d a = Eigen::Matrix2d::Identity();
  a(0, 0) -= k(0);
  a(1, 0) -= k(1);
  p_ = a * p_ * a.transpose() + r_var * k * k.transpose();
}

HeadingEstimate KalmanYawEstimator::update(const CompassSample* sample, double applied_torque,
                                           double dt_s) {
  const bool have_sample = sample != nullptr && std::isfinite(sample->heading_rad);
  if (!est_.valid) {
    if (!have_sample) return est_;
    x_ << wrap_pi(sample->heading_rad), 0.0;
    const double sr = config_.initial_yaw_rate_std_rps;
    p_ << config_.compass_noise_std_rad * config_.compass_noise_std_rad, 0.0, 0.0, sr * sr;
    est_.valid = true;
  } else {
    if (dt_s > 0.0 && std::isfinite(applied_torque)) predict(applied_torque, dt_s);
    if (have_sample) correct(sample->heading_rad);
  }
  est_.heading_rad = wrap_2pi(x_(0));
  est_.yaw_rate_rps = x_(1);
  return est_;
}

}  // namespace helmtune
