// Conversion between the agent's pure types and the generated DDS messages. The generated
// types stop here: nothing in common/ or the supervisor sees them. Stamps are
// CLOCK_MONOTONIC nanoseconds when written (idl/helmtune.idl).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "helmtune.h"
#include "helmtune/agent/supervisor.hpp"

namespace helmtune::agent {

// Sender names beyond this are refused (and not answered: the answer is keyed on the name).
inline constexpr std::size_t kMaxSenderLength = 64;

// Why a command or heartbeat naming `sender` is refused, given the partition its writer
// publishes in (nullopt: unknown writer); empty if it came from that station
// ("station/<sender>", helmtune/transport/roles.hpp). With DDS Security only the station's
// certificate may publish there, so this binds the name to the authenticated identity.
std::string sender_refusal(const std::string& sender,
                           const std::optional<std::string>& writer_partition);

// Rejects (with the reason) a command whose enums are out of range or that has no sender,
// session or command_id.
bool from_msg(const msg::Command& in, CommandRequest& out, std::string& error);
msg::CommandAck to_msg(const CommandReply& r, const std::string& vehicle_id, std::int64_t stamp_ns);
// The reply to a command from_msg refused: REJECTED with `reason`, kind as sent (or IDLE if
// the kind itself is out of range).
msg::CommandAck rejection_msg(const msg::Command& in, const std::string& reason,
                              std::int64_t stamp_ns);
// What an operator should read, from its source ("autopilot", "link", "commands", ...).
msg::AgentEvent to_msg(const SupervisorEvent& e, const std::string& vehicle_id,
                       std::int64_t stamp_ns);

msg::Telemetry to_msg(const Autopilot& ap, const std::string& vehicle_id, std::int64_t stamp_ns,
                      std::uint32_t seq);
msg::IdentificationStatus identification_msg(const Autopilot& ap, const std::string& vehicle_id,
                                             std::int64_t stamp_ns);
// The predicted_* figures are those with `estimator`, the one in use now.
msg::GainsProposal to_msg(const ProposalRecord& p, const std::string& vehicle_id,
                          std::int64_t stamp_ns, EstimatorKind estimator);
// since_ns: when they came into force; `validation`: the supervisor's, of these gains.
msg::ActiveGains to_msg(const ActiveGainsRecord& a, const std::string& vehicle_id,
                        std::int64_t since_ns, const std::optional<ValidationRecord>& validation);
msg::GainsSet to_msg(const HeadingGains& g);
msg::AgentLimits to_msg(const AgentLimits& l, const std::string& vehicle_id, std::int64_t stamp_ns);

// True once the last experiment has ended (converged, failed or aborted).
bool experiment_ended(const Autopilot& ap);
// The last experiment's record, measurement and outcome, for the black box (recorded, not
// published). Sequences beyond the IDL bounds are cut and the message says truncated.
msg::ExperimentData experiment_msg(const Autopilot& ap, const std::string& vehicle_id,
                                   std::int64_t stamp_ns);

}  // namespace helmtune::agent
