// The ground station's replay: ReplayController (speeds, seek bounds, steps, next and previous
// mark, loading), the marks and the loading of a recording; then helmtune-ground --replay on a
// synthetic recording
// in a detached tmux session of its own, driven with send-keys and read with capture-pane,
// and helmtune-ground --record receiving from a test writer.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "helmtune/mcap/mcap.hpp"
#include "helmtune/recording/recorder.hpp"
#include "helmtune/test_support/dds_domain.hpp"
#include "helmtune/test_support/process.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/test_support/shell.hpp"
#include "helmtune/test_support/tmux.hpp"
#include "helmtune/transport/transport.hpp"
#include "replay.hpp"
#include "replayer.hpp"

namespace {

namespace fs = std::filesystem;
namespace ts = helmtune::test_support;
using ts::quote;
using ts::run;
namespace hg = helmtune::ground;
namespace msg = helmtune::msg;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr std::uint64_t kT0 = 1'700'000'000'000'000'000ull;  // 2023-11-14T22:13:20Z
constexpr std::uint64_t kSecond = 1'000'000'000ull;

std::uint64_t at(double seconds) {
  return kT0 + static_cast<std::uint64_t>(std::llround(seconds * 1e9));
}

std::vector<std::uint64_t> even_index(int count, double period_s) {
  std::vector<std::uint64_t> index;
  for (int i = 0; i < count; ++i) index.push_back(at(i * period_s));
  return index;
}

TEST(ReplayController, SpeedsArePowersOfTwoFromAQuarterTo64) {
  hg::ReplayController c(even_index(10, 1.0));
  EXPECT_DOUBLE_EQ(c.speed(), 1.0);
  for (int i = 0; i < 20; ++i) c.faster();
  EXPECT_DOUBLE_EQ(c.speed(), 64.0);
  for (int i = 0; i < 3; ++i) c.slower();
  EXPECT_DOUBLE_EQ(c.speed(), 8.0);
  for (int i = 0; i < 20; ++i) c.slower();
  EXPECT_DOUBLE_EQ(c.speed(), 0.25);
}

TEST(ReplayController, AdvancesAtTheSpeedAndStopsAtTheEnd) {
  hg::ReplayController c(even_index(101, 1.0));  // 0 .. 100 s
  EXPECT_EQ(c.position_ns(), kT0);
  EXPECT_EQ(c.due(), 1u);
  c.faster();
  c.faster();
  c.advance(2.5);  // 4x
  EXPECT_EQ(c.position_ns(), at(10.0));
  EXPECT_EQ(c.due(), 11u);
  c.toggle_pause();
  c.advance(5.0);
  EXPECT_EQ(c.position_ns(), at(10.0));
  c.toggle_pause();
  c.advance(1000.0);
  EXPECT_EQ(c.position_ns(), at(100.0));
  EXPECT_TRUE(c.at_end());
  EXPECT_TRUE(c.paused());
  EXPECT_EQ(c.due(), 101u);
  c.toggle_pause();  // at the end: plays again from the start
  EXPECT_FALSE(c.paused());
  EXPECT_EQ(c.position_ns(), kT0);
}

// A trial the agent ran at --speed 10: 100 s of loop time in 10 s of log time. The replay
// plays, seeks and shows it in trial time.
TEST(ReplayController, PlaysATenTimesTrialAtItsOwnPace) {
  hg::ReplayController c(even_index(81, 0.125));  // 0 .. 10 s of log time, 8 Hz
  for (int i = 0; i <= 80; ++i) c.add_trial_time(at(i * 0.125), 20.0 + i * 1.25);
  EXPECT_DOUBLE_EQ(c.trial_s(at(5.0)) - c.trial_s(kT0), 50.0);
  EXPECT_EQ(c.log_ns(c.trial_s(at(2.5))), at(2.5));
  c.advance(3.0);  // 3 s at 1x: 3 s of the trial, 0.3 s of log time
  EXPECT_EQ(c.position_ns(), at(0.3));
  c.seek_by(60.0);
  EXPECT_EQ(c.position_ns(), at(6.3));
  EXPECT_EQ(c.timeline(-1).rfind("REPLAY 00:01:03 / 00:01:40  x1", 0), 0u) << c.timeline(-1);
  c.seek_by(-100.0);
  EXPECT_EQ(c.position_ns(), kT0);
  c.advance(1000.0);
  EXPECT_TRUE(c.at_end());
}

// The agent restarted within the recording: its loop time went back to 0; the trial clock
// goes on at log time's pace across the restart and never backwards.
TEST(ReplayController, ALoopTimeThatGoesBackContinuesTheTrialClock) {
  hg::ReplayController c(even_index(41, 1.0));  // 0 .. 40 s
  for (int i = 0; i <= 20; ++i) c.add_trial_time(at(i), 100.0 + i);
  for (int i = 22; i <= 40; ++i) c.add_trial_time(at(i), i - 22.0);  // restarted at 22 s
  double previous = c.trial_s(kT0);
  for (int i = 1; i <= 40; ++i) {
    EXPECT_GT(c.trial_s(at(i)), previous) << i;
    previous = c.trial_s(at(i));
  }
  EXPECT_DOUBLE_EQ(c.trial_s(at(40.0)) - c.trial_s(kT0), 20.0 + 2.0 + 18.0);
}

TEST(ReplayController, SeeksStayWithinTheRecording) {
  hg::ReplayController c(even_index(61, 1.0));  // 0 .. 60 s
  c.seek_by(-10.0);
  EXPECT_EQ(c.position_ns(), kT0);
  c.seek_by(10.0);
  EXPECT_EQ(c.position_ns(), at(10.0));
  c.seek_by(60.0);
  EXPECT_EQ(c.position_ns(), at(60.0));
  c.seek_by(-10.0);
  EXPECT_EQ(c.position_ns(), at(50.0));
  c.seek_by(-60.0);
  EXPECT_EQ(c.position_ns(), kT0);
  c.seek_to(kT0 - 5 * kSecond);
  EXPECT_EQ(c.position_ns(), kT0);
  c.seek_to(at(1000.0));
  EXPECT_EQ(c.position_ns(), at(60.0));
}

TEST(ReplayController, StepIsOneMessageWhilePausedElseOneSecond) {
  hg::ReplayController c({at(0.0), at(0.1), at(0.1), at(3.0), at(5.0)});
  c.toggle_pause();
  EXPECT_EQ(c.due(), 1u);
  c.step();
  EXPECT_EQ(c.position_ns(), at(0.1));
  EXPECT_EQ(c.due(), 3u);  // both messages at 0.1 s
  c.step();
  EXPECT_EQ(c.position_ns(), at(3.0));
  EXPECT_EQ(c.due(), 4u);
  c.toggle_pause();
  c.step();
  EXPECT_EQ(c.position_ns(), at(4.0));
  EXPECT_EQ(c.due(), 4u);
}

TEST(ReplayController, NextAndPreviousMarkLandWhereTheirStepEnds) {
  hg::ReplayController c(even_index(100, 1.0), {{at(50.0), at(51.0), "v1", "second"},
                                                {at(20.0), at(20.0), "v1", "first"}});
  EXPECT_FALSE(c.previous_mark());
  std::optional<hg::ReplayMark> m = c.next_mark();
  ASSERT_TRUE(m);
  EXPECT_EQ(m->text, "first");
  EXPECT_EQ(c.position_ns(), at(20.0));
  m = c.next_mark();
  ASSERT_TRUE(m);
  EXPECT_EQ(m->text, "second");
  EXPECT_EQ(c.position_ns(), at(51.0));  // after the event, where its step ends
  EXPECT_FALSE(c.next_mark());
  EXPECT_EQ(c.position_ns(), at(51.0));
  c.seek_to(at(70.0));
  m = c.previous_mark();
  ASSERT_TRUE(m);
  EXPECT_EQ(m->text, "second");
  m = c.previous_mark();
  ASSERT_TRUE(m);
  EXPECT_EQ(m->text, "first");
  EXPECT_FALSE(c.previous_mark());
  EXPECT_EQ(c.position_ns(), at(20.0));
  // Inside a mark's step (between its event and its landing), n lands it.
  c.seek_to(at(50.5));
  m = c.next_mark();
  ASSERT_TRUE(m);
  EXPECT_EQ(c.position_ns(), at(51.0));
}

TEST(ReplayController, WhileLoadingStaysWithinWhatIsDecoded) {
  hg::ReplayController c(at(0.0), at(600.0));  // from the summary: 10 minutes
  EXPECT_TRUE(c.loading());
  EXPECT_EQ(c.limit_ns(), at(0.0));
  EXPECT_EQ(c.due(), 0u);
  for (int i = 0; i <= 120; ++i) c.append(at(0.5 * i));  // the first minute
  EXPECT_EQ(c.limit_ns(), at(60.0));
  c.seek_by(300.0);
  EXPECT_EQ(c.position_ns(), at(60.0));
  EXPECT_EQ(c.due(), 121u);
  c.advance(5.0);
  EXPECT_EQ(c.position_ns(), at(60.0));
  EXPECT_FALSE(c.paused());  // waits for more, does not stop
  EXPECT_FALSE(c.at_end());
  const std::string line = c.timeline(80);
  EXPECT_EQ(line.rfind("REPLAY 00:01:00 / 00:10:00  x1  LOADING 10%  [", 0), 0u) << line;
  // 10 % of the bar played, the rest blank: nothing past the limit is decoded.
  EXPECT_NE(line.find("[### "), std::string::npos) << line;
  EXPECT_NE(line.find("     ]"), std::string::npos) << line;
  c.add_mark({at(30.0), at(30.0), "v1", "decoded"});
  c.seek_to(at(0.0));
  EXPECT_TRUE(c.next_mark());
  EXPECT_FALSE(c.next_mark());
  for (int i = 121; i <= 1200; ++i) c.append(at(0.5 * i));
  c.loading_done();
  c.seek_to(at(1000.0));
  EXPECT_EQ(c.position_ns(), at(600.0));
  EXPECT_TRUE(c.at_end());
  EXPECT_EQ(c.timeline(80).find("LOADING"), std::string::npos);
}

TEST(ReplayController, TimelineShowsPositionLengthSpeedAndPause) {
  hg::ReplayController c(even_index(601, 1.0));  // 10 min
  c.seek_by(192.0);
  c.faster();
  c.faster();
  c.toggle_pause();
  const std::string line = c.timeline(80);
  EXPECT_EQ(line.rfind("REPLAY 00:03:12 / 00:10:00  x4  PAUSED  [", 0), 0u) << line;
  EXPECT_EQ(line.size(), 80u);
  EXPECT_EQ(line.back(), ']');
  c.slower();
  c.slower();
  c.slower();
  EXPECT_NE(c.timeline(40).find("x0.5"), std::string::npos);
  EXPECT_LE(c.timeline(20).size(), 20u);
}

TEST(ReplayController, EmptyRecordingDoesNotMove) {
  hg::ReplayController c(std::vector<std::uint64_t>{});
  c.advance(10.0);
  c.step();
  c.seek_by(60.0);
  EXPECT_FALSE(c.next_mark());
  EXPECT_EQ(c.due(), 0u);
  EXPECT_TRUE(c.at_end());
}

hg::ReplayMessage telemetry_message(double t, const std::string& vehicle, hg::Mode mode) {
  hg::Telemetry telemetry;
  telemetry.mode = mode;
  return {at(t), vehicle, telemetry};
}

hg::ReplayMessage identification_message(double t, std::uint32_t experiment, hg::Phase phase) {
  hg::Identification s;
  s.experiment_id = experiment;
  s.phase = phase;
  return {at(t), "v1", s};
}

std::vector<std::pair<std::uint64_t, std::string>> landings(
    const std::vector<hg::ReplayMark>& marks) {
  std::vector<std::pair<std::uint64_t, std::string>> out;
  for (const hg::ReplayMark& m : marks) out.emplace_back(m.land_ns, m.text);
  return out;
}

using Landings = std::vector<std::pair<std::uint64_t, std::string>>;

TEST(ReplayIndex, MarksModeChangesPerVehicleAndExperimentPhases) {
  using hg::Mode;
  using hg::Phase;
  const std::vector<hg::ReplayMessage> messages = {
      telemetry_message(0, "v1", Mode::kIdle),         // first: no change
      telemetry_message(1, "v2", Mode::kHeadingHold),  // first of v2
      telemetry_message(2, "v1", Mode::kIdle),
      telemetry_message(3, "v1", Mode::kHeadingHold),    // mark
      identification_message(4, 1, Phase::kCollecting),  // mark: experiment 1 starts
      identification_message(5, 1, Phase::kCollecting),
      telemetry_message(6, "v2", Mode::kHeadingHold),
      identification_message(7, 1, Phase::kIdentified),  // mark: it ends
      identification_message(8, 2, Phase::kCollecting),  // mark: experiment 2
      {at(9), "v1", std::monostate{}},                   // a heartbeat
  };
  EXPECT_EQ(landings(hg::find_marks(messages)), (Landings{{at(3), "mode IDLE -> HEADING_HOLD"},
                                                          {at(4), "experiment 1 starts"},
                                                          {at(7), "experiment 1 IDENTIFIED"},
                                                          {at(8), "experiment 2 starts"}}));
}

TEST(ReplayIndex, AnExperimentStartAndItsModeChangeInOneStepAreOneMark) {
  using hg::Mode;
  using hg::Phase;
  // A recording at 40x: the heading hold, the start and its mode change within 0.2 s of log
  // time; only the start and the same step's telemetry are one.
  const std::vector<hg::ReplayMessage> messages = {
      telemetry_message(0, "v1", Mode::kIdle),
      telemetry_message(0.05, "v1", Mode::kHeadingHold),  // mark
      telemetry_message(0.10, "v1", Mode::kHeadingHold),
      identification_message(0.15, 1, Phase::kCollecting),    // published first
      telemetry_message(0.16, "v1", Mode::kSelfOscillation),  // the same step's telemetry
      telemetry_message(0.20, "v1", Mode::kSelfOscillation),
  };
  EXPECT_EQ(landings(hg::find_marks(messages)),
            (Landings{{at(0.05), "mode IDLE -> HEADING_HOLD"},
                      {at(0.16), "experiment 1 starts; mode HEADING_HOLD -> SELF_OSCILLATION"}}));
}

// The agent publishes a step's telemetry before its identification: the experiment's end
// lands after both, where the phase is no longer COLLECTING.
TEST(ReplayIndex, AnExperimentEndLandsAfterItsIdentification) {
  using hg::Mode;
  using hg::Phase;
  const double us = 1e-6;
  std::vector<hg::ReplayMessage> messages = {
      telemetry_message(10.0, "v1", Mode::kSelfOscillation),
      identification_message(10.0 + us, 1, Phase::kCollecting),  // mark: starts
      telemetry_message(10.125, "v1", Mode::kSelfOscillation),
      telemetry_message(60.0, "v1", Mode::kHeadingHold),
      identification_message(60.0 + 2 * us, 1, Phase::kConverged),
      telemetry_message(60.125, "v1", Mode::kHeadingHold),
  };
  const std::vector<hg::ReplayMark> marks = hg::find_marks(messages);
  EXPECT_EQ(landings(marks),
            (Landings{{at(10.125), "experiment 1 starts"},  // with the next step's telemetry
                      {at(60.0 + 2 * us),
                       "mode SELF_OSCILLATION -> HEADING_HOLD; experiment 1 "
                       "CONVERGED"}}));
  EXPECT_EQ(marks[1].event_ns, at(60.0));
  EXPECT_EQ(marks[1].vehicle, "v1");

  // Fed to the landing, the screen shows both.
  hg::ViewModelConfig config;
  config.replay = true;
  hg::ViewModel vm(config);
  hg::ReplayController c(
      [&] {
        std::vector<std::uint64_t> times;
        for (const hg::ReplayMessage& m : messages) times.push_back(m.log_time_ns);
        return times;
      }(),
      marks);
  c.seek_to(at(30.0));
  ASSERT_TRUE(c.next_mark());
  for (std::size_t i = 0; i < c.due(); ++i) hg::feed(vm, messages[i]);
  const hg::Screen s = vm.screen(hg::to_seconds(c.position_ns()));
  EXPECT_EQ(s.mode, "HEADING_HOLD");
  EXPECT_EQ(s.phase, "CONVERGED");
}

// The agent answers START_EXPERIMENT in one step (ack, telemetry still in the old mode, the
// identification collecting) and shows the new mode in the next: one mark, landing there.
TEST(ReplayIndex, ACommandAnsweredInOneStepAndShownInTheNextIsOneMark) {
  using hg::Mode;
  using hg::Phase;
  hg::RecordedCommand start{"desk", {}};
  start.command.command_id = 2;
  start.command.kind = hg::CommandKind::kStartExperiment;
  hg::Ack ack;
  ack.command_id = 2;
  ack.sender = "desk";
  ack.kind = hg::CommandKind::kStartExperiment;
  ack.result = hg::AckResult::kAccepted;
  const double us = 1e-6;
  const std::vector<hg::ReplayMessage> messages = {
      telemetry_message(99.875, "v1", Mode::kHeadingHold),
      {at(99.95), "v1", start},
      {at(100.0), "v1", ack},
      telemetry_message(100.0 + us, "v1", Mode::kHeadingHold),
      identification_message(100.0 + 2 * us, 1, Phase::kCollecting),
      telemetry_message(100.125, "v1", Mode::kSelfOscillation),
      telemetry_message(100.25, "v1", Mode::kSelfOscillation),
  };
  const std::vector<hg::ReplayMark> marks = hg::find_marks(messages);
  EXPECT_EQ(landings(marks), (Landings{{at(100.125),
                                        "desk sent START_EXPERIMENT (#2); "
                                        "experiment 1 starts; mode HEADING_HOLD "
                                        "-> SELF_OSCILLATION"}}));
  EXPECT_EQ(marks[0].event_ns, at(99.95));
}

TEST(ReplayIndex, ProposalsGainsAndCommandsOnceEach) {
  hg::Proposal pending;
  pending.proposal_id = 4;
  pending.experiment_id = 2;
  hg::Proposal approved = pending;
  approved.state = hg::ProposalState::kApproved;
  hg::ActiveGains configured;
  hg::ActiveGains approved_gains;
  approved_gains.source_proposal_id = 4;
  hg::RecordedCommand approve{"desk", {}};
  approve.command.command_id = 9;
  approve.command.kind = hg::CommandKind::kApprove;
  approve.command.proposal_id = 4;
  hg::RecordedCommand other = approve;
  other.sender = "boat";
  const std::vector<hg::ReplayMessage> messages = {
      {at(0), "v1", configured},                                      // the first gains: none
      {at(1), "v1", std::make_shared<const hg::Proposal>(pending)},   // mark
      {at(2), "v1", approve},                                         // mark
      {at(3), "v1", approve},                                         // the resend: none
      {at(4), "v1", other},                                           // another station's #9
      {at(5), "v1", std::make_shared<const hg::Proposal>(approved)},  // a state change: none
      {at(6), "v1", approved_gains},                                  // mark
      {at(7), "v1", approved_gains},
      {at(8), "v1", configured},  // reverted: mark
  };
  EXPECT_EQ(landings(hg::find_marks(messages)),
            (Landings{{at(1), "proposal #4 of experiment 2"},
                      {at(2), "desk sent APPROVE_PROPOSAL 4 (#9)"},
                      {at(4), "boat sent APPROVE_PROPOSAL 4 (#9)"},
                      {at(6), "gains of proposal #4 in force"},
                      {at(8), "configured gains in force"}}));
}

// ---- A synthetic trial ----------------------------------------------------------------

// 0-60 s IDLE, 60-200 s HEADING_HOLD, 200-300 s SELF_OSCILLATION (experiment 3 collecting),
// identified at 300 s, proposal 7 at 300.5 s, HEADING_HOLD to 600 s. Telemetry at 2 Hz.
void write_trial(const fs::path& dir, const std::string& vehicle) {
  helmtune::recording::RecorderOptions ro;
  ro.directory = dir;
  ro.vehicle_id = vehicle;
  ro.role = "agent";
  ro.min_free_bytes = 0;
  helmtune::recording::Recorder recorder(ro);
  msg::ActiveGains gains;
  gains.vehicle_id(vehicle);
  gains.gains().k_i(1.0);
  gains.gains().k_p(2.0);
  gains.gains().k_d(3.0);
  recorder.record(gains, at(0.0));
  std::uint32_t seq = 0;
  for (int i = 0; i <= 1200; ++i) {
    const double t = 0.5 * i;
    msg::Telemetry m;
    m.vehicle_id(vehicle);
    m.seq(seq++);
    m.loop_time_s(t);
    m.heading_rad(0.5);
    m.reference_rad(0.5);
    m.estimator(msg::ESTIMATOR_KALMAN);
    m.mode(t < 60.0    ? msg::MODE_IDLE
           : t < 200.0 ? msg::MODE_HEADING_HOLD
           : t < 300.0 ? msg::MODE_SELF_OSCILLATION
                       : msg::MODE_HEADING_HOLD);
    if (m.mode() == msg::MODE_SELF_OSCILLATION) m.relay_state(msg::RELAY_HIGH);
    recorder.record(m, at(t));
    if (i % 2 == 0) {
      msg::AgentStatus st;
      st.vehicle_id(vehicle);
      st.version("test");
      st.uptime_s(t);
      st.compass_healthy(true);
      st.simulated(true);
      st.speed_factor(1.0);
      recorder.record(st, at(t));
    }
    if (t >= 200.0 && t <= 300.0 && i % 2 == 0) {
      msg::IdentificationStatus s;
      s.vehicle_id(vehicle);
      s.experiment_id(3);
      s.phase(t < 300.0 ? msg::PHASE_COLLECTING : msg::PHASE_IDENTIFIED);
      s.half_periods_required(5);
      s.half_periods_collected(std::min(5u, static_cast<std::uint32_t>((t - 200.0) / 20.0)));
      s.spread_threshold(0.05);
      s.elapsed_s(t - 200.0);
      s.time_limit_s(300.0);
      recorder.record(s, at(t));
    }
  }
  msg::GainsProposal p;
  p.vehicle_id(vehicle);
  p.proposal_id(7);
  p.experiment_id(3);
  p.inertia(285.0);
  p.quadratic_drag(1140.0);
  p.gains().k_i(1.5);
  p.gains().k_p(2.5);
  p.gains().k_d(3.5);
  p.state(msg::PROPOSAL_PENDING);
  recorder.record(p, at(300.5));
  msg::Command c;
  c.vehicle_id(vehicle);
  c.sender("someone");
  c.command_id(1);
  c.kind(msg::CMD_IDLE);
  recorder.record(c, at(301.0));
  recorder.close();
}

fs::path only_file(const fs::path& dir) {
  fs::path found;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".mcap") found = e.path();
  }
  return found;
}

