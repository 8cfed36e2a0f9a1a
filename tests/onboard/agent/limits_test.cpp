// What the agent publishes on helmtune/limits: the shipped configuration's values, and the
// same bounds the autopilot's and the oscillation monitor's own checks enforce.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "helmtune/agent/config.hpp"
#include "helmtune/agent/limits.hpp"
#include "helmtune/angles.hpp"

namespace helmtune::agent {
namespace {

const std::string kCharlie = std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json";

std::string charlie_text() {
  std::ifstream in(kCharlie);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(AgentLimits, AreTheShippedConfigurationsValues) {
  const AgentLimits l = agent_limits(load_config(kCharlie));
  EXPECT_NEAR(l.rudder_max_rad, deg_to_rad(35.0), 1e-12);
  EXPECT_NEAR(l.safety_band_rad, deg_to_rad(60.0), 1e-12);
  EXPECT_NEAR(l.relay_default_rad, deg_to_rad(25.0), 1e-12);
  EXPECT_EQ(l.relay_min_rad, 0.0);
  EXPECT_NEAR(l.relay_max_rad, deg_to_rad(35.0), 1e-12);
  EXPECT_NEAR(l.hysteresis_default_rad, deg_to_rad(10.0), 1e-12);
  // compass.noise_std_deg 0.5: 3 x 0.5 deg.
  EXPECT_NEAR(l.hysteresis_min_rad, deg_to_rad(1.5), 1e-12);
  EXPECT_NEAR(l.hysteresis_max_rad, deg_to_rad(60.0), 1e-12);
  EXPECT_EQ(l.half_periods_default, 5);
  EXPECT_EQ(l.half_periods_min, 2);
  EXPECT_EQ(l.half_periods_max, 50);
  EXPECT_DOUBLE_EQ(l.time_limit_default_s, 300.0);
  EXPECT_DOUBLE_EQ(l.time_limit_min_s, 30.0);
  EXPECT_DOUBLE_EQ(l.time_limit_max_s, 3600.0);
  EXPECT_NEAR(l.validation_step_rad, deg_to_rad(30.0), 1e-12);
  EXPECT_DOUBLE_EQ(l.ground_link_timeout_s, 10.0);
  EXPECT_EQ(l.manual_link_loss, LinkLossAction::kHeadingHold);
  EXPECT_EQ(l.heading_hold_link_loss, LinkLossAction::kContinue);
  EXPECT_DOUBLE_EQ(l.control_rate_hz, 8.0);
  EXPECT_DOUBLE_EQ(l.compass_stale_s, 2.0);
  EXPECT_DOUBLE_EQ(l.command_max_age_s, 3.0);  // safety.command_max_age_s
  EXPECT_DOUBLE_EQ(l.telemetry_rate_hz, 8.0);  // not set: every step, control_rate_hz
}

TEST(AgentLimits, FollowTheConfiguration) {
  nlohmann::json j = nlohmann::json::parse(charlie_text());
  j["rudder"]["max_deg"] = 30;
  j["compass"]["noise_std_deg"] = 1.0;
  j["experiment"]["safety_band_deg"] = 45;
  j["experiment"]["time_limit_s"] = 120;
  j["safety"]["manual_link_loss"] = "idle";
  const AgentLimits l = agent_limits(parse_config(j.dump(), "test.json"));
  EXPECT_NEAR(l.rudder_max_rad, deg_to_rad(30.0), 1e-12);
  EXPECT_NEAR(l.relay_max_rad, deg_to_rad(30.0), 1e-12);
  EXPECT_NEAR(l.hysteresis_min_rad, deg_to_rad(3.0), 1e-12);
  EXPECT_NEAR(l.hysteresis_max_rad, deg_to_rad(45.0), 1e-12);
  EXPECT_DOUBLE_EQ(l.time_limit_default_s, 120.0);
  EXPECT_EQ(l.manual_link_loss, LinkLossAction::kIdle);
}

// The configured default must itself lie in the range a command is checked against.
TEST(AgentLimits, AConfiguredTimeLimitBelowTheMinimumIsRefused) {
  nlohmann::json j = nlohmann::json::parse(charlie_text());
  j["experiment"]["time_limit_s"] = 10;
  try {
    parse_config(j.dump(), "test.json");
    FAIL() << "a 10 s time limit was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("experiment.time_limit_s must be in [30, 3600], got 10"),
              std::string::npos)
        << e.what();
  }
  j["experiment"]["time_limit_s"] = 30;
  EXPECT_DOUBLE_EQ(parse_config(j.dump(), "test.json").autopilot.experiment.monitor.time_limit_s,
                   30.0);
}

// The published bounds are the ones the autopilot's and the monitor's checks enforce.
TEST(AgentLimits, AgreeWithTheAutopilotsOwnChecks) {
  const AgentConfig config = load_config(kCharlie);
  const AgentLimits l = agent_limits(config);
  ExperimentParams p = config.autopilot.experiment;
  p.relay_rudder_rad = l.relay_max_rad;
  EXPECT_NO_THROW(p.validate(config.autopilot.rudder_max_rad));
  p.relay_rudder_rad = std::nextafter(l.relay_max_rad, 1.0);
  EXPECT_THROW(p.validate(config.autopilot.rudder_max_rad), std::invalid_argument);
  p.relay_rudder_rad = l.relay_min_rad;
  EXPECT_THROW(p.validate(config.autopilot.rudder_max_rad), std::invalid_argument);
  p = config.autopilot.experiment;
  p.hysteresis_rad = std::nextafter(l.hysteresis_max_rad, 0.0);
  EXPECT_NO_THROW(p.validate(config.autopilot.rudder_max_rad));
  p.hysteresis_rad = l.hysteresis_max_rad;
  EXPECT_THROW(p.validate(config.autopilot.rudder_max_rad), std::invalid_argument);

  MonitorConfig m = config.autopilot.experiment.monitor;
  for (const int n : {l.half_periods_min, l.half_periods_max}) {
    m.required = n;
    EXPECT_NO_THROW(m.validate()) << n;
  }
  for (const int n : {l.half_periods_min - 1, l.half_periods_max + 1}) {
    m.required = n;
    EXPECT_THROW(m.validate(), std::invalid_argument) << n;
  }
  m = config.autopilot.experiment.monitor;
  m.time_limit_s = l.time_limit_max_s;
  EXPECT_NO_THROW(m.validate());
  m.time_limit_s = std::nextafter(l.time_limit_max_s, 1e9);
  EXPECT_THROW(m.validate(), std::invalid_argument);
}

TEST(AgentLimits, CommandChecksNameTheFieldAndTheRange) {
  const AgentLimits l = agent_limits(load_config(kCharlie));
  EXPECT_EQ(check_time_limit(l, 0.001),
            "value out of range: time_limit_s must be in [30, 3600] s, got 0.001");
  EXPECT_EQ(check_time_limit(l, 3601.0),
            "value out of range: time_limit_s must be in [30, 3600] s, got 3601");
  EXPECT_EQ(check_time_limit(l, std::nextafter(30.0, 0.0)).rfind("value out of range", 0), 0u);
  EXPECT_EQ(check_time_limit(l, 30.0), "");
  EXPECT_EQ(check_time_limit(l, 3600.0), "");
  EXPECT_EQ(check_time_limit(l, 0.0), "");  // the configured default
  EXPECT_EQ(check_half_periods(l, 1),
            "value out of range: half_periods_required must be in [2, 50], got 1");
  EXPECT_EQ(check_half_periods(l, 51),
            "value out of range: half_periods_required must be in [2, 50], got 51");
  EXPECT_EQ(check_half_periods(l, 2), "");
  EXPECT_EQ(check_half_periods(l, 50), "");
  EXPECT_EQ(check_half_periods(l, 0), "");
}

}  // namespace
}  // namespace helmtune::agent
