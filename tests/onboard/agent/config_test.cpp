// Agent configuration: config/charlie.json loads to the reference Charlie, and every kind of
// bad file is refused with a message naming the file, the key and the value.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "helmtune/agent/config.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/estimators.hpp"
#include "helmtune/oscillation_monitor.hpp"
#include "helmtune/trial.hpp"
#include "helmtune/vessel_sim.hpp"

namespace helmtune::agent {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kCharlie = std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json";

json charlie_json() {
  std::ifstream in(kCharlie);
  return json::parse(in);
}

class ConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("helmtune_config_test_" + std::to_string(::getpid()) + "_" + std::to_string(rd()));
    fs::create_directories(dir_);
    file_ = (dir_ / "agent.json").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  void write(const std::string& text) const {
    std::ofstream out(file_, std::ios::binary | std::ios::trunc);
    out << text;
  }

  // The message of the ConfigError that loading charlie.json changed by `edit` raises.
  std::string error_for(const std::function<void(json&)>& edit) const {
    json j = charlie_json();
    edit(j);
    return error_for_text(j.dump(2));
  }
  std::string error_for_text(const std::string& text) const {
    write(text);
    try {
      load_config(file_);
    } catch (const ConfigError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no ConfigError for:\n" << text;
    return {};
  }

  fs::path dir_;
  std::string file_;
};

TEST_F(ConfigTest, CharlieMatchesTheReferenceVessel) {
  const AgentConfig c = load_config(kCharlie);
  const VesselSimConfig ref_v = charlie_vessel();
  const AutopilotConfig ref_a = charlie_autopilot();

  EXPECT_EQ(c.vehicle_id, "charlie");
  EXPECT_DOUBLE_EQ(c.control_rate_hz, 8.0);
  EXPECT_DOUBLE_EQ(c.status_rate_hz, 1.0);
  EXPECT_EQ(fs::path(c.state_dir), (fs::path(kCharlie).parent_path() / "state").lexically_normal());

  const VesselSimConfig& v = c.simulation;
  EXPECT_DOUBLE_EQ(v.truth.inertia, ref_v.truth.inertia);
  EXPECT_DOUBLE_EQ(v.truth.quadratic_drag, ref_v.truth.quadratic_drag);
  EXPECT_DOUBLE_EQ(v.truth.linear_drag, ref_v.truth.linear_drag);
  EXPECT_NEAR(v.truth.bias_torque, ref_v.truth.bias_torque, 1e-4);
  EXPECT_DOUBLE_EQ(v.propeller_n2, ref_v.propeller_n2);
  EXPECT_DOUBLE_EQ(v.compass.rate_hz, ref_v.compass.rate_hz);
  EXPECT_DOUBLE_EQ(v.compass.noise_std_rad, ref_v.compass.noise_std_rad);
  EXPECT_DOUBLE_EQ(v.compass.quantisation_rad, ref_v.compass.quantisation_rad);
  EXPECT_DOUBLE_EQ(v.compass.delay_s, ref_v.compass.delay_s);
  EXPECT_DOUBLE_EQ(v.rudder.max_rad, ref_v.rudder.max_rad);
  EXPECT_DOUBLE_EQ(v.rudder.rate_rps, ref_v.rudder.rate_rps);
  EXPECT_DOUBLE_EQ(v.wave.torque_std, ref_v.wave.torque_std);
  EXPECT_DOUBLE_EQ(v.wave.correlation_time_s, ref_v.wave.correlation_time_s);
  EXPECT_DOUBLE_EQ(v.integration_step_s, ref_v.integration_step_s);
  EXPECT_DOUBLE_EQ(v.initial_heading_rad, ref_v.initial_heading_rad);
  EXPECT_DOUBLE_EQ(v.initial_yaw_rate_rps, ref_v.initial_yaw_rate_rps);
  EXPECT_EQ(v.seed, ref_v.seed);

  const AutopilotConfig& a = c.autopilot;
  EXPECT_DOUBLE_EQ(a.propeller_n2, ref_a.propeller_n2);
  EXPECT_DOUBLE_EQ(a.rudder_max_rad, ref_a.rudder_max_rad);
  EXPECT_DOUBLE_EQ(a.compass_stale_s, ref_a.compass_stale_s);
  EXPECT_EQ(a.estimator, EstimatorKind::kKalman);
  EXPECT_DOUBLE_EQ(a.compass_noise_std_rad, ref_a.compass_noise_std_rad);
  EXPECT_DOUBLE_EQ(a.torque_noise_std, ref_a.torque_noise_std);
  EXPECT_DOUBLE_EQ(a.prior_model.inertia, ref_a.prior_model.inertia);
  EXPECT_DOUBLE_EQ(a.prior_model.quadratic_drag, ref_a.prior_model.quadratic_drag);
  EXPECT_DOUBLE_EQ(a.prior_model.linear_drag, ref_a.prior_model.linear_drag);
  EXPECT_DOUBLE_EQ(a.prior_model.bias_torque, ref_a.prior_model.bias_torque);
  // The file stores the gains with 6 significant digits.
  const HeadingGains& g = a.initial_gains;
  const HeadingGains& rg = ref_a.initial_gains;
  EXPECT_NEAR(g.k_i, rg.k_i, 1e-6 * rg.k_i);
  EXPECT_NEAR(g.k_p, rg.k_p, 1e-6 * rg.k_p);
  EXPECT_NEAR(g.k_d, rg.k_d, 1e-6 * rg.k_d);
  EXPECT_NEAR(g.drag_compensation, rg.drag_compensation, 1e-6 * rg.drag_compensation);
  EXPECT_NEAR(g.yaw_rate_limit_rps, rg.yaw_rate_limit_rps, 1e-6 * rg.yaw_rate_limit_rps);
  EXPECT_DOUBLE_EQ(g.bias_torque, rg.bias_torque);
  EXPECT_DOUBLE_EQ(a.experiment.relay_rudder_rad, deg_to_rad(25.0));
  EXPECT_DOUBLE_EQ(a.experiment.hysteresis_rad, deg_to_rad(10.0));
  EXPECT_EQ(a.experiment.monitor.required, ref_a.experiment.monitor.required);
  EXPECT_DOUBLE_EQ(a.experiment.monitor.max_relative_spread,
                   ref_a.experiment.monitor.max_relative_spread);
  EXPECT_DOUBLE_EQ(a.experiment.monitor.time_limit_s, ref_a.experiment.monitor.time_limit_s);
  EXPECT_DOUBLE_EQ(a.experiment.monitor.safety_band_rad, deg_to_rad(60.0));
  EXPECT_DOUBLE_EQ(a.experiment.monitor.time_limit_periods, 8.0);
  EXPECT_DOUBLE_EQ(a.experiment.monitor.stall_half_periods, 3.0);
  EXPECT_DOUBLE_EQ(a.experiment.monitor.max_time_ratio, 3.0);
  EXPECT_DOUBLE_EQ(a.experiment.monitor.max_bias_fraction, 0.8);
  EXPECT_DOUBLE_EQ(a.compass_rate_hz, c.simulation.compass.rate_hz);
  EXPECT_DOUBLE_EQ(a.design.omega_rps, ref_a.design.omega_rps);
  EXPECT_DOUBLE_EQ(a.design.inertia_margin, ref_a.design.inertia_margin);
  EXPECT_DOUBLE_EQ(a.design.drag_margin, ref_a.design.drag_margin);
  EXPECT_DOUBLE_EQ(a.rudder_rate_rps, c.simulation.rudder.rate_rps);
  EXPECT_DOUBLE_EQ(a.compass_delay_s, c.simulation.compass.delay_s);

  EXPECT_DOUBLE_EQ(c.safety.ground_link_timeout_s, 10.0);
  EXPECT_EQ(c.dds.domain_id, 0);
  EXPECT_EQ(c.dds.profiles_file, "");
  EXPECT_FALSE(c.dds.network);
  EXPECT_DOUBLE_EQ(c.recording.rotate_mb, 256.0);
  EXPECT_DOUBLE_EQ(c.recording.max_total_mb, 4096.0);  // 16 files of 256 MiB
}

TEST_F(ConfigTest, CharlieRunsInClosedLoop) {
  const AgentConfig c = load_config(kCharlie);
  SimulatedTrial trial(c.simulation, c.autopilot, 1.0 / c.control_rate_hz);
  trial.run_for(2.0);
  ASSERT_EQ(trial.autopilot().set_heading(deg_to_rad(10.0)), "");
  trial.run_for(60.0);
  EXPECT_EQ(trial.autopilot().mode(), Mode::kHeadingHold);
  EXPECT_LT(std::abs(heading_error(deg_to_rad(10.0), trial.vessel().true_heading_rad())),
            deg_to_rad(3.0));
}

TEST_F(ConfigTest, OptionalKeysTakeTheirDefaults) {
  json j = charlie_json();
  j.erase("dds");
  j.erase("safety");
  j.erase("recording");
  j.erase("status_rate_hz");
  write(j.dump());
  const AgentConfig c = load_config(file_);
  const AgentConfig defaults;
  EXPECT_TRUE(c.recording.enabled);
  EXPECT_EQ(fs::path(c.recording.directory), dir_ / "logs");
  EXPECT_DOUBLE_EQ(c.recording.rotate_mb, 256.0);
  EXPECT_DOUBLE_EQ(c.recording.min_free_mb, 512.0);
  EXPECT_DOUBLE_EQ(c.recording.max_total_mb, 0.0);  // no cap
  EXPECT_EQ(c.recording.compression, RecordingCompression::kZstd);
  EXPECT_DOUBLE_EQ(c.status_rate_hz, defaults.status_rate_hz);
  EXPECT_DOUBLE_EQ(c.safety.ground_link_timeout_s, defaults.safety.ground_link_timeout_s);
  EXPECT_EQ(c.dds.domain_id, defaults.dds.domain_id);
  EXPECT_EQ(c.dds.profiles_file, "");
  EXPECT_EQ(c.dds.network, defaults.dds.network);

  j["dds"] = json{{"network", true}};
  j["safety"] = json::object();
  write(j.dump());
  const AgentConfig partial = load_config(file_);
  EXPECT_TRUE(partial.dds.network);
  EXPECT_EQ(partial.dds.domain_id, 0);
  EXPECT_DOUBLE_EQ(partial.safety.ground_link_timeout_s, 10.0);
}

TEST_F(ConfigTest, RelativePathsResolveAgainstTheFileDirectory) {
  json j = charlie_json();
  j["state_dir"] = "var/../gains";
  j["dds"]["profiles_file"] = "fastdds_profiles.xml";
  write(j.dump());
  AgentConfig c = load_config(file_);
  EXPECT_EQ(fs::path(c.state_dir), dir_ / "gains");
  EXPECT_EQ(fs::path(c.dds.profiles_file), dir_ / "fastdds_profiles.xml");

  j["state_dir"] = "/var/lib/helmtune";
  j["dds"]["profiles_file"] = "/etc/helmtune/profiles.xml";
  write(j.dump());
  c = load_config(file_);
  EXPECT_EQ(c.state_dir, "/var/lib/helmtune");
  EXPECT_EQ(c.dds.profiles_file, "/etc/helmtune/profiles.xml");
}

TEST_F(ConfigTest, EstimatorEbIsAccepted) {
  json j = charlie_json();
  j["estimator"]["kind"] = "EB";
  const AgentConfig c = parse_config(j.dump(), "inline.json");
  EXPECT_EQ(c.autopilot.estimator, EstimatorKind::kEulerBackward);
}

TEST_F(ConfigTest, MissingKeyNamesTheDottedPath) {
  const std::string e = error_for([](json& j) { j["experiment"].erase("relay_deg"); });
  EXPECT_EQ(e, file_ + ": missing required key experiment.relay_deg");
}

TEST_F(ConfigTest, MissingSectionNamesIt) {
  const std::string e = error_for([](json& j) { j.erase("simulation"); });
  EXPECT_EQ(e, file_ +
                   ": missing required key simulation (needed while vehicle.heading.source "
                   "is \"sim\")");
  const std::string nested =
      error_for([](json& j) { j["simulation"]["truth"].erase("inertia_v_rad_s2"); });
  EXPECT_EQ(nested, file_ + ": missing required key simulation.truth.inertia_v_rad_s2");
}

TEST_F(ConfigTest, UnknownKeyIsATypo) {
  const std::string e = error_for([](json& j) { j["experiment"]["relay_dg"] = 25; });
  EXPECT_NE(e.find(file_ + ": unknown key experiment.relay_dg"), std::string::npos) << e;
  EXPECT_NE(e.find("relay_deg"), std::string::npos) << e;
  const std::string top = error_for([](json& j) { j["contol_rate_hz"] = 8; });
  EXPECT_NE(top.find("unknown key contol_rate_hz"), std::string::npos) << top;
}

TEST_F(ConfigTest, WrongTypeNamesKeyAndValue) {
  EXPECT_EQ(error_for([](json& j) { j["compass"]["rate_hz"] = "2"; }),
            file_ + ": compass.rate_hz must be a number, got \"2\"");
  EXPECT_EQ(error_for([](json& j) { j["dds"]["network"] = "yes"; }),
            file_ + ": dds.network must be true or false, got \"yes\"");
  EXPECT_EQ(error_for([](json& j) { j["rudder"] = 35; }),
            file_ + ": rudder must be an object, got 35");
  EXPECT_EQ(error_for([](json& j) { j["compass"]["stale_s"] = true; }),
            file_ + ": compass.stale_s must be a number, got true");
}

TEST_F(ConfigTest, OutOfRangeNamesKeyValueAndRange) {
  EXPECT_EQ(error_for([](json& j) { j["compass"]["rate_hz"] = 0; }),
            file_ + ": compass.rate_hz must be in [0.1, 100], got 0");
  EXPECT_EQ(error_for([](json& j) { j["simulation"]["integration_step_s"] = 0.5; }),
            file_ + ": simulation.integration_step_s must be in [0.001, 0.1], got 0.5");
  EXPECT_EQ(error_for([](json& j) { j["prior_model"]["inertia_v_rad_s2"] = -200; }),
            file_ +
                ": prior_model.inertia_v_rad_s2 must be in [100, 1e+06] (yaw time constant "
                "at least one control period (1 / control_rate_hz) with these drags), got "
                "-200");
  EXPECT_EQ(error_for([](json& j) { j["dds"]["domain_id"] = 300; }),
            file_ + ": dds.domain_id must be an integer in [0, 232], got 300");
  EXPECT_EQ(error_for([](json& j) { j["status_rate_hz"] = 20; }),
            file_ + ": status_rate_hz must be in (0, 8] (control_rate_hz), got 20");
  EXPECT_EQ(error_for([](json& j) { j["recording"]["rotate_mb"] = 0; }),
            file_ + ": recording.rotate_mb must be in (0, 1e+06], got 0");
  EXPECT_EQ(error_for([](json& j) { j["recording"]["max_total_mb"] = -1; }),
            file_ + ": recording.max_total_mb must be in [0, 1e+07], got -1");
  EXPECT_EQ(error_for([](json& j) {
              j["recording"]["rotate_mb"] = 256;
              j["recording"]["max_total_mb"] = 100;
            }),
            file_ +
                ": recording.max_total_mb must be 0 (no cap) or at least recording.rotate_mb "
                "(256), got 100");
  EXPECT_EQ(error_for([](json& j) { j["recording"]["enabled"] = "yes"; }),
            file_ + ": recording.enabled must be true or false, got \"yes\"");
  EXPECT_EQ(error_for([](json& j) { j["recording"]["compression"] = "gzip"; }),
            file_ +
                ": recording.compression must be \"zstd\" or \"lz4\" or \"none\", got "
                "\"gzip\"");
  EXPECT_EQ(error_for([](json& j) { j["recording"]["compression"] = ""; }),
            file_ + ": recording.compression must be \"zstd\" or \"lz4\" or \"none\", got \"\"");
  EXPECT_EQ(error_for([](json& j) { j["recording"]["compression"] = 3; }),
            file_ + ": recording.compression must be \"zstd\" or \"lz4\" or \"none\", got 3");
  EXPECT_EQ(error_for([](json& j) { j["recording"]["compresion"] = "lz4"; }),
            file_ +
                ": unknown key recording.compresion (expected one of: enabled, directory, "
                "rotate_mb, rotate_minutes, min_free_mb, max_total_mb, compression)");
}

TEST_F(ConfigTest, RecordingCompressionIsReadByName) {
  const std::vector<std::pair<const char*, RecordingCompression>> cases{
      {"zstd", RecordingCompression::kZstd},
      {"lz4", RecordingCompression::kLz4},
      {"none", RecordingCompression::kNone}};
  for (const auto& [name, expected] : cases) {
    json j = charlie_json();
    j["recording"]["compression"] = name;
    EXPECT_EQ(parse_config(j.dump(), "inline.json").recording.compression, expected) << name;
  }
}

TEST_F(ConfigTest, ValidationSectionIsReadAndItsRangesNamed) {
  write(charlie_json().dump(2));
  const AgentConfig c = load_config(file_);
  EXPECT_NEAR(c.validation.step_rad, 30.0 * M_PI / 180.0, 1e-12);
  EXPECT_DOUBLE_EQ(c.validation.duration_s, 60.0);
  EXPECT_DOUBLE_EQ(c.validation.settle_s, 10.0);
  EXPECT_DOUBLE_EQ(c.validation.tolerance.overshoot, 0.04);
  EXPECT_DOUBLE_EQ(c.validation.tolerance.rise_ratio, 0.15);
  EXPECT_EQ(error_for([](json& j) { j["validation"]["step_deg"] = 0; }),
            file_ + ": validation.step_deg must be in (0, 90], got 0");
  EXPECT_EQ(error_for([](json& j) { j["validation"]["overshoot_tolerance"] = 1.5; }),
            file_ + ": validation.overshoot_tolerance must be in [0, 1), got 1.5");
  // G_m's first maximum at 0.45 rad/s is 14.7 s: 20 s is below 1.5 of them.
  EXPECT_NE(error_for([](json& j) {
              j["validation"]["duration_s"] = 20;
            }).find("validation.duration_s must be at least 1.5 times G_m's first maximum"),
            std::string::npos);
  EXPECT_NE(
      error_for([](json& j) { j["validation"]["steps"] = 2; }).find("unknown key validation.steps"),
      std::string::npos);
}

TEST_F(ConfigTest, NonIntegerCountIsRefused) {
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["consistent_measurements"] = 5.5; }),
            file_ + ": experiment.consistent_measurements must be an integer in [2, 50], got 5.5");
  EXPECT_EQ(error_for([](json& j) { j["simulation"]["seed"] = -1; }),
            file_ + ": simulation.seed must be an integer in [0, 2^64), got -1");
}

