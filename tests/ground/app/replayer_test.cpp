// The replayer on a recording written as the agent writes its black box (8 Hz steps, each
// published as acks, events, telemetry, status, identification, proposal, gains, zstd chunks
// of 1 s): the first screen before the file is decoded, seeks from checkpoints that give the
// screen of a fresh feed, n/p landing after their events, and a file that was not closed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "helmtune/recording/recorder.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "replay.hpp"
#include "replayer.hpp"

namespace {

namespace fs = std::filesystem;
namespace ts = helmtune::test_support;
namespace hg = helmtune::ground;
namespace msg = helmtune::msg;

constexpr std::uint64_t kT0 = 1'765'000'000'000'000'000ull;
constexpr std::uint64_t kStepNs = 125'000'000ull;  // 8 Hz
constexpr int kCycleSteps = 8 * 600;               // one ten-minute cycle
constexpr char kStation[] = "station-a";

// One ten-minute cycle per experiment: IDLE to 60 s, SET_HEADING, HEADING_HOLD, at 180 s
// START_EXPERIMENT, SELF_OSCILLATION collecting until 300 s, CONVERGED with the mode back to
// HEADING_HOLD in the same step, IDENTIFIED and a proposal a second later, APPROVE_PROPOSAL at
// 360 s and the gains in force two steps after its ack, IDLE at 540 s. Commands arrive 50 ms
// into a step and are answered in the next one; the station's heartbeat at 1 Hz.
class AgentTrial {
 public:
  AgentTrial(const fs::path& dir, int cycles) {
    helmtune::recording::RecorderOptions ro;
    ro.directory = dir;
    ro.vehicle_id = "charlie";
    ro.role = "agent";
    ro.min_free_bytes = 0;
    ro.rotate_seconds = 1e9;
    ro.queue_capacity = 1u << 20;
    ro.compression = helmtune::mcap::Compression::kZstd;
    helmtune::recording::Recorder recorder(ro);
    recorder_ = &recorder;
    std::mt19937_64 rng(11);
    std::normal_distribution<double> noise(0.0, 0.5 * std::numbers::pi / 180.0);
    msg::ActiveGains gains;
    gains.vehicle_id("charlie");
    gains.gains().k_i(0.5);
    gains.gains().k_p(1.0);
    gains.gains().k_d(2.0);
    publish_at(gains, 0, 6);
    const int steps = cycles * kCycleSteps;
    for (int k = 0; k < steps; ++k) {
      const int c = k / kCycleSteps;
      const int in = k % kCycleSteps;  // step in the cycle
      const std::uint32_t experiment = static_cast<std::uint32_t>(c + 1);
      const std::uint32_t proposal = experiment;
      const double s = in / 8.0;
      if (in == 60 * 8 - 1) command(k, msg::CMD_SET_HEADING, 0);
      if (in == 180 * 8 - 1) command(k, msg::CMD_START_EXPERIMENT, 0);
      if (in == 360 * 8 - 1) command(k, msg::CMD_APPROVE_PROPOSAL, proposal);
      if (in == 540 * 8 - 1) command(k, msg::CMD_IDLE, 0);
      const bool answer = in == 60 * 8 || in == 180 * 8 || in == 360 * 8 || in == 540 * 8;
      if (answer) {
        msg::CommandAck a;
        a.vehicle_id("charlie");
        a.sender(kStation);
        a.session(1);
        a.command_id(last_command_.command_id());
        a.kind(last_command_.kind());
        a.result(msg::RESULT_ACCEPTED);
        publish_at(a, k, 0);
      }
      msg::Telemetry t;
      t.vehicle_id("charlie");
      t.seq(static_cast<std::uint32_t>(k));
      t.loop_time_s(k / 8.0);
      t.mode(s < 60    ? msg::MODE_IDLE
             : s < 180 ? msg::MODE_HEADING_HOLD
             : s < 300 ? msg::MODE_SELF_OSCILLATION
             : s < 540 ? msg::MODE_HEADING_HOLD
                       : msg::MODE_IDLE);
      t.reference_rad(1.0);
      t.heading_rad(1.0 + 0.05 * std::sin(0.5 * s) + noise(rng));
      t.heading_error_rad(t.reference_rad() - t.heading_rad());
      t.rudder_cmd_rad(0.3 * t.heading_error_rad());
      t.rudder_max_rad(0.61);
      t.estimator(msg::ESTIMATOR_KALMAN);
      if (t.mode() == msg::MODE_SELF_OSCILLATION) {
        t.relay_state(std::sin(0.5 * s) > 0 ? msg::RELAY_HIGH : msg::RELAY_LOW);
      }
      publish_at(t, k, 2);
      if (in % 8 == 0) {
        msg::AgentStatus st;
        st.vehicle_id("charlie");
        st.version("0.1.0");
        st.uptime_s(k / 8.0);
        st.compass_healthy(true);
        st.simulated(true);
        st.speed_factor(1.0);
        publish_at(st, k, 3);
      }
      const bool collecting = s >= 180 && s < 300;
      if ((collecting && in % 8 == 0) || in == 300 * 8 || in == 301 * 8) {
        msg::IdentificationStatus id;
        id.vehicle_id("charlie");
        id.experiment_id(experiment);
        id.phase(collecting      ? msg::PHASE_COLLECTING
                 : in == 300 * 8 ? msg::PHASE_CONVERGED
                                 : msg::PHASE_IDENTIFIED);
        id.half_periods_required(6);
        id.half_periods_collected(std::min(6u, static_cast<std::uint32_t>((s - 180) / 20)));
        id.spread_threshold(0.05);
        id.elapsed_s(s - 180);
        id.time_limit_s(300);
        publish_at(id, k, 4);
      }
      if (in == 301 * 8 || in == 360 * 8) {
        msg::GainsProposal p;
        p.vehicle_id("charlie");
        p.proposal_id(proposal);
        p.experiment_id(experiment);
        p.inertia(285.0 + c);
        p.quadratic_drag(1140.0);
        p.gains().k_i(1.0 + 0.1 * c);
        p.gains().k_p(2.0);
        p.gains().k_d(3.0);
        p.state(in == 301 * 8 ? msg::PROPOSAL_PENDING : msg::PROPOSAL_APPROVED);
        publish_at(p, k, 5);
      }
      if (in == 360 * 8 + 2) {
        gains.gains().k_i(1.0 + 0.1 * c);
        gains.gains().k_p(2.0);
        gains.gains().k_d(3.0);
        gains.source_proposal_id(proposal);
        publish_at(gains, k, 6);
      }
      if (in % 8 == 4) {
        msg::Heartbeat h;
        h.vehicle_id("charlie");
        h.sender(kStation);
        h.session(1);
        recorder.record(h, kT0 + static_cast<std::uint64_t>(k) * kStepNs + 60'000'000ull);
      }
    }
    recorder.close();
    for (const auto& e : fs::directory_iterator(dir)) path_ = e.path();
    dropped_ = recorder.status().dropped;
  }

