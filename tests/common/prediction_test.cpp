// Closed-loop step predictions (prediction.hpp) and the design against them, on the shipped
// plant: config/charlie.json's n^2 36, servo 35 deg at 40 deg/s, 2 Hz compass, 0.125 s
// control period, truth I_r 285.51, k_rr 1140.4, tau* 1.0996; the noisy checks add the
// compass noise (0.5 deg), quantisation (0.1 deg) and waves (0.3 V rad) of charlie_vessel().
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "helmtune/analysis.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/prediction.hpp"
#include "helmtune/trial.hpp"

namespace helmtune {
namespace {

YawModel shipped_model() { return {285.51, 1140.4, 0.0, 1.0996}; }

// The agent's configuration pieces as config/charlie.json gives them.
LoopSetup shipped_setup() { return loop_setup(charlie_autopilot(), 2.0, 0.125); }

HeadingGains paper_gains(const YawModel& model, double omega_rps = 0.45) {
  DesignOptions o;
  o.omega_rps = omega_rps;
  return design_gains(model, o).value();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// A 30 deg step measured on a SimulatedTrial built here, as closed_loop_test.cpp does it:
// hold 90 deg for a minute, step, figures of the true heading (2 s centred moving average
// when the plant is noisy, so that the 2 Hz jitter is not read as the maximum).
StepMetrics trial_step(const VesselSimConfig& vessel, const YawModel& model,
                       const HeadingGains& gains, EstimatorKind kind, bool smooth) {
  AutopilotConfig a = charlie_autopilot();
  a.prior_model = model;
  a.initial_gains = gains;
  a.estimator = kind;
  a.rudder_rate_rps = vessel.rudder.rate_rps;
  a.compass_delay_s = vessel.compass.delay_s;
  SimulatedTrial trial(vessel, a);
  Autopilot& ap = trial.autopilot();
  trial.run_for(1.0);
  EXPECT_EQ(ap.set_heading(deg_to_rad(90.0)), "");
  trial.run_for(60.0);
  const double from = ap.telemetry().reference_rad;
  trial.set_recording(true);
  EXPECT_EQ(ap.set_heading(from + deg_to_rad(30.0)), "");
  trial.run_for(90.0);
  std::vector<double> t, y;
  const TrialSample& first = trial.record().front();
  const double offset = heading_error(first.true_heading_rad, from) - first.true_heading_rad;
  for (const TrialSample& s : trial.record()) {
    t.push_back(s.t_s - first.t_s);
    y.push_back(s.true_heading_rad + offset);
  }
  return step_metrics(t, smooth ? centred_moving_average(y, 17) : y, 0.0, deg_to_rad(30.0));
}

VesselSimConfig calm_shipped_vessel(const YawModel& truth) {
  VesselSimConfig v = charlie_vessel();
  v.truth = truth;
  v.compass.noise_std_rad = 0.0;
  v.compass.quantisation_rad = 0.0;
  v.wave.torque_std = 0.0;
  return v;
}

TEST(LoopSetup, FromTheAgentsConfigurationAndValidated) {
  AutopilotConfig a = charlie_autopilot();
  a.compass_delay_s = 0.2;
  const LoopSetup s = loop_setup(a, 2.0, 0.125);
  EXPECT_DOUBLE_EQ(s.propeller_n2, 36.0);
  EXPECT_DOUBLE_EQ(s.actuator.rudder_max_rad, deg_to_rad(35.0));
  EXPECT_NEAR(s.actuator.rudder_rate_rps, deg_to_rad(40.0), 1e-6);
  EXPECT_DOUBLE_EQ(s.actuator.compass_delay_s, 0.2);
  EXPECT_DOUBLE_EQ(s.compass_rate_hz, 2.0);
  EXPECT_DOUBLE_EQ(s.compass_noise_std_rad, deg_to_rad(0.5));
  EXPECT_DOUBLE_EQ(s.torque_noise_std, 3.0);
  EXPECT_DOUBLE_EQ(s.control_period_s, 0.125);
  EXPECT_NEAR(s.step_rad, deg_to_rad(30.0), 1e-4);
  EXPECT_NO_THROW(s.validate());

  auto message = [](LoopSetup bad) {
    try {
      bad.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  LoopSetup bad = s;
  bad.compass_rate_hz = 0.0;
  EXPECT_NE(message(bad).find("compass_rate_hz must be in (0, 100], got 0"), std::string::npos)
      << message(bad);
  bad = s;
  bad.control_period_s = NAN;
  EXPECT_NE(message(bad).find("control_period_s"), std::string::npos);
  bad = s;
  bad.step_rad = 0.0;
  EXPECT_NE(message(bad).find("step_rad"), std::string::npos);
  bad = s;
  bad.duration_s = 1.0;
  EXPECT_NE(message(bad).find("duration_s"), std::string::npos);
  bad = s;
  bad.actuator.rudder_rate_rps = -1.0;
  EXPECT_NE(message(bad).find("rudder_rate_rps"), std::string::npos);
  bad = s;
  bad.compass_noise_std_rad = 0.0;
  EXPECT_NE(message(bad).find("compass_noise_std_rad"), std::string::npos);
}

TEST(DesignForLag, ZeroLagIsThePapersDesignAndALagPlacesGmTimesAFirstOrderPole) {
  const YawModel m = shipped_model();
  DesignOptions o;
  const HeadingGains paper = paper_gains(m);
  const HeadingGains zero = design_gains_for_lag(m, o, 0.0).value();
  EXPECT_DOUBLE_EQ(zero.k_i, paper.k_i);
  EXPECT_DOUBLE_EQ(zero.k_p, paper.k_p);
  EXPECT_DOUBLE_EQ(zero.k_d, paper.k_d);
  EXPECT_DOUBLE_EQ(zero.yaw_rate_limit_rps, paper.yaw_rate_limit_rps);

  // I_r T s^4 + I_r s^3 + K_D s^2 + K_P s + K_I = K_I (1 + c s)(a3 s^3 + a2 s^2 + a1 s + 1).
  const double lag = 0.3;
  const HeadingGains g = design_gains_for_lag(m, o, lag).value();
  const DesiredModel d = DesiredModel::bessel3(o.omega_rps);
  const double c = lag * d.a3 / (d.a3 - lag * d.a2);
  EXPECT_NEAR(m.inertia * lag / g.k_i, c * d.a3, 1e-12 * c * d.a3);
  EXPECT_NEAR(m.inertia / g.k_i, d.a3 + c * d.a2, 1e-12 * d.a3);
  EXPECT_NEAR(g.k_d / g.k_i, d.a2 + c * d.a1, 1e-12 * d.a2);
  EXPECT_NEAR(g.k_p / g.k_i, d.a1 + c, 1e-12 * d.a1);
  EXPECT_DOUBLE_EQ(g.drag_compensation, m.quadratic_drag);
  EXPECT_DOUBLE_EQ(g.bias_torque, m.bias_torque);
  EXPECT_GT(g.yaw_rate_limit_rps, 0.0);

  const Result<HeadingGains> negative = design_gains_for_lag(m, o, -0.1);
  ASSERT_FALSE(negative.ok());
  EXPECT_NE(negative.error().find("lag must be finite and >= 0"), std::string::npos);
  // a3 / (2 a2) = 1 / (4.8658 * 0.45) = 0.457 s.
  const Result<HeadingGains> too_long = design_gains_for_lag(m, o, 0.46);
  ASSERT_FALSE(too_long.ok());
  EXPECT_NE(too_long.error().find("too long"), std::string::npos) << too_long.error();
  EXPECT_TRUE(design_gains_for_lag(m, o, 0.45).ok());
}

TEST(DesignForLag, LinearDragIsTakenOffTheDerivativeGain) {
  // The study's linear-drag vessel: k_r 100, k_rr 500. Eq. (10) ignores k_r, which the loop
  // adds to K_D uncompensated: the dominant poles lose damping.
  const YawModel m{285.51, 500.0, 100.0, 1.0996};
  DesignOptions o;
  const HeadingGains paper = paper_gains(m);
  const HeadingGains g = design_gains_for_lag(m, o, 0.0).value();
  EXPECT_DOUBLE_EQ(g.k_d, paper.k_d - 100.0);
  EXPECT_DOUBLE_EQ(g.k_p, paper.k_p);
  EXPECT_DOUBLE_EQ(g.k_i, paper.k_i);
  const LoopSetup s = shipped_setup();
  const StepPrediction with = predict_step(m, g, o, EstimatorKind::kKalman, s);
  const StepPrediction without = predict_step(m, paper, o, EstimatorKind::kKalman, s);
  EXPECT_GT(without.metrics.overshoot, 0.05);
  EXPECT_LT(with.metrics.overshoot, 0.01);
  EXPECT_NEAR(with.first_max_ratio, 1.0, 0.05);

  YawModel huge = m;
  huge.linear_drag = 1000.0;  // more than K_D = 2.4329 w I_r = 313
  const Result<HeadingGains> r = design_gains_for_lag(huge, o, 0.0);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("linear drag 1000"), std::string::npos) << r.error();
}

TEST(PredictStep, ApproachesGmWhenTheLoopIsNearlyContinuous) {
  // An ideal servo, a 100 Hz compass and a 0.01 s control period: eq. (7)'s loop.
  LoopSetup s = shipped_setup();
  s.actuator.rudder_rate_rps = deg_to_rad(1000.0);
  s.compass_rate_hz = 100.0;
  s.control_period_s = 0.01;
  const StepPrediction p = predict_step(shipped_model(), paper_gains(shipped_model()),
                                        DesignOptions{}, EstimatorKind::kKalman, s);
  EXPECT_TRUE(p.stable) << p.warning;
  EXPECT_NEAR(p.gm_first_maximum_s, 14.7, 0.05);
  EXPECT_NEAR(p.first_max_ratio, 1.0, 0.01);
  EXPECT_NEAR(p.metrics.overshoot, 0.0075, 0.001);
  EXPECT_NEAR(p.rise_ratio, 1.0, 0.01);
  EXPECT_EQ(p.warning, "");
}

TEST(PredictStep, ReproducesTheSimulatedTrialOnTheShippedPlant) {
  const YawModel m = shipped_model();
  const HeadingGains g = paper_gains(m);
  const LoopSetup s = shipped_setup();
  for (EstimatorKind kind : {EstimatorKind::kKalman, EstimatorKind::kEulerBackward}) {
    SCOPED_TRACE(to_string(kind));
    const StepPrediction p = predict_step(m, g, DesignOptions{}, kind, s);
    const StepMetrics trial = trial_step(calm_shipped_vessel(m), m, g, kind, false);
    ASSERT_TRUE(p.stable) << p.warning;
    EXPECT_EQ(p.estimator, kind);
    // The same code; only the phase of the step against the 2 Hz samples differs.
    EXPECT_NEAR(p.metrics.first_maximum_s, trial.first_maximum_s, 0.5);
    EXPECT_NEAR(p.metrics.overshoot, trial.overshoot, 0.001);
    EXPECT_NEAR(p.metrics.settling_time_s, trial.settling_time_s, 0.5);
    EXPECT_NEAR(p.metrics.rise_time_s, trial.rise_time_s, 0.25);
  }
  // The figures measured here: KF at G_m's first maximum with less overshoot, EB 24 % late.
  const StepPrediction kf = predict_step(m, g, DesignOptions{}, EstimatorKind::kKalman, s);
  const StepPrediction eb = predict_step(m, g, DesignOptions{}, EstimatorKind::kEulerBackward, s);
  EXPECT_NEAR(kf.first_max_ratio, 1.0, 0.02);
  EXPECT_NEAR(kf.metrics.overshoot, 0.0024, 0.001);
  EXPECT_NEAR(eb.first_max_ratio, 1.24, 0.03);
  EXPECT_LT(eb.metrics.overshoot, 0.01);
  std::printf("shipped plant, eqs. (8)-(10) at 0.45 rad/s: KF %.3fx %.2f %%, EB %.3fx %.2f %%\n",
              kf.first_max_ratio, 100 * kf.metrics.overshoot, eb.first_max_ratio,
              100 * eb.metrics.overshoot);
}

TEST(PredictStep, NegativeStepAcrossNorthMirrorsThePositiveOne) {
  YawModel m = shipped_model();
  m.bias_torque = 0.0;
  const HeadingGains g = paper_gains(m);
  LoopSetup s = shipped_setup();
  const StepPrediction up = predict_step(m, g, DesignOptions{}, EstimatorKind::kKalman, s);
  s.step_rad = -s.step_rad;  // from 0 to 330 deg
  const StepPrediction down = predict_step(m, g, DesignOptions{}, EstimatorKind::kKalman, s);
  ASSERT_TRUE(down.stable) << down.warning;
  EXPECT_NEAR(down.metrics.overshoot, up.metrics.overshoot, 1e-9);
  EXPECT_NEAR(down.metrics.first_maximum_s, up.metrics.first_maximum_s, 1e-9);
}

TEST(PredictStep, FlagsUnstableAndFarOffLoops) {
  const YawModel m = shipped_model();
  const HeadingGains g = paper_gains(m);
  const LoopSetup s = shipped_setup();

  HeadingGains bad = g;
  bad.k_i *= 10.0;
  StepPrediction p = predict_step(m, bad, DesignOptions{}, EstimatorKind::kKalman, s);
  EXPECT_FALSE(p.stable);
  EXPECT_NE(p.warning.find("KF loop limit-cycles"), std::string::npos) << p.warning;

  bad = g;
  bad.k_d = 0.0;
  bad.drag_compensation = 0.0;
  p = predict_step(m, bad, DesignOptions{}, EstimatorKind::kKalman, s);
  EXPECT_FALSE(p.stable);
  EXPECT_NE(p.warning.find("limit-cycles"), std::string::npos) << p.warning;

  // EB on a 0.5 Hz compass: the backward difference lags 2 s.
  LoopSetup slow_compass = s;
  slow_compass.compass_rate_hz = 0.5;
  p = predict_step(m, g, DesignOptions{}, EstimatorKind::kEulerBackward, slow_compass);
  EXPECT_FALSE(p.stable);
  EXPECT_NE(p.warning.find("EB loop diverges"), std::string::npos) << p.warning;
  // The KF predicts between the samples and holds.
  p = predict_step(m, g, DesignOptions{}, EstimatorKind::kKalman, slow_compass);
  EXPECT_TRUE(p.stable) << p.warning;

  // Gains for 0.30 rad/s judged against G_m(0.45): stable, but 1.5x late.
  p = predict_step(m, paper_gains(m, 0.30), DesignOptions{}, EstimatorKind::kKalman, s);
  EXPECT_TRUE(p.stable);
  EXPECT_GT(p.first_max_ratio, 1.25);
  EXPECT_NE(p.warning.find("KF loop far off G_m(0.450 rad/s)"), std::string::npos) << p.warning;

  YawModel biased = m;
  biased.bias_torque = 30.0;  // 48 deg of rudder
  p = predict_step(biased, g, DesignOptions{}, EstimatorKind::kKalman, s);
  EXPECT_FALSE(p.stable);
  EXPECT_NE(p.warning.find("bias torque needs -47.7 deg of rudder"), std::string::npos)
      << p.warning;
}

TEST(PredictStep, InvalidInputIsNamed) {
  const YawModel m = shipped_model();
  const HeadingGains g = paper_gains(m);
  const LoopSetup s = shipped_setup();
  YawModel bad_model = m;
  bad_model.inertia = NAN;
  EXPECT_THROW(predict_step(bad_model, g, DesignOptions{}, EstimatorKind::kKalman, s),
               std::invalid_argument);
  HeadingGains bad_gains = g;
  bad_gains.k_i = -1.0;
  EXPECT_THROW(predict_step(m, bad_gains, DesignOptions{}, EstimatorKind::kKalman, s),
               std::invalid_argument);
  DesignOptions bad_design;
  bad_design.omega_rps = 0.0;
  try {
    predict_step(m, g, bad_design, EstimatorKind::kKalman, s);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("design.omega_rps"), std::string::npos) << e.what();
  }
}

void expect_meets(const LoopDesign& d, EstimatorKind kind) {
  const StepPrediction& p = kind == EstimatorKind::kKalman ? d.kf : d.eb;
  EXPECT_TRUE(p.stable) << p.warning;
  EXPECT_NEAR(p.first_max_ratio, 1.0, 0.05);
  EXPECT_LE(p.metrics.overshoot, 0.02);
  EXPECT_NEAR(p.rise_ratio, 1.0, 0.2);
  EXPECT_TRUE(p.metrics.crossed_target);
  EXPECT_NEAR(d.desired.first_maximum_s, 6.62 / d.target_omega_rps, 0.1);
  EXPECT_NEAR(p.metrics.first_maximum_s, d.desired.first_maximum_s,
              0.05 * d.desired.first_maximum_s);
}

TEST(DesignForLoop, MeetsGmWithTheKalmanFilterOnTheShippedPlant) {
  const Result<LoopDesign> r = design_for_loop(shipped_model(), DesignOptions{}, shipped_setup());
  ASSERT_TRUE(r.ok()) << r.error();
  expect_meets(*r, EstimatorKind::kKalman);
  EXPECT_DOUBLE_EQ(r->target_omega_rps, 0.45);
  EXPECT_DOUBLE_EQ(r->design_lag_s, 0.0);  // eqs. (8)-(10) suffice, at a shifted frequency
  EXPECT_NEAR(r->design_omega_rps, 0.45, 0.02);
  EXPECT_NEAR(r->kf.first_max_ratio, 1.0, 0.02);
  EXPECT_EQ(r->kf.estimator, EstimatorKind::kKalman);
  EXPECT_EQ(r->eb.estimator, EstimatorKind::kEulerBackward);
  EXPECT_TRUE(r->eb.stable) << r->eb.warning;
  EXPECT_GT(r->eb.first_max_ratio, 1.1);  // the same gains with EB: late
  EXPECT_NO_THROW(r->gains.validate());
  EXPECT_GT(r->predictions, 10);
  // The proposed gains are what predict_step() predicts for.
  const StepPrediction again = predict_step(shipped_model(), r->gains, DesignOptions{},
                                            EstimatorKind::kKalman, shipped_setup());
  EXPECT_DOUBLE_EQ(again.metrics.overshoot, r->kf.metrics.overshoot);
}

TEST(DesignForLoop, MeetsGmWithAnIdealServo) {
  LoopSetup s = shipped_setup();
  s.actuator.rudder_rate_rps = deg_to_rad(1000.0);
  const Result<LoopDesign> r = design_for_loop(shipped_model(), DesignOptions{}, s);
  ASSERT_TRUE(r.ok()) << r.error();
  expect_meets(*r, EstimatorKind::kKalman);
}

TEST(DesignForLoop, AFasterTargetNeedsAHigherDesignFrequencyOnTheShippedServo) {
  DesignOptions o;
  o.omega_rps = 0.8;  // asks the rudder for more than 40 deg/s
  const Result<LoopDesign> r = design_for_loop(shipped_model(), o, shipped_setup());
  ASSERT_TRUE(r.ok()) << r.error();
  expect_meets(*r, EstimatorKind::kKalman);
  EXPECT_GT(r->design_omega_rps, 1.1 * o.omega_rps);
  // Eqs. (8)-(10) at the target itself: 5 % or more late.
  const StepPrediction paper = predict_step(shipped_model(), paper_gains(shipped_model(), 0.8), o,
                                            EstimatorKind::kKalman, shipped_setup());
  EXPECT_GT(paper.first_max_ratio, 1.04);
}

TEST(DesignForLoop, EulerBackwardTargetIsDesignedFasterForItsLag) {
  const Result<LoopDesign> r = design_for_loop(shipped_model(), DesignOptions{}, shipped_setup(),
                                               EstimatorKind::kEulerBackward);
  ASSERT_TRUE(r.ok()) << r.error();
  expect_meets(*r, EstimatorKind::kEulerBackward);
  EXPECT_GT(r->design_omega_rps, 1.2 * 0.45);
}

TEST(DesignForLoop, CompassDelayNeedsTheLagDesign) {
  // 0.5 s compass delay, which the KF does not model: at every design frequency eqs.
  // (8)-(10) either miss G_m's first maximum by more than 5 % or overshoot more than 2 %.
  LoopSetup s = shipped_setup();
  s.actuator.compass_delay_s = 0.5;
  const Result<LoopDesign> r = design_for_loop(shipped_model(), DesignOptions{}, s);
  ASSERT_TRUE(r.ok()) << r.error();
  expect_meets(*r, EstimatorKind::kKalman);
  EXPECT_GT(r->design_lag_s, 0.0);
  for (double f = 0.5; f <= 2.0; f *= 1.02) {
    const StepPrediction p = predict_step(shipped_model(), paper_gains(shipped_model(), 0.45 * f),
                                          DesignOptions{}, EstimatorKind::kKalman, s);
    EXPECT_FALSE(p.stable && std::abs(p.first_max_ratio - 1.0) <= 0.05 &&
                 p.metrics.overshoot <= 0.02)
        << "eqs. (8)-(10) meet it at " << 0.45 * f << " rad/s";
  }
}

TEST(DesignForLoop, ServoTooSlowForTheTargetIsAnError) {
  LoopSetup s = shipped_setup();
  s.actuator.rudder_rate_rps = deg_to_rad(1.0);
  const Result<LoopDesign> r = design_for_loop(shipped_model(), DesignOptions{}, s);
  ASSERT_FALSE(r.ok());
  const std::string& e = r.error();
  EXPECT_NE(e.find("no gains give the KF loop G_m(0.450 rad/s)'s first maximum (14.7 s"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("1.0 deg/s servo"), std::string::npos) << e;
  EXPECT_NE(e.find("The servo is too slow for that omega"), std::string::npos) << e;
  EXPECT_NE(e.find("Best reachable: G_m(0.2"), std::string::npos) << e;
}

TEST(DesignForLoop, TooFastForTheCompassIsAnErrorThatBlamesTheCompass) {
  DesignOptions o;
  o.omega_rps = 1.5;
  const Result<LoopDesign> r = design_for_loop(shipped_model(), o, shipped_setup());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("Not the servo alone: the compass rate"), std::string::npos)
      << r.error();
  EXPECT_NE(r.error().find("Best reachable: G_m("), std::string::npos) << r.error();
}

TEST(DesignForLoop, InvalidInputIsNamed) {
  LoopSetup s = shipped_setup();
  s.compass_rate_hz = -2.0;
  Result<LoopDesign> r = design_for_loop(shipped_model(), DesignOptions{}, s);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("compass_rate_hz"), std::string::npos) << r.error();

  YawModel m = shipped_model();
  m.inertia = 0.0;
  r = design_for_loop(m, DesignOptions{}, shipped_setup());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("inertia"), std::string::npos) << r.error();

