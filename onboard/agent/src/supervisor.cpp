#include "helmtune/agent/supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "helmtune/angles.hpp"

namespace helmtune::agent {
namespace {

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
    case ProposalState::kPending: return "pending";
    case ProposalState::kApproved: return "approved";
    case ProposalState::kRejected: return "rejected";
  }
  return "?";
}

Supervisor::Supervisor(const AgentConfig& config, const std::optional<StoredGains>& restored)
    : config_(config), autopilot_(with_restored(config.autopilot, restored)) {
  if (restored) {
    active_source_id_ = restored->proposal_id;
    next_proposal_id_ = restored->proposal_id + 1;
  }
}

double Supervisor::since_ground_contact_s(double link_s) const {
  return last_contact_s_ < 0.0 ? std::numeric_limits<double>::infinity()
                               : link_s - last_contact_s_;
}

void Supervisor::ground_contact(double link_s) {
  last_contact_s_ = std::max(last_contact_s_, link_s);
}

CommandReply Supervisor::handle(const CommandRequest& c, double link_s) {
  ground_contact(link_s);
  const std::string reason = execute(c);
  return reply_to(c, reason.empty() ? CommandResult::kAccepted : CommandResult::kRejected, reason);
}

std::string Supervisor::execute(const CommandRequest& c) {
  switch (c.kind) {
    case CommandKind::kSetHeading:
      if (!(std::isfinite(c.heading_rad) && c.heading_rad >= 0.0 && c.heading_rad < 2 * kPi)) {
        return "value out of range: heading must be in [0, 360) deg, got " + deg(c.heading_rad);
      }
      return autopilot_.set_heading(c.heading_rad);
    case CommandKind::kStartExperiment: {
      ExperimentParams p = config_.autopilot.experiment;
      auto pick = [](double v, double& into, const char* name) -> std::string {
        if (!std::isfinite(v) || v < 0.0) {
          std::ostringstream s;
          s << "value out of range: " << name << " must be > 0 (0 = configured default), got "
            << v;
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
      if (c.half_periods_required > 0) {
        if (c.half_periods_required > 50) {
          return "value out of range: half_periods_required must be in [2, 50], got " +
                 std::to_string(c.half_periods_required);
        }
        p.monitor.required = static_cast<int>(c.half_periods_required);
      }
      return autopilot_.start_experiment(p);
    }
    case CommandKind::kAbort:
      return autopilot_.abort_experiment("operator command from " + c.sender);
    case CommandKind::kApprove:
      return approve(c);
    case CommandKind::kReject:
      return reject(c);
    case CommandKind::kSetEstimator:
      return autopilot_.set_estimator(c.estimator);
    case CommandKind::kManualRudder:
      return autopilot_.set_manual(c.rudder_rad);
    case CommandKind::kIdle:
      return autopilot_.set_idle();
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

std::string Supervisor::approve(const CommandRequest& c) {
  if (std::string err = check_proposal_id(c.proposal_id); !err.empty()) return err;
  const Proposal& p = proposal_->proposal;
  const YawModel model = p.identified.model();
  if (std::string err = autopilot_.apply_gains(p.gains, model); !err.empty()) return err;
  proposal_->state = ProposalState::kApproved;
  active_source_id_ = proposal_->proposal_id;
  StoredGains stored;
  stored.gains = p.gains;
  stored.model = model;
  stored.proposal_id = proposal_->proposal_id;
  stored.experiment_id = p.experiment_id;
  stored.approved_by = c.sender;
  to_persist_ = stored;
  proposal_changed_ = true;
  active_changed_ = true;
  return {};
}

std::string Supervisor::reject(const CommandRequest& c) {
  if (std::string err = check_proposal_id(c.proposal_id); !err.empty()) return err;
  proposal_->state = ProposalState::kRejected;
  proposal_changed_ = true;
  return {};
}

void Supervisor::adopt_new_proposal() {
  std::optional<Proposal> p = autopilot_.take_proposal();
  if (!p) return;
  proposal_ = ProposalRecord{next_proposal_id_++, ProposalState::kPending, *p};
  proposal_changed_ = true;
}

double Supervisor::step(double now_s, const CompassSample& compass, double link_s) {
  const double rudder = autopilot_.step(now_s, compass);
  adopt_new_proposal();
  if (autopilot_.mode() == Mode::kSelfOscillation &&
      since_ground_contact_s(link_s) > config_.safety.ground_link_timeout_s) {
    std::ostringstream why;
    why << "no ground station heard for " << config_.safety.ground_link_timeout_s << " s";
    autopilot_.abort_experiment(why.str());
  }
  return rudder;
}

bool Supervisor::take_proposal_changed() { return std::exchange(proposal_changed_, false); }
bool Supervisor::take_active_gains_changed() { return std::exchange(active_changed_, false); }
std::optional<StoredGains> Supervisor::take_gains_to_persist() {
  return std::exchange(to_persist_, std::nullopt);
}

}  // namespace helmtune::agent