  const fs::path& path() const { return path_; }
  std::uint64_t dropped() const { return dropped_; }

 private:
  // Message `slot` of step k: 1 us apart in the agent's order.
  template <typename T>
  void publish_at(const T& m, int k, int slot) {
    recorder_->record(m, kT0 + static_cast<std::uint64_t>(k) * kStepNs +
                             static_cast<std::uint64_t>(slot) * 1000ull);
  }
  void command(int k, msg::CommandKind kind, std::uint32_t proposal) {
    last_command_ = msg::Command{};
    last_command_.vehicle_id("charlie");
    last_command_.sender(kStation);
    last_command_.session(1);
    last_command_.command_id(++command_id_);
    last_command_.kind(kind);
    last_command_.heading_rad(1.0);
    last_command_.proposal_id(proposal);
    recorder_->record(last_command_, kT0 + static_cast<std::uint64_t>(k) * kStepNs + 50'000'000ull);
  }

  helmtune::recording::Recorder* recorder_ = nullptr;
  msg::Command last_command_;
  std::uint64_t command_id_ = 0;
  fs::path path_;
  std::uint64_t dropped_ = 0;
};

hg::ViewModelConfig replay_config() {
  hg::ViewModelConfig config;
  config.replay = true;
  return config;
}

bool from_replay(const hg::Event& e) { return e.text.rfind("replay", 0) == 0; }

// The screen fields a replay shows, compared one by one.
void expect_same_screen(const hg::Screen& a, const hg::Screen& b, const std::string& where) {
  SCOPED_TRACE(where);
  EXPECT_EQ(a.vehicle_id, b.vehicle_id);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.link, b.link);
  EXPECT_EQ(a.have_telemetry, b.have_telemetry);
  EXPECT_EQ(a.heading_deg, b.heading_deg);
  EXPECT_EQ(a.reference_deg, b.reference_deg);
  EXPECT_EQ(a.rudder_deg, b.rudder_deg);
  EXPECT_EQ(a.relay_state, b.relay_state);
  EXPECT_EQ(a.loss_percent, b.loss_percent);
  ASSERT_EQ(a.heading_chart.size(), b.heading_chart.size());
  for (std::size_t i = 0; i < a.heading_chart.size(); ++i) {
    EXPECT_EQ(a.heading_chart[i].t_s, b.heading_chart[i].t_s);
    EXPECT_EQ(a.heading_chart[i].a, b.heading_chart[i].a);
  }
  EXPECT_EQ(a.rudder_chart.size(), b.rudder_chart.size());
  EXPECT_EQ(a.phase, b.phase);
  EXPECT_EQ(a.progress, b.progress);
  EXPECT_EQ(a.proposal.has_value(), b.proposal.has_value());
  if (a.proposal && b.proposal) {
    EXPECT_EQ(a.proposal->proposal_id, b.proposal->proposal_id);
  }
  EXPECT_EQ(a.proposal_status, b.proposal_status);
  EXPECT_EQ(a.proposal_flag, b.proposal_flag);
  EXPECT_EQ(a.active_source_proposal_id, b.active_source_proposal_id);
  ASSERT_EQ(a.gains.size(), b.gains.size());
  for (std::size_t i = 0; i < a.gains.size(); ++i) EXPECT_EQ(a.gains[i].active, b.gains[i].active);
  EXPECT_EQ(a.status.has_value(), b.status.has_value());
  if (a.status && b.status) {
    EXPECT_EQ(a.status->uptime_s, b.status->uptime_s);
  }
  ASSERT_EQ(a.alarms.size(), b.alarms.size());
  for (std::size_t i = 0; i < a.alarms.size(); ++i) EXPECT_EQ(a.alarms[i].name, b.alarms[i].name);
  // The event log without the replay's own lines; the view-model keeps 200 lines, of which
  // the replay's take a few, so the oldest may differ.
  std::vector<hg::Event> ea, eb;
  std::copy_if(a.events.begin(), a.events.end(), std::back_inserter(ea),
               [](const hg::Event& e) { return !from_replay(e); });
  std::copy_if(b.events.begin(), b.events.end(), std::back_inserter(eb),
               [](const hg::Event& e) { return !from_replay(e); });
  ASSERT_FALSE(eb.empty());
  const std::size_t n = std::min(ea.size(), eb.size());
  EXPECT_GE(n + 10, eb.size());
  for (std::size_t i = 1; i <= n; ++i) {
    EXPECT_EQ(ea[ea.size() - i].text, eb[eb.size() - i].text);
    EXPECT_EQ(ea[ea.size() - i].t_s, eb[eb.size() - i].t_s);
    EXPECT_EQ(ea[ea.size() - i].repeats, eb[eb.size() - i].repeats);
  }
}

