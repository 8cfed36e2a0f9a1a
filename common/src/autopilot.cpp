#include "helmtune/autopilot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "helmtune/angles.hpp"
#include "helmtune/text.hpp"

namespace helmtune {
namespace {

std::string format_deg(double rad) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << rad_to_deg(rad) << " deg";
  return s.str();
}

}  // namespace

const char* to_string(Mode mode) {
  switch (mode) {
    case Mode::kIdle:
      return "IDLE";
    case Mode::kManual:
      return "MANUAL";
    case Mode::kHeadingHold:
      return "HEADING_HOLD";
    case Mode::kSelfOscillation:
      return "SELF_OSCILLATION";
    case Mode::kFailsafe:
      return "FAILSAFE";
  }
  return "?";
}

const char* to_string(EstimatorKind kind) { return kind == EstimatorKind::kKalman ? "KF" : "EB"; }

void ExperimentParams::validate(double rudder_max_rad) const {
  auto fail = [](const char* name, double v_deg, const std::string& allowed) {
    std::ostringstream msg;
    msg << "experiment: " << name << " must be " << allowed << ", got " << v_deg << " deg";
    throw std::invalid_argument(msg.str());
  };
  if (!(relay_rudder_rad > 0.0 && relay_rudder_rad <= rudder_max_rad)) {
    fail("relay_rudder", rad_to_deg(relay_rudder_rad),
         "in (0, " + format_deg(rudder_max_rad) + "] (the rudder limit)");
  }
  if (!(hysteresis_rad > 0.0 && hysteresis_rad < monitor.safety_band_rad)) {
    fail("hysteresis", rad_to_deg(hysteresis_rad),
         "in (0, " + format_deg(monitor.safety_band_rad) + ") (the safety band)");
  }
  monitor.validate();
}

void AutopilotConfig::validate() const {
  auto fail = [](const char* name, double v, const char* allowed) {
    std::ostringstream msg;
    msg << "autopilot: " << name << " must be " << allowed << ", got " << v;
    throw std::invalid_argument(msg.str());
  };
  if (!(std::isfinite(propeller_n2) && propeller_n2 > 0.0))
    fail("propeller_n2", propeller_n2, "> 0");
  if (!(rudder_max_rad > 0.0 && rudder_max_rad < kPi / 2)) {
    fail("rudder_max_rad", rudder_max_rad, "in (0, pi/2)");
  }
  if (!(compass_stale_s > 0.0 && compass_stale_s <= 60.0)) {
    fail("compass_stale_s", compass_stale_s, "in (0, 60]");
  }
  if (!(max_step_s > 0.0 && max_step_s <= 10.0)) fail("max_step_s", max_step_s, "in (0, 10]");
  if (!(std::isfinite(rudder_rate_rps) && rudder_rate_rps > 0.0)) {
    fail("rudder_rate_rps", rudder_rate_rps, "finite and > 0");
  }
  if (!(compass_delay_s >= 0.0 && compass_delay_s <= 5.0)) {
    fail("compass_delay_s", compass_delay_s, "in [0, 5]");
  }
  if (!(compass_rate_hz > 0.0 && compass_rate_hz <= 1000.0)) {
    fail("compass_rate_hz", compass_rate_hz, "in (0, 1000]");
  }
  prior_model.validate();
  initial_gains.validate();
  experiment.validate(rudder_max_rad);
  KalmanConfig{prior_model, compass_noise_std_rad, torque_noise_std, 0.1}.validate();
}

Autopilot::Autopilot(const AutopilotConfig& config)
    : config_(config),
      estimator_kind_(config.estimator),
      kf_(KalmanConfig{config.prior_model, config.compass_noise_std_rad, config.torque_noise_std,
                       0.1}),
      controller_(config.propeller_n2, config.rudder_max_rad),
      active_model_(config.prior_model),
      monitor_(config.experiment.monitor),
      experiment_(config.experiment) {
  config_.validate();
  controller_.set_gains(config_.initial_gains);
  telemetry_.estimator = estimator_kind_;
  telemetry_.compass_age_s = std::numeric_limits<double>::infinity();
}

bool Autopilot::compass_healthy() const {
  return have_compass_ && now_s_ - last_compass_stamp_s_ <= config_.compass_stale_s;
}

