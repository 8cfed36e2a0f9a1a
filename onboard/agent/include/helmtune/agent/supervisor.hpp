// The agent's mode logic above the autopilot: commands with exactly one reply each, gains
// proposals that take effect only on an explicit approval of that exact proposal, and the
// ground-link watchdog that stops an unsupervised experiment. Pure: no DDS, no clock, no
// files; the process around it passes time in and publishes and persists what comes out.
// Repeats, age and identity of commands are the CommandGate's (command_gate.hpp): the
// supervisor executes what the gate lets through.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "helmtune/agent/command.hpp"
#include "helmtune/agent/command_gate.hpp"
#include "helmtune/agent/config.hpp"
#include "helmtune/agent/gains_store.hpp"
#include "helmtune/agent/limits.hpp"
#include "helmtune/autopilot.hpp"
#include "helmtune/validation.hpp"

namespace helmtune::agent {

// A converged experiment is identified three ways off the control loop (TuningJob, run by
// the agent's worker) before it is proposed. A newer proposal (a new experiment, or the
// same experiment designed from another model by CHOOSE_MODEL) supersedes an undecided one;
// approving the old id is then refused as stale. APPROVING: the approved gains are being
// written to disk; the ack and the switch to them come in the step the write completes.
enum class ProposalState { kPending, kApproving, kApproved, kRejected, kSuperseded };
const char* to_string(ProposalState state);

struct ProposalRecord {
  std::uint32_t proposal_id = 0;
  ProposalState state = ProposalState::kPending;
  ModelMethod method = ModelMethod::kRefined;  // the estimate the gains were designed from
  ExperimentTuning tuning;

  const ModelCandidate& model() const { return tuning.candidate(method); }
  const CandidateDesign& design() const { return tuning.design(method); }
};

// What the identification worker runs: tune_experiment() on a copy of the experiment.
struct TuningJob {
  std::uint32_t experiment_id = 0;
  OscillationMeasurement measurement;
  ExperimentRecord record{0, 0};
  TuningSetup setup;
  bool interim = false;  // a look at the running experiment (the interval end rule)
};

// VALIDATE_STEP: a heading step on the approved gains in force, judged against their
// proposal's predicted step and band (validation.hpp). It ends itself after its duration;
// anything that changes the mode, the reference, the estimator or the gains aborts it.
enum class ValidationState { kRunning, kInside, kOutside, kAborted, kUnmeasured };
const char* to_string(ValidationState state);

struct ValidationRecord {
  std::uint32_t validation_id = 0;
  std::uint32_t proposal_id = 0;  // of the gains validated
  ValidationState state = ValidationState::kRunning;
  EstimatorKind estimator = EstimatorKind::kKalman;
  ValidationSetup setup;
  StepValidationResult result;  // when inside, outside or unmeasured
  std::string reason;           // why aborted or unmeasured
};

struct ActiveGainsRecord {
  HeadingGains gains;
  std::uint32_t source_proposal_id = 0;  // 0: from the configuration
};

// A ground station's "I am here", on its own topic.
struct Heartbeat {
  std::string sender;
  std::uint64_t session = 0;
  std::int64_t stamp_ns = 0;
};

// The outcome of writing approved gains to disk, or of a revert (off the control thread).
struct SaveOutcome {
  bool ok = false;
  std::string error;
  std::optional<StoredGains> current;  // a revert's result: the gains now current on disk
};

// Everything one control step takes in.
struct StepInput {
  double now_s = 0.0;                    // the vehicle's clock (simulated time in simulation)
  CompassSample compass;                 // newest sample; new when its seq changed
  double propeller_n2 = 0.0;             // n^2 as measured now [V]
  double link_s = 0.0;                   // wall clock the ground link is judged on
  std::vector<CommandRequest> commands;  // received since the last step, oldest first
  std::vector<Heartbeat> heartbeats;
  std::uint64_t commands_dropped = 0;      // lost in the transport since the last step
  std::uint64_t commands_malformed = 0;    // refused before the supervisor (answered there)
  std::optional<SaveOutcome> save;         // result of the save asked for by an earlier step
  std::optional<ExperimentTuning> tuning;  // result of the TuningJob asked for by an earlier step
  bool tuning_interim = false;             // of an interim job
  std::string actuator_fault;              // the rudder cannot steer (vehicle_io.hpp), or empty
  std::optional<double> speed_mps;         // speed over ground from a fresh GPS fix
  // The rudder a rudder-angle sensor measures now; the experiment record (and so the
  // identification) uses it instead of the servo model when given.
  std::optional<double> rudder_measured_rad;
};

struct SupervisorEvent {
  AutopilotEvent::Severity severity = AutopilotEvent::Severity::kInfo;
  double time_s = 0.0;
  std::string source;  // "autopilot", "link", "command", "store", "agent"
  std::string text;
};

// Everything one control step gives out: to actuate, publish, record and persist.
struct StepOutput {
  double rudder_rad = 0.0;
  std::vector<CommandReply> replies;  // one per command, possibly steps later (approvals)
  std::vector<SupervisorEvent> events;
  bool identification_progressed = false;
  bool proposal_changed = false;
  bool active_gains_changed = false;
  std::optional<StoredGains> gains_to_save;  // write these; pass the outcome back in `save`
  // Revert the store (GainsStore::revert with this fallback); the outcome comes back in `save`.
  std::optional<StoredGains> gains_to_revert;
  std::optional<TuningJob> tuning_to_run;    // run this; pass the result back in `tuning`
  std::optional<ProposalRecord> superseded;  // publish before the new proposal
  bool validation_changed = false;           // started or ended: publish validation()
};

class Supervisor {
 public:
  // `restored`: the last approved gains from disk, used instead of the configured ones.
  Supervisor(const AgentConfig& config, const std::optional<StoredGains>& restored);

