// The agent's state machine: every mode transition, every command rejection, proposals and
// approvals, duplicates and the ground-link watchdog, on the simulated vessel.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "helmtune/agent/supervisor.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/prediction.hpp"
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
// Approved gains are "saved" in the step after they are asked for, successfully unless
// `save_fails` says why not.
class Harness {
 public:
  explicit Harness(const AgentConfig& c = test_config(),
                   const std::optional<StoredGains>& restored = std::nullopt)
      : sup(c, restored), vessel(c.simulation) {
    step();
  }
  StepOutput step(std::vector<CommandRequest> commands = {},
                  std::vector<Heartbeat> heartbeats = {}) {
    vessel.advance(t - vessel.time_s());
    StepInput in;
    in.heartbeats = std::move(heartbeats);
    in.now_s = t;
    in.compass = vessel.compass();
    in.propeller_n2 = vessel.propeller_n2();
    in.link_s = t;
    in.commands = std::move(commands);
    in.actuator_fault = actuator_fault;
    in.speed_mps = speed_mps;
    if (rudder_sensor) in.rudder_measured_rad = vessel.rudder_rad();
    if (save_asked && auto_save) {
      in.save = save_fails.empty() ? SaveOutcome{true, {}, disk.back()}
                                   : SaveOutcome{false, save_fails, {}};
      save_asked = false;
    }
    if (tuning && auto_tune) {
      in.tuning = std::exchange(tuning, std::nullopt);
      in.tuning_interim = tuning_interim;
    }
    StepOutput out = sup.step(in);
    // The worker's job, done at once and answered in the next step.
    if (out.tuning_to_run) {
      const TuningJob& j = *out.tuning_to_run;
      tuning = tune_experiment(j.experiment_id, j.measurement, j.record, j.setup);
      tuning_interim = j.interim;
      ++(j.interim ? interim_looks : tunings);
    }
    if (out.superseded) superseded.push_back(*out.superseded);
    if (out.identification_progressed) {
      progress_phases.push_back(sup.autopilot().experiment_progress().phase);
    }
    vessel.command_rudder(out.rudder_rad);
    if (out.gains_to_save) {
      saved.push_back(*out.gains_to_save);
      if (save_fails.empty()) disk.push_back(*out.gains_to_save);
      save_asked = true;
    }
    // The store's revert: back one approval, or to the fallback after the first.
    if (out.gains_to_revert) {
      if (save_fails.empty()) {
        if (disk.size() >= 2) {
          disk.pop_back();
        } else {
          disk = {*out.gains_to_revert};
        }
      }
      ++reverts;
      save_asked = true;
    }
    for (const auto& e : out.events) events.push_back(e.text);
    t += 0.125;
    return out;
  }
  void run(double s) {
    for (double end = t + s; t < end;) step();
  }
  // Sends one command and returns its reply, waiting up to two steps (an approval is
  // answered once its save is done).
  CommandReply send(CommandRequest c) {
    c.sender = c.sender.empty() ? "ground-1" : c.sender;
    c.session = c.session ? c.session : 42;
    c.command_id = c.command_id ? c.command_id : ++next_id;
    c.stamp_ns = static_cast<std::int64_t>(t * 1e9);  // the sender's clock: the link clock
    std::vector<CommandRequest> cmds{c};
    for (int i = 0; i < 3; ++i) {
      const StepOutput out = step(std::move(cmds));
      cmds.clear();
      for (const CommandReply& r : out.replies) {
        if (r.command_id == c.command_id && r.sender == c.sender) return r;
      }
    }
    return reply_to(c, CommandResult::kRejected, "no reply");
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
  // A ground station's heartbeat in the next step.
  void heartbeat(const std::string& sender = "ground-1") {
    step({}, {Heartbeat{sender, 42, static_cast<std::int64_t>(t * 1e9)}});
  }
  bool has_event(const std::string& fragment) const {
    for (const auto& e : events) {
      if (e.find(fragment) != std::string::npos) return true;
    }
    return false;
  }
  // Runs an experiment to its proposal, with heartbeats every second.
  bool experiment() {
    const CommandReply r = send(CommandKind::kStartExperiment);
    if (!r.accepted()) {
      ADD_FAILURE() << "experiment refused: " << r.reason;
      return false;
    }
    const std::uint32_t before = sup.proposal() ? sup.proposal()->proposal_id : 0;
    for (int i = 0; i < 200 && sup.autopilot().mode() == Mode::kSelfOscillation; ++i) {
      run(1.0);
      heartbeat();
    }
    step();  // the identification's answer
    return sup.proposal().has_value() && sup.proposal()->proposal_id != before;
  }

  Supervisor sup;
  SimulatedVessel vessel;
  double t = 0.0;
  std::uint64_t next_id = 0;
  bool auto_save = true;
  bool auto_tune = true;
  std::optional<ExperimentTuning> tuning;
  bool tuning_interim = false;
  int tunings = 0, interim_looks = 0;
  std::vector<ProposalRecord> superseded;
  std::vector<MonitorPhase> progress_phases;  // at each step that reported progress
  bool save_asked = false;
  std::string save_fails;
  std::vector<StoredGains> saved;
  std::vector<StoredGains> disk;  // the store: current last
  int reverts = 0;
  std::vector<std::string> events;
  std::string actuator_fault;       // the vehicle's rudder fault, passed in each step
  std::optional<double> speed_mps;  // the vehicle's GPS speed, passed in each step
  bool rudder_sensor = false;       // pass the vessel's true rudder as measured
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
  expect_rejected(h.send(CommandKind::kAbort), "nothing to abort: no experiment, manual rudder");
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

// START_EXPERIMENT is checked against the limits the agent publishes: a time limit below
// time_limit_min_s (0.001 s used to be accepted) and a hysteresis below hysteresis_min_rad
// are refused naming the field; the bounds themselves are accepted.
TEST(Supervisor, StartExperimentIsCheckedAgainstThePublishedLimits) {
  Harness h;
  ASSERT_TRUE(h.heading(45.0).accepted());
  h.run(20.0);
  const AgentLimits& l = h.sup.limits();
  ASSERT_DOUBLE_EQ(l.time_limit_min_s, 30.0);
  CommandRequest exp;
  exp.kind = CommandKind::kStartExperiment;
  for (const double limit_s : {0.001, std::nextafter(l.time_limit_min_s, 0.0), 3600.5}) {
    exp.time_limit_s = limit_s;
    const CommandReply r = h.send(exp);
    EXPECT_FALSE(r.accepted()) << limit_s;
    EXPECT_EQ(r.reason.rfind("value out of range: time_limit_s must be in [30, 3600] s, got ", 0),
              0u)
        << r.reason;
  }
  exp.time_limit_s = 0.001;
  EXPECT_EQ(h.send(exp).reason,
            "value out of range: time_limit_s must be in [30, 3600] s, got 0.001");
  exp.time_limit_s = 0.0;
  exp.half_periods_required = static_cast<std::uint32_t>(l.half_periods_max) + 1;
  EXPECT_EQ(h.send(exp).reason,
            "value out of range: half_periods_required must be in [2, 50], got 51");
  exp.half_periods_required = 0;
  exp.hysteresis_rad = 0.999 * l.hysteresis_min_rad;
  const CommandReply noisy = h.send(exp);
  EXPECT_FALSE(noisy.accepted());
  EXPECT_NE(noisy.reason.find("below 3 x the compass noise"), std::string::npos) << noisy.reason;
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kHeadingHold);
  EXPECT_EQ(h.sup.autopilot().experiment_id(), 0u);

  exp.hysteresis_rad = l.hysteresis_min_rad;
  exp.time_limit_s = l.time_limit_min_s;
  const CommandReply started = h.send(exp);
  ASSERT_TRUE(started.accepted()) << started.reason;
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kSelfOscillation);
  EXPECT_DOUBLE_EQ(h.sup.autopilot().experiment_params().monitor.time_limit_s, 30.0);
  EXPECT_DOUBLE_EQ(h.sup.autopilot().experiment_params().hysteresis_rad, l.hysteresis_min_rad);
}