double Autopilot::step(double now_s, const CompassSample& latest) {
  experiment_progressed_ = false;
  double dt = 0.0;
  if (std::isfinite(now_s)) {
    if (started_) dt = std::clamp(now_s - now_s_, 0.0, config_.max_step_s);
    if (!started_ || now_s > now_s_) now_s_ = now_s;
    started_ = true;
  }

  const CompassSample* fresh = nullptr;
  if (latest.seq != 0 && latest.seq != last_seq_ && std::isfinite(latest.heading_rad) &&
      std::isfinite(latest.stamp_s)) {
    fresh = &latest;
    last_seq_ = latest.seq;
    last_compass_stamp_s_ = latest.stamp_s;
    last_compass_heading_rad_ = latest.heading_rad;
    have_compass_ = true;
  }
  // Both estimators run all the time so that switching between them is bumpless.
  const double applied_torque = config_.propeller_n2 * rudder_rad_;
  eb_.update(fresh, applied_torque, dt);
  kf_.update(fresh, applied_torque, dt);
  const HeadingEstimate& est =
      estimator_kind_ == EstimatorKind::kKalman ? kf_.estimate() : eb_.estimate();

  if ((mode_ == Mode::kHeadingHold || mode_ == Mode::kSelfOscillation) && !compass_healthy()) {
    std::ostringstream why;
    why << "compass stale for more than " << config_.compass_stale_s << " s";
    failsafe(why.str());
  }
  const bool closed_loop = mode_ == Mode::kHeadingHold || mode_ == Mode::kSelfOscillation;
  if (closed_loop && !(std::isfinite(est.heading_rad) && std::isfinite(est.yaw_rate_rps))) {
    failsafe(std::string("non-finite ") + to_string(estimator_kind_) + " estimate (heading " +
             std::to_string(est.heading_rad) + " rad, yaw rate " +
             std::to_string(est.yaw_rate_rps) + " rad/s)");
  } else if (closed_loop && !std::isfinite(reference_rad_)) {
    failsafe("non-finite heading reference");
  }

  double rudder = 0.0;
  switch (mode_) {
    case Mode::kIdle:
    case Mode::kFailsafe:
      rudder = 0.0;
      break;
    case Mode::kManual:
      rudder = manual_rudder_rad_;
      break;
    case Mode::kHeadingHold:
      rudder = controller_.update(reference_rad_, est.heading_rad, est.yaw_rate_rps, dt);
      break;
    case Mode::kSelfOscillation:
      rudder = relay_step(last_compass_heading_rad_, dt, fresh != nullptr);
      break;
  }
  if (!std::isfinite(rudder)) {
    failsafe(std::string("non-finite rudder command in ") + to_string(mode_));
    rudder = 0.0;
  }
  rudder_rad_ = std::clamp(rudder, -config_.rudder_max_rad, config_.rudder_max_rad);
  // An estimator that has gone non-finite starts again from the next compass sample.
  if (!std::isfinite(kf_.estimate().yaw_rate_rps) || !std::isfinite(kf_.estimate().heading_rad)) {
    kf_.reset();
  }
  if (!std::isfinite(eb_.estimate().yaw_rate_rps)) eb_.reset();

  update_telemetry(est);
  return rudder_rad_;
}

void Autopilot::update_telemetry(const HeadingEstimate& est) {
  AutopilotTelemetry& t = telemetry_;
  t.time_s = now_s_;
  t.mode = mode_;
  t.heading_rad = est.heading_rad;
  t.reference_rad = reference_rad_;
  t.heading_error_rad = est.valid && std::isfinite(est.heading_rad)
                            ? heading_error(reference_rad_, est.heading_rad)
                            : 0.0;
  t.yaw_rate_rps = est.yaw_rate_rps;
  t.rudder_cmd_rad = rudder_rad_;
  t.relay_state = mode_ == Mode::kSelfOscillation && relay_ ? relay_->state() : 0;
  t.relay_input_rad = mode_ == Mode::kSelfOscillation
                          ? heading_error(reference_rad_, last_compass_heading_rad_)
                          : 0.0;
  t.estimator = estimator_kind_;
  t.compass_valid = have_compass_;
  t.compass_age_s =
      have_compass_ ? now_s_ - last_compass_stamp_s_ : std::numeric_limits<double>::infinity();
}