// The screen of a view-model given the first `due` messages, nothing else.
hg::Screen fresh_screen(const std::vector<hg::ReplayMessage>& messages, std::size_t due,
                        std::uint64_t position_ns) {
  hg::ViewModel vm(replay_config());
  for (std::size_t i = 0; i < due; ++i) hg::feed(vm, messages[i]);
  return vm.screen(hg::to_seconds(position_ns));
}

class ReplayerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new ts::ScratchDir("helmtune-replayer");
    trial_ = new AgentTrial(scratch_->path() / "logs", 4);  // 40 minutes
  }
  static void TearDownTestSuite() {
    delete trial_;
    delete scratch_;
  }
  static ts::ScratchDir* scratch_;
  static AgentTrial* trial_;
};
ts::ScratchDir* ReplayerTest::scratch_ = nullptr;
AgentTrial* ReplayerTest::trial_ = nullptr;

// Per ten-minute cycle: 4800 telemetry, 600 status, 600 heartbeats, 120 identification while
// collecting and 2 after, 2 proposals, 1 gains, 4 commands and their 4 acks; and the initial
// gains.
constexpr std::uint64_t kCycleMessages = 4800 + 600 + 600 + 122 + 2 + 1 + 4 + 4;

TEST_F(ReplayerTest, FirstScreenComesBeforeTheFileIsDecoded) {
  ASSERT_EQ(trial_->dropped(), 0u);
  hg::Replayer replayer(trial_->path(), replay_config());
  const hg::ReplayLoader& loader = replayer.loader();
  EXPECT_TRUE(loader.indexed());
  EXPECT_EQ(loader.message_count(), 4 * kCycleMessages + 1);
  // A chunk closes once its messages span 1 s, so holds 1 s to 1.125 s of the 2400 s.
  EXPECT_GE(loader.chunk_count(), 2133u);
  EXPECT_LE(loader.chunk_count(), 2401u);
  // The summary gave the length; two chunks are decoded, about 2 s of the 40 min.
  EXPECT_EQ(loader.chunks_read(), 2u);
  EXPECT_GT(replayer.decoded(), 0u);
  EXPECT_LT(replayer.decoded(), 30u);
  EXPECT_FALSE(replayer.loaded());
  replayer.catch_up();
  const hg::Screen first = replayer.screen(118);
  EXPECT_EQ(first.mode, "IDLE");
  EXPECT_TRUE(first.have_telemetry);
  EXPECT_EQ(first.pending.rfind("REPLAY 00:00:00 / 00:39:59  x1  LOADING 0%  [", 0), 0u)
      << first.pending;

  std::size_t calls = 1;  // the constructor's
  while (replayer.load_chunk()) ++calls;
  EXPECT_TRUE(replayer.loaded());
  EXPECT_EQ(loader.chunks_read(), loader.chunk_count());
  EXPECT_GE(calls + 1, loader.chunk_count());  // about a chunk a call
  EXPECT_EQ(replayer.decoded(), loader.message_count());
  EXPECT_TRUE(loader.warnings().empty()) << loader.warnings().front();
  EXPECT_EQ(replayer.screen(118).pending.find("LOADING"), std::string::npos);
}

