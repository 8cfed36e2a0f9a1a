#include "helmtune/experiment_record.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "helmtune/angles.hpp"

namespace helmtune {

void ActuatorModel::validate() const {
  auto require = [](bool ok, const char* name, double value, const char* allowed) {
    if (!ok) {
      std::ostringstream msg;
      msg << "actuator model: " << name << " must be " << allowed << ", got " << value;
      throw std::invalid_argument(msg.str());
    }
  };
  require(std::isfinite(rudder_max_rad) && rudder_max_rad > 0.0 && rudder_max_rad < kPi / 2,
          "rudder_max_rad", rudder_max_rad, "in (0, pi/2)");
  require(std::isfinite(rudder_rate_rps) && rudder_rate_rps > 0.0, "rudder_rate_rps",
          rudder_rate_rps, "finite and > 0");
  require(std::isfinite(compass_delay_s) && compass_delay_s >= 0.0 && compass_delay_s <= 5.0,
          "compass_delay_s", compass_delay_s, "in [0, 5]");
}

ExperimentRecord::ExperimentRecord(std::size_t max_steps, std::size_t max_compass)
    : max_steps_(max_steps), max_compass_(max_compass) {
  steps_.reserve(max_steps_);
  compass_.reserve(max_compass_);
}

void ExperimentRecord::start(double t_s, double reference_rad, double rudder_rad,
                             const ActuatorModel& actuator) {
  actuator_ = actuator;
  start_s_ = t_s;
  reference_rad_ = reference_rad;
  initial_rudder_rad_ = std::isfinite(rudder_rad) ? rudder_rad : 0.0;
  truncated_ = false;
  steps_.clear();
  compass_.clear();
}

double ExperimentRecord::servo(double from_rad, double command_rad, double elapsed_s,
                               const ActuatorModel& actuator) {
  const double target = std::clamp(command_rad, -actuator.rudder_max_rad, actuator.rudder_max_rad);
  const double max_move = actuator.rudder_rate_rps * std::max(elapsed_s, 0.0);
  return from_rad + std::clamp(target - from_rad, -max_move, max_move);
}

void ExperimentRecord::add_compass(double stamp_s, double heading_rad) {
  if (!std::isfinite(stamp_s) || !std::isfinite(heading_rad)) return;
  if (!compass_.empty() && stamp_s <= compass_.back().stamp_s) return;
  if (compass_.size() >= max_compass_) {
    truncated_ = true;
    return;
  }
  compass_.push_back({stamp_s, heading_rad});
}

void ExperimentRecord::add_step(double t_s, double command_rad, double propeller_n2,
                                double applied_rad) {
  if (!std::isfinite(t_s) || !std::isfinite(command_rad) || !std::isfinite(propeller_n2)) return;
  if (!steps_.empty() && t_s <= steps_.back().t_s) return;
  if (steps_.size() >= max_steps_) {
    truncated_ = true;
    return;
  }
  RecordedStep s{t_s, command_rad, 0.0, std::isfinite(applied_rad), propeller_n2};
  if (s.applied_reported) {
    s.applied_rad = applied_rad;
  } else if (steps_.empty()) {
    s.applied_rad = initial_rudder_rad_;
  } else {
    const RecordedStep& prev = steps_.back();
    s.applied_rad = servo(prev.applied_rad, prev.command_rad, t_s - prev.t_s, actuator_);
  }
  steps_.push_back(s);
}

}  // namespace helmtune