TEST_F(ConfigTest, BadEstimatorString) {
  EXPECT_EQ(error_for([](json& j) { j["estimator"]["kind"] = "kf"; }),
            file_ + ": estimator.kind must be \"KF\" or \"EB\", got \"kf\"");
}

TEST_F(ConfigTest, RelayLargerThanRudderLimit) {
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["relay_deg"] = 40; }),
            file_ + ": experiment.relay_deg must be in (0, 35] (rudder.max_deg), got 40");
}

TEST_F(ConfigTest, NegativeHysteresis) {
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["hysteresis_deg"] = -10; }),
            file_ +
                ": experiment.hysteresis_deg must be in (0, 60) (experiment.safety_band_deg), "
                "got -10");
}

// The early-end checks of an experiment: 0 turns one off, other values have ranges.
TEST_F(ConfigTest, ExperimentCheckKeys) {
  const MonitorConfig defaults;
  json file = charlie_json();
  EXPECT_EQ(file["experiment"]["time_limit_periods"], defaults.time_limit_periods);
  EXPECT_EQ(file["experiment"]["stall_half_periods"], defaults.stall_half_periods);
  EXPECT_EQ(file["experiment"]["max_time_ratio"], defaults.max_time_ratio);
  EXPECT_EQ(file["experiment"]["max_bias_fraction"], defaults.max_bias_fraction);
  for (const char* key :
       {"time_limit_periods", "stall_half_periods", "max_time_ratio", "max_bias_fraction"}) {
    file["experiment"].erase(key);
  }
  const MonitorConfig absent =
      parse_config(file.dump(), "inline.json").autopilot.experiment.monitor;
  EXPECT_DOUBLE_EQ(absent.time_limit_periods, 8.0);
  EXPECT_DOUBLE_EQ(absent.stall_half_periods, 3.0);
  EXPECT_DOUBLE_EQ(absent.max_time_ratio, 3.0);
  EXPECT_DOUBLE_EQ(absent.max_bias_fraction, 0.8);

  file = charlie_json();
  file["experiment"]["time_limit_periods"] = 0;
  file["experiment"]["stall_half_periods"] = 0;
  file["experiment"]["max_time_ratio"] = 0;
  file["experiment"]["max_bias_fraction"] = 1;
  const MonitorConfig off = parse_config(file.dump(), "inline.json").autopilot.experiment.monitor;
  EXPECT_EQ(off.time_limit_periods, 0.0);
  EXPECT_EQ(off.stall_half_periods, 0.0);
  EXPECT_EQ(off.max_time_ratio, 0.0);
  EXPECT_EQ(off.max_bias_fraction, 1.0);

  EXPECT_EQ(error_for([](json& j) { j["experiment"]["time_limit_periods"] = 3.5; }),
            file_ +
                ": experiment.time_limit_periods must be 0 (off) or in [4, 100] "
                "((experiment.consistent_measurements + 1) / 2 + 1), got 3.5");
  EXPECT_EQ(error_for([](json& j) {
              j["experiment"]["consistent_measurements"] = 20;
              j["experiment"]["time_limit_periods"] = 8;
            }),
            file_ +
                ": experiment.time_limit_periods must be 0 (off) or in [11.5, 100] "
                "((experiment.consistent_measurements + 1) / 2 + 1), got 8");
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["stall_half_periods"] = 1; }),
            file_ + ": experiment.stall_half_periods must be 0 (off) or in (1, 100], got 1");
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["max_time_ratio"] = -3; }),
            file_ + ": experiment.max_time_ratio must be 0 (off) or in (1, 100], got -3");
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["max_time_ratio"] = "3"; }),
            file_ + ": experiment.max_time_ratio must be a number, got \"3\"");
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["max_bias_fraction"] = 0; }),
            file_ + ": experiment.max_bias_fraction must be in (0, 1], got 0");
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["max_bias_fraction"] = 1.2; }),
            file_ + ": experiment.max_bias_fraction must be in (0, 1], got 1.2");
}