TEST(Supervisor, ProposalWaitsForApprovalOfThatExactId) {
  Harness h;
  ASSERT_TRUE(h.heading(45.0).accepted());
  h.run(20.0);
  const HeadingGains before = h.sup.active_gains().gains;
  ASSERT_TRUE(h.experiment());
  const ProposalRecord p = *h.sup.proposal();
  EXPECT_EQ(p.proposal_id, 1u);
  EXPECT_EQ(p.state, ProposalState::kPending);
  // Back in heading hold on the old gains, waiting.
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kHeadingHold);
  h.run(30.0);
  EXPECT_DOUBLE_EQ(h.sup.autopilot().active_gains().k_i, before.k_i);
  EXPECT_FALSE(h.decide(CommandKind::kApprove, 2).accepted());
  EXPECT_DOUBLE_EQ(h.sup.autopilot().active_gains().k_i, before.k_i);

  const CommandReply ok = h.decide(CommandKind::kApprove, 1);
  ASSERT_TRUE(ok.accepted()) << ok.reason;
  EXPECT_DOUBLE_EQ(h.sup.autopilot().active_gains().k_i, p.design().gains.k_i);
  EXPECT_EQ(h.sup.active_gains().source_proposal_id, 1u);
  EXPECT_EQ(h.sup.proposal()->state, ProposalState::kApproved);
  ASSERT_EQ(h.saved.size(), 1u);
  EXPECT_EQ(h.saved[0].proposal_id, 1u);
  EXPECT_EQ(h.saved[0].approved_by, "ground-1");
  EXPECT_DOUBLE_EQ(h.saved[0].gains.k_p, p.design().gains.k_p);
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

// Commands pass the command gate inside the step: a repeat is answered again and not
// executed twice; the same id with other content is refused as such.
TEST(Supervisor, RepeatsAreAnsweredAgainAndConflictsRefused) {
  Harness h;
  ASSERT_TRUE(h.heading(10.0).accepted());
  h.run(2.0);
  CommandRequest start;
  start.kind = CommandKind::kStartExperiment;
  start.command_id = 777;
  start.session = 42;
  const CommandReply first = h.send(start);
  ASSERT_TRUE(first.accepted()) << first.reason;
  EXPECT_EQ(first.command_id, 777u);
  EXPECT_EQ(first.session, 42u);
  EXPECT_EQ(first.sender, "ground-1");
  h.run(1.0);
  const CommandReply again = h.send(start);
  EXPECT_EQ(again.result, CommandResult::kAccepted);  // the first answer, not "already running"
  EXPECT_EQ(h.sup.autopilot().experiment_id(), 1u);
  EXPECT_EQ(h.sup.commands().counters().duplicate, 1u);
  CommandRequest other = start;
  other.kind = CommandKind::kAbort;
  const CommandReply conflict = h.send(other);
  EXPECT_EQ(conflict.result, CommandResult::kRejected);
  EXPECT_NE(conflict.reason.find("reused with different content"), std::string::npos)
      << conflict.reason;
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kSelfOscillation);  // the abort did not run
}

