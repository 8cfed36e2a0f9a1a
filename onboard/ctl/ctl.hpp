// The DDS-free parts of helmtune-ctl: commands built from operator units, and one line of
// text or one JSON object per received message.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "helmtune.h"  // generated from idl/helmtune.idl
#include "helmtune/describe/describe.hpp"

namespace helmtune::ctl {

// Exit codes of helmtune-ctl.
inline constexpr int kExitAccepted = 0;
inline constexpr int kExitRejected = 1;
inline constexpr int kExitTimeout = 2;
inline constexpr int kExitExpired = 3;    // the agent found the command too old: not executed
inline constexpr int kExitUsage = 64;     // EX_USAGE
inline constexpr int kExitSoftware = 70;  // EX_SOFTWARE: DDS could not be set up

double deg_to_rad(double deg);
double rad_to_deg(double rad);

// Fields every command carries.
struct CommandHeader {
  std::string vehicle_id;
  std::string sender;
  std::uint64_t session = 0;     // random_session(), once per run
  std::uint64_t command_id = 0;  // 1, 2, ... in the session
  std::int64_t stamp_ns = 0;     // CLOCK_MONOTONIC when first sent
};

// START_EXPERIMENT parameters in operator units; 0 = the agent's configured default.
struct ExperimentParams {
  double relay_deg = 0.0;
  double hysteresis_deg = 0.0;
  std::uint32_t half_periods = 0;
  double spread = 0.0;  // fraction, 0.1 = 10 %
  double time_limit_s = 0.0;
  double safety_band_deg = 0.0;
};

// A command of `kind` with every parameter 0.
msg::Command make_command(const CommandHeader& header, msg::CommandKind kind);
msg::Command set_heading_command(const CommandHeader& header, double heading_deg);
msg::Command start_experiment_command(const CommandHeader& header, const ExperimentParams& params);
msg::Command abort_command(const CommandHeader& header);
msg::Command approve_command(const CommandHeader& header, std::uint32_t proposal_id);
msg::Command reject_command(const CommandHeader& header, std::uint32_t proposal_id);
msg::Command set_estimator_command(const CommandHeader& header, msg::Estimator estimator);
msg::Command manual_rudder_command(const CommandHeader& header, double rudder_deg);
msg::Command idle_command(const CommandHeader& header);
// CHOOSE_MODEL: the proposal designed again from another estimate (a new proposal id follows).
msg::Command choose_model_command(const CommandHeader& header, std::uint32_t proposal_id,
                                  msg::ModelMethod method);
// VALIDATE_STEP: a heading step of `step_deg` (signed; 0 = the agent's configured step) on
// the approved gains in force; the verdict comes in helmtune/active_gains.
msg::Command validate_step_command(const CommandHeader& header, double step_deg);
// The ground-contact heartbeat (its own topic; not a command, not acknowledged).
msg::Heartbeat heartbeat_message(const CommandHeader& header);

// "EB" / "KF" (any case); nullopt otherwise.
std::optional<msg::Estimator> parse_estimator(std::string_view text);
// "paper" / "corrected" / "refined" (any case); nullopt otherwise.
std::optional<msg::ModelMethod> parse_model_method(std::string_view text);

// Enumerator names without their type prefix ("HEADING_HOLD", "SET_HEADING", ...), from the
// one table of helmtune/describe/describe.hpp.
template <describe::IdlEnum E>
std::string_view to_string(E e) {
  return describe::label(e);
}
std::string_view short_name(msg::Estimator estimator);  // "EB", "KF"

// The command-line verdict on an ack: "ACCEPTED SET_HEADING id=7" or
// "REJECTED SET_HEADING id=7: value out of range" (an accepted ack's detail follows ": " too).
std::string ack_verdict(const msg::CommandAck& ack);
// kExitAccepted, kExitRejected or kExitExpired.
int ack_exit_code(const msg::CommandAck& ack);

// True if `ack` answers `command` (same sender, session and command_id).
bool answers(const msg::CommandAck& ack, const msg::Command& command);

// Topics `watch` can show.
enum class Topic { kTelemetry, kIdentification, kProposal, kGains, kStatus, kAcks, kEvents };
inline constexpr std::string_view kTopicNames[] = {
    "telemetry", "identification", "proposal", "gains", "status", "acks", "events"};
std::string_view to_string(Topic topic);
// Comma-separated topic names; nullopt naming nothing if one is unknown or the list is empty.
std::optional<std::vector<Topic>> parse_topics(std::string_view list);

// Vehicle filter: "*" matches every vehicle.
bool vehicle_matches(std::string_view filter, std::string_view vehicle_id);

// One line of key=value pairs, starting with the topic's short name; headings in [0, 360)
// degrees, other angles signed degrees, rates deg/s, times s.
std::string format_line(const msg::Telemetry& m);
std::string format_line(const msg::IdentificationStatus& m);
std::string format_line(const msg::GainsProposal& m);
std::string format_line(const msg::ActiveGains& m);
std::string format_line(const msg::AgentStatus& m);
std::string format_line(const msg::CommandAck& m);
std::string format_line(const msg::AgentEvent& m);
// Defaults and ranges as the agent checks them, "(" / ")" for an exclusive bound:
// "limits vehicle=charlie ... relay_deg=25.00 relay_range_deg=(0.00,35.00] ...".
std::string format_line(const msg::AgentLimits& m);

// The proposal as a table for a person: the three model estimates side by side with the
// refined 95 % intervals, the gains designed from each, the fit quality and the predicted
// step with each estimator. Several lines, each ending in '\n'.
std::string format_table(const msg::GainsProposal& m);

// One JSON object on one line: {"topic": ..., then every field by its IDL name, SI units,
// enumerators as names without prefix}.
std::string format_json(const msg::Telemetry& m);
std::string format_json(const msg::IdentificationStatus& m);
std::string format_json(const msg::GainsProposal& m);
std::string format_json(const msg::ActiveGains& m);
std::string format_json(const msg::AgentStatus& m);
std::string format_json(const msg::CommandAck& m);
std::string format_json(const msg::AgentEvent& m);
std::string format_json(const msg::AgentLimits& m);

// "ctl-<hostname>-<pid>".
std::string default_sender();
// A random nonzero session (std::random_device), drawn once per run.
std::uint64_t random_session();

}  // namespace helmtune::ctl
