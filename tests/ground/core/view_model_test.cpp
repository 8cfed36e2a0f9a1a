// The ground station's view-model: figures, keys, confirmations and acks, without a terminal.
#include "helmtune/ground/view_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace helmtune::ground {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

Telemetry make_telemetry(double heading_deg, double reference_deg, std::uint32_t seq,
                         Mode mode = Mode::kHeadingHold) {
  Telemetry t;
  t.mode = mode;
  t.heading_rad = heading_deg * kDeg;
  t.reference_rad = reference_deg * kDeg;
  t.rudder_max_rad = 35.0 * kDeg;
  t.seq = seq;
  return t;
}

StepPrediction nominal_step() {
  StepPrediction step;
  step.stable = true;
  step.nominal = true;
  step.overshoot = 0.0075;
  step.first_max_s = 14.7;
  step.settling_s = 20.1;
  step.first_max_ratio = 1.0;
  return step;
}

Proposal make_proposal(std::uint32_t id, ProposalState state = ProposalState::kPending) {
  Proposal p;
  p.proposal_id = id;
  p.experiment_id = 7;
  p.gains = {2.0, 30.0, 150.0, 1100.0, 0.2, 5.0};
  p.state = state;
  p.predicted_kf = p.predicted_eb = nominal_step();
  return p;
}

ParameterEstimate exact(double v) { return {v, 0.0, v, v}; }

// The three estimates of the shipped boat's experiment (I_r 285.51, k_rr 1140.4, tau* 1.0996),
// gains from the refined one, the fit passed, G_m's nominal step for both estimators.
Proposal make_model_proposal(std::uint32_t id, ModelMethod method = ModelMethod::kRefined) {
  Proposal p = make_proposal(id);
  p.method = method;
  p.omega_rps = 0.5342;
  p.design_frequency_rps = 0.45;
  ModelEstimate& paper = p.estimates[0];
  paper.available = true;
  paper.inertia = exact(345.4);
  paper.quadratic_drag = exact(790.2);
  paper.linear_drag = exact(0.0);
  paper.bias_torque = exact(1.0996);
  paper.designable = true;
  paper.gains = {22.1, 121.3, 260.4, 790.2, 1.2, 1.0996};
  ModelEstimate& corrected = p.estimates[1];
  corrected.available = true;
  corrected.inertia = exact(271.3);
  corrected.quadratic_drag = exact(1120.7);
  corrected.linear_drag = exact(0.0);
  corrected.bias_torque = exact(1.09);
  corrected.designable = true;
  corrected.gains = {17.4, 95.2, 205.1, 1120.7, 1.2, 1.09};
  ModelEstimate& refined = p.estimates[2];
  refined.available = true;
  refined.has_intervals = true;
  refined.inertia = {285.51, 2.4, 281.2, 290.7};
  refined.quadratic_drag = {1140.4, 61.0, 1020.3, 1260.2};
  refined.linear_drag = exact(0.0);
  refined.bias_torque = {1.0996, 0.025, 1.049, 1.151};
  refined.designable = true;
  refined.gains = {18.3, 100.4, 219.9, 1140.4, 1.2, 1.0996};
  p.gains = p.estimate(method).gains;
  p.fit.samples = 1200;
  p.fit.nrmse = 0.0612;
  p.fit.residuals_white = true;
  p.fit.effective_samples = 812.4;
  p.fit.iterations = 9;
  return p;
}

ActiveGains make_active(std::uint32_t source = 0) {
  ActiveGains g;
  g.gains = {1.0, 40.0, 100.0, 0.0, 0.1, 4.0};
  g.source_proposal_id = source;
  return g;
}

bool has_event(const Screen& s, const std::string& text) {
  return std::any_of(s.events.begin(), s.events.end(),
                     [&](const Event& e) { return e.text.find(text) != std::string::npos; });
}

const Event* find_event(const Screen& s, const std::string& text) {
  for (const Event& e : s.events) {
    if (e.text.find(text) != std::string::npos) return &e;
  }
  return nullptr;
}

std::vector<CommandOut> type(ViewModel& vm, const std::string& keys, double now_s = 1.0) {
  std::vector<CommandOut> out;
  for (char c : keys) {
    for (CommandOut& cmd : vm.on_key(c, now_s)) out.push_back(cmd);
  }
  return out;
}

// One vehicle "usv1" in heading hold, with active gains.
class ViewModelTest : public ::testing::Test {
 protected:
  ViewModelTest() : vm_(ViewModelConfig{}) {
    vm_.on_telemetry("usv1", make_telemetry(90.0, 90.0, 1), 0.0);
    vm_.on_active_gains("usv1", make_active(), 0.0);
  }
  ViewModel vm_;
};

// ---- Header ------------------------------------------------------------------------------

TEST(ViewModelHeader, NoDataBeforeTelemetry) {
  ViewModel vm(ViewModelConfig{});
  const Screen s = vm.screen(5.0);
  EXPECT_EQ(s.vehicle_id, "");
  EXPECT_EQ(s.mode, "NO DATA");
  EXPECT_EQ(s.link, LinkState::kNoData);
  EXPECT_EQ(s.mode_severity, Severity::kNormal);
  EXPECT_FALSE(s.have_telemetry);
  EXPECT_FALSE(s.have_identification);
  EXPECT_FALSE(s.proposal.has_value());
  ASSERT_EQ(s.gains.size(), 6U);
  EXPECT_NE(s.footer.find("a approve"), std::string::npos);
  EXPECT_NE(s.footer.find("? help"), std::string::npos);
}

TEST(ViewModelHeader, FirstVehicleBecomesCurrent) {
  ViewModel vm(ViewModelConfig{});
  vm.on_telemetry("usv1", make_telemetry(10.0, 10.0, 1), 0.0);
  vm.on_telemetry("usv2", make_telemetry(20.0, 20.0, 1), 0.0);
  EXPECT_EQ(vm.current_vehicle(), "usv1");
  const Screen s = vm.screen(0.1);
  EXPECT_EQ(s.vehicle_id, "usv1");
  EXPECT_DOUBLE_EQ(s.heading_deg, 10.0);
  ASSERT_EQ(s.vehicles.size(), 2U);
}

TEST(ViewModelHeader, ModeTextAndSeverity) {
  const std::pair<Mode, std::pair<const char*, Severity>> cases[] = {
      {Mode::kIdle, {"IDLE", Severity::kNormal}},
      {Mode::kManual, {"MANUAL", Severity::kNormal}},
      {Mode::kHeadingHold, {"HEADING_HOLD", Severity::kGood}},
      {Mode::kSelfOscillation, {"SELF_OSCILLATION", Severity::kWarning}},
      {Mode::kFailsafe, {"FAILSAFE", Severity::kAlarm}},
  };
  for (const auto& [mode, expected] : cases) {
    ViewModel vm(ViewModelConfig{});
    vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 1, mode), 0.0);
    const Screen s = vm.screen(0.1);
    EXPECT_EQ(s.mode, expected.first);
    EXPECT_EQ(s.mode_severity, expected.second) << expected.first;
  }
}

TEST(ViewModelHeader, LinkStatesAtGivenAges) {
  ViewModelConfig config;
  config.stale_after_s = 0.5;
  config.lost_after_s = 3.0;
  ViewModel vm(config);
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 1), 10.0);

  Screen s = vm.screen(10.2);
  EXPECT_EQ(s.link, LinkState::kOk);
  EXPECT_EQ(s.link_severity, Severity::kGood);
  EXPECT_NEAR(s.link_age_s, 0.2, 1e-12);

  s = vm.screen(11.0);
  EXPECT_EQ(s.link, LinkState::kStale);
  EXPECT_EQ(s.link_severity, Severity::kWarning);
  EXPECT_EQ(s.mode_severity, Severity::kGood);

  s = vm.screen(13.5);
  EXPECT_EQ(s.link, LinkState::kLost);
  EXPECT_EQ(s.link_severity, Severity::kAlarm);
  EXPECT_EQ(s.mode_severity, Severity::kAlarm);  // the last mode is no longer trustworthy
  EXPECT_NEAR(s.link_age_s, 3.5, 1e-12);
  ASSERT_EQ(s.vehicles.size(), 1U);
  EXPECT_EQ(s.vehicles[0].link, LinkState::kLost);
  EXPECT_NEAR(s.vehicles[0].age_s, 3.5, 1e-12);
}

TEST(ViewModelHeader, LossPercentFromSeqGap) {
  ViewModel vm(ViewModelConfig{});
  double t = 0.0;
  for (std::uint32_t seq = 0; seq < 100; ++seq, t += 0.125) {
    if (seq >= 50 && seq < 55) continue;  // 5 of the 100 expected samples lost
    vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, seq), t);
  }
  EXPECT_NEAR(vm.screen(t).loss_percent, 5.0, 1e-12);
  for (std::uint32_t seq = 100; seq < 105; ++seq, t += 0.125) {
    vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, seq), t);
  }
  EXPECT_NEAR(vm.screen(t).loss_percent, 5.0, 1e-12);  // 5..104: the gap is still inside
  for (std::uint32_t seq = 105; seq < 160; ++seq, t += 0.125) {
    vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, seq), t);
  }
  EXPECT_NEAR(vm.screen(t).loss_percent, 0.0, 1e-12);  // the gap left the window
}

TEST(ViewModelHeader, LossBookkeepingResetsWhenSeqGoesBack) {
  ViewModel vm(ViewModelConfig{});
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 500), 0.0);
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 510), 0.1);   // 9 lost
  EXPECT_NEAR(vm.screen(0.1).loss_percent, 900.0 / 11.0, 1e-9);  // 9 of 11 expected
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 0), 0.2);     // the agent restarted
  const Screen s = vm.screen(0.2);
  EXPECT_NEAR(s.loss_percent, 0.0, 1e-12);
  EXPECT_TRUE(has_event(s, "went back"));
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 2), 0.3);
  EXPECT_NEAR(vm.screen(0.3).loss_percent, 100.0 / 3.0, 1e-9);
}

TEST(ViewModelHeader, RecordingAndReplayFlags) {
  ViewModelConfig config;
  config.recording = true;
  const Screen s = ViewModel(config).screen(0.0);
  EXPECT_TRUE(s.recording);
  EXPECT_FALSE(s.replay);
}

// ---- Heading, rudder, relay --------------------------------------------------------------

TEST(ViewModelHeading, ErrorIsWrappedSigned) {
  ViewModel vm(ViewModelConfig{});
  vm.on_telemetry("usv1", make_telemetry(359.5, 0.5, 1), 0.0);
  Screen s = vm.screen(0.0);
  EXPECT_NEAR(s.heading_deg, 359.5, 1e-9);
  EXPECT_NEAR(s.reference_deg, 0.5, 1e-9);
  EXPECT_NEAR(s.error_deg, 1.0, 1e-9);

  vm.on_telemetry("usv1", make_telemetry(0.5, 359.5, 2), 0.1);
  s = vm.screen(0.1);
  EXPECT_NEAR(s.error_deg, -1.0, 1e-9);
}

TEST(ViewModelHeading, HeadingShownInZeroTo360) {
  ViewModel vm(ViewModelConfig{});
  vm.on_telemetry("usv1", make_telemetry(-10.0, 370.0, 1), 0.0);
  const Screen s = vm.screen(0.0);
  EXPECT_NEAR(s.heading_deg, 350.0, 1e-9);
  EXPECT_NEAR(s.reference_deg, 10.0, 1e-9);
  EXPECT_NEAR(s.error_deg, 20.0, 1e-9);
}

TEST(ViewModelHeading, DegreeConversions) {
  ViewModel vm(ViewModelConfig{});
  Telemetry t = make_telemetry(45.0, 50.0, 1, Mode::kSelfOscillation);
  t.yaw_rate_rps = 0.1;
  t.rudder_cmd_rad = -0.25;
  t.rudder_max_rad = 35.0 * kDeg;
  t.relay = RelayState::kHigh;
  t.relay_output_rad = 25.0 * kDeg;
  t.relay_input_rad = -2.0 * kDeg;
  t.relay_hysteresis_rad = 10.0 * kDeg;
  t.estimator = Estimator::kEulerBackward;
  t.compass_age_s = 0.3;
  vm.on_telemetry("usv1", t, 0.0);
  Screen s = vm.screen(0.0);
  EXPECT_TRUE(s.have_telemetry);
  EXPECT_NEAR(s.yaw_rate_dps, 0.1 * 180.0 / kPi, 1e-9);
  EXPECT_NEAR(s.rudder_deg, -0.25 * 180.0 / kPi, 1e-9);
  EXPECT_NEAR(s.rudder_max_deg, 35.0, 1e-9);
  EXPECT_EQ(s.relay_state, "HIGH");
  EXPECT_NEAR(s.relay_output_deg, 25.0, 1e-9);
  EXPECT_NEAR(s.relay_input_deg, -2.0, 1e-9);
  EXPECT_NEAR(s.relay_hysteresis_deg, 10.0, 1e-9);
  EXPECT_EQ(s.estimator, "EB");
  EXPECT_DOUBLE_EQ(s.compass_age_s, 0.3);

  t.relay = RelayState::kLow;
  t.estimator = Estimator::kKalman;
  t.seq = 2;
  vm.on_telemetry("usv1", t, 0.1);
  s = vm.screen(0.1);
  EXPECT_EQ(s.relay_state, "LOW");
  EXPECT_EQ(s.estimator, "KF");
  t.relay = RelayState::kOff;
  t.seq = 3;
  vm.on_telemetry("usv1", t, 0.2);
  EXPECT_EQ(vm.screen(0.2).relay_state, "OFF");
}

TEST(ViewModelHeading, ChartsTrimmedToWindow) {
  ViewModelConfig config;
  config.chart_window_s = 10.0;
  ViewModel vm(config);
  for (int i = 0; i <= 20; ++i) {
    Telemetry t = make_telemetry(i, 100.0, static_cast<std::uint32_t>(i));
    t.rudder_cmd_rad = 2.0 * i * kDeg;
    vm.on_telemetry("usv1", t, i);
  }
  Screen s = vm.screen(20.0);
  ASSERT_EQ(s.heading_chart.size(), 11U);
  EXPECT_DOUBLE_EQ(s.heading_chart.front().t_s, 10.0);
  EXPECT_NEAR(s.heading_chart.front().a, 10.0, 1e-9);
  EXPECT_NEAR(s.heading_chart.front().b, 100.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.heading_chart.back().t_s, 20.0);
  EXPECT_NEAR(s.heading_chart.back().a, 20.0, 1e-9);
  ASSERT_EQ(s.rudder_chart.size(), 11U);
  EXPECT_NEAR(s.rudder_chart.back().a, 40.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.rudder_chart.back().b, 0.0);

  // Without new telemetry the window still moves on.
  s = vm.screen(25.0);
  ASSERT_EQ(s.heading_chart.size(), 6U);
  EXPECT_DOUBLE_EQ(s.heading_chart.front().t_s, 15.0);
}

// ---- Identification ----------------------------------------------------------------------

TEST(ViewModelIdentification, PhaseProgressAndSeverity) {
  ViewModel vm(ViewModelConfig{});
  Identification id;
  id.experiment_id = 2;
  id.phase = Phase::kCollecting;
  id.collected = 3;
  id.required = 6;
  vm.on_identification("usv1", id, 1.0);
  Screen s = vm.screen(1.0);
  EXPECT_TRUE(s.have_identification);
  EXPECT_EQ(s.phase, "COLLECTING");
  EXPECT_DOUBLE_EQ(s.progress, 0.5);
  EXPECT_EQ(s.phase_severity, Severity::kNormal);
  EXPECT_EQ(s.identification.collected, 3U);
  EXPECT_TRUE(has_event(s, "experiment 2: COLLECTING"));

  id.collected = 9;
  vm.on_identification("usv1", id, 2.0);
  EXPECT_DOUBLE_EQ(vm.screen(2.0).progress, 1.0);
  id.required = 0;
  vm.on_identification("usv1", id, 2.5);
  EXPECT_DOUBLE_EQ(vm.screen(2.5).progress, 0.0);

  id.required = 6;
  id.phase = Phase::kIdentified;
  vm.on_identification("usv1", id, 3.0);
  s = vm.screen(3.0);
  EXPECT_EQ(s.phase, "IDENTIFIED");
  EXPECT_EQ(s.phase_severity, Severity::kGood);
  const Event* e = find_event(s, "experiment 2: COLLECTING -> IDENTIFIED");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->severity, Severity::kGood);
  EXPECT_DOUBLE_EQ(e->t_s, 3.0);
}

