// Simulated vessel and self-oscillation monitor.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <initializer_list>
#include <iomanip>
#include <sstream>
#include <string>

#include "helmtune/angles.hpp"
#include "helmtune/autopilot.hpp"
#include "helmtune/oscillation_monitor.hpp"
#include "helmtune/trial.hpp"
#include "helmtune/vessel_sim.hpp"

namespace helmtune {
namespace {

VesselSimConfig quiet_vessel() {
  VesselSimConfig v = charlie_vessel();
  v.truth.bias_torque = 0.0;
  v.wave.torque_std = 0.0;
  v.compass.noise_std_rad = 0.0;
  v.compass.quantisation_rad = 0.0;
  return v;
}

TEST(VesselSim, SteadyTurnRateBalancesRudderTorqueAgainstQuadraticDrag) {
  SimulatedVessel v(quiet_vessel());
  v.command_rudder(deg_to_rad(20.0));
  v.advance(60.0);
  const double torque = 36.0 * deg_to_rad(20.0);
  EXPECT_NEAR(v.true_yaw_rate_rps(), std::sqrt(torque / 1140.4), 1e-9);
  EXPECT_NEAR(v.rudder_rad(), deg_to_rad(20.0), 1e-12);
}

TEST(VesselSim, Rk4MatchesTheClosedFormSpinUp) {
  // From rest with constant torque: r(t) = r_inf tanh(t r_inf k / I).
  VesselSimConfig c = quiet_vessel();
  c.rudder.rate_rps = 1000.0;  // a step on the rudder
  SimulatedVessel fast(c);
  fast.command_rudder(deg_to_rad(20.0));
  fast.advance(1.0 / c.rudder.rate_rps * deg_to_rad(20.0));  // ramp done in 0.35 ms
  const double t0 = fast.time_s();
  fast.advance(3.0);
  const double r_inf = std::sqrt(36.0 * deg_to_rad(20.0) / 1140.4);
  const double expected = r_inf * std::tanh((fast.time_s() - t0) * r_inf * 1140.4 / 285.51);
  EXPECT_NEAR(fast.true_yaw_rate_rps(), expected, 2e-5);
}

TEST(VesselSim, ServoSaturatesAndSlews) {
  SimulatedVessel v(quiet_vessel());
  v.command_rudder(deg_to_rad(80.0));
  v.advance(0.25);
  EXPECT_NEAR(v.rudder_rad(), deg_to_rad(40.0) * 0.25, 1e-12);  // 40 deg/s
  v.advance(5.0);
  EXPECT_NEAR(v.rudder_rad(), deg_to_rad(35.0), 1e-12);
  v.command_rudder(NAN);
  EXPECT_NEAR(v.rudder_command_rad(), deg_to_rad(35.0), 1e-12);
}

TEST(VesselSim, CompassRateDelayQuantisation) {
  VesselSimConfig c = quiet_vessel();
  c.initial_yaw_rate_rps = 0.0;
  c.compass.delay_s = 0.25;
  c.compass.quantisation_rad = deg_to_rad(1.0);
  SimulatedVessel v(c);
  v.command_rudder(deg_to_rad(20.0));
  std::uint64_t seen = v.compass().seq;
  int samples = 0;
  for (int k = 0; k < 80; ++k) {  // 10 s at 8 Hz
    v.advance(0.125);
    if (v.compass().seq != seen) {
      seen = v.compass().seq;
      ++samples;
      const double q = rad_to_deg(v.compass().heading_rad);
      EXPECT_NEAR(q, std::round(q), 1e-9);
    }
  }
  EXPECT_EQ(samples, 20);
  EXPECT_NEAR(v.compass().stamp_s, 10.0, 1e-9);
}

TEST(VesselSim, SameSeedSameTrajectoryOtherSeedNot) {
  auto run = [](std::uint64_t seed) {
    VesselSimConfig c = charlie_vessel();
    c.seed = seed;
    SimulatedVessel v(c);
    v.command_rudder(0.1);
    v.advance(100.0);
    return std::pair{v.true_heading_unwrapped_rad(), v.compass().heading_rad};
  };
  EXPECT_EQ(run(5), run(5));
  EXPECT_NE(run(5).second, run(6).second);
}

TEST(VesselSim, BadConfigNamesTheField) {
  VesselSimConfig c = charlie_vessel();
  c.compass.rate_hz = 0.0;
  try {
    SimulatedVessel v(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("compass.rate_hz"), std::string::npos) << e.what();
  }
}

// Drives the monitor with an ideal relay loop on a sinusoid-like triangle of given amplitude.
TEST(OscillationMonitor, ConvergesOnARegularOscillationAndMeasuresIt) {
  MonitorConfig cfg;
  OscillationMonitor mon(cfg);
  const double xa = 0.2, amp = 0.3, period = 15.0, dt = 0.125;
  // Input e(t) = amp sin(w t); relay switches when |e| crosses xa.
  Relay relay(0.4, xa);
  relay.reset(0.0);
  mon.start(36.0 * 0.4, 0.0, relay.state());
  bool converged = false;
  for (int k = 1; k < 8 * 200 && !converged; ++k) {
    const double e = -amp * std::sin(2 * kPi * k * dt / period);
    relay.update(e);
    mon.update(e, relay.state(), dt, k % 4 == 0);
    converged = mon.progress().phase == MonitorPhase::kConverged;
  }
  ASSERT_TRUE(converged);
  EXPECT_EQ(mon.progress().collected, cfg.required);
  const OscillationMeasurement m = mon.measurement();
  EXPECT_NEAR(m.amplitude_rad, amp, 0.003);
  EXPECT_NEAR(m.offset_rad, 0.0, 0.003);
  EXPECT_NEAR(m.time_high_s + m.time_low_s, period, 0.13);
  EXPECT_GT(m.hysteresis_rad, xa);  // sampled switching is late: x_a* > x_a
  EXPECT_LT(m.hysteresis_rad, xa + 0.07);
}

// Feeds the monitor relay half-periods of given polarity and duration, the input a cosine arc
// from +-x_a through the peak +-amp to -+x_a (the shape a relay loop gives), a compass sample
// every step.
class HalfPeriodFeeder {
 public:
  HalfPeriodFeeder(OscillationMonitor& mon, double amp, double xa, double dt = 0.125)
      : mon_(mon), amp_(amp), xa_(xa), dt_(dt) {}
  void feed(int polarity, double duration_s) {
    const double th0 = -std::acos(xa_ / amp_), th1 = std::acos(-xa_ / amp_);
    const int steps = static_cast<int>(std::lround(duration_s / dt_));
    for (int k = 0; k < steps; ++k) {
      const double th = th0 + (th1 - th0) * k / steps;
      mon_.update(polarity * amp_ * std::cos(th), polarity, dt_);
    }
  }
  // Alternating polarities from +1, one per duration.
  void feed_all(std::initializer_list<double> durations_s) {
    for (double d : durations_s) {
      feed(polarity_, d);
      polarity_ = -polarity_;
    }
  }