  // One control step: the autopilot on the newest sensor data, then the commands (what a
  // command changes acts from the next step on), then the ground-link watchdog.
  StepOutput step(const StepInput& in);

  // The safe stop: rudder centred at once, whatever the clocks say; a pending approval is
  // answered with `save` if its write finished, else refused.
  StepOutput stop(const std::string& why, const std::optional<SaveOutcome>& save);

  const Autopilot& autopilot() const { return autopilot_; }
  // What the commands are checked against (published on helmtune/limits).
  const AgentLimits& limits() const { return limits_; }
  const std::optional<ProposalRecord>& proposal() const { return proposal_; }
  // The autopilot's gains, with the proposal they came from.
  ActiveGainsRecord active_gains() const { return {autopilot_.active_gains(), active_source_id_}; }
  // The design of the approved proposal in force, with its predicted steps; none for the
  // configured or restored gains.
  const std::optional<CandidateDesign>& active_design() const { return active_design_; }
  // The validation step running or the last one on the gains in force, if any.
  const std::optional<ValidationRecord>& validation() const { return validation_; }
  bool validating() const { return validating_.has_value(); }
  // An approval or a revert waits for the store.
  bool approving() const { return pending_approval_.has_value(); }
  // The experiment whose identification runs on the worker, 0 if none.
  std::uint32_t identifying() const { return identifying_; }
  // The command gate: its counters and the sender sessions it tracks.
  const CommandGate& commands() const { return gate_; }
  // Seconds (wall clock) since any ground station was last heard; infinite if never.
  double since_ground_contact_s(double link_s) const;
  bool ground_link_lost() const { return link_lost_; }

 private:
  // The reply, or nullopt when it comes later (an approval waiting for its save).
  std::optional<CommandReply> handle(const CommandRequest& c, double link_s, StepOutput& out);
  std::string execute(const CommandRequest& c, StepOutput& out);
  std::string approve(const CommandRequest& c, StepOutput& out);
  std::string reject(const CommandRequest& c, StepOutput& out);
  std::string choose_model(const CommandRequest& c, StepOutput& out);
  std::string set_estimator(EstimatorKind kind);
  std::string revert(const CommandRequest& c, StepOutput& out);
  std::string abort(const CommandRequest& c, StepOutput& out);
  std::string start_validation(const CommandRequest& c, StepOutput& out);
  void watch_validation(const StepInput& in, StepOutput& out);
  void watch_settling();
  void end_validation(ValidationState state, std::string reason, StepOutput& out);
  // New gains in force: the last validation was of others.
  void forget_validation() {
    validating_.reset();
    validation_.reset();
  }
  void propose(ProposalRecord record, StepOutput& out);
  void adopt_tuning(ExperimentTuning tuning, StepOutput& out);
  void judge_interim(const ExperimentTuning& tuning, StepOutput& out);
  void ask_interim(StepOutput& out);
  std::string check_proposal_id(std::uint32_t id) const;
  void finish_approval(const SaveOutcome& save, StepOutput& out);
  void adopt_new_proposal(StepOutput& out);
  void watch_ground_link(double link_s, StepOutput& out);
  void collect_events(StepOutput& out);
  void event(StepOutput& out, AutopilotEvent::Severity severity, const char* source,
             std::string text);

  AgentConfig config_;
  AgentLimits limits_;
  Autopilot autopilot_;
  std::optional<ProposalRecord> proposal_;
  std::uint32_t active_source_id_ = 0;            // 0: from the configuration
  std::optional<CandidateDesign> active_design_;  // of the approved proposal in force
  std::uint32_t next_proposal_id_ = 1;
  std::uint32_t identifying_ = 0;  // experiment sent to the worker, 0 if none
  std::uint32_t interim_ = 0;      // running experiment with an interim job out, 0 if none
  bool initial_gains_published_ = false;
  std::optional<ValidationStep> validating_;    // the step being measured
  std::optional<ValidationRecord> validation_;  // running, or the last one
  std::uint32_t next_validation_id_ = 1;
  CompassSample last_compass_;    // of the step in progress
  double settled_since_s_ = 0.0;  // holding within the validation's limits
  // The approval waiting for its save: the command to answer, the gains to switch to.
  struct PendingApproval {
    CommandRequest command;
    StoredGains stored;
    double link_s = 0.0;     // when it was admitted
    CandidateDesign design;  // with its predictions
    bool revert = false;     // a REVERT: the gains come from the store's answer
  };
  std::optional<PendingApproval> pending_approval_;

  CommandGate gate_;
  double link_s_ = 0.0;  // of the step in progress
  double start_link_s_ = -1.0;
  bool link_lost_ = false;
  std::string last_propeller_error_;
  std::string actuator_fault_;                  // of the step in progress
  std::optional<double> speed_mps_;             // of the step in progress
  std::optional<double> experiment_speed_mps_;  // at the start of the running experiment
  void watch_actuator(const StepInput& in, StepOutput& out);
  void watch_speed(StepOutput& out);
};

}  // namespace helmtune::agent
