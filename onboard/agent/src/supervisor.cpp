#include "helmtune/agent/supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "helmtune/angles.hpp"
#include "helmtune/text.hpp"

namespace helmtune::agent {
namespace {

CommandGateConfig gate_config(const AgentConfig& c) {
  CommandGateConfig g;
  g.max_age_s = c.safety.command_max_age_s;
  return g;
}

AutopilotConfig with_restored(AutopilotConfig a, const std::optional<StoredGains>& restored) {
  if (restored) {
    a.initial_gains = restored->gains;
    a.prior_model = restored->model;
  }
  return a;
}

std::string deg(double rad) {
  std::ostringstream s;
  s.precision(4);
  s << rad_to_deg(rad) << " deg";
  return s.str();
}

}  // namespace

const char* to_string(ProposalState state) {
  switch (state) {
    case ProposalState::kPending:
      return "pending";
    case ProposalState::kApproving:
      return "being approved";
    case ProposalState::kApproved:
      return "approved";
    case ProposalState::kRejected:
      return "rejected";
    case ProposalState::kSuperseded:
      return "superseded";
  }
  return "?";
}

const char* to_string(ValidationState state) {
  switch (state) {
    case ValidationState::kRunning:
      return "running";
    case ValidationState::kInside:
      return "inside the band";
    case ValidationState::kOutside:
      return "outside the band";
    case ValidationState::kAborted:
      return "aborted";
    case ValidationState::kUnmeasured:
      return "not measured";
  }
  return "?";
}

Supervisor::Supervisor(const AgentConfig& config, const std::optional<StoredGains>& restored)
    : config_(config),
      limits_(agent_limits(config)),
      autopilot_(with_restored(config.autopilot, restored)),
      gate_(gate_config(config)) {
  if (restored) {
    active_source_id_ = restored->proposal_id;
    next_proposal_id_ = restored->proposal_id + 1;
  }
}

double Supervisor::since_ground_contact_s(double link_s) const {
  return gate_.since_contact_s(link_s);
}

// Through the gate (exactly once per sender session and command id, age limit), then
// executed. nullopt: no reply now (a repeat of a command still in progress, or an approval
// that waits for its save).
std::optional<CommandReply> Supervisor::handle(const CommandRequest& c, double link_s,
                                               StepOutput& out) {
  const CommandGate::Gate g = gate_.admit(c, link_s);
  switch (g.admission) {
    case CommandGate::Admission::kInProgress:
      return std::nullopt;
    case CommandGate::Admission::kRepeat:
      return g.reply;
    case CommandGate::Admission::kExpired:
    case CommandGate::Admission::kConflict:
      event(out, AutopilotEvent::Severity::kWarning, "command",
            std::string(to_string(c.kind)) + " from " + c.sender + " " + to_string(g.reply.result) +
                ": " + g.reply.reason);
      return g.reply;
    case CommandGate::Admission::kExecute:
      break;
  }
  const std::string reason = execute(c, out);
  // An approval or revert that started its write is answered when the write completes.
  if (reason.empty() && (c.kind == CommandKind::kApprove || c.kind == CommandKind::kRevert)) {
    return std::nullopt;
  }
  CommandReply reply =
      reply_to(c, reason.empty() ? CommandResult::kAccepted : CommandResult::kRejected, reason);
  if (reason.empty() && c.kind == CommandKind::kChooseModel) {
    reply.reason = "new proposal " + std::to_string(proposal_->proposal_id) + " from the " +
                   to_string(proposal_->method) + " model";
  }
  gate_.complete(c, reply, link_s);
  return reply;
}

std::string Supervisor::execute(const CommandRequest& c, StepOutput& out) {
  const bool steers = c.kind == CommandKind::kSetHeading ||
                      c.kind == CommandKind::kStartExperiment ||
                      c.kind == CommandKind::kManualRudder || c.kind == CommandKind::kValidateStep;
  if (steers && !actuator_fault_.empty()) return "the rudder cannot steer: " + actuator_fault_;
  switch (c.kind) {
    case CommandKind::kSetHeading:
      if (!(std::isfinite(c.heading_rad) && c.heading_rad >= 0.0 && c.heading_rad < 2 * kPi)) {
        return "value out of range: heading must be in [0, 360) deg, got " + deg(c.heading_rad);
      }
      return autopilot_.set_heading(c.heading_rad);
    case CommandKind::kStartExperiment: {
      if (pending_approval_) return "approved gains are being saved; start the experiment after";
      if (identifying_ != 0) {
        return "experiment " + std::to_string(identifying_) +
               " is being identified; start the next one after its proposal";
      }
      ExperimentParams p = config_.autopilot.experiment;
      auto pick = [](double v, double& into, const char* name) -> std::string {
        if (!std::isfinite(v) || v < 0.0) {
          std::ostringstream s;
          s << "value out of range: " << name << " must be > 0 (0 = configured default), got " << v;
          return s.str();
        }
        if (v > 0.0) into = v;
        return {};
      };
      for (const std::string& err :
           {pick(c.relay_rudder_rad, p.relay_rudder_rad, "relay_rudder_rad"),
            pick(c.hysteresis_rad, p.hysteresis_rad, "hysteresis_rad"),
            pick(c.spread_threshold, p.monitor.max_relative_spread, "spread_threshold"),
            pick(c.time_limit_s, p.monitor.time_limit_s, "time_limit_s"),
            pick(c.safety_band_rad, p.monitor.safety_band_rad, "safety_band_rad")}) {
        if (!err.empty()) return err;
      }
      if (std::string err = check_time_limit(limits_, c.time_limit_s); !err.empty()) return err;
      if (std::string err = check_half_periods(limits_, c.half_periods_required); !err.empty()) {
        return err;
      }
      if (c.half_periods_required > 0) {
        p.monitor.required = static_cast<int>(c.half_periods_required);
      }
      const double band = config_.vehicle.speed_band_mps;
      if (band > 0.0 && !speed_mps_) {
        return "no fresh GPS speed over ground: vehicle.speed_band_mps needs one to run an "
               "experiment";
      }
      std::string started = autopilot_.start_experiment(p);
      if (started.empty()) experiment_speed_mps_ = speed_mps_;
      return started;
    }
    case CommandKind::kAbort:
      return abort(c, out);
    case CommandKind::kApprove:
      return approve(c, out);
    case CommandKind::kReject:
      return reject(c, out);
    case CommandKind::kSetEstimator:
      return set_estimator(c.estimator);
    case CommandKind::kManualRudder:
      return autopilot_.set_manual(c.rudder_rad);
    case CommandKind::kIdle:
      return autopilot_.set_idle();
    case CommandKind::kChooseModel:
      return choose_model(c, out);
    case CommandKind::kRevert:
      return revert(c, out);
    case CommandKind::kValidateStep:
      return start_validation(c, out);
  }
  return "unknown command kind";
}

std::string Supervisor::check_proposal_id(std::uint32_t id) const {
  if (!proposal_) return "unknown proposal " + std::to_string(id) + ": no proposal has been made";
  const std::uint32_t current = proposal_->proposal_id;
  if (id < current) {
    return "stale proposal " + std::to_string(id) + ": the latest proposal is " +
           std::to_string(current) + " (" + to_string(proposal_->state) + ")";
  }
  if (id > current) return "unknown proposal " + std::to_string(id);
  if (proposal_->state != ProposalState::kPending) {
    return "proposal " + std::to_string(id) + " is already " + to_string(proposal_->state);
  }
  return {};
}

// The approval is answered once the gains are on disk (finish_approval); until then the
// proposal is APPROVING and the old gains stay in force.
std::string Supervisor::approve(const CommandRequest& c, StepOutput& out) {
  if (std::string err = check_proposal_id(c.proposal_id); !err.empty()) return err;
  if (autopilot_.mode() == Mode::kSelfOscillation) {
    return "an experiment is running; gains not changed";
  }
  if (identifying_ != 0) {
    return "experiment " + std::to_string(identifying_) +
           " is being identified; its proposal will supersede this one";
  }
  if (pending_approval_) return "gains are being written; approve after";
  StoredGains stored;
  stored.gains = proposal_->design().gains;
  stored.model = proposal_->model().model();
  stored.proposal_id = proposal_->proposal_id;
  stored.experiment_id = proposal_->tuning.experiment_id;
  stored.approved_by = c.sender;
  try {
    stored.gains.validate();
    stored.model.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  proposal_->state = ProposalState::kApproving;
  pending_approval_ = PendingApproval{c, stored, link_s_, proposal_->design()};
  out.gains_to_save = stored;
  out.proposal_changed = true;
  return {};
}

// REVERT: the store walks back (to the configured gains after the first approval); the
// switch and the ack follow its answer, like an approval's.
std::string Supervisor::revert(const CommandRequest& c, StepOutput& out) {
  if (pending_approval_) return "gains are being saved; revert after";
  if (autopilot_.mode() == Mode::kSelfOscillation) {
    return "an experiment is running; gains not changed";
  }
  if (active_source_id_ == 0) return "the configured gains are in force: nothing to revert";
  StoredGains configured;
  configured.gains = config_.autopilot.initial_gains;
  configured.model = config_.autopilot.prior_model;
  configured.proposal_id = 0;
  configured.approved_by = c.sender;
  pending_approval_ = PendingApproval{c, configured, link_s_, {}, true};
  out.gains_to_revert = configured;
  return {};
}

void Supervisor::finish_approval(const SaveOutcome& save, StepOutput& out) {
  if (!pending_approval_) return;
  PendingApproval done = std::move(*pending_approval_);
  pending_approval_.reset();
  if (done.revert) {
    if (save.ok && save.current) done.stored = *save.current;
  }
  std::string reason;
  if (!save.ok) {
    reason = done.revert ? "gains not reverted, current gains kept: " + save.error
                         : "approved gains not saved, old gains kept: " + save.error;
  } else if (done.revert && !save.current) {
    reason = "gains not reverted: the store gave no gains back";
  } else {
    reason = autopilot_.apply_gains(done.stored.gains, done.stored.model);
  }
  if (done.revert) {
    const std::uint32_t back = done.stored.proposal_id;
    if (reason.empty()) {
      const std::uint32_t from = active_source_id_;
      active_source_id_ = back;
      active_design_.reset();  // no prediction is kept for earlier gains
      forget_validation();
      out.active_gains_changed = true;
      event(out, AutopilotEvent::Severity::kWarning, "gains",
            "gains of proposal " + std::to_string(from) + " reverted by " + done.command.sender +
                ": " + (back == 0 ? "the configured gains" : "proposal " + std::to_string(back)) +
                " in force");
    } else {
      event(out, AutopilotEvent::Severity::kError, "store", reason);
    }
    CommandReply reply = reply_to(
        done.command, reason.empty() ? CommandResult::kAccepted : CommandResult::kRejected,
        reason.empty() ? (back == 0 ? "configured gains in force"
                                    : "gains of proposal " + std::to_string(back) + " in force")
                       : reason);
    gate_.complete(done.command, reply, done.link_s);
    out.replies.push_back(std::move(reply));
    return;
  }
  const std::uint32_t id = done.stored.proposal_id;
  if (proposal_ && proposal_->proposal_id == id) {
    proposal_->state = reason.empty() ? ProposalState::kApproved : ProposalState::kPending;
    out.proposal_changed = true;
  }
  if (reason.empty()) {
    active_source_id_ = id;
    active_design_ = done.design;
    forget_validation();
    out.active_gains_changed = true;
  } else {
    event(out, AutopilotEvent::Severity::kError, "store", reason);
  }
  CommandReply reply = reply_to(
      done.command, reason.empty() ? CommandResult::kAccepted : CommandResult::kRejected, reason);
  gate_.complete(done.command, reply, done.link_s);
  out.replies.push_back(std::move(reply));
}

std::string Supervisor::reject(const CommandRequest& c, StepOutput& out) {
  if (std::string err = check_proposal_id(c.proposal_id); !err.empty()) return err;
  proposal_->state = ProposalState::kRejected;
  out.proposal_changed = true;
  return {};
}

// A new proposal replaces the current one; an undecided one is published as superseded.
void Supervisor::propose(ProposalRecord record, StepOutput& out) {
  if (proposal_ && proposal_->state == ProposalState::kPending) {
    proposal_->state = ProposalState::kSuperseded;
    out.superseded = std::move(*proposal_);
  }
  record.proposal_id = next_proposal_id_++;
  record.state = ProposalState::kPending;
  proposal_ = std::move(record);
  out.proposal_changed = true;
}

// A converged experiment goes to the worker for its refined identification.
void Supervisor::adopt_new_proposal(StepOutput& out) {
  std::optional<Proposal> p = autopilot_.take_proposal();
  if (!p) return;
  TuningJob job;
  job.experiment_id = p->experiment_id;
  job.measurement = p->measurement;
  job.record = autopilot_.experiment_record();
  job.setup.design = config_.autopilot.design;
  job.setup.loop = loop_setup(config_.autopilot, config_.autopilot.compass_rate_hz,
                              1.0 / config_.control_rate_hz);
  job.setup.loop->step_rad = config_.validation.step_rad;  // the step a validation makes
  job.setup.estimator = autopilot_.telemetry().estimator;
  identifying_ = p->experiment_id;
  out.tuning_to_run = std::move(job);
}

void Supervisor::adopt_tuning(ExperimentTuning tuning, StepOutput& out) {
  if (tuning.experiment_id != identifying_) return;  // not asked for (a late answer)
  identifying_ = 0;
  ProposalRecord r;
  r.method = tuning.default_method();
  r.tuning = std::move(tuning);
  if (const std::string why = r.tuning.unusable(r.method); !why.empty()) {
    event(out, AutopilotEvent::Severity::kWarning, "identification",
          "experiment " + std::to_string(r.tuning.experiment_id) + ": no gains proposed: " + why);
    return;
  }
  const ModelCandidate& m = r.model();
  std::ostringstream text;
  text.precision(4);
  text << "experiment " << r.tuning.experiment_id << " identified (" << to_string(r.method)
       << "): I_r=" << m.inertia.value << " k_rr=" << m.quadratic_drag.value
       << " tau*=" << m.bias_torque.value;
  const bool poor = r.tuning.fit_poor;
  if (poor) text << "; refined fit poor: " << r.tuning.fit_warning;
  propose(std::move(r), out);
  text << "; proposal " << proposal_->proposal_id << " waits for approval";
  event(out, poor ? AutopilotEvent::Severity::kWarning : AutopilotEvent::Severity::kInfo,
        "identification", text.str());
}

// The interval end rule: at each half-period of a running experiment, once it has two
// periods after the discarded first half-period, the record so far is fitted on the worker (one
// look at a time, k_r not tried).
void Supervisor::ask_interim(StepOutput& out) {
  if (config_.identification.end_rule != EndRule::kIntervals || interim_ != 0 ||
      out.tuning_to_run || autopilot_.mode() != Mode::kSelfOscillation ||
      autopilot_.experiment_progress().half_periods < 3) {
    return;
  }
  TuningJob job;
  job.experiment_id = autopilot_.experiment_id();
  job.measurement = autopilot_.experiment_measurement();
  job.record = autopilot_.experiment_record();
  job.setup.fit.try_linear_drag = false;
  job.setup.designs = false;
  job.interim = true;
  interim_ = job.experiment_id;
  out.tuning_to_run = std::move(job);
}

// Ends the experiment when the 95 % intervals of I_r and k_rr are within the target.
void Supervisor::judge_interim(const ExperimentTuning& t, StepOutput& out) {
  interim_ = 0;
  if (autopilot_.mode() != Mode::kSelfOscillation ||
      t.experiment_id != autopilot_.experiment_id()) {
    return;  // the experiment ended meanwhile
  }
  const ModelCandidate& r = t.candidate(ModelMethod::kRefined);
  if (!r.available || t.fit_poor) return;
  auto half = [](const Estimate& e) {
    return e.value > 0.0 ? 0.5 * (e.upper95 - e.lower95) / e.value : 1e300;
  };
  const double hi = half(r.inertia), hk = half(r.quadratic_drag);
  const double target = config_.identification.interval_target;
  if (hi > target || hk > target) return;
  std::ostringstream why;
  why.precision(2);
  why << std::fixed << "95 % intervals of I_r +-" << 100.0 * hi << " % and k_rr +-" << 100.0 * hk
      << " % are within +-" << 100.0 * target << " % after "
      << autopilot_.experiment_progress().half_periods << " half-periods";
  if (autopilot_.conclude_experiment(why.str()).empty()) out.identification_progressed = true;
}

// A switch to an estimator with which the active gains' predicted loop is unstable is
// refused; one that is only far off G_m is allowed (the ground station asks first).
std::string Supervisor::set_estimator(EstimatorKind kind) {
  if (active_design_) {
    const PredictedStep& p = active_design_->predicted(kind);
    if (!p.nominal && !p.stable) {
      return std::string("the predicted loop with ") + to_string(kind) +
             " and the active gains is unstable" + (p.warning.empty() ? "" : ": " + p.warning) +
             "; estimator not changed";
    }
  }
  return autopilot_.set_estimator(kind);
}

// The same experiment designed from another estimate: a new proposal id, so an approval
// applies exactly what was shown.
std::string Supervisor::choose_model(const CommandRequest& c, StepOutput& out) {
  if (std::string err = check_proposal_id(c.proposal_id); !err.empty()) return err;
  if (c.model_method == proposal_->method) {
    return "proposal " + std::to_string(c.proposal_id) + " is already designed from the " +
           to_string(c.model_method) + " model";
  }
  if (std::string why = proposal_->tuning.unusable(c.model_method); !why.empty()) return why;
  ProposalRecord r = *proposal_;
  r.method = c.model_method;
  propose(std::move(r), out);
  return {};
}

// ABORT ends whatever manoeuvre runs: an experiment (to heading hold, as the autopilot does),
// manual rudder or a validation step (both to holding the heading the boat has now; manual
// with no fresh heading: IDLE, rudder centred).
std::string Supervisor::abort(const CommandRequest& c, StepOutput& out) {
  const std::string why = "operator command from " + c.sender;
  switch (autopilot_.mode()) {
    case Mode::kSelfOscillation:
      return autopilot_.abort_experiment(why);
    case Mode::kManual: {
      const double heading = autopilot_.telemetry().heading_rad;
      if (autopilot_.set_heading(heading).empty()) {
        event(out, AutopilotEvent::Severity::kWarning, "command",
              "manual rudder aborted by " + c.sender + ": holding " + deg(heading));
      } else {
        autopilot_.set_idle();
        event(out, AutopilotEvent::Severity::kWarning, "command",
              "manual rudder aborted by " + c.sender + ": no fresh heading to hold, IDLE");
      }
      return {};
    }
    case Mode::kHeadingHold:
      if (validating_) {
        const double heading = autopilot_.telemetry().heading_rad;
        end_validation(ValidationState::kAborted, why, out);
        return autopilot_.set_heading(heading);
      }
      break;
    case Mode::kIdle:
    case Mode::kFailsafe:
      break;
  }
  return std::string(
             "nothing to abort: no experiment, manual rudder or validation step is "
             "running (mode ") +
         to_string(autopilot_.mode()) + ")";
}

// The step is the configured one, to either side: the proposal predicted that size.
std::string Supervisor::start_validation(const CommandRequest& c, StepOutput& out) {
  if (validating_) {
    return "validation " + std::to_string(validation_->validation_id) + " is running";
  }
  if (autopilot_.mode() != Mode::kHeadingHold) {
    return std::string("a validation step starts from heading hold; the mode is ") +
           to_string(autopilot_.mode());
  }
  if (pending_approval_) return "gains are being saved; validate after";
  if (!active_design_ || active_source_id_ == 0) {
    return std::string("no prediction for the gains in force (") +
           (active_source_id_ == 0 ? "the configured gains" : "restored or reverted gains") +
           "): validate after approving a proposal";
  }
  const double size = config_.validation.step_rad;
  const double settled_s = autopilot_.telemetry().time_s - settled_since_s_;
  if (settled_s < config_.validation.settle_s) {
    const AutopilotTelemetry& t = autopilot_.telemetry();
    return "the boat is not settled on its heading (error " + deg(t.heading_error_rad) +
           ", within +-" + deg(0.1 * config_.validation.step_rad) + " for " + fixed(settled_s, 1) +
           " of " + fixed(config_.validation.settle_s, 0) + " s): validate once it holds";
  }
  double step = size;
  if (!std::isfinite(c.heading_rad)) return "value out of range: the step is not a number";
  if (c.heading_rad != 0.0) {
    if (std::abs(std::abs(c.heading_rad) - size) > deg_to_rad(0.1)) {
      return "value out of range: the step must be +-" + deg(size) +
             " (validation.step_deg, the step the proposal predicted), got " + deg(c.heading_rad);
    }
    step = std::copysign(size, c.heading_rad);
  }
  const EstimatorKind estimator = autopilot_.telemetry().estimator;
  const PredictedStep& predicted = active_design_->predicted(estimator);
  if (predicted.nominal || !predicted.stable || !predicted.band.available) {
    return std::string("no band to judge against with ") + to_string(estimator) + ": " +
           (predicted.nominal   ? "the prediction is G_m's, not the loop's"
            : !predicted.stable ? predicted.warning
                                : predicted.band.warning);
  }
  ValidationRecord r;
  r.validation_id = next_validation_id_;
  r.proposal_id = active_source_id_;
  r.estimator = estimator;
  ValidationSetup& s = r.setup;
  s.start_s = autopilot_.telemetry().time_s;
  s.from_rad = autopilot_.reference_rad();
  s.step_rad = step;
  s.duration_s = config_.validation.duration_s;
  s.compass_delay_s = config_.autopilot.compass_delay_s;
  s.compass_rate_hz = config_.autopilot.compass_rate_hz;
  const StepMetrics gm =
      model_step_response(DesiredModel::bessel3(config_.autopilot.design.omega_rps)).metrics;
  s.gm_first_maximum_s = gm.first_maximum_s;
  s.gm_rise_time_s = gm.rise_time_s;
  s.predicted = predicted;
  s.tolerance = config_.validation.tolerance;
  try {
    ValidationStep v(s);
    if (std::string err = autopilot_.set_heading(wrap_2pi(s.from_rad + step)); !err.empty()) {
      return err;
    }
    v.add(last_compass_);
    validating_.emplace(std::move(v));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ++next_validation_id_;
  validation_ = std::move(r);
  out.validation_changed = true;
  event(out, AutopilotEvent::Severity::kInfo, "validation",
        "validation " + std::to_string(validation_->validation_id) + " of proposal " +
            std::to_string(validation_->proposal_id) + "'s gains: " + deg(step) + " step with " +
            to_string(estimator) + ", " + fixed(s.duration_s, 0) + " s, started by " + c.sender);
  return {};
}

void Supervisor::end_validation(ValidationState state, std::string reason, StepOutput& out) {
  ValidationRecord& r = *validation_;
  r.state = state;
  r.reason = std::move(reason);
  validating_.reset();
  out.validation_changed = true;
  const std::string head = "validation " + std::to_string(r.validation_id) + " of proposal " +
                           std::to_string(r.proposal_id) + "'s gains ";
  if (state == ValidationState::kInside || state == ValidationState::kOutside) {
    event(out,
          state == ValidationState::kInside ? AutopilotEvent::Severity::kInfo
                                            : AutopilotEvent::Severity::kWarning,
          "validation",
          head + r.result.summary +
              (state == ValidationState::kOutside ? "; REVERT returns to the gains before" : ""));
  } else {
    event(out, AutopilotEvent::Severity::kWarning, "validation",
          head + to_string(state) + ": " + r.reason);
  }
}

// Since when the hold has kept within 10 % of the validation step.
void Supervisor::watch_settling() {
  const AutopilotTelemetry& t = autopilot_.telemetry();
  const bool settled = autopilot_.mode() == Mode::kHeadingHold &&
                       std::abs(t.heading_error_rad) <= 0.1 * config_.validation.step_rad;
  if (!settled) settled_since_s_ = t.time_s;
}

// Each step: the compass sample in; aborted when something else takes over, judged when due.
void Supervisor::watch_validation(const StepInput& in, StepOutput& out) {
  if (!validating_) return;
  const ValidationRecord& r = *validation_;
  const double target = wrap_2pi(r.setup.from_rad + r.setup.step_rad);
  std::string why;
  if (autopilot_.mode() != Mode::kHeadingHold) {
    why = std::string("the mode changed to ") + to_string(autopilot_.mode());
  } else if (std::abs(heading_error(autopilot_.reference_rad(), target)) > 1e-9) {
    why = "the heading reference was changed to " + deg(autopilot_.reference_rad());
  } else if (autopilot_.telemetry().estimator != r.estimator) {
    why = "the estimator was changed";
  } else if (active_source_id_ != r.proposal_id || pending_approval_) {
    why = "the gains were changed";
  }
  if (!why.empty()) {
    end_validation(ValidationState::kAborted, why, out);
    return;
  }
  validating_->add(in.compass);
  if (!validating_->due(in.now_s)) return;
  validation_->result = validating_->judge();
  const StepValidationResult& res = validation_->result;
  if (!res.measured) {
    end_validation(ValidationState::kUnmeasured, res.error, out);
  } else {
    end_validation(res.inside ? ValidationState::kInside : ValidationState::kOutside, {}, out);
  }
}

// A rudder that cannot steer: every steering mode ends (the boat drifts with its rudder where
// the servo left it; the operator is told), and steering commands are refused meanwhile.
void Supervisor::watch_actuator(const StepInput& in, StepOutput& out) {
  const bool was = !actuator_fault_.empty();
  actuator_fault_ = in.actuator_fault;
  if (actuator_fault_.empty()) {
    if (was) event(out, AutopilotEvent::Severity::kInfo, "vehicle", "rudder available again");
    return;
  }
  if (!was) {
    event(out, AutopilotEvent::Severity::kError, "vehicle",
          "rudder cannot steer: " + actuator_fault_);
  }
  const Mode mode = autopilot_.mode();
  if (mode == Mode::kSelfOscillation) autopilot_.abort_experiment("the rudder cannot steer");
  if (autopilot_.mode() != Mode::kIdle) autopilot_.set_idle();
}

// The experiment's speed over ground must stay within the band of its start (the model and
// the describing function hold for one speed).
void Supervisor::watch_speed(StepOutput& out) {
  const double band = config_.vehicle.speed_band_mps;
  if (band <= 0.0 || autopilot_.mode() != Mode::kSelfOscillation || !experiment_speed_mps_) return;
  std::string why;
  if (!speed_mps_) {
    why = "the GPS speed over ground was lost";
  } else if (std::abs(*speed_mps_ - *experiment_speed_mps_) > band) {
    why = "speed over ground " + fixed(*speed_mps_, 2) + " m/s left the band " +
          fixed(*experiment_speed_mps_, 2) + " +- " + fixed(band, 2) +
          " m/s of the start (vehicle.speed_band_mps)";
  }
  if (why.empty()) return;
  autopilot_.abort_experiment(why);
  out.identification_progressed = true;
}

void Supervisor::event(StepOutput& out, AutopilotEvent::Severity severity, const char* source,
                       std::string text) {
  out.events.push_back({severity, autopilot_.telemetry().time_s, source, std::move(text)});
}

void Supervisor::collect_events(StepOutput& out) {
  for (AutopilotEvent& e : autopilot_.take_events()) {
    out.events.push_back({e.severity, e.time_s, "autopilot", std::move(e.text)});
  }
}

// The ground-link failsafe, once per loss (ArduPilot's GCS failsafe, per mode): an
// experiment is aborted to heading hold; MANUAL and HEADING_HOLD do what the config says.
void Supervisor::watch_ground_link(double link_s, StepOutput& out) {
  if (start_link_s_ < 0.0) start_link_s_ = link_s;
  const double contact = gate_.since_contact_s(link_s);
  const double since = std::isfinite(contact) ? contact : link_s - start_link_s_;
  const double timeout = config_.safety.ground_link_timeout_s;
  if (since <= timeout) {
    if (link_lost_) {
      link_lost_ = false;
      event(out, AutopilotEvent::Severity::kInfo, "link", "ground link restored");
    }
    return;
  }
  if (link_lost_) return;
  link_lost_ = true;
  std::ostringstream why;
  why << "no ground station heard for " << timeout << " s";
  const Mode mode = autopilot_.mode();
  std::string action = "no action in " + std::string(to_string(mode));
  auto go_idle = [&] {
    autopilot_.set_idle();
    action = std::string(to_string(mode)) + " -> IDLE";
  };
  switch (mode) {
    case Mode::kSelfOscillation:
      autopilot_.abort_experiment(why.str());
      action = "experiment aborted, holding the heading";
      break;
    case Mode::kManual:
      if (config_.safety.manual_link_loss == LinkLossAction::kIdle) {
        go_idle();
      } else {
        const double heading = autopilot_.telemetry().heading_rad;
        if (autopilot_.set_heading(heading).empty()) {
          action = "MANUAL -> HEADING_HOLD on " + deg(heading);
        } else {
          go_idle();  // no fresh heading to hold
        }
      }
      break;
    case Mode::kHeadingHold:
      if (config_.safety.heading_hold_link_loss == LinkLossAction::kIdle) {
        go_idle();
      } else {
        action = "HEADING_HOLD continues";
      }
      break;
    case Mode::kIdle:
    case Mode::kFailsafe:
      break;
  }
  event(out, AutopilotEvent::Severity::kWarning, "link",
        "ground link lost (" + why.str() + "): " + action);
}

StepOutput Supervisor::step(const StepInput& in) {
  StepOutput out;
  if (!initial_gains_published_) {
    initial_gains_published_ = true;
    out.active_gains_changed = true;
  }
  if (in.save) finish_approval(*in.save, out);
  if (in.tuning) {
    if (in.tuning_interim) {
      judge_interim(*in.tuning, out);
    } else {
      adopt_tuning(*in.tuning, out);
    }
  }
  // A bad propeller reading keeps the last good n^2.
  if (std::string err = autopilot_.set_propeller_n2(in.propeller_n2); !err.empty()) {
    if (err != last_propeller_error_)
      event(out, AutopilotEvent::Severity::kWarning, "vehicle", err);
    last_propeller_error_ = err;
  } else {
    last_propeller_error_.clear();
  }
  speed_mps_ = in.speed_mps;
  watch_actuator(in, out);
  watch_speed(out);
  if (in.rudder_measured_rad) autopilot_.report_rudder(*in.rudder_measured_rad);
  out.rudder_rad = autopilot_.step(in.now_s, in.compass);
  last_compass_ = in.compass;
  watch_settling();
  // (An experiment concluded by an interim look above has progressed too.)
  out.identification_progressed =
      out.identification_progressed || autopilot_.experiment_progressed();
  adopt_new_proposal(out);
  if (out.identification_progressed) ask_interim(out);
  link_s_ = in.link_s;
  for (const Heartbeat& h : in.heartbeats)
    gate_.heartbeat(h.sender, h.session, h.stamp_ns, in.link_s);
  if (in.commands_dropped > 0) gate_.count_dropped(in.commands_dropped);
  for (std::uint64_t i = 0; i < in.commands_malformed; ++i) gate_.count_malformed();
  for (const CommandRequest& c : in.commands) {
    if (std::optional<CommandReply> reply = handle(c, in.link_s, out)) {
      out.replies.push_back(std::move(*reply));
    }
  }
  watch_ground_link(in.link_s, out);
  watch_validation(in, out);
  out.identification_progressed =
      out.identification_progressed || autopilot_.experiment_progressed();
  collect_events(out);
  return out;
}

StepOutput Supervisor::stop(const std::string& why, const std::optional<SaveOutcome>& save) {
  StepOutput out;
  if (pending_approval_) {
    finish_approval(
        save.value_or(SaveOutcome{false, "the agent stopped before the save completed", {}}), out);
  }
  out.rudder_rad = autopilot_.safe_stop(why);
  if (validating_) end_validation(ValidationState::kAborted, "the agent stopped: " + why, out);
  out.identification_progressed = autopilot_.experiment_progressed();
  collect_events(out);
  return out;
}

}  // namespace helmtune::agent