 private:
  OscillationMonitor& mon_;
  double amp_, xa_, dt_;
  int polarity_ = 1;
};

TEST(OscillationMonitor, TimeLimitCountsTheCurrentConsistentRun) {
  MonitorConfig cfg;
  cfg.time_limit_s = 60.0;
  cfg.time_limit_periods = 0.0;
  cfg.stall_half_periods = 0.0;
  OscillationMonitor mon(cfg);
  mon.start(10.0, 0.0, 1);
  HalfPeriodFeeder f(mon, 0.3, 0.15);
  // Discarded 3 s, then 10, 5, 5, 5, 5: pair periods 15, 10, 10, 10.
  f.feed_all({3.0, 10.0, 5.0, 5.0, 5.0, 5.0});
  mon.update(0.15, 1, 0.125);  // records the last 5 s half-period
  ASSERT_EQ(mon.progress().phase, MonitorPhase::kCollecting);
  EXPECT_EQ(mon.progress().collected, 4);
  EXPECT_EQ(mon.progress().consistent, 3);
  EXPECT_NEAR(mon.progress().spread_period, 2.5 / 11.25, 1e-12);
  for (int k = 0; k < 8 * 40 && mon.progress().phase == MonitorPhase::kCollecting; ++k) {
    mon.update(0.0, 1, 0.125);
  }
  EXPECT_EQ(mon.progress().failure, MonitorFailure::kTimeLimit);
  EXPECT_NEAR(mon.progress().elapsed_s, 60.125, 1e-9);
  EXPECT_EQ(mon.progress().reason,
            "time limit 60 s reached: 3 of 5 consistent half-period pairs (spread over the last "
            "4: period 22.2 %, amplitude 0.0 %, x_a* 0.0 %; threshold 10.0 %)");

  // Before any pair there is no spread to give.
  OscillationMonitor early(cfg);
  early.start(10.0, 0.0, 1);
  for (int k = 0; k < 8 * 61; ++k) early.update(0.01, 1, 0.125);
  EXPECT_EQ(early.progress().reason,
            "time limit 60 s reached: 0 of 5 consistent half-period pairs (0 recorded, too few "
            "for a spread)");
}

TEST(OscillationMonitor, TimeLimitInPeriodsOfTheMeasuredPeriod) {
  MonitorConfig cfg;
  cfg.time_limit_periods = 4.0;  // the least in force for N = 5: (5 + 1) / 2 + 1
  cfg.stall_half_periods = 0.0;
  OscillationMonitor mon(cfg);
  mon.start(10.0, 0.0, 1);
  EXPECT_DOUBLE_EQ(mon.progress().time_limit_s, 300.0);  // T not known yet
  HalfPeriodFeeder f(mon, 0.3, 0.15);
  // Pair periods alternate 10, 12, 14, 12: never consistent at 10 %.
  for (int k = 0; k < 10 && mon.progress().phase == MonitorPhase::kCollecting; ++k) {
    f.feed_all({5.0, 5.0, 7.0, 7.0});
  }
  const MonitorProgress& p = mon.progress();
  ASSERT_EQ(p.failure, MonitorFailure::kTimeLimit) << p.reason;
  EXPECT_LT(p.time_limit_s, 4.0 * 14.0);
  EXPECT_GT(p.time_limit_s, 4.0 * 10.0);
  EXPECT_GT(p.elapsed_s, p.time_limit_s);
  std::ostringstream head;
  head << std::fixed << std::setprecision(1) << "time limit 4 periods (" << p.time_limit_s
       << " s at the measured T of " << p.time_limit_s / 4.0 << " s) reached: " << p.consistent
       << " of 5 consistent half-period pairs (spread over the last " << p.collected << ": period ";
  EXPECT_EQ(p.reason.rfind(head.str(), 0), 0u) << p.reason << "\n" << head.str();

  // A larger N (from a command) raises the limit to (N + 1) / 2 + 1 periods: 6.5 for N = 10.
  cfg.required = 10;
  OscillationMonitor more(cfg);
  more.start(10.0, 0.0, 1);
  HalfPeriodFeeder g(more, 0.3, 0.15);
  for (int k = 0; k < 10 && more.progress().phase == MonitorPhase::kCollecting; ++k) {
    g.feed_all({5.0, 5.0, 7.0, 7.0});
  }
  ASSERT_EQ(more.progress().failure, MonitorFailure::kTimeLimit) << more.progress().reason;
  EXPECT_EQ(more.progress().reason.rfind("time limit 6.5 periods (", 0), 0u)
      << more.progress().reason;
  EXPECT_GT(more.progress().time_limit_s, 6.5 * 10.0);
}

TEST(OscillationMonitor, NoSwitchWithinThreeExpectedHalfPeriodsEndsIt) {
  MonitorConfig cfg;
  OscillationMonitor mon(cfg);
  mon.start(15.71, 0.0, 1, 7.5);
  EXPECT_DOUBLE_EQ(mon.progress().expected_half_period_s, 7.5);
  int steps = 0;
  while (mon.progress().phase == MonitorPhase::kCollecting && steps < 8 * 60) {
    mon.update(deg_to_rad(20.0), 1, 0.125);  // the relay pushes, the heading does not come
    ++steps;
  }
  EXPECT_EQ(mon.progress().failure, MonitorFailure::kStalled);
  EXPECT_EQ(steps, 181);  // 22.5 s is not yet more than 3 x 7.5 s
  EXPECT_EQ(mon.progress().reason,
            "no relay switch for 22.6 s (3 x the expected half-period of 7.5 s): the relay "
            "torque C = 15.71 V rad is too weak against the disturbance; heading error 20.0 deg");

  // Between switches it measures against the longer of the prediction and the half-periods
  // of the same polarity already measured.
  OscillationMonitor later(cfg);
  later.start(15.71, 0.0, 1, 3.0);
  HalfPeriodFeeder f(later, 0.3, 0.15);
  f.feed_all({2.0, 8.0, 8.0, 8.0, 8.0});  // halves of 8 s: then 3 x 8 = 24 s allowed
  f.feed(-1, 23.5);
  EXPECT_EQ(later.progress().phase, MonitorPhase::kCollecting) << later.progress().reason;
  f.feed(-1, 1.0);
  EXPECT_EQ(later.progress().failure, MonitorFailure::kStalled);
  EXPECT_NE(later.progress().reason.find(
                "no relay switch for 24.1 s (3 x the expected half-period of 8.0 s)"),
            std::string::npos)
      << later.progress().reason;

  // No expectation given: no such check.
  OscillationMonitor off(cfg);
  off.start(15.71, 0.0, 1);
  for (int k = 0; k < 8 * 301; ++k) off.update(deg_to_rad(20.0), 1, 0.125);
  EXPECT_EQ(off.progress().failure, MonitorFailure::kTimeLimit);
}

TEST(OscillationMonitor, LopsidedOscillationEndsAtTheFirstPair) {
  MonitorConfig cfg;
  OscillationMonitor mon(cfg);
  mon.start(15.71, 0.0, 1);
  HalfPeriodFeeder f(mon, 0.3, 0.15);
  f.feed_all({2.0, 10.0, 3.0});
  EXPECT_EQ(mon.progress().phase, MonitorPhase::kCollecting);  // one half-period so far
  f.feed(-1, 0.125);  // the switch that records the 3 s high half: the first pair
  EXPECT_EQ(mon.progress().failure, MonitorFailure::kLopsided);
  EXPECT_EQ(mon.progress().consistent, 1);
  EXPECT_EQ(mon.progress().reason,
            "oscillation too lopsided to identify: T_L / T_H = 3.33 (T_H 3.0 s, T_L 10.0 s) "
            "over the last half-period pair, above the limit of 3: the disturbance is too "
            "strong for the relay torque C = 15.71 V rad");
  // Over a consistent run: periods of 8 and 8.25 s while T_L / T_H grows; over the run it
  // is 1.67, 1.71, 1.78, 1.83, then 1.91 beyond the limit of 1.85.
  MonitorConfig tight;
  tight.max_time_ratio = 1.85;
  OscillationMonitor run(tight);
  run.start(15.71, 0.0, 1);
  HalfPeriodFeeder h(run, 0.3, 0.15);
  h.feed_all({2.0, 5.0, 3.0, 5.25, 2.75, 5.5});
  EXPECT_EQ(run.progress().phase, MonitorPhase::kCollecting) << run.progress().reason;
  EXPECT_EQ(run.progress().consistent, 3);
  h.feed_all({2.5});
  h.feed(-1, 0.125);
  EXPECT_EQ(run.progress().failure, MonitorFailure::kLopsided);
  EXPECT_EQ(run.progress().reason,
            "oscillation too lopsided to identify: T_L / T_H = 1.91 (T_H 2.8 s, T_L 5.2 s) "
            "over the last 5 consistent half-period pairs, above the limit of 1.85: the "
            "disturbance is too strong for the relay torque C = 15.71 V rad");
  // A ratio within the limit converges.
  OscillationMonitor even(cfg);
  even.start(15.71, 0.0, 1);
  HalfPeriodFeeder g(even, 0.3, 0.15);
  for (int k = 0; k < 4; ++k) g.feed_all({4.0, 11.0});
  EXPECT_EQ(even.progress().phase, MonitorPhase::kConverged) << even.progress().reason;
}

TEST(OscillationMonitor, BiasTorqueBeyondItsFractionOfCEndsIt) {
  MonitorConfig cfg;
  cfg.max_time_ratio = 0.0;  // off, to reach the bias test
  OscillationMonitor mon(cfg);
  mon.start(15.71, 0.0, 1);
  HalfPeriodFeeder f(mon, 0.3, 0.15);
  f.feed_all({2.0, 30.0, 2.0});
  f.feed(-1, 0.125);
  const MonitorProgress& p = mon.progress();
  ASSERT_EQ(p.failure, MonitorFailure::kLopsided) << p.reason;
  const OscillationMeasurement m = mon.measurement(1);
  const Result<IdentifiedParameters> id = identify(m);
  ASSERT_TRUE(id.ok()) << id.error();
  EXPECT_NEAR(id->bias_torque_eq4, 15.71 * 28.0 / 32.0, 1e-9);  // eq. (4): 0.875 C
  EXPECT_GT(std::abs(id->bias_torque), 0.8 * 15.71);
  std::ostringstream want;
  want << std::fixed << std::setprecision(2) << "bias torque too large: tau* = " << id->bias_torque
       << " V rad (eq. 4 with the drag balance) over the last half-period pair is "
       << std::setprecision(0) << 100.0 * std::abs(id->bias_torque) / 15.71
       << " % of the relay torque C = 15.71 V rad, above the limit of 80 %";
  EXPECT_EQ(p.reason, want.str());
}

TEST(OscillationMonitor, GivesUpOnTimeLimitAndSafetyBandWithAReason) {
  MonitorConfig cfg;
  cfg.time_limit_s = 10.0;
  OscillationMonitor mon(cfg);
  mon.start(10.0, 0.0, 1);
  for (int k = 0; k < 100; ++k) mon.update(0.01, 1, 0.125);
  EXPECT_EQ(mon.progress().phase, MonitorPhase::kFailed);
  EXPECT_EQ(mon.progress().failure, MonitorFailure::kTimeLimit);
  EXPECT_NE(mon.progress().reason.find("time limit 10 s reached"), std::string::npos);

  OscillationMonitor band(MonitorConfig{});
  band.start(10.0, 0.0, 1);
  band.update(deg_to_rad(61.0), 1, 0.125);
  EXPECT_EQ(band.progress().failure, MonitorFailure::kSafetyBand);
  EXPECT_NE(band.progress().reason.find("safety band"), std::string::npos);
}

TEST(OscillationMonitor, RejectsBadConfig) {
  MonitorConfig cfg;
  cfg.required = 1;
  EXPECT_THROW(OscillationMonitor{cfg}, std::invalid_argument);
  cfg = {};
  cfg.max_relative_spread = 0.0;
  EXPECT_THROW(OscillationMonitor{cfg}, std::invalid_argument);
  const auto message = [](const std::function<void(MonitorConfig&)>& edit) {
    MonitorConfig c;
    edit(c);
    try {
      c.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message([](MonitorConfig& c) { c.time_limit_periods = 0.5; }),
            "experiment: time_limit_periods must be 0 (off) or in [1, 100], got 0.5");
  EXPECT_EQ(message([](MonitorConfig& c) { c.stall_half_periods = 1.0; }),
            "experiment: stall_half_periods must be 0 (off) or in (1, 100], got 1");
  EXPECT_EQ(message([](MonitorConfig& c) { c.max_time_ratio = NAN; }),
            "experiment: max_time_ratio must be 0 (off) or in (1, 100], got nan");
  EXPECT_EQ(message([](MonitorConfig& c) { c.max_bias_fraction = 0.0; }),
            "experiment: max_bias_fraction must be in (0, 1], got 0");
  EXPECT_EQ(message([](MonitorConfig& c) {
              c.time_limit_periods = 0.0;
              c.stall_half_periods = 0.0;
              c.max_time_ratio = 0.0;
              c.max_bias_fraction = 1.0;
            }),
            "");
}

// Autopilot modes and safety, on the simulated vessel.
TEST(AutopilotModes, CompassLossGoesToFailsafeAndAbortsTheExperiment) {
  VesselSimConfig vc = charlie_vessel();
  AutopilotConfig ac = charlie_autopilot();
  SimulatedVessel vessel(vc);
  Autopilot ap(ac);
  ap.step(0.0, vessel.compass());
  ASSERT_EQ(ap.set_heading(0.5), "");
  for (double t = 0.0; t < 20.0; t += 0.125) {
    vessel.advance(0.125);
    vessel.command_rudder(ap.step(vessel.time_s(), vessel.compass()));
  }
  ASSERT_EQ(ap.start_experiment(ac.experiment), "");
  EXPECT_EQ(ap.mode(), Mode::kSelfOscillation);
  const CompassSample frozen = vessel.compass();  // the compass dies
  double rudder = 1.0;
  for (int k = 0; k < 8 * 3; ++k) {
    vessel.advance(0.125);
    rudder = ap.step(vessel.time_s(), frozen);
  }
  EXPECT_EQ(ap.mode(), Mode::kFailsafe);
  EXPECT_DOUBLE_EQ(rudder, 0.0);
  EXPECT_EQ(ap.experiment_progress().phase, MonitorPhase::kFailed);
  EXPECT_NE(ap.experiment_progress().reason.find("compass stale"), std::string::npos);
  // Commands that need a heading are refused and change nothing.
  EXPECT_NE(ap.set_heading(0.2), "");
  EXPECT_NE(ap.start_experiment(ac.experiment), "");
  EXPECT_EQ(ap.mode(), Mode::kFailsafe);
}

// A non-finite estimate (here from an absurd but finite propeller reading that overflows
// the Kalman filter's torque) centres the rudder and says why, instead of holding the last.
TEST(AutopilotModes, NonFiniteEstimateGoesToFailsafeWithTheRudderCentred) {
  SimulatedTrial trial(charlie_vessel(), charlie_autopilot());
  Autopilot& ap = trial.autopilot();
  trial.run_for(1.0);
  ASSERT_EQ(ap.set_heading(1.0), "");
  trial.run_for(2.0);
  ASSERT_NE(ap.telemetry().rudder_cmd_rad, 0.0);
  ASSERT_EQ(ap.set_propeller_n2(1e308), "");
  trial.run_for(0.5);
  EXPECT_EQ(ap.mode(), Mode::kFailsafe);
  EXPECT_DOUBLE_EQ(ap.telemetry().rudder_cmd_rad, 0.0);
  bool said = false;
  for (const AutopilotEvent& e : ap.take_events()) {
    said = said || (e.text.find("non-finite KF estimate") != std::string::npos &&
                    e.severity == AutopilotEvent::Severity::kError);
  }
  EXPECT_TRUE(said);
  // The filter starts again from the next samples: with a sane propeller the heading can be
  // held again.
  ASSERT_EQ(ap.set_propeller_n2(36.0), "");
  trial.run_for(2.0);
  EXPECT_TRUE(std::isfinite(ap.telemetry().yaw_rate_rps));
  EXPECT_EQ(ap.set_heading(1.0), "");
  EXPECT_EQ(ap.mode(), Mode::kHeadingHold);
}

// A clock that steps back or stalls gives a zero step, never the stale rudder; the safe stop
// needs no clock at all.
TEST(AutopilotModes, ClockSteppingBackNeverHoldsAStaleRudderAndStopCentres) {
  Autopilot ap(charlie_autopilot());
  CompassSample c;
  c.heading_rad = 0.5;
  c.stamp_s = 10.0;
  c.seq = 1;
  ap.step(10.0, c);
  ASSERT_EQ(ap.set_manual(deg_to_rad(20.0)), "");
  EXPECT_DOUBLE_EQ(ap.step(10.125, c), deg_to_rad(20.0));
  ASSERT_EQ(ap.set_idle(), "");
  EXPECT_DOUBLE_EQ(ap.step(10.125 - 1e-13, c), 0.0);  // slightly "earlier": still applied
  ASSERT_EQ(ap.set_manual(deg_to_rad(-25.0)), "");
  EXPECT_DOUBLE_EQ(ap.step(5.0, c), deg_to_rad(-25.0));
  EXPECT_DOUBLE_EQ(ap.telemetry().time_s, 10.125);  // time never runs backwards
  EXPECT_DOUBLE_EQ(ap.safe_stop("stopped"), 0.0);
  EXPECT_EQ(ap.mode(), Mode::kIdle);
  EXPECT_DOUBLE_EQ(ap.telemetry().rudder_cmd_rad, 0.0);
  EXPECT_EQ(ap.telemetry().mode, Mode::kIdle);
}

TEST(AutopilotModes, PropellerChangeDuringAnExperimentAbortsIt) {
  SimulatedTrial trial(charlie_vessel(), charlie_autopilot());
  Autopilot& ap = trial.autopilot();
  trial.run_for(1.0);
  ASSERT_EQ(ap.set_heading(0.3), "");
  EXPECT_NE(ap.set_propeller_n2(-1.0), "");
  EXPECT_DOUBLE_EQ(ap.config().propeller_n2, 36.0);
  ASSERT_EQ(ap.start_experiment(ap.config().experiment), "");
  ASSERT_EQ(ap.set_propeller_n2(36.5), "");  // 1.4 %: carries on
  EXPECT_EQ(ap.mode(), Mode::kSelfOscillation);
  ASSERT_EQ(ap.set_propeller_n2(30.0), "");  // 18 %
  EXPECT_EQ(ap.mode(), Mode::kHeadingHold);
  EXPECT_NE(ap.experiment_progress().reason.find("propeller changed"), std::string::npos)
      << ap.experiment_progress().reason;
  EXPECT_DOUBLE_EQ(ap.config().propeller_n2, 30.0);
}

TEST(AutopilotModes, ExperimentIsRefusedWhileTheHeadingIsFarFromTheReference) {
  SimulatedTrial trial(charlie_vessel(), charlie_autopilot());
  Autopilot& ap = trial.autopilot();
  trial.run_for(1.0);
  ASSERT_EQ(ap.set_heading(deg_to_rad(90.0)), "");  // from 0 deg: 90 deg to go
  trial.run_for(1.0);
  const std::string why = ap.start_experiment(ap.config().experiment);
  EXPECT_NE(why.find("let the heading settle"), std::string::npos) << why;
  EXPECT_EQ(ap.mode(), Mode::kHeadingHold);
  EXPECT_EQ(ap.experiment_id(), 0u);
  EXPECT_EQ(ap.experiment_progress().phase, MonitorPhase::kIdle);
  trial.run_for(40.0);
  EXPECT_EQ(ap.start_experiment(ap.config().experiment), "");
}

TEST(AutopilotModes, RefusalsChangeNothing) {
  SimulatedTrial trial(charlie_vessel(), charlie_autopilot());
  Autopilot& ap = trial.autopilot();
  trial.run_for(1.0);
  EXPECT_EQ(ap.mode(), Mode::kIdle);
  EXPECT_NE(ap.set_manual(deg_to_rad(50.0)), "");
  EXPECT_NE(ap.set_heading(NAN), "");
  EXPECT_NE(ap.abort_experiment("x"), "");
  EXPECT_EQ(ap.mode(), Mode::kIdle);
  ExperimentParams bad = ap.config().experiment;
  bad.relay_rudder_rad = deg_to_rad(40.0);  // beyond the 35 deg limit
  const std::string why = ap.start_experiment(bad);
  EXPECT_NE(why.find("relay_rudder"), std::string::npos) << why;
  EXPECT_EQ(ap.mode(), Mode::kIdle);
  EXPECT_EQ(ap.experiment_id(), 0u);
  ASSERT_EQ(ap.set_manual(deg_to_rad(10.0)), "");
  trial.run_for(1.0);
  EXPECT_NEAR(ap.telemetry().rudder_cmd_rad, deg_to_rad(10.0), 1e-12);
  ASSERT_EQ(ap.start_experiment(ap.config().experiment), "");
  EXPECT_NE(ap.start_experiment(ap.config().experiment), "");
  EXPECT_NE(ap.apply_gains(ap.active_gains(), ap.active_model()), "");
  ASSERT_EQ(ap.set_idle(), "");
  EXPECT_EQ(ap.experiment_progress().failure, MonitorFailure::kAborted);
  trial.run_for(0.5);
  EXPECT_DOUBLE_EQ(ap.telemetry().rudder_cmd_rad, 0.0);
}

}  // namespace
}  // namespace helmtune