TEST_F(ConfigTest, BadVehicleId) {
  EXPECT_EQ(error_for([](json& j) { j["vehicle_id"] = "char lie"; }),
            file_ + ": vehicle_id must be 1 to 64 letters, digits, '_' or '-', got \"char lie\"");
  EXPECT_EQ(error_for([](json& j) { j["state_dir"] = ""; }),
            file_ + ": state_dir must be a non-empty path, got \"\"");
}

TEST_F(ConfigTest, MalformedJsonReportsFileAndPosition) {
  std::string text = charlie_json().dump(2);
  const auto comma = text.find(",\n");
  ASSERT_NE(comma, std::string::npos);
  text.erase(comma, 1);
  const std::string e = error_for_text(text);
  EXPECT_EQ(e.rfind(file_ + ": invalid JSON at byte ", 0), 0u) << e;
  EXPECT_NE(e.find("parse error at line"), std::string::npos) << e;
}

TEST_F(ConfigTest, EmptyFileAndTopLevelArray) {
  EXPECT_NE(error_for_text("").find(file_ + ": invalid JSON at byte 1"), std::string::npos);
  EXPECT_EQ(error_for_text("[1, 2]"), file_ + ": the top level must be a JSON object, got array");
}

TEST_F(ConfigTest, DuplicateKeyIsRefused) {
  std::string text = charlie_json().dump(2);
  const std::string needle = "\"relay_deg\": 25";
  const auto at = text.find(needle);
  ASSERT_NE(at, std::string::npos);
  text.insert(at, "\"relay_deg\": 20,\n    ");
  EXPECT_EQ(error_for_text(text), file_ + ": duplicate key experiment.relay_deg");
}