class ReplayFiles : public ::testing::Test {
 protected:
  ts::ScratchDir scratch_{"helmtune-ground-replay"};
  const fs::path dir_ = scratch_.path();
};

TEST_F(ReplayFiles, LoadsEveryMessageInLogTimeOrder) {
  write_trial(dir_ / "logs", "rv1");
  const fs::path file = only_file(dir_ / "logs");
  ASSERT_FALSE(file.empty());
  const hg::ReplayFile replay = hg::load_replay(file);
  EXPECT_TRUE(replay.warnings.empty());
  // 1 gains, 1201 telemetry, 601 status, 101 identification, 1 proposal, 1 command.
  ASSERT_EQ(replay.messages.size(), 1906u);
  for (std::size_t i = 1; i < replay.messages.size(); ++i) {
    ASSERT_LE(replay.messages[i - 1].log_time_ns, replay.messages[i].log_time_ns);
  }
  EXPECT_EQ(replay.messages.front().vehicle, "rv1");
  EXPECT_EQ(std::count_if(replay.messages.begin(), replay.messages.end(),
                          [](const hg::ReplayMessage& m) {
                            return std::holds_alternative<hg::RecordedCommand>(m.payload);
                          }),
            1);

  std::vector<std::uint64_t> times;
  for (const hg::ReplayMessage& m : replay.messages) times.push_back(m.log_time_ns);
  hg::ReplayController c(times, hg::find_marks(replay.messages));
  std::vector<std::uint64_t> marks;
  while (c.next_mark()) marks.push_back(c.position_ns());
  // The proposal at 300.5 s and the command at 301 s come before the vehicle's next
  // telemetry (2 Hz here): one mark, at the command.
  EXPECT_EQ(marks, (std::vector<std::uint64_t>{at(60.0), at(200.0), at(300.0), at(301.0)}));

  // Fed up to 250 s: experiment collecting, no proposal yet.
  hg::ViewModelConfig config;
  config.replay = true;
  hg::ViewModel vm(config);
  c.seek_to(at(250.0));
  for (std::size_t i = 0; i < c.due(); ++i) hg::feed(vm, replay.messages[i]);
  const hg::Screen s = vm.screen(hg::to_seconds(c.position_ns()));
  EXPECT_TRUE(s.replay);
  EXPECT_EQ(s.mode, "SELF_OSCILLATION");
  EXPECT_EQ(s.phase, "COLLECTING");
  EXPECT_FALSE(s.proposal.has_value());
  EXPECT_EQ(s.link, hg::LinkState::kOk);
}

