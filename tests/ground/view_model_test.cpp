// The ground station's view-model: figures, keys, confirmations and acks, without a terminal.
#include "helmtune/ground/view_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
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

Proposal make_proposal(std::uint32_t id, ProposalState state = ProposalState::kPending) {
  Proposal p;
  p.proposal_id = id;
  p.experiment_id = 7;
  p.gains = {2.0, 30.0, 150.0, 1100.0, 0.2, 5.0};
  p.state = state;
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

TEST_F(ViewModelTest, AbortAndIdleAreImmediate) {
  auto cmds = vm_.on_key('x', 1.0);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kAbort);
  EXPECT_EQ(cmds[0].vehicle_id, "usv1");
  EXPECT_EQ(vm_.screen(1.0).overlay, Overlay::kNone);
  cmds = vm_.on_key('i', 1.0);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kIdle);
}

TEST_F(ViewModelTest, CommandIdsCountFromOneAndHeartbeatsTakeNone) {
  const auto a = vm_.on_key('x', 1.0);
  const auto hb = vm_.heartbeat(1.0);
  const auto b = vm_.on_key('i', 1.0);
  ASSERT_EQ(a.size(), 1U);
  ASSERT_TRUE(hb.has_value());
  ASSERT_EQ(b.size(), 1U);
  EXPECT_EQ(a[0].command_id, 1U);
  EXPECT_EQ(b[0].command_id, 2U);
}

TEST(ViewModelKeys, FirstCommandIdFromConfig) {
  ViewModelConfig config;
  config.first_command_id = 1000;
  ViewModel vm(config);
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 1), 0.0);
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
  auto cmds = vm_.on_key('f', 1.0);  // telemetry shows KF
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].kind, CommandKind::kSetEstimator);
  EXPECT_EQ(cmds[0].estimator, Estimator::kEulerBackward);

  Telemetry t = make_telemetry(90.0, 90.0, 2);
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

TEST_F(ViewModelTest, HeadingFormSendsRadiansWrapped) {
  const std::pair<const char*, double> cases[] = {
      {"90", kPi / 2.0}, {"450", kPi / 2.0},    {"-90", 1.5 * kPi},
      {"360", 0.0},      {"12.5", 12.5 * kDeg},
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
  ASSERT_GE(s.overlay_lines.size(), 7U);  // column titles + one line per gain
  const char* names[] = {"K_I", "K_P", "K_D", "k_rr comp", "|r| limit", "tau*"};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(s.overlay_lines[i + 1].rfind(names[i], 0), 0U) << s.overlay_lines[i + 1];
  }
  EXPECT_NE(s.overlay_lines[1].find("+100.0 %"), std::string::npos) << s.overlay_lines[1];
  EXPECT_NE(s.overlay_lines[2].find("-25.0 %"), std::string::npos) << s.overlay_lines[2];
  EXPECT_NE(s.overlay_lines[4].find("n/a"), std::string::npos) << s.overlay_lines[4];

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
  const auto a = vm_.on_key('x', 1.0);
  const auto b = vm_.on_key('i', 1.0);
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
  vm_.on_key('i', 1.0);
  EXPECT_EQ(vm_.screen(2.0).pending, "idle sent, waiting for the agent");
  EXPECT_EQ(vm_.screen(4.0).pending, "idle sent, waiting for the agent (no answer for 3 s)");
}