TEST(ViewModelIdentification, GiveUpEventCarriesTheReason) {
  ViewModel vm(ViewModelConfig{});
  Identification id;
  id.experiment_id = 4;
  id.phase = Phase::kCollecting;
  vm.on_identification("usv1", id, 1.0);
  const std::size_t events = vm.screen(1.0).events.size();
  vm.on_identification("usv1", id, 1.5);  // same phase: no event
  EXPECT_EQ(vm.screen(1.5).events.size(), events);

  id.phase = Phase::kFailed;
  id.reason = "time limit reached";
  vm.on_identification("usv1", id, 2.0);
  Screen s = vm.screen(2.0);
  EXPECT_EQ(s.phase, "FAILED");
  EXPECT_EQ(s.phase_severity, Severity::kWarning);
  const Event* e = find_event(s, "experiment 4 FAILED: time limit reached");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->severity, Severity::kWarning);

  id.experiment_id = 5;
  id.phase = Phase::kAborted;
  id.reason = "ABORT command";
  vm.on_identification("usv1", id, 3.0);
  s = vm.screen(3.0);
  EXPECT_EQ(s.phase, "ABORTED");
  EXPECT_EQ(s.phase_severity, Severity::kWarning);
  EXPECT_TRUE(has_event(s, "experiment 5 ABORTED: ABORT command"));
}

// ---- Gains -------------------------------------------------------------------------------

TEST_F(ViewModelTest, GainRowsWithPendingProposal) {
  vm_.on_proposal("usv1", make_proposal(3), 1.0);
  const Screen s = vm_.screen(1.0);
  ASSERT_EQ(s.gains.size(), 6U);
  const char* names[] = {"K_I", "K_P", "K_D", "k_rr comp", "|r| limit", "tau*"};
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(s.gains[i].name, names[i]);
  EXPECT_DOUBLE_EQ(s.gains[0].active, 1.0);
  EXPECT_DOUBLE_EQ(s.gains[0].proposed.value(), 2.0);
  EXPECT_NEAR(s.gains[0].change_percent.value(), 100.0, 1e-12);
  EXPECT_NEAR(s.gains[1].change_percent.value(), -25.0, 1e-12);
  EXPECT_NEAR(s.gains[2].change_percent.value(), 50.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.gains[3].proposed.value(), 1100.0);
  EXPECT_FALSE(s.gains[3].change_percent.has_value());      // active 0
  EXPECT_NEAR(s.gains[4].active, 0.1 * 180.0 / kPi, 1e-9);  // deg/s
  EXPECT_NEAR(s.gains[4].proposed.value(), 0.2 * 180.0 / kPi, 1e-9);
  EXPECT_NEAR(s.gains[4].change_percent.value(), 100.0, 1e-9);
  EXPECT_NEAR(s.gains[5].change_percent.value(), 25.0, 1e-12);
  ASSERT_TRUE(s.proposal.has_value());
  EXPECT_EQ(s.proposal->proposal_id, 3U);
  EXPECT_TRUE(s.have_active_gains);
  EXPECT_EQ(s.active_source_proposal_id, 0U);
  EXPECT_TRUE(has_event(s, "new gains proposal 3 from experiment 7"));
}

TEST_F(ViewModelTest, NegativeActiveGainUsesMagnitude) {
  ActiveGains g = make_active();
  g.gains.bias_torque = -4.0;
  vm_.on_active_gains("usv1", g, 0.5);
  vm_.on_proposal("usv1", make_proposal(3), 1.0);
  EXPECT_NEAR(vm_.screen(1.0).gains[5].change_percent.value(), 225.0, 1e-12);  // (5+4)/4
}

TEST_F(ViewModelTest, ProposedOnlyWhilePending) {
  vm_.on_proposal("usv1", make_proposal(3, ProposalState::kRejected), 1.0);
  Screen s = vm_.screen(1.0);
  for (const GainRow& row : s.gains) {
    EXPECT_FALSE(row.proposed.has_value()) << row.name;
    EXPECT_FALSE(row.change_percent.has_value()) << row.name;
  }
  ASSERT_TRUE(s.proposal.has_value());
  EXPECT_EQ(s.proposal->state, ProposalState::kRejected);
}

TEST_F(ViewModelTest, ActiveGainsOnlyFromTheAgent) {
  vm_.on_proposal("usv1", make_proposal(3), 1.0);
  auto cmds = type(vm_, "ay");
  ASSERT_EQ(cmds.size(), 1U);
  Ack ack{cmds[0].command_id, "ground", 1, CommandKind::kApprove, AckResult::kAccepted, ""};
  vm_.on_ack("usv1", ack, 1.2);
  Screen s = vm_.screen(1.2);
  EXPECT_DOUBLE_EQ(s.gains[0].active, 1.0);  // not switched locally
  EXPECT_EQ(s.active_source_proposal_id, 0U);

  ActiveGains g;
  g.gains = make_proposal(3).gains;
  g.source_proposal_id = 3;
  vm_.on_active_gains("usv1", g, 1.5);
  vm_.on_proposal("usv1", make_proposal(3, ProposalState::kApproved), 1.5);
  s = vm_.screen(1.5);
  EXPECT_DOUBLE_EQ(s.gains[0].active, 2.0);
  EXPECT_EQ(s.active_source_proposal_id, 3U);
  EXPECT_FALSE(s.gains[0].proposed.has_value());
  EXPECT_TRUE(has_event(s, "active gains: proposal 3"));
  EXPECT_TRUE(has_event(s, "proposal 3 APPROVED"));
}

// ---- Keys: immediate commands ------------------------------------------------------------

TEST_F(ViewModelTest, AbortIsImmediateAndIdleAsksFirstOutOfIdle) {
  // In a plain heading hold there is nothing to abort: the agent would refuse it.
  EXPECT_TRUE(vm_.on_key('x', 1.0).empty());
  EXPECT_TRUE(has_event(vm_.screen(1.0), "abort: nothing to abort in HEADING_HOLD: nothing sent"));
  // Manual rudder: ABORT goes at once, without a question.
  vm_.on_telemetry("usv1", make_telemetry(90.0, 90.0, 2, Mode::kManual), 1.0);
  auto cmds = vm_.on_key('x', 1.0);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kAbort);
  EXPECT_EQ(cmds[0].vehicle_id, "usv1");
  EXPECT_EQ(vm_.screen(1.0).overlay, Overlay::kNone);
  // Leaving a mode for IDLE asks; any key but 'y' cancels.
  EXPECT_TRUE(vm_.on_key('i', 1.0).empty());
  Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kConfirmCommand);
  EXPECT_NE(s.prompt.find("leave MANUAL for IDLE"), std::string::npos) << s.prompt;
  EXPECT_TRUE(vm_.on_key('n', 1.0).empty());
  EXPECT_TRUE(has_event(vm_.screen(1.0), "idle cancelled"));
  cmds = type(vm_, "iy");
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kIdle);
  EXPECT_EQ(cmds[0].command_id, 2U);
  // Already IDLE: nothing to lose, sent at once.
  vm_.on_telemetry("usv1", make_telemetry(90.0, 90.0, 3, Mode::kIdle), 1.1);
  cmds = vm_.on_key('i', 1.1);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kIdle);
}

TEST_F(ViewModelTest, CommandIdsCountFromOneAndHeartbeatsTakeNone) {
  const auto a = type(vm_, "iy");
  const auto hb = vm_.heartbeats(1.0);
  const auto b = type(vm_, "iy");
  ASSERT_EQ(a.size(), 1U);
  ASSERT_EQ(hb.size(), 1U);
  ASSERT_EQ(b.size(), 1U);
  EXPECT_EQ(a[0].command_id, 1U);
  EXPECT_EQ(b[0].command_id, 2U);
}

TEST(ViewModelKeys, FirstCommandIdFromConfig) {
  ViewModelConfig config;
  config.first_command_id = 1000;
  ViewModel vm(config);
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 1, Mode::kManual), 0.0);
  const auto cmds = vm.on_key('x', 0.0);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].command_id, 1000U);
}

TEST(ViewModelKeys, NoVehicleNothingSent) {
  ViewModel vm(ViewModelConfig{});
  EXPECT_TRUE(vm.on_key('x', 0.0).empty());
  EXPECT_TRUE(vm.on_key('h', 0.0).empty());
  const Screen s = vm.screen(0.0);
  EXPECT_EQ(s.overlay, Overlay::kNone);
  EXPECT_TRUE(has_event(s, "no vehicle"));
}

TEST_F(ViewModelTest, EstimatorToggleSendsTheOtherOne) {
  // In a heading hold the loop changes: asked first.
  EXPECT_TRUE(vm_.on_key('f', 1.0).empty());  // telemetry shows KF
  EXPECT_EQ(vm_.screen(1.0).overlay, Overlay::kConfirmCommand);
  EXPECT_NE(vm_.screen(1.0).prompt.find("KF -> EB in HEADING_HOLD"), std::string::npos);
  auto cmds = vm_.on_key('y', 1.0);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kSetEstimator);
  EXPECT_EQ(cmds[0].estimator, Estimator::kEulerBackward);

  // In IDLE it is sent at once.
  Telemetry t = make_telemetry(90.0, 90.0, 2, Mode::kIdle);
  t.estimator = Estimator::kEulerBackward;
  vm_.on_telemetry("usv1", t, 1.1);
  cmds = vm_.on_key('f', 1.2);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].estimator, Estimator::kKalman);
}

TEST(ViewModelKeys, EstimatorToggleNeedsTelemetry) {
  ViewModel vm(ViewModelConfig{});
  vm.on_active_gains("usv1", make_active(), 0.0);  // a vehicle, but no telemetry
  EXPECT_TRUE(vm.on_key('f', 0.0).empty());
}

// ---- Keys: forms -------------------------------------------------------------------------

TEST_F(ViewModelTest, HeadingFormRefusesValuesOutsideACompassCircle) {
  for (const char* text : {"400", "-5", "360"}) {
    vm_.on_key('h', 1.0);
    type(vm_, text);
    EXPECT_TRUE(vm_.on_key(kKeyEnter, 1.0).empty()) << text;
    const Screen s = vm_.screen(1.0);
    EXPECT_EQ(s.overlay, Overlay::kHeadingForm) << text;
    EXPECT_EQ(s.prompt, std::string("heading [deg]: ") + text + " is outside [0, 360)");
    EXPECT_EQ(s.form[0].text, text);  // kept for correcting
    vm_.on_key(kKeyEscape, 1.0);
  }
}

TEST_F(ViewModelTest, HeadingFormSendsRadians) {
  const std::pair<const char*, double> cases[] = {
      {"90", kPi / 2.0},
      {"0", 0.0},
      {"359.9", 359.9 * kDeg},
      {"12.5", 12.5 * kDeg},
  };
  for (const auto& [text, rad] : cases) {
    EXPECT_TRUE(vm_.on_key('h', 1.0).empty());
    Screen s = vm_.screen(1.0);
    EXPECT_EQ(s.overlay, Overlay::kHeadingForm);
    ASSERT_EQ(s.form.size(), 1U);
    EXPECT_EQ(s.form[0].label, "heading [deg]");
    EXPECT_TRUE(type(vm_, text).empty());
    EXPECT_EQ(vm_.screen(1.0).form[0].text, text);
    const auto cmds = vm_.on_key(kKeyEnter, 1.0);
    ASSERT_EQ(cmds.size(), 1U) << text;
    EXPECT_EQ(cmds[0].kind, CommandKind::kSetHeading);
    EXPECT_EQ(cmds[0].vehicle_id, "usv1");
    EXPECT_NEAR(cmds[0].heading_rad, rad, 1e-12) << text;
    EXPECT_EQ(vm_.screen(1.0).overlay, Overlay::kNone);
  }
}

TEST_F(ViewModelTest, HeadingFormBackspaceAndIgnoredKeys) {
  vm_.on_key('h', 1.0);
  type(vm_, "12z3");
  vm_.on_key(kKeyBackspace, 1.0);
  EXPECT_EQ(vm_.screen(1.0).form[0].text, "12");
  const auto cmds = vm_.on_key(kKeyEnter, 1.0);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_NEAR(cmds[0].heading_rad, 12.0 * kDeg, 1e-12);
}

TEST_F(ViewModelTest, HeadingFormInvalidKeepsFormOpen) {
  vm_.on_key('h', 1.0);
  type(vm_, "1.2.3");
  EXPECT_TRUE(vm_.on_key(kKeyEnter, 1.0).empty());
  Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kHeadingForm);
  EXPECT_NE(s.prompt.find("heading [deg]"), std::string::npos);
  EXPECT_NE(s.prompt.find("not a number"), std::string::npos);

  for (int i = 0; i < 5; ++i) vm_.on_key(kKeyBackspace, 1.0);
  EXPECT_TRUE(vm_.on_key(kKeyEnter, 1.0).empty());  // empty
  EXPECT_EQ(vm_.screen(1.0).overlay, Overlay::kHeadingForm);
  type(vm_, "-");
  EXPECT_TRUE(vm_.on_key(kKeyEnter, 1.0).empty());
  EXPECT_EQ(vm_.screen(1.0).overlay, Overlay::kHeadingForm);

  EXPECT_TRUE(vm_.on_key(kKeyEscape, 1.0).empty());
  s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kNone);
  EXPECT_TRUE(s.form.empty());
  EXPECT_TRUE(s.pending.empty());
}

TEST_F(ViewModelTest, ExperimentFormPrefilledSendsSi) {
  vm_.on_key('e', 1.0);
  const Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kExperimentForm);
  ASSERT_EQ(s.form.size(), 4U);
  EXPECT_EQ(s.form[0].label, "relay [deg]");
  EXPECT_EQ(s.form[0].text, "25");
  EXPECT_TRUE(s.form[0].selected);
  EXPECT_EQ(s.form[1].label, "hysteresis [deg]");
  EXPECT_EQ(s.form[1].text, "10");
  EXPECT_EQ(s.form[2].label, "half-periods");
  EXPECT_EQ(s.form[2].text, "5");
  EXPECT_EQ(s.form[3].label, "time limit [s]");
  EXPECT_EQ(s.form[3].text, "300");
  const auto cmds = vm_.on_key(kKeyEnter, 1.0);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kStartExperiment);
  EXPECT_NEAR(cmds[0].relay_rudder_rad, 25.0 * kDeg, 1e-12);
  EXPECT_NEAR(cmds[0].hysteresis_rad, 10.0 * kDeg, 1e-12);
  EXPECT_EQ(cmds[0].half_periods_required, 5U);
  EXPECT_DOUBLE_EQ(cmds[0].time_limit_s, 300.0);
}

TEST_F(ViewModelTest, ExperimentFormFieldNavigationAndEditing) {
  vm_.on_key('e', 1.0);
  vm_.on_key(kKeyDown, 1.0);  // hysteresis
  EXPECT_TRUE(vm_.screen(1.0).form[1].selected);
  EXPECT_FALSE(vm_.screen(1.0).form[0].selected);
  vm_.on_key(kKeyBackspace, 1.0);
  vm_.on_key(kKeyBackspace, 1.0);
  type(vm_, "7.5");
  vm_.on_key(kKeyTab, 1.0);  // half-periods
  vm_.on_key(kKeyBackspace, 1.0);
  type(vm_, "12");
  vm_.on_key(kKeyUp, 1.0);
  vm_.on_key(kKeyUp, 1.0);
  vm_.on_key(kKeyUp, 1.0);  // wraps to time limit
  EXPECT_TRUE(vm_.screen(1.0).form[3].selected);
  vm_.on_key(kKeyBackspace, 1.0);
  vm_.on_key(kKeyBackspace, 1.0);
  vm_.on_key(kKeyBackspace, 1.0);
  type(vm_, "120");
  const Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.form[1].text, "7.5");
  EXPECT_EQ(s.form[2].text, "12");
  EXPECT_EQ(s.form[3].text, "120");
  const auto cmds = vm_.on_key(kKeyEnter, 1.0);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_NEAR(cmds[0].relay_rudder_rad, 25.0 * kDeg, 1e-12);
  EXPECT_NEAR(cmds[0].hysteresis_rad, 7.5 * kDeg, 1e-12);
  EXPECT_EQ(cmds[0].half_periods_required, 12U);
  EXPECT_DOUBLE_EQ(cmds[0].time_limit_s, 120.0);
}