TEST_F(ReplayerTest, PlayingWaitsAtTheDecodedPartWhileLoading) {
  hg::Replayer replayer(trial_->path(), replay_config());
  hg::ReplayController& c = replayer.controller();
  // 61 chunks decoded (the constructor's and 60 more), of 1 s to 1.125 s each.
  for (int i = 0; i < 60; ++i) replayer.load_chunk();
  const std::uint64_t limit = c.limit_ns();
  EXPECT_GT(limit, kT0 + 60 * 1'000'000'000ull);
  EXPECT_LT(limit, kT0 + 69 * 1'000'000'000ull);
  c.seek_to(c.end_ns());
  EXPECT_EQ(c.position_ns(), limit);
  c.advance(10.0);
  EXPECT_EQ(c.position_ns(), limit);
  EXPECT_FALSE(c.paused());  // waits for more, not at the end
  replayer.catch_up();
  EXPECT_EQ(replayer.fed(), replayer.decoded());
  while (replayer.load_chunk()) {
  }
  c.seek_to(c.end_ns());
  EXPECT_EQ(c.position_ns(), c.end_ns());
  EXPECT_TRUE(c.at_end());
}

TEST_F(ReplayerTest, SeeksGiveTheScreenOfAFreshFeed) {
  hg::ReplayerOptions options;
  options.forward_feed_limit = 1000;  // about 100 s of the trial: longer seeks use a copy
  hg::Replayer replayer(trial_->path(), replay_config(), options);
  while (replayer.load_chunk()) {
  }
  const std::vector<hg::ReplayMessage>& messages = replayer.loader().messages();
  hg::ReplayController& c = replayer.controller();
  const std::uint64_t minute = 60'000'000'000ull;
  // To the end, back, forward again: every position within the experiment cycle's states.
  const std::vector<std::uint64_t> positions = {
      c.end_ns(),       kT0 + 25 * minute + 7, kT0 + 3 * minute,  kT0 + 37 * minute / 2,
      kT0 + 5 * minute, kT0 + 9 * minute,      kT0 + 39 * minute, kT0 + minute / 2};
  for (const std::uint64_t at : positions) {
    c.seek_to(at);
    replayer.catch_up();
    ASSERT_EQ(replayer.fed(), c.due());
    expect_same_screen(replayer.screen(118), fresh_screen(messages, c.due(), c.position_ns()),
                       "at " + hg::duration_text(hg::to_seconds(at - kT0)));
  }
  // Every seek back or over more than 1000 messages started from a copy.
  EXPECT_EQ(replayer.restores(), positions.size());
  // A short seek on feeds the view-model it has.
  c.seek_by(60.0);
  replayer.catch_up();
  EXPECT_EQ(replayer.restores(), positions.size());
  expect_same_screen(replayer.screen(118), fresh_screen(messages, c.due(), c.position_ns()),
                     "60 s on");
}

// The mode named after "->" in a mark's text, if it has one.
std::string mode_after(const std::string& text) {
  const std::size_t arrow = text.find("mode ");
  if (arrow == std::string::npos) return {};
  const std::size_t to = text.find(" -> ", arrow);
  const std::size_t end = text.find(';', to);
  return text.substr(to + 4, end == std::string::npos ? std::string::npos : end - to - 4);
}

TEST_F(ReplayerTest, NextAndPreviousLandAfterTheirEvents) {
  hg::Replayer replayer(trial_->path(), replay_config());
  while (replayer.load_chunk()) {
  }
  hg::ReplayController& c = replayer.controller();
  // Per cycle: SET_HEADING with its mode change, START_EXPERIMENT with its mode change and
  // start, the end (mode and CONVERGED), IDENTIFIED with the proposal, APPROVE_PROPOSAL, the
  // gains in force, IDLE with its mode change.
  ASSERT_EQ(c.marks().size(), 4u * 7u);
  c.toggle_pause();
  std::vector<std::uint64_t> landed;
  for (std::size_t i = 0; i < c.marks().size(); ++i) {
    replayer.key('n');
    landed.push_back(c.position_ns());
    const hg::ReplayMark& mark = c.marks()[i];
    ASSERT_EQ(c.position_ns(), mark.land_ns);
    const hg::Screen s = replayer.screen(118);
    SCOPED_TRACE(mark.text);
    const std::string mode = mode_after(mark.text);
    if (!mode.empty()) {
      EXPECT_EQ(s.mode, mode);
    }
    if (mark.text.find("starts") != std::string::npos) {
      EXPECT_EQ(s.phase, "COLLECTING");
    }
    if (mark.text.find("CONVERGED") != std::string::npos) {
      EXPECT_EQ(s.phase, "CONVERGED");
      EXPECT_EQ(s.mode, "HEADING_HOLD");
    }
    if (mark.text.find("proposal #") == 0 || mark.text.find("; proposal #") != std::string::npos) {
      ASSERT_TRUE(s.proposal.has_value());
      EXPECT_EQ(s.proposal_status.rfind("PENDING", 0), 0u) << s.proposal_status;
    }
    if (mark.text.find("in force") != std::string::npos) {
      EXPECT_NE(s.active_source_proposal_id, 0u);
    }
    // The jump is the newest line of EVENTS, and in the status line while there.
    ASSERT_FALSE(s.events.empty());
    EXPECT_EQ(s.events.back().text,
              "replay: " + hg::duration_text(hg::to_seconds(mark.land_ns - kT0)) + " " + mark.text);
    EXPECT_NE(s.pending.find("PAUSED  " + mark.text.substr(0, 50)), std::string::npos) << s.pending;
  }
  // The first cycle's marks, in order, as the trial has them.
  const std::vector<std::string> first_cycle = {
      "station-a sent SET_HEADING 57.3 deg (#1); mode IDLE -> HEADING_HOLD",
      "station-a sent START_EXPERIMENT (#2); mode HEADING_HOLD -> SELF_OSCILLATION; experiment "
      "1 starts",
      "mode SELF_OSCILLATION -> HEADING_HOLD; experiment 1 CONVERGED",
      "experiment 1 IDENTIFIED; proposal #1 of experiment 1",
      "station-a sent APPROVE_PROPOSAL 1 (#3)",
      "gains of proposal #1 in force",
      "station-a sent IDLE (#4); mode HEADING_HOLD -> IDLE",
  };
  for (std::size_t i = 0; i < first_cycle.size(); ++i) {
    EXPECT_EQ(c.marks()[i].text, first_cycle[i]);
  }
  // The last: nothing later, and the position stays.
  const std::uint64_t last = c.position_ns();
  replayer.key('n');
  EXPECT_EQ(c.position_ns(), last);
  EXPECT_EQ(replayer.screen(118).events.back().text, "replay: no later event");
  // Back through all of them, each p landing where n did.
  for (std::size_t i = landed.size() - 1; i-- > 0;) {
    replayer.key('p');
    ASSERT_EQ(c.position_ns(), landed[i]);
    const std::string mode = mode_after(c.marks()[i].text);
    if (!mode.empty()) {
      EXPECT_EQ(replayer.screen(118).mode, mode);
    }
  }
  replayer.key('p');
  EXPECT_EQ(c.position_ns(), landed.front());
  EXPECT_EQ(replayer.screen(118).events.back().text, "replay: no earlier event");
}

TEST_F(ReplayerTest, CommandsAndAcksAreInTheEventLog) {
  hg::Replayer replayer(trial_->path(), replay_config());
  while (replayer.load_chunk()) {
  }
  hg::ReplayController& c = replayer.controller();
  c.toggle_pause();
  for (int i = 0; i < 5; ++i) replayer.key('n');  // to the first APPROVE_PROPOSAL
  ASSERT_EQ(c.marks()[4].land_ns, c.position_ns());
  c.seek_by(0.2);  // its answer, in the next step
  replayer.catch_up();
  std::vector<std::string> texts;
  for (const hg::Event& e : replayer.screen(118).events) texts.push_back(e.text);
  const auto has = [&](const std::string& text) {
    return std::find(texts.begin(), texts.end(), text) != texts.end();
  };
  EXPECT_TRUE(has("station-a sent APPROVE_PROPOSAL 1 (#3)"));
  EXPECT_TRUE(has("agent accepted APPROVE_PROPOSAL of station-a (#3)"));
  EXPECT_TRUE(has("station-a sent START_EXPERIMENT (#2)"));
  EXPECT_TRUE(has("agent accepted START_EXPERIMENT of station-a (#2)"));
}

TEST(ReplayCheckpoints, AnIntervalOfZeroIsRefused) {
  try {
    hg::ReplayCheckpoints checkpoints(hg::ViewModel(replay_config()), 0.0);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("must be > 0 s, got 0"), std::string::npos) << e.what();
  }
}

// A file cut as by a power cut: no summary, read whole, with a warning; it still replays.
TEST_F(ReplayerTest, AFileThatWasNotClosedStillReplays) {
  const fs::path cut = scratch_->path() / "cut.mcap";
  {
    std::ifstream in(trial_->path(), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream out(cut, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  }
  hg::Replayer replayer(cut, replay_config());
  EXPECT_FALSE(replayer.loader().indexed());
  bool named = false;
  for (const std::string& w : replayer.loader().warnings()) {
    named = named || w.find("has no summary") != std::string::npos;
  }
  EXPECT_TRUE(named);
  while (replayer.load_chunk()) {
  }
  // About half of the 40 minutes.
  const double length = hg::to_seconds(replayer.controller().end_ns() - kT0);
  EXPECT_GT(length, 15 * 60.0);
  EXPECT_LT(length, 25 * 60.0);
  EXPECT_EQ(replayer.decoded(), replayer.loader().message_count());
  replayer.controller().seek_to(replayer.controller().end_ns());
  replayer.catch_up();
  const hg::Screen s = replayer.screen(118);
  EXPECT_TRUE(s.have_telemetry);
  EXPECT_TRUE(std::any_of(s.events.begin(), s.events.end(), [](const hg::Event& e) {
    return e.severity == hg::Severity::kWarning &&
           e.text.find("has no summary") != std::string::npos;
  }));
}

}  // namespace
