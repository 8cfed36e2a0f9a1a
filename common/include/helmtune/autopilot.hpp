// The autopilot: the paper's Fig. 2 as one object stepped at the control rate. It owns the
// yaw-rate estimator, the I-PD heading controller, the relay and the self-oscillation
// monitor, and switches between them bumplessly. On a converged experiment it identifies
// the model and designs gains, then returns to heading hold on its *current* gains and
// offers the result as a proposal: new gains are used only when apply_gains() is called.
// No clock and no I/O: time and the compass sample are passed in.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "helmtune/compass.hpp"
#include "helmtune/design.hpp"
#include "helmtune/estimators.hpp"
#include "helmtune/experiment_record.hpp"
#include "helmtune/heading_controller.hpp"
#include "helmtune/identification.hpp"
#include "helmtune/oscillation_monitor.hpp"
#include "helmtune/relay.hpp"

namespace helmtune {

enum class Mode { kIdle, kManual, kHeadingHold, kSelfOscillation, kFailsafe };
enum class EstimatorKind { kEulerBackward, kKalman };

const char* to_string(Mode mode);
const char* to_string(EstimatorKind kind);

struct ExperimentParams {
  double relay_rudder_rad = 0.436;  // relay output as a rudder angle (25 deg); C = n^2 delta
  double hysteresis_rad = 0.175;    // x_a (10 deg)
  MonitorConfig monitor;

  void validate(double rudder_max_rad) const;  // throws std::invalid_argument
};

struct AutopilotConfig {
  double propeller_n2 = 36.0;          // n^2 [V]
  double rudder_max_rad = 0.611;       // 35 deg
  double rudder_rate_rps = 0.6981317;  // servo slew limit (40 deg/s), for the experiment record
  double compass_delay_s = 0.0;        // compass latency, for the experiment record
  double compass_rate_hz = 2.0;        // compass sample rate, for the expected oscillation
  double compass_stale_s = 2.0;        // older than this: failsafe
  double max_step_s = 0.5;             // dt between steps is clamped to [0, max_step_s]
  EstimatorKind estimator = EstimatorKind::kKalman;
  double compass_noise_std_rad = 0.0087;
  double torque_noise_std = 3.0;                  // KF process noise: unmodelled torque [V rad]
  YawModel prior_model{285.5, 1140.0, 0.0, 0.0};  // for the KF until gains are approved
  HeadingGains initial_gains;                     // used until an approval
  ExperimentParams experiment;                    // defaults for start_experiment()
  DesignOptions design;

  void validate() const;  // throws std::invalid_argument naming the field
};

struct Proposal {
  std::uint32_t experiment_id = 0;
  OscillationMeasurement measurement;
  IdentifiedParameters identified;
  HeadingGains gains;
  double design_omega_rps = 0.0;
  StepMetrics predicted;  // of G_m
};

struct AutopilotEvent {
  enum class Severity { kInfo, kWarning, kError };
  Severity severity = Severity::kInfo;
  double time_s = 0.0;
  std::string text;
};

struct AutopilotTelemetry {
  double time_s = 0.0;
  Mode mode = Mode::kIdle;
  double heading_rad = 0.0;  // estimate [0, 2 pi)
  double reference_rad = 0.0;
  double heading_error_rad = 0.0;
  double yaw_rate_rps = 0.0;
  double rudder_cmd_rad = 0.0;
  int relay_state = 0;  // +1 / -1, 0 when off
  double relay_input_rad = 0.0;
  EstimatorKind estimator = EstimatorKind::kKalman;
  double compass_age_s = 0.0;  // infinite before the first sample
  bool compass_valid = false;
};

class Autopilot {
 public:
  explicit Autopilot(const AutopilotConfig& config);

  // One control step at `now_s` with the latest compass sample (new when its seq changed).
  // dt is the time since the previous step clamped to [0, max_step_s]: a clock that stalls
  // or steps back gives a zero step, never a skipped one. Returns the rudder command [rad].
  // A non-finite estimate, reference or rudder puts the autopilot in FAILSAFE (rudder
  // centred). Never throws.
  double step(double now_s, const CompassSample& latest);

  // The safe stop: IDLE with the rudder centred, at once and whatever the clocks say.
  // Returns the rudder command, 0; the telemetry says so.
  double safe_stop(const std::string& why);