TEST_F(ViewModelTest, ExperimentFormInvalidNamesTheField) {
  struct Case {
    int field;
    const char* text;
    const char* label;
  };
  const Case cases[] = {
      {0, "0", "relay [deg]"},      {1, "-3", "hysteresis [deg]"}, {2, "1", "half-periods"},
      {2, "51", "half-periods"},    {2, "5.5", "half-periods"},    {3, "", "time limit [s]"},
      {3, "1..", "time limit [s]"},
  };
  for (const Case& c : cases) {
    vm_.on_key('e', 1.0);
    for (int i = 0; i < c.field; ++i) vm_.on_key(kKeyDown, 1.0);
    for (int i = 0; i < 5; ++i) vm_.on_key(kKeyBackspace, 1.0);
    type(vm_, c.text);
    if (c.field != 0) {
      for (int i = 0; i < c.field; ++i) vm_.on_key(kKeyUp, 1.0);  // away from the bad field
    }
    EXPECT_TRUE(vm_.on_key(kKeyEnter, 1.0).empty()) << c.text;
    const Screen s = vm_.screen(1.0);
    EXPECT_EQ(s.overlay, Overlay::kExperimentForm) << c.text;
    EXPECT_EQ(s.prompt.rfind(c.label, 0), 0U) << s.prompt;
    EXPECT_TRUE(s.form[static_cast<std::size_t>(c.field)].selected) << c.text;
    vm_.on_key(kKeyEscape, 1.0);
  }
  EXPECT_TRUE(vm_.screen(1.0).pending.empty());
}

TEST_F(ViewModelTest, ExperimentFormBoundsAccepted) {
  for (const char* text : {"2", "50"}) {
    vm_.on_key('e', 1.0);
    vm_.on_key(kKeyDown, 1.0);
    vm_.on_key(kKeyDown, 1.0);
    vm_.on_key(kKeyBackspace, 1.0);
    type(vm_, text);
    const auto cmds = vm_.on_key(kKeyEnter, 1.0);
    ASSERT_EQ(cmds.size(), 1U) << text;
    EXPECT_EQ(cmds[0].half_periods_required, static_cast<std::uint32_t>(std::stoi(text)));
  }
}

TEST_F(ViewModelTest, ManualRudderWithinLimit) {
  vm_.on_key('m', 1.0);
  EXPECT_EQ(vm_.screen(1.0).overlay, Overlay::kManualForm);
  type(vm_, "-35");  // the limit itself
  auto cmds = vm_.on_key(kKeyEnter, 1.0);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kManualRudder);
  EXPECT_NEAR(cmds[0].rudder_rad, -35.0 * kDeg, 1e-12);

  vm_.on_key('m', 1.0);
  type(vm_, "12.5");
  cmds = vm_.on_key(kKeyEnter, 1.0);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_NEAR(cmds[0].rudder_rad, 12.5 * kDeg, 1e-12);
}

TEST_F(ViewModelTest, ManualRudderBeyondLimitIsAnError) {
  vm_.on_key('m', 1.0);
  type(vm_, "40");
  EXPECT_TRUE(vm_.on_key(kKeyEnter, 1.0).empty());
  Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kManualForm);
  EXPECT_EQ(s.prompt.rfind("rudder [deg]", 0), 0U);
  EXPECT_NE(s.prompt.find("35.0"), std::string::npos);
  vm_.on_key(kKeyBackspace, 1.0);
  EXPECT_EQ(vm_.screen(1.0).prompt.find("outside"), std::string::npos);  // editing clears it
  type(vm_, "x");
  EXPECT_EQ(vm_.screen(1.0).form[0].text, "4");
}

TEST(ViewModelKeys, ManualRudderNeedsTelemetry) {
  ViewModel vm(ViewModelConfig{});
  vm.on_active_gains("usv1", make_active(), 0.0);
  EXPECT_TRUE(vm.on_key('m', 0.0).empty());
  const Screen s = vm.screen(0.0);
  EXPECT_EQ(s.overlay, Overlay::kNone);
  EXPECT_TRUE(has_event(s, "rudder limit is unknown"));
}

// ---- Approval and rejection --------------------------------------------------------------

TEST_F(ViewModelTest, ApproveConfirmSendsCapturedId) {
  vm_.on_proposal("usv1", make_proposal(3), 1.0);
  EXPECT_TRUE(vm_.on_key('a', 1.0).empty());
  Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kConfirmApprove);
  EXPECT_NE(s.prompt.find("proposal 3"), std::string::npos);
  // The method first, then column titles and one line per gain.
  EXPECT_EQ(s.overlay_lines[0].rfind("gains from the PAPER DF model", 0), 0U) << s.overlay_lines[0];
  const auto head = std::find_if(s.overlay_lines.begin(), s.overlay_lines.end(),
                                 [](const std::string& l) { return l.rfind("gain ", 0) == 0; });
  ASSERT_NE(head, s.overlay_lines.end());
  const std::size_t h = static_cast<std::size_t>(head - s.overlay_lines.begin());
  ASSERT_GE(s.overlay_lines.size(), h + 7U);
  const char* names[] = {"K_I", "K_P", "K_D", "k_rr comp", "|r| limit", "tau*"};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(s.overlay_lines[h + i + 1].rfind(names[i], 0), 0U) << s.overlay_lines[h + i + 1];
  }
  EXPECT_NE(s.overlay_lines[h + 1].find("+100.0 %"), std::string::npos) << s.overlay_lines[h + 1];
  EXPECT_NE(s.overlay_lines[h + 2].find("-25.0 %"), std::string::npos) << s.overlay_lines[h + 2];
  EXPECT_NE(s.overlay_lines[h + 4].find("n/a"), std::string::npos) << s.overlay_lines[h + 4];
  EXPECT_EQ(s.overlay_severities.size(), s.overlay_lines.size());

  const auto cmds = vm_.on_key('y', 1.5);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kApprove);
  EXPECT_EQ(cmds[0].proposal_id, 3U);
  EXPECT_EQ(cmds[0].vehicle_id, "usv1");
  s = vm_.screen(1.5);
  EXPECT_EQ(s.overlay, Overlay::kNone);
  EXPECT_EQ(s.pending, "approval of proposal 3 sent, waiting for the agent");
  EXPECT_TRUE(vm_.on_key('y', 1.6).empty());  // nothing more
}

TEST_F(ViewModelTest, ApproveStrayKeyCancels) {
  vm_.on_proposal("usv1", make_proposal(3), 1.0);
  for (int key : {int{'n'}, int{'x'}, kKeyEscape, kKeyEnter, int{'Y'}}) {
    vm_.on_key('a', 1.0);
    ASSERT_EQ(vm_.screen(1.0).overlay, Overlay::kConfirmApprove);
    EXPECT_TRUE(vm_.on_key(key, 1.0).empty()) << key;  // 'x' does not abort here either
    EXPECT_EQ(vm_.screen(1.0).overlay, Overlay::kNone);
  }
  const Screen s = vm_.screen(1.0);
  EXPECT_TRUE(has_event(s, "approval of proposal 3 cancelled"));
  EXPECT_TRUE(s.pending.empty());
}

TEST_F(ViewModelTest, NewerProposalWhileConfirmingAbortsTheDialog) {
  vm_.on_proposal("usv1", make_proposal(3), 1.0);
  vm_.on_key('a', 1.0);
  vm_.on_proposal("usv1", make_proposal(4), 1.2);
  Screen s = vm_.screen(1.2);
  EXPECT_EQ(s.overlay, Overlay::kNone);
  const Event* e = find_event(s, "proposal 4 arrived while confirming proposal 3");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->severity, Severity::kWarning);
  EXPECT_TRUE(vm_.on_key('y', 1.3).empty());

  // The new one can be approved on its own.
  vm_.on_key('a', 1.4);
  const auto cmds = vm_.on_key('y', 1.5);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].proposal_id, 4U);
}

TEST_F(ViewModelTest, ProposalDecidedElsewhereWhileConfirming) {
  vm_.on_proposal("usv1", make_proposal(3), 1.0);
  vm_.on_key('r', 1.0);
  vm_.on_proposal("usv1", make_proposal(3, ProposalState::kApproved), 1.1);
  EXPECT_EQ(vm_.screen(1.1).overlay, Overlay::kNone);
  EXPECT_TRUE(vm_.on_key('y', 1.2).empty());
}

TEST_F(ViewModelTest, OtherVehiclesProposalLeavesTheDialogOpen) {
  vm_.on_proposal("usv1", make_proposal(3), 1.0);
  vm_.on_key('a', 1.0);
  vm_.on_proposal("usv2", make_proposal(9), 1.1);
  EXPECT_EQ(vm_.screen(1.1).overlay, Overlay::kConfirmApprove);
  const auto cmds = vm_.on_key('y', 1.2);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].proposal_id, 3U);
  EXPECT_EQ(cmds[0].vehicle_id, "usv1");
}

TEST_F(ViewModelTest, NoPendingProposalNothingHappens) {
  EXPECT_TRUE(vm_.on_key('a', 1.0).empty());
  Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kNone);
  EXPECT_TRUE(has_event(s, "no pending proposal"));
  EXPECT_TRUE(vm_.on_key('y', 1.0).empty());

  vm_.on_proposal("usv1", make_proposal(3, ProposalState::kSuperseded), 1.1);
  EXPECT_TRUE(vm_.on_key('r', 1.2).empty());
  EXPECT_EQ(vm_.screen(1.2).overlay, Overlay::kNone);
  EXPECT_TRUE(vm_.on_key('y', 1.2).empty());
}

TEST_F(ViewModelTest, RejectConfirmFlow) {
  vm_.on_proposal("usv1", make_proposal(5), 1.0);
  vm_.on_key('r', 1.0);
  Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kConfirmReject);
  EXPECT_NE(s.prompt.find("reject proposal 5"), std::string::npos);
  EXPECT_TRUE(vm_.on_key('q', 1.0).empty());  // cancels, does not quit
  EXPECT_FALSE(vm_.quit_requested());
  EXPECT_TRUE(has_event(vm_.screen(1.0), "rejection of proposal 5 cancelled"));

  vm_.on_key('r', 1.1);
  const auto cmds = vm_.on_key('y', 1.1);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kReject);
  EXPECT_EQ(cmds[0].proposal_id, 5U);
  EXPECT_EQ(vm_.screen(1.1).pending, "rejection of proposal 5 sent, waiting for the agent");
}

TEST_F(ViewModelTest, RevertConfirmFlowNamesTheGainsInForce) {
  // The configured gains in force (source 0): nothing to revert, nothing sent.
  EXPECT_TRUE(vm_.on_key('u', 1.0).empty());
  EXPECT_EQ(vm_.screen(1.0).overlay, Overlay::kNone);
  EXPECT_TRUE(has_event(vm_.screen(1.0), "revert: the configured gains are in force"));

  vm_.on_active_gains("usv1", make_active(7), 1.0);
  vm_.on_key('u', 1.1);
  Screen s = vm_.screen(1.1);
  EXPECT_EQ(s.overlay, Overlay::kConfirmRevert);
  EXPECT_NE(s.prompt.find("revert the gains of proposal 7"), std::string::npos) << s.prompt;
  EXPECT_EQ(s.footer, "y confirm  any other key cancels");
  EXPECT_TRUE(vm_.on_key('n', 1.1).empty());
  EXPECT_TRUE(has_event(vm_.screen(1.1), "revert of the gains of proposal 7 cancelled"));

  // The gains change while the question is open: nothing is sent.
  vm_.on_key('u', 1.2);
  vm_.on_active_gains("usv1", make_active(8), 1.2);
  EXPECT_TRUE(vm_.on_key('y', 1.2).empty());
  EXPECT_TRUE(has_event(vm_.screen(1.2), "the gains in force changed meanwhile: nothing sent"));

  vm_.on_key('u', 1.3);
  const auto cmds = vm_.on_key('y', 1.3);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kRevert);
  EXPECT_EQ(cmds[0].vehicle_id, "usv1");
  EXPECT_EQ(vm_.screen(1.3).pending,
            "revert of the gains of proposal 8 sent, waiting for the agent");
}

TEST_F(ViewModelTest, ValidationStepAsksFirstAndAnOutsideVerdictOffersRevert) {
  // The configured gains carry no prediction: nothing sent.
  EXPECT_TRUE(vm_.on_key('s', 1.0).empty());
  EXPECT_TRUE(has_event(vm_.screen(1.0), "validation: the configured gains are in force"));

  vm_.on_active_gains("usv1", make_active(7), 1.0);
  vm_.on_key('s', 1.1);
  Screen s = vm_.screen(1.1);
  EXPECT_EQ(s.overlay, Overlay::kConfirmValidate);
  EXPECT_NE(s.prompt.find("validate the gains of proposal 7"), std::string::npos) << s.prompt;
  EXPECT_EQ(s.footer, "y confirm  any other key cancels");
  const auto cmds = vm_.on_key('y', 1.1);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kValidateStep);
  EXPECT_EQ(cmds[0].heading_rad, 0.0);  // the agent's configured step

  ActiveGains g = make_active(7);
  g.validation.validation_id = 1;
  g.validation.state = ValidationState::kRunning;
  g.validation.step_rad = 0.5235987755982988;
  g.validation.duration_s = 60.0;
  vm_.on_active_gains("usv1", g, 2.0);
  s = vm_.screen(2.0);
  EXPECT_EQ(s.validation, "VALIDATING 30 deg step, 60 s");
  EXPECT_EQ(s.validation_severity, Severity::kWarning);
  EXPECT_FALSE(s.offer_revert);

  g.validation.state = ValidationState::kOutside;
  g.validation.summary =
      "overshoot 9.1 % (predicted 0.2 %, band 0.0..4.4 %): OUTSIDE the band (overshoot)";
  vm_.on_active_gains("usv1", g, 62.0);
  s = vm_.screen(62.0);
  EXPECT_EQ(s.validation, "VALIDATION OUTSIDE the band: u reverts");
  EXPECT_EQ(s.validation_severity, Severity::kAlarm);
  EXPECT_TRUE(s.offer_revert);
  EXPECT_EQ(s.validation_detail, g.validation.summary);
  EXPECT_TRUE(has_event(s, "validation 1 of proposal 7's gains: overshoot 9.1 %"));
  vm_.on_key('u', 62.1);
  EXPECT_EQ(vm_.screen(62.1).overlay, Overlay::kConfirmRevert);

  // New gains in force: their (empty) validation replaces the old verdict.
  vm_.on_key(kKeyEscape, 62.2);
  vm_.on_active_gains("usv1", make_active(8), 63.0);
  EXPECT_EQ(vm_.screen(63.0).validation, "");
  EXPECT_FALSE(vm_.screen(63.0).offer_revert);
}

// ---- Acks --------------------------------------------------------------------------------

TEST_F(ViewModelTest, AcceptedAckClearsPending) {
  vm_.on_proposal("usv1", make_proposal(3), 1.0);
  const auto cmds = type(vm_, "ay");
  ASSERT_EQ(cmds.size(), 1U);

  vm_.on_ack(
      "usv1",
      {cmds[0].command_id, "someone-else", 1, CommandKind::kApprove, AckResult::kAccepted, ""},
      1.1);
  Screen s = vm_.screen(1.1);
  EXPECT_EQ(s.pending, "approval of proposal 3 sent, waiting for the agent");
  EXPECT_FALSE(has_event(s, "agent accepted"));

  vm_.on_ack("usv1",
             {cmds[0].command_id, "ground", 1, CommandKind::kApprove, AckResult::kAccepted, ""},
             1.2);
  s = vm_.screen(1.2);
  EXPECT_TRUE(s.pending.empty());
  const Event* e = find_event(s, "agent accepted APPROVE_PROPOSAL 3");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->text, "agent accepted APPROVE_PROPOSAL 3");
  EXPECT_EQ(e->severity, Severity::kGood);

  // A repeated ack is not shown twice.
  const std::size_t events = s.events.size();
  vm_.on_ack("usv1",
             {cmds[0].command_id, "ground", 1, CommandKind::kApprove, AckResult::kAccepted, ""},
             1.3);
  EXPECT_EQ(vm_.screen(1.3).events.size(), events);
}

