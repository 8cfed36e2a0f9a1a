// Experiments that cannot work: refused at the start with the numbers, or ended early with a
// reason, on the shipped plant (config/charlie.json: 40 deg/s servo, 2 Hz compass with
// 0.5 deg noise, waves). A normal experiment trips none of the checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "helmtune/angles.hpp"
#include "helmtune/trial.hpp"

namespace helmtune {
namespace {

VesselSimConfig shipped(std::uint64_t seed) {
  VesselSimConfig v = charlie_vessel();
  v.seed = seed;
  return v;
}

double relay_torque(const AutopilotConfig& a) {
  return a.propeller_n2 * a.experiment.relay_rudder_rad;
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

struct Outcome {
  std::string refusal;  // empty when started
  bool converged = false;
  MonitorProgress progress;
  OscillationMeasurement measurement;
  double longest_half_s = 0.0;   // longest time between relay switches (or to the end)
  double expected_half_s = 0.0;  // the prediction the experiment started with
  double worst_ratio = 0.0;      // max(T_H / T_L, T_L / T_H) of the window at any record
};

// Heading hold on 90 deg for 30 s, then the experiment until it ends.
Outcome run(const VesselSimConfig& v, const AutopilotConfig& a) {
  SimulatedTrial trial(v, a);
  Autopilot& ap = trial.autopilot();
  trial.run_for(1.0);
  EXPECT_EQ(ap.set_heading(deg_to_rad(90.0)), "");
  trial.run_for(30.0);
  Outcome out;
  out.refusal = ap.start_experiment(ap.config().experiment);
  if (!out.refusal.empty()) return out;
  if (ap.experiment_expectation()) out.expected_half_s = ap.experiment_expectation()->half_period_s;
  int state = ap.telemetry().relay_state;
  double since = 0.0;
  for (int k = 0; k < 8 * 400 && ap.mode() == Mode::kSelfOscillation; ++k) {
    trial.step();
    since += trial.control_period_s();
    const OscillationMeasurement w = ap.experiment_measurement();
    if (ap.experiment_progressed() && w.time_high_s > 0.0 && w.time_low_s > 0.0) {
      out.worst_ratio = std::max(
          out.worst_ratio, std::max(w.time_high_s / w.time_low_s, w.time_low_s / w.time_high_s));
    }
    if (ap.mode() == Mode::kSelfOscillation && ap.telemetry().relay_state != state) {
      state = ap.telemetry().relay_state;
      out.longest_half_s = std::max(out.longest_half_s, since);
      since = 0.0;
    }
  }
  out.longest_half_s = std::max(out.longest_half_s, since);
  out.converged = ap.take_proposal().has_value();
  out.progress = ap.experiment_progress();
  out.measurement = ap.experiment_measurement();
  return out;
}

// At the start: a trial in heading hold, settled.
struct Settled {
  Settled() : trial(shipped(3), charlie_autopilot()), ap(trial.autopilot()) {
    trial.run_for(1.0);
    EXPECT_EQ(ap.set_heading(deg_to_rad(90.0)), "");
    trial.run_for(30.0);
  }
  void expect_nothing_changed() const {
    EXPECT_EQ(ap.mode(), Mode::kHeadingHold);
    EXPECT_EQ(ap.experiment_id(), 0u);
    EXPECT_EQ(ap.experiment_progress().phase, MonitorPhase::kIdle);
    EXPECT_TRUE(ap.experiment_record().empty());
  }
  SimulatedTrial trial;
  Autopilot& ap;
};

TEST(ExperimentRefusal, HysteresisBelowThreeTimesTheCompassNoise) {
  Settled s;
  ExperimentParams p = s.ap.config().experiment;
  p.hysteresis_rad = deg_to_rad(1.4);
  EXPECT_EQ(s.ap.start_experiment(p),
            "hysteresis 1.4 deg is below 3 x the compass noise standard deviation (3 x 0.50 deg "
            "= 1.5 deg): noise alone would switch the relay");
  s.expect_nothing_changed();
  p.hysteresis_rad = deg_to_rad(1.6);
  EXPECT_EQ(s.ap.start_experiment(p), "");
}

TEST(ExperimentRefusal, ExpectedAmplitudeAtOrBeyondTheSafetyBand) {
  Settled s;
  ExperimentParams p = s.ap.config().experiment;
  const Result<PredictedOscillation> e = s.ap.expected_oscillation(p);
  ASSERT_TRUE(e.ok()) << e.error();
  // The prior (I_r 200, k_rr 800) with the 25 deg relay, 10 deg hysteresis, 2 Hz compass and
  // the 40 deg/s servo.
  EXPECT_NEAR(rad_to_deg(e->amplitude_rad), 20.44, 0.01);
  EXPECT_NEAR(e->period_s, 14.88, 0.01);
  p.monitor.safety_band_rad = deg_to_rad(20.0);
  EXPECT_EQ(s.ap.start_experiment(p),
            "expected oscillation amplitude X_m = 20.4 deg (describing function of the active "
            "model I_r 200.0, k_rr 800.0 with relay 25.0 deg, x_a 10.0 deg) is at or above the "
            "safety band of 20.0 deg");
  s.expect_nothing_changed();
  // The hysteresis itself at the band: refused by the parameter check, with both numbers.
  p.monitor.safety_band_rad = deg_to_rad(10.0);
  EXPECT_EQ(s.ap.start_experiment(p),
            "experiment: hysteresis must be in (0, 10.0 deg) (the safety band), got 10 deg");
  s.expect_nothing_changed();
  p.monitor.safety_band_rad = deg_to_rad(21.0);
  EXPECT_EQ(s.ap.start_experiment(p), "");
}

TEST(ExperimentRefusal, RelayTorqueWithoutMarginOverTheModelsBias) {
  Settled s;
  // Gains approved from a model that knows the shipped bias of 1.0996 V rad.
  YawModel model{285.51, 1140.4, 0.0, 1.0996};
  ASSERT_EQ(s.ap.apply_gains(s.ap.active_gains(), model), "");
  ExperimentParams p = s.ap.config().experiment;
  p.relay_rudder_rad = deg_to_rad(2.0);  // C = 1.26 V rad: 0.8 C = 1.005 < 1.0996
  EXPECT_EQ(s.ap.start_experiment(p),
            "relay torque C = 1.26 V rad (relay 2.0 deg x n^2 36.0 V) is not above the active "
            "model's bias torque |tau*| = 1.10 V rad with margin: |tau*| must be below 80 % of "
            "C; use a relay above 2.2 deg");
  s.expect_nothing_changed();
  model.bias_torque = -30.0;  // more than the full rudder's 22 V rad
  ASSERT_EQ(s.ap.apply_gains(s.ap.active_gains(), model), "");
  EXPECT_NE(s.ap.start_experiment(p).find("no relay within the rudder limit of 35.0 deg has it"),
            std::string::npos);
  model.bias_torque = 1.0996;
  ASSERT_EQ(s.ap.apply_gains(s.ap.active_gains(), model), "");
  p.relay_rudder_rad = deg_to_rad(2.5);  // 0.8 C = 1.257
  EXPECT_EQ(s.ap.start_experiment(p), "");
}

// 100 seeds of the shipped vessel with waves: every experiment starts and converges, with
// wide margins to each check.
TEST(ExperimentEarlyEnd, ShippedPlantNeverTripsAnyCheck) {
  const AutopilotConfig a = charlie_autopilot();
  const MonitorConfig& m = a.experiment.monitor;
  ASSERT_DOUBLE_EQ(m.stall_half_periods, 3.0);
  ASSERT_DOUBLE_EQ(m.max_time_ratio, 3.0);
  ASSERT_DOUBLE_EQ(m.max_bias_fraction, 0.8);
  ASSERT_DOUBLE_EQ(m.time_limit_periods, 8.0);
  int converged = 0;
  double worst_half = 0.0, worst_ratio = 0.0, worst_bias = 0.0, worst_periods = 0.0;
  for (std::uint64_t seed = 1; seed <= 100; ++seed) {
    const Outcome o = run(shipped(seed), a);
    ASSERT_EQ(o.refusal, "") << "seed " << seed;
    EXPECT_TRUE(o.converged) << "seed " << seed << ": " << o.progress.reason;
    if (!o.converged) continue;
    ++converged;
    const OscillationMeasurement& x = o.measurement;
    const double period = x.time_high_s + x.time_low_s;
    worst_half = std::max(worst_half, o.longest_half_s / o.expected_half_s);
    worst_ratio = std::max(worst_ratio, o.worst_ratio);
    const Result<IdentifiedParameters> id = identify(x);  // tau* as the bias test takes it
    ASSERT_TRUE(id.ok()) << id.error();
    worst_bias = std::max(worst_bias, std::abs(id->bias_torque) / x.relay_torque);
    worst_periods = std::max(worst_periods, o.progress.elapsed_s / period);
  }
  EXPECT_EQ(converged, 100);
  std::printf(
      "shipped plant, 100 seeds: %d converged; worst longest half-period %.2f x expected, "
      "T ratio %.3f, |tau*| %.3f C, %.2f periods\n",
      converged, worst_half, worst_ratio, worst_bias, worst_periods);
  // Measured: 1.28, 1.20 (the first pair; 1.15 over the converged windows), 0.08 and 4.24
  // against the limits 3, 3, 0.8 and 8.
  EXPECT_LT(worst_half, 1.5);
  EXPECT_LT(worst_ratio, 1.3);
  EXPECT_LT(worst_bias, 0.10);
  EXPECT_LT(worst_periods, 5.0);
}

VesselSimConfig with_bias(std::uint64_t seed, double fraction_of_c) {
  VesselSimConfig v = shipped(seed);
  v.truth.bias_torque = fraction_of_c * relay_torque(charlie_autopilot());
  return v;
}

TEST(ExperimentEarlyEnd, BiasOfOneCStopsTheSwitchingAndSaysSo) {
  double latest_s = 0.0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const Outcome o = run(with_bias(seed, 1.0), charlie_autopilot());
    ASSERT_EQ(o.refusal, "");
    latest_s = std::max(latest_s, o.progress.elapsed_s);
    EXPECT_FALSE(o.converged);
    EXPECT_EQ(o.progress.failure, MonitorFailure::kStalled) << o.progress.reason;
    EXPECT_EQ(o.progress.reason.rfind("no relay switch for ", 0), 0u) << o.progress.reason;
    EXPECT_NE(o.progress.reason.find(" s (3 x the expected half-period of 7.4 s): the relay "
                                     "torque C = 15.71 V rad is too weak against the "
                                     "disturbance; heading error "),
              std::string::npos)
        << o.progress.reason;
    // Three predicted half-periods after the last switch, not the 300 s time limit.
    EXPECT_LT(o.progress.elapsed_s, 40.0);
  }
  std::printf("bias 1.0 C, 20 seeds: all ended by %.1f s\n", latest_s);
}

TEST(ExperimentEarlyEnd, BiasOfOnePointTwoCSaysTheRelayIsTooWeak) {
  double latest_s = 0.0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const Outcome o = run(with_bias(seed, 1.2), charlie_autopilot());
    ASSERT_EQ(o.refusal, "");
    latest_s = std::max(latest_s, o.progress.elapsed_s);
    EXPECT_FALSE(o.converged);
    // It drifts out of the band (or stops switching) while the relay pushes back.
    EXPECT_TRUE(o.progress.failure == MonitorFailure::kSafetyBand ||
                o.progress.failure == MonitorFailure::kStalled)
        << o.progress.reason;
    EXPECT_NE(o.progress.reason.find("the relay torque C = 15.71 V rad is too weak against the "
                                     "disturbance"),
              std::string::npos)
        << o.progress.reason;
    EXPECT_LT(o.progress.elapsed_s, 40.0);
  }
  std::printf("bias 1.2 C, 20 seeds: all ended by %.1f s\n", latest_s);
}

TEST(ExperimentEarlyEnd, BiasOfZeroPointSevenCIsTooLopsided) {
  double latest_s = 0.0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const Outcome o = run(with_bias(seed, 0.7), charlie_autopilot());
    ASSERT_EQ(o.refusal, "");
    latest_s = std::max(latest_s, o.progress.elapsed_s);
    EXPECT_FALSE(o.converged);
    EXPECT_EQ(o.progress.failure, MonitorFailure::kLopsided) << o.progress.reason;
    EXPECT_EQ(o.progress.reason.rfind("oscillation too lopsided to identify: T_L / T_H = ", 0), 0u)
        << o.progress.reason;
    // T_L / T_H of 3.5 to 3.7 (converged runs at this bias take 82 to 86 s).
    const double ratio = std::stod(o.progress.reason.substr(50));
    EXPECT_GT(ratio, 3.0);
    EXPECT_LT(ratio, 4.5);
    EXPECT_LT(o.progress.elapsed_s, 65.0);
  }
  std::printf("bias 0.7 C, 20 seeds: all ended by %.1f s\n", latest_s);
}

