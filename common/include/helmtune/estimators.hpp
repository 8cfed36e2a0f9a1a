// Yaw-rate estimators of Section 3.1. Both run at the control rate; the compass delivers
// new samples at its own (lower) rate.
#pragma once

#include <Eigen/Core>

#include "helmtune/compass.hpp"
#include "helmtune/yaw_model.hpp"

namespace helmtune {

struct HeadingEstimate {
  double heading_rad = 0.0;  // [0, 2 pi)
  double yaw_rate_rps = 0.0;
  bool valid = false;  // false until the first compass sample
};

class YawRateEstimator {
 public:
  virtual ~YawRateEstimator() = default;
  virtual void reset() = 0;
  // One control step of dt_s. `sample` is non-null when a new compass sample arrived since
  // the previous call; `applied_torque` is n^2 delta over the step just ended [V rad].
  virtual HeadingEstimate update(const CompassSample* sample, double applied_torque,
                                 double dt_s) = 0;
  virtual const HeadingEstimate& estimate() const = 0;
};

// EB: r(k) = (psi(k) - psi(k-1)) / T_s at the compass rate; held between samples.
class EulerBackwardEstimator final : public YawRateEstimator {
 public:
  void reset() override;
  HeadingEstimate update(const CompassSample* sample, double applied_torque, double dt_s) override;
  const HeadingEstimate& estimate() const override { return est_; }

 private:
  HeadingEstimate est_;
  double last_stamp_s_ = 0.0;
};

struct KalmanConfig {
  YawModel model;                         // identified (or prior) I_r, k_rr, tau*
  double compass_noise_std_rad = 0.0087;  // R = sigma^2 (0.5 deg)
  double torque_noise_std = 1.0;          // unmodelled torque, white [V rad]
  double initial_yaw_rate_std_rps = 0.1;

  void validate() const;  // throws std::invalid_argument naming the field
};

// KF on x = [psi, r]: eq. (1) linearised about the current yaw-rate estimate, predicted every
// control step with the known torque, updated with h = [1 0] only when a compass sample
// arrives (h = [0 0] otherwise). The innovation is wrapped. Q follows from the unmodelled
// torque acting through 1/I_r over the step; R from the compass noise.
class KalmanYawEstimator final : public YawRateEstimator {
 public:
  explicit KalmanYawEstimator(const KalmanConfig& config);
  void set_model(const YawModel& model);  // keeps the state
  void reset() override;
  HeadingEstimate update(const CompassSample* sample, double applied_torque, double dt_s) override;
  const HeadingEstimate& estimate() const override { return est_; }

  void predict(double applied_torque, double dt_s);
  void correct(double measured_heading_rad);
  const Eigen::Vector2d& state() const { return x_; }
  const Eigen::Matrix2d& covariance() const { return p_; }

 private:
  KalmanConfig config_;
  Eigen::Vector2d x_ = Eigen::Vector2d::Zero();
  Eigen::Matrix2d p_ = Eigen::Matrix2d::Zero();
  HeadingEstimate est_;
};

}  // namespace helmtune
