#include "dds_adapter.hpp"

#include <algorithm>
#include <cmath>

#include "helmtune/describe/describe.hpp"
#include "helmtune/transport/roles.hpp"

namespace helmtune::agent {

bool from_msg(const msg::Command& in, CommandRequest& out, std::string& error) {
  // Enumerator ranges from the one description of the messages (helmtune/describe).
  if (!describe::known(in.kind())) {
    error = "unknown command kind " + std::to_string(static_cast<std::uint32_t>(in.kind())) + " (" +
            describe::labels<msg::CommandKind>() + ")";
    return false;
  }
  if (in.kind() == msg::CMD_SET_ESTIMATOR && !describe::known(in.estimator())) {
    error = "unknown estimator " + std::to_string(static_cast<std::uint32_t>(in.estimator())) +
            " (EB or KF)";
    return false;
  }
  if (in.kind() == msg::CMD_CHOOSE_MODEL && !describe::known(in.model_method())) {
    error = "unknown model method " +
            std::to_string(static_cast<std::uint32_t>(in.model_method())) +
            " (paper DF, corrected DF or refined)";
    return false;
  }
  if (in.sender().empty()) {
    error = "command without a sender";
    return false;
  }
  if (in.sender().size() > kMaxSenderLength) {
    error = "sender name longer than " + std::to_string(kMaxSenderLength) + " characters";
    return false;
  }
  if (in.session() == 0) {
    error = "command without a session (session 0)";
    return false;
  }
  if (in.command_id() == 0) {
    error = "command_id 0: commands are numbered from 1 in a session";
    return false;
  }
  out.sender = in.sender();
  out.session = in.session();
  out.command_id = in.command_id();
  out.stamp_ns = in.stamp_ns();
  out.kind = static_cast<CommandKind>(in.kind());  // same order as the IDL enum
  out.heading_rad = in.heading_rad();
  out.rudder_rad = in.rudder_rad();
  out.proposal_id = in.proposal_id();
  out.estimator = in.estimator() == msg::ESTIMATOR_KALMAN ? EstimatorKind::kKalman
                                                          : EstimatorKind::kEulerBackward;
  out.model_method = describe::known(in.model_method())
                         ? static_cast<ModelMethod>(in.model_method())  // IDL order
                         : ModelMethod::kRefined;
  out.relay_rudder_rad = in.relay_rudder_rad();
  out.hysteresis_rad = in.hysteresis_rad();
  out.half_periods_required = in.half_periods_required();
  out.spread_threshold = in.spread_threshold();
  out.time_limit_s = in.time_limit_s();
  out.safety_band_rad = in.safety_band_rad();
  return true;
}

msg::CommandAck to_msg(const CommandReply& r, const std::string& vehicle_id,
                       std::int64_t stamp_ns) {
  msg::CommandAck a;
  a.vehicle_id(vehicle_id);
  a.sender(r.sender);
  a.session(r.session);
  a.command_id(r.command_id);
  a.kind(static_cast<msg::CommandKind>(static_cast<std::uint32_t>(r.kind)));
  switch (r.result) {
    case CommandResult::kAccepted:
      a.result(msg::RESULT_ACCEPTED);
      break;
    case CommandResult::kRejected:
      a.result(msg::RESULT_REJECTED);
      break;
    case CommandResult::kExpired:
      a.result(msg::RESULT_EXPIRED);
      break;
  }
  a.reason(r.reason);
  a.stamp_ns(stamp_ns);
  return a;
}

msg::CommandAck rejection_msg(const msg::Command& in, const std::string& reason,
                              std::int64_t stamp_ns) {
  msg::CommandAck a;
  a.vehicle_id(in.vehicle_id());
  a.sender(in.sender());
  a.session(in.session());
  a.command_id(in.command_id());
  const bool known =
      static_cast<std::uint32_t>(in.kind()) <= static_cast<std::uint32_t>(msg::CMD_VALIDATE_STEP);
  a.kind(known ? in.kind() : msg::CMD_IDLE);
  a.result(msg::RESULT_REJECTED);
  a.reason(reason);
  a.stamp_ns(stamp_ns);
  return a;
}

msg::AgentEvent to_msg(const SupervisorEvent& e, const std::string& vehicle_id,
                       std::int64_t stamp_ns) {
  msg::AgentEvent m;
  m.vehicle_id(vehicle_id);
  m.stamp_ns(stamp_ns);
  m.loop_time_s(e.time_s);
  switch (e.severity) {
    case AutopilotEvent::Severity::kInfo:
      m.severity(msg::EVENT_INFO);
      break;
    case AutopilotEvent::Severity::kWarning:
      m.severity(msg::EVENT_WARNING);
      break;
    case AutopilotEvent::Severity::kError:
      m.severity(msg::EVENT_ERROR);
      break;
  }
  m.source(e.source);
  m.text(e.text);
  return m;
}

namespace {

msg::Mode mode_msg(Mode m) {
  switch (m) {
    case Mode::kIdle:
      return msg::MODE_IDLE;
    case Mode::kManual:
      return msg::MODE_MANUAL;
    case Mode::kHeadingHold:
      return msg::MODE_HEADING_HOLD;
    case Mode::kSelfOscillation:
      return msg::MODE_SELF_OSCILLATION;
    case Mode::kFailsafe:
      return msg::MODE_FAILSAFE;
  }
  return msg::MODE_IDLE;
}

msg::IdentificationPhase phase_msg(const MonitorProgress& p) {
  switch (p.phase) {
    case MonitorPhase::kIdle:
      return msg::PHASE_NOT_STARTED;
    case MonitorPhase::kCollecting:
      return msg::PHASE_COLLECTING;
    case MonitorPhase::kConverged:
      return msg::PHASE_IDENTIFIED;
    case MonitorPhase::kFailed:
      return p.failure == MonitorFailure::kAborted ? msg::PHASE_ABORTED : msg::PHASE_FAILED;
  }
  return msg::PHASE_NOT_STARTED;
}

}  // namespace

msg::Telemetry to_msg(const Autopilot& ap, const std::string& vehicle_id, std::int64_t stamp_ns,
                      std::uint32_t seq) {
  const AutopilotTelemetry& t = ap.telemetry();
  msg::Telemetry m;
  m.vehicle_id(vehicle_id);
  m.stamp_ns(stamp_ns);
  m.loop_time_s(t.time_s);
  m.mode(mode_msg(t.mode));
  m.heading_rad(t.heading_rad);
  m.reference_rad(t.reference_rad);
  m.heading_error_rad(t.heading_error_rad);
  m.yaw_rate_rps(t.yaw_rate_rps);
  m.rudder_cmd_rad(t.rudder_cmd_rad);
  m.rudder_max_rad(ap.config().rudder_max_rad);
  m.relay_state(t.relay_state > 0   ? msg::RELAY_HIGH
                : t.relay_state < 0 ? msg::RELAY_LOW
                                    : msg::RELAY_OFF);
  m.relay_input_rad(t.relay_input_rad);
  m.relay_output_rad(ap.experiment_params().relay_rudder_rad);
  m.relay_hysteresis_rad(ap.experiment_params().hysteresis_rad);
  m.estimator(t.estimator == EstimatorKind::kKalman ? msg::ESTIMATOR_KALMAN
                                                    : msg::ESTIMATOR_EULER_BACKWARD);
  m.compass_age_s(std::isfinite(t.compass_age_s) ? t.compass_age_s : -1.0);
  m.seq(seq);
  m.speed_over_ground_mps(-1.0);  // the vehicle's, filled in by the caller
  m.course_over_ground_rad(-1.0);
  return m;
}

msg::IdentificationStatus identification_msg(const Autopilot& ap, const std::string& vehicle_id,
                                             std::int64_t stamp_ns) {
  const MonitorProgress& p = ap.experiment_progress();
  const OscillationMeasurement m = ap.experiment_measurement();
  msg::IdentificationStatus s;
  s.vehicle_id(vehicle_id);
  s.stamp_ns(stamp_ns);
  s.experiment_id(ap.experiment_id());
  s.phase(phase_msg(p));
  s.half_periods_collected(static_cast<std::uint32_t>(p.collected));
  s.half_periods_required(static_cast<std::uint32_t>(p.required));
  s.spread_amplitude(std::isfinite(p.spread_amplitude) ? p.spread_amplitude : -1.0);
  s.spread_period(std::isfinite(p.spread_period) ? p.spread_period : -1.0);
  s.spread_hysteresis(std::isfinite(p.spread_hysteresis) ? p.spread_hysteresis : -1.0);
  s.spread_threshold(p.threshold);
  s.amplitude_rad(m.amplitude_rad);
  s.offset_rad(m.offset_rad);
  s.period_s(m.time_high_s + m.time_low_s);
  s.hysteresis_measured_rad(m.hysteresis_rad);
  s.time_high_s(m.time_high_s);
  s.time_low_s(m.time_low_s);
  // The same tau* a proposal would carry, once the window holds both relay states.
  const Result<IdentifiedParameters> id = identify(m);
  s.bias_torque(id.ok() ? id->bias_torque : 0.0);
  s.elapsed_s(p.elapsed_s);
  s.time_limit_s(p.time_limit_s);
  s.reason(p.reason);
  return s;
}

msg::GainsSet to_msg(const HeadingGains& g) {
  msg::GainsSet s;
  s.k_i(g.k_i);
  s.k_p(g.k_p);
  s.k_d(g.k_d);
  s.drag_comp(g.drag_compensation);
  s.yaw_rate_limit_rps(g.yaw_rate_limit_rps);
  s.bias_torque(g.bias_torque);
  return s;
}

namespace {

msg::ParameterEstimate estimate_msg(const Estimate& e) {
  msg::ParameterEstimate m;
  m.value(e.value);
  m.std_error(e.std_error);
  m.lower95(e.lower95);
  m.upper95(e.upper95);
  return m;
}

msg::ModelEstimate model_msg(const ModelCandidate& c, const CandidateDesign& d) {
  msg::ModelEstimate m;
  m.available(c.available);
  m.reason(c.available ? d.error : c.error);
  m.has_intervals(c.intervals);
  m.inertia(estimate_msg(c.inertia));
  m.quadratic_drag(estimate_msg(c.quadratic_drag));
  m.linear_drag(estimate_msg(c.linear_drag));
  m.bias_torque(estimate_msg(c.bias_torque));
  m.designable(d.available);
  if (d.available) m.gains(to_msg(d.gains));
  return m;
}

msg::StepPrediction prediction_msg(const PredictedStep& p) {
  msg::StepPrediction m;
  m.stable(p.stable);
  m.nominal(p.nominal);
  m.overshoot(p.metrics.overshoot);
  m.first_max_s(p.metrics.first_maximum_s);
  m.settling_s(p.metrics.settling_time_s);
  m.first_max_ratio(p.first_max_ratio);
  m.warning(p.warning);
  m.rise_ratio(p.rise_ratio);
  m.band_available(p.band.available);
  m.band_from_intervals(p.band.from_intervals);
  m.overshoot_low(p.band.overshoot_lo);
  m.overshoot_high(p.band.overshoot_hi);
  m.first_max_ratio_low(p.band.first_max_ratio_lo);
  m.first_max_ratio_high(p.band.first_max_ratio_hi);
  m.rise_ratio_low(p.band.rise_ratio_lo);
  m.rise_ratio_high(p.band.rise_ratio_hi);
  m.band_warning(p.band.warning);
  return m;
}

msg::ValidationFigure figure_msg(const ValidationFigure& f) {
  msg::ValidationFigure m;
  m.measured(f.measured);
  m.predicted(f.predicted);
  m.low(f.lo);
  m.high(f.hi);
  m.inside(f.inside);
  return m;
}

msg::StepValidation validation_msg(const std::optional<ValidationRecord>& v) {
  msg::StepValidation m;
  if (!v) {
    m.state(msg::VALIDATION_NONE);
    return m;
  }
  m.validation_id(v->validation_id);
  switch (v->state) {
    case ValidationState::kRunning:
      m.state(msg::VALIDATION_RUNNING);
      break;
    case ValidationState::kInside:
      m.state(msg::VALIDATION_INSIDE);
      break;
    case ValidationState::kOutside:
      m.state(msg::VALIDATION_OUTSIDE);
      break;
    case ValidationState::kAborted:
      m.state(msg::VALIDATION_ABORTED);
      break;
    case ValidationState::kUnmeasured:
      m.state(msg::VALIDATION_UNMEASURED);
      break;
  }
  m.estimator(v->estimator == EstimatorKind::kKalman ? msg::ESTIMATOR_KALMAN
                                                     : msg::ESTIMATOR_EULER_BACKWARD);
  m.step_rad(v->setup.step_rad);
  m.from_rad(v->setup.from_rad);
  m.duration_s(v->setup.duration_s);
  m.started_loop_s(v->setup.start_s);
  const StepValidationResult& r = v->result;
  m.overshoot(figure_msg(r.overshoot));
  m.first_max_ratio(figure_msg(r.first_max_ratio));
  m.rise_ratio(figure_msg(r.rise_ratio));
  m.first_max_s(r.metrics.first_maximum_s);
  m.rise_time_s(r.metrics.rise_time_s);
  m.summary(r.summary);
  m.reason(v->reason);
  return m;
}

msg::FitQuality fit_msg(const ExperimentTuning& t) {
  msg::FitQuality m;
  m.samples(static_cast<std::uint32_t>(t.quality.samples));
  m.nrmse(t.quality.nrmse);
  m.rms_residual_rad(t.quality.rms_residual_rad);
  m.lag1_autocorrelation(t.quality.lag1_autocorrelation);
  m.residuals_white(t.quality.residuals_white);
  m.effective_samples(t.quality.effective_samples);
  m.linear_drag_included(t.linear_drag_included);
  m.poor(t.fit_poor);
  m.iterations(static_cast<std::uint32_t>(t.fit_iterations));
  m.warning(t.fit_warning);
  return m;
}

}  // namespace

msg::GainsProposal to_msg(const ProposalRecord& r, const std::string& vehicle_id,
                          std::int64_t stamp_ns, EstimatorKind estimator) {
  const ExperimentTuning& t = r.tuning;
  const ModelCandidate& model = r.model();
  const CandidateDesign& design = r.design();
  msg::GainsProposal m;
  m.vehicle_id(vehicle_id);
  m.proposal_id(r.proposal_id);
  m.experiment_id(t.experiment_id);
  m.method(static_cast<msg::ModelMethod>(static_cast<int>(r.method)));  // IDL order
  m.inertia(model.inertia.value);
  m.quadratic_drag(model.quadratic_drag.value);
  m.linear_drag(model.linear_drag.value);
  m.bias_torque(model.bias_torque.value);
  m.omega_rps(t.omega_rps);
  m.gains(to_msg(design.gains));
  m.design_frequency_rps(design.design_omega_rps);
  const PredictedStep& now =
      estimator == EstimatorKind::kKalman ? design.kalman : design.euler_backward;
  m.predicted_overshoot(now.metrics.overshoot);
  m.predicted_first_max_s(now.metrics.first_maximum_s);
  m.predicted_settling_s(now.metrics.settling_time_s);
  switch (r.state) {
    case ProposalState::kPending:
    case ProposalState::kApproving:
      m.state(msg::PROPOSAL_PENDING);
      break;
    case ProposalState::kApproved:
      m.state(msg::PROPOSAL_APPROVED);
      break;
    case ProposalState::kRejected:
      m.state(msg::PROPOSAL_REJECTED);
      break;
    case ProposalState::kSuperseded:
      m.state(msg::PROPOSAL_SUPERSEDED);
      break;
  }
  m.stamp_ns(stamp_ns);
  m.paper_df(model_msg(t.candidate(ModelMethod::kPaperDf), t.design(ModelMethod::kPaperDf)));
  m.corrected_df(
      model_msg(t.candidate(ModelMethod::kCorrectedDf), t.design(ModelMethod::kCorrectedDf)));
  m.refined(model_msg(t.candidate(ModelMethod::kRefined), t.design(ModelMethod::kRefined)));
  m.fit(fit_msg(t));
  m.predicted_eb(prediction_msg(design.euler_backward));
  m.predicted_kf(prediction_msg(design.kalman));
  return m;
}

msg::ActiveGains to_msg(const ActiveGainsRecord& a, const std::string& vehicle_id,
                        std::int64_t since_ns, const std::optional<ValidationRecord>& validation) {
  msg::ActiveGains m;
  m.vehicle_id(vehicle_id);
  m.gains(to_msg(a.gains));
  m.source_proposal_id(a.source_proposal_id);
  m.since_ns(since_ns);
  m.validation(validation_msg(validation));
  return m;
}

msg::AgentLimits to_msg(const AgentLimits& l, const std::string& vehicle_id,
                        std::int64_t stamp_ns) {
  msg::AgentLimits m;
  m.vehicle_id(vehicle_id);
  m.stamp_ns(stamp_ns);
  m.rudder_max_rad(l.rudder_max_rad);
  m.safety_band_rad(l.safety_band_rad);
  m.relay_default_rad(l.relay_default_rad);
  m.relay_min_rad(l.relay_min_rad);
  m.relay_max_rad(l.relay_max_rad);
  m.hysteresis_default_rad(l.hysteresis_default_rad);
  m.hysteresis_min_rad(l.hysteresis_min_rad);
  m.hysteresis_max_rad(l.hysteresis_max_rad);
  m.half_periods_default(static_cast<std::uint32_t>(l.half_periods_default));
  m.half_periods_min(static_cast<std::uint32_t>(l.half_periods_min));
  m.half_periods_max(static_cast<std::uint32_t>(l.half_periods_max));
  m.time_limit_default_s(l.time_limit_default_s);
  m.time_limit_min_s(l.time_limit_min_s);
  m.time_limit_max_s(l.time_limit_max_s);
  m.validation_step_rad(l.validation_step_rad);
  m.ground_link_timeout_s(l.ground_link_timeout_s);
  m.manual_link_loss(to_string(l.manual_link_loss));
  m.heading_hold_link_loss(to_string(l.heading_hold_link_loss));
  m.control_rate_hz(l.control_rate_hz);
  m.compass_stale_s(l.compass_stale_s);
  m.command_max_age_s(l.command_max_age_s);
  m.telemetry_rate_hz(l.telemetry_rate_hz);
  return m;
}

bool experiment_ended(const Autopilot& ap) {
  const MonitorPhase phase = ap.experiment_progress().phase;
  return ap.experiment_id() > 0 &&
         (phase == MonitorPhase::kConverged || phase == MonitorPhase::kFailed);
}

msg::ExperimentData experiment_msg(const Autopilot& ap, const std::string& vehicle_id,
                                   std::int64_t stamp_ns) {
  constexpr std::size_t kMaxSteps = 16384, kMaxCompass = 8192;  // the IDL's bounds
  const ExperimentRecord& rec = ap.experiment_record();
  const MonitorProgress& p = ap.experiment_progress();
  const ExperimentParams& params = ap.experiment_params();
  const OscillationMeasurement m = ap.experiment_measurement();
  msg::ExperimentData d;
  d.vehicle_id(vehicle_id);
  d.stamp_ns(stamp_ns);
  d.experiment_id(ap.experiment_id());
  d.phase(phase_msg(p));
  d.reason(p.reason);
  d.rudder_max_rad(rec.actuator().rudder_max_rad);
  d.rudder_rate_rps(rec.actuator().rudder_rate_rps);
  d.compass_delay_s(rec.actuator().compass_delay_s);
  d.propeller_n2(rec.empty() ? ap.config().propeller_n2 : rec.steps().front().propeller_n2);
  d.relay_rudder_rad(params.relay_rudder_rad);
  d.relay_hysteresis_rad(params.hysteresis_rad);
  d.reference_rad(rec.reference_rad());
  d.start_time_s(rec.start_s());
  d.initial_rudder_rad(rec.initial_rudder_rad());
  // A window that converged and failed only in the design still measured the oscillation.
  d.measurement_valid(p.phase == MonitorPhase::kConverged ||
                      p.failure == MonitorFailure::kInconsistent);
  d.relay_torque(m.relay_torque);
  d.hysteresis_measured_rad(m.hysteresis_rad);
  d.amplitude_rad(m.amplitude_rad);
  d.offset_rad(m.offset_rad);
  d.time_high_s(m.time_high_s);
  d.time_low_s(m.time_low_s);
  d.mean_rate_sq(m.mean_rate_sq);
  const std::size_t nc = std::min(rec.compass().size(), kMaxCompass);
  const std::size_t ns = std::min(rec.steps().size(), kMaxSteps);
  d.truncated(rec.truncated() || nc < rec.compass().size() || ns < rec.steps().size());
  d.compass_stamp_s().reserve(nc);
  d.compass_heading_rad().reserve(nc);
  for (std::size_t i = 0; i < nc; ++i) {
    d.compass_stamp_s().push_back(rec.compass()[i].stamp_s);
    d.compass_heading_rad().push_back(rec.compass()[i].heading_rad);
  }
  for (auto* v :
       {&d.step_time_s(), &d.step_command_rad(), &d.step_applied_rad(), &d.step_propeller_n2()}) {
    v->reserve(ns);
  }
  d.step_applied_reported().reserve(ns);
  for (std::size_t i = 0; i < ns; ++i) {
    const RecordedStep& s = rec.steps()[i];
    d.step_time_s().push_back(s.t_s);
    d.step_command_rad().push_back(s.command_rad);
    d.step_applied_rad().push_back(s.applied_rad);
    d.step_applied_reported().push_back(s.applied_reported);
    d.step_propeller_n2().push_back(s.propeller_n2);
  }
  return d;
}

std::string sender_refusal(const std::string& sender,
                           const std::optional<std::string>& writer_partition) {
  const std::string name = "'" + sender.substr(0, kMaxSenderLength) + "'";
  if (!writer_partition) return "from " + name + " by a writer discovery has not reported";
  const std::optional<std::string> station = transport::partition::station_of(*writer_partition);
  if (!station) {
    return "from " + name + " published in partition '" + *writer_partition + "', not a station's";
  }
  if (*station != sender) return "sent as " + name + " by station '" + *station + "'";
  return {};
}

}  // namespace helmtune::agent
