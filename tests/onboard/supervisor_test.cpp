// The agent's state machine: every mode transition, every command rejection, proposals and
// approvals, duplicates and the ground-link watchdog, on the simulated vessel.
#include <gtest/gtest.h>

#include "helmtune/agent/supervisor.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/trial.hpp"

namespace helmtune::agent {
namespace {

AgentConfig test_config() {
  AgentConfig c;
  c.autopilot = charlie_autopilot();
  c.simulation = charlie_vessel();
  c.simulation.rudder.rate_rps = deg_to_rad(1000.0);
  c.simulation.wave.torque_std = 0.0;
  c.safety.ground_link_timeout_s = 10.0;
  return c;
}

// The supervisor in closed loop with the simulated vessel; the link clock is the loop clock.
class Harness {
 public:
  explicit Harness(const AgentConfig& c = test_config(),
                   const std::optional<StoredGains>& restored = std::nullopt)
      : sup(c, restored), vessel(c.simulation) {
    step();
  }
  void step() {
    vessel.advance(t - vessel.time_s());
    vessel.command_rudder(sup.step(t, vessel.compass(), t));
    t += 0.125;
  }
  void run(double s) {
    for (double end = t + s; t < end;) step();
  }
  CommandReply send(CommandRequest c) {
    c.sender = c.sender.empty() ? "ground-1" : c.sender;
    c.session = 42;
    c.command_id = c.command_id ? c.command_id : ++next_id;
    return sup.handle(c, t);
  }
  CommandReply send(CommandKind kind) {
    CommandRequest c;
    c.kind = kind;
    return send(c);
  }
  CommandReply heading(double deg) {
    CommandRequest c;
    c.kind = CommandKind::kSetHeading;
    c.heading_rad = deg_to_rad(deg);
    return send(c);
  }
  CommandReply decide(CommandKind kind, std::uint32_t id) {
    CommandRequest c;
    c.kind = kind;
    c.proposal_id = id;
    return send(c);
  }
  // Runs an experiment to its proposal, with heartbeats every second.
  bool experiment() {
    if (!send(CommandKind::kStartExperiment).accepted()) return false;
    for (int i = 0; i < 200 && sup.autopilot().mode() == Mode::kSelfOscillation; ++i) {
      run(1.0);
      sup.ground_contact(t);
    }
    return sup.proposal().has_value();
  }

  Supervisor sup;
  SimulatedVessel vessel;
  double t = 0.0;
  std::uint64_t next_id = 0;
};

TEST(Supervisor, ModeTransitionsFromIdle) {
  Harness h;
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kIdle);
  CommandRequest manual;
  manual.kind = CommandKind::kManualRudder;
  manual.rudder_rad = deg_to_rad(5.0);
  ASSERT_TRUE(h.send(manual).accepted());
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kManual);
  ASSERT_TRUE(h.heading(90.0).accepted());
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kHeadingHold);
  ASSERT_TRUE(h.send(CommandKind::kIdle).accepted());
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kIdle);
  ASSERT_TRUE(h.send(CommandKind::kStartExperiment).accepted());  // from idle: about the heading
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kSelfOscillation);
  ASSERT_TRUE(h.send(CommandKind::kAbort).accepted());
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kHeadingHold);
  ASSERT_TRUE(h.send(CommandKind::kStartExperiment).accepted());
  ASSERT_TRUE(h.send(manual).accepted());  // manual during an experiment aborts it
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kManual);
  EXPECT_EQ(h.sup.autopilot().experiment_progress().failure, MonitorFailure::kAborted);
}

TEST(Supervisor, EveryRejectionHasAReasonAndChangesNothing) {
  Harness h;
  h.run(1.0);
  const auto expect_rejected = [&](CommandReply r, const std::string& fragment) {
    EXPECT_FALSE(r.accepted());
    EXPECT_NE(r.reason.find(fragment), std::string::npos) << r.reason;
    EXPECT_EQ(h.sup.autopilot().mode(), Mode::kIdle);
  };
  expect_rejected(h.heading(360.0), "value out of range");
  expect_rejected(h.heading(-1.0), "value out of range");
  CommandRequest manual;
  manual.kind = CommandKind::kManualRudder;
  manual.rudder_rad = deg_to_rad(36.0);
  expect_rejected(h.send(manual), "beyond the limit");
  expect_rejected(h.send(CommandKind::kAbort), "no experiment is running");
  expect_rejected(h.decide(CommandKind::kApprove, 1), "unknown proposal 1");
  expect_rejected(h.decide(CommandKind::kReject, 1), "unknown proposal 1");
  CommandRequest exp;
  exp.kind = CommandKind::kStartExperiment;
  exp.relay_rudder_rad = deg_to_rad(40.0);
  expect_rejected(h.send(exp), "relay_rudder");
  exp.relay_rudder_rad = -0.1;
  expect_rejected(h.send(exp), "value out of range");
  exp.relay_rudder_rad = 0.0;
  exp.half_periods_required = 1;
  expect_rejected(h.send(exp), "half_periods_required");
  exp.half_periods_required = 0;
  exp.spread_threshold = 1.5;
  expect_rejected(h.send(exp), "spread_threshold");
  EXPECT_EQ(h.sup.autopilot().experiment_id(), 0u);
}