TEST_F(ViewModelTest, RejectedAckShowsTheReason) {
  vm_.on_key('h', 1.0);
  type(vm_, "45");
  const auto cmds = vm_.on_key(kKeyEnter, 1.0);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(vm_.screen(1.0).pending, "heading 45.0 deg sent, waiting for the agent");
  vm_.on_ack("usv1",
             {cmds[0].command_id, "ground", 1, CommandKind::kSetHeading, AckResult::kRejected,
              "mode is IDLE"},
             1.1);
  const Screen s = vm_.screen(1.1);
  EXPECT_TRUE(s.pending.empty());
  const Event* e = find_event(s, "agent rejected SET_HEADING");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->text, "agent rejected SET_HEADING 45.0 deg: mode is IDLE");
  EXPECT_EQ(e->severity, Severity::kWarning);
}

TEST_F(ViewModelTest, RejectedAbortIsAnAlarm) {
  vm_.on_telemetry("usv1", make_telemetry(90.0, 90.0, 2, Mode::kSelfOscillation), 1.0);
  const auto cmds = vm_.on_key('x', 1.0);
  ASSERT_EQ(cmds.size(), 1U);
  vm_.on_ack("usv1",
             {cmds[0].command_id, "ground", 1, CommandKind::kAbort, AckResult::kRejected, "busy"},
             1.1);
  const Screen s = vm_.screen(1.1);  // find_event points into it
  const Event* e = find_event(s, "agent rejected ABORT: busy");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->severity, Severity::kAlarm);
}

TEST_F(ViewModelTest, OlderAckKeepsNewerPending) {
  vm_.on_telemetry("usv1", make_telemetry(90.0, 90.0, 2, Mode::kManual), 1.0);
  const auto a = vm_.on_key('x', 1.0);
  const auto b = type(vm_, "iy");
  ASSERT_EQ(a.size(), 1U);
  ASSERT_EQ(b.size(), 1U);
  vm_.on_ack("usv1", {a[0].command_id, "ground", 1, CommandKind::kAbort, AckResult::kAccepted, ""},
             1.1);
  Screen s = vm_.screen(1.1);
  EXPECT_EQ(s.pending, "idle sent, waiting for the agent");
  EXPECT_TRUE(has_event(s, "agent accepted ABORT"));
  vm_.on_ack("usv1", {b[0].command_id, "ground", 1, CommandKind::kIdle, AckResult::kAccepted, ""},
             1.2);
  EXPECT_TRUE(vm_.screen(1.2).pending.empty());
}

TEST_F(ViewModelTest, PendingCountsTheWait) {
  type(vm_, "iy");
  EXPECT_EQ(vm_.screen(2.0).pending, "idle sent, waiting for the agent");
  EXPECT_EQ(vm_.screen(4.0).pending, "idle sent, waiting for the agent (no answer for 3 s)");
}

TEST_F(ViewModelTest, AcksOfAnotherSessionAreIgnored) {
  const auto cmds = type(vm_, "iy");
  ASSERT_EQ(cmds.size(), 1U);
  const std::size_t events = vm_.screen(1.0).events.size();
  // The same station name in a previous run: same id, another session.
  vm_.on_ack("usv1",
             {cmds[0].command_id, "ground", 2, CommandKind::kIdle, AckResult::kRejected, "x"}, 1.1);
  Screen s = vm_.screen(1.1);
  EXPECT_EQ(s.events.size(), events);
  EXPECT_EQ(s.pending, "idle sent, waiting for the agent");
  vm_.on_ack("usv1",
             {cmds[0].command_id, "ground", 1, CommandKind::kIdle, AckResult::kAccepted, ""}, 1.2);
  s = vm_.screen(1.2);
  EXPECT_TRUE(s.pending.empty());
}

TEST_F(ViewModelTest, ExpiredAckIsAWarningLikeARejection) {
  vm_.on_key('h', 1.0);
  type(vm_, "45");
  const auto cmds = vm_.on_key(kKeyEnter, 1.0);
  ASSERT_EQ(cmds.size(), 1U);
  vm_.on_ack("usv1",
             {cmds[0].command_id, "ground", 1, CommandKind::kSetHeading, AckResult::kExpired,
              "command is 10 s old"},
             6.0);
  const Screen s = vm_.screen(6.0);
  EXPECT_TRUE(s.pending.empty());
  const Event* e = find_event(s, "refused as expired");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->text, "agent refused as expired SET_HEADING 45.0 deg: command is 10 s old");
  EXPECT_EQ(e->severity, Severity::kWarning);
}

// ---- Agent events ------------------------------------------------------------------------

AgentEvent agent_event(EventLevel level, const std::string& text) {
  AgentEvent e;
  e.loop_time_s = 3.0;
  e.level = level;
  e.source = "autopilot";
  e.text = text;
  return e;
}

TEST_F(ViewModelTest, AgentEventsAreListedWithTheirSeverity) {
  vm_.on_agent_event("usv1", agent_event(EventLevel::kInfo, "mode HEADING_HOLD"), 1.0);
  vm_.on_agent_event("usv1", agent_event(EventLevel::kWarning, "compass lost"), 1.1);
  vm_.on_agent_event("usv1", agent_event(EventLevel::kError, "approved gains not saved"), 1.2);
  const Screen s = vm_.screen(1.2);
  const Event* info = find_event(s, "agent: mode HEADING_HOLD");
  const Event* warning = find_event(s, "agent: compass lost");
  const Event* error = find_event(s, "agent: approved gains not saved");
  ASSERT_NE(info, nullptr);
  ASSERT_NE(warning, nullptr);
  ASSERT_NE(error, nullptr);
  EXPECT_EQ(info->severity, Severity::kNormal);
  EXPECT_EQ(warning->severity, Severity::kWarning);
  EXPECT_EQ(error->severity, Severity::kAlarm);
  ASSERT_EQ(s.agent_events.size(), 3U);
  EXPECT_EQ(s.agent_events.back().text, "approved gains not saved");
}

TEST_F(ViewModelTest, TheNewestAgentWarningIsShownProminently) {
  EXPECT_TRUE(vm_.screen(1.0).agent_alert.empty());
  vm_.on_agent_event("usv1", agent_event(EventLevel::kWarning, "12 commands dropped"), 1.0);
  vm_.on_agent_event("usv1", agent_event(EventLevel::kInfo, "mode IDLE"), 1.1);
  Screen s = vm_.screen(1.1);
  EXPECT_EQ(s.agent_alert, "12 commands dropped");  // info does not replace it
  EXPECT_EQ(s.agent_alert_severity, Severity::kWarning);
  vm_.on_agent_event("usv1", agent_event(EventLevel::kError, "approved gains not saved"), 1.2);
  s = vm_.screen(1.2);
  EXPECT_EQ(s.agent_alert, "approved gains not saved");
  EXPECT_EQ(s.agent_alert_severity, Severity::kAlarm);
}

TEST_F(ViewModelTest, TheAgentsStandingWarningIsShownWithoutEvents) {
  AgentStatus st;
  st.compass_healthy = true;
  st.warning = "leftovers of a crashed agent cleaned at start";
  vm_.on_status("usv1", st, 1.0);
  const Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.agent_alert, "leftovers of a crashed agent cleaned at start");
  EXPECT_EQ(s.agent_alert_severity, Severity::kWarning);
}

TEST_F(ViewModelTest, OnlyTheLastFewAgentEventsAreKept) {
  for (int i = 0; i < 20; ++i) {
    vm_.on_agent_event("usv1", agent_event(EventLevel::kInfo, "e" + std::to_string(i)), 1.0);
  }
  const Screen s = vm_.screen(1.0);
  ASSERT_EQ(s.agent_events.size(), ViewModelConfig{}.agent_events_kept);
  EXPECT_EQ(s.agent_events.front().text, "e12");
  EXPECT_EQ(s.agent_events.back().text, "e19");
}

TEST_F(ViewModelTest, AgentEventsOfAnotherVehicleStayWithIt) {
  vm_.on_agent_event("usv2", agent_event(EventLevel::kError, "usv2 trouble"), 1.0);
  const Screen s = vm_.screen(1.0);
  EXPECT_TRUE(s.agent_events.empty());
  EXPECT_TRUE(s.agent_alert.empty());
}

// ---- Quit, help, picker ------------------------------------------------------------------

TEST_F(ViewModelTest, QuitImmediatelyWithoutExperiment) {
  EXPECT_TRUE(vm_.on_key('q', 1.0).empty());
  EXPECT_TRUE(vm_.quit_requested());
}

TEST_F(ViewModelTest, QuitAsksDuringExperiment) {
  vm_.on_telemetry("usv1", make_telemetry(90.0, 90.0, 2, Mode::kSelfOscillation), 1.0);
  vm_.on_key('q', 1.1);
  EXPECT_FALSE(vm_.quit_requested());
  EXPECT_EQ(vm_.screen(1.1).overlay, Overlay::kConfirmQuit);
  vm_.on_key('n', 1.2);
  EXPECT_FALSE(vm_.quit_requested());
  EXPECT_EQ(vm_.screen(1.2).overlay, Overlay::kNone);
  vm_.on_key('q', 1.3);
  vm_.on_key('y', 1.4);
  EXPECT_TRUE(vm_.quit_requested());
}

TEST_F(ViewModelTest, HelpListsEveryKey) {
  vm_.on_key('?', 1.0);
  Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kHelp);
  for (const char* key :
       {"h ", "e ", "x ", "i ", "m ", "f ", "a ", "r ", "c ", "v ", "? ", "q ", "Esc"}) {
    EXPECT_TRUE(std::any_of(s.overlay_lines.begin(), s.overlay_lines.end(),
                            [&](const std::string& l) { return l.rfind(key, 0) == 0; }))
        << key;
  }
  EXPECT_TRUE(vm_.on_key('x', 1.0).empty());  // keys do not act behind the help
  EXPECT_EQ(vm_.screen(1.0).overlay, Overlay::kHelp);
  vm_.on_key(kKeyEscape, 1.0);
  s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kNone);
  EXPECT_TRUE(s.overlay_lines.empty());
}

TEST_F(ViewModelTest, VehiclePickerSwitches) {
  vm_.on_telemetry("usv2", make_telemetry(200.0, 200.0, 1, Mode::kIdle), 0.5);
  vm_.on_key('v', 1.0);
  Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kVehiclePicker);
  ASSERT_EQ(s.vehicles.size(), 2U);
  EXPECT_EQ(s.vehicles[0].vehicle_id, "usv1");
  EXPECT_TRUE(s.vehicles[0].current);
  EXPECT_TRUE(s.vehicles[0].selected);
  EXPECT_EQ(s.vehicles[0].mode, "HEADING_HOLD");
  EXPECT_EQ(s.vehicles[0].link, LinkState::kStale);
  EXPECT_EQ(s.vehicles[1].vehicle_id, "usv2");
  EXPECT_EQ(s.vehicles[1].mode, "IDLE");
  EXPECT_EQ(s.vehicles[1].link, LinkState::kOk);
  EXPECT_NEAR(s.vehicles[1].age_s, 0.5, 1e-12);

  vm_.on_key(kKeyDown, 1.0);
  vm_.on_key(kKeyDown, 1.0);  // stays on the last
  s = vm_.screen(1.0);
  EXPECT_TRUE(s.vehicles[1].selected);
  EXPECT_FALSE(s.vehicles[0].selected);
  vm_.on_key(kKeyEnter, 1.0);
  EXPECT_EQ(vm_.current_vehicle(), "usv2");
  s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kNone);
  EXPECT_EQ(s.vehicle_id, "usv2");
  EXPECT_NEAR(s.heading_deg, 200.0, 1e-9);
  EXPECT_EQ(s.mode, "IDLE");
  EXPECT_FALSE(s.have_active_gains);

  const auto cmds = vm_.on_key('i', 1.1);  // usv2 is IDLE: sent at once
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].vehicle_id, "usv2");
  // Both vehicles keep their heartbeat, the one shown first.
  const auto hb = vm_.heartbeats(1.1);
  ASSERT_EQ(hb.size(), 2U);
  EXPECT_EQ(hb[0].vehicle_id, "usv2");
  EXPECT_EQ(hb[1].vehicle_id, "usv1");
}

// Each vehicle's latched limits are its own; the screen shows the current vehicle's.
TEST_F(ViewModelTest, LimitsShowForTheCurrentVehicleOnly) {
  EXPECT_FALSE(vm_.screen(1.0).limits.has_value());
  vm_.on_telemetry("usv2", make_telemetry(200.0, 200.0, 1, Mode::kIdle), 0.5);
  AgentLimits other;
  other.time_limit_min_s = 45.0;
  other.rudder_max_rad = 0.5;
  vm_.on_limits("usv2", other, 0.6);
  EXPECT_FALSE(vm_.screen(1.0).limits.has_value());

  AgentLimits mine;
  mine.rudder_max_rad = 35.0 * std::numbers::pi / 180.0;
  mine.hysteresis_min_rad = 1.5 * std::numbers::pi / 180.0;
  mine.half_periods_max = 50;
  mine.time_limit_min_s = 30.0;
  mine.manual_link_loss = "heading_hold";
  vm_.on_limits("usv1", mine, 0.7);
  Screen s = vm_.screen(1.0);
  ASSERT_TRUE(s.limits.has_value());
  EXPECT_DOUBLE_EQ(s.limits->rudder_max_rad, 35.0 * std::numbers::pi / 180.0);
  EXPECT_DOUBLE_EQ(s.limits->hysteresis_min_rad, 1.5 * std::numbers::pi / 180.0);
  EXPECT_EQ(s.limits->half_periods_max, 50U);
  EXPECT_DOUBLE_EQ(s.limits->time_limit_min_s, 30.0);
  EXPECT_EQ(s.limits->manual_link_loss, "heading_hold");

  vm_.on_key('v', 1.0);
  vm_.on_key(kKeyDown, 1.0);
  vm_.on_key(kKeyEnter, 1.0);
  ASSERT_EQ(vm_.current_vehicle(), "usv2");
  s = vm_.screen(1.0);
  ASSERT_TRUE(s.limits.has_value());
  EXPECT_DOUBLE_EQ(s.limits->time_limit_min_s, 45.0);
  EXPECT_DOUBLE_EQ(s.limits->rudder_max_rad, 0.5);
}

TEST_F(ViewModelTest, VehiclePickerEscapeKeepsCurrent) {
  vm_.on_telemetry("usv2", make_telemetry(200.0, 200.0, 1), 0.5);
  vm_.on_key('v', 1.0);
  vm_.on_key(kKeyDown, 1.0);
  vm_.on_key(kKeyEscape, 1.0);
  EXPECT_EQ(vm_.current_vehicle(), "usv1");
  EXPECT_EQ(vm_.screen(1.0).overlay, Overlay::kNone);
}

// ---- Events ------------------------------------------------------------------------------

TEST_F(ViewModelTest, ModeChangeEvents) {
  vm_.on_telemetry("usv1", make_telemetry(90.0, 90.0, 2, Mode::kSelfOscillation), 1.0);
  vm_.on_telemetry("usv1", make_telemetry(90.0, 90.0, 3, Mode::kFailsafe), 2.0);
  const Screen s = vm_.screen(2.0);
  const Event* e = find_event(s, "HEADING_HOLD -> SELF_OSCILLATION");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->text, "HEADING_HOLD -> SELF_OSCILLATION");
  EXPECT_DOUBLE_EQ(e->t_s, 1.0);
  EXPECT_EQ(e->severity, Severity::kWarning);
  e = find_event(s, "SELF_OSCILLATION -> FAILSAFE");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->severity, Severity::kAlarm);
}