// The committed golden trial (tests/data/charlie_trial.mcap, the agent on the shipped plant)
// replayed to its end: every message decodes, the marks are the recording's mode changes, and
// the screen shows the approved proposal's gains in force and the last validation's verdict,
// as the file holds them.
TEST(GoldenTrialReplay, EndsOnTheApprovedGainsAndTheLastValidation) {
  const fs::path golden = fs::path(HELMTUNE_SOURCE_DIR) / "tests/data/charlie_trial.mcap";
  const hg::ReplayFile replay = hg::load_replay(golden);
  EXPECT_TRUE(replay.warnings.empty()) << replay.warnings.front();

  // What the file holds, read without the replay: its mode changes and its last gains.
  helmtune::mcap::Reader reader;
  reader.open(golden);
  std::size_t mode_changes = 0, decoded = 0, experiment_records = 0;
  std::optional<msg::Mode> mode;
  std::optional<msg::ActiveGains> gains;
  std::optional<double> first_loop_s;
  double last_loop_s = 0.0;
  for (const helmtune::mcap::Message& m : reader.read_messages()) {
    const std::string& topic = reader.channels().at(m.channel_id).topic;
    if (topic == "helmtune/experiment_data") {
      ++experiment_records;
      continue;
    }
    ++decoded;
    if (topic == "helmtune/telemetry") {
      msg::Telemetry t;
      ASSERT_TRUE(helmtune::transport::from_cdr(m.data.data(), m.data.size(), t));
      if (mode && *mode != t.mode()) ++mode_changes;
      mode = t.mode();
      if (!first_loop_s) first_loop_s = t.loop_time_s();
      last_loop_s = t.loop_time_s();
    } else if (topic == "helmtune/active_gains") {
      msg::ActiveGains g;
      ASSERT_TRUE(helmtune::transport::from_cdr(m.data.data(), m.data.size(), g));
      gains = g;
    }
  }
  ASSERT_TRUE(gains.has_value());
  ASSERT_GT(gains->source_proposal_id(), 0u) << "no approval in the golden trial";
  EXPECT_EQ(experiment_records, 1u);
  EXPECT_EQ(replay.messages.size(), decoded);
  // IDLE -> HEADING_HOLD -> SELF_OSCILLATION -> HEADING_HOLD (-> IDLE at the stop, when the
  // stop's sample made it into the file).
  EXPECT_GE(mode_changes, 3u);

  // Each mode change is in one mark (an experiment's start and its mode change together),
  // and the approved proposal's gains coming into force is one.
  std::size_t mode_marks = 0, approval_marks = 0;
  for (const hg::ReplayMark& m : hg::find_marks(replay.messages)) {
    for (std::size_t p = m.text.find("mode "); p != std::string::npos;
         p = m.text.find("mode ", p + 1)) {
      ++mode_marks;
    }
    if (m.text.find("gains of proposal #" + std::to_string(gains->source_proposal_id())) !=
        std::string::npos) {
      ++approval_marks;
    }
  }
  EXPECT_EQ(mode_marks, mode_changes);
  EXPECT_EQ(approval_marks, 1u);

  hg::ViewModelConfig config;
  config.replay = true;
  hg::ViewModel vm(config);
  for (const hg::ReplayMessage& m : replay.messages) hg::feed(vm, m);
  const hg::Screen s = vm.screen(hg::to_seconds(replay.messages.back().log_time_ns));
  EXPECT_EQ(s.active_source_proposal_id, gains->source_proposal_id());
  ASSERT_TRUE(s.have_active_gains);
  ASSERT_FALSE(s.gains.empty());
  EXPECT_EQ(s.gains[0].name, "K_I");
  EXPECT_DOUBLE_EQ(s.gains[0].active, gains->gains().k_i());
  EXPECT_EQ(s.phase, "IDENTIFIED");
  // The verdict of the last validation step, as recorded with the gains.
  ASSERT_TRUE(gains->validation().state() == msg::VALIDATION_INSIDE ||
              gains->validation().state() == msg::VALIDATION_OUTSIDE)
      << "the golden trial's last validation did not finish";
  const bool inside = gains->validation().state() == msg::VALIDATION_INSIDE;
  EXPECT_NE(s.validation.find(inside ? "inside the band" : "OUTSIDE the band"), std::string::npos)
      << s.validation;
  EXPECT_EQ(s.offer_revert, !inside);

  // Recorded at --speed 10: the replay's clock and timeline are the trial's loop time, about
  // ten times the span of the log time.
  hg::Replayer replayer(golden, config);
  while (replayer.load_chunk()) {
  }
  const hg::ReplayController& c = replayer.controller();
  const double log_span = hg::to_seconds(c.end_ns() - c.start_ns());
  const double trial_span = c.trial_s(c.end_ns()) - c.trial_s(c.start_ns());
  ASSERT_TRUE(first_loop_s.has_value());
  EXPECT_NEAR(trial_span, last_loop_s - *first_loop_s, 1.0);
  EXPECT_GT(trial_span / log_span, 8.0);
  EXPECT_LT(trial_span / log_span, 10.5);
  EXPECT_EQ(c.timeline(-1).rfind("REPLAY 00:00:00 / " + hg::duration_text(trial_span), 0), 0u)
      << c.timeline(-1);
}