TEST_F(ConfigTest, MissingFileNamesIt) {
  try {
    load_config((dir_ / "nope.json").string());
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot open " + (dir_ / "nope.json").string() + ": No such file or directory");
  }
}

// The number as written in the file (nlohmann would make 1e400 inf and fail unnamed).
std::string with_literal(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "no " << from;
    return text;
  }
  return text.replace(at, from.size(), to);
}

TEST_F(ConfigTest, UnrepresentableNumberNamesTheKey) {
  const std::string text = charlie_json().dump(2);
  const std::string dbl =
      " is not a representable number (a double holds magnitudes from "
      "2.2e-308 to 1.8e308), got ";
  EXPECT_EQ(error_for_text(with_literal(text, "\"rate_hz\": 2", "\"rate_hz\": 1e400")),
            file_ + ": compass.rate_hz" + dbl + "1e400");
  EXPECT_EQ(error_for_text(
                with_literal(text, "\"bias_torque_v_rad\": 0", "\"bias_torque_v_rad\": -2E+999")),
            file_ + ": initial_gains.bias_torque_v_rad" + dbl + "-2E+999");
  EXPECT_EQ(error_for_text(with_literal(text, "\"delay_s\": 0", "\"delay_s\": 1e-400")),
            file_ + ": compass.delay_s" + dbl + "1e-400");
  EXPECT_EQ(error_for_text(with_literal(text, "\"seed\": 7", "\"seed\": 18446744073709551616")),
            file_ +
                ": simulation.seed is not a representable number (an integer must fit in "
                "64 bits), got 18446744073709551616");
  EXPECT_EQ(
      error_for_text(with_literal(text, "\"domain_id\": 0", "\"domain_id\": -9223372036854775809")),
      file_ +
          ": dds.domain_id is not a representable number (an integer must fit in "
          "64 bits), got -9223372036854775809");
  // Followed by more number characters: still the overflow, not nlohmann's exception.
  EXPECT_EQ(error_for_text(with_literal(text, "\"rate_hz\": 2", "\"rate_hz\": 1e400e")),
            file_ + ": compass.rate_hz" + dbl + "1e400e");
  EXPECT_EQ(error_for_text("55555555555556e5555555556e\xff}"),
            file_ + ": the top-level value" + dbl + "55555555555556e5555555556e");
  // Inside an array, and a number inside a string is only text.
  json j = charlie_json();
  j["simulation"]["compass_outages"] = json::array(
      {json{{"start_s", 1}, {"duration_s", 2}}, json{{"start_s", 3}, {"duration_s", 77}}});
  j["vehicle_id"] = "x1e400";
  EXPECT_EQ(error_for_text(with_literal(j.dump(), "\"duration_s\":77", "\"duration_s\":9e9999")),
            file_ + ": simulation.compass_outages[1].duration_s" + dbl + "9e9999");
  // The largest values that are representable still reach the key's own range check.
  EXPECT_EQ(error_for_text(with_literal(text, "\"seed\": 7", "\"seed\": -9223372036854775808")),
            file_ + ": simulation.seed must be an integer in [0, 2^64), got -9223372036854775808");
  EXPECT_EQ(error_for_text(with_literal(text, "\"rate_hz\": 2", "\"rate_hz\": 1.7e308")),
            file_ + ": compass.rate_hz must be in [0.1, 100], got 1.7e+308");
}

TEST_F(ConfigTest, DeepNestingIsRefusedQuicklyWithItsPosition) {
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(error_for_text(std::string(100000, '[') + std::string(100000, ']')),
            file_ + ": nesting deeper than 16 levels at line 1, column 17");
  std::string objects = "{\n  \"dds\": ";
  for (int i = 0; i < 100000; ++i) objects += "{\"a\": ";
  EXPECT_EQ(error_for_text(objects), file_ + ": nesting deeper than 16 levels at line 2, column " +
                                         std::to_string(10 + 15 * 6));
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(elapsed_s, 0.5);

  // 16 levels are parsed (and the key refused); brackets inside strings do not count.
  std::string deep = "[[[[[[[[[[[[[[]]]]]]]]]]]]]]";  // levels 3 to 16 under dds.x
  json j = charlie_json();
  j["dds"]["x"] = json::parse(deep);
  j["dds"]["profiles_file"] = std::string(40, '[') + "\"{";
  EXPECT_NE(error_for_text(j.dump()).find(file_ + ": unknown key dds.x"), std::string::npos);
  j["dds"]["x"] = json::parse("[" + deep + "]");
  EXPECT_EQ(error_for_text(j.dump()).rfind(file_ + ": nesting deeper than 16 levels at line 1", 0),
            0u);
}