TEST_F(ViewModelTest, LinkLossAndRecoveryEvents) {
  vm_.heartbeats(2.0);
  EXPECT_FALSE(has_event(vm_.screen(2.0), "link lost"));
  vm_.heartbeats(3.5);
  Screen s = vm_.screen(3.5);
  const Event* e = find_event(s, "link lost");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->severity, Severity::kAlarm);
  EXPECT_EQ(e->text, "link lost: no telemetry for 3.5 s");
  const std::size_t events = s.events.size();
  vm_.heartbeats(4.0);  // reported once
  EXPECT_EQ(vm_.screen(4.0).events.size(), events);

  vm_.on_telemetry("usv1", make_telemetry(90.0, 90.0, 2), 10.0);
  s = vm_.screen(10.0);
  e = find_event(s, "link recovered");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->severity, Severity::kGood);
  EXPECT_EQ(s.link, LinkState::kOk);
}

TEST_F(ViewModelTest, StatusHealthEvents) {
  AgentStatus st;
  st.version = "0.1.0";
  st.compass_healthy = true;
  vm_.on_status("usv1", st, 1.0);
  EXPECT_EQ(vm_.screen(1.0).status->version, "0.1.0");
  st.compass_healthy = false;
  vm_.on_status("usv1", st, 2.0);
  st.compass_healthy = true;
  vm_.on_status("usv1", st, 3.0);
  const Screen s = vm_.screen(3.0);
  EXPECT_EQ(find_event(s, "compass unhealthy")->severity, Severity::kAlarm);
  EXPECT_EQ(find_event(s, "compass healthy again")->severity, Severity::kGood);
}

TEST(ViewModelEvents, CappedAtMaxEvents) {
  ViewModelConfig config;
  config.max_events = 3;
  ViewModel vm(config);
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 1), 0.0);
  for (int i = 0; i < 10; ++i) vm.on_local_event(i, Severity::kNormal, "note " + std::to_string(i));
  const Screen s = vm.screen(10.0);
  ASSERT_EQ(s.events.size(), 3U);
  EXPECT_DOUBLE_EQ(s.events.back().t_s, 9.0);
  EXPECT_EQ(s.events.front().text, "note 7");
}

TEST(ViewModelEvents, NamesTheVehicleWithSeveral) {
  ViewModel vm(ViewModelConfig{});
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 1), 0.0);
  vm.on_telemetry("usv2", make_telemetry(0.0, 0.0, 1), 0.0);
  vm.on_telemetry("usv2", make_telemetry(0.0, 0.0, 2, Mode::kIdle), 0.1);
  EXPECT_TRUE(has_event(vm.screen(0.1), "usv2: HEADING_HOLD -> IDLE"));
}

// ---- The proposal's models ---------------------------------------------------------------

TEST_F(ViewModelTest, ThreeEstimatesSideBySideWithTheRefinedIntervals) {
  vm_.on_proposal("usv1", make_model_proposal(3), 1.0);
  const Screen s = vm_.screen(1.0);
  ASSERT_TRUE(s.model.has_value());
  const ModelPanel& m = *s.model;
  EXPECT_EQ(m.method, "REFINED");
  const char* names[] = {"PAPER DF", "CORRECTED DF", "REFINED"};
  const char* labels[] = {"paper", "corr", "refined"};
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(m.estimates[i].name, names[i]);
    EXPECT_EQ(m.estimates[i].label, labels[i]);
    EXPECT_EQ(m.estimates[i].method, static_cast<ModelMethod>(i));
    EXPECT_TRUE(m.estimates[i].available);
    EXPECT_TRUE(m.estimates[i].designable);
    EXPECT_EQ(m.estimates[i].current, i == 2) << i;
    EXPECT_EQ(m.estimates[i].has_intervals, i == 2) << i;
    EXPECT_EQ(m.estimates[i].reason, "");
  }
  EXPECT_EQ(m.estimates[0].inertia, "345");
  EXPECT_EQ(m.estimates[0].quadratic_drag, "790");
  EXPECT_EQ(m.estimates[0].linear_drag, "0");
  EXPECT_EQ(m.estimates[0].bias_torque, "1.10");
  EXPECT_EQ(m.estimates[1].inertia, "271");
  EXPECT_EQ(m.estimates[1].quadratic_drag, "1121");
  EXPECT_EQ(m.estimates[1].bias_torque, "1.09");
  EXPECT_EQ(m.estimates[2].inertia, "286 [281-291]");
  EXPECT_EQ(m.estimates[2].quadratic_drag, "1140 [1020-1260]");
  EXPECT_EQ(m.estimates[2].linear_drag, "0");  // k_r not kept: no interval
  EXPECT_EQ(m.estimates[2].bias_torque, "1.10 [1.05-1.15]");
  EXPECT_EQ(m.estimates[0].k_i, "22.1");
  EXPECT_EQ(m.estimates[1].k_p, "95.2");
  EXPECT_EQ(m.estimates[2].k_d, "219.9");
  EXPECT_EQ(m.omega, "0.534");
  EXPECT_EQ(m.design_omega, "0.450");
  EXPECT_TRUE(m.warnings.empty());
  EXPECT_EQ(s.proposal_status, "PENDING");
  EXPECT_EQ(s.proposal_severity, Severity::kWarning);
  EXPECT_TRUE(s.proposal_decidable);
  EXPECT_TRUE(has_event(s, "new gains proposal 3 from experiment 7 (REFINED model)"));
}

TEST_F(ViewModelTest, SmallAndNegativeEstimatesKeepThreeFigures) {
  Proposal p = make_model_proposal(3);
  p.estimates[2].bias_torque = {-0.5213, 0.04, -0.6021, -0.4407};
  p.estimates[2].linear_drag = {12.34, 3.0, 6.52, 18.16};
  p.estimates[0].bias_torque = exact(0.004321);
  p.estimates[1].inertia = exact(12345.6);
  p.estimates[1].quadratic_drag = exact(std::numeric_limits<double>::quiet_NaN());
  vm_.on_proposal("usv1", p, 1.0);
  const ModelPanel m = *vm_.screen(1.0).model;
  EXPECT_EQ(m.estimates[1].quadratic_drag, "?");  // a broken figure, not a crash
  EXPECT_EQ(m.estimates[2].bias_torque, "-0.521 [-0.602..-0.441]");
  EXPECT_EQ(m.estimates[2].linear_drag, "12.3 [6.5-18.2]");
  EXPECT_EQ(m.estimates[0].bias_torque, "0.004321");
  EXPECT_EQ(m.estimates[1].inertia, "12346");
}

TEST_F(ViewModelTest, UnavailableAndUndesignableEstimatesSayWhy) {
  Proposal p = make_model_proposal(3, ModelMethod::kCorrectedDf);
  p.estimates[2] = ModelEstimate{};
  p.estimates[2].reason = "refined fit did not converge in 40 iterations";
  p.estimates[0].designable = false;
  p.estimates[0].reason = "k_rr 790 below the design margin";
  vm_.on_proposal("usv1", p, 1.0);
  const Screen s = vm_.screen(1.0);
  const ModelPanel& m = *s.model;
  EXPECT_EQ(m.method, "CORRECTED DF");
  EXPECT_TRUE(m.estimates[1].current);
  EXPECT_FALSE(m.estimates[2].available);
  EXPECT_EQ(m.estimates[2].inertia, "-");
  EXPECT_EQ(m.estimates[2].quadratic_drag, "-");
  EXPECT_EQ(m.estimates[2].bias_torque, "-");
  EXPECT_EQ(m.estimates[2].k_i, "-");
  EXPECT_EQ(m.estimates[2].reason, "refined fit did not converge in 40 iterations");
  EXPECT_FALSE(m.fit.available);
  EXPECT_TRUE(m.estimates[0].available);
  EXPECT_FALSE(m.estimates[0].designable);
  EXPECT_EQ(m.estimates[0].inertia, "345");
  EXPECT_EQ(m.estimates[0].k_p, "-");
  EXPECT_EQ(m.estimates[0].reason, "no gains: k_rr 790 below the design margin");
  EXPECT_TRUE(m.warnings.empty());  // the refined fit failing is not a poor fit
}

TEST_F(ViewModelTest, FitVerdictWhiteOrPoor) {
  vm_.on_proposal("usv1", make_model_proposal(3), 1.0);
  FitView f = vm_.screen(1.0).model->fit;
  EXPECT_TRUE(f.available);
  EXPECT_EQ(f.nrmse, "0.061");
  EXPECT_EQ(f.residuals, "white");
  EXPECT_EQ(f.effective, "812/1200");
  EXPECT_FALSE(f.linear_drag_included);
  EXPECT_FALSE(f.poor);
  EXPECT_EQ(f.severity, Severity::kGood);

  Proposal p = make_model_proposal(4, ModelMethod::kCorrectedDf);
  p.fit.nrmse = 0.3104;
  p.fit.residuals_white = false;
  p.fit.linear_drag_included = true;
  p.fit.poor = true;
  p.fit.warning = "NRMSE 0.31 above 0.20: the model misses the recorded heading";
  vm_.on_proposal("usv1", p, 2.0);
  const Screen s = vm_.screen(2.0);
  f = s.model->fit;
  EXPECT_EQ(f.nrmse, "0.310");
  EXPECT_EQ(f.residuals, "coloured");
  EXPECT_TRUE(f.linear_drag_included);
  EXPECT_TRUE(f.poor);
  EXPECT_EQ(f.severity, Severity::kWarning);
  EXPECT_EQ(f.warning, p.fit.warning);
  ASSERT_EQ(s.model->warnings.size(), 1U);
  EXPECT_EQ(s.model->warnings[0],
            "refined fit POOR (NRMSE 0.310, residuals coloured): NRMSE 0.31 above 0.20: the "
            "model misses the recorded heading");
}

TEST_F(ViewModelTest, PredictedStepsForBothEstimatorsNominalMarked) {
  Proposal p = make_model_proposal(3);
  p.predicted_eb = {true, false, 0.0412, 12.94, 31.06, 0.8803, ""};
  vm_.on_proposal("usv1", p, 1.0);
  const ModelPanel m = *vm_.screen(1.0).model;
  const StepView& kf = m.steps[0];
  EXPECT_EQ(kf.estimator, "KF");
  EXPECT_TRUE(kf.in_use);  // the fixture's telemetry runs the Kalman filter
  EXPECT_TRUE(kf.stable);
  EXPECT_TRUE(kf.nominal);
  EXPECT_EQ(kf.overshoot, "0.75%");
  EXPECT_EQ(kf.first_max, "14.7s");
  EXPECT_EQ(kf.ratio, "1.00");
  EXPECT_EQ(kf.settling, "20.1s");
  EXPECT_EQ(kf.severity, Severity::kNormal);
  const StepView& eb = m.steps[1];
  EXPECT_EQ(eb.estimator, "EB");
  EXPECT_FALSE(eb.in_use);
  EXPECT_FALSE(eb.nominal);  // a simulation of the loop
  EXPECT_EQ(eb.overshoot, "4.12%");
  EXPECT_EQ(eb.first_max, "12.9s");
  EXPECT_EQ(eb.ratio, "0.88");
  EXPECT_EQ(eb.settling, "31.1s");
  EXPECT_TRUE(m.warnings.empty());
  EXPECT_EQ(eb.band, "");  // no intervals: no band shown
}

TEST_F(ViewModelTest, PredictedStepShowsTheOvershootBandOverTheIntervals) {
  Proposal p = make_model_proposal(3);
  p.predicted_kf = {true, false, 0.0024, 14.9, 25.0, 1.01, ""};
  p.predicted_kf.band_from_intervals = true;
  p.predicted_kf.overshoot_low = 0.0012;
  p.predicted_kf.overshoot_high = 0.0051;
  vm_.on_proposal("usv1", p, 1.0);
  EXPECT_EQ(vm_.screen(1.0).model->steps[0].band, "0.12-0.51%");
}

TEST_F(ViewModelTest, UnstableLoopWithTheEstimatorInUseIsAWarning) {
  Proposal p = make_model_proposal(3);
  p.predicted_kf.stable = false;
  p.predicted_kf.warning = "closed loop diverges with the 2 Hz compass";
  p.predicted_eb.stable = false;
  vm_.on_proposal("usv1", p, 1.0);
  Screen s = vm_.screen(1.0);
  EXPECT_FALSE(s.model->steps[0].stable);
  EXPECT_EQ(s.model->steps[0].severity, Severity::kWarning);
  EXPECT_EQ(s.model->steps[1].severity, Severity::kNormal);  // EB not in use
  ASSERT_EQ(s.model->warnings.size(), 1U);
  EXPECT_EQ(s.model->warnings[0],
            "KF (in use): loop predicted UNSTABLE with these gains: closed loop diverges with "
            "the 2 Hz compass");

  // The agent switches to EB: now EB's prediction is the one that matters.
  Telemetry t = make_telemetry(90.0, 90.0, 2);
  t.estimator = Estimator::kEulerBackward;
  vm_.on_telemetry("usv1", t, 1.1);
  s = vm_.screen(1.1);
  EXPECT_EQ(s.model->steps[0].severity, Severity::kNormal);
  EXPECT_EQ(s.model->steps[1].severity, Severity::kWarning);
  ASSERT_EQ(s.model->warnings.size(), 1U);
  EXPECT_EQ(s.model->warnings[0], "EB (in use): loop predicted UNSTABLE with these gains");
}

TEST(ViewModelModels, WithoutTelemetryBothEstimatorsCount) {
  ViewModel vm(ViewModelConfig{});
  Proposal p = make_model_proposal(3);
  p.predicted_eb.warning = "first maximum 1.6 x G_m's";
  vm.on_proposal("usv1", p, 1.0);
  const ModelPanel m = *vm.screen(1.0).model;
  EXPECT_TRUE(m.steps[0].in_use);
  EXPECT_TRUE(m.steps[1].in_use);
  ASSERT_EQ(m.warnings.size(), 1U);
  EXPECT_EQ(m.warnings[0], "EB: first maximum 1.6 x G_m's");
}

TEST_F(ViewModelTest, ApproveConfirmationListsTheMethodAndTheWarnings) {
  Proposal p = make_model_proposal(3);
  p.fit.poor = true;
  p.fit.warning = "residuals coloured";
  p.predicted_kf.stable = false;
  vm_.on_proposal("usv1", p, 1.0);
  vm_.on_key('a', 1.0);
  const Screen s = vm_.screen(1.0);
  ASSERT_EQ(s.overlay, Overlay::kConfirmApprove);
  ASSERT_EQ(s.overlay_severities.size(), s.overlay_lines.size());
  ASSERT_GE(s.overlay_lines.size(), 4U);
  EXPECT_EQ(s.overlay_lines[0],
            "gains from the REFINED model: I_r 286 [281-291]  k_rr 1140 [1020-1260]  tau* 1.10 "
            "[1.05-1.15]");
  EXPECT_EQ(s.overlay_severities[0], Severity::kNormal);
  EXPECT_EQ(s.overlay_lines[1],
            "refined fit POOR (NRMSE 0.061, residuals white): residuals coloured");
  EXPECT_EQ(s.overlay_severities[1], Severity::kWarning);
  EXPECT_EQ(s.overlay_lines[2], "KF (in use): loop predicted UNSTABLE with these gains");
  EXPECT_EQ(s.overlay_severities[2], Severity::kWarning);
  const std::string& kf = s.overlay_lines[s.overlay_lines.size() - 2];
  EXPECT_EQ(kf, "predicted 30 deg step, KF (in use): UNSTABLE");
  EXPECT_EQ(s.overlay_severities[s.overlay_lines.size() - 2], Severity::kWarning);
  EXPECT_EQ(s.overlay_lines.back(),
            "predicted 30 deg step, EB: overshoot 0.75%, first max 14.7s (1.00 x G_m), "
            "settling 20.1s; nominal: G_m's own figures, the loop not simulated");
  EXPECT_EQ(s.overlay_severities.back(), Severity::kNormal);
  // Still sends the captured id: the warnings inform, the operator decides.
  const auto cmds = vm_.on_key('y', 1.1);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].proposal_id, 3U);
}

// ---- Choosing the model ------------------------------------------------------------------