  DesignOptions o;
  o.omega_rps = NAN;
  r = design_for_loop(shipped_model(), o, shipped_setup());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("model frequency"), std::string::npos) << r.error();

  m = shipped_model();
  m.bias_torque = -40.0;
  r = design_for_loop(m, DesignOptions{}, shipped_setup());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("bias torque"), std::string::npos) << r.error();
}

// The designed gains on the noisy shipped plant (compass noise, quantisation, waves), eight
// seeds. The prediction is noise-free: noise and waves move the heading about the response
// by ~0.5 deg, which the overshoot (a maximum) reads as ~3 % more on a 30 deg step, and move
// the time of the flat first maximum by seconds. The rise time is not a maximum: it stays.
TEST(DesignForLoop, DesignedGainsOnTheNoisyShippedPlant) {
  const YawModel m = shipped_model();
  const Result<LoopDesign> r = design_for_loop(m, DesignOptions{}, shipped_setup());
  ASSERT_TRUE(r.ok()) << r.error();
  std::vector<double> overshoot, ratio, rise;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    VesselSimConfig v = charlie_vessel();
    v.seed = seed;
    const StepMetrics f = trial_step(v, m, r->gains, EstimatorKind::kKalman, true);
    EXPECT_TRUE(f.crossed_target) << "seed " << seed;
    EXPECT_LT(f.overshoot, 0.08) << "seed " << seed;
    overshoot.push_back(f.overshoot);
    ratio.push_back(f.first_maximum_s / r->desired.first_maximum_s);
    rise.push_back(f.rise_time_s / r->kf.metrics.rise_time_s);
  }
  EXPECT_NEAR(median(ratio), r->kf.first_max_ratio, 0.10);
  EXPECT_GT(median(overshoot), r->kf.metrics.overshoot + 0.01);  // the noise's share
  EXPECT_LT(median(overshoot), r->kf.metrics.overshoot + 0.05);
  EXPECT_NEAR(median(rise), 1.0, 0.05);
  RecordProperty("noisy_median_overshoot", std::to_string(median(overshoot)));
  RecordProperty("noisy_median_first_max_ratio", std::to_string(median(ratio)));
  std::printf(
      "designed (omega_d %.4f): predicted %.3fx %.2f %%; noisy plant, 8 seeds, median "
      "%.3fx %.2f %% (first max %.2f .. %.2fx, overshoot %.2f .. %.2f %%), rise / predicted "
      "%.3f\n",
      r->design_omega_rps, r->kf.first_max_ratio, 100 * r->kf.metrics.overshoot, median(ratio),
      100 * median(overshoot), *std::min_element(ratio.begin(), ratio.end()),
      *std::max_element(ratio.begin(), ratio.end()),
      100 * *std::min_element(overshoot.begin(), overshoot.end()),
      100 * *std::max_element(overshoot.begin(), overshoot.end()), median(rise));
}