TEST(Supervisor, HeartbeatsKeepTheExperimentAlive) {
  Harness h;
  ASSERT_TRUE(h.heading(10.0).accepted());
  h.run(2.0);
  ASSERT_TRUE(h.send(CommandKind::kStartExperiment).accepted());
  for (int i = 0; i < 15; ++i) {
    h.run(1.0);
    h.heartbeat();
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

// The ack of an approval comes only with the gains on disk, in the step they switch.
TEST(Supervisor, ApprovalIsAnsweredAndAppliedOnlyOnceTheGainsAreSaved) {
  Harness h;
  ASSERT_TRUE(h.heading(45.0).accepted());
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  const HeadingGains before = h.sup.active_gains().gains;
  const HeadingGains proposed = h.sup.proposal()->design().gains;
  h.auto_save = false;
  CommandRequest approve;
  approve.kind = CommandKind::kApprove;
  approve.proposal_id = 1;
  approve.sender = "ground-1";
  approve.command_id = 900;
  StepOutput out = h.step({approve});
  EXPECT_TRUE(out.replies.empty());
  ASSERT_TRUE(out.gains_to_save.has_value());
  EXPECT_EQ(out.gains_to_save->proposal_id, 1u);
  EXPECT_TRUE(out.proposal_changed);
  EXPECT_EQ(h.sup.proposal()->state, ProposalState::kApproving);
  EXPECT_DOUBLE_EQ(h.sup.autopilot().active_gains().k_i, before.k_i);

  // While saving: a repeat is not executed again and not answered; other proposal commands
  // and a new experiment are refused.
  CommandRequest reject;
  reject.kind = CommandKind::kReject;
  reject.proposal_id = 1;
  reject.sender = "ground-2";
  reject.command_id = 5;
  CommandRequest start;
  start.kind = CommandKind::kStartExperiment;
  start.sender = "ground-2";
  start.command_id = 6;
  out = h.step({approve, reject, start});
  EXPECT_FALSE(out.gains_to_save.has_value());
  ASSERT_EQ(out.replies.size(), 2u);
  EXPECT_FALSE(out.replies[0].accepted());
  EXPECT_NE(out.replies[0].reason.find("already being approved"), std::string::npos)
      << out.replies[0].reason;
  EXPECT_FALSE(out.replies[1].accepted());
  EXPECT_NE(out.replies[1].reason.find("being saved"), std::string::npos) << out.replies[1].reason;
  h.run(2.0);
  EXPECT_DOUBLE_EQ(h.sup.autopilot().active_gains().k_i, before.k_i);

  // The save completes: ack and switch in the same step.
  h.save_asked = true;
  h.auto_save = true;
  out = h.step();
  ASSERT_EQ(out.replies.size(), 1u);
  EXPECT_EQ(out.replies[0].command_id, 900u);
  EXPECT_TRUE(out.replies[0].accepted()) << out.replies[0].reason;
  EXPECT_TRUE(out.active_gains_changed);
  EXPECT_DOUBLE_EQ(h.sup.autopilot().active_gains().k_i, proposed.k_i);
  EXPECT_EQ(h.sup.proposal()->state, ProposalState::kApproved);
  // A later repeat gets the same answer.
  out = h.step({approve});
  ASSERT_EQ(out.replies.size(), 1u);
  EXPECT_TRUE(out.replies[0].accepted());
  EXPECT_FALSE(out.gains_to_save.has_value());
}

TEST(Supervisor, AFailedSaveRejectsTheApprovalAndKeepsTheOldGains) {
  Harness h;
  ASSERT_TRUE(h.heading(45.0).accepted());
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  const HeadingGains before = h.sup.active_gains().gains;
  h.save_fails = "cannot write state/approved_gains.json.tmp: No space left on device";
  const CommandReply r = h.decide(CommandKind::kApprove, 1);
  EXPECT_FALSE(r.accepted());
  EXPECT_NE(r.reason.find("old gains kept"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("No space left on device"), std::string::npos) << r.reason;
  EXPECT_DOUBLE_EQ(h.sup.autopilot().active_gains().k_i, before.k_i);
  EXPECT_EQ(h.sup.active_gains().source_proposal_id, 0u);
  EXPECT_EQ(h.sup.proposal()->state, ProposalState::kPending);  // may be approved again
  EXPECT_TRUE(h.has_event("No space left on device"));
  h.save_fails.clear();
  EXPECT_TRUE(h.decide(CommandKind::kApprove, 1).accepted());
  EXPECT_EQ(h.sup.active_gains().source_proposal_id, 1u);
}

// Link loss per mode (safety.*_link_loss): MANUAL holds the heading it has by default.
// On the shipped plant (40 deg/s servo, waves), as on the water.
TEST(Supervisor, LostLinkInManualHoldsTheCurrentHeading) {
  AgentConfig c = test_config();
  c.simulation = charlie_vessel();
  Harness h(c);
  h.run(2.0);
  CommandRequest manual;
  manual.kind = CommandKind::kManualRudder;
  manual.rudder_rad = deg_to_rad(20.0);
  ASSERT_TRUE(h.send(manual).accepted());
  h.run(9.5);
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kManual);
  EXPECT_DOUBLE_EQ(h.sup.autopilot().telemetry().rudder_cmd_rad, deg_to_rad(20.0));
  h.run(1.0);
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kHeadingHold);
  EXPECT_TRUE(h.sup.ground_link_lost());
  EXPECT_TRUE(
      h.has_event("ground link lost (no ground station heard for 10 s): MANUAL -> "
                  "HEADING_HOLD on"));
  // The boat stops turning: the reference is the heading at the loss, and the heading
  // settles near it instead of circling.
  const double reference = h.sup.autopilot().telemetry().reference_rad;
  h.run(60.0);
  EXPECT_LT(std::abs(heading_error(reference, h.vessel.true_heading_rad())), deg_to_rad(5.0));
  EXPECT_LT(std::abs(h.vessel.true_yaw_rate_rps()), deg_to_rad(1.0));
  // Contact again: one "restored" event; the mode is the operator's to change.
  h.heartbeat();
  EXPECT_FALSE(h.sup.ground_link_lost());
  EXPECT_TRUE(h.has_event("ground link restored"));
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kHeadingHold);
}