TEST_F(ViewModelTest, ChooseModelOverlaySendsTheCapturedProposal) {
  vm_.on_proposal("usv1", make_model_proposal(3), 1.0);
  EXPECT_TRUE(vm_.on_key('c', 1.0).empty());
  Screen s = vm_.screen(1.0);
  ASSERT_EQ(s.overlay, Overlay::kChooseModel);
  EXPECT_EQ(s.model_cursor, 2U);  // on the current one
  EXPECT_EQ(s.prompt,
            "design proposal 3 (experiment 7) for usv1 from which model? (1-3 or Up/Down, "
            "Enter: choose; Esc: cancel)");
  ASSERT_EQ(s.overlay_lines.size(), 3U);
  EXPECT_EQ(s.overlay_lines[1],
            "refined fit: NRMSE 0.061, residuals white, 812/1200 samples effective");
  EXPECT_EQ(s.overlay_lines[2],
            "Choosing sends CHOOSE_MODEL for proposal 3: the agent designs experiment 7 again "
            "from that model under a NEW proposal id. Proposal 3 is then superseded; approval "
            "('a') applies to the new proposal only.");
  EXPECT_EQ(s.footer, "1-3 choose  Up/Down move  Enter choose  Esc cancel");
  EXPECT_TRUE(vm_.on_key('x', 1.0).empty());  // no abort behind the overlay
  EXPECT_EQ(vm_.screen(1.0).overlay, Overlay::kChooseModel);

  const auto cmds = vm_.on_key('2', 1.2);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kChooseModel);
  EXPECT_EQ(cmds[0].proposal_id, 3U);
  EXPECT_EQ(cmds[0].model_method, ModelMethod::kCorrectedDf);
  EXPECT_EQ(cmds[0].vehicle_id, "usv1");
  s = vm_.screen(1.2);
  EXPECT_EQ(s.overlay, Overlay::kNone);
  EXPECT_EQ(s.pending,
            "choice of the CORRECTED DF model for proposal 3 sent, waiting for the agent");
  EXPECT_TRUE(has_event(s, "sent CHOOSE_MODEL 3 CORRECTED DF"));
  EXPECT_EQ(s.proposal_status, "PENDING  model choice sent");
}

TEST_F(ViewModelTest, ChooseModelWithTheCursor) {
  vm_.on_proposal("usv1", make_model_proposal(3), 1.0);
  vm_.on_key('c', 1.0);
  for (int i = 0; i < 3; ++i) vm_.on_key(kKeyUp, 1.0);
  EXPECT_EQ(vm_.screen(1.0).model_cursor, 0U);  // stops at the first
  vm_.on_key(kKeyDown, 1.0);
  vm_.on_key(kKeyDown, 1.0);
  vm_.on_key(kKeyDown, 1.0);
  EXPECT_EQ(vm_.screen(1.0).model_cursor, 2U);  // and at the last
  vm_.on_key(kKeyUp, 1.0);
  vm_.on_key(kKeyUp, 1.0);
  const auto cmds = vm_.on_key(kKeyEnter, 1.1);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].model_method, ModelMethod::kPaperDf);
  EXPECT_EQ(cmds[0].proposal_id, 3U);
}

TEST_F(ViewModelTest, ChoosingTheCurrentModelIsRefusedOnScreen) {
  vm_.on_proposal("usv1", make_model_proposal(3), 1.0);
  vm_.on_key('c', 1.0);
  EXPECT_TRUE(vm_.on_key('3', 1.0).empty());
  Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kChooseModel);
  EXPECT_EQ(s.prompt,
            "proposal 3 is already designed from the REFINED model: choose another, Esc cancels");
  vm_.on_key(kKeyUp, 1.0);  // moving restores the question
  EXPECT_NE(vm_.screen(1.0).prompt.find("from which model?"), std::string::npos);
}

TEST_F(ViewModelTest, AnUnavailableModelIsRefusedWithItsReason) {
  Proposal p = make_model_proposal(3, ModelMethod::kRefined);
  p.estimates[1] = ModelEstimate{};
  p.estimates[1].reason = "no applied-torque record in the experiment";
  p.estimates[0].designable = false;
  p.estimates[0].reason = "design frequency above the servo's bandwidth";
  vm_.on_proposal("usv1", p, 1.0);
  vm_.on_key('c', 1.0);
  EXPECT_TRUE(vm_.on_key('2', 1.0).empty());
  Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kChooseModel);
  EXPECT_EQ(s.prompt, "CORRECTED DF cannot be chosen: no applied-torque record in the experiment");
  const Event* e = find_event(s, "model choice for proposal 3: CORRECTED DF cannot be chosen");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->severity, Severity::kWarning);
  EXPECT_TRUE(vm_.on_key('1', 1.0).empty());
  EXPECT_EQ(vm_.screen(1.0).prompt,
            "PAPER DF cannot be chosen: no gains could be designed from it: design frequency "
            "above the servo's bandwidth");
  EXPECT_TRUE(vm_.on_key(kKeyEnter, 1.0).empty());  // the cursor is on PAPER DF
  EXPECT_TRUE(vm_.screen(1.0).pending.empty());
}

TEST_F(ViewModelTest, ChooseModelCancelSendsNothing) {
  vm_.on_proposal("usv1", make_model_proposal(3), 1.0);
  vm_.on_key('c', 1.0);
  EXPECT_TRUE(vm_.on_key(kKeyEscape, 1.0).empty());
  const Screen s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kNone);
  EXPECT_TRUE(has_event(s, "model choice for proposal 3 cancelled"));
  EXPECT_TRUE(s.pending.empty());
  EXPECT_TRUE(s.proposal_decidable);
}

TEST_F(ViewModelTest, ANewProposalWhileChoosingClosesTheOverlay) {
  vm_.on_proposal("usv1", make_model_proposal(3), 1.0);
  vm_.on_key('c', 1.0);
  vm_.on_proposal("usv1", make_model_proposal(4), 1.1);
  const Screen s = vm_.screen(1.1);
  EXPECT_EQ(s.overlay, Overlay::kNone);
  const Event* e = find_event(
      s, "proposal 4 arrived while choosing a model for proposal 3: dialog closed, nothing sent");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->severity, Severity::kWarning);
  EXPECT_TRUE(vm_.on_key('2', 1.2).empty());
  // Opened again, it captures the new one.
  vm_.on_key('c', 1.3);
  const auto cmds = vm_.on_key('1', 1.3);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].proposal_id, 4U);
}

TEST_F(ViewModelTest, ChooseModelNeedsAPendingProposal) {
  EXPECT_TRUE(vm_.on_key('c', 1.0).empty());
  EXPECT_EQ(vm_.screen(1.0).overlay, Overlay::kNone);
  EXPECT_TRUE(has_event(vm_.screen(1.0), "model choice: no pending proposal"));
  vm_.on_proposal("usv1", make_model_proposal(3, ModelMethod::kRefined), 1.0);
  vm_.on_proposal(
      "usv1",
      [] {
        Proposal p = make_model_proposal(3);
        p.state = ProposalState::kApproved;
        return p;
      }(),
      1.1);
  EXPECT_TRUE(vm_.on_key('c', 1.2).empty());
  EXPECT_EQ(vm_.screen(1.2).overlay, Overlay::kNone);
  EXPECT_TRUE(
      has_event(vm_.screen(1.2), "model choice: no pending proposal (proposal 3 APPROVED)"));
}

// The flow on the wire: CHOOSE_MODEL, the ack "new proposal 4 ...", the old one published as
// SUPERSEDED, then the new one PENDING. At no point can 'a' approve proposal 3.
TEST_F(ViewModelTest, ASupersededProposalIsNeverApproved) {
  vm_.on_proposal("usv1", make_model_proposal(3), 1.0);
  vm_.on_key('c', 1.0);
  const auto choose = vm_.on_key('2', 1.0);
  ASSERT_EQ(choose.size(), 1U);

  // Sent, not answered: deciding on 3 waits.
  EXPECT_TRUE(vm_.on_key('a', 1.1).empty());
  Screen s = vm_.screen(1.1);
  EXPECT_EQ(s.overlay, Overlay::kNone);
  EXPECT_FALSE(s.proposal_decidable);
  EXPECT_TRUE(has_event(s, "proposal 3: the model choice waits for the agent"));
  EXPECT_TRUE(vm_.on_key('r', 1.1).empty());
  EXPECT_EQ(vm_.screen(1.1).overlay, Overlay::kNone);
  EXPECT_TRUE(vm_.on_key('c', 1.1).empty());
  EXPECT_EQ(vm_.screen(1.1).overlay, Overlay::kNone);

  // Accepted: 3 is superseded before its SUPERSEDED arrives.
  vm_.on_ack("usv1",
             {choose[0].command_id, "ground", 1, CommandKind::kChooseModel, AckResult::kAccepted,
              "new proposal 4 from the corrected DF model"},
             1.2);
  s = vm_.screen(1.2);
  EXPECT_TRUE(has_event(s,
                        "agent accepted CHOOSE_MODEL 3 CORRECTED DF (new proposal 4 from the "
                        "corrected DF model)"));
  EXPECT_EQ(s.proposal_status, "SUPERSEDED  new proposal follows");
  EXPECT_EQ(s.proposal_severity, Severity::kNormal);
  EXPECT_FALSE(s.proposal_decidable);
  EXPECT_FALSE(s.gains[0].proposed.has_value());  // its gains are no longer on offer
  EXPECT_TRUE(vm_.on_key('a', 1.2).empty());
  EXPECT_EQ(vm_.screen(1.2).overlay, Overlay::kNone);
  EXPECT_TRUE(has_event(vm_.screen(1.2), "proposal 3 was superseded by the model choice"));
  EXPECT_TRUE(vm_.on_key('y', 1.2).empty());

  // The agent's SUPERSEDED for 3.
  Proposal old = make_model_proposal(3);
  old.state = ProposalState::kSuperseded;
  vm_.on_proposal("usv1", old, 1.3);
  s = vm_.screen(1.3);
  EXPECT_EQ(s.proposal_status, "SUPERSEDED");
  EXPECT_TRUE(has_event(s, "proposal 3 SUPERSEDED"));
  EXPECT_TRUE(vm_.on_key('a', 1.3).empty());
  EXPECT_EQ(vm_.screen(1.3).overlay, Overlay::kNone);
  EXPECT_TRUE(has_event(vm_.screen(1.3), "proposal 3 was superseded, the new one follows"));

  // The new one: approvable, and approval carries its id.
  vm_.on_proposal("usv1", make_model_proposal(4, ModelMethod::kCorrectedDf), 1.4);
  s = vm_.screen(1.4);
  EXPECT_EQ(s.proposal->proposal_id, 4U);
  EXPECT_EQ(s.proposal_status, "PENDING  replaces #3");
  EXPECT_EQ(s.model->method, "CORRECTED DF");
  EXPECT_TRUE(s.proposal_decidable);
  EXPECT_TRUE(has_event(s, "new gains proposal 4 from experiment 7 (CORRECTED DF model)"));
  ASSERT_TRUE(s.gains[0].proposed.has_value());
  EXPECT_DOUBLE_EQ(*s.gains[0].proposed, 17.4);

  // A late copy of 3's SUPERSEDED does not hide 4.
  vm_.on_proposal("usv1", old, 1.45);
  EXPECT_EQ(vm_.screen(1.45).proposal->proposal_id, 4U);

  vm_.on_key('a', 1.5);
  s = vm_.screen(1.5);
  ASSERT_EQ(s.overlay, Overlay::kConfirmApprove);
  EXPECT_NE(s.prompt.find("approve proposal 4"), std::string::npos);
  EXPECT_EQ(s.overlay_lines[0], "gains from the CORRECTED DF model: I_r 271  k_rr 1121  tau* 1.09");
  EXPECT_EQ(s.overlay_lines[1],
            "refined fit: NRMSE 0.061, residuals white, 812/1200 samples effective");
  const auto approve = vm_.on_key('y', 1.5);
  ASSERT_EQ(approve.size(), 1U);
  EXPECT_EQ(approve[0].kind, CommandKind::kApprove);
  EXPECT_EQ(approve[0].proposal_id, 4U);
}

// Keep-last 1: a reader may see the new proposal without the old one's SUPERSEDED.
TEST_F(ViewModelTest, TheNewProposalAloneReplacesTheOld) {
  vm_.on_proposal("usv1", make_model_proposal(3), 1.0);
  vm_.on_key('a', 1.0);
  vm_.on_proposal("usv1", make_model_proposal(4, ModelMethod::kPaperDf), 1.1);
  EXPECT_EQ(vm_.screen(1.1).overlay, Overlay::kNone);  // the dialog for 3 closed
  EXPECT_TRUE(vm_.on_key('y', 1.1).empty());
  const Screen s = vm_.screen(1.1);
  EXPECT_EQ(s.proposal_status, "PENDING  replaces #3");
  vm_.on_key('a', 1.2);
  const auto cmds = vm_.on_key('y', 1.2);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].proposal_id, 4U);
}

TEST_F(ViewModelTest, ARefusedModelChoiceLeavesTheProposalDecidable) {
  vm_.on_proposal("usv1", make_model_proposal(3), 1.0);
  vm_.on_key('c', 1.0);
  const auto choose = vm_.on_key('1', 1.0);
  ASSERT_EQ(choose.size(), 1U);
  vm_.on_ack("usv1",
             {choose[0].command_id, "ground", 1, CommandKind::kChooseModel, AckResult::kRejected,
              "paper DF model unusable: k_rr not positive"},
             1.2);
  const Screen s = vm_.screen(1.2);
  EXPECT_TRUE(has_event(s, "agent rejected CHOOSE_MODEL 3 PAPER DF: paper DF model unusable"));
  EXPECT_EQ(s.proposal_status, "PENDING");
  EXPECT_TRUE(s.proposal_decidable);
  vm_.on_key('a', 1.3);
  const auto cmds = vm_.on_key('y', 1.3);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].proposal_id, 3U);
}

// An answer that never comes blocks deciding for 10 s; then the agent's own id check decides.
TEST_F(ViewModelTest, AnUnansweredModelChoiceBlocksForTenSeconds) {
  vm_.on_proposal("usv1", make_model_proposal(3), 1.0);
  vm_.on_key('c', 1.0);
  ASSERT_EQ(vm_.on_key('2', 1.0).size(), 1U);
  EXPECT_FALSE(vm_.screen(10.9).proposal_decidable);
  vm_.on_key('a', 10.9);
  EXPECT_EQ(vm_.screen(10.9).overlay, Overlay::kNone);
  EXPECT_TRUE(vm_.screen(11.1).proposal_decidable);
  vm_.on_key('a', 11.1);
  EXPECT_EQ(vm_.screen(11.1).overlay, Overlay::kConfirmApprove);
}

TEST_F(ViewModelTest, ProposalStatusTexts) {
  const std::pair<ProposalState, std::pair<const char*, Severity>> cases[] = {
      {ProposalState::kPending, {"PENDING", Severity::kWarning}},
      {ProposalState::kApproved, {"APPROVED", Severity::kGood}},
      {ProposalState::kRejected, {"REJECTED", Severity::kNormal}},
      {ProposalState::kSuperseded, {"SUPERSEDED", Severity::kNormal}},
      {ProposalState::kApproving, {"APPROVING", Severity::kNormal}},
  };
  std::uint32_t id = 10;
  for (const auto& [state, expected] : cases) {
    Proposal p = make_model_proposal(id++);
    p.state = state;
    vm_.on_proposal("usv1", p, 1.0);
    const Screen s = vm_.screen(1.0);
    EXPECT_EQ(s.proposal_status, expected.first);
    EXPECT_EQ(s.proposal_severity, expected.second) << expected.first;
    EXPECT_EQ(s.proposal_decidable, state == ProposalState::kPending) << expected.first;
  }
}

TEST_F(ViewModelTest, FooterNamesTheModelKey) {
  EXPECT_NE(vm_.screen(1.0).footer.find("c model"), std::string::npos);
}

// ---- Replay and heartbeat ----------------------------------------------------------------