TEST_F(ConfigTest, IntegerBoundsHoldForUnsignedAndFractionalValues) {
  const std::string measurements =
      ": experiment.consistent_measurements must be an integer in [2, 50], got ";
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["consistent_measurements"] = 1; }),
            file_ + measurements + "1");
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["consistent_measurements"] = 0; }),
            file_ + measurements + "0");
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["consistent_measurements"] = 2.5; }),
            file_ + measurements + "2.5");
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["consistent_measurements"] = 51; }),
            file_ + measurements + "51");
  EXPECT_EQ(error_for([](json& j) { j["dds"]["domain_id"] = -1; }),
            file_ + ": dds.domain_id must be an integer in [0, 232], got -1");
  EXPECT_EQ(error_for([](json& j) { j["dds"]["domain_id"] = 0.5; }),
            file_ + ": dds.domain_id must be an integer in [0, 232], got 0.5");
  EXPECT_EQ(error_for([](json& j) { j["simulation"]["seed"] = 7.5; }),
            file_ + ": simulation.seed must be an integer in [0, 2^64), got 7.5");
  json j = charlie_json();
  j["experiment"]["consistent_measurements"] = 2;
  j["dds"]["domain_id"] = 232;
  j["simulation"]["seed"] = std::numeric_limits<std::uint64_t>::max();
  const AgentConfig c = parse_config(j.dump(), "inline.json");
  EXPECT_EQ(c.autopilot.experiment.monitor.required, 2);
  EXPECT_EQ(c.dds.domain_id, 232);
  EXPECT_EQ(c.simulation.seed, std::numeric_limits<std::uint64_t>::max());
}

TEST_F(ConfigTest, CrossChecksNameBothKeys) {
  EXPECT_EQ(error_for([](json& j) { j["compass"]["stale_s"] = 0.9; }),
            file_ + ": compass.stale_s must be in [1, 60] (2 / compass.rate_hz), got 0.9");
  EXPECT_EQ(error_for([](json& j) { j["compass"]["rate_hz"] = 0.5; }),
            file_ + ": compass.stale_s must be in [4, 60] (2 / compass.rate_hz), got 2");
  EXPECT_EQ(error_for([](json& j) { j["safety"]["ground_link_timeout_s"] = 1.5; }),
            file_ +
                ": safety.ground_link_timeout_s must be in [2, 3600] (two ground heartbeats, "
                "1 s apart), got 1.5");
  EXPECT_EQ(error_for([](json& j) { j["estimator"]["torque_noise_std_v_rad"] = 1e300; }),
            file_ +
                ": estimator.torque_noise_std_v_rad must be in [0.001, 21.9911] (the full "
                "rudder torque, propeller_n2_v times rudder.max_deg in rad), got 1e+300");
  // Charlie's prior at 8 Hz: I_r >= (2 k_rr max(0.5, sqrt(21.99 / 800))) / 8 = 100.
  const std::string inertia =
      ": prior_model.inertia_v_rad_s2 must be in [100, 1e+06] (yaw time constant at least one "
      "control period (1 / control_rate_hz) with these drags), got ";
  EXPECT_EQ(error_for([](json& j) { j["prior_model"]["inertia_v_rad_s2"] = 1e-300; }),
            file_ + inertia + "1e-300");
  EXPECT_EQ(error_for([](json& j) { j["prior_model"]["inertia_v_rad_s2"] = 99.9; }),
            file_ + inertia + "99.9");
  EXPECT_EQ(error_for([](json& j) { j["control_rate_hz"] = 2; }),
            file_ +
                ": prior_model.inertia_v_rad_s2 must be in [400, 1e+06] (yaw time constant at "
                "least one control period (1 / control_rate_hz) with these drags), got 200");
  // The simulated truth against the integration step: 0.1 * 2 * 1e5 * 0.5 = 1e4.
  EXPECT_EQ(error_for([](json& j) {
              j["simulation"]["integration_step_s"] = 0.1;
              j["simulation"]["truth"]["quadratic_drag_v_rad_s2"] = 1e5;
            }),
            file_ +
                ": simulation.truth.inertia_v_rad_s2 must be in [10000, 1e+06] (yaw time "
                "constant at least simulation.integration_step_s with these drags), got "
                "285.51");
}

TEST_F(ConfigTest, FiniteButAbsurdValuesAreRefused) {
  EXPECT_EQ(error_for([](json& j) { j["initial_gains"]["k_p_v_rad_per_rad"] = 1e308; }),
            file_ + ": initial_gains.k_p_v_rad_per_rad must be in [0, 1e+06], got 1e+308");
  EXPECT_EQ(error_for([](json& j) { j["initial_gains"]["bias_torque_v_rad"] = -2e6; }),
            file_ + ": initial_gains.bias_torque_v_rad must be in [-1e+06, 1e+06], got -2000000.0");
  EXPECT_EQ(error_for([](json& j) { j["initial_gains"]["yaw_rate_limit_deg_s"] = 1e-320; }),
            file_ + ": initial_gains.yaw_rate_limit_deg_s must be in [0.1, 1000], got 1e-320");
  EXPECT_EQ(error_for([](json& j) { j["prior_model"]["quadratic_drag_v_rad_s2"] = 2e5; }),
            file_ + ": prior_model.quadratic_drag_v_rad_s2 must be in [0, 100000], got 200000.0");
  EXPECT_EQ(error_for([](json& j) { j["simulation"]["integration_step_s"] = 1e-9; }),
            file_ + ": simulation.integration_step_s must be in [0.001, 0.1], got 1e-09");
  EXPECT_EQ(error_for([](json& j) { j["propeller_n2_v"] = 1e7; }),
            file_ + ": propeller_n2_v must be in (0, 1e+06], got 10000000.0");
  EXPECT_EQ(error_for([](json& j) { j["compass"]["noise_std_deg"] = 0.001; }),
            file_ + ": compass.noise_std_deg must be in [0.01, 10], got 0.001");
}