TEST(Supervisor, ProposalWaitsForApprovalOfThatExactId) {
  Harness h;
  ASSERT_TRUE(h.heading(45.0).accepted());
  h.run(20.0);
  const HeadingGains before = h.sup.active_gains().gains;
  ASSERT_TRUE(h.experiment());
  EXPECT_TRUE(h.sup.take_proposal_changed());
  const ProposalRecord p = *h.sup.proposal();
  EXPECT_EQ(p.proposal_id, 1u);
  EXPECT_EQ(p.state, ProposalState::kPending);
  // Back in heading hold on the old gains, waiting.
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kHeadingHold);
  h.run(30.0);
  EXPECT_DOUBLE_EQ(h.sup.autopilot().active_gains().k_i, before.k_i);
  EXPECT_FALSE(h.decide(CommandKind::kApprove, 2).accepted());
  EXPECT_DOUBLE_EQ(h.sup.autopilot().active_gains().k_i, before.k_i);
  (void)h.sup.take_active_gains_changed();

  const CommandReply ok = h.decide(CommandKind::kApprove, 1);
  ASSERT_TRUE(ok.accepted()) << ok.reason;
  EXPECT_DOUBLE_EQ(h.sup.autopilot().active_gains().k_i, p.proposal.gains.k_i);
  EXPECT_EQ(h.sup.active_gains().source_proposal_id, 1u);
  EXPECT_EQ(h.sup.proposal()->state, ProposalState::kApproved);
  EXPECT_TRUE(h.sup.take_active_gains_changed());
  const auto persist = h.sup.take_gains_to_persist();
  ASSERT_TRUE(persist.has_value());
  EXPECT_EQ(persist->proposal_id, 1u);
  EXPECT_EQ(persist->approved_by, "ground-1");
  EXPECT_DOUBLE_EQ(persist->gains.k_p, p.proposal.gains.k_p);
  // Approving twice or rejecting afterwards is refused.
  EXPECT_NE(h.decide(CommandKind::kApprove, 1).reason.find("already approved"), std::string::npos);
  EXPECT_FALSE(h.decide(CommandKind::kReject, 1).accepted());
}

TEST(Supervisor, RejectDiscardsAndANewerExperimentSupersedes) {
  Harness h;
  ASSERT_TRUE(h.heading(10.0).accepted());
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  ASSERT_TRUE(h.decide(CommandKind::kReject, 1).accepted());
  EXPECT_EQ(h.sup.proposal()->state, ProposalState::kRejected);
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  EXPECT_EQ(h.sup.proposal()->proposal_id, 2u);
  h.run(20.0);
  ASSERT_TRUE(h.experiment());  // 3 supersedes the undecided 2
  const CommandReply stale = h.decide(CommandKind::kApprove, 2);
  EXPECT_FALSE(stale.accepted());
  EXPECT_NE(stale.reason.find("stale proposal 2"), std::string::npos) << stale.reason;
  EXPECT_TRUE(h.decide(CommandKind::kApprove, 3).accepted());
}

TEST(Supervisor, ApprovalDuringAnExperimentIsRefused) {
  Harness h;
  ASSERT_TRUE(h.heading(10.0).accepted());
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  ASSERT_TRUE(h.send(CommandKind::kStartExperiment).accepted());
  const CommandReply r = h.decide(CommandKind::kApprove, 1);
  EXPECT_FALSE(r.accepted());
  EXPECT_NE(r.reason.find("experiment is running"), std::string::npos) << r.reason;
  EXPECT_EQ(h.sup.proposal()->state, ProposalState::kPending);
}

TEST(Supervisor, EachCallExecutesRepeatsAreTheGatesBusiness) {
  Harness h;
  ASSERT_TRUE(h.heading(10.0).accepted());
  h.run(2.0);
  CommandRequest start;
  start.kind = CommandKind::kStartExperiment;
  start.command_id = 777;
  const CommandReply first = h.send(start);
  ASSERT_TRUE(first.accepted());
  EXPECT_EQ(first.command_id, 777u);
  EXPECT_EQ(first.session, 42u);
  EXPECT_EQ(first.sender, "ground-1");
  EXPECT_EQ(first.result, CommandResult::kAccepted);
  const CommandReply again = h.send(start);
  EXPECT_EQ(again.result, CommandResult::kRejected);  // already running
  EXPECT_EQ(h.sup.autopilot().experiment_id(), 1u);
}

TEST(Supervisor, HeartbeatsKeepTheExperimentAlive) {
  Harness h;
  ASSERT_TRUE(h.heading(10.0).accepted());
  h.run(2.0);
  ASSERT_TRUE(h.send(CommandKind::kStartExperiment).accepted());
  for (int i = 0; i < 15; ++i) {
    h.run(1.0);
    h.sup.ground_contact(h.t);
  }
  EXPECT_EQ(h.sup.autopilot().experiment_progress().reason.find("no ground station"),
            std::string::npos);
}

TEST(Supervisor, LosingEveryGroundStationAbortsTheExperiment) {
  Harness h;
  ASSERT_TRUE(h.heading(10.0).accepted());
  h.run(2.0);
  ASSERT_TRUE(h.send(CommandKind::kStartExperiment).accepted());
  h.run(9.5);
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kSelfOscillation);
  h.run(1.0);  // no heartbeat for more than 10 s
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kHeadingHold);
  EXPECT_NE(h.sup.autopilot().experiment_progress().reason.find("no ground station heard"),
            std::string::npos);
}

TEST(Supervisor, RestartComesBackOnTheRestoredGains) {
  StoredGains stored;
  stored.model = {280.0, 1100.0, 0.0, 0.2};
  stored.gains = design_gains(stored.model, DesignOptions{}).value();
  stored.proposal_id = 7;
  Harness h(test_config(), stored);
  EXPECT_DOUBLE_EQ(h.sup.autopilot().active_gains().k_i, stored.gains.k_i);
  EXPECT_EQ(h.sup.active_gains().source_proposal_id, 7u);
  ASSERT_TRUE(h.heading(10.0).accepted());
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  EXPECT_EQ(h.sup.proposal()->proposal_id, 8u);  // ids never repeat across restarts
}

}  // namespace
}  // namespace helmtune::agent
