// Conversion between the generated DDS messages (helmtune::msg) and the view-model's structs.
// The DDS types stop here: the view-model and the screen never see them. Enumerations map in
// IDL order; a value outside the IDL's range maps to the listed fallback.
#pragma once

#include <cstdint>
#include <string>

#include "helmtune.h"  // generated from idl/helmtune.idl
#include "helmtune/ground/view_model.hpp"

namespace helmtune::ground {

Mode from_msg(msg::Mode m);                    // unknown: kFailsafe
RelayState from_msg(msg::RelayState s);        // unknown: kOff
Estimator from_msg(msg::Estimator e);          // unknown: kKalman
Phase from_msg(msg::IdentificationPhase p);    // unknown: kFailed
ProposalState from_msg(msg::ProposalState s);  // unknown: kSuperseded
CommandKind from_msg(msg::CommandKind k);      // unknown: kIdle
AckResult from_msg(msg::CommandResult r);      // unknown: kRejected
EventLevel from_msg(msg::EventSeverity s);     // unknown: kError
ModelMethod from_msg(msg::ModelMethod m);      // unknown: kPaperDf
msg::CommandKind to_msg(CommandKind k);
msg::Estimator to_msg(Estimator e);
msg::ModelMethod to_msg(ModelMethod m);

Telemetry from_msg(const msg::Telemetry& m);
Identification from_msg(const msg::IdentificationStatus& m);
Gains from_msg(const msg::GainsSet& m);
ParameterEstimate from_msg(const msg::ParameterEstimate& m);
ModelEstimate from_msg(const msg::ModelEstimate& m);
FitQuality from_msg(const msg::FitQuality& m);
StepPrediction from_msg(const msg::StepPrediction& m);
Proposal from_msg(const msg::GainsProposal& m);
ActiveGains from_msg(const msg::ActiveGains& m);
Ack from_msg(const msg::CommandAck& m);
AgentStatus from_msg(const msg::AgentStatus& m);
AgentEvent from_msg(const msg::AgentEvent& m);
AgentLimits from_msg(const msg::AgentLimits& m);

// The command on the wire; parameters the view-model does not set (spread threshold, safety
// band) are 0, the agent's configured default. stamp_ns: CLOCK_MONOTONIC when first sent.
// A recorded command, for the replay's event log (sender and session are the message's).
CommandOut from_msg(const msg::Command& m);
msg::Command to_msg(const CommandOut& c, const std::string& sender, std::uint64_t session,
                    std::int64_t stamp_ns);
msg::Heartbeat to_msg(const HeartbeatOut& h, const std::string& sender, std::uint64_t session,
                      std::int64_t stamp_ns);

}  // namespace helmtune::ground