TEST(Supervisor, LinkLossActionsAreConfigurable) {
  AgentConfig c = test_config();
  c.safety.manual_link_loss = LinkLossAction::kIdle;
  c.safety.heading_hold_link_loss = LinkLossAction::kIdle;
  {
    Harness h(c);
    h.run(2.0);
    CommandRequest manual;
    manual.kind = CommandKind::kManualRudder;
    manual.rudder_rad = deg_to_rad(20.0);
    ASSERT_TRUE(h.send(manual).accepted());
    h.run(10.5);
    EXPECT_EQ(h.sup.autopilot().mode(), Mode::kIdle);
    EXPECT_DOUBLE_EQ(h.sup.autopilot().telemetry().rudder_cmd_rad, 0.0);
    EXPECT_TRUE(h.has_event("MANUAL -> IDLE"));
  }
  {
    Harness h(c);
    ASSERT_TRUE(h.heading(30.0).accepted());
    h.run(10.5);
    EXPECT_EQ(h.sup.autopilot().mode(), Mode::kIdle);
    EXPECT_TRUE(h.has_event("HEADING_HOLD -> IDLE"));
  }
  {
    Harness h;  // default: heading hold continues, and says so
    ASSERT_TRUE(h.heading(30.0).accepted());
    h.run(10.5);
    EXPECT_EQ(h.sup.autopilot().mode(), Mode::kHeadingHold);
    EXPECT_TRUE(h.has_event("HEADING_HOLD continues"));
    const std::size_t n = h.events.size();
    h.run(30.0);  // one event per loss, not one per step
    EXPECT_EQ(h.events.size(), n);
  }
}

// The stop centres the rudder whatever the clocks say (the stop once used a time 1e-13 s
// before the loop's and got the old rudder back).
TEST(Supervisor, StopCentresTheRudderAndAnswersAPendingApproval) {
  Harness h;
  ASSERT_TRUE(h.heading(45.0).accepted());
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  h.auto_save = false;
  CommandRequest approve;
  approve.kind = CommandKind::kApprove;
  approve.proposal_id = 1;
  approve.sender = "ground-1";
  approve.command_id = 77;
  h.step({approve});
  CommandRequest manual;
  manual.kind = CommandKind::kManualRudder;
  manual.rudder_rad = deg_to_rad(20.0);
  ASSERT_TRUE(h.send(manual).accepted());
  h.run(1.0);
  const StepOutput out = h.sup.stop("stopped by signal Terminated", std::nullopt);
  EXPECT_DOUBLE_EQ(out.rudder_rad, 0.0);
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kIdle);
  EXPECT_DOUBLE_EQ(h.sup.autopilot().telemetry().rudder_cmd_rad, 0.0);
  ASSERT_EQ(out.replies.size(), 1u);
  EXPECT_EQ(out.replies[0].command_id, 77u);
  EXPECT_FALSE(out.replies[0].accepted());
  EXPECT_NE(out.replies[0].reason.find("before the save completed"), std::string::npos);
}

// On the shipped servo and waves the proposal carries the three estimates; the gains come
// from the refined one, whose intervals cover the truth where the paper's DF is biased.
// REVERT walks back through the approvals to the configured gains, each step acked once the
// store has it, and is refused with nothing left to revert.
TEST(Supervisor, RevertWalksBackToTheConfiguredGains) {
  Harness h;
  const HeadingGains configured = h.sup.active_gains().gains;
  const CommandReply nothing = h.send(CommandKind::kRevert);
  EXPECT_FALSE(nothing.accepted());
  EXPECT_EQ(nothing.reason, "the configured gains are in force: nothing to revert");
  ASSERT_TRUE(h.heading(20.0).accepted());
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  const std::uint32_t first = h.sup.proposal()->proposal_id;
  ASSERT_TRUE(h.decide(CommandKind::kApprove, first).accepted());
  const HeadingGains first_gains = h.sup.active_gains().gains;
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  const std::uint32_t second = h.sup.proposal()->proposal_id;
  ASSERT_TRUE(h.decide(CommandKind::kApprove, second).accepted());
  EXPECT_EQ(h.sup.active_gains().source_proposal_id, second);
  EXPECT_NE(h.sup.active_gains().gains.k_i, first_gains.k_i);

  const CommandReply back1 = h.send(CommandKind::kRevert);
  ASSERT_TRUE(back1.accepted()) << back1.reason;
  EXPECT_EQ(back1.reason, "gains of proposal " + std::to_string(first) + " in force");
  EXPECT_EQ(h.sup.active_gains().source_proposal_id, first);
  EXPECT_DOUBLE_EQ(h.sup.active_gains().gains.k_i, first_gains.k_i);
  EXPECT_TRUE(h.has_event("gains of proposal " + std::to_string(second) + " reverted by ground-1"));

  const CommandReply back2 = h.send(CommandKind::kRevert);
  ASSERT_TRUE(back2.accepted()) << back2.reason;
  EXPECT_EQ(back2.reason, "configured gains in force");
  EXPECT_EQ(h.sup.active_gains().source_proposal_id, 0u);
  EXPECT_DOUBLE_EQ(h.sup.active_gains().gains.k_i, configured.k_i);
  EXPECT_DOUBLE_EQ(h.sup.active_gains().gains.k_d, configured.k_d);
  EXPECT_FALSE(h.send(CommandKind::kRevert).accepted());
  EXPECT_EQ(h.reverts, 2);

  // A revert the store cannot write keeps the gains in force.
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  ASSERT_TRUE(h.decide(CommandKind::kApprove, h.sup.proposal()->proposal_id).accepted());
  const HeadingGains in_force = h.sup.active_gains().gains;
  h.save_fails = "No space left on device";
  const CommandReply failed = h.send(CommandKind::kRevert);
  EXPECT_FALSE(failed.accepted());
  EXPECT_NE(failed.reason.find("gains not reverted, current gains kept: No space left"),
            std::string::npos)
      << failed.reason;
  EXPECT_DOUBLE_EQ(h.sup.active_gains().gains.k_i, in_force.k_i);
}