  // Commands. Each either applies completely and returns an empty string, or changes
  // nothing and returns the reason it was refused.
  std::string set_heading(double reference_rad);  // enters heading hold
  // Also refused, with the numbers, when it cannot work: a hysteresis below 3 x the compass
  // noise, an oscillation the active model expects at or beyond the safety band, or a relay
  // torque C whose margin over the model's |bias| is below monitor.max_bias_fraction.
  std::string start_experiment(const ExperimentParams& params);
  std::string abort_experiment(const std::string& why);
  // Ends the running experiment as converged now, on the half-periods so far (e.g. because a
  // refined fit of the record is already tight enough): identification and proposal as on
  // convergence; `why` is logged.
  std::string conclude_experiment(const std::string& why);
  std::string set_idle();
  std::string set_manual(double rudder_rad);
  std::string set_estimator(EstimatorKind kind);
  // The propeller's n^2 [V] as measured now (eq. 1: torque = n^2 delta). A change of more
  // than 5 % during an experiment aborts it: the relay torque C it measures with would be
  // wrong. A value that is not finite and > 0 is refused and changes nothing.
  std::string set_propeller_n2(double propeller_n2);
  // The rudder angle the actuator reports now, if it does: recorded with the next step of an
  // experiment instead of the servo model's angle. Non-finite values are ignored.
  void report_rudder(double rudder_rad);
  // Switches to the given gains bumplessly and the KF to the model they came from.
  std::string apply_gains(const HeadingGains& gains, const YawModel& model);

  // Set once when an experiment converges and designs gains; cleared by take_proposal().
  std::optional<Proposal> take_proposal();
  // Events since the last call (mode changes, failures, warnings).
  std::vector<AutopilotEvent> take_events();

  Mode mode() const { return mode_; }
  double reference_rad() const { return reference_rad_; }  // as set, [0, 2 pi)
  // What the last step() did: one consistent snapshot (a command takes effect at the next).
  const AutopilotTelemetry& telemetry() const { return telemetry_; }
  const MonitorProgress& experiment_progress() const { return monitor_.progress(); }
  OscillationMeasurement experiment_measurement() const { return monitor_.measurement(); }
  std::uint32_t experiment_id() const { return experiment_id_; }
  const ExperimentParams& experiment_params() const { return experiment_; }
  // What the active model predicts for these params on this loop (compass and servo lags
  // included); an error when it predicts no steady oscillation.
  Result<PredictedOscillation> expected_oscillation(const ExperimentParams& params) const;
  // The prediction the running (or last) experiment started with, if there was one.
  const std::optional<PredictedOscillation>& experiment_expectation() const { return expectation_; }
  // The last experiment's compass samples and applied rudder, for the refined identification.
  const ExperimentRecord& experiment_record() const { return record_; }
  ActuatorModel actuator_model() const;
  // True on the step where the monitor recorded a half-period or changed phase.
  bool experiment_progressed() const { return experiment_progressed_; }
  const HeadingGains& active_gains() const { return controller_.gains(); }
  const YawModel& active_model() const { return active_model_; }
  const AutopilotConfig& config() const { return config_; }
  bool compass_healthy() const;

 private:
  void change_mode(Mode mode, const std::string& why,
                   AutopilotEvent::Severity severity = AutopilotEvent::Severity::kInfo);
  void finish_experiment();
  void event(AutopilotEvent::Severity severity, std::string text);
  void failsafe(const std::string& why);
  void update_telemetry(const HeadingEstimate& est);
  double relay_step(double heading_rad, double dt_s, bool new_sample);

  AutopilotConfig config_;
  Mode mode_ = Mode::kIdle;
  EstimatorKind estimator_kind_;
  EulerBackwardEstimator eb_;
  KalmanYawEstimator kf_;
  HeadingController controller_;
  YawModel active_model_;
  OscillationMonitor monitor_;
  std::unique_ptr<Relay> relay_;
  ExperimentParams experiment_;
  std::uint32_t experiment_id_ = 0;
  std::optional<PredictedOscillation> expectation_;
  bool experiment_progressed_ = false;
  ExperimentRecord record_;
  double reported_rudder_rad_ = std::numeric_limits<double>::quiet_NaN();

  double now_s_ = 0.0;
  bool started_ = false;
  std::uint64_t last_seq_ = 0;
  double last_compass_stamp_s_ = 0.0;
  double last_compass_heading_rad_ = 0.0;
  bool have_compass_ = false;
  double reference_rad_ = 0.0;
  double rudder_rad_ = 0.0;
  double manual_rudder_rad_ = 0.0;

  AutopilotTelemetry telemetry_;
  std::optional<Proposal> proposal_;
  std::vector<AutopilotEvent> events_;
};

}  // namespace helmtune