// Every end of every closed range loads: none reaches a common validator's own message.
TEST_F(ConfigTest, EveryRangeEndLoads) {
  const std::vector<std::function<void(json&)>> edits = {
      [](json& j) {
        j["control_rate_hz"] = 1;
        j["status_rate_hz"] = 1;
        j["prior_model"]["quadratic_drag_v_rad_s2"] = 0;
      },
      [](json& j) {
        j["control_rate_hz"] = 100;
        j["status_rate_hz"] = 100;
      },
      [](json& j) {
        j["propeller_n2_v"] = 1e6;
        j["estimator"]["torque_noise_std_v_rad"] = 1e-3;
        j["prior_model"]["inertia_v_rad_s2"] = 1e6;
        j["simulation"]["truth"]["inertia_v_rad_s2"] = 1e6;
      },
      [](json& j) {
        j["rudder"]["max_deg"] = std::nextafter(90.0, 0.0);
        j["rudder"]["rate_deg_s"] = 1000;
        j["experiment"]["relay_deg"] = 89.9;
      },
      [](json& j) {
        j["compass"] = json{{"rate_hz", 0.1},
                            {"noise_std_deg", 0.01},
                            {"quantisation_deg", 10},
                            {"delay_s", 5},
                            {"stale_s", 20}};
      },
      [](json& j) {
        j["compass"]["rate_hz"] = 100;
        j["compass"]["noise_std_deg"] = 10;
        j["compass"]["stale_s"] = 0.02;
        j["compass"]["quantisation_deg"] = 0;
      },
      [](json& j) { j["compass"]["stale_s"] = 60; },
      [](json& j) {
        j["experiment"]["safety_band_deg"] = 180;
        j["experiment"]["hysteresis_deg"] = std::nextafter(180.0, 0.0);
        j["experiment"]["relay_deg"] = 35;
      },
      [](json& j) {
        j["experiment"]["consistent_measurements"] = 50;
        j["experiment"]["max_relative_spread"] = std::nextafter(1.0, 0.0);
        j["experiment"]["time_limit_s"] = 3600;
        j["experiment"]["time_limit_periods"] = 100;
        j["experiment"]["stall_half_periods"] = 100;
        j["experiment"]["max_time_ratio"] = 100;
        j["experiment"]["max_bias_fraction"] = 1;
      },
      [](json& j) {
        j["experiment"]["consistent_measurements"] = 2;
        j["experiment"]["time_limit_periods"] = 2.5;
        j["experiment"]["stall_half_periods"] = std::nextafter(1.0, 2.0);
        j["experiment"]["max_time_ratio"] = std::nextafter(1.0, 2.0);
        j["experiment"]["max_bias_fraction"] = 5e-324;
      },
      [](json& j) {
        j["design"] = json{{"omega_rad_s", std::nextafter(10.0, 0.0)},
                           {"inertia_margin", 0},
                           {"drag_margin", std::nextafter(1.0, 0.0)}};
      },
      [](json& j) {
        j["prior_model"] = json{{"inertia_v_rad_s2", 1e6},
                                {"quadratic_drag_v_rad_s2", 1e5},
                                {"linear_drag_v_rad_s", 1e5},
                                {"bias_torque_v_rad", -1e6}};
      },
      [](json& j) {
        j["prior_model"] = json{{"inertia_v_rad_s2", 1e-3},
                                {"quadratic_drag_v_rad_s2", 0},
                                {"linear_drag_v_rad_s", 0},
                                {"bias_torque_v_rad", 1e6}};
      },
      [](json& j) {
        j["initial_gains"] =
            json{{"k_i_v_rad_per_rad_s", 1e6},  {"k_p_v_rad_per_rad", 0},
                 {"k_d_v_rad_s_per_rad", 1e6},  {"drag_compensation_v_rad_s2", 1e5},
                 {"yaw_rate_limit_deg_s", 0.1}, {"bias_torque_v_rad", -1e6}};
      },
      [](json& j) {
        j["initial_gains"]["k_i_v_rad_per_rad_s"] = 5e-324;
        j["initial_gains"]["k_p_v_rad_per_rad"] = 1e6;
        j["initial_gains"]["k_d_v_rad_s_per_rad"] = 0;
        j["initial_gains"]["yaw_rate_limit_deg_s"] = 1000;
      },
      [](json& j) {
        j["simulation"]["wave"] = json{{"torque_std_v_rad", 0}, {"correlation_time_s", 3600}};
        j["simulation"]["integration_step_s"] = 0.001;
        j["simulation"]["initial_heading_deg"] = std::nextafter(360.0, 0.0);
        j["simulation"]["initial_yaw_rate_deg_s"] = -90;
        j["simulation"]["seed"] = 0;
      },
      [](json& j) {
        j["simulation"]["truth"] = json{{"inertia_v_rad_s2", 1e6},
                                        {"quadratic_drag_v_rad_s2", 1e5},
                                        {"linear_drag_v_rad_s", 1e5},
                                        {"bias_torque_v_rad", 1e6}};
        j["simulation"]["wave"]["torque_std_v_rad"] = 1e6;
        j["simulation"]["initial_yaw_rate_deg_s"] = 90;
      },
      [](json& j) {
        j["safety"] = json{{"ground_link_timeout_s", 2}, {"command_max_age_s", 600}};
        j["dds"]["domain_id"] = 0;
      },
      [](json& j) {
        j["safety"]["ground_link_timeout_s"] = 3600;
        j["recording"] = json{{"rotate_mb", 1e6},
                              {"rotate_minutes", 1440},
                              {"min_free_mb", 1e7},
                              {"max_total_mb", 1e7}};
      },
      [](json& j) { j["recording"]["max_total_mb"] = j["recording"]["rotate_mb"]; },
      [](json& j) { j["recording"]["max_total_mb"] = 0; },
      [](json& j) { j["recording"]["min_free_mb"] = 0; },
  };
  for (std::size_t i = 0; i < edits.size(); ++i) {
    json j = charlie_json();
    edits[i](j);
    EXPECT_NO_THROW(parse_config(j.dump(), "inline.json")) << "edit " << i << ": " << [&] {
      try {
        parse_config(j.dump(), "inline.json");
      } catch (const std::exception& e) {
        return std::string(e.what());
      }
      return std::string();
    }();
  }
}

TEST_F(ConfigTest, SafetyKeys) {
  json file = charlie_json();
  file["safety"] = json{{"ground_link_timeout_s", 4},
                        {"manual_link_loss", "idle"},
                        {"heading_hold_link_loss", "idle"},
                        {"command_max_age_s", 0.5}};
  AgentConfig c = parse_config(file.dump(), "inline.json");
  EXPECT_DOUBLE_EQ(c.safety.ground_link_timeout_s, 4.0);
  EXPECT_EQ(c.safety.manual_link_loss, LinkLossAction::kIdle);
  EXPECT_EQ(c.safety.heading_hold_link_loss, LinkLossAction::kIdle);
  EXPECT_DOUBLE_EQ(c.safety.command_max_age_s, 0.5);

  c = load_config(kCharlie);
  EXPECT_EQ(c.safety.manual_link_loss, LinkLossAction::kHeadingHold);
  EXPECT_EQ(c.safety.heading_hold_link_loss, LinkLossAction::kContinue);
  EXPECT_DOUBLE_EQ(c.safety.command_max_age_s, 3.0);
  const json shipped = charlie_json()["safety"];
  EXPECT_EQ(shipped, (json{{"ground_link_timeout_s", 10},
                           {"manual_link_loss", "heading_hold"},
                           {"heading_hold_link_loss", "continue"},
                           {"command_max_age_s", 3}}));

  EXPECT_EQ(
      error_for([](json& j) { j["safety"]["manual_link_loss"] = "continue"; }),
      file_ + ": safety.manual_link_loss must be \"heading_hold\" or \"idle\", got \"continue\"");
  EXPECT_EQ(error_for([](json& j) { j["safety"]["heading_hold_link_loss"] = 1; }),
            file_ + ": safety.heading_hold_link_loss must be \"continue\" or \"idle\", got 1");
  EXPECT_EQ(error_for([](json& j) { j["safety"]["command_max_age_s"] = 0; }),
            file_ + ": safety.command_max_age_s must be in (0, 600], got 0");
  EXPECT_EQ(error_for([](json& j) { j["safety"]["command_max_age_s"] = 601; }),
            file_ + ": safety.command_max_age_s must be in (0, 600], got 601");
  EXPECT_NE(error_for([](json& j) { j["safety"]["link_loss"] = "idle"; })
                .find(file_ + ": unknown key safety.link_loss (expected one of: "
                              "ground_link_timeout_s, manual_link_loss"),
            std::string::npos);
}

