#include "helmtune/agent/limits.hpp"

#include <sstream>

namespace helmtune::agent {

AgentLimits agent_limits(const AgentConfig& config) {
  const AutopilotConfig& a = config.autopilot;
  const ExperimentParams& e = a.experiment;
  AgentLimits l;
  l.rudder_max_rad = a.rudder_max_rad;
  l.safety_band_rad = e.monitor.safety_band_rad;
  // ExperimentParams::validate: relay in (0, rudder limit], hysteresis in (0, safety band).
  l.relay_default_rad = e.relay_rudder_rad;
  l.relay_min_rad = 0.0;
  l.relay_max_rad = a.rudder_max_rad;
  l.hysteresis_default_rad = e.hysteresis_rad;
  // Autopilot::start_experiment refuses a hysteresis the compass noise alone would cross.
  l.hysteresis_min_rad = 3.0 * a.compass_noise_std_rad;
  l.hysteresis_max_rad = e.monitor.safety_band_rad;
  l.half_periods_default = e.monitor.required;
  l.time_limit_default_s = e.monitor.time_limit_s;
  l.validation_step_rad = config.validation.step_rad;
  l.ground_link_timeout_s = config.safety.ground_link_timeout_s;
  l.manual_link_loss = config.safety.manual_link_loss;
  l.heading_hold_link_loss = config.safety.heading_hold_link_loss;
  l.control_rate_hz = config.control_rate_hz;
  l.compass_stale_s = a.compass_stale_s;
  l.command_max_age_s = config.safety.command_max_age_s;
  l.telemetry_rate_hz =
      config.telemetry_rate_hz > 0.0 ? config.telemetry_rate_hz : config.control_rate_hz;
  return l;
}

std::string check_half_periods(const AgentLimits& limits, unsigned half_periods_required) {
  if (half_periods_required == 0) return {};
  if (half_periods_required < static_cast<unsigned>(limits.half_periods_min) ||
      half_periods_required > static_cast<unsigned>(limits.half_periods_max)) {
    return "value out of range: half_periods_required must be in [" +
           std::to_string(limits.half_periods_min) + ", " +
           std::to_string(limits.half_periods_max) + "], got " +
           std::to_string(half_periods_required);
  }
  return {};
}

std::string check_time_limit(const AgentLimits& limits, double time_limit_s) {
  if (time_limit_s == 0.0) return {};
  if (!(time_limit_s >= limits.time_limit_min_s && time_limit_s <= limits.time_limit_max_s)) {
    std::ostringstream s;
    s << "value out of range: time_limit_s must be in [" << limits.time_limit_min_s << ", "
      << limits.time_limit_max_s << "] s, got " << time_limit_s;
    return s.str();
  }
  return {};
}

}  // namespace helmtune::agent