TEST(Supervisor, ProposalCarriesThreeEstimatesAndIsDesignedFromTheRefinedFit) {
  AgentConfig c = test_config();
  c.simulation = charlie_vessel();  // 40 deg/s servo, 2 Hz noisy compass, waves
  c.autopilot.rudder_rate_rps = c.simulation.rudder.rate_rps;
  Harness h(c);
  ASSERT_TRUE(h.heading(30.0).accepted());
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  EXPECT_EQ(h.tunings, 1);
  const ProposalRecord& p = *h.sup.proposal();
  const YawModel& truth = c.simulation.truth;
  ASSERT_EQ(p.method, ModelMethod::kRefined) << p.tuning.fit_warning;
  const ModelCandidate& paper = p.tuning.candidate(ModelMethod::kPaperDf);
  const ModelCandidate& refined = p.tuning.candidate(ModelMethod::kRefined);
  ASSERT_TRUE(paper.available);
  ASSERT_TRUE(refined.available);
  EXPECT_FALSE(paper.intervals);
  EXPECT_TRUE(refined.intervals);
  EXPECT_GT(paper.inertia.value, 1.10 * truth.inertia);  // the DF's known bias on this servo
  EXPECT_NEAR(refined.inertia.value, truth.inertia, 0.05 * truth.inertia);
  EXPECT_NEAR(refined.quadratic_drag.value, truth.quadratic_drag, 0.15 * truth.quadratic_drag);
  EXPECT_LT(refined.inertia.lower95, refined.inertia.value);
  EXPECT_GT(refined.inertia.upper95, refined.inertia.value);
  EXPECT_GT(p.tuning.quality.samples, 50);
  EXPECT_LT(p.tuning.quality.nrmse, 0.15);
  // Designed against the predicted loop: the configured servo, compass and control rate.
  const LoopSetup loop =
      loop_setup(c.autopilot, c.autopilot.compass_rate_hz, 1.0 / c.control_rate_hz);
  const LoopDesign expected = design_for_loop(refined.model(), c.autopilot.design, loop).value();
  EXPECT_DOUBLE_EQ(p.design().gains.k_i, expected.gains.k_i);
  EXPECT_DOUBLE_EQ(p.design().gains.k_d, expected.gains.k_d);
  const PredictedStep& kf = p.design().kalman;
  EXPECT_FALSE(kf.nominal);
  EXPECT_TRUE(kf.stable) << kf.warning;
  EXPECT_NEAR(kf.first_max_ratio, 1.0, 0.05);
  EXPECT_LE(kf.metrics.overshoot, 0.02);
  EXPECT_FALSE(p.design().euler_backward.nominal);
  EXPECT_TRUE(h.has_event("identified (refined)"));
}

// CHOOSE_MODEL designs the same experiment from another estimate under a new id; the old
// proposal is superseded and approving it is refused, so an approval applies what was shown.
TEST(Supervisor, ChoosingAnotherModelSupersedesTheProposal) {
  Harness h;
  ASSERT_TRUE(h.heading(20.0).accepted());
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  const std::uint32_t first = h.sup.proposal()->proposal_id;
  const ModelMethod from = h.sup.proposal()->method;
  CommandRequest choose;
  choose.kind = CommandKind::kChooseModel;
  choose.proposal_id = first;
  choose.model_method = from;
  const CommandReply same = h.send(choose);
  EXPECT_FALSE(same.accepted());
  EXPECT_NE(same.reason.find("already designed from"), std::string::npos) << same.reason;

  choose.model_method = ModelMethod::kPaperDf;
  const CommandReply ok = h.send(choose);
  ASSERT_TRUE(ok.accepted()) << ok.reason;
  const std::uint32_t second = first + 1;
  EXPECT_EQ(ok.reason, "new proposal " + std::to_string(second) + " from the paper DF model");
  ASSERT_EQ(h.superseded.size(), 1u);
  EXPECT_EQ(h.superseded[0].proposal_id, first);
  EXPECT_EQ(h.superseded[0].state, ProposalState::kSuperseded);
  const ProposalRecord p = *h.sup.proposal();
  EXPECT_EQ(p.proposal_id, second);
  EXPECT_EQ(p.method, ModelMethod::kPaperDf);
  EXPECT_EQ(p.tuning.experiment_id, h.superseded[0].tuning.experiment_id);
  EXPECT_NE(p.design().gains.k_i, h.superseded[0].design().gains.k_i);

  const CommandReply stale = h.decide(CommandKind::kApprove, first);
  EXPECT_FALSE(stale.accepted());
  EXPECT_NE(stale.reason.find("stale proposal"), std::string::npos) << stale.reason;
  choose.proposal_id = first;
  choose.model_method = ModelMethod::kRefined;
  EXPECT_FALSE(h.send(choose).accepted());  // choosing on a superseded proposal too

  ASSERT_TRUE(h.decide(CommandKind::kApprove, second).accepted());
  ASSERT_EQ(h.saved.size(), 1u);
  EXPECT_DOUBLE_EQ(h.saved[0].gains.k_i, p.design().gains.k_i);
  EXPECT_DOUBLE_EQ(h.saved[0].model.inertia, p.model().inertia.value);
  EXPECT_DOUBLE_EQ(h.sup.autopilot().active_gains().k_i, p.design().gains.k_i);
}

