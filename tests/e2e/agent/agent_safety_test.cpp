// The agent's safe stop and failsafes, as a process: whatever ends it, the last rudder it
// commands (as its black box records) is 0; a lost ground link puts MANUAL in heading hold.
#include <fcntl.h>
#include <sys/mount.h>

#include <cerrno>
#include <cstring>

#include <cmath>
#include <string>
#include <vector>

#include "agent_harness.hpp"

namespace {

using namespace helmtune::agent_test;
namespace fs = std::filesystem;
namespace msg = helmtune::msg;
using namespace std::chrono_literals;

class AgentSafety : public AgentFixture {
 protected:
  // The agent steering 20 deg of manual rudder, seen in its telemetry.
  void steer_manual(Client& client, double deg = 20.0) {
    ASSERT_TRUE(client.wait_matched()) << agent_log();
    msg::Command c;
    c.kind(msg::CMD_MANUAL_RUDDER);
    c.rudder_rad(rad(deg));
    ASSERT_TRUE(accepted(client.send(c))) << agent_log();
    const auto t = client.wait_for(
        client.telemetry_r, [&](auto& m) { return std::abs(m.rudder_cmd_rad() - rad(deg)) < 1e-9; },
        5s);
    ASSERT_TRUE(t.has_value()) << agent_log();
  }

  // The last telemetry sample the agent recorded.
  std::optional<msg::Telemetry> last_recorded_telemetry() const {
    const auto all = recorded<msg::Telemetry>(dir_ / "logs", "helmtune/telemetry");
    if (all.empty()) return std::nullopt;
    return all.back();
  }

  void expect_centred_stop(const std::string& what) {
    const auto last = last_recorded_telemetry();
    ASSERT_TRUE(last.has_value()) << what;
    EXPECT_DOUBLE_EQ(last->rudder_cmd_rad(), 0.0) << what;
    EXPECT_EQ(last->mode(), msg::MODE_IDLE) << what;
    EXPECT_NE(agent_log().find(": rudder centred"), std::string::npos) << what << agent_log();
  }
};

// SIGTERM, SIGINT, SIGHUP, SIGQUIT, SIGUSR1: a clean exit with the rudder centred, sent and
// recorded (all once left the rudder at 20 deg or killed the agent without a stop).
TEST_F(AgentSafety, EverySignalStopsWithTheRudderCentred) {
  for (const int sig : {SIGTERM, SIGINT, SIGHUP, SIGQUIT, SIGUSR1}) {
    SCOPED_TRACE(strsignal(sig));
    fs::remove_all(dir_ / "logs");
    fs::remove(dir_ / "agent.log");
    start_agent(4.0);
    {
      Client client(vehicle_);
      steer_manual(client);
    }
    EXPECT_EQ(stop_agent(sig), 0) << agent_log();
    expect_centred_stop(strsignal(sig));
    EXPECT_NE(agent_log().find(std::string("stopped by signal ") + strsignal(sig)),
              std::string::npos)
        << agent_log();
  }
}

// A closed stdout (SIGPIPE on the next log line) does not kill the agent.
TEST_F(AgentSafety, AClosedStdoutIsIgnoredAndTheStopStillCentres) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  start_agent(4.0, {}, {}, fds[1]);
  close(fds[1]);
  close(fds[0]);  // nobody reads the agent's output any more
  Client client(vehicle_);
  steer_manual(client);  // logs a line into the closed pipe
  msg::Command c;
  c.kind(msg::CMD_MANUAL_RUDDER);
  c.rudder_rad(rad(-25.0));
  ASSERT_TRUE(accepted(client.send(c)));
  ASSERT_EQ(waitpid(pid_, nullptr, WNOHANG), 0) << "the agent died";
  EXPECT_EQ(stop_agent(SIGTERM), 0);
  const auto last = last_recorded_telemetry();
  ASSERT_TRUE(last.has_value());
  EXPECT_DOUBLE_EQ(last->rudder_cmd_rad(), 0.0);
}

TEST_F(AgentSafety, DurationEndsWithTheRudderCentred) {
  start_agent(10.0, {}, {"--duration", "40"});
  Client client(vehicle_);
  steer_manual(client);
  EXPECT_EQ(wait_exit(20s), 0) << agent_log();
  expect_centred_stop("--duration");
  const auto last = last_recorded_telemetry();
  ASSERT_TRUE(last.has_value());
  EXPECT_NEAR(last->loop_time_s(), 40.0, 0.2);
}

TEST_F(AgentSafety, BadCommandLineValuesAreRefusedBeforeTheStart) {
  struct Case {
    std::vector<std::string> args;
    std::string fragment;
  };
  const std::vector<Case> cases = {
      {{"--vehicle", std::string(300, 'v')}, "--vehicle"},
      {{"--vehicle", "bad id"}, "--vehicle"},
      {{"--duration", "nan"}, "--duration"},
      {{"--duration", "-1"}, "--duration"},
      {{"--speed", "nan"}, "--speed"},
      {{"--speed", "inf"}, "--speed"},
      {{"--state-dir", ""}, "--state-dir"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args[0] + " " + c.args[1]);
    fs::remove(dir_ / "agent.log");
    start_agent(1.0, {}, c.args);
    const int status = wait_exit(10s);
    EXPECT_EQ(status, 2) << agent_log();
    EXPECT_NE(agent_log().find(c.fragment), std::string::npos) << agent_log();
    EXPECT_FALSE(fs::exists(dir_ / "logs")) << "started anyway";
  }
}