double Autopilot::safe_stop(const std::string& why) {
  experiment_progressed_ = false;
  if (mode_ == Mode::kSelfOscillation) {
    monitor_.abort(MonitorFailure::kAborted, "aborted: " + why);
    experiment_progressed_ = true;
  }
  change_mode(Mode::kIdle, why + ": rudder centred");
  rudder_rad_ = 0.0;
  update_telemetry(estimator_kind_ == EstimatorKind::kKalman ? kf_.estimate() : eb_.estimate());
  return rudder_rad_;
}

void Autopilot::failsafe(const std::string& why) {
  if (mode_ == Mode::kSelfOscillation) {
    monitor_.abort(MonitorFailure::kAborted, "aborted: " + why);
    experiment_progressed_ = true;
  }
  change_mode(Mode::kFailsafe, why + ": rudder centred", AutopilotEvent::Severity::kError);
}

ActuatorModel Autopilot::actuator_model() const {
  return {config_.rudder_max_rad, config_.rudder_rate_rps, config_.compass_delay_s};
}

void Autopilot::report_rudder(double rudder_rad) {
  if (std::isfinite(rudder_rad)) reported_rudder_rad_ = rudder_rad;
}

double Autopilot::relay_step(double heading_rad, double dt_s, bool new_sample) {
  const double e = heading_error(reference_rad_, heading_rad);
  const double out = relay_->update(e);
  if (new_sample) record_.add_compass(last_compass_stamp_s_, heading_rad);
  experiment_progressed_ = monitor_.update(e, relay_->state(), dt_s, new_sample);
  switch (monitor_.progress().phase) {
    case MonitorPhase::kConverged:
      finish_experiment();
      return rudder_rad_;
    case MonitorPhase::kFailed: {
      const MonitorProgress& p = monitor_.progress();
      std::ostringstream msg;
      msg << "experiment " << experiment_id_ << " gave up: " << p.reason;
      event(AutopilotEvent::Severity::kWarning, msg.str());
      change_mode(Mode::kHeadingHold, "experiment ended");
      return controller_.status().rudder_rad;
    }
    default:
      record_.add_step(now_s_, out, config_.propeller_n2, reported_rudder_rad_);
      reported_rudder_rad_ = std::numeric_limits<double>::quiet_NaN();
      return out;
  }
}

void Autopilot::finish_experiment() {
  experiment_progressed_ = true;
  const OscillationMeasurement m = monitor_.measurement();
  const Result<IdentifiedParameters> id = identify(m);
  Result<HeadingGains> gains =
      id.ok() ? design_gains(*id, config_.design) : Result<HeadingGains>(Error{id.error()});
  if (!gains.ok()) {
    monitor_.abort(MonitorFailure::kInconsistent, gains.error());
    event(AutopilotEvent::Severity::kWarning,
          "experiment " + std::to_string(experiment_id_) + " failed: " + gains.error());
    change_mode(Mode::kHeadingHold, "experiment ended");
    return;
  }
  Proposal p;
  p.experiment_id = experiment_id_;
  p.measurement = m;
  p.identified = *id;
  p.gains = *gains;
  p.design_omega_rps = config_.design.omega_rps;
  p.predicted = model_step_response(DesiredModel::bessel3(config_.design.omega_rps)).metrics;
  proposal_ = p;
  std::ostringstream msg;
  msg.precision(4);
  msg << "experiment " << experiment_id_ << " converged: I_r=" << id->inertia
      << " k_rr=" << id->quadratic_drag << " tau*=" << id->bias_torque
      << "; gains proposed, waiting for approval";
  event(AutopilotEvent::Severity::kInfo, msg.str());
  change_mode(Mode::kHeadingHold, "experiment converged; holding on the current gains");
}

void Autopilot::change_mode(Mode mode, const std::string& why, AutopilotEvent::Severity sev) {
  if (mode == Mode::kHeadingHold && mode_ != Mode::kHeadingHold) {
    const HeadingEstimate& est =
        estimator_kind_ == EstimatorKind::kKalman ? kf_.estimate() : eb_.estimate();
    controller_.reset(rudder_rad_, est.heading_rad, est.yaw_rate_rps);
  }
  if (mode != mode_) {
    event(sev, std::string(to_string(mode_)) + " -> " + to_string(mode) + ": " + why);
  }
  mode_ = mode;
}

void Autopilot::event(AutopilotEvent::Severity severity, std::string text) {
  events_.push_back({severity, now_s_, std::move(text)});
}