TEST_F(ConfigTest, ExperimentEndRule) {
  AgentConfig c = load_config(kCharlie);
  EXPECT_EQ(c.identification.end_rule, EndRule::kIntervals);
  EXPECT_DOUBLE_EQ(c.identification.interval_target, 0.02);
  json file = charlie_json();
  file["experiment"].erase("end_rule");
  file["experiment"].erase("interval_target");
  c = parse_config(file.dump(), "inline.json");  // optional: the defaults
  EXPECT_EQ(c.identification.end_rule, EndRule::kIntervals);
  EXPECT_DOUBLE_EQ(c.identification.interval_target, 0.02);
  file["experiment"]["end_rule"] = "consistency";
  file["experiment"]["interval_target"] = 0.05;
  c = parse_config(file.dump(), "inline.json");
  EXPECT_EQ(c.identification.end_rule, EndRule::kConsistency);
  EXPECT_DOUBLE_EQ(c.identification.interval_target, 0.05);
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["end_rule"] = "soon"; }),
            file_ + ": experiment.end_rule must be \"intervals\" or \"consistency\", got \"soon\"");
  EXPECT_EQ(error_for([](json& j) { j["experiment"]["interval_target"] = 0; }),
            file_ + ": experiment.interval_target must be in [0.001, 0.5], got 0");
}

TEST_F(ConfigTest, CompassOutages) {
  json file = charlie_json();
  EXPECT_TRUE(parse_config(file.dump(), "inline.json").simulation.compass_outages.empty());
  file["simulation"]["compass_outages"] = json::array(
      {json{{"start_s", 0}, {"duration_s", 0.5}}, json{{"start_s", 30}, {"duration_s", 12}}});
  const AgentConfig c = parse_config(file.dump(), "inline.json");
  ASSERT_EQ(c.simulation.compass_outages.size(), 2u);
  EXPECT_DOUBLE_EQ(c.simulation.compass_outages[0].start_s, 0.0);
  EXPECT_DOUBLE_EQ(c.simulation.compass_outages[0].duration_s, 0.5);
  EXPECT_DOUBLE_EQ(c.simulation.compass_outages[1].start_s, 30.0);
  EXPECT_DOUBLE_EQ(c.simulation.compass_outages[1].duration_s, 12.0);

  const auto with = [](json outages) {
    return [outages](json& j) { j["simulation"]["compass_outages"] = outages; };
  };
  EXPECT_EQ(error_for(with(json::array({json{{"start_s", 0}, {"duration_s", 1}},
                                        json{{"start_s", 5}, {"duration_s", 0}}}))),
            file_ + ": simulation.compass_outages[1].duration_s must be > 0, got 0");
  EXPECT_EQ(error_for(with(json::array({json{{"start_s", -1}, {"duration_s", 1}}}))),
            file_ + ": simulation.compass_outages[0].start_s must be >= 0, got -1");
  EXPECT_EQ(error_for(with(json::array({json{{"start_s", 1}}}))),
            file_ + ": missing required key simulation.compass_outages[0].duration_s");
  EXPECT_EQ(error_for(with(json::array({json{{"start_s", 1}, {"duration_s", 1}}, 5}))),
            file_ + ": simulation.compass_outages[1] must be an object, got 5");
  EXPECT_NE(error_for(with(json::array({json{{"start", 1}, {"duration_s", 1}}})))
                .find(file_ + ": unknown key simulation.compass_outages[0].start "),
            std::string::npos);
  EXPECT_EQ(error_for(with(json{{"start_s", 1}, {"duration_s", 1}})),
            file_ +
                ": simulation.compass_outages must be an array of at most 16 objects, got "
                "{\"duration_s\":1,\"start_s\":1}");
  const json seventeen(17, json{{"start_s", 1}, {"duration_s", 1}});
  EXPECT_EQ(error_for(with(seventeen)),
            file_ + ": simulation.compass_outages must be an array of at most 16 objects, got " +
                seventeen.dump().substr(0, 64) + "...");
  file["simulation"]["compass_outages"] = json(16, json{{"start_s", 1}, {"duration_s", 1}});
  EXPECT_EQ(parse_config(file.dump(), "inline.json").simulation.compass_outages.size(), 16u);
}

TEST_F(ConfigTest, OverridesReplaceTheKeys) {
  AgentConfig c = load_config(kCharlie);
  ConfigOverrides o;
  apply_overrides(c, o);
  EXPECT_EQ(c.vehicle_id, "charlie");
  EXPECT_TRUE(c.recording.enabled);

  o.domain_id = 232;
  o.vehicle_id = "boat_2-B";
  o.state_dir = "var/../gains";
  o.record_dir = "/data/logs/";
  o.no_record = true;
  apply_overrides(c, o);
  EXPECT_EQ(c.dds.domain_id, 232);
  EXPECT_EQ(c.vehicle_id, "boat_2-B");
  // Relative to the current directory, not to the configuration file.
  EXPECT_EQ(c.state_dir, (fs::current_path() / "gains").string());
  EXPECT_EQ(c.recording.directory, "/data/logs/");
  EXPECT_FALSE(c.recording.enabled);
}