// MANUAL without a ground station: after safety.ground_link_timeout_s (2 s here) the agent
// holds the heading it has instead of circling on 20 deg of rudder.
TEST_F(AgentSafety, LostGroundLinkInManualHoldsTheHeading) {
  start_agent(4.0);
  Client client(vehicle_);
  steer_manual(client);
  const auto t0 = std::chrono::steady_clock::now();
  const auto hold = client.wait_for(
      client.telemetry_r, [](auto& t) { return t.mode() == msg::MODE_HEADING_HOLD; }, 10s,
      /*keep_alive=*/false);
  ASSERT_TRUE(hold.has_value()) << agent_log();
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GT(waited, 1.5);
  EXPECT_LT(waited, 4.0);
  EXPECT_NE(agent_log().find("ground link lost (no ground station heard for 2 s): MANUAL -> "
                             "HEADING_HOLD"),
            std::string::npos)
      << agent_log();
  // It steers back towards the heading it had: the rudder leaves the manual 20 deg.
  const auto steering = client.wait_for(
      client.telemetry_r, [](auto& t) { return t.rudder_cmd_rad() < rad(10.0); }, 10s, false);
  EXPECT_TRUE(steering.has_value());
}

// An experiment to its proposal on a fresh agent; returns the proposal.
std::optional<msg::GainsProposal> run_experiment(Client& client, const std::string& log) {
  if (!client.wait_matched()) return std::nullopt;
  if (!accepted(client.heading(90.0))) return std::nullopt;
  client.wait_for(
      client.telemetry_r, [](auto& t) { return t.loop_time_s() > 20.0; }, 10s);
  for (int i = 0; i < 20; ++i) {  // until the heading has settled enough to start
    if (accepted(client.send(msg::CMD_START_EXPERIMENT))) break;
    client.wait_for(
        client.telemetry_r, [](auto&) { return false; }, 200ms);
  }
  auto p = client.wait_for(
      client.proposal_r, [](auto& m) { return m.state() == msg::PROPOSAL_PENDING; }, 30s);
  if (!p) ADD_FAILURE() << "no proposal\n" << log;
  return p;
}

// kill -9 right after the ACCEPTED ack of an approval: the restart comes back on exactly
// those gains, every time (the ack once preceded the write and lost them 9 times of 9).
TEST_F(AgentSafety, AnAcknowledgedApprovalSurvivesKillNine) {
  for (int trial = 0; trial < 3; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    start_agent(40.0);
    std::uint32_t id = 0;
    double k_i = 0.0;
    {
      Client client(vehicle_, "kill-ground-" + std::to_string(trial));
      const auto p = run_experiment(client, agent_log());
      ASSERT_TRUE(p.has_value());
      id = p->proposal_id();
      k_i = p->gains().k_i();
      const auto ack = client.decide(msg::CMD_APPROVE_PROPOSAL, id);
      ASSERT_TRUE(accepted(ack)) << agent_log();
    }
    // Killed once the acknowledgement is in hand. (The client leaves first: a Fast DDS 2.9
    // participant still talking to a peer that SIGKILL ended can crash in its own teardown,
    // which is the test process's problem, not the agent's.)
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
    start_agent(40.0);
    Client late(vehicle_, "late-ground-" + std::to_string(trial));
    const auto g = late.wait_for(
        late.gains_r, [](auto&) { return true; }, 10s);
    ASSERT_TRUE(g.has_value()) << agent_log();
    EXPECT_EQ(g->source_proposal_id(), id);
    EXPECT_DOUBLE_EQ(g->gains().k_i(), k_i);
    EXPECT_EQ(stop_agent(SIGTERM), 0);
  }
}

