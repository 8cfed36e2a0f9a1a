// One description of every helmtune message (idl/helmtune.idl): its fields in IDL order, each
// with its name and unit, and the names of the enumerators. Whatever shows a message field by
// field walks this description instead of listing the fields again: helmtune-ctl's --json,
// helmtune-log export's columns and --degrees, the agent's range checks of a command. A new
// IDL field is added here once; describe_test checks every struct and enum against the IDL.
//
// A visitor V provides
//   v.field(name, value, unit)              a scalar: double, (u)int32/64, bool, std::string
//                                           or an IDL enum
//   v.object(name, value)                   a nested struct, itself described by fields()
//   v.sequence(name, values, unit, bound)   a sequence<T, bound> of scalars or structs
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

#include "helmtune.h"

namespace helmtune::describe {

// The unit of a field. SI on the wire; the IDL names most of them in the field's suffix
// (*_rad, *_rps, *_s, *_ns, *_hz, *_mps), the model parameters in its header comment.
enum class Unit {
  kNone,      // counts, flags, text, ids
  kFraction,  // 0.05 = 5 %
  kRadian,
  kRadianPerSecond,
  kSecond,
  kNanosecond,
  kHertz,
  kMetrePerSecond,
  kByte,
  kVRadS2,      // inertia I_r and quadratic drag k_rr [V rad s^2]
  kVRadS,       // linear drag k_r [V rad s]
  kVRad,        // bias torque tau*, relay torque [V rad]
  kVRadPerRps,  // K_P, K_D [V rad / (rad/s)] and friends: a gain
};

constexpr std::string_view symbol(Unit u) {
  switch (u) {
    case Unit::kNone:
      return "";
    case Unit::kFraction:
      return "1";
    case Unit::kRadian:
      return "rad";
    case Unit::kRadianPerSecond:
      return "rad/s";
    case Unit::kSecond:
      return "s";
    case Unit::kNanosecond:
      return "ns";
    case Unit::kHertz:
      return "Hz";
    case Unit::kMetrePerSecond:
      return "m/s";
    case Unit::kByte:
      return "B";
    case Unit::kVRadS2:
      return "V rad s^2";
    case Unit::kVRadS:
      return "V rad s";
    case Unit::kVRad:
      return "V rad";
    case Unit::kVRadPerRps:
      return "V rad/(rad/s)";
  }
  return "";
}

// ---------------------------------------------------------------------------------------
// Enumerators, in IDL order (the generated enums count from 0 without gaps).

template <typename E>
struct EnumNames;  // static constexpr std::string_view kType, kNames[]

#define HELMTUNE_DESCRIBE_ENUM(E, ...)                          \
  template <>                                                   \
  struct EnumNames<msg::E> {                                    \
    static constexpr std::string_view kType = #E;               \
    static constexpr std::string_view kNames[] = {__VA_ARGS__}; \
  }

HELMTUNE_DESCRIBE_ENUM(Mode, "MODE_IDLE", "MODE_MANUAL", "MODE_HEADING_HOLD",
                       "MODE_SELF_OSCILLATION", "MODE_FAILSAFE");
HELMTUNE_DESCRIBE_ENUM(RelayState, "RELAY_OFF", "RELAY_HIGH", "RELAY_LOW");
HELMTUNE_DESCRIBE_ENUM(Estimator, "ESTIMATOR_EULER_BACKWARD", "ESTIMATOR_KALMAN");
HELMTUNE_DESCRIBE_ENUM(IdentificationPhase, "PHASE_NOT_STARTED", "PHASE_COLLECTING",
                       "PHASE_CONVERGED", "PHASE_IDENTIFIED", "PHASE_FAILED", "PHASE_ABORTED");
HELMTUNE_DESCRIBE_ENUM(ProposalState, "PROPOSAL_PENDING", "PROPOSAL_APPROVED", "PROPOSAL_REJECTED",
                       "PROPOSAL_SUPERSEDED", "PROPOSAL_APPROVING");
HELMTUNE_DESCRIBE_ENUM(CommandKind, "CMD_SET_HEADING", "CMD_START_EXPERIMENT", "CMD_ABORT",
                       "CMD_APPROVE_PROPOSAL", "CMD_REJECT_PROPOSAL", "CMD_SET_ESTIMATOR",
                       "CMD_MANUAL_RUDDER", "CMD_IDLE", "CMD_CHOOSE_MODEL", "CMD_REVERT_GAINS",
                       "CMD_VALIDATE_STEP");
HELMTUNE_DESCRIBE_ENUM(CommandResult, "RESULT_ACCEPTED", "RESULT_REJECTED", "RESULT_EXPIRED");
HELMTUNE_DESCRIBE_ENUM(ModelMethod, "METHOD_PAPER_DF", "METHOD_CORRECTED_DF", "METHOD_REFINED");
HELMTUNE_DESCRIBE_ENUM(EventSeverity, "EVENT_INFO", "EVENT_WARNING", "EVENT_ERROR");
HELMTUNE_DESCRIBE_ENUM(ValidationState, "VALIDATION_NONE", "VALIDATION_RUNNING",
                       "VALIDATION_INSIDE", "VALIDATION_OUTSIDE", "VALIDATION_ABORTED",
                       "VALIDATION_UNMEASURED");

#undef HELMTUNE_DESCRIBE_ENUM

template <typename E>
concept IdlEnum = requires {
  EnumNames<E>::kNames;
};

template <IdlEnum E>
constexpr std::size_t enumerator_count() {
  return std::size(EnumNames<E>::kNames);
}

// False for a value outside the IDL's enumerators (a newer sender, a corrupt sample).
template <IdlEnum E>
constexpr bool known(E e) {
  return static_cast<std::uint32_t>(e) < enumerator_count<E>();
}

// The IDL name, "MODE_HEADING_HOLD"; empty for an unknown value.
template <IdlEnum E>
constexpr std::string_view name(E e) {
  return known(e) ? EnumNames<E>::kNames[static_cast<std::uint32_t>(e)] : std::string_view{};
}

// Without the type's prefix, as operators read it: "HEADING_HOLD", "SET_HEADING";
// "UNKNOWN" for an unknown value.
template <IdlEnum E>
constexpr std::string_view label(E e) {
  if (!known(e)) return "UNKNOWN";
  const std::string_view full = name(e);
  return full.substr(full.find('_') + 1);
}

// The IDL name, or the number of an unknown value ("42").
template <IdlEnum E>
std::string name_or_number(E e) {
  return known(e) ? std::string(name(e)) : std::to_string(static_cast<std::uint32_t>(e));
}

// The enumerator named `text`, with or without its prefix ("MODE_IDLE" or "IDLE").
template <IdlEnum E>
constexpr std::optional<E> parse(std::string_view text) {
  for (std::uint32_t i = 0; i < enumerator_count<E>(); ++i) {
    const auto e = static_cast<E>(i);
    if (text == name(e) || text == label(e)) return e;
  }
  return std::nullopt;
}

// "SET_HEADING, START_EXPERIMENT, ..." for an error that says what is accepted.
template <IdlEnum E>
std::string labels() {
  std::string out;
  for (std::uint32_t i = 0; i < enumerator_count<E>(); ++i) {
    if (i != 0) out += ", ";
    out += label(static_cast<E>(i));
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// Structs, field by field in IDL order.

using enum Unit;

template <typename V>
void fields(const msg::GainsSet& m, V& v) {
  v.field("k_i", m.k_i(), kVRadPerRps);
  v.field("k_p", m.k_p(), kVRadPerRps);
  v.field("k_d", m.k_d(), kVRadPerRps);
  v.field("drag_comp", m.drag_comp(), kVRadS2);
  v.field("yaw_rate_limit_rps", m.yaw_rate_limit_rps(), kRadianPerSecond);
  v.field("bias_torque", m.bias_torque(), kVRad);
}

// The unit of a ParameterEstimate is its parameter's: the visitor gets it from the object's
// name through unit_of_parameter().
constexpr Unit unit_of_parameter(std::string_view parameter) {
  if (parameter == "inertia" || parameter == "quadratic_drag") return kVRadS2;
  if (parameter == "linear_drag") return kVRadS;
  if (parameter == "bias_torque") return kVRad;
  return kNone;
}

template <typename V>
void fields(const msg::ParameterEstimate& m, V& v) {
  v.field("value", m.value(), kNone);
  v.field("std_error", m.std_error(), kNone);
  v.field("lower95", m.lower95(), kNone);
  v.field("upper95", m.upper95(), kNone);
}

template <typename V>
void fields(const msg::ModelEstimate& m, V& v) {
  v.field("available", m.available(), kNone);
  v.field("reason", m.reason(), kNone);
  v.field("has_intervals", m.has_intervals(), kNone);
  v.object("inertia", m.inertia());
  v.object("quadratic_drag", m.quadratic_drag());
  v.object("linear_drag", m.linear_drag());
  v.object("bias_torque", m.bias_torque());
  v.field("designable", m.designable(), kNone);
  v.object("gains", m.gains());
}

template <typename V>
void fields(const msg::StepPrediction& m, V& v) {
  v.field("stable", m.stable(), kNone);
  v.field("nominal", m.nominal(), kNone);
  v.field("overshoot", m.overshoot(), kFraction);
  v.field("first_max_s", m.first_max_s(), kSecond);
  v.field("settling_s", m.settling_s(), kSecond);
  v.field("first_max_ratio", m.first_max_ratio(), kFraction);
  v.field("warning", m.warning(), kNone);
  v.field("rise_ratio", m.rise_ratio(), kFraction);
  v.field("band_available", m.band_available(), kNone);
  v.field("band_from_intervals", m.band_from_intervals(), kNone);
  v.field("overshoot_low", m.overshoot_low(), kFraction);
  v.field("overshoot_high", m.overshoot_high(), kFraction);
  v.field("first_max_ratio_low", m.first_max_ratio_low(), kFraction);
  v.field("first_max_ratio_high", m.first_max_ratio_high(), kFraction);
  v.field("rise_ratio_low", m.rise_ratio_low(), kFraction);
  v.field("rise_ratio_high", m.rise_ratio_high(), kFraction);
  v.field("band_warning", m.band_warning(), kNone);
}

template <typename V>
void fields(const msg::ValidationFigure& m, V& v) {
  v.field("measured", m.measured(), kFraction);
  v.field("predicted", m.predicted(), kFraction);
  v.field("low", m.low(), kFraction);
  v.field("high", m.high(), kFraction);
  v.field("inside", m.inside(), kNone);
}

template <typename V>
void fields(const msg::StepValidation& m, V& v) {
  v.field("validation_id", m.validation_id(), kNone);
  v.field("state", m.state(), kNone);
  v.field("estimator", m.estimator(), kNone);
  v.field("step_rad", m.step_rad(), kRadian);
  v.field("from_rad", m.from_rad(), kRadian);
  v.field("duration_s", m.duration_s(), kSecond);
  v.field("started_loop_s", m.started_loop_s(), kSecond);
  v.object("overshoot", m.overshoot());
  v.object("first_max_ratio", m.first_max_ratio());
  v.object("rise_ratio", m.rise_ratio());
  v.field("first_max_s", m.first_max_s(), kSecond);
  v.field("rise_time_s", m.rise_time_s(), kSecond);
  v.field("summary", m.summary(), kNone);
  v.field("reason", m.reason(), kNone);
}

template <typename V>
void fields(const msg::FitQuality& m, V& v) {
  v.field("samples", m.samples(), kNone);
  v.field("nrmse", m.nrmse(), kFraction);
  v.field("rms_residual_rad", m.rms_residual_rad(), kRadian);
  v.field("lag1_autocorrelation", m.lag1_autocorrelation(), kNone);
  v.field("residuals_white", m.residuals_white(), kNone);
  v.field("effective_samples", m.effective_samples(), kNone);
  v.field("linear_drag_included", m.linear_drag_included(), kNone);
  v.field("poor", m.poor(), kNone);
  v.field("iterations", m.iterations(), kNone);
  v.field("warning", m.warning(), kNone);
}

template <typename V>
void fields(const msg::Telemetry& m, V& v) {
  v.field("vehicle_id", m.vehicle_id(), kNone);
  v.field("stamp_ns", m.stamp_ns(), kNanosecond);
  v.field("loop_time_s", m.loop_time_s(), kSecond);
  v.field("mode", m.mode(), kNone);
  v.field("heading_rad", m.heading_rad(), kRadian);
  v.field("reference_rad", m.reference_rad(), kRadian);
  v.field("heading_error_rad", m.heading_error_rad(), kRadian);
  v.field("yaw_rate_rps", m.yaw_rate_rps(), kRadianPerSecond);
  v.field("rudder_cmd_rad", m.rudder_cmd_rad(), kRadian);
  v.field("rudder_max_rad", m.rudder_max_rad(), kRadian);
  v.field("relay_state", m.relay_state(), kNone);
  v.field("relay_input_rad", m.relay_input_rad(), kRadian);
  v.field("relay_output_rad", m.relay_output_rad(), kRadian);
  v.field("relay_hysteresis_rad", m.relay_hysteresis_rad(), kRadian);
  v.field("estimator", m.estimator(), kNone);
  v.field("compass_age_s", m.compass_age_s(), kSecond);
  v.field("seq", m.seq(), kNone);
  v.field("speed_over_ground_mps", m.speed_over_ground_mps(), kMetrePerSecond);
  v.field("course_over_ground_rad", m.course_over_ground_rad(), kRadian);
  v.field("rudder_measured", m.rudder_measured(), kNone);
  v.field("rudder_measured_rad", m.rudder_measured_rad(), kRadian);
}

template <typename V>
void fields(const msg::IdentificationStatus& m, V& v) {
  v.field("vehicle_id", m.vehicle_id(), kNone);
  v.field("stamp_ns", m.stamp_ns(), kNanosecond);
  v.field("experiment_id", m.experiment_id(), kNone);
  v.field("phase", m.phase(), kNone);
  v.field("half_periods_collected", m.half_periods_collected(), kNone);
  v.field("half_periods_required", m.half_periods_required(), kNone);
  v.field("spread_amplitude", m.spread_amplitude(), kFraction);
  v.field("spread_period", m.spread_period(), kFraction);
  v.field("spread_hysteresis", m.spread_hysteresis(), kFraction);
  v.field("spread_threshold", m.spread_threshold(), kFraction);
  v.field("amplitude_rad", m.amplitude_rad(), kRadian);
  v.field("offset_rad", m.offset_rad(), kRadian);
  v.field("period_s", m.period_s(), kSecond);
  v.field("hysteresis_measured_rad", m.hysteresis_measured_rad(), kRadian);
  v.field("time_high_s", m.time_high_s(), kSecond);
  v.field("time_low_s", m.time_low_s(), kSecond);
  v.field("bias_torque", m.bias_torque(), kVRad);
  v.field("elapsed_s", m.elapsed_s(), kSecond);
  v.field("time_limit_s", m.time_limit_s(), kSecond);
  v.field("reason", m.reason(), kNone);
}

template <typename V>
void fields(const msg::GainsProposal& m, V& v) {
  v.field("vehicle_id", m.vehicle_id(), kNone);
  v.field("proposal_id", m.proposal_id(), kNone);
  v.field("experiment_id", m.experiment_id(), kNone);
  v.field("method", m.method(), kNone);
  v.field("inertia", m.inertia(), kVRadS2);
  v.field("quadratic_drag", m.quadratic_drag(), kVRadS2);
  v.field("linear_drag", m.linear_drag(), kVRadS);
  v.field("bias_torque", m.bias_torque(), kVRad);
  v.field("omega_rps", m.omega_rps(), kRadianPerSecond);
  v.object("gains", m.gains());
  v.field("design_frequency_rps", m.design_frequency_rps(), kRadianPerSecond);
  v.field("predicted_overshoot", m.predicted_overshoot(), kFraction);
  v.field("predicted_first_max_s", m.predicted_first_max_s(), kSecond);
  v.field("predicted_settling_s", m.predicted_settling_s(), kSecond);
  v.field("state", m.state(), kNone);
  v.field("stamp_ns", m.stamp_ns(), kNanosecond);
  v.object("paper_df", m.paper_df());
  v.object("corrected_df", m.corrected_df());
  v.object("refined", m.refined());
  v.object("fit", m.fit());
  v.object("predicted_eb", m.predicted_eb());
  v.object("predicted_kf", m.predicted_kf());
}

template <typename V>
void fields(const msg::ActiveGains& m, V& v) {
  v.field("vehicle_id", m.vehicle_id(), kNone);
  v.object("gains", m.gains());
  v.field("source_proposal_id", m.source_proposal_id(), kNone);
  v.field("since_ns", m.since_ns(), kNanosecond);
  v.object("validation", m.validation());
}

template <typename V>
void fields(const msg::Command& m, V& v) {
  v.field("vehicle_id", m.vehicle_id(), kNone);
  v.field("sender", m.sender(), kNone);
  v.field("session", m.session(), kNone);
  v.field("command_id", m.command_id(), kNone);
  v.field("kind", m.kind(), kNone);
  v.field("heading_rad", m.heading_rad(), kRadian);
  v.field("rudder_rad", m.rudder_rad(), kRadian);
  v.field("proposal_id", m.proposal_id(), kNone);
  v.field("estimator", m.estimator(), kNone);
  v.field("model_method", m.model_method(), kNone);
  v.field("relay_rudder_rad", m.relay_rudder_rad(), kRadian);
  v.field("hysteresis_rad", m.hysteresis_rad(), kRadian);
  v.field("half_periods_required", m.half_periods_required(), kNone);
  v.field("spread_threshold", m.spread_threshold(), kFraction);
  v.field("time_limit_s", m.time_limit_s(), kSecond);
  v.field("safety_band_rad", m.safety_band_rad(), kRadian);
  v.field("stamp_ns", m.stamp_ns(), kNanosecond);
}

template <typename V>
void fields(const msg::CommandAck& m, V& v) {
  v.field("vehicle_id", m.vehicle_id(), kNone);
  v.field("sender", m.sender(), kNone);
  v.field("session", m.session(), kNone);
  v.field("command_id", m.command_id(), kNone);
  v.field("kind", m.kind(), kNone);
  v.field("result", m.result(), kNone);
  v.field("reason", m.reason(), kNone);
  v.field("stamp_ns", m.stamp_ns(), kNanosecond);
}

template <typename V>
void fields(const msg::Heartbeat& m, V& v) {
  v.field("vehicle_id", m.vehicle_id(), kNone);
  v.field("sender", m.sender(), kNone);
  v.field("session", m.session(), kNone);
  v.field("stamp_ns", m.stamp_ns(), kNanosecond);
}

template <typename V>
void fields(const msg::AgentEvent& m, V& v) {
  v.field("vehicle_id", m.vehicle_id(), kNone);
  v.field("stamp_ns", m.stamp_ns(), kNanosecond);
  v.field("loop_time_s", m.loop_time_s(), kSecond);
  v.field("severity", m.severity(), kNone);
  v.field("source", m.source(), kNone);
  v.field("text", m.text(), kNone);
}

template <typename V>
void fields(const msg::DeviceHealth& m, V& v) {
  v.field("name", m.name(), kNone);
  v.field("connected", m.connected(), kNone);
  v.field("sentences_ok", m.sentences_ok(), kNone);
  v.field("bad_checksum", m.bad_checksum(), kNone);
  v.field("unparsable", m.unparsable(), kNone);
  v.field("reconnects", m.reconnects(), kNone);
  v.field("last_error", m.last_error(), kNone);
}

template <typename V>
void fields(const msg::RecorderHealth& m, V& v) {
  v.field("recording", m.recording(), kNone);
  v.field("file", m.file(), kNone);
  v.field("files", m.files(), kNone);
  v.field("messages", m.messages(), kNone);
  v.field("dropped", m.dropped(), kNone);
  v.field("bytes", m.bytes(), kByte);
  v.field("files_deleted", m.files_deleted(), kNone);
  v.field("warning", m.warning(), kNone);
}

// The bounds of the IDL's sequences.
inline constexpr std::size_t kMaxDevices = 8;
inline constexpr std::size_t kMaxCompassSamples = 8192;
inline constexpr std::size_t kMaxSteps = 16384;

template <typename V>
void fields(const msg::AgentStatus& m, V& v) {
  v.field("vehicle_id", m.vehicle_id(), kNone);
  v.field("stamp_ns", m.stamp_ns(), kNanosecond);
  v.field("version", m.version(), kNone);
  v.field("uptime_s", m.uptime_s(), kSecond);
  v.field("loop_period_mean_s", m.loop_period_mean_s(), kSecond);
  v.field("loop_period_jitter_s", m.loop_period_jitter_s(), kSecond);
  v.field("loop_period_max_s", m.loop_period_max_s(), kSecond);
  v.field("overruns", m.overruns(), kNone);
  v.field("cpu_per_step_mean_s", m.cpu_per_step_mean_s(), kSecond);
  v.field("cpu_per_step_max_s", m.cpu_per_step_max_s(), kSecond);
  v.field("compass_healthy", m.compass_healthy(), kNone);
  v.field("compass_age_s", m.compass_age_s(), kSecond);
  v.field("simulated", m.simulated(), kNone);
  v.field("speed_factor", m.speed_factor(), kNone);
  v.field("ground_stations_seen", m.ground_stations_seen(), kNone);
  v.field("last_ground_contact_s", m.last_ground_contact_s(), kSecond);
  v.field("commands_received", m.commands_received(), kNone);
  v.field("commands_rejected", m.commands_rejected(), kNone);
  v.field("commands_expired", m.commands_expired(), kNone);
  v.field("commands_duplicate", m.commands_duplicate(), kNone);
  v.field("commands_dropped", m.commands_dropped(), kNone);
  v.field("heartbeats_received", m.heartbeats_received(), kNone);
  v.field("senders_tracked", m.senders_tracked(), kNone);
  v.field("senders_evicted", m.senders_evicted(), kNone);
  v.field("warning", m.warning(), kNone);
  v.sequence("devices", m.devices(), kNone, kMaxDevices);
  v.field("commands_refused_sender", m.commands_refused_sender(), kNone);
  v.field("heartbeats_refused_sender", m.heartbeats_refused_sender(), kNone);
  v.field("security", m.security(), kNone);
  v.object("recorder", m.recorder());
}

template <typename V>
void fields(const msg::AgentLimits& m, V& v) {
  v.field("vehicle_id", m.vehicle_id(), kNone);
  v.field("stamp_ns", m.stamp_ns(), kNanosecond);
  v.field("rudder_max_rad", m.rudder_max_rad(), kRadian);
  v.field("safety_band_rad", m.safety_band_rad(), kRadian);
  v.field("relay_default_rad", m.relay_default_rad(), kRadian);
  v.field("relay_min_rad", m.relay_min_rad(), kRadian);
  v.field("relay_max_rad", m.relay_max_rad(), kRadian);
  v.field("hysteresis_default_rad", m.hysteresis_default_rad(), kRadian);
  v.field("hysteresis_min_rad", m.hysteresis_min_rad(), kRadian);
  v.field("hysteresis_max_rad", m.hysteresis_max_rad(), kRadian);
  v.field("half_periods_default", m.half_periods_default(), kNone);
  v.field("half_periods_min", m.half_periods_min(), kNone);
  v.field("half_periods_max", m.half_periods_max(), kNone);
  v.field("time_limit_default_s", m.time_limit_default_s(), kSecond);
  v.field("time_limit_min_s", m.time_limit_min_s(), kSecond);
  v.field("time_limit_max_s", m.time_limit_max_s(), kSecond);
  v.field("validation_step_rad", m.validation_step_rad(), kRadian);
  v.field("ground_link_timeout_s", m.ground_link_timeout_s(), kSecond);
  v.field("manual_link_loss", m.manual_link_loss(), kNone);
  v.field("heading_hold_link_loss", m.heading_hold_link_loss(), kNone);
  v.field("control_rate_hz", m.control_rate_hz(), kHertz);
  v.field("compass_stale_s", m.compass_stale_s(), kSecond);
  v.field("command_max_age_s", m.command_max_age_s(), kSecond);
  v.field("telemetry_rate_hz", m.telemetry_rate_hz(), kHertz);
}

template <typename V>
void fields(const msg::ExperimentData& m, V& v) {
  v.field("vehicle_id", m.vehicle_id(), kNone);
  v.field("stamp_ns", m.stamp_ns(), kNanosecond);
  v.field("experiment_id", m.experiment_id(), kNone);
  v.field("phase", m.phase(), kNone);
  v.field("reason", m.reason(), kNone);
  v.field("rudder_max_rad", m.rudder_max_rad(), kRadian);
  v.field("rudder_rate_rps", m.rudder_rate_rps(), kRadianPerSecond);
  v.field("compass_delay_s", m.compass_delay_s(), kSecond);
  v.field("propeller_n2", m.propeller_n2(), kNone);
  v.field("relay_rudder_rad", m.relay_rudder_rad(), kRadian);
  v.field("relay_hysteresis_rad", m.relay_hysteresis_rad(), kRadian);
  v.field("reference_rad", m.reference_rad(), kRadian);
  v.field("start_time_s", m.start_time_s(), kSecond);
  v.field("initial_rudder_rad", m.initial_rudder_rad(), kRadian);
  v.field("truncated", m.truncated(), kNone);
  v.field("measurement_valid", m.measurement_valid(), kNone);
  v.field("relay_torque", m.relay_torque(), kVRad);
  v.field("hysteresis_measured_rad", m.hysteresis_measured_rad(), kRadian);
  v.field("amplitude_rad", m.amplitude_rad(), kRadian);
  v.field("offset_rad", m.offset_rad(), kRadian);
  v.field("time_high_s", m.time_high_s(), kSecond);
  v.field("time_low_s", m.time_low_s(), kSecond);
  v.field("mean_rate_sq", m.mean_rate_sq(), kNone);
  v.sequence("compass_stamp_s", m.compass_stamp_s(), kSecond, kMaxCompassSamples);
  v.sequence("compass_heading_rad", m.compass_heading_rad(), kRadian, kMaxCompassSamples);
  v.sequence("step_time_s", m.step_time_s(), kSecond, kMaxSteps);
  v.sequence("step_command_rad", m.step_command_rad(), kRadian, kMaxSteps);
  v.sequence("step_applied_rad", m.step_applied_rad(), kRadian, kMaxSteps);
  v.sequence("step_applied_reported", m.step_applied_reported(), kNone, kMaxSteps);
  v.sequence("step_propeller_n2", m.step_propeller_n2(), kNone, kMaxSteps);
}

}  // namespace helmtune::describe
