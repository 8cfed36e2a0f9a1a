// Agent configuration: config/charlie.json loads to the reference Charlie, and every kind of
// bad file is refused with a message naming the file, the key and the value.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "helmtune/agent/config.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/trial.hpp"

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
  EXPECT_DOUBLE_EQ(a.design.omega_rps, ref_a.design.omega_rps);
  EXPECT_DOUBLE_EQ(a.design.inertia_margin, ref_a.design.inertia_margin);
  EXPECT_DOUBLE_EQ(a.design.drag_margin, ref_a.design.drag_margin);

  EXPECT_DOUBLE_EQ(c.safety.ground_link_timeout_s, 10.0);
  EXPECT_EQ(c.dds.domain_id, 0);
  EXPECT_EQ(c.dds.profiles_file, "");
  EXPECT_FALSE(c.dds.network);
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
  EXPECT_EQ(e, file_ + ": missing required key simulation");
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
            file_ + ": compass.rate_hz must be in (0, 100], got 0");
  EXPECT_EQ(error_for([](json& j) { j["simulation"]["integration_step_s"] = 0.5; }),
            file_ + ": simulation.integration_step_s must be in (0, 0.1], got 0.5");
  EXPECT_EQ(error_for([](json& j) { j["prior_model"]["inertia_v_rad_s2"] = -200; }),
            file_ + ": prior_model.inertia_v_rad_s2 must be > 0, got -200");
  EXPECT_EQ(error_for([](json& j) { j["dds"]["domain_id"] = 300; }),
            file_ + ": dds.domain_id must be an integer in [0, 232], got 300");
  EXPECT_EQ(error_for([](json& j) { j["status_rate_hz"] = 20; }),
            file_ + ": status_rate_hz must be in (0, 8] (control_rate_hz), got 20");
  EXPECT_EQ(error_for([](json& j) { j["recording"]["rotate_mb"] = 0; }),
            file_ + ": recording.rotate_mb must be in (0, 1e+06], got 0");
  EXPECT_EQ(error_for([](json& j) { j["recording"]["enabled"] = "yes"; }),
            file_ + ": recording.enabled must be true or false, got \"yes\"");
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

}  // namespace
}  // namespace helmtune::agent
