// Conversion between the agent's pure types and the generated DDS messages. The generated
// types stop here: nothing in common/ or the supervisor sees them. Stamps are
// CLOCK_MONOTONIC nanoseconds when written (idl/helmtune.idl).
#pragma once

#include <cstdint>
#include <string>

#include "helmtune.h"
#include "helmtune/agent/supervisor.hpp"

namespace helmtune::agent {

// Rejects (with the reason) a command whose enums are out of range.
bool from_msg(const msg::Command& in, CommandRequest& out, std::string& error);
msg::CommandAck to_msg(const CommandReply& r, const std::string& vehicle_id, std::int64_t stamp_ns);

msg::Telemetry to_msg(const Autopilot& ap, const std::string& vehicle_id, std::int64_t stamp_ns,
                      std::uint32_t seq);
msg::IdentificationStatus identification_msg(const Autopilot& ap, const std::string& vehicle_id,
                                             std::int64_t stamp_ns);
msg::GainsProposal to_msg(const ProposalRecord& p, const std::string& vehicle_id,
                          std::int64_t stamp_ns);
// since_ns: the gains are published in the step they change, so it is the stamp.
msg::ActiveGains to_msg(const ActiveGainsRecord& a, const std::string& vehicle_id,
                        std::int64_t stamp_ns);
msg::GainsSet to_msg(const HeadingGains& g);

}  // namespace helmtune::agent