std::string Autopilot::set_heading(double reference_rad) {
  if (!std::isfinite(reference_rad)) return "heading reference is not a finite number";
  if (mode_ == Mode::kSelfOscillation) return "an experiment is running; abort it first";
  if (!compass_healthy()) return "no fresh compass heading: cannot hold a heading";
  reference_rad_ = wrap_2pi(reference_rad);
  change_mode(Mode::kHeadingHold, "heading " + format_deg(reference_rad_));
  return {};
}

std::string Autopilot::start_experiment(const ExperimentParams& params) {
  if (mode_ == Mode::kSelfOscillation) return "an experiment is already running";
  if (mode_ == Mode::kFailsafe) return "in failsafe: hold a heading first";
  if (!compass_healthy()) return "no fresh compass heading: cannot run an experiment";
  // Everything is checked and built before anything changes: a refusal leaves the last
  // experiment's record as it was.
  std::optional<OscillationMonitor> monitor;
  std::unique_ptr<Relay> relay;
  try {
    params.validate(config_.rudder_max_rad);
    monitor.emplace(params.monitor);
    relay = std::make_unique<Relay>(params.relay_rudder_rad, params.hysteresis_rad);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  const double torque = config_.propeller_n2 * params.relay_rudder_rad;  // C
  if (params.hysteresis_rad < 3.0 * config_.compass_noise_std_rad) {
    return "hysteresis " + format_deg(params.hysteresis_rad) +
           " is below 3 x the compass noise standard deviation (3 x " +
           fixed(rad_to_deg(config_.compass_noise_std_rad), 2) +
           " deg = " + format_deg(3.0 * config_.compass_noise_std_rad) +
           "): noise alone would switch the relay";
  }
  const double bias = std::abs(active_model_.bias_torque);
  const double fraction = params.monitor.max_bias_fraction;
  if (bias >= fraction * torque) {
    const double needed_rad = bias / (fraction * config_.propeller_n2);
    return "relay torque C = " + fixed(torque, 2) + " V rad (relay " +
           format_deg(params.relay_rudder_rad) + " x n^2 " + fixed(config_.propeller_n2, 1) +
           " V) is not above the active model's bias torque |tau*| = " + fixed(bias, 2) +
           " V rad with margin: |tau*| must be below " + fixed(100.0 * fraction, 0) + " % of C; " +
           (needed_rad < config_.rudder_max_rad
                ? "use a relay above " + format_deg(needed_rad)
                : "no relay within the rudder limit of " + format_deg(config_.rudder_max_rad) +
                      " has it");
  }
  const Result<PredictedOscillation> expected = expected_oscillation(params);
  if (expected.ok() && expected->amplitude_rad >= params.monitor.safety_band_rad) {
    return "expected oscillation amplitude X_m = " + format_deg(expected->amplitude_rad) +
           " (describing function of the active model I_r " + fixed(active_model_.inertia, 1) +
           ", k_rr " + fixed(active_model_.quadratic_drag, 1) + " with relay " +
           format_deg(params.relay_rudder_rad) + ", x_a " + format_deg(params.hysteresis_rad) +
           ") is at or above the safety band of " + format_deg(params.monitor.safety_band_rad);
  }
  const double reference =
      mode_ == Mode::kHeadingHold ? reference_rad_ : wrap_2pi(last_compass_heading_rad_);
  const double e = heading_error(reference, last_compass_heading_rad_);
  if (std::abs(e) > 0.5 * params.monitor.safety_band_rad) {
    return "heading error " + format_deg(e) + " is more than half the safety band of +-" +
           format_deg(params.monitor.safety_band_rad) + ": let the heading settle first";
  }
  monitor_ = std::move(*monitor);
  relay_ = std::move(relay);
  experiment_ = params;
  reference_rad_ = reference;
  relay_->reset(e);
  record_.start(now_s_, reference_rad_, rudder_rad_, actuator_model());
  expectation_.reset();
  if (expected.ok()) expectation_ = *expected;
  monitor_.start(torque, e, relay_->state(), expected.ok() ? expected->half_period_s : 0.0);
  ++experiment_id_;
  experiment_progressed_ = true;
  change_mode(Mode::kSelfOscillation, "experiment " + std::to_string(experiment_id_) + " about " +
                                          format_deg(reference_rad_));
  if (!expected.ok()) {
    event(AutopilotEvent::Severity::kWarning, expected.error() +
                                                  ": the no-switch check of experiment " +
                                                  std::to_string(experiment_id_) + " is off");
  }
  return {};
}

Result<PredictedOscillation> Autopilot::expected_oscillation(const ExperimentParams& params) const {
  // The loop lags by the compass latency, half a compass sample (the switch lands on the
  // first sample past x_a) and half the servo's slew from -relay to +relay (the delay of its
  // trapezoid's first harmonic).
  const double delay_s = config_.compass_delay_s + 0.5 / config_.compass_rate_hz +
                         params.relay_rudder_rad / config_.rudder_rate_rps;
  return predict_oscillation(active_model_, config_.propeller_n2 * params.relay_rudder_rad,
                             params.hysteresis_rad, delay_s);
}

std::string Autopilot::abort_experiment(const std::string& why) {
  if (mode_ != Mode::kSelfOscillation) return "no experiment is running";
  monitor_.abort(MonitorFailure::kAborted, "aborted: " + why);
  experiment_progressed_ = true;
  change_mode(Mode::kHeadingHold, "experiment aborted: " + why, AutopilotEvent::Severity::kWarning);
  return {};
}

std::string Autopilot::conclude_experiment(const std::string& why) {
  if (mode_ != Mode::kSelfOscillation) return "no experiment is running";
  if (!monitor_.conclude()) return "the experiment has not oscillated both ways yet";
  event(AutopilotEvent::Severity::kInfo,
        "experiment " + std::to_string(experiment_id_) + " ended early: " + why);
  finish_experiment();
  return {};
}

std::string Autopilot::set_idle() {
  if (mode_ == Mode::kSelfOscillation) {
    monitor_.abort(MonitorFailure::kAborted, "aborted: idle commanded");
    experiment_progressed_ = true;
  }
  change_mode(Mode::kIdle, "rudder centred");
  return {};
}

std::string Autopilot::set_manual(double rudder_rad) {
  if (!std::isfinite(rudder_rad)) return "manual rudder is not a finite number";
  if (std::abs(rudder_rad) > config_.rudder_max_rad) {
    return "manual rudder " + format_deg(rudder_rad) + " is beyond the limit of +-" +
           format_deg(config_.rudder_max_rad);
  }
  if (mode_ == Mode::kSelfOscillation) {
    monitor_.abort(MonitorFailure::kAborted, "aborted: manual rudder commanded");
    experiment_progressed_ = true;
  }
  manual_rudder_rad_ = rudder_rad;
  change_mode(Mode::kManual, "rudder " + format_deg(rudder_rad));
  return {};
}

std::string Autopilot::set_estimator(EstimatorKind kind) {
  if (kind == estimator_kind_) return {};
  estimator_kind_ = kind;
  if (mode_ == Mode::kHeadingHold) {
    const HeadingEstimate& est = kind == EstimatorKind::kKalman ? kf_.estimate() : eb_.estimate();
    controller_.reset(rudder_rad_, est.heading_rad, est.yaw_rate_rps);
  }
  event(AutopilotEvent::Severity::kInfo, std::string("estimator ") + to_string(kind));
  return {};
}

std::string Autopilot::set_propeller_n2(double propeller_n2) {
  if (!controller_.set_propeller_n2(propeller_n2)) {
    return "propeller n^2 must be finite and > 0, got " + std::to_string(propeller_n2);
  }
  if (propeller_n2 == config_.propeller_n2) return {};
  const double change = std::abs(propeller_n2 / config_.propeller_n2 - 1.0);
  config_.propeller_n2 = propeller_n2;
  if (mode_ == Mode::kSelfOscillation && change > 0.05) {
    abort_experiment("the propeller changed by " + std::to_string(std::lround(100 * change)) +
                     " % during the experiment");
  }
  return {};
}

std::string Autopilot::apply_gains(const HeadingGains& gains, const YawModel& model) {
  if (mode_ == Mode::kSelfOscillation) return "an experiment is running; gains not changed";
  try {
    gains.validate();
    model.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  controller_.set_gains(gains);
  kf_.set_model(model);
  active_model_ = model;
  event(AutopilotEvent::Severity::kInfo, "new gains active");
  return {};
}

std::optional<Proposal> Autopilot::take_proposal() {
  std::optional<Proposal> p;
  p.swap(proposal_);
  return p;
}

std::vector<AutopilotEvent> Autopilot::take_events() {
  std::vector<AutopilotEvent> out;
  out.swap(events_);
  return out;
}

}  // namespace helmtune
