// Heading controller (eq. 13) and estimators: edge cases and known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "helmtune/angles.hpp"
#include "helmtune/estimators.hpp"
#include "helmtune/heading_controller.hpp"
#include "helmtune/relay.hpp"

namespace helmtune {
namespace {

HeadingGains row4_gains() {
  return design_gains(YawModel{285.51, 1140.4, 0.0, 0.0}, DesignOptions{}).value();
}

TEST(Angles, WrapToHalfOpenIntervals) {
  EXPECT_DOUBLE_EQ(wrap_pi(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_pi(-kPi), kPi);
  EXPECT_NEAR(wrap_pi(3 * kPi + 0.1), -kPi + 0.1, 1e-12);
  EXPECT_NEAR(wrap_2pi(-0.1), 2 * kPi - 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(wrap_2pi(2 * kPi), 0.0);
  EXPECT_NEAR(heading_error(deg_to_rad(1.0), deg_to_rad(359.0)), deg_to_rad(2.0), 1e-12);
  EXPECT_NEAR(heading_error(deg_to_rad(359.0), deg_to_rad(1.0)), deg_to_rad(-2.0), 1e-12);
}

TEST(HeadingController, StepAcrossNorthGoesTheShortWay) {
  HeadingController c(36.0, deg_to_rad(35.0));
  c.set_gains(row4_gains());
  c.reset(0.0, deg_to_rad(359.0), 0.0);
  // Reference 1 deg from heading 359 deg: +2 deg error, so starboard (positive) rudder.
  double rudder = 0.0;
  for (int k = 0; k < 8; ++k) rudder = c.update(deg_to_rad(1.0), deg_to_rad(359.0), 0.0, 0.125);
  EXPECT_NEAR(c.status().error_rad, deg_to_rad(2.0), 1e-12);
  EXPECT_GT(rudder, 0.0);
  // Integral only: eight steps of K_I T_s e.
  EXPECT_NEAR(rudder, 8 * row4_gains().k_i * 0.125 * deg_to_rad(2.0) / 36.0, 1e-12);
}

TEST(HeadingController, IncrementOfEquationThirteen) {
  HeadingController c(36.0, deg_to_rad(35.0));
  const HeadingGains g = row4_gains();
  c.set_gains(g);
  c.reset(0.0, 0.10, 0.02);
  const double psi = 0.11, r = 0.03, ref = 0.2, dt = 0.125;
  const double rudder = c.update(ref, psi, r, dt);
  const double kd1 = g.k_d - g.drag_compensation * std::abs(r);
  const double kd0 = g.k_d - g.drag_compensation * 0.02;
  const double tau = g.k_i * dt * (ref - psi) - g.k_p * (psi - 0.10) - (kd1 * r - kd0 * 0.02);
  EXPECT_NEAR(rudder, tau / 36.0, 1e-12);
  EXPECT_NEAR(c.status().kd_star, kd1, 1e-12);
}

TEST(HeadingController, NonFiniteInputAndBadDtHoldTheRudder) {
  HeadingController c(36.0, deg_to_rad(35.0));
  c.set_gains(row4_gains());
  c.reset(deg_to_rad(5.0), 0.0, 0.0);
  const double held = c.update(0.3, 0.0, 0.0, 0.125);
  EXPECT_DOUBLE_EQ(c.update(0.3, NAN, 0.0, 0.125), held);
  EXPECT_DOUBLE_EQ(c.update(0.3, 0.0, INFINITY, 0.125), held);
  EXPECT_DOUBLE_EQ(c.update(NAN, 0.0, 0.0, 0.125), held);
  EXPECT_DOUBLE_EQ(c.update(0.3, 0.0, 0.0, 0.0), held);
  EXPECT_DOUBLE_EQ(c.update(0.3, 0.0, 0.0, -0.125), held);
  EXPECT_EQ(c.status().held_steps, 5u);
  EXPECT_EQ(c.status().rejected_steps, 1u);
}

TEST(HeadingController, SaturatesWithoutWindUp) {
  HeadingController c(36.0, deg_to_rad(35.0));
  c.set_gains(row4_gains());
  c.reset(0.0, 0.0, 0.0);
  for (int k = 0; k < 4000; ++k) c.update(kPi / 2, 0.0, 0.0, 0.125);  // stuck far off
  EXPECT_NEAR(c.status().rudder_rad, deg_to_rad(35.0), 1e-12);
  EXPECT_TRUE(c.status().saturated);
  // The error reverses: the rudder leaves the limit on the very next step.
  const double r = c.update(-0.1, 0.0, 0.0, 0.125);
  EXPECT_LT(r, deg_to_rad(35.0));
}

TEST(HeadingController, GainChangeAndTakeoverAreBumpless) {
  HeadingController c(36.0, deg_to_rad(35.0));
  c.set_gains(row4_gains());
  c.reset(deg_to_rad(12.0), 0.5, 0.01);
  EXPECT_NEAR(c.status().rudder_rad, deg_to_rad(12.0), 1e-12);
  const double before = c.update(0.5, 0.5, 0.01, 0.125);
  HeadingGains g2 = row4_gains();
  g2.k_i *= 1.3;
  g2.k_p *= 0.8;
  g2.bias_torque = 0.9;  // the compensation changes, the output must not
  c.set_gains(g2);
  EXPECT_NEAR(c.status().rudder_rad, before, 1e-12);
  // Same heading, zero error: the next output is the same rudder.
  EXPECT_NEAR(c.update(0.5, 0.5, 0.01, 0.125), before, 1e-12);
}

TEST(HeadingController, PropellerChangeKeepsTheTorqueAndScalesTheRudder) {
  HeadingController c(36.0, deg_to_rad(35.0));
  c.set_gains(row4_gains());
  c.reset(deg_to_rad(10.0), 0.0, 0.0);
  const double torque = c.status().torque_n;
  ASSERT_TRUE(c.set_propeller_n2(72.0));
  EXPECT_DOUBLE_EQ(c.status().torque_n, torque);
  EXPECT_NEAR(c.status().rudder_rad, deg_to_rad(5.0), 1e-12);
  EXPECT_FALSE(c.set_propeller_n2(0.0));
  EXPECT_FALSE(c.set_propeller_n2(NAN));
  EXPECT_NEAR(c.status().rudder_rad, deg_to_rad(5.0), 1e-12);
  // Less thrust: the same torque would need more than the limit, so the state saturates.
  ASSERT_TRUE(c.set_propeller_n2(9.0));
  EXPECT_NEAR(c.status().rudder_rad, deg_to_rad(35.0), 1e-12);
  EXPECT_TRUE(c.status().saturated);
}

TEST(Relay, HysteresisAndSwitching) {
  Relay relay(0.4, 0.1);
  relay.reset(0.05);
  EXPECT_EQ(relay.state(), 1);
  EXPECT_DOUBLE_EQ(relay.update(-0.09), 0.4);
  EXPECT_FALSE(relay.switched());
  EXPECT_DOUBLE_EQ(relay.update(-0.11), -0.4);
  EXPECT_TRUE(relay.switched());
  EXPECT_DOUBLE_EQ(relay.update(0.09), -0.4);
  EXPECT_DOUBLE_EQ(relay.update(NAN), -0.4);
  EXPECT_DOUBLE_EQ(relay.update(0.2), 0.4);
  EXPECT_THROW(Relay(0.0, 0.1), std::invalid_argument);
  EXPECT_THROW(Relay(0.4, -0.1), std::invalid_argument);
}

TEST(EulerBackward, DifferenceOverTheCompassPeriodAcrossNorth) {
  EulerBackwardEstimator eb;
  CompassSample s{deg_to_rad(359.5), 10.0, 1};
  eb.update(&s, 0.0, 0.125);
  for (int k = 0; k < 3; ++k) eb.update(nullptr, 0.0, 0.125);  // held between samples
  s = {deg_to_rad(0.5), 10.5, 2};
  const HeadingEstimate e = eb.update(&s, 0.0, 0.125);
  EXPECT_NEAR(e.yaw_rate_rps, deg_to_rad(1.0) / 0.5, 1e-12);
  EXPECT_NEAR(e.heading_rad, deg_to_rad(0.5), 1e-12);
  // A repeated stamp (dt = 0) keeps the last rate.
  s = {deg_to_rad(3.0), 10.5, 3};
  EXPECT_NEAR(eb.update(&s, 0.0, 0.125).yaw_rate_rps, deg_to_rad(2.0), 1e-12);
}

TEST(KalmanYaw, PredictIsTheModelAndCovarianceMatchesTheAnalyticForm) {
  KalmanConfig cfg;
  cfg.model = {285.51, 1140.4, 0.0, 0.0};
  cfg.compass_noise_std_rad = deg_to_rad(0.5);
  cfg.torque_noise_std = 2.0;
  KalmanYawEstimator kf(cfg);
  CompassSample s{0.0, 0.0, 1};
  kf.update(&s, 0.0, 0.0);
  const Eigen::Matrix2d p0 = kf.covariance();
  kf.predict(10.0, 0.125);
  // r = 0: no drag, accel = tau / I.
  const double a = 10.0 / 285.51;
  EXPECT_NEAR(kf.state()(1), a * 0.125, 1e-15);
  EXPECT_NEAR(kf.state()(0), 0.5 * a * 0.125 * 0.125, 1e-15);
  const double dt = 0.125, q = std::pow(2.0 / 285.51, 2);
  Eigen::Matrix2d f;
  f << 1, dt, 0, 1;
  Eigen::Vector2d g(0.5 * dt * dt, dt);
  const Eigen::Matrix2d expected = f * p0 * f.transpose() + q * g * g.transpose();
  EXPECT_LT((kf.covariance() - expected).norm(), 1e-15);
}

TEST(KalmanYaw, InnovationWrapsAcrossNorth) {
  KalmanConfig cfg;
  cfg.model = {285.51, 1140.4, 0.0, 0.0};
  KalmanYawEstimator kf(cfg);
  CompassSample s{deg_to_rad(359.8), 0.0, 1};
  kf.update(&s, 0.0, 0.125);
  s = {deg_to_rad(0.2), 0.5, 2};
  for (int k = 0; k < 3; ++k) kf.update(nullptr, 0.0, 0.125);
  const HeadingEstimate e = kf.update(&s, 0.0, 0.125);
  // Moved towards 0.2 deg the short way: the estimate lies within 0.4 deg of north.
  EXPECT_LT(std::abs(heading_error(e.heading_rad, 0.0)), deg_to_rad(0.4));
  EXPECT_GT(e.yaw_rate_rps, 0.0);
}

TEST(KalmanYaw, TracksAConstantTurnWithLessNoiseThanEulerBackward) {
  KalmanConfig cfg;
  cfg.model = {285.51, 1140.4, 0.0, 0.0};
  cfg.compass_noise_std_rad = deg_to_rad(0.5);
  KalmanYawEstimator kf(cfg);
  EulerBackwardEstimator eb;
  // Steady turn: torque balances drag at r = 0.1 rad/s.
  const double r = 0.1, torque = 1140.4 * r * r;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, deg_to_rad(0.5));
  double se_kf = 0.0, se_eb = 0.0;
  int n = 0;
  std::uint64_t seq = 0;
  for (int k = 0; k < 8 * 300; ++k) {
    const double t = 0.125 * k;
    CompassSample s{wrap_2pi(r * t + noise(rng)), t, ++seq};
    const bool sample = k % 4 == 0;
    kf.update(sample ? &s : nullptr, torque, 0.125);
    eb.update(sample ? &s : nullptr, torque, 0.125);
    if (t > 60.0) {
      se_kf += std::pow(kf.estimate().yaw_rate_rps - r, 2);
      se_eb += std::pow(eb.estimate().yaw_rate_rps - r, 2);
      ++n;
    }
  }
  const double rms_kf = std::sqrt(se_kf / n), rms_eb = std::sqrt(se_eb / n);
  EXPECT_LT(rms_kf, 0.005);
  EXPECT_LT(rms_kf, 0.25 * rms_eb);
}

}  // namespace
}  // namespace helmtune
