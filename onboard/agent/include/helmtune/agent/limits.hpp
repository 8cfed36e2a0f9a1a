// What the agent accepts: the ranges of START_EXPERIMENT's parameters and the defaults a 0
// stands for, the rudder limit, the validation step and the link-loss rules. One
// description, used by the supervisor's checks and published on helmtune/limits, so that
// a ground station's forms and the agent cannot disagree. Pure: from the configuration only.
#pragma once

#include <string>

#include "helmtune/agent/config.hpp"

namespace helmtune::agent {

// Half-periods required (N): the oscillation monitor's own range (MonitorConfig::validate).
inline constexpr int kHalfPeriodsMin = 2;
inline constexpr int kHalfPeriodsMax = 50;
// Experiment time limit. The floor is a fixed 30 s, not derived from the configuration: the
// shortest experiment the monitor can conclude (the discarded first half-period and N = 2
// more, 1.5 periods) takes 26 s on Charlie (T about 17.3 s), so a shorter limit can only end
// an experiment before it could converge. A floor derived from the active model would move
// with every approval, and the limits would no longer be fixed at start.
inline constexpr double kTimeLimitMinS = 30.0;
inline constexpr double kTimeLimitMaxS = 3600.0;  // MonitorConfig::validate

// SI. Bounds are inclusive except relay_min_rad and hysteresis_max_rad, which a value must
// exceed and stay below.
struct AgentLimits {
  double rudder_max_rad = 0.0;   // also MANUAL_RUDDER's |rudder_rad|
  double safety_band_rad = 0.0;  // configured
  double relay_default_rad = 0.0;
  double relay_min_rad = 0.0;  // exclusive
  double relay_max_rad = 0.0;  // the rudder limit
  double hysteresis_default_rad = 0.0;
  double hysteresis_min_rad = 0.0;  // 3 x the compass noise standard deviation
  double hysteresis_max_rad = 0.0;  // exclusive: the safety band
  int half_periods_default = 0;
  int half_periods_min = kHalfPeriodsMin;
  int half_periods_max = kHalfPeriodsMax;
  double time_limit_default_s = 0.0;
  double time_limit_min_s = kTimeLimitMinS;
  double time_limit_max_s = kTimeLimitMaxS;
  double validation_step_rad = 0.0;  // VALIDATE_STEP's step when none is given
  double ground_link_timeout_s = 0.0;
  LinkLossAction manual_link_loss = LinkLossAction::kHeadingHold;
  LinkLossAction heading_hold_link_loss = LinkLossAction::kContinue;
  double control_rate_hz = 0.0;
  double compass_stale_s = 0.0;    // an older compass heading: failsafe
  double command_max_age_s = 0.0;  // older commands are refused as EXPIRED
  double telemetry_rate_hz = 0.0;  // telemetry on the link (seq counts every step)

  bool operator==(const AgentLimits&) const = default;
};

AgentLimits agent_limits(const AgentConfig& config);

// The refusal of a commanded value outside its range ("value out of range: time_limit_s
// must be in [30, 3600] s, got 0.001"), or empty. 0 (the configured default) is never refused.
std::string check_half_periods(const AgentLimits& limits, unsigned half_periods_required);
std::string check_time_limit(const AgentLimits& limits, double time_limit_s);

}  // namespace helmtune::agent