TEST(ViewModelReplay, CommandsDisabled) {
  ViewModelConfig config;
  config.replay = true;
  ViewModel vm(config);
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 1, Mode::kSelfOscillation), 0.0);
  vm.on_proposal("usv1", make_proposal(3), 0.0);
  for (int key : {'h', 'e', 'x', 'i', 'm', 'f', 'a', 'r', 'c'}) {
    EXPECT_TRUE(vm.on_key(key, 1.0).empty()) << static_cast<char>(key);
    EXPECT_TRUE(vm.on_key('y', 1.0).empty());
    EXPECT_EQ(vm.screen(1.0).overlay, Overlay::kNone);
  }
  const Screen s = vm.screen(1.0);
  EXPECT_TRUE(s.replay);
  const Event* e = find_event(s, "replay: commands are disabled");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->text, "replay: commands are disabled");
  EXPECT_NE(s.footer.find("REPLAY"), std::string::npos);
  EXPECT_TRUE(vm.heartbeats(1.0).empty());
  EXPECT_TRUE(vm.heartbeats(5.0).empty());

  vm.on_key('?', 1.0);
  EXPECT_EQ(vm.screen(1.0).overlay, Overlay::kHelp);
  vm.on_key(kKeyEscape, 1.0);
  vm.on_key('q', 1.0);  // no confirmation: a replay cannot stop an experiment
  EXPECT_TRUE(vm.quit_requested());
}

TEST(ViewModelHeartbeat, AtMostOncePerSecond) {
  ViewModel vm(ViewModelConfig{});
  EXPECT_TRUE(vm.heartbeats(0.0).empty());  // no vehicle yet
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 1), 0.0);
  std::vector<double> sent;
  for (int i = 0; i <= 50; ++i) {
    const double t = 0.1 + 0.05 * i;
    const auto hb = vm.heartbeats(t);
    if (!hb.empty()) {
      ASSERT_EQ(hb.size(), 1U);
      EXPECT_EQ(hb[0].vehicle_id, "usv1");
      sent.push_back(t);
    }
  }
  ASSERT_EQ(sent.size(), 3U);
  EXPECT_NEAR(sent[0], 0.1, 1e-9);
  EXPECT_NEAR(sent[1], 1.1, 1e-9);
  EXPECT_NEAR(sent[2], 2.1, 1e-9);
  EXPECT_TRUE(vm.screen(2.6).pending.empty());  // heartbeats are not "pending"
}

// ---- An operator's trust: alarms, stale values, the chart, the event log -------------------

namespace trust {

// The telemetry seq / time of a stream at 8 Hz.
void stream(ViewModel& vm, const std::vector<double>& headings_deg, double reference_deg,
            Mode mode = Mode::kHeadingHold, double t0 = 0.0, std::uint32_t seq0 = 1) {
  for (std::size_t i = 0; i < headings_deg.size(); ++i) {
    Telemetry t =
        make_telemetry(headings_deg[i], reference_deg, seq0 + static_cast<std::uint32_t>(i), mode);
    t.relay_hysteresis_rad = 10.0 * kDeg;
    vm.on_telemetry("usv1", t, t0 + 0.125 * static_cast<double>(i));
  }
}

}  // namespace trust

TEST(ViewModelChart, HeadingIsContinuousOverTheNorthCrossing) {
  ViewModel vm(ViewModelConfig{});
  // 350 -> 10 deg through north, reference 0: no 360 deg jump, the reference beside it.
  trust::stream(vm, {350.0, 355.0, 359.0, 2.0, 6.0, 10.0}, 0.0);
  const Screen s = vm.screen(1.0);
  ASSERT_EQ(s.heading_chart.size(), 6U);
  const double expected[] = {350.0, 355.0, 359.0, 362.0, 366.0, 370.0};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_NEAR(s.heading_chart[i].a, expected[i], 1e-9) << i;
    EXPECT_NEAR(s.heading_chart[i].b, 360.0, 1e-9) << i;  // reference 0 = 360 beside it
    EXPECT_DOUBLE_EQ(s.heading_chart[i].band, 0.0);       // no experiment: no band
  }
  // The numbers on the screen stay compass values.
  EXPECT_NEAR(s.heading_deg, 10.0, 1e-9);
  EXPECT_NEAR(s.error_deg, -10.0, 1e-9);
}

TEST(ViewModelChart, AFullTurnReadsAsOneAndTheRelayBandShowsInAnExperiment) {
  ViewModel vm(ViewModelConfig{});
  std::vector<double> turn;
  for (int i = 0; i <= 40; ++i) turn.push_back(std::fmod(10.0 * i, 360.0));  // 0..400 deg
  trust::stream(vm, turn, 0.0, Mode::kSelfOscillation);
  const Screen s = vm.screen(5.0);
  ASSERT_EQ(s.heading_chart.size(), 41U);
  EXPECT_NEAR(s.heading_chart.back().a, 400.0, 1e-9);
  EXPECT_NEAR(s.heading_chart.back().band, 10.0, 1e-9);  // x_a [deg]
}

TEST(ViewModelAlarms, LinkLossIsAStandingAlarmThatRingsOnceAndMarksValuesStale) {
  ViewModel vm(ViewModelConfig{});
  trust::stream(vm, {90.0}, 90.0);
  Screen s = vm.screen(0.2);
  EXPECT_TRUE(s.alarms.empty());
  EXPECT_FALSE(s.stale);
  EXPECT_EQ(s.alarms_raised, 0U);
  s = vm.screen(4.0);  // lost after 3 s
  ASSERT_EQ(s.alarms.size(), 1U);
  EXPECT_EQ(s.alarms[0].name, "LINK LOST");
  EXPECT_EQ(s.alarms[0].detail, "4 s");
  EXPECT_EQ(s.alarms[0].severity, Severity::kAlarm);
  EXPECT_EQ(s.alarms_raised, 1U);
  EXPECT_TRUE(s.stale);
  EXPECT_NEAR(s.values_age_s, 4.0, 1e-9);
  EXPECT_EQ(s.stale_reason, "LINK LOST");
  // The same alarm a frame later does not ring again; its figure runs on.
  s = vm.screen(9.0);
  EXPECT_EQ(s.alarms_raised, 1U);
  EXPECT_EQ(s.alarms[0].detail, "9 s");
  // Back, then lost again: a new alarm.
  trust::stream(vm, {90.0}, 90.0, Mode::kHeadingHold, 10.0, 2);
  s = vm.screen(10.1);
  EXPECT_TRUE(s.alarms.empty());
  EXPECT_FALSE(s.stale);
  s = vm.screen(14.0);
  EXPECT_EQ(s.alarms_raised, 2U);
}

TEST(ViewModelAlarms, FailsafeCompassAndValidationAlarmsInOneList) {
  ViewModel vm(ViewModelConfig{});
  trust::stream(vm, {90.0}, 90.0, Mode::kFailsafe);
  AgentStatus st;
  st.compass_healthy = false;
  vm.on_status("usv1", st, 0.1);
  ActiveGains g = make_active(3);
  g.validation.state = ValidationState::kOutside;
  vm.on_active_gains("usv1", g, 0.1);
  const Screen s = vm.screen(0.2);
  ASSERT_EQ(s.alarms.size(), 3U);
  EXPECT_EQ(s.alarms[0].name, "FAILSAFE");
  EXPECT_EQ(s.alarms[1].name, "COMPASS STALE");
  EXPECT_EQ(s.alarms[2].name, "VALIDATION OUTSIDE");
  EXPECT_EQ(s.alarms_raised, 3U);
}

TEST(ViewModelAlarms, AWaitingProposalIsFlaggedUntilDecided) {
  ViewModel vm(ViewModelConfig{});
  trust::stream(vm, {90.0}, 90.0);
  vm.on_proposal("usv1", make_proposal(3), 0.1);
  EXPECT_EQ(vm.screen(0.2).proposal_flag, "PROPOSAL #3 WAITING");
  vm.on_proposal("usv1", make_proposal(3, ProposalState::kRejected), 0.3);
  EXPECT_EQ(vm.screen(0.4).proposal_flag, "");
}

TEST(ViewModelAlarms, AgentTimeShownWhenTheAgentRunsFaster) {
  ViewModel vm(ViewModelConfig{});
  Telemetry t = make_telemetry(90.0, 90.0, 1);
  t.loop_time_s = 100.0;
  vm.on_telemetry("usv1", t, 10.0);
  EXPECT_FALSE(vm.screen(10.0).show_agent_time);
  AgentStatus st;
  st.compass_healthy = true;
  st.speed_factor = 4.0;
  vm.on_status("usv1", st, 10.0);
  const Screen s = vm.screen(10.5);
  EXPECT_TRUE(s.show_agent_time);
  EXPECT_NEAR(s.agent_time_s, 102.0, 1e-9);  // 0.5 s of station time at x4
  EXPECT_DOUBLE_EQ(s.speed_factor, 4.0);
  vm.on_local_event(10.5, Severity::kNormal, "a note");
  ASSERT_TRUE(find_event(vm.screen(10.5), "a note")->agent_t_s.has_value());
  EXPECT_NEAR(*find_event(vm.screen(10.5), "a note")->agent_t_s, 102.0, 1e-9);
}

TEST(ViewModelLog, RepeatsFoldAndOverrunsFoldThoughTheirCountChanges) {
  ViewModel vm(ViewModelConfig{});
  trust::stream(vm, {90.0}, 90.0);
  for (int i = 0; i < 12; ++i) vm.on_local_event(1.0 + i, Severity::kWarning, "same thing");
  AgentStatus st;
  st.compass_healthy = true;
  for (std::uint64_t n = 0; n < 5; ++n) {
    st.overruns = 3 * n;
    vm.on_status("usv1", st, 20.0 + static_cast<double>(n));
  }
  const Screen s = vm.screen(30.0);
  const Event* same = find_event(s, "same thing");
  ASSERT_NE(same, nullptr);
  EXPECT_EQ(same->repeats, 12U);
  EXPECT_DOUBLE_EQ(same->t_s, 12.0);  // the newest
  const Event* overruns = find_event(s, "control loop overruns");
  ASSERT_NE(overruns, nullptr);
  EXPECT_EQ(overruns->repeats, 4U);
  EXPECT_EQ(overruns->text, "control loop overruns: 12");
}

TEST(ViewModelLog, FilterSelectionAndDetailViewReadTheFullText) {
  ViewModel vm(ViewModelConfig{});
  trust::stream(vm, {90.0}, 90.0);
  const std::string long_text =
      "agent rejected START_EXPERIMENT: experiment: relay_rudder must be in (0, 35 deg] (the "
      "rudder limit), got 50 deg";
  vm.on_local_event(1.0, Severity::kWarning, long_text);
  vm.on_local_event(2.0, Severity::kNormal, "an info line");
  vm.on_local_event(3.0, Severity::kAlarm, "an alarm line");
  Screen s = vm.screen(3.0);
  const std::size_t all = s.events.size();
  EXPECT_FALSE(s.event_selected.has_value());

  // Up twice selects the long line; Enter shows all of it.
  vm.on_key(kKeyUp, 3.0);
  vm.on_key(kKeyUp, 3.0);
  vm.on_key(kKeyUp, 3.0);
  s = vm.screen(3.0);
  ASSERT_TRUE(s.event_selected.has_value());
  EXPECT_EQ(s.events[*s.event_selected].text, long_text);
  vm.on_key(kKeyEnter, 3.0);
  s = vm.screen(3.0);
  EXPECT_EQ(s.overlay, Overlay::kEventDetail);
  ASSERT_FALSE(s.overlay_lines.empty());
  EXPECT_EQ(s.overlay_lines[0], long_text);
  EXPECT_EQ(s.overlay_severities[0], Severity::kWarning);
  vm.on_key(kKeyDown, 3.0);  // the next line, in the same view
  EXPECT_EQ(vm.screen(3.0).overlay_lines[0], "an info line");
  vm.on_key(kKeyEscape, 3.0);
  EXPECT_EQ(vm.screen(3.0).overlay, Overlay::kNone);

  // New events do not move the selection; End follows the newest again.
  vm.on_local_event(4.0, Severity::kNormal, "newer");
  s = vm.screen(4.0);
  ASSERT_TRUE(s.event_selected.has_value());
  EXPECT_EQ(s.events[*s.event_selected].text, "an info line");
  vm.on_key(kKeyEnd, 4.0);
  EXPECT_FALSE(vm.screen(4.0).event_selected.has_value());

  // 'l': warnings and alarms, then alarms only, then all.
  vm.on_key('l', 4.0);
  s = vm.screen(4.0);
  EXPECT_EQ(s.event_filter, EventFilter::kWarnings);
  ASSERT_EQ(s.events.size(), 2U);
  EXPECT_EQ(s.events_hidden, all + 1 - 2);
  vm.on_key('l', 4.0);
  s = vm.screen(4.0);
  EXPECT_EQ(s.event_filter, EventFilter::kAlarms);
  ASSERT_EQ(s.events.size(), 1U);
  EXPECT_EQ(s.events[0].text, "an alarm line");
  vm.on_key('l', 4.0);
  EXPECT_EQ(vm.screen(4.0).events.size(), all + 1);
}

TEST(ViewModelKeysNow, ActionsTheAgentWouldRefuseAreUnavailable) {
  ViewModel vm(ViewModelConfig{});
  trust::stream(vm, {90.0}, 90.0, Mode::kSelfOscillation);
  vm.on_proposal("usv1", make_proposal(3), 0.1);
  const Screen s = vm.screen(0.2);
  auto hint = [&](const std::string& key) {
    for (const KeyHint& k : s.keys) {
      if (k.key == key) return k;
    }
    return KeyHint{};
  };
  EXPECT_TRUE(hint("x").available);   // the experiment can be aborted
  EXPECT_FALSE(hint("e").available);  // one runs already
  EXPECT_FALSE(hint("a").available);  // the agent refuses approvals during an experiment
  EXPECT_FALSE(hint("s").available);
  EXPECT_EQ(s.footer.find("a approve"), std::string::npos);
  EXPECT_NE(s.footer.find("x ABORT"), std::string::npos);
  // Pressing one says why and opens nothing.
  EXPECT_TRUE(vm.on_key('a', 0.3).empty());
  EXPECT_EQ(vm.screen(0.3).overlay, Overlay::kNone);
  EXPECT_TRUE(has_event(vm.screen(0.3), "approve: not while an experiment runs: nothing sent"));
}

// A viewer identity: the station watches, every command key is unavailable with the reason,
// nothing is sent, no heartbeat either, and the header says VIEW ONLY.
TEST(ViewModelKeysNow, AViewerSendsNothing) {
  ViewModelConfig config;
  config.read_only = "view only: identity 'desk' is a viewer";
  ViewModel vm(config);
  trust::stream(vm, {90.0}, 90.0);
  vm.on_proposal("usv1", make_proposal(3), 0.1);
  const Screen s = vm.screen(0.2);
  EXPECT_TRUE(s.read_only);
  int available = 0;
  for (const KeyHint& k : s.keys) available += k.available ? 1 : 0;
  EXPECT_EQ(available, 4) << s.footer;  // vehicle, log, help, quit
  EXPECT_EQ(s.footer, "v vehicle  l log  ? help  q quit");
  for (int key : {'h', 'e', 'x', 'i', 'm', 'f', 'a', 'r', 'c', 's', 'u'}) {
    EXPECT_TRUE(vm.on_key(key, 0.3).empty()) << static_cast<char>(key);
    EXPECT_EQ(vm.screen(0.3).overlay, Overlay::kNone) << static_cast<char>(key);
  }
  EXPECT_TRUE(has_event(vm.screen(0.3), "view only: identity 'desk' is a viewer: nothing sent"));
  EXPECT_TRUE(vm.heartbeats(0.4).empty());
  EXPECT_TRUE(vm.heartbeats(5.0).empty());
}

TEST(ViewModelKeysNow, QuitAsksWhileAProposalWaits) {
  ViewModel vm(ViewModelConfig{});
  trust::stream(vm, {90.0}, 90.0);
  vm.on_proposal("usv1", make_proposal(3), 0.1);
  vm.on_key('q', 0.2);
  EXPECT_FALSE(vm.quit_requested());
  const Screen s = vm.screen(0.2);
  EXPECT_EQ(s.overlay, Overlay::kConfirmQuit);
  EXPECT_NE(s.prompt.find("a proposal waits for a decision (usv1 #3)"), std::string::npos)
      << s.prompt;
  vm.on_key('n', 0.2);
  EXPECT_FALSE(vm.quit_requested());
  vm.on_key('q', 0.3);
  vm.on_key('y', 0.3);
  EXPECT_TRUE(vm.quit_requested());
}