// The band over the intervals: the nominal prediction inside it, a heavier plant (the
// controller unchanged) later to its first maximum, a wider interval a wider band.
TEST(Prediction, BandOverTheIntervalsHoldsTheNominalStepAndWidensWithThem) {
  const YawModel m = shipped_model();
  const HeadingGains g = paper_gains(m);
  const LoopSetup setup = shipped_setup();
  DesignOptions o;
  o.omega_rps = 0.45;
  const StepPrediction nominal = predict_step(m, g, o, EstimatorKind::kKalman, setup);
  ASSERT_TRUE(nominal.stable) << nominal.warning;
  YawModel heavy = m;
  heavy.inertia *= 1.1;
  const StepPrediction h = predict_step_on(heavy, m, g, o, EstimatorKind::kKalman, setup);
  EXPECT_GT(h.metrics.overshoot, nominal.metrics.overshoot);
  auto band = [&](double f) {
    const ModelBounds b{(1 - f) * m.inertia, (1 + f) * m.inertia, (1 - f) * m.quadratic_drag,
                        (1 + f) * m.quadratic_drag};
    return predict_step_band(m, b, g, o, EstimatorKind::kKalman, setup, nominal);
  };
  const StepBand narrow = band(0.02), wide = band(0.10);
  ASSERT_TRUE(narrow.available && wide.available) << narrow.warning << wide.warning;
  EXPECT_TRUE(wide.from_intervals);
  for (const StepBand* b : {&narrow, &wide}) {
    EXPECT_LE(b->first_max_ratio_lo, nominal.first_max_ratio);
    EXPECT_GE(b->first_max_ratio_hi, nominal.first_max_ratio);
    EXPECT_LE(b->overshoot_lo, nominal.metrics.overshoot);
    EXPECT_GE(b->overshoot_hi, nominal.metrics.overshoot);
  }
  EXPECT_GT(wide.overshoot_hi - wide.overshoot_lo,
            2.0 * (narrow.overshoot_hi - narrow.overshoot_lo));
  EXPECT_GT(wide.rise_ratio_hi - wide.rise_ratio_lo,
            2.0 * (narrow.rise_ratio_hi - narrow.rise_ratio_lo));
  const StepBand alone = band_of(nominal);
  EXPECT_FALSE(alone.from_intervals);
  EXPECT_DOUBLE_EQ(alone.first_max_ratio_lo, nominal.first_max_ratio);
  EXPECT_DOUBLE_EQ(alone.first_max_ratio_hi, nominal.first_max_ratio);
}

}  // namespace
}  // namespace helmtune
