// Commands as the agent sees them, without DDS: what a sender asks for and the one reply it
// gets. A command is identified by (sender, session, command_id): the sender draws a random
// session when its process starts and numbers its commands 1, 2, 3... within it.
#pragma once

#include <cstdint>
#include <string>

#include "helmtune/autopilot.hpp"
#include "helmtune/tuning.hpp"

namespace helmtune::agent {

enum class CommandKind {
  kSetHeading,
  kStartExperiment,
  kAbort,
  kApprove,
  kReject,
  kSetEstimator,
  kManualRudder,
  kIdle,
  kChooseModel,   // design the proposal again from another model estimate (model_method)
  kRevert,        // back to the gains in force before the last approval (durable, acked after)
  kValidateStep,  // a heading step on the approved gains (heading_rad: signed step, 0 = configured)
};
const char* to_string(CommandKind kind);

struct CommandRequest {
  std::string sender;
  std::uint64_t session = 0;     // nonzero
  std::uint64_t command_id = 0;  // 1, 2, 3... within the session
  std::int64_t stamp_ns = 0;     // the sender's monotonic clock when first sent
  CommandKind kind = CommandKind::kIdle;
  double heading_rad = 0.0;
  double rudder_rad = 0.0;
  std::uint32_t proposal_id = 0;
  EstimatorKind estimator = EstimatorKind::kKalman;
  ModelMethod model_method = ModelMethod::kRefined;
  // Experiment parameters; 0 means the configured default.
  double relay_rudder_rad = 0.0;
  double hysteresis_rad = 0.0;
  std::uint32_t half_periods_required = 0;
  double spread_threshold = 0.0;
  double time_limit_s = 0.0;
  double safety_band_rad = 0.0;
};

// True if a and b ask for the same thing: the kind and every parameter, bit for bit. The
// identity (sender, session, command_id) and the stamp are not compared.
bool same_content(const CommandRequest& a, const CommandRequest& b);
// A 64-bit digest of what same_content compares (FNV-1a over the parameters).
std::uint64_t content_digest(const CommandRequest& c);

enum class CommandResult {
  kAccepted,
  kRejected,  // see reason (also: a command_id reused with different content)
  kExpired,   // older than SafetyConfig::command_max_age_s: not executed
};
const char* to_string(CommandResult result);  // "accepted", "rejected", "expired"

struct CommandReply {
  std::string sender;
  std::uint64_t session = 0;
  std::uint64_t command_id = 0;
  CommandKind kind = CommandKind::kIdle;
  CommandResult result = CommandResult::kRejected;
  std::string reason;  // why rejected or expired; may carry detail when accepted

  bool accepted() const { return result == CommandResult::kAccepted; }
};

// The reply to `c` with `result` and `reason`.
CommandReply reply_to(const CommandRequest& c, CommandResult result, std::string reason = {});

}  // namespace helmtune::agent