TEST(ViewModelKeysNow, HelpHasTheGlossaryAndReplayHasItsOwnKeys) {
  ViewModel live(ViewModelConfig{});
  live.on_key('?', 0.0);
  Screen s = live.screen(0.0);
  auto has_line = [&](const std::string& text) {
    return std::any_of(s.overlay_lines.begin(), s.overlay_lines.end(),
                       [&](const std::string& l) { return l.find(text) != std::string::npos; });
  };
  EXPECT_TRUE(has_line("X_m    oscillation amplitude"));
  EXPECT_TRUE(has_line("w      oscillation frequency"));
  EXPECT_TRUE(has_line("tau*   bias torque"));
  EXPECT_TRUE(has_line("x      ABORT"));
  // Help scrolls.
  live.on_key(kKeyDown, 0.0);
  live.on_key(kKeyDown, 0.0);
  EXPECT_EQ(live.screen(0.0).overlay_scroll, 2U);

  ViewModelConfig config;
  config.replay = true;
  ViewModel replay(config);
  replay.on_key('?', 0.0);
  s = replay.screen(0.0);
  EXPECT_TRUE(has_line("space  pause / play"));
  EXPECT_FALSE(has_line("x      ABORT"));
  EXPECT_TRUE(has_line("X_m    oscillation amplitude"));
}

TEST(ViewModelReplay, RecordedCommandsAndEveryStationsAcksAreEvents) {
  ViewModelConfig config;
  config.replay = true;
  ViewModel vm(config);
  trust::stream(vm, {90.0}, 90.0);
  CommandOut c;
  c.command_id = 4;
  c.kind = CommandKind::kSetHeading;
  c.heading_rad = 45.0 * kDeg;
  vm.on_recorded_command("usv1", "ground-deck-12", c, 1.0);
  vm.on_recorded_command("usv1", "ground-deck-12", c, 1.5);  // a resend, recorded too
  vm.on_ack(
      "usv1",
      {4, "ground-deck-12", 99, CommandKind::kSetHeading, AckResult::kRejected, "mode is IDLE"},
      1.1);
  vm.on_ack(
      "usv1",
      {4, "ground-deck-12", 99, CommandKind::kSetHeading, AckResult::kRejected, "mode is IDLE"},
      1.6);  // the answer to the resend
  const Screen s = vm.screen(1.7);
  EXPECT_EQ(std::count_if(s.events.begin(), s.events.end(),
                          [](const Event& e) { return e.text.find("(#4)") != std::string::npos; }),
            2);
  const Event* sent = find_event(s, "ground-deck-12 sent SET_HEADING 45.0 deg (#4)");
  ASSERT_NE(sent, nullptr);
  const Event* ack =
      find_event(s, "agent rejected SET_HEADING of ground-deck-12 (#4): mode is IDLE");
  ASSERT_NE(ack, nullptr);
  EXPECT_EQ(ack->severity, Severity::kWarning);
}

TEST_F(ViewModelTest, GainRowsCarryTheirUnits) {
  const Screen s = vm_.screen(0.1);
  ASSERT_EQ(s.gains.size(), 6U);
  EXPECT_EQ(s.gains[0].unit, "V rad/(rad s)");
  EXPECT_EQ(s.gains[1].unit, "V rad/rad");
  EXPECT_EQ(s.gains[4].unit, "deg/s");
  EXPECT_EQ(s.gains[5].unit, "V rad");
}

TEST(ViewModelAlarms, AnAgentThatLeftIsStoppedNotJustLateAndComesBack) {
  ViewModel vm(ViewModelConfig{});
  vm.on_telemetry_writers(1, 0.0);
  trust::stream(vm, {90.0}, 90.0);
  vm.on_telemetry_writers(0, 0.5);  // a clean exit: at once, before the link timeout
  Screen s = vm.screen(0.6);
  ASSERT_EQ(s.alarms.size(), 1U);
  EXPECT_EQ(s.alarms[0].name, "AGENT STOPPED");
  EXPECT_TRUE(s.stale);
  EXPECT_EQ(s.stale_reason, "AGENT STOPPED");
  EXPECT_TRUE(has_event(s, "agent stopped: its telemetry writer left"));
  vm.heartbeats(5.0);  // where the station's time passes: no link-lost event on top
  s = vm.screen(5.0);  // still that, not LINK LOST
  ASSERT_EQ(s.alarms.size(), 1U);
  EXPECT_EQ(s.alarms[0].name, "AGENT STOPPED");
  EXPECT_FALSE(has_event(s, "link lost"));
  vm.on_local_event(5.0, Severity::kNormal, "after the stop");
  EXPECT_FALSE(find_event(vm.screen(5.0), "after the stop")->agent_t_s.has_value());
  vm.on_telemetry_writers(1, 6.0);
  trust::stream(vm, {91.0}, 90.0, Mode::kHeadingHold, 6.1, 2);
  s = vm.screen(6.2);
  EXPECT_TRUE(s.alarms.empty());
  EXPECT_FALSE(s.stale);
  // A link cut: telemetry stops, the writer's lease runs out 30 s later. That is the link.
  vm.on_telemetry_writers(0, 36.1);
  s = vm.screen(36.2);
  ASSERT_EQ(s.alarms.size(), 1U);
  EXPECT_EQ(s.alarms[0].name, "LINK LOST");
  EXPECT_EQ(s.stale_reason, "LINK LOST");
}

TEST_F(ViewModelTest, ACommandGivenUpIsNotDeliveredAndALostLinkWarnsFirst) {
  const auto cmds = type(vm_, "iy");
  ASSERT_EQ(cmds.size(), 1U);
  vm_.on_not_delivered(cmds[0].command_id, 6.0);
  Screen s = vm_.screen(6.0);
  EXPECT_TRUE(s.pending.empty());
  const Event* e = find_event(s, "IDLE not delivered: no answer from the agent");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->severity, Severity::kWarning);
  // A late ack after that is not shown as an answer to a pending command.
  vm_.on_ack("usv1",
             {cmds[0].command_id, "ground", 1, CommandKind::kIdle, AckResult::kAccepted, ""}, 6.5);
  EXPECT_FALSE(has_event(vm_.screen(6.5), "agent accepted IDLE"));
  // The link is LOST (last telemetry at 0 s): a command key says so before anything is sent.
  vm_.on_key('h', 7.0);
  s = vm_.screen(7.0);
  EXPECT_TRUE(has_event(s, "the link to usv1 is LOST (7 s)"));
  EXPECT_EQ(s.overlay, Overlay::kHeadingForm);
}

namespace trust {
// The shipped boat's limits (config/charlie.json), as the agent publishes them.
AgentLimits charlie_limits() {
  AgentLimits l;
  l.rudder_max_rad = 35.0 * kDeg;
  l.safety_band_rad = 60.0 * kDeg;
  l.relay_default_rad = 25.0 * kDeg;
  l.relay_min_rad = 0.0;
  l.relay_max_rad = 35.0 * kDeg;
  l.hysteresis_default_rad = 10.0 * kDeg;
  l.hysteresis_min_rad = 1.5 * kDeg;
  l.hysteresis_max_rad = 60.0 * kDeg;
  l.half_periods_default = 5;
  l.half_periods_min = 2;
  l.half_periods_max = 50;
  l.time_limit_default_s = 300.0;
  l.time_limit_min_s = 30.0;
  l.time_limit_max_s = 3600.0;
  l.command_max_age_s = 3.0;
  return l;
}

void retype(ViewModel& vm, std::size_t field, const std::string& text) {
  // Down (cycling) to `field`, clear it, type.
  for (int i = 0; i < 4 && !vm.screen(1.0).form[field].selected; ++i) vm.on_key(kKeyDown, 1.0);
  ASSERT_TRUE(vm.screen(1.0).form[field].selected);
  for (int i = 0; i < 16; ++i) vm.on_key(kKeyBackspace, 1.0);
  type(vm, text);
}
}  // namespace trust

TEST_F(ViewModelTest, TheExperimentFormIsCheckedAgainstTheAgentsLimitsAndNamesTheBand) {
  vm_.on_limits("usv1", trust::charlie_limits(), 0.5);
  vm_.on_key('e', 1.0);
  Screen s = vm_.screen(1.0);
  ASSERT_EQ(s.overlay, Overlay::kExperimentForm);
  EXPECT_NE(s.prompt.find("usv1: relay experiment about 90.0 deg, safety band +-60 deg "
                          "(30.0 to 150.0)"),
            std::string::npos)
      << s.prompt;
  ASSERT_EQ(s.form.size(), 4U);
  EXPECT_EQ(s.form[0].text, "25");
  EXPECT_EQ(s.form[1].text, "10");
  EXPECT_EQ(s.form[2].text, "5");
  EXPECT_EQ(s.form[3].text, "300");

  // A relay over the rudder limit is refused here, with the range; the values stay.
  trust::retype(vm_, 0, "50");
  EXPECT_TRUE(vm_.on_key(kKeyEnter, 1.0).empty());
  s = vm_.screen(1.0);
  EXPECT_EQ(s.overlay, Overlay::kExperimentForm);
  EXPECT_EQ(s.prompt, "relay [deg]: 50 is outside (0, 35.0] (the rudder limit)");
  EXPECT_EQ(s.form[0].text, "50");
  trust::retype(vm_, 0, "20");
  // A 0.001 s time limit: below the agent's 30 s.
  trust::retype(vm_, 3, "0.001");
  EXPECT_TRUE(vm_.on_key(kKeyEnter, 1.0).empty());
  EXPECT_EQ(vm_.screen(1.0).prompt, "time limit [s]: 0.001 is outside [30, 3600] s");
  trust::retype(vm_, 3, "120");
  // A hysteresis below 3 x the compass noise.
  trust::retype(vm_, 1, "1");
  EXPECT_TRUE(vm_.on_key(kKeyEnter, 1.0).empty());
  EXPECT_EQ(vm_.screen(1.0).prompt,
            "hysteresis [deg]: 1 is outside [1.50, 60.0) (3 x the compass noise, the safety band)");
  trust::retype(vm_, 1, "8");
  const auto cmds = vm_.on_key(kKeyEnter, 1.0);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_NEAR(cmds[0].relay_rudder_rad, 20.0 * kDeg, 1e-12);
  EXPECT_NEAR(cmds[0].hysteresis_rad, 8.0 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(cmds[0].time_limit_s, 120.0);

  // The agent refuses (its own reason): 'e' brings back what was typed, with the reason.
  vm_.on_ack("usv1",
             {cmds[0].command_id, "ground", 1, CommandKind::kStartExperiment, AckResult::kRejected,
              "heading error 40 deg is more than half the band"},
             1.2);
  EXPECT_TRUE(has_event(vm_.screen(1.2), "e opens the form with the values typed"));
  vm_.on_key('e', 1.3);
  s = vm_.screen(1.3);
  EXPECT_EQ(s.form[0].text, "20");
  EXPECT_EQ(s.form[1].text, "8");
  EXPECT_EQ(s.form[3].text, "120");
  EXPECT_EQ(s.prompt,
            "the agent refused the last start: heading error 40 deg is more than half the band");
  vm_.on_key(kKeyEscape, 1.3);
  // The reason is shown once; the typed values stay until a start is accepted.
  vm_.on_key('e', 1.4);
  EXPECT_EQ(vm_.screen(1.4).form[0].text, "20");
  EXPECT_EQ(vm_.screen(1.4).prompt.find("the agent refused"), std::string::npos);
  const auto again = vm_.on_key(kKeyEnter, 1.4);
  ASSERT_EQ(again.size(), 1U);
  vm_.on_ack(
      "usv1",
      {again[0].command_id, "ground", 1, CommandKind::kStartExperiment, AckResult::kAccepted, ""},
      1.5);
  vm_.on_key('e', 1.6);
  EXPECT_EQ(vm_.screen(1.6).form[0].text, "25");  // the agent's default again
}

TEST_F(ViewModelTest, TheManualFormUsesThePublishedRudderLimit) {
  AgentLimits l = trust::charlie_limits();
  l.rudder_max_rad = 30.0 * kDeg;  // tighter than the telemetry's 35
  vm_.on_limits("usv1", l, 0.5);
  vm_.on_key('m', 1.0);
  EXPECT_NE(vm_.screen(1.0).prompt.find("usv1: manual rudder [deg], within +/-30.0"),
            std::string::npos);
  type(vm_, "32");
  EXPECT_TRUE(vm_.on_key(kKeyEnter, 1.0).empty());
  EXPECT_EQ(vm_.screen(1.0).prompt, "rudder [deg]: 32 is outside +/-30.0");
}

TEST(ViewModelFleet, QuitAndAbortNameEveryVehicleWithAnExperiment) {
  ViewModel vm(ViewModelConfig{});
  vm.on_telemetry("usv1", make_telemetry(90.0, 90.0, 1, Mode::kSelfOscillation), 0.0);
  vm.on_telemetry("usv2", make_telemetry(10.0, 10.0, 1), 0.0);
  vm.on_telemetry("usv3", make_telemetry(20.0, 20.0, 1, Mode::kSelfOscillation), 0.0);
  vm.on_proposal("usv2", make_proposal(4), 0.0);
  vm.on_key('v', 0.1);
  vm.on_key(kKeyDown, 0.1);
  vm.on_key(kKeyEnter, 0.1);
  ASSERT_EQ(vm.current_vehicle(), "usv2");
  // ABORT on usv2 has nothing to abort, and says where the experiments are.
  EXPECT_TRUE(vm.on_key('x', 0.2).empty());
  EXPECT_TRUE(has_event(vm.screen(0.2),
                        "abort: nothing to abort in HEADING_HOLD on usv2; an experiment runs on "
                        "usv1, usv3 (v picks it): nothing sent"));
  vm.on_key('q', 0.3);
  const Screen s = vm.screen(0.3);
  EXPECT_EQ(s.overlay, Overlay::kConfirmQuit);
  EXPECT_NE(s.prompt.find("an experiment is running on usv1, usv3"), std::string::npos) << s.prompt;
  EXPECT_NE(s.prompt.find("a proposal waits for a decision (usv2 #4)"), std::string::npos);
  // The rows say the same for the overview.
  ASSERT_EQ(s.vehicles.size(), 3U);
  EXPECT_TRUE(s.vehicles[0].experiment);
  EXPECT_EQ(s.vehicles[1].proposal_waiting, 4U);
  EXPECT_EQ(s.vehicles[1].severity, Severity::kWarning);
  EXPECT_TRUE(s.vehicles[2].experiment);
  // Every vehicle's heartbeat, the shown one first.
  const std::vector<HeartbeatOut> beats = vm.heartbeats(0.4);
  ASSERT_EQ(beats.size(), 3U);
  EXPECT_EQ(beats[0].vehicle_id, "usv2");
}

TEST(ViewModelLink, ThinnedTelemetryIsNotCountedAsLoss) {
  ViewModel vm(ViewModelConfig{});
  AgentLimits l = trust::charlie_limits();
  l.control_rate_hz = 8.0;
  l.telemetry_rate_hz = 2.0;  // every 4th step on the link
  vm.on_limits("usv1", l, 0.0);
  std::uint32_t seq = 1;
  for (int i = 0; i < 20; ++i, seq += 4) {
    vm.on_telemetry("usv1", make_telemetry(90.0, 90.0, seq), 0.5 * i);
  }
  EXPECT_DOUBLE_EQ(vm.screen(10.0).loss_percent, 0.0);
  // Two samples lost: a gap of three strides.
  seq += 8;
  vm.on_telemetry("usv1", make_telemetry(90.0, 90.0, seq), 10.5);
  EXPECT_NEAR(vm.screen(10.5).loss_percent, 100.0 * 2.0 / 23.0, 1e-9);
}

}  // namespace
}  // namespace helmtune::ground