// A full disk: the approval is refused with the reason, the old gains stay in force and on
// disk, and the proposal can be approved again once there is room.
TEST_F(AgentSafety, ApprovalOnAFullDiskIsRefusedAndTheOldGainsKept) {
  const fs::path state = dir_ / "state";
  fs::create_directories(state);
  if (::mount("tmpfs", state.c_str(), "tmpfs", 0, "size=16k") != 0) {
    GTEST_SKIP() << "cannot mount a tmpfs at " << state << ": " << std::strerror(errno);
  }
  struct Unmount {
    fs::path p;
    ~Unmount() { ::umount2(p.c_str(), MNT_DETACH); }
  } unmount{state};
  {
    std::ofstream fill(state / "filler", std::ios::binary);
    const std::string block(1024, 'x');
    while (fill.write(block.data(), static_cast<std::streamsize>(block.size())) && fill.flush()) {
    }
  }
  start_agent(40.0);
  Client client(vehicle_);
  const auto p = run_experiment(client, agent_log());
  ASSERT_TRUE(p.has_value());
  const auto ack = client.decide(msg::CMD_APPROVE_PROPOSAL, p->proposal_id());
  ASSERT_TRUE(ack.has_value()) << agent_log();
  EXPECT_EQ(ack->result(), msg::RESULT_REJECTED);
  EXPECT_NE(ack->reason().find("No space left on device"), std::string::npos) << ack->reason();
  EXPECT_NE(ack->reason().find("old gains kept"), std::string::npos) << ack->reason();
  const auto gains = client.wait_for(
      client.gains_r, [](auto&) { return true; }, 5s);
  ASSERT_TRUE(gains.has_value());
  EXPECT_EQ(gains->source_proposal_id(), 0u);
  std::vector<std::string> left;  // nothing but the filler: no gains file, no temporary file
  for (const auto& e : fs::directory_iterator(state)) left.push_back(e.path().filename());
  EXPECT_EQ(left, std::vector<std::string>{"filler"});
  // Room again: the same proposal is approved.
  fs::remove(state / "filler");
  EXPECT_TRUE(accepted(client.decide(msg::CMD_APPROVE_PROPOSAL, p->proposal_id())));
  EXPECT_TRUE(fs::exists(state / "approved_gains.json"));
}

// What a save cut short by a crash left behind is removed at start and reported.
TEST_F(AgentSafety, LeftoversOfAnInterruptedSaveAreCleanedAndReported) {
  fs::create_directories(dir_ / "state");
  std::ofstream(dir_ / "state" / "approved_gains.json.tmp") << "{\"format_version\": 2, \"cur";
  std::ofstream(dir_ / "state" / "notes.txt") << "not ours";
  start_agent(4.0);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  EXPECT_FALSE(fs::exists(dir_ / "state" / "approved_gains.json.tmp"));
  EXPECT_TRUE(fs::exists(dir_ / "state" / "notes.txt"));
  EXPECT_NE(agent_log().find("approved_gains.json.tmp (26 bytes) left by an interrupted save"),
            std::string::npos)
      << agent_log();
}

// A compass outage (simulation.compass_outages) in heading hold: FAILSAFE with the rudder
// centred within 1 s of the stale limit, and it stays there until the operator acts.
TEST_F(AgentSafety, CompassOutageCentresTheRudderWithinASecondOfTheStaleLimit) {
  config_["simulation"]["compass_outages"] =
      nlohmann::json::array({{{"start_s", 30.0}, {"duration_s", 20.0}}});
  start_agent(10.0);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  ASSERT_TRUE(accepted(client.heading(60.0))) << agent_log();
  const auto failsafe = client.wait_for(
      client.telemetry_r, [](auto& t) { return t.mode() == msg::MODE_FAILSAFE; }, 10s);
  ASSERT_TRUE(failsafe.has_value()) << agent_log();
  // The last sample before the outage is at 29.5 s (2 Hz); stale after 2 s: 31.5 s.
  EXPECT_GT(failsafe->loop_time_s(), 31.5);
  EXPECT_LE(failsafe->loop_time_s(), 32.5);
  EXPECT_DOUBLE_EQ(failsafe->rudder_cmd_rad(), 0.0);
  EXPECT_NE(agent_log().find("compass stale for more than 2 s: rudder centred"), std::string::npos)
      << agent_log();
  // The compass is back at 50 s; the boat stays centred until told otherwise.
  const auto later = client.wait_for(
      client.telemetry_r, [](auto& t) { return t.loop_time_s() > 55.0; }, 10s);
  ASSERT_TRUE(later.has_value());
  EXPECT_EQ(later->mode(), msg::MODE_FAILSAFE);
  EXPECT_DOUBLE_EQ(later->rudder_cmd_rad(), 0.0);
  EXPECT_TRUE(accepted(client.heading(60.0)));
}

// A command from a sender whose name is too long to answer (the ack is keyed on it) is
// refused without an answer; the agent carries on (such a name once ended its loop).
TEST_F(AgentSafety, AnOverlongSenderNameIsRefusedAndTheAgentCarriesOn) {
  start_agent(4.0);
  Client client(vehicle_);
  steer_manual(client, 10.0);
  {
    Client odd(vehicle_, std::string(100, 's'));
    ASSERT_TRUE(odd.wait_matched());
    msg::Command c;
    c.kind(msg::CMD_IDLE);
    EXPECT_FALSE(odd.send(c, 2s).has_value());  // no answer
  }
  ASSERT_EQ(waitpid(pid_, nullptr, WNOHANG), 0) << "the agent stopped\n" << agent_log();
  const auto still = client.wait_for(
      client.telemetry_r, [](auto& t) { return t.mode() == msg::MODE_MANUAL; }, 5s);
  EXPECT_TRUE(still.has_value()) << "the idle command must not have run";
  EXPECT_NE(agent_log().find("sender name longer than 64 characters"), std::string::npos)
      << agent_log();
}

}  // namespace
