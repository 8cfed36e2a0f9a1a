// What a self-oscillation experiment applied and measured, kept for the identification:
// the compass samples (stamp, heading), the rudder command issued at each control step, the
// rudder actually applied when the actuator reports it, and n^2 (eq. 1: torque = n^2 delta).
// Together with the actuator and compass models it describes the experiment completely, so
// that an identifier can evaluate the torque really applied (not the ideal relay square
// wave) and refit the model of eq. (1) to the whole record.
//
// Bounded: the capacities are reserved at construction and recording stops (truncated())
// when one is reached, so the control loop never allocates while recording.
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

namespace helmtune {

// The part of the plant between the relay and the heading that the identifier models.
struct ActuatorModel {
  double rudder_max_rad = 0.611;       // servo saturation (35 deg)
  double rudder_rate_rps = 0.6981317;  // servo slew-rate limit (40 deg/s)
  double compass_delay_s = 0.0;        // heading measured at stamp - delay

  void validate() const;  // throws std::invalid_argument naming the field
};

struct RecordedCompass {
  double stamp_s = 0.0;
  double heading_rad = 0.0;  // as delivered, [0, 2 pi)
};

// One control step: `command_rad` is held from `t_s` to the next step.
struct RecordedStep {
  double t_s = 0.0;
  double command_rad = 0.0;
  double applied_rad = 0.0;       // the rudder at t_s: reported, or the servo model's
  bool applied_reported = false;  // true when the actuator reported it
  double propeller_n2 = 0.0;      // n^2 [V] in force during the step
};

class ExperimentRecord {
 public:
  explicit ExperimentRecord(std::size_t max_steps = 16384, std::size_t max_compass = 8192);

  // Clears the record and starts a new one. `rudder_rad` is the rudder at `t_s` (the servo
  // model starts there), `reference_rad` the heading the relay oscillates about.
  void start(double t_s, double reference_rad, double rudder_rad, const ActuatorModel& actuator);
  void add_compass(double stamp_s, double heading_rad);
  // The command issued at t_s. When `applied_rad` is finite it is the actuator's report of
  // the rudder at t_s; otherwise the servo model (rate limit and saturation of the actuator
  // model) gives it from the previous commands. Non-finite t_s, command or n^2 are ignored.
  void add_step(double t_s, double command_rad, double propeller_n2,
                double applied_rad = std::numeric_limits<double>::quiet_NaN());

  // The servo model: the rudder `elapsed_s` after it was at `from_rad` with `command_rad`
  // held since (slew-rate limited towards the saturated command).
  static double servo(double from_rad, double command_rad, double elapsed_s,
                      const ActuatorModel& actuator);

  const std::vector<RecordedCompass>& compass() const { return compass_; }
  const std::vector<RecordedStep>& steps() const { return steps_; }
  const ActuatorModel& actuator() const { return actuator_; }
  double start_s() const { return start_s_; }
  double reference_rad() const { return reference_rad_; }
  double initial_rudder_rad() const { return initial_rudder_rad_; }
  bool truncated() const { return truncated_; }
  bool empty() const { return steps_.empty(); }

 private:
  std::size_t max_steps_, max_compass_;
  ActuatorModel actuator_;
  double start_s_ = 0.0;
  double reference_rad_ = 0.0;
  double initial_rudder_rad_ = 0.0;
  bool truncated_ = false;
  std::vector<RecordedCompass> compass_;
  std::vector<RecordedStep> steps_;
};

}  // namespace helmtune