TEST_F(ConfigTest, OverridesGetTheChecksOfTheirKeys) {
  const AgentConfig original = load_config(kCharlie);
  const auto error_for_override = [&](const ConfigOverrides& o) {
    AgentConfig c = original;
    try {
      apply_overrides(c, o);
    } catch (const ConfigError& e) {
      // Nothing is applied when one option is refused.
      EXPECT_EQ(c.vehicle_id, original.vehicle_id);
      EXPECT_EQ(c.dds.domain_id, original.dds.domain_id);
      EXPECT_EQ(c.state_dir, original.state_dir);
      EXPECT_EQ(c.recording.directory, original.recording.directory);
      EXPECT_EQ(c.recording.enabled, original.recording.enabled);
      return std::string(e.what());
    }
    ADD_FAILURE() << "no ConfigError";
    return std::string();
  };
  ConfigOverrides o;
  o.no_record = true;
  o.domain_id = 233;
  EXPECT_EQ(error_for_override(o), "--domain must be an integer in [0, 232], got 233");
  o.domain_id = -1;
  EXPECT_EQ(error_for_override(o), "--domain must be an integer in [0, 232], got -1");
  o.domain_id.reset();

  o.vehicle_id = "char lie";
  EXPECT_EQ(error_for_override(o),
            "--vehicle must be 1 to 64 letters, digits, '_' or '-', got \"char lie\"");
  o.vehicle_id = "";
  EXPECT_EQ(error_for_override(o),
            "--vehicle must be 1 to 64 letters, digits, '_' or '-', got \"\"");
  o.vehicle_id = std::string(300, 'v');
  EXPECT_EQ(error_for_override(o), "--vehicle must be 1 to 64 letters, digits, '_' or '-', got \"" +
                                       std::string(64, 'v') + "...\" (300 characters)");
  o.vehicle_id = std::string(65, 'v');
  EXPECT_NE(error_for_override(o).find("(65 characters)"), std::string::npos);
  o.vehicle_id = "bad\xff";
  EXPECT_EQ(error_for_override(o),
            "--vehicle must be 1 to 64 letters, digits, '_' or '-', got \"bad\xEF\xBF\xBD\"");
  o.vehicle_id.reset();

  o.state_dir = "";
  EXPECT_EQ(error_for_override(o), "--state-dir must be a non-empty path, got \"\"");
  o.state_dir.reset();
  o.record_dir = "";
  EXPECT_EQ(error_for_override(o), "--record-dir must be a non-empty path, got \"\"");

  // The same rule as the file's key, word for word.
  EXPECT_EQ(error_for([](json& j) { j["vehicle_id"] = std::string(300, 'v'); }),
            file_ + ": vehicle_id must be 1 to 64 letters, digits, '_' or '-', got \"" +
                std::string(64, 'v') + "...\" (300 characters)");
}

// The smallest prior inertia the file allows, written out from config/README.md.
double min_prior_inertia(double k_rr, double k_r, double control_rate_hz) {
  const double full_rudder_torque = 36.0 * deg_to_rad(35.0);
  const double rate = k_rr > 0.0 ? std::max(0.5, std::sqrt(full_rudder_torque / k_rr)) : 0.5;
  return std::max(1e-3, (k_r + 2.0 * k_rr * rate) / control_rate_hz);
}

// For every corner of the allowed box of the Kalman filter's inputs, the filter runs
// Charlie (the shipped vessel, servo and compass) under full rudder, reversed every 10 s,
// for three minutes and its estimate stays finite. Without the bounds, 1e-300 for the prior
// inertia or 1e300 for the torque noise gives NaN within the first step.
TEST_F(ConfigTest, KalmanFilterStaysFiniteAtEveryCornerOfTheAllowedBox) {
  int corners = 0;
  for (const double k_rr : {0.0, 1e5}) {
    for (const double k_r : {0.0, 1e5}) {
      for (const auto& [compass_hz, control_hz] :
           {std::pair{0.1, 1.0}, {0.1, 100.0}, {100.0, 1.0}, {100.0, 100.0}}) {
        for (const bool smallest_inertia : {true, false}) {
          for (const double torque_noise : {1e-3, 36.0 * deg_to_rad(35.0)}) {
            for (const double compass_noise_deg : {0.01, 10.0}) {
              json j = charlie_json();
              const double inertia =
                  smallest_inertia ? min_prior_inertia(k_rr, k_r, control_hz) * (1.0 + 1e-12) : 1e6;
              j["control_rate_hz"] = control_hz;
              j["compass"]["rate_hz"] = compass_hz;
              j["compass"]["stale_s"] = 60;
              j["compass"]["noise_std_deg"] = compass_noise_deg;
              j["estimator"]["torque_noise_std_v_rad"] = torque_noise;
              j["prior_model"] = json{{"inertia_v_rad_s2", inertia},
                                      {"quadratic_drag_v_rad_s2", k_rr},
                                      {"linear_drag_v_rad_s", k_r},
                                      {"bias_torque_v_rad", 0}};
              const AgentConfig c = parse_config(j.dump(), "corner.json");
              const AutopilotConfig& a = c.autopilot;
              // As the autopilot builds it.
              KalmanYawEstimator kf(
                  KalmanConfig{a.prior_model, a.compass_noise_std_rad, a.torque_noise_std, 0.1});
              SimulatedVessel vessel(c.simulation);
              const double dt_s = 1.0 / c.control_rate_hz;
              std::uint64_t seen = 0;
              bool finite = true;
              for (int k = 0; k * dt_s < 180.0 && finite; ++k) {
                const double rudder_rad =
                    (std::fmod(k * dt_s, 20.0) < 10.0 ? 1.0 : -1.0) * a.rudder_max_rad;
                const CompassSample& s = vessel.compass();
                const HeadingEstimate e =
                    kf.update(s.seq != seen ? &s : nullptr, a.propeller_n2 * rudder_rad, dt_s);
                seen = s.seq;
                finite = std::isfinite(e.heading_rad) && std::isfinite(e.yaw_rate_rps) &&
                         kf.covariance().allFinite();
                vessel.command_rudder(rudder_rad);
                vessel.advance(dt_s);
              }
              EXPECT_TRUE(finite) << "I_r " << inertia << " k_rr " << k_rr << " k_r " << k_r
                                  << " compass " << compass_hz << " Hz control " << control_hz
                                  << " Hz torque noise " << torque_noise << " compass noise "
                                  << compass_noise_deg << " deg";
              ++corners;
            }
          }
        }
      }
    }
  }
  EXPECT_EQ(corners, 128);
  // The smallest inertia is the bound: a little less is refused.
  json j = charlie_json();
  j["prior_model"]["inertia_v_rad_s2"] = min_prior_inertia(800.0, 0.0, 8.0) * (1.0 - 1e-9);
  EXPECT_NE(error_for_text(j.dump()).find("prior_model.inertia_v_rad_s2 must be in [100, "),
            std::string::npos);
}

}  // namespace
// Design settings that would make every design fail are refused at load, naming the key;
// just inside the bound a design succeeds.
TEST_F(ConfigTest, DesignSettingsThatCanNeverDesignAreRefused) {
  const std::string zero_drag = error_for([](json& j) { j["design"]["drag_margin"] = 0; });
  EXPECT_NE(zero_drag.find("design.drag_margin must be in (0, 1)"), std::string::npos) << zero_drag;
  const std::string fast = error_for([](json& j) { j["design"]["omega_rad_s"] = 10; });
  EXPECT_NE(fast.find("design.omega_rad_s must be in (0, 10)"), std::string::npos) << fast;
  const std::string margin = error_for([](json& j) { j["design"]["inertia_margin"] = 0.8334; });
  EXPECT_NE(margin.find("design.inertia_margin must be in [0, 0.83"), std::string::npos) << margin;
  json ok = charlie_json();
  ok["design"]["inertia_margin"] = 0.8333;
  write(ok.dump());
  const AgentConfig c = load_config(file_);
  YawModel model{285.5, 1140.4, 0.0, 0.0};
  const Result<HeadingGains> g = design_gains(model, c.autopilot.design);
  ASSERT_TRUE(g.ok()) << g.error();
  EXPECT_GT(g->yaw_rate_limit_rps, 0.0);
}

}  // namespace helmtune::agent