// While the worker identifies an experiment nothing may be approved or started: the
// proposal that follows would supersede it.
TEST(Supervisor, NothingIsApprovedOrStartedWhileAnExperimentIsIdentified) {
  Harness h;
  ASSERT_TRUE(h.heading(20.0).accepted());
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  const std::uint32_t first = h.sup.proposal()->proposal_id;
  h.run(20.0);
  h.auto_tune = false;
  ASSERT_TRUE(h.send(CommandKind::kStartExperiment).accepted());
  for (int i = 0; i < 200 && h.sup.autopilot().mode() == Mode::kSelfOscillation; ++i) {
    h.run(1.0);
    h.heartbeat();
  }
  ASSERT_NE(h.sup.identifying(), 0u);
  const CommandReply approve = h.decide(CommandKind::kApprove, first);
  EXPECT_FALSE(approve.accepted());
  EXPECT_NE(approve.reason.find("is being identified"), std::string::npos) << approve.reason;
  const CommandReply start = h.send(CommandKind::kStartExperiment);
  EXPECT_FALSE(start.accepted());
  EXPECT_NE(start.reason.find("is being identified"), std::string::npos) << start.reason;
  EXPECT_EQ(h.sup.proposal()->proposal_id, first);
  h.auto_tune = true;
  h.step();
  EXPECT_EQ(h.sup.identifying(), 0u);
  EXPECT_EQ(h.sup.proposal()->proposal_id, first + 1);
  EXPECT_EQ(h.superseded.back().proposal_id, first);
}

// The interval end rule ends the experiment once the refined fit of the record so far has
// I_r and k_rr within +-2 %, sooner than the paper's consistency rule on the same vessel.
TEST(Supervisor, IntervalRuleEndsTheExperimentBeforeTheConsistencyRule) {
  auto run = [](EndRule rule, int& half_periods, int& looks, double& elapsed_s) {
    AgentConfig c = test_config();
    c.simulation = charlie_vessel();  // 40 deg/s servo, 2 Hz noisy compass, waves
    c.identification.end_rule = rule;
    Harness h(c);
    EXPECT_TRUE(h.heading(30.0).accepted());
    h.run(20.0);
    EXPECT_TRUE(h.experiment());
    half_periods = h.sup.autopilot().experiment_progress().half_periods;
    elapsed_s = h.sup.autopilot().experiment_progress().elapsed_s;
    looks = h.interim_looks;
    EXPECT_TRUE(h.sup.proposal().has_value());
    if (rule == EndRule::kIntervals) {
      EXPECT_TRUE(h.has_event("ended early: 95 % intervals"));
    }
    // The end is reported (published as IDENTIFIED, recorded), whichever rule ended it.
    EXPECT_EQ(
        std::count(h.progress_phases.begin(), h.progress_phases.end(), MonitorPhase::kConverged),
        1);
    return h.sup.proposal() ? h.sup.proposal()->model().model() : YawModel{};
  };
  int hp_int = 0, hp_cons = 0, looks_int = 0, looks_cons = 0;
  double t_int = 0, t_cons = 0;
  const YawModel by_intervals = run(EndRule::kIntervals, hp_int, looks_int, t_int);
  const YawModel by_consistency = run(EndRule::kConsistency, hp_cons, looks_cons, t_cons);
  std::printf("intervals: %d half-periods %.1f s, %d looks; consistency: %d half-periods %.1f s\n",
              hp_int, t_int, looks_int, hp_cons, t_cons);
  EXPECT_EQ(looks_cons, 0);
  EXPECT_GT(looks_int, 0);
  EXPECT_LT(hp_int, hp_cons);
  const YawModel truth = charlie_vessel().truth;
  EXPECT_NEAR(by_intervals.inertia, truth.inertia, 0.05 * truth.inertia);
  EXPECT_NEAR(by_intervals.quadratic_drag, truth.quadratic_drag, 0.10 * truth.quadratic_drag);
  EXPECT_NEAR(by_consistency.inertia, truth.inertia, 0.05 * truth.inertia);
}

// The agent refuses an estimator switch its own prediction calls unstable: on a 0.5 Hz
// compass the backward difference cannot carry the loop the KF designed gains expect.
TEST(Supervisor, AnEstimatorSwitchPredictedUnstableIsRefused) {
  AgentConfig c = test_config();
  c.simulation.compass.rate_hz = 0.5;
  c.autopilot.compass_rate_hz = 0.5;
  c.autopilot.compass_stale_s = 5.0;
  c.autopilot.experiment.monitor.time_limit_periods = 0.0;  // converges after about 9 periods
  Harness h(c);
  ASSERT_TRUE(h.heading(20.0).accepted());
  h.run(30.0);
  ASSERT_TRUE(h.experiment());
  const ProposalRecord p = *h.sup.proposal();
  EXPECT_TRUE(p.design().kalman.stable) << p.design().kalman.warning;
  ASSERT_TRUE(h.decide(CommandKind::kApprove, p.proposal_id).accepted());
  ASSERT_TRUE(h.sup.active_design().has_value());
  ASSERT_FALSE(p.design().euler_backward.stable);
  CommandRequest eb;
  eb.kind = CommandKind::kSetEstimator;
  eb.estimator = EstimatorKind::kEulerBackward;
  const CommandReply r = h.send(eb);
  EXPECT_FALSE(r.accepted());
  EXPECT_NE(r.reason.find("predicted loop with EB and the active gains is unstable"),
            std::string::npos)
      << r.reason;
  EXPECT_EQ(h.sup.autopilot().telemetry().estimator, EstimatorKind::kKalman);
}

// The shipped vessel (40 deg/s servo, 2 Hz noisy compass, waves), identified and the
// proposal from `method` approved.
AgentConfig shipped_config() {
  AgentConfig c = test_config();
  c.simulation = charlie_vessel();
  c.autopilot.rudder_rate_rps = c.simulation.rudder.rate_rps;
  return c;
}

void approve_from(Harness& h, ModelMethod method) {
  ASSERT_TRUE(h.heading(30.0).accepted());
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  if (h.sup.proposal()->method != method) {
    CommandRequest c;
    c.kind = CommandKind::kChooseModel;
    c.proposal_id = h.sup.proposal()->proposal_id;
    c.model_method = method;
    ASSERT_TRUE(h.send(c).accepted());
  }
  const CommandReply r = h.decide(CommandKind::kApprove, h.sup.proposal()->proposal_id);
  ASSERT_TRUE(r.accepted()) << r.reason;
  h.run(30.0);  // settle on the new gains
}