TEST(ExperimentEarlyEnd, BiasTestNamesTheBiasWhenTheRatioTestIsOff) {
  AutopilotConfig a = charlie_autopilot();
  a.experiment.monitor.max_time_ratio = 0.0;
  a.experiment.monitor.stall_half_periods = 0.0;
  double latest_s = 0.0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const Outcome o = run(with_bias(seed, 0.9), a);
    ASSERT_EQ(o.refusal, "");
    latest_s = std::max(latest_s, o.progress.elapsed_s);
    EXPECT_FALSE(o.converged);
    EXPECT_EQ(o.progress.failure, MonitorFailure::kLopsided) << o.progress.reason;
    EXPECT_EQ(o.progress.reason.rfind("bias torque too large: tau* = ", 0), 0u)
        << o.progress.reason;
    EXPECT_NE(
        o.progress.reason.find("of the relay torque C = 15.71 V rad, above the limit of 80 %"),
        std::string::npos)
        << o.progress.reason;
  }
  std::printf("bias 0.9 C, ratio and no-switch checks off, 20 seeds: all ended by %.1f s\n",
              latest_s);
}

// The shipped vessel's bias (1.10 V rad) and waves against a 2 deg relay (C = 1.26 V rad), with
// the prior model that knows no bias: started, then ended early.
TEST(ExperimentEarlyEnd, TwoDegreeRelayAgainstTheShippedWavesEndsEarly) {
  AutopilotConfig a = charlie_autopilot();
  a.experiment.relay_rudder_rad = deg_to_rad(2.0);
  int stalled = 0, lopsided = 0;
  double latest_s = 0.0;
  for (std::uint64_t seed = 1; seed <= 100; ++seed) {
    const Outcome o = run(shipped(seed), a);
    latest_s = std::max(latest_s, o.progress.elapsed_s);
    ASSERT_EQ(o.refusal, "");
    EXPECT_FALSE(o.converged) << "seed " << seed;
    stalled += o.progress.failure == MonitorFailure::kStalled;
    lopsided += o.progress.failure == MonitorFailure::kLopsided;
    EXPECT_TRUE(o.progress.failure == MonitorFailure::kStalled ||
                o.progress.failure == MonitorFailure::kLopsided)
        << "seed " << seed << ": " << o.progress.reason;
    EXPECT_LT(o.progress.elapsed_s, 200.0) << o.progress.reason;
  }
  EXPECT_EQ(stalled + lopsided, 100);
  std::printf("2 deg relay, 100 seeds: %d no switch, %d lopsided, all ended by %.1f s\n", stalled,
              lopsided, latest_s);
}