// The agent's latched limits, as recorded, reach the replayed screen.
TEST_F(ReplayFiles, RecordedLimitsReachTheScreen) {
  {
    helmtune::recording::RecorderOptions ro;
    ro.directory = dir_ / "limits";
    ro.vehicle_id = "rv2";
    ro.min_free_bytes = 0;
    helmtune::recording::Recorder recorder(ro);
    msg::AgentLimits l;
    l.vehicle_id("rv2");
    l.rudder_max_rad(0.61);
    l.hysteresis_min_rad(0.026);
    l.time_limit_min_s(30.0);
    l.half_periods_max(50);
    l.heading_hold_link_loss("continue");
    recorder.record(l, at(0.0));
    msg::Telemetry m;
    m.vehicle_id("rv2");
    m.mode(msg::MODE_IDLE);
    recorder.record(m, at(0.5));
    recorder.close();
  }
  const hg::ReplayFile replay = hg::load_replay(only_file(dir_ / "limits"));
  EXPECT_TRUE(replay.warnings.empty());
  ASSERT_EQ(replay.messages.size(), 2u);
  ASSERT_TRUE(
      std::holds_alternative<std::shared_ptr<const hg::AgentLimits>>(replay.messages[0].payload));
  hg::ViewModelConfig config;
  config.replay = true;
  hg::ViewModel vm(config);
  for (const hg::ReplayMessage& m : replay.messages) hg::feed(vm, m);
  const hg::Screen s = vm.screen(0.5);
  ASSERT_TRUE(s.limits.has_value());
  EXPECT_DOUBLE_EQ(s.limits->rudder_max_rad, 0.61);
  EXPECT_DOUBLE_EQ(s.limits->hysteresis_min_rad, 0.026);
  EXPECT_DOUBLE_EQ(s.limits->time_limit_min_s, 30.0);
  EXPECT_EQ(s.limits->half_periods_max, 50u);
  EXPECT_EQ(s.limits->heading_hold_link_loss, "continue");
}