CommandReply validate(Harness& h, double step_deg = 0.0) {
  CommandRequest c;
  c.kind = CommandKind::kValidateStep;
  c.heading_rad = deg_to_rad(step_deg);
  return h.send(c);
}

// Run until the validation ends, with heartbeats.
void finish_validation(Harness& h) {
  for (int i = 0; i < 120 && h.sup.validating(); ++i) {
    h.run(1.0);
    h.heartbeat();
  }
}

// VALIDATE_STEP on the refined proposal's gains: a 30 deg step measured from the compass
// and judged inside the band its prediction gave; the boat is left on the new heading.
TEST(Supervisor, ValidationStepOnTheRefinedGainsLandsInsideItsBand) {
  Harness h(shipped_config());
  approve_from(h, ModelMethod::kRefined);
  const PredictedStep& predicted = h.sup.active_design()->kalman;
  ASSERT_TRUE(predicted.band.available) << predicted.band.warning;
  EXPECT_TRUE(predicted.band.from_intervals);
  EXPECT_LE(predicted.band.first_max_ratio_lo, predicted.first_max_ratio);
  EXPECT_GE(predicted.band.first_max_ratio_hi, predicted.first_max_ratio);
  EXPECT_GT(predicted.band.first_max_ratio_hi - predicted.band.first_max_ratio_lo, 0.001);
  const double from = h.sup.autopilot().reference_rad();
  const CommandReply r = validate(h);
  ASSERT_TRUE(r.accepted()) << r.reason;
  ASSERT_TRUE(h.sup.validating());
  EXPECT_NEAR(rad_to_deg(heading_error(h.sup.autopilot().reference_rad(), from)), 30.0, 1e-6);
  EXPECT_EQ(validate(h).reason, "validation 1 is running");
  finish_validation(h);
  ASSERT_TRUE(h.sup.validation());
  const ValidationRecord& v = *h.sup.validation();
  std::printf("validation: %s\n", v.result.summary.c_str());
  ASSERT_EQ(v.state, ValidationState::kInside) << v.reason << v.result.summary;
  EXPECT_EQ(v.proposal_id, h.sup.active_gains().source_proposal_id);
  EXPECT_TRUE(v.result.measured);
  // First maximum near G_m's (14.7 s at 0.45 rad/s) and a few per cent of overshoot.
  EXPECT_NEAR(v.result.first_max_ratio.measured, 1.0, 0.3);
  EXPECT_LT(v.result.overshoot.measured, 0.06);
  EXPECT_NEAR(v.result.rise_ratio.measured, predicted.rise_ratio, 0.15);
  EXPECT_TRUE(h.has_event("inside the band"));
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kHeadingHold);
}

// The paper's DF gains are ~20 % hot on the shipped servo while their own model predicts
// G_m: the validation finds the step slower to rise than predicted and says so.
TEST(Supervisor, ValidationStepOnThePaperDfGainsFallsOutsideItsBand) {
  Harness h(shipped_config());
  approve_from(h, ModelMethod::kPaperDf);
  ASSERT_TRUE(validate(h, -30.0).accepted());
  finish_validation(h);
  ASSERT_TRUE(h.sup.validation());
  const ValidationRecord& v = *h.sup.validation();
  std::printf("validation: %s\n", v.result.summary.c_str());
  ASSERT_EQ(v.state, ValidationState::kOutside) << v.result.summary;
  EXPECT_FALSE(v.result.rise_ratio.inside);
  EXPECT_GT(v.result.rise_ratio.measured, v.result.rise_ratio.hi);
  EXPECT_TRUE(h.has_event("REVERT returns to the gains before"));
  // The offered way back.
  EXPECT_TRUE(h.send(CommandKind::kRevert).accepted());
}

TEST(Supervisor, ValidationIsRefusedWithoutPredictedGainsAndForAnotherStepSize) {
  Harness h(shipped_config());
  EXPECT_EQ(validate(h).reason, "a validation step starts from heading hold; the mode is IDLE");
  ASSERT_TRUE(h.heading(30.0).accepted());
  h.run(2.0);
  EXPECT_NE(validate(h).reason.find("no prediction for the gains in force (the configured gains)"),
            std::string::npos);
  h.run(18.0);
  ASSERT_TRUE(h.experiment());
  ASSERT_TRUE(h.decide(CommandKind::kApprove, h.sup.proposal()->proposal_id).accepted());
  const CommandReply early = validate(h);  // straight after the experiment
  EXPECT_NE(early.reason.find("the boat is not settled on its heading"), std::string::npos)
      << early.reason;
  h.run(30.0);
  const CommandReply wrong = validate(h, 20.0);
  EXPECT_NE(wrong.reason.find("the step must be +-30 deg"), std::string::npos) << wrong.reason;
  EXPECT_FALSE(h.sup.validating());
}

// Anything that takes over ends the validation as aborted, not judged.
TEST(Supervisor, ANewHeadingOrModeAbortsTheValidation) {
  Harness h(shipped_config());
  approve_from(h, ModelMethod::kRefined);
  ASSERT_TRUE(validate(h).accepted());
  h.run(5.0);
  ASSERT_TRUE(h.heading(10.0).accepted());
  ASSERT_TRUE(h.sup.validation());
  EXPECT_EQ(h.sup.validation()->state, ValidationState::kAborted);
  EXPECT_NE(h.sup.validation()->reason.find("reference was changed"), std::string::npos);
  h.run(40.0);
  ASSERT_TRUE(validate(h).accepted());
  h.run(5.0);
  ASSERT_TRUE(h.send(CommandKind::kIdle).accepted());
  EXPECT_EQ(h.sup.validation()->state, ValidationState::kAborted);
  EXPECT_EQ(h.sup.validation()->reason, "the mode changed to IDLE");
  EXPECT_EQ(h.sup.validation()->validation_id, 2u);
}

