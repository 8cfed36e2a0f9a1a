#include "fields.hpp"

#include <array>
#include <numbers>

namespace helmtune::log {

void Row::add(std::string name, double v) {
  if (degrees_) {
    const auto ends_with = [&name](std::string_view suffix) {
      return name.size() > suffix.size() &&
             name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
    };
    if (ends_with("_rad") || ends_with("_rps")) {
      name.replace(name.size() - 3, 3, ends_with("_rad") ? "deg" : "dps");
      v = v * 180.0 / std::numbers::pi;
    }
  }
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  put(std::move(name), std::string(buf.data(), res.ptr));
}

std::string enum_name(msg::Mode v) {
  switch (v) {
    case msg::MODE_IDLE:
      return "MODE_IDLE";
    case msg::MODE_MANUAL:
      return "MODE_MANUAL";
    case msg::MODE_HEADING_HOLD:
      return "MODE_HEADING_HOLD";
    case msg::MODE_SELF_OSCILLATION:
      return "MODE_SELF_OSCILLATION";
    case msg::MODE_FAILSAFE:
      return "MODE_FAILSAFE";
  }
  return std::to_string(static_cast<int>(v));
}

std::string enum_name(msg::RelayState v) {
  switch (v) {
    case msg::RELAY_OFF:
      return "RELAY_OFF";
    case msg::RELAY_HIGH:
      return "RELAY_HIGH";
    case msg::RELAY_LOW:
      return "RELAY_LOW";
  }
  return std::to_string(static_cast<int>(v));
}

std::string enum_name(msg::Estimator v) {
  switch (v) {
    case msg::ESTIMATOR_EULER_BACKWARD:
      return "ESTIMATOR_EULER_BACKWARD";
    case msg::ESTIMATOR_KALMAN:
      return "ESTIMATOR_KALMAN";
  }
  return std::to_string(static_cast<int>(v));
}

std::string enum_name(msg::IdentificationPhase v) {
  switch (v) {
    case msg::PHASE_NOT_STARTED:
      return "PHASE_NOT_STARTED";
    case msg::PHASE_COLLECTING:
      return "PHASE_COLLECTING";
    case msg::PHASE_CONVERGED:
      return "PHASE_CONVERGED";
    case msg::PHASE_IDENTIFIED:
      return "PHASE_IDENTIFIED";
    case msg::PHASE_FAILED:
      return "PHASE_FAILED";
    case msg::PHASE_ABORTED:
      return "PHASE_ABORTED";
  }
  return std::to_string(static_cast<int>(v));
}

std::string enum_name(msg::ProposalState v) {
  switch (v) {
    case msg::PROPOSAL_PENDING:
      return "PROPOSAL_PENDING";
    case msg::PROPOSAL_APPROVED:
      return "PROPOSAL_APPROVED";
    case msg::PROPOSAL_REJECTED:
      return "PROPOSAL_REJECTED";
    case msg::PROPOSAL_SUPERSEDED:
      return "PROPOSAL_SUPERSEDED";
    case msg::PROPOSAL_APPROVING:
      return "PROPOSAL_APPROVING";
  }
  return std::to_string(static_cast<int>(v));
}

std::string enum_name(msg::ValidationState v) {
  switch (v) {
    case msg::VALIDATION_NONE:
      return "VALIDATION_NONE";
    case msg::VALIDATION_RUNNING:
      return "VALIDATION_RUNNING";
    case msg::VALIDATION_INSIDE:
      return "VALIDATION_INSIDE";
    case msg::VALIDATION_OUTSIDE:
      return "VALIDATION_OUTSIDE";
    case msg::VALIDATION_ABORTED:
      return "VALIDATION_ABORTED";
    case msg::VALIDATION_UNMEASURED:
      return "VALIDATION_UNMEASURED";
  }
  return std::to_string(static_cast<int>(v));
}

std::string enum_name(msg::CommandKind v) {
  switch (v) {
    case msg::CMD_SET_HEADING:
      return "CMD_SET_HEADING";
    case msg::CMD_START_EXPERIMENT:
      return "CMD_START_EXPERIMENT";
    case msg::CMD_ABORT:
      return "CMD_ABORT";
    case msg::CMD_APPROVE_PROPOSAL:
      return "CMD_APPROVE_PROPOSAL";
    case msg::CMD_REJECT_PROPOSAL:
      return "CMD_REJECT_PROPOSAL";
    case msg::CMD_SET_ESTIMATOR:
      return "CMD_SET_ESTIMATOR";
    case msg::CMD_MANUAL_RUDDER:
      return "CMD_MANUAL_RUDDER";
    case msg::CMD_IDLE:
      return "CMD_IDLE";
    case msg::CMD_CHOOSE_MODEL:
      return "CMD_CHOOSE_MODEL";
    case msg::CMD_REVERT_GAINS:
      return "CMD_REVERT_GAINS";
    case msg::CMD_VALIDATE_STEP:
      return "CMD_VALIDATE_STEP";
  }
  return std::to_string(static_cast<int>(v));
}

std::string enum_name(msg::ModelMethod v) {
  switch (v) {
    case msg::METHOD_PAPER_DF:
      return "METHOD_PAPER_DF";
    case msg::METHOD_CORRECTED_DF:
      return "METHOD_CORRECTED_DF";
    case msg::METHOD_REFINED:
      return "METHOD_REFINED";
  }
  return std::to_string(static_cast<int>(v));
}

std::string enum_name(msg::CommandResult v) {
  switch (v) {
    case msg::RESULT_ACCEPTED:
      return "RESULT_ACCEPTED";
    case msg::RESULT_REJECTED:
      return "RESULT_REJECTED";
    case msg::RESULT_EXPIRED:
      return "RESULT_EXPIRED";
  }
  return std::to_string(static_cast<int>(v));
}

std::string enum_name(msg::EventSeverity v) {
  switch (v) {
    case msg::EVENT_INFO:
      return "EVENT_INFO";
    case msg::EVENT_WARNING:
      return "EVENT_WARNING";
    case msg::EVENT_ERROR:
      return "EVENT_ERROR";
  }
  return std::to_string(static_cast<int>(v));
}

void fields(const msg::Telemetry& m, Row& r) {
  r.add("vehicle_id", m.vehicle_id());
  r.add("stamp_ns", m.stamp_ns());
  r.add("loop_time_s", m.loop_time_s());
  r.add("mode", m.mode());
  r.add("heading_rad", m.heading_rad());
  r.add("reference_rad", m.reference_rad());
  r.add("heading_error_rad", m.heading_error_rad());
  r.add("yaw_rate_rps", m.yaw_rate_rps());
  r.add("rudder_cmd_rad", m.rudder_cmd_rad());
  r.add("rudder_max_rad", m.rudder_max_rad());
  r.add("relay_state", m.relay_state());
  r.add("relay_input_rad", m.relay_input_rad());
  r.add("relay_output_rad", m.relay_output_rad());
  r.add("relay_hysteresis_rad", m.relay_hysteresis_rad());
  r.add("estimator", m.estimator());
  r.add("compass_age_s", m.compass_age_s());
  r.add("seq", m.seq());
}

void fields(const msg::IdentificationStatus& m, Row& r) {
  r.add("vehicle_id", m.vehicle_id());
  r.add("stamp_ns", m.stamp_ns());
  r.add("experiment_id", m.experiment_id());
  r.add("phase", m.phase());
  r.add("half_periods_collected", m.half_periods_collected());
  r.add("half_periods_required", m.half_periods_required());
  r.add("spread_amplitude", m.spread_amplitude());
  r.add("spread_period", m.spread_period());
  r.add("spread_hysteresis", m.spread_hysteresis());
  r.add("spread_threshold", m.spread_threshold());
  r.add("amplitude_rad", m.amplitude_rad());
  r.add("offset_rad", m.offset_rad());
  r.add("period_s", m.period_s());
  r.add("hysteresis_measured_rad", m.hysteresis_measured_rad());
  r.add("time_high_s", m.time_high_s());
  r.add("time_low_s", m.time_low_s());
  r.add("bias_torque", m.bias_torque());
  r.add("elapsed_s", m.elapsed_s());
  r.add("time_limit_s", m.time_limit_s());
  r.add("reason", m.reason());
}

void fields(const msg::GainsProposal& m, Row& r) {
  r.add("vehicle_id", m.vehicle_id());
  r.add("proposal_id", m.proposal_id());
  r.add("experiment_id", m.experiment_id());
  r.add("inertia", m.inertia());
  r.add("quadratic_drag", m.quadratic_drag());
  r.add("linear_drag", m.linear_drag());
  r.add("bias_torque", m.bias_torque());
  r.add("omega_rps", m.omega_rps());
  r.add("gains.k_i", m.gains().k_i());
  r.add("gains.k_p", m.gains().k_p());
  r.add("gains.k_d", m.gains().k_d());
  r.add("gains.drag_comp", m.gains().drag_comp());
  r.add("gains.yaw_rate_limit_rps", m.gains().yaw_rate_limit_rps());
  r.add("gains.bias_torque", m.gains().bias_torque());
  r.add("design_frequency_rps", m.design_frequency_rps());
  r.add("predicted_overshoot", m.predicted_overshoot());
  r.add("predicted_first_max_s", m.predicted_first_max_s());
  r.add("predicted_settling_s", m.predicted_settling_s());
  r.add("state", m.state());
  r.add("stamp_ns", m.stamp_ns());
  r.add("method", m.method());
  const std::pair<const char*, const msg::ModelEstimate*> estimates[] = {
      {"paper_df", &m.paper_df()}, {"corrected_df", &m.corrected_df()}, {"refined", &m.refined()}};
  for (const auto& [name, e] : estimates) {
    const std::string p(name);
    r.add(p + ".available", e->available());
    r.add(p + ".inertia", e->inertia().value());
    r.add(p + ".inertia_lower95", e->inertia().lower95());
    r.add(p + ".inertia_upper95", e->inertia().upper95());
    r.add(p + ".quadratic_drag", e->quadratic_drag().value());
    r.add(p + ".quadratic_drag_lower95", e->quadratic_drag().lower95());
    r.add(p + ".quadratic_drag_upper95", e->quadratic_drag().upper95());
    r.add(p + ".linear_drag", e->linear_drag().value());
    r.add(p + ".bias_torque", e->bias_torque().value());
    r.add(p + ".bias_torque_lower95", e->bias_torque().lower95());
    r.add(p + ".bias_torque_upper95", e->bias_torque().upper95());
    r.add(p + ".gains.k_i", e->gains().k_i());
    r.add(p + ".gains.k_p", e->gains().k_p());
    r.add(p + ".gains.k_d", e->gains().k_d());
  }
  r.add("fit.nrmse", m.fit().nrmse());
  r.add("fit.residuals_white", m.fit().residuals_white());
  r.add("fit.effective_samples", m.fit().effective_samples());
  r.add("fit.linear_drag_included", m.fit().linear_drag_included());
  r.add("fit.poor", m.fit().poor());
  const std::pair<const char*, const msg::StepPrediction*> predictions[] = {
      {"predicted_eb", &m.predicted_eb()}, {"predicted_kf", &m.predicted_kf()}};
  for (const auto& [name, p] : predictions) {
    const std::string n(name);
    r.add(n + ".stable", p->stable());
    r.add(n + ".nominal", p->nominal());
    r.add(n + ".overshoot", p->overshoot());
    r.add(n + ".first_max_s", p->first_max_s());
    r.add(n + ".first_max_ratio", p->first_max_ratio());
    r.add(n + ".rise_ratio", p->rise_ratio());
    r.add(n + ".band_available", p->band_available());
    r.add(n + ".first_max_ratio_low", p->first_max_ratio_low());
    r.add(n + ".first_max_ratio_high", p->first_max_ratio_high());
    r.add(n + ".overshoot_low", p->overshoot_low());
    r.add(n + ".overshoot_high", p->overshoot_high());
  }
}

void fields(const msg::ActiveGains& m, Row& r) {
  r.add("vehicle_id", m.vehicle_id());
  r.add("gains.k_i", m.gains().k_i());
  r.add("gains.k_p", m.gains().k_p());
  r.add("gains.k_d", m.gains().k_d());
  r.add("gains.drag_comp", m.gains().drag_comp());
  r.add("gains.yaw_rate_limit_rps", m.gains().yaw_rate_limit_rps());
  r.add("gains.bias_torque", m.gains().bias_torque());
  r.add("source_proposal_id", m.source_proposal_id());
  r.add("since_ns", m.since_ns());
  const msg::StepValidation& v = m.validation();
  r.add("validation.validation_id", v.validation_id());
  r.add("validation.state", v.state());
  r.add("validation.step_rad", v.step_rad());
  r.add("validation.overshoot", v.overshoot().measured());
  r.add("validation.first_max_ratio", v.first_max_ratio().measured());
  r.add("validation.rise_ratio", v.rise_ratio().measured());
  r.add("validation.summary", v.summary());
  r.add("validation.reason", v.reason());
}

void fields(const msg::Command& m, Row& r) {
  r.add("vehicle_id", m.vehicle_id());
  r.add("sender", m.sender());
  r.add("session", m.session());
  r.add("command_id", m.command_id());
  r.add("kind", m.kind());
  r.add("heading_rad", m.heading_rad());
  r.add("rudder_rad", m.rudder_rad());
  r.add("proposal_id", m.proposal_id());
  r.add("estimator", m.estimator());
  r.add("relay_rudder_rad", m.relay_rudder_rad());
  r.add("hysteresis_rad", m.hysteresis_rad());
  r.add("half_periods_required", m.half_periods_required());
  r.add("spread_threshold", m.spread_threshold());
  r.add("time_limit_s", m.time_limit_s());
  r.add("safety_band_rad", m.safety_band_rad());
  r.add("stamp_ns", m.stamp_ns());
}

void fields(const msg::CommandAck& m, Row& r) {
  r.add("vehicle_id", m.vehicle_id());
  r.add("sender", m.sender());
  r.add("session", m.session());
  r.add("command_id", m.command_id());
  r.add("kind", m.kind());
  r.add("result", m.result());
  r.add("reason", m.reason());
  r.add("stamp_ns", m.stamp_ns());
}

void fields(const msg::AgentStatus& m, Row& r) {
  r.add("vehicle_id", m.vehicle_id());
  r.add("stamp_ns", m.stamp_ns());
  r.add("version", m.version());
  r.add("uptime_s", m.uptime_s());
  r.add("loop_period_mean_s", m.loop_period_mean_s());
  r.add("loop_period_jitter_s", m.loop_period_jitter_s());
  r.add("loop_period_max_s", m.loop_period_max_s());
  r.add("overruns", m.overruns());
  r.add("cpu_per_step_mean_s", m.cpu_per_step_mean_s());
  r.add("cpu_per_step_max_s", m.cpu_per_step_max_s());
  r.add("compass_healthy", m.compass_healthy());
  r.add("compass_age_s", m.compass_age_s());
  r.add("simulated", m.simulated());
  r.add("speed_factor", m.speed_factor());
  r.add("ground_stations_seen", m.ground_stations_seen());
  r.add("last_ground_contact_s", m.last_ground_contact_s());
  r.add("commands_received", m.commands_received());
  r.add("commands_rejected", m.commands_rejected());
  r.add("commands_expired", m.commands_expired());
  r.add("commands_duplicate", m.commands_duplicate());
  r.add("commands_dropped", m.commands_dropped());
  r.add("heartbeats_received", m.heartbeats_received());
  r.add("senders_tracked", m.senders_tracked());
  r.add("senders_evicted", m.senders_evicted());
  r.add("commands_refused_sender", m.commands_refused_sender());
  r.add("heartbeats_refused_sender", m.heartbeats_refused_sender());
  r.add("security", m.security());
  r.add("warning", m.warning());
}

void fields(const msg::Heartbeat& m, Row& r) {
  r.add("vehicle_id", m.vehicle_id());
  r.add("sender", m.sender());
  r.add("session", m.session());
  r.add("stamp_ns", m.stamp_ns());
}

void fields(const msg::AgentEvent& m, Row& r) {
  r.add("vehicle_id", m.vehicle_id());
  r.add("stamp_ns", m.stamp_ns());
  r.add("loop_time_s", m.loop_time_s());
  r.add("severity", m.severity());
  r.add("source", m.source());
  r.add("text", m.text());
}

void fields(const msg::ExperimentData& m, Row& r) {
  r.add("vehicle_id", m.vehicle_id());
  r.add("stamp_ns", m.stamp_ns());
  r.add("experiment_id", m.experiment_id());
  r.add("phase", m.phase());
  r.add("reason", m.reason());
  r.add("rudder_max_rad", m.rudder_max_rad());
  r.add("rudder_rate_rps", m.rudder_rate_rps());
  r.add("compass_delay_s", m.compass_delay_s());
  r.add("propeller_n2", m.propeller_n2());
  r.add("relay_rudder_rad", m.relay_rudder_rad());
  r.add("relay_hysteresis_rad", m.relay_hysteresis_rad());
  r.add("reference_rad", m.reference_rad());
  r.add("start_time_s", m.start_time_s());
  r.add("initial_rudder_rad", m.initial_rudder_rad());
  r.add("truncated", m.truncated());
  r.add("measurement_valid", m.measurement_valid());
  r.add("relay_torque", m.relay_torque());
  r.add("hysteresis_measured_rad", m.hysteresis_measured_rad());
  r.add("amplitude_rad", m.amplitude_rad());
  r.add("offset_rad", m.offset_rad());
  r.add("time_high_s", m.time_high_s());
  r.add("time_low_s", m.time_low_s());
  r.add("mean_rate_sq", m.mean_rate_sq());
  r.add("compass_samples", static_cast<std::uint64_t>(m.compass_stamp_s().size()));
  r.add("steps", static_cast<std::uint64_t>(m.step_time_s().size()));
}

void fields(const msg::AgentLimits& m, Row& r) {
  r.add("vehicle_id", m.vehicle_id());
  r.add("stamp_ns", m.stamp_ns());
  r.add("rudder_max_rad", m.rudder_max_rad());
  r.add("safety_band_rad", m.safety_band_rad());
  r.add("relay_default_rad", m.relay_default_rad());
  r.add("relay_min_rad", m.relay_min_rad());
  r.add("relay_max_rad", m.relay_max_rad());
  r.add("hysteresis_default_rad", m.hysteresis_default_rad());
  r.add("hysteresis_min_rad", m.hysteresis_min_rad());
  r.add("hysteresis_max_rad", m.hysteresis_max_rad());
  r.add("half_periods_default", m.half_periods_default());
  r.add("half_periods_min", m.half_periods_min());
  r.add("half_periods_max", m.half_periods_max());
  r.add("time_limit_default_s", m.time_limit_default_s());
  r.add("time_limit_min_s", m.time_limit_min_s());
  r.add("time_limit_max_s", m.time_limit_max_s());
  r.add("validation_step_rad", m.validation_step_rad());
  r.add("ground_link_timeout_s", m.ground_link_timeout_s());
  r.add("manual_link_loss", m.manual_link_loss());
  r.add("heading_hold_link_loss", m.heading_hold_link_loss());
  r.add("control_rate_hz", m.control_rate_hz());
  r.add("compass_stale_s", m.compass_stale_s());
  r.add("command_max_age_s", m.command_max_age_s());
  r.add("telemetry_rate_hz", m.telemetry_rate_hz());
}

std::string_view topic_of(transport::MessageType type) {
  return with_type(type, []<typename T>() { return transport::MessageTraits<T>::kTopic; });
}

void export_columns(Row& row, std::uint64_t log_time_ns, double t_s, const std::string& source,
                    const std::string& file) {
  row.add("log_time_ns", log_time_ns);
  row.add("t_s", t_s);
  row.add("recorded_by", source);
  row.add("file", file);
}

std::vector<std::string> csv_header(transport::MessageType type, bool degrees) {
  return with_type(type, [degrees]<typename T>() {
    Row row(degrees);
    export_columns(row, 0, 0.0, "", "");
    fields(T{}, row);
    return row.names();
  });
}

std::optional<transport::MessageType> channel_type(
    const mcap::Channel& channel, const std::map<std::uint16_t, mcap::Schema>& schemas) {
  if (channel.message_encoding != "cdr") return std::nullopt;
  const auto schema = schemas.find(channel.schema_id);
  if (schema == schemas.end()) return std::nullopt;
  for (const transport::MessageType type : kAllTypes) {
    if (channel.topic == topic_of(type) && schema->second.name == transport::type_name(type)) {
      return type;
    }
  }
  return std::nullopt;
}

std::string csv_quote(const std::string& field) {
  std::string out = "\"";
  for (const char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

std::string undecodable(const mcap::Channel& channel, const mcap::Message& message) {
  return channel.topic + " message " + std::to_string(message.sequence) + " at log time " +
         std::to_string(message.log_time) + " ns (" + utc_time(message.log_time) + ", " +
         std::to_string(message.data.size()) + " bytes): cannot decode, skipped";
}

}  // namespace helmtune::log