TEST_F(ReplayFiles, NotMcapThrowsNamingThePath) {
  const fs::path bad = dir_ / "bad.mcap";
  std::FILE* f = std::fopen(bad.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("not a recording", f);
  std::fclose(f);
  try {
    hg::load_replay(bad);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.mcap"), std::string::npos) << e.what();
  }
}

// ---- helmtune-ground in tmux ----------------------------------------------------------

class GroundReplayE2e : public ReplayFiles {
 protected:
  void SetUp() override { ASSERT_TRUE(ts::TmuxSession::available()) << "tmux is required"; }
  void TearDown() override {
    tmux_.kill();
    if (HasFailure()) std::cerr << "---- last screen\n" << tmux_.last_screen() << "----\n";
  }

  void start_ground(const std::string& args) {
    const std::string command = quote(HELMTUNE_GROUND) + " " + args + " 2>" +
                                quote((dir_ / "ground.err").string()) +
                                "; echo GROUND EXITED $?; sleep 600";
    ASSERT_TRUE(tmux_.start(command, 120, 40)) << "tmux new-session failed";
  }

  // Every one of `texts` on the screen.
  std::optional<std::string> wait_for_all(const std::vector<std::string>& texts,
                                          std::chrono::milliseconds timeout = 15s) {
    return tmux_.wait_for_all(texts, timeout);
  }

  // Presses `key` until every one of `texts` is on the screen, at most `presses` times.
  std::optional<std::string> press_until(const std::string& key,
                                         const std::vector<std::string>& texts, int presses) {
    for (int i = 0; i < presses; ++i) {
      tmux_.keys(key);
      if (std::optional<std::string> screen = wait_for_all(texts, 1500ms)) return screen;
    }
    return std::nullopt;
  }

  ts::TmuxSession tmux_{"helmtune-ground-replay-" + std::to_string(getpid())};
};

TEST_F(GroundReplayE2e, SeeksToModeChangesAndShowsTheRecordingThere) {
  write_trial(dir_ / "logs", "rv1");
  const fs::path file = only_file(dir_ / "logs");
  ASSERT_FALSE(file.empty());
  ASSERT_NO_FATAL_FAILURE(start_ground("--replay " + quote(file.string())));
  ASSERT_TRUE(wait_for_all({"REPLAY 00:00:0", "/ 00:10:00", "IDLE"})) << "no replay screen";
  tmux_.keys("Space");
  ASSERT_TRUE(wait_for_all({"PAUSED"}));

  tmux_.keys("n");
  ASSERT_TRUE(wait_for_all({"REPLAY 00:01:00 / 00:10:00", "PAUSED", "HEADING_HOLD"}));
  tmux_.keys("n");
  const auto oscillating = wait_for_all({"REPLAY 00:03:20", "SELF_OSCILLATION", "COLLECTING"});
  ASSERT_TRUE(oscillating) << "not at the experiment start";
  tmux_.keys("'>'");
  ASSERT_TRUE(wait_for_all({"REPLAY 00:03:30", "SELF_OSCILLATION"}));
  tmux_.keys("n");
  ASSERT_TRUE(wait_for_all({"REPLAY 00:05:00", "HEADING_HOLD", "IDENTIFIED"}));
  EXPECT_EQ(tmux_.screen().find("proposal #7"), std::string::npos) << "proposal before 300.5 s";
  tmux_.keys("]");
  ASSERT_TRUE(wait_for_all({"REPLAY 00:06:00", "proposal #7 PENDING"}));
  tmux_.keys("[");  // back: the view-model is restored and fed up to 300 s
  const auto back = wait_for_all({"REPLAY 00:05:00", "IDENTIFIED"});
  ASSERT_TRUE(back);
  EXPECT_EQ(back->find("proposal #7"), std::string::npos) << "seeking back kept the proposal";
  // The previous event: the experiment's start, named in the status line and in EVENTS.
  tmux_.keys("p");
  ASSERT_TRUE(
      wait_for_all({"REPLAY 00:03:20 / 00:10:00  x1  PAUSED  mode HEADING_HOLD -> "
                    "SELF_OSCILLATION; experiment 3 starts  [",
                    "COLLECTING", "replay: 00:03:20 mode HEADING_HOLD"}));
  tmux_.keys("n");
  tmux_.keys("n");  // the proposal and the command after it, as recorded with its sender
  ASSERT_TRUE(wait_for_all({"REPLAY 00:05:01", "proposal #7 PENDING", "someone sent IDLE (#1)",
                            "proposal #7 of experiment 3; someone sent IDLE (#1)  ["}));
  tmux_.keys("n");
  ASSERT_TRUE(wait_for_all({"replay: no later event"}));
  EXPECT_TRUE(wait_for_all({"REPLAY 00:05:01"}));
  tmux_.keys("+");
  tmux_.keys("+");
  ASSERT_TRUE(wait_for_all({"x4  PAUSED"}));

  tmux_.keys("h");
  ASSERT_TRUE(wait_for_all({"commands are disabled"})) << "no event for the refused command";
  EXPECT_EQ(tmux_.screen().find("SET HEADING"), std::string::npos) << "the heading form opened";

  tmux_.keys("q");
  EXPECT_TRUE(wait_for_all({"GROUND EXITED 0"}, 10s)) << "q did not quit";
}

// A trial recorded by the agent itself, driven with helmtune-ctl (heading, experiment,
// approval), replayed: the experiment and the approved proposal are on the screen where
// the recording has them.
TEST_F(GroundReplayE2e, ReplaysAnAgentRecordedTrialWithItsApproval) {
  const std::string vehicle = "rva" + std::to_string(getpid());
  const std::string domain = std::to_string(ts::test_domain(ts::kGroundReplayDomains));
  const std::string ctl =
      quote(HELMTUNE_CTL) + " --domain " + domain + " --vehicle " + vehicle + " --timeout 10 ";
  ts::ChildProcess agent(
      {HELMTUNE_AGENT, "--config", std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json",
       "--speed", "20", "--duration", "1200",  // ends itself
       "--domain", domain, "--vehicle", vehicle, "--state-dir", (dir_ / "state").string(),
       "--record-dir", (dir_ / "logs").string()},
      dir_ / "agent.log");
  ASSERT_TRUE(agent.started());
  EXPECT_NE(run(ctl + "heading 90").out.find("ACCEPTED"), std::string::npos);
  // The agent refuses the experiment until the heading has settled: ask again until it
  // accepts (about 4 s of wall time at 20x, more on a loaded machine).
  const std::string started =
      run("for i in $(seq 40); do " + ctl + "experiment && break; sleep 0.5; done 2>&1").out;
  EXPECT_NE(started.find("ACCEPTED"), std::string::npos) << started;
  const std::string proposal =
      run(ctl + "watch --topics proposal --count 1 --duration 30 --heartbeat").out;
  std::smatch id;
  ASSERT_TRUE(std::regex_search(proposal, id, std::regex(R"(id=([0-9]+))"))) << proposal;
  EXPECT_NE(run(ctl + "approve " + id[1].str()).out.find("ACCEPTED"), std::string::npos);
  // The approved gains published (and so recorded) before the agent is stopped.
  const std::string gains = run(ctl + "watch --topics gains --count 1 --duration 30").out;
  EXPECT_NE(gains.find("source=" + id[1].str()), std::string::npos) << gains;
  agent.stop(SIGTERM, 60s);
  const fs::path file = only_file(dir_ / "logs");
  ASSERT_FALSE(file.empty());
  {
    helmtune::mcap::Reader closed;  // the agent stopped cleanly: a complete file
    closed.open(file);
    EXPECT_TRUE(closed.used_summary());
  }

  // Every event of the agent's own recording, landed on: the screen shows it applied.
  {
    hg::ViewModelConfig config;
    config.replay = true;
    hg::Replayer replayer(file, config);
    while (replayer.load_chunk()) {
    }
    hg::ReplayController& c = replayer.controller();
    c.toggle_pause();
    std::size_t starts = 0, ends = 0, approvals = 0;
    for (std::size_t i = 0; i < c.marks().size(); ++i) {
      replayer.key('n');
      const std::string& text = c.marks()[i].text;
      SCOPED_TRACE(text);
      const hg::Screen s = replayer.screen(118);
      const std::size_t arrow = text.find(" -> ");
      if (text.find("mode ") != std::string::npos && arrow != std::string::npos) {
        EXPECT_EQ(s.mode, text.substr(arrow + 4, text.find(';', arrow) - arrow - 4));
      }
      if (text.find(" starts") != std::string::npos) {
        ++starts;
        EXPECT_EQ(s.phase, "COLLECTING");
        EXPECT_EQ(s.mode, "SELF_OSCILLATION");
      }
      if (text.find("CONVERGED") != std::string::npos ||
          text.find("IDENTIFIED") != std::string::npos) {
        ++ends;
        EXPECT_NE(s.phase, "COLLECTING");
      }
      if (text.find("gains of proposal #" + id[1].str() + " in force") != std::string::npos) {
        ++approvals;
        EXPECT_EQ(s.active_source_proposal_id, std::stoul(id[1].str()));
      }
    }
    EXPECT_EQ(starts, 1u);
    EXPECT_GE(ends, 1u);
    EXPECT_EQ(approvals, 1u);
    EXPECT_FALSE(c.next_mark());
  }

  ASSERT_NO_FATAL_FAILURE(start_ground("--replay " + quote(file.string())));
  ASSERT_TRUE(wait_for_all({"REPLAY 00:00:0"}));
  tmux_.keys("Space");
  ASSERT_TRUE(wait_for_all({"PAUSED"}));
  // Back to the start: at 20x the heading command came a few ms of log time in, which the
  // replay may have played before the pause.
  tmux_.keys("[");
  tmux_.keys("n");  // the heading command, and IDLE -> HEADING_HOLD
  ASSERT_TRUE(wait_for_all({"HEADING_HOLD", "sent SET_HEADING 90.0 deg"}));
  // The experiment commands refused until the heading settled, then the start.
  ASSERT_TRUE(press_until("n", {"SELF_OSCILLATION", "COLLECTING"}, 60)) << "no experiment";
  // On to the end of the recording, a minute of trial time a press (HEADING_HOLD, or IDLE
  // if the stop's last sample made it into the file).
  ASSERT_TRUE(press_until("]", {"END", "IDENTIFIED", "proposal #" + id[1].str() + " APPROVED"}, 40))
      << "the approval is not on the screen";
  tmux_.keys("q");
  EXPECT_TRUE(wait_for_all({"GROUND EXITED 0"}, 10s));
}

TEST_F(GroundReplayE2e, PlaysOnAndStopsAtTheEnd) {
  write_trial(dir_ / "logs", "rv2");
  const fs::path file = only_file(dir_ / "logs");
  ASSERT_NO_FATAL_FAILURE(start_ground("--replay " + quote(file.string())));
  ASSERT_TRUE(wait_for_all({"REPLAY 00:00:0"}));
  for (int i = 0; i < 6; ++i) tmux_.keys("+");  // 64x: ten minutes in under ten seconds
  ASSERT_TRUE(wait_for_all({"x64"}));
  EXPECT_TRUE(wait_for_all(
      {"REPLAY 00:10:00 / 00:10:00  x64  END", "HEADING_HOLD", "proposal #7 PENDING"}, 30s));
  tmux_.keys("q");
  EXPECT_TRUE(wait_for_all({"GROUND EXITED 0"}, 10s));
}

TEST_F(GroundReplayE2e, RecordsWhatTheStationReceivesAndSends) {
  const int domain = ts::test_domain(ts::kGroundReplayDomains);
  const std::string vehicle = "grec" + std::to_string(getpid());
  const fs::path logs = dir_ / "ground-logs";
  ASSERT_NO_FATAL_FAILURE(start_ground("--domain " + std::to_string(domain) + " --vehicle " +
                                       vehicle + " --record " + quote(logs.string())));
  ASSERT_TRUE(wait_for_all({"REC"})) << "no REC indicator";
  {
    const helmtune::transport::Node node(helmtune::transport::vehicle_options(domain, vehicle));
    helmtune::transport::Writer<msg::Telemetry> writer(node);
    msg::Telemetry m;
    m.vehicle_id(vehicle);
    m.mode(msg::MODE_HEADING_HOLD);
    std::uint32_t seq = 0;
    const auto end = Clock::now() + 20s;
    bool shown = false;
    // Until the station shows the vehicle, then two more seconds (heartbeats go out). Here
    // stamp_ns is the wall clock at the write, to compare with the recorded times.
    for (auto until = end; Clock::now() < until;) {
      m.seq(seq++);
      m.stamp_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                     std::chrono::system_clock::now().time_since_epoch())
                     .count());
      writer.write(m);
      std::this_thread::sleep_for(125ms);
      if (!shown && tmux_.screen().find("LINK OK") != std::string::npos) {
        shown = true;
        until = Clock::now() + 2500ms;
      }
    }
    ASSERT_TRUE(shown) << "the station did not show the telemetry";
  }
  tmux_.keys("q");
  ASSERT_TRUE(wait_for_all({"GROUND EXITED 0"}, 10s));

  fs::path file;
  for (const auto& e : fs::directory_iterator(logs)) file = e.path();
  ASSERT_FALSE(file.empty());
  EXPECT_EQ(file.filename().string().rfind(vehicle + "_ground_", 0), 0u) << file;
  const hg::ReplayFile replay = hg::load_replay(file);
  std::size_t telemetry = 0, commands = 0;
  for (const hg::ReplayMessage& m : replay.messages) {
    if (std::holds_alternative<hg::Telemetry>(m.payload)) ++telemetry;
    if (std::holds_alternative<std::monostate>(m.payload) ||
        std::holds_alternative<hg::RecordedCommand>(m.payload)) {
      ++commands;
    }
    EXPECT_EQ(m.vehicle, vehicle);
  }
  EXPECT_GE(telemetry, 10u);
  EXPECT_GE(commands, 1u) << "no heartbeat recorded";

  // Log time is the arrival (DDS reception time), not the 100 ms frame that drained it;
  // publish time is the writer's source timestamp.
  helmtune::mcap::Reader reader;
  reader.open(file);
  std::vector<double> arrival_ms, publish_ms;
  for (const helmtune::mcap::Message& r : reader.read_messages()) {
    if (reader.channels().at(r.channel_id).topic != "helmtune/telemetry") continue;
    msg::Telemetry t;
    ASSERT_TRUE(helmtune::transport::from_cdr(r.data.data(), r.data.size(), t));
    const auto written = static_cast<double>(t.stamp_ns());
    arrival_ms.push_back((static_cast<double>(r.log_time) - written) / 1e6);
    publish_ms.push_back((static_cast<double>(r.publish_time) - written) / 1e6);
    EXPECT_LE(r.publish_time, r.log_time) << t.seq();
  }
  ASSERT_GE(arrival_ms.size(), 10u);
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::printf(
      "telemetry at the station: median delay to log time %.2f ms, to publish time %.2f ms "
      "(%zu messages)\n",
      median(arrival_ms), median(publish_ms), arrival_ms.size());
  // Stamped at the frame, the delay would spread over [0, 100] ms: median about 50.
  EXPECT_GE(median(arrival_ms), 0.0);
  EXPECT_LT(median(arrival_ms), 15.0);
  EXPECT_GE(median(publish_ms), -1.0);
  EXPECT_LT(median(publish_ms), 5.0);
}

}  // namespace