// A rudder whose port is gone: steering ends at once (IDLE), steering commands are refused
// naming the fault, IDLE and the rest still work; when it comes back, the boat can be steered.
TEST(Supervisor, ARudderThatCannotSteerEndsSteeringAndRefusesIt) {
  Harness h;
  ASSERT_TRUE(h.heading(30.0).accepted());
  h.run(5.0);
  ASSERT_TRUE(h.send(CommandKind::kStartExperiment).accepted());
  h.run(2.0);
  h.actuator_fault = "rudder maestro /dev/ttyACM0 channel 0: Input/output error";
  h.step();
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kIdle);
  EXPECT_TRUE(h.has_event("rudder cannot steer: rudder maestro /dev/ttyACM0"));
  const CommandReply r = h.heading(40.0);
  EXPECT_FALSE(r.accepted());
  EXPECT_EQ(r.reason, "the rudder cannot steer: " + h.actuator_fault);
  CommandRequest manual;
  manual.kind = CommandKind::kManualRudder;
  manual.rudder_rad = deg_to_rad(5.0);
  EXPECT_FALSE(h.send(manual).accepted());
  EXPECT_TRUE(h.send(CommandKind::kIdle).accepted());
  h.actuator_fault.clear();
  h.step();
  EXPECT_TRUE(h.has_event("rudder available again"));
  EXPECT_TRUE(h.heading(40.0).accepted());
}

// With vehicle.speed_band_mps, an experiment needs a GPS speed and keeps within the band of
// its start: a boat slowing by more aborts it, naming the speeds.
TEST(Supervisor, AnExperimentIsRefusedWithoutSpeedAndAbortedOutsideTheSpeedBand) {
  AgentConfig c = test_config();
  c.vehicle.speed_band_mps = 0.3;
  Harness h(c);
  ASSERT_TRUE(h.heading(30.0).accepted());
  h.run(5.0);
  const CommandReply none = h.send(CommandKind::kStartExperiment);
  EXPECT_FALSE(none.accepted());
  EXPECT_NE(none.reason.find("no fresh GPS speed over ground"), std::string::npos) << none.reason;
  h.speed_mps = 2.0;
  ASSERT_TRUE(h.send(CommandKind::kStartExperiment).accepted());
  h.run(5.0);
  h.speed_mps = 1.8;  // within 0.3
  h.run(2.0);
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kSelfOscillation);
  h.speed_mps = 1.6;
  h.step();
  EXPECT_NE(h.sup.autopilot().mode(), Mode::kSelfOscillation);
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kHeadingHold);  // aborted to heading hold
  EXPECT_TRUE(h.has_event("speed over ground 1.60 m/s left the band 2.00 +- 0.30 m/s"));
}

// With a rudder-angle sensor the experiment records the rudder it measured, not the servo
// model's, and the refined fit identifies the shipped plant from it.
TEST(Supervisor, AMeasuredRudderIsWhatTheExperimentRecords) {
  Harness h(shipped_config());
  h.rudder_sensor = true;
  ASSERT_TRUE(h.heading(30.0).accepted());
  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  const ExperimentRecord& rec = h.sup.autopilot().experiment_record();
  ASSERT_GT(rec.steps().size(), 100u);
  std::size_t reported = 0;
  for (const RecordedStep& s : rec.steps()) reported += s.applied_reported;
  EXPECT_EQ(reported, rec.steps().size());
  const ModelCandidate& refined = h.sup.proposal()->tuning.candidate(ModelMethod::kRefined);
  ASSERT_TRUE(refined.available) << refined.error;
  EXPECT_NEAR(refined.inertia.value, 285.51, 0.05 * 285.51);
  EXPECT_NEAR(refined.quadratic_drag.value, 1140.4, 0.15 * 1140.4);
}

// ABORT ends whatever manoeuvre runs: manual rudder and a validation step go to holding the
// heading the boat has now (the rudder is no longer held over); an experiment to heading hold.
TEST(Supervisor, AbortEndsManualRudderAndAValidationStepOnTheCurrentHeading) {
  Harness h(shipped_config());
  ASSERT_TRUE(h.heading(30.0).accepted());
  h.run(5.0);
  CommandRequest manual;
  manual.kind = CommandKind::kManualRudder;
  manual.rudder_rad = deg_to_rad(10.0);
  ASSERT_TRUE(h.send(manual).accepted());
  h.run(5.0);
  const double turning_at = h.sup.autopilot().telemetry().heading_rad;
  const CommandReply r = h.send(CommandKind::kAbort);
  ASSERT_TRUE(r.accepted()) << r.reason;
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kHeadingHold);
  EXPECT_LT(std::abs(heading_error(h.sup.autopilot().reference_rad(), turning_at)),
            deg_to_rad(2.0));
  EXPECT_TRUE(h.has_event("manual rudder aborted by ground-1: holding"));
  h.run(20.0);
  EXPECT_LT(std::abs(rad_to_deg(h.sup.autopilot().telemetry().rudder_cmd_rad)), 10.0);

  h.run(20.0);
  ASSERT_TRUE(h.experiment());
  ASSERT_TRUE(h.decide(CommandKind::kApprove, h.sup.proposal()->proposal_id).accepted());
  h.run(40.0);
  const double from = h.sup.autopilot().reference_rad();
  ASSERT_TRUE(validate(h).accepted());
  h.run(3.0);
  ASSERT_TRUE(h.send(CommandKind::kAbort).accepted());
  ASSERT_TRUE(h.sup.validation());
  EXPECT_EQ(h.sup.validation()->state, ValidationState::kAborted);
  EXPECT_EQ(h.sup.validation()->reason, "operator command from ground-1");
  EXPECT_EQ(h.sup.autopilot().mode(), Mode::kHeadingHold);
  // Holding where the turn had got to, short of the step's target.
  const double got = rad_to_deg(heading_error(h.sup.autopilot().reference_rad(), from));
  EXPECT_GT(got, 0.0);
  EXPECT_LT(got, 25.0);
}

}  // namespace
}  // namespace helmtune::agent
