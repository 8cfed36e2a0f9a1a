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

#include "helmtune/agent/command.hpp"
#include "helmtune/agent/config.hpp"
#include "helmtune/agent/gains_store.hpp"
#include "helmtune/autopilot.hpp"

namespace helmtune::agent {

// A newer experiment replaces an undecided proposal; approving the old id is then refused
// as stale.
enum class ProposalState { kPending, kApproved, kRejected };
const char* to_string(ProposalState state);

struct ProposalRecord {
  std::uint32_t proposal_id = 0;
  ProposalState state = ProposalState::kPending;
  Proposal proposal;
};

struct ActiveGainsRecord {
  HeadingGains gains;
  std::uint32_t source_proposal_id = 0;  // 0: from the configuration
};

class Supervisor {
 public:
  // `restored`: the last approved gains from disk, used instead of the configured ones.
  Supervisor(const AgentConfig& config, const std::optional<StoredGains>& restored);

  // Applies one command completely or not at all; exactly one reply per call (accepted or
  // rejected). A command is ground contact. `link_s` is the wall clock the ground link is
  // judged on (it differs from the loop's time when the simulation runs faster than real
  // time).
  CommandReply handle(const CommandRequest& command, double link_s);
  // A heartbeat (or any other sign of a ground station) at `link_s`.
  void ground_contact(double link_s);

  // One control step; returns the rudder command [rad].
  double step(double now_s, const CompassSample& compass, double link_s);

  // Outputs to publish/persist; each flag is cleared by reading it.
  bool take_proposal_changed();
  bool take_active_gains_changed();
  std::optional<StoredGains> take_gains_to_persist();

  Autopilot& autopilot() { return autopilot_; }
  const Autopilot& autopilot() const { return autopilot_; }
  const std::optional<ProposalRecord>& proposal() const { return proposal_; }
  // The autopilot's gains, with the proposal they came from.
  ActiveGainsRecord active_gains() const {
    return {autopilot_.active_gains(), active_source_id_};
  }
  // Seconds (wall clock) since any ground station was last heard; infinite if never.
  double since_ground_contact_s(double link_s) const;

 private:
  std::string execute(const CommandRequest& c);
  std::string approve(const CommandRequest& c);
  std::string reject(const CommandRequest& c);
  std::string check_proposal_id(std::uint32_t id) const;
  void adopt_new_proposal();

  AgentConfig config_;
  Autopilot autopilot_;
  std::optional<ProposalRecord> proposal_;
  std::uint32_t active_source_id_ = 0;  // 0: from the configuration
  std::uint32_t next_proposal_id_ = 1;
  bool proposal_changed_ = false;
  bool active_changed_ = true;  // publish the initial gains once
  std::optional<StoredGains> to_persist_;

  double last_contact_s_ = -1.0;
};

}  // namespace helmtune::agent
