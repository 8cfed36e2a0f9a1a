// The method end to end on the simulated vessel: Table 1 row 4 as truth, 7 % bias torque,
// 2 Hz compass with 0.5 deg noise. Experiment -> identification -> design -> approval ->
// 30 deg heading step, with both yaw-rate estimators.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "helmtune/analysis.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/trial.hpp"

namespace helmtune {
namespace {

VesselSimConfig test_vessel(std::uint64_t seed) {
  VesselSimConfig v = charlie_vessel();
  v.seed = seed;
  v.wave.torque_std = 0.0;
  v.rudder.rate_rps = deg_to_rad(1000.0);  // the servo is not in the paper's model
  return v;
}

struct ExperimentOutcome {
  bool converged = false;
  double elapsed_s = 0.0;
  Proposal proposal;
};

ExperimentOutcome run_experiment(SimulatedTrial& trial) {
  Autopilot& ap = trial.autopilot();
  trial.run_for(1.0);
  EXPECT_EQ(ap.set_heading(deg_to_rad(90.0)), "");
  trial.run_for(30.0);
  EXPECT_EQ(ap.start_experiment(ap.config().experiment), "");
  trial.run_until([&] { return ap.mode() != Mode::kSelfOscillation; }, 400.0);
  ExperimentOutcome out;
  out.elapsed_s = ap.experiment_progress().elapsed_s;
  auto p = ap.take_proposal();
  out.converged = p.has_value();
  if (p) out.proposal = *p;
  return out;
}

class ClosedLoopSeeds : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(ClosedLoopSeeds, ExperimentIdentifiesTheVesselWithinBounds) {
  const VesselSimConfig vessel = test_vessel(GetParam());
  SimulatedTrial trial(vessel, charlie_autopilot());
  const ExperimentOutcome out = run_experiment(trial);
  ASSERT_TRUE(out.converged) << trial.autopilot().experiment_progress().reason;
  EXPECT_LT(out.elapsed_s, 120.0);
  const IdentifiedParameters& id = out.proposal.identified;
  EXPECT_NEAR(id.inertia / vessel.truth.inertia, 1.0, 0.10);
  EXPECT_NEAR(id.quadratic_drag / vessel.truth.quadratic_drag, 1.0, 0.10);
  const double relay_torque = out.proposal.measurement.relay_torque;
  EXPECT_NEAR(relay_torque, 36.0 * deg_to_rad(25.0), 1e-12);
  EXPECT_NEAR(id.bias_torque, vessel.truth.bias_torque, 0.02 * relay_torque);
  // Back in heading hold on the *old* gains until an approval.
  EXPECT_EQ(trial.autopilot().mode(), Mode::kHeadingHold);
  EXPECT_DOUBLE_EQ(trial.autopilot().active_gains().k_i, charlie_autopilot().initial_gains.k_i);
}

struct StepRecord {
  StepMetrics metrics;
  std::vector<double> rudder;
};

StepRecord heading_step(SimulatedTrial& trial, double step_rad, double duration_s) {
  Autopilot& ap = trial.autopilot();
  const double from = ap.telemetry().reference_rad;
  trial.clear_record();
  trial.set_recording(true);
  EXPECT_EQ(ap.set_heading(from + step_rad), "");
  trial.run_for(duration_s);
  trial.set_recording(false);
  std::vector<double> t, y;
  StepRecord out;
  const TrialSample& first = trial.record().front();
  // True heading relative to the old reference, unwrapped.
  const double offset = heading_error(first.true_heading_rad, from) - first.true_heading_rad;
  for (const TrialSample& s : trial.record()) {
    t.push_back(s.t_s - first.t_s);
    y.push_back(s.true_heading_rad + offset);
    out.rudder.push_back(s.rudder_cmd_rad);
  }
  // The figures are of the manoeuvre, not of the 2 Hz jitter that compass noise puts on
  // the heading: a centred 2 s moving average first (zero phase, keeps the 15 s lobe).
  out.metrics = step_metrics(t, centred_moving_average(y, 17), 0.0, step_rad);
  return out;
}

struct TunedTrialFigures {
  StepMetrics eb, kf;
  double gm_first_max_s = 0.0;
  double psd_upper_eb = 0.0, psd_upper_kf = 0.0;
};

// Experiment, approval, then per estimator: settle, 30 deg step, 256 s of steady hold whose
// rudder goes through Fig. 8's high-pass and Welch PSD.
TunedTrialFigures tuned_trial(std::uint64_t seed) {
  SimulatedTrial trial(test_vessel(seed), charlie_autopilot());
  const ExperimentOutcome out = run_experiment(trial);
  TunedTrialFigures f;
  if (!out.converged) {
    ADD_FAILURE() << "seed " << seed << ": no proposal";
    return f;
  }
  Autopilot& ap = trial.autopilot();
  EXPECT_EQ(ap.apply_gains(out.proposal.gains, out.proposal.identified.model()), "");
  f.gm_first_max_s = out.proposal.predicted.first_maximum_s;
  const auto hp = butterworth_highpass(8, 0.75 * kPi);
  for (EstimatorKind kind : {EstimatorKind::kEulerBackward, EstimatorKind::kKalman}) {
    EXPECT_EQ(ap.set_estimator(kind), "");
    trial.run_for(40.0);
    const StepRecord step = heading_step(trial, deg_to_rad(30.0), 90.0);
    trial.clear_record();
    trial.set_recording(true);
    trial.run_for(256.0);
    trial.set_recording(false);
    std::vector<double> rudder_deg;
    for (const TrialSample& s : trial.record()) rudder_deg.push_back(rad_to_deg(s.rudder_cmd_rad));
    const Psd psd = welch_psd(filter(hp, rudder_deg), 8.0, 128);
    const double upper = band_mean(psd, 2.0, 4.0);  // upper half-band: fs/4 .. fs/2
    if (kind == EstimatorKind::kKalman) {
      f.kf = step.metrics;
      f.psd_upper_kf = upper;
    } else {
      f.eb = step.metrics;
      f.psd_upper_eb = upper;
    }
  }
  return f;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// A single noisy step is a noisy figure (0.5 deg compass noise moves a 30 deg step's peak by
// about 1 %), so the step figures are judged on the median of six seeded trials; each trial
// must still be sane, and in each one the KF must quiet the rudder.
TEST(ClosedLoop, TunedStepMatchesTheBesselModelAndKalmanQuietsTheRudder) {
  std::vector<double> overshoot_kf, first_max_ratio_kf, overshoot_eb, first_max_ratio_eb;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const TunedTrialFigures f = tuned_trial(seed);
    EXPECT_NEAR(f.gm_first_max_s, 14.7, 0.3);
    EXPECT_TRUE(f.kf.crossed_target);
    EXPECT_LT(f.kf.overshoot, 0.05);
    EXPECT_LT(f.psd_upper_kf, 0.1 * f.psd_upper_eb);
    overshoot_kf.push_back(f.kf.overshoot);
    first_max_ratio_kf.push_back(f.kf.first_maximum_s / f.gm_first_max_s);
    overshoot_eb.push_back(f.eb.overshoot);
    first_max_ratio_eb.push_back(f.eb.first_maximum_s / f.gm_first_max_s);
  }
  EXPECT_LT(median(overshoot_kf), 0.03);
  EXPECT_NEAR(median(first_max_ratio_kf), 1.0, 0.15);
  EXPECT_LT(median(overshoot_eb), 0.04);
  EXPECT_NEAR(median(first_max_ratio_eb), 1.0, 0.20);
  RecordProperty("median_overshoot_kf", std::to_string(median(overshoot_kf)));
  RecordProperty("median_overshoot_eb", std::to_string(median(overshoot_eb)));
  std::printf("median overshoot KF %.2f %% EB %.2f %%; first max / G_m KF %.3f EB %.3f\n",
              100 * median(overshoot_kf), 100 * median(overshoot_eb), median(first_max_ratio_kf),
              median(first_max_ratio_eb));
}

INSTANTIATE_TEST_SUITE_P(Seeds, ClosedLoopSeeds, ::testing::Values(1, 2, 3, 4, 5, 6));

}  // namespace
}  // namespace helmtune
