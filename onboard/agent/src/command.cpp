#include "helmtune/agent/command.hpp"

#include <cstring>
#include <utility>

namespace helmtune::agent {
namespace {

// FNV-1a, 64 bit.
class Digest {
 public:
  template <typename T>
  void add(const T& value) {
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    for (const unsigned char b : bytes) {
      hash_ ^= b;
      hash_ *= 0x100000001b3ull;
    }
  }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 0xcbf29ce484222325ull;
};

template <typename T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

}  // namespace

const char* to_string(CommandKind kind) {
  switch (kind) {
    case CommandKind::kSetHeading:
      return "SET_HEADING";
    case CommandKind::kStartExperiment:
      return "START_EXPERIMENT";
    case CommandKind::kAbort:
      return "ABORT";
    case CommandKind::kApprove:
      return "APPROVE_PROPOSAL";
    case CommandKind::kReject:
      return "REJECT_PROPOSAL";
    case CommandKind::kSetEstimator:
      return "SET_ESTIMATOR";
    case CommandKind::kManualRudder:
      return "MANUAL_RUDDER";
    case CommandKind::kIdle:
      return "IDLE";
    case CommandKind::kChooseModel:
      return "CHOOSE_MODEL";
    case CommandKind::kRevert:
      return "REVERT_GAINS";
    case CommandKind::kValidateStep:
      return "VALIDATE_STEP";
  }
  return "?";
}

const char* to_string(CommandResult result) {
  switch (result) {
    case CommandResult::kAccepted:
      return "accepted";
    case CommandResult::kRejected:
      return "rejected";
    case CommandResult::kExpired:
      return "expired";
  }
  return "?";
}

bool same_content(const CommandRequest& a, const CommandRequest& b) {
  return a.kind == b.kind && same_bits(a.heading_rad, b.heading_rad) &&
         same_bits(a.rudder_rad, b.rudder_rad) && a.proposal_id == b.proposal_id &&
         a.estimator == b.estimator && a.model_method == b.model_method &&
         same_bits(a.relay_rudder_rad, b.relay_rudder_rad) &&
         same_bits(a.hysteresis_rad, b.hysteresis_rad) &&
         a.half_periods_required == b.half_periods_required &&
         same_bits(a.spread_threshold, b.spread_threshold) &&
         same_bits(a.time_limit_s, b.time_limit_s) &&
         same_bits(a.safety_band_rad, b.safety_band_rad);
}

std::uint64_t content_digest(const CommandRequest& c) {
  Digest d;
  d.add(static_cast<int>(c.kind));
  d.add(c.heading_rad);
  d.add(c.rudder_rad);
  d.add(c.proposal_id);
  d.add(static_cast<int>(c.estimator));
  d.add(static_cast<int>(c.model_method));
  d.add(c.relay_rudder_rad);
  d.add(c.hysteresis_rad);
  d.add(c.half_periods_required);
  d.add(c.spread_threshold);
  d.add(c.time_limit_s);
  d.add(c.safety_band_rad);
  return d.value();
}

CommandReply reply_to(const CommandRequest& c, CommandResult result, std::string reason) {
  return {c.sender, c.session, c.command_id, c.kind, result, std::move(reason)};
}

}  // namespace helmtune::agent