TEST(ExperimentTimeLimit, ReasonCountsTheConsistentRunOnTheShippedPlant) {
  AutopilotConfig a = charlie_autopilot();
  a.experiment.monitor.max_relative_spread = 0.001;  // never consistent on this plant
  a.experiment.monitor.time_limit_periods = 0.0;
  a.experiment.monitor.time_limit_s = 120.0;
  Outcome o = run(shipped(5), a);
  ASSERT_EQ(o.progress.failure, MonitorFailure::kTimeLimit) << o.progress.reason;
  EXPECT_EQ(o.progress.collected, 5);
  const std::string head = "time limit 120 s reached: " + std::to_string(o.progress.consistent) +
                           " of 5 consistent half-period pairs (spread over the last 5: period ";
  EXPECT_EQ(o.progress.reason.rfind(head, 0), 0u) << o.progress.reason;
  EXPECT_LT(o.progress.consistent, 5);
  EXPECT_NE(o.progress.reason.find("; threshold 0.1 %)"), std::string::npos) << o.progress.reason;

  // The same in periods: 8 of the measured T of about 17 s end it long before 300 s.
  a.experiment.monitor.time_limit_periods = 8.0;
  a.experiment.monitor.time_limit_s = 300.0;
  o = run(shipped(5), a);
  ASSERT_EQ(o.progress.failure, MonitorFailure::kTimeLimit) << o.progress.reason;
  EXPECT_EQ(o.progress.reason.rfind("time limit 8 periods (" + fixed(o.progress.time_limit_s, 1) +
                                        " s at the measured T of ",
                                    0),
            0u)
      << o.progress.reason;
  EXPECT_NEAR(o.progress.time_limit_s, 8.0 * 17.3, 8.0 * 1.0);
  EXPECT_LT(o.progress.elapsed_s, o.progress.time_limit_s + 0.13);
}

