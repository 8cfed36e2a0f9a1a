#include "dds_adapter.hpp"

#include <cstdint>
#include <cstdio>

#include "helmtune/describe/describe.hpp"

namespace helmtune::ground {

namespace {

// The station's enums list the IDL's enumerators in the IDL's order (dds_adapter_test checks
// each against the description), so a known value maps by its number; `unknown` is how the
// station reads a value outside the IDL (a newer agent).
template <typename To, describe::IdlEnum From>
To from_idl(From v, To unknown) {
  return describe::known(v) ? static_cast<To>(static_cast<std::uint32_t>(v)) : unknown;
}

template <describe::IdlEnum To, typename From>
To to_idl(From v) {
  return static_cast<To>(static_cast<std::uint32_t>(v));
}

}  // namespace

Mode from_msg(msg::Mode m) { return from_idl(m, Mode::kFailsafe); }
RelayState from_msg(msg::RelayState s) { return from_idl(s, RelayState::kOff); }
Estimator from_msg(msg::Estimator e) { return from_idl(e, Estimator::kKalman); }
Phase from_msg(msg::IdentificationPhase p) { return from_idl(p, Phase::kFailed); }
ProposalState from_msg(msg::ProposalState s) { return from_idl(s, ProposalState::kSuperseded); }
CommandKind from_msg(msg::CommandKind k) { return from_idl(k, CommandKind::kIdle); }
AckResult from_msg(msg::CommandResult r) { return from_idl(r, AckResult::kRejected); }
EventLevel from_msg(msg::EventSeverity s) { return from_idl(s, EventLevel::kError); }
ModelMethod from_msg(msg::ModelMethod m) { return from_idl(m, ModelMethod::kPaperDf); }
ValidationState from_msg(msg::ValidationState v) { return from_idl(v, ValidationState::kNone); }
msg::ModelMethod to_msg(ModelMethod m) { return to_idl<msg::ModelMethod>(m); }
msg::CommandKind to_msg(CommandKind k) { return to_idl<msg::CommandKind>(k); }
msg::Estimator to_msg(Estimator e) { return to_idl<msg::Estimator>(e); }

Telemetry from_msg(const msg::Telemetry& m) {
  Telemetry t;
  t.loop_time_s = m.loop_time_s();
  t.mode = from_msg(m.mode());
  t.heading_rad = m.heading_rad();
  t.reference_rad = m.reference_rad();
  t.heading_error_rad = m.heading_error_rad();
  t.yaw_rate_rps = m.yaw_rate_rps();
  t.rudder_cmd_rad = m.rudder_cmd_rad();
  t.rudder_max_rad = m.rudder_max_rad();
  t.relay = from_msg(m.relay_state());
  t.relay_input_rad = m.relay_input_rad();
  t.relay_output_rad = m.relay_output_rad();
  t.relay_hysteresis_rad = m.relay_hysteresis_rad();
  t.estimator = from_msg(m.estimator());
  t.compass_age_s = m.compass_age_s();
  t.seq = m.seq();
  return t;
}

Identification from_msg(const msg::IdentificationStatus& m) {
  Identification s;
  s.experiment_id = m.experiment_id();
  s.phase = from_msg(m.phase());
  s.collected = m.half_periods_collected();
  s.required = m.half_periods_required();
  s.spread_amplitude = m.spread_amplitude();
  s.spread_period = m.spread_period();
  s.spread_hysteresis = m.spread_hysteresis();
  s.spread_threshold = m.spread_threshold();
  s.amplitude_rad = m.amplitude_rad();
  s.offset_rad = m.offset_rad();
  s.period_s = m.period_s();
  s.hysteresis_measured_rad = m.hysteresis_measured_rad();
  s.time_high_s = m.time_high_s();
  s.time_low_s = m.time_low_s();
  s.bias_torque = m.bias_torque();
  s.elapsed_s = m.elapsed_s();
  s.time_limit_s = m.time_limit_s();
  s.reason = m.reason();
  return s;
}

Gains from_msg(const msg::GainsSet& m) {
  Gains g;
  g.k_i = m.k_i();
  g.k_p = m.k_p();
  g.k_d = m.k_d();
  g.drag_comp = m.drag_comp();
  g.yaw_rate_limit_rps = m.yaw_rate_limit_rps();
  g.bias_torque = m.bias_torque();
  return g;
}

ParameterEstimate from_msg(const msg::ParameterEstimate& m) {
  return {m.value(), m.std_error(), m.lower95(), m.upper95()};
}

ModelEstimate from_msg(const msg::ModelEstimate& m) {
  ModelEstimate e;
  e.available = m.available();
  e.reason = m.reason();
  e.has_intervals = m.has_intervals();
  e.inertia = from_msg(m.inertia());
  e.quadratic_drag = from_msg(m.quadratic_drag());
  e.linear_drag = from_msg(m.linear_drag());
  e.bias_torque = from_msg(m.bias_torque());
  e.designable = m.designable();
  e.gains = from_msg(m.gains());
  return e;
}

FitQuality from_msg(const msg::FitQuality& m) {
  FitQuality f;
  f.samples = m.samples();
  f.nrmse = m.nrmse();
  f.residuals_white = m.residuals_white();
  f.effective_samples = m.effective_samples();
  f.linear_drag_included = m.linear_drag_included();
  f.poor = m.poor();
  f.iterations = m.iterations();
  f.warning = m.warning();
  return f;
}

StepPrediction from_msg(const msg::StepPrediction& m) {
  StepPrediction s;
  s.stable = m.stable();
  s.nominal = m.nominal();
  s.overshoot = m.overshoot();
  s.first_max_s = m.first_max_s();
  s.settling_s = m.settling_s();
  s.first_max_ratio = m.first_max_ratio();
  s.warning = m.warning();
  s.band_from_intervals = m.band_available() && m.band_from_intervals();
  s.overshoot_low = m.overshoot_low();
  s.overshoot_high = m.overshoot_high();
  return s;
}

Proposal from_msg(const msg::GainsProposal& m) {
  Proposal p;
  p.proposal_id = m.proposal_id();
  p.experiment_id = m.experiment_id();
  p.method = from_msg(m.method());
  p.inertia = m.inertia();
  p.quadratic_drag = m.quadratic_drag();
  p.linear_drag = m.linear_drag();
  p.bias_torque = m.bias_torque();
  p.omega_rps = m.omega_rps();
  p.gains = from_msg(m.gains());
  p.design_frequency_rps = m.design_frequency_rps();
  p.predicted_overshoot = m.predicted_overshoot();
  p.predicted_first_max_s = m.predicted_first_max_s();
  p.predicted_settling_s = m.predicted_settling_s();
  p.state = from_msg(m.state());
  p.estimates[static_cast<std::size_t>(ModelMethod::kPaperDf)] = from_msg(m.paper_df());
  p.estimates[static_cast<std::size_t>(ModelMethod::kCorrectedDf)] = from_msg(m.corrected_df());
  p.estimates[static_cast<std::size_t>(ModelMethod::kRefined)] = from_msg(m.refined());
  p.fit = from_msg(m.fit());
  p.predicted_eb = from_msg(m.predicted_eb());
  p.predicted_kf = from_msg(m.predicted_kf());
  return p;
}

ActiveGains from_msg(const msg::ActiveGains& m) {
  ActiveGains a;
  a.gains = from_msg(m.gains());
  a.source_proposal_id = m.source_proposal_id();
  const msg::StepValidation& v = m.validation();
  a.validation.validation_id = v.validation_id();
  a.validation.state = from_msg(v.state());
  a.validation.step_rad = v.step_rad();
  a.validation.duration_s = v.duration_s();
  a.validation.summary = v.summary();
  a.validation.reason = v.reason();
  return a;
}

Ack from_msg(const msg::CommandAck& m) {
  Ack a;
  a.command_id = m.command_id();
  a.sender = m.sender();
  a.session = m.session();
  a.kind = from_msg(m.kind());
  a.result = from_msg(m.result());
  a.reason = m.reason();
  return a;
}

AgentStatus from_msg(const msg::AgentStatus& m) {
  AgentStatus s;
  s.version = m.version();
  s.uptime_s = m.uptime_s();
  s.compass_healthy = m.compass_healthy();
  s.simulated = m.simulated();
  s.speed_factor = m.speed_factor();
  s.overruns = m.overruns();
  s.commands_dropped = m.commands_dropped();
  s.warning = m.warning();
  for (const msg::DeviceHealth& d : m.devices()) {
    s.devices.push_back(d.name() + ": " + (d.connected() ? "up" : "DOWN") + ", " +
                        std::to_string(d.sentences_ok()) + " ok, " +
                        std::to_string(d.bad_checksum()) + " bad checksum, " +
                        std::to_string(d.unparsable()) + " unparsable, " +
                        std::to_string(d.reconnects()) + " reconnects");
  }
  // The agent's black box, on the same status line.
  const msg::RecorderHealth& rec = m.recorder();
  char mib[32];
  std::snprintf(mib, sizeof mib, "%.1f MiB", static_cast<double>(rec.bytes()) / 1048576.0);
  if (rec.recording()) {
    s.devices.push_back("black box: " + rec.file() + ", " + std::to_string(rec.messages()) +
                        " written, " + std::to_string(rec.dropped()) + " dropped, " + mib);
  } else if (!rec.warning().empty()) {
    s.devices.push_back("black box: NOT RECORDING: " + rec.warning());
  }
  return s;
}

AgentLimits from_msg(const msg::AgentLimits& m) {
  AgentLimits l;
  l.rudder_max_rad = m.rudder_max_rad();
  l.safety_band_rad = m.safety_band_rad();
  l.relay_default_rad = m.relay_default_rad();
  l.relay_min_rad = m.relay_min_rad();
  l.relay_max_rad = m.relay_max_rad();
  l.hysteresis_default_rad = m.hysteresis_default_rad();
  l.hysteresis_min_rad = m.hysteresis_min_rad();
  l.hysteresis_max_rad = m.hysteresis_max_rad();
  l.half_periods_default = m.half_periods_default();
  l.half_periods_min = m.half_periods_min();
  l.half_periods_max = m.half_periods_max();
  l.time_limit_default_s = m.time_limit_default_s();
  l.time_limit_min_s = m.time_limit_min_s();
  l.time_limit_max_s = m.time_limit_max_s();
  l.validation_step_rad = m.validation_step_rad();
  l.ground_link_timeout_s = m.ground_link_timeout_s();
  l.manual_link_loss = m.manual_link_loss();
  l.heading_hold_link_loss = m.heading_hold_link_loss();
  l.control_rate_hz = m.control_rate_hz();
  l.compass_stale_s = m.compass_stale_s();
  l.command_max_age_s = m.command_max_age_s();
  l.telemetry_rate_hz = m.telemetry_rate_hz();
  return l;
}

AgentEvent from_msg(const msg::AgentEvent& m) {
  AgentEvent e;
  e.loop_time_s = m.loop_time_s();
  e.level = from_msg(m.severity());
  e.source = m.source();
  e.text = m.text();
  return e;
}

msg::Heartbeat to_msg(const HeartbeatOut& h, const std::string& sender, std::uint64_t session,
                      std::int64_t stamp_ns) {
  msg::Heartbeat m;
  m.vehicle_id(h.vehicle_id);
  m.sender(sender);
  m.session(session);
  m.stamp_ns(stamp_ns);
  return m;
}

CommandOut from_msg(const msg::Command& m) {
  CommandOut c;
  c.vehicle_id = m.vehicle_id();
  c.command_id = m.command_id();
  c.kind = from_msg(m.kind());
  c.heading_rad = m.heading_rad();
  c.rudder_rad = m.rudder_rad();
  c.proposal_id = m.proposal_id();
  c.estimator = from_msg(m.estimator());
  c.model_method = from_msg(m.model_method());
  c.relay_rudder_rad = m.relay_rudder_rad();
  c.hysteresis_rad = m.hysteresis_rad();
  c.half_periods_required = m.half_periods_required();
  c.time_limit_s = m.time_limit_s();
  return c;
}

msg::Command to_msg(const CommandOut& c, const std::string& sender, std::uint64_t session,
                    std::int64_t stamp_ns) {
  msg::Command m;
  m.vehicle_id(c.vehicle_id);
  m.sender(sender);
  m.session(session);
  m.command_id(c.command_id);
  m.kind(to_msg(c.kind));
  m.heading_rad(c.heading_rad);
  m.rudder_rad(c.rudder_rad);
  m.proposal_id(c.proposal_id);
  m.estimator(to_msg(c.estimator));
  m.model_method(to_msg(c.model_method));
  m.relay_rudder_rad(c.relay_rudder_rad);
  m.hysteresis_rad(c.hysteresis_rad);
  m.half_periods_required(c.half_periods_required);
  m.spread_threshold(0.0);
  m.time_limit_s(c.time_limit_s);
  m.safety_band_rad(0.0);
  m.stamp_ns(stamp_ns);
  return m;
}

}  // namespace helmtune::ground