TEST_F(ViewModelTest, AcksOfAnotherSessionAreIgnored) {
  const auto cmds = vm_.on_key('i', 1.0);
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
       {"h ", "e ", "x ", "i ", "m ", "f ", "a ", "r ", "v ", "? ", "q ", "Esc"}) {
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

  const auto cmds = vm_.on_key('x', 1.1);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].vehicle_id, "usv2");
  const auto hb = vm_.heartbeat(1.1);
  ASSERT_TRUE(hb.has_value());
  EXPECT_EQ(hb->vehicle_id, "usv2");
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
  vm_.heartbeat(2.0);
  EXPECT_FALSE(has_event(vm_.screen(2.0), "link lost"));
  vm_.heartbeat(3.5);
  Screen s = vm_.screen(3.5);
  const Event* e = find_event(s, "link lost");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->severity, Severity::kAlarm);
  EXPECT_EQ(e->text, "link lost: no telemetry for 3.5 s");
  const std::size_t events = s.events.size();
  vm_.heartbeat(4.0);  // reported once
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
  for (int i = 0; i < 10; ++i) vm.on_key('x', i);
  const Screen s = vm.screen(10.0);
  ASSERT_EQ(s.events.size(), 3U);
  EXPECT_DOUBLE_EQ(s.events.back().t_s, 9.0);
}

TEST(ViewModelEvents, NamesTheVehicleWithSeveral) {
  ViewModel vm(ViewModelConfig{});
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 1), 0.0);
  vm.on_telemetry("usv2", make_telemetry(0.0, 0.0, 1), 0.0);
  vm.on_telemetry("usv2", make_telemetry(0.0, 0.0, 2, Mode::kIdle), 0.1);
  EXPECT_TRUE(has_event(vm.screen(0.1), "usv2: HEADING_HOLD -> IDLE"));
}

// ---- Replay and heartbeat ----------------------------------------------------------------

TEST(ViewModelReplay, CommandsDisabled) {
  ViewModelConfig config;
  config.replay = true;
  ViewModel vm(config);
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 1, Mode::kSelfOscillation), 0.0);
  vm.on_proposal("usv1", make_proposal(3), 0.0);
  for (int key : {'h', 'e', 'x', 'i', 'm', 'f', 'a', 'r'}) {
    EXPECT_TRUE(vm.on_key(key, 1.0).empty()) << static_cast<char>(key);
    EXPECT_TRUE(vm.on_key('y', 1.0).empty());
    EXPECT_TRUE(vm.on_key(kKeyEnter, 1.0).empty());
    EXPECT_EQ(vm.screen(1.0).overlay, Overlay::kNone);
  }
  const Screen s = vm.screen(1.0);
  EXPECT_TRUE(s.replay);
  const Event* e = find_event(s, "replay: commands are disabled");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->text, "replay: commands are disabled");
  EXPECT_NE(s.footer.find("REPLAY"), std::string::npos);
  EXPECT_FALSE(vm.heartbeat(1.0).has_value());
  EXPECT_FALSE(vm.heartbeat(5.0).has_value());

  vm.on_key('?', 1.0);
  EXPECT_EQ(vm.screen(1.0).overlay, Overlay::kHelp);
  vm.on_key(kKeyEscape, 1.0);
  vm.on_key('q', 1.0);  // no confirmation: a replay cannot stop an experiment
  EXPECT_TRUE(vm.quit_requested());
}

TEST(ViewModelHeartbeat, AtMostOncePerSecond) {
  ViewModel vm(ViewModelConfig{});
  EXPECT_FALSE(vm.heartbeat(0.0).has_value());  // no vehicle yet
  vm.on_telemetry("usv1", make_telemetry(0.0, 0.0, 1), 0.0);
  std::vector<double> sent;
  for (int i = 0; i <= 50; ++i) {
    const double t = 0.1 + 0.05 * i;
    if (auto hb = vm.heartbeat(t)) {
      EXPECT_EQ(hb->vehicle_id, "usv1");
      sent.push_back(t);
    }
  }
  ASSERT_EQ(sent.size(), 3U);
  EXPECT_NEAR(sent[0], 0.1, 1e-9);
  EXPECT_NEAR(sent[1], 1.1, 1e-9);
  EXPECT_NEAR(sent[2], 2.1, 1e-9);
  EXPECT_TRUE(vm.screen(2.6).pending.empty());  // heartbeats are not "pending"
}

}  // namespace
}  // namespace helmtune::ground