// The prediction that sets the expected half-period, against what the shipped plant shows.
TEST(ExperimentExpectation, TruthModelPredictsTheShippedOscillation) {
  SimulatedTrial trial(shipped(1), charlie_autopilot());
  Autopilot& ap = trial.autopilot();
  ASSERT_EQ(ap.apply_gains(ap.active_gains(), {285.51, 1140.4, 0.0, 0.0}), "");
  const Result<PredictedOscillation> e = ap.expected_oscillation(ap.config().experiment);
  ASSERT_TRUE(e.ok()) << e.error();
  std::vector<double> amplitude, period;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const Outcome o = run(shipped(seed), charlie_autopilot());
    ASSERT_TRUE(o.converged) << o.progress.reason;
    amplitude.push_back(o.measurement.amplitude_rad);
    period.push_back(o.measurement.time_high_s + o.measurement.time_low_s);
  }
  std::sort(amplitude.begin(), amplitude.end());
  std::sort(period.begin(), period.end());
  // Measured medians 20.5 deg and 17.3 s; predicted 19.5 deg and 17.1 s.
  EXPECT_NEAR(e->amplitude_rad / amplitude[10], 1.0, 0.08);
  EXPECT_NEAR(e->period_s / period[10], 1.0, 0.03);
}

}  // namespace
}  // namespace helmtune
