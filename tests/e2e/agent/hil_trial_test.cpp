// The whole field chain at the desk: helmtune-vessel behind an NMEA compass/GPS pty and a
// Maestro pty (with a rudder-angle sensor), helmtune-agent with its field drivers on them,
// and a test client on DDS running a trial: hold, relay experiment, approval, validation
// step. Real time (arrival stamps), about three minutes: ctest label "hil".
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>

#include "helmtune/io/serial_port.hpp"
#include "helmtune/test_support/process.hpp"
#include "helmtune/test_support/pty_pair.hpp"
#include "helmtune/test_support/scratch_dir.hpp"

#include "agent_harness.hpp"

namespace {

using namespace helmtune::agent_test;
namespace fs = std::filesystem;
namespace msg = helmtune::msg;
using helmtune::test_support::ChildProcess;
using helmtune::test_support::PtyPair;
using helmtune::test_support::ScratchDir;
using namespace std::chrono_literals;

TEST_F(AgentFixture, HilTrialOnTheVesselProcessMatchesTheSimulation) {
  const fs::path compass = dir_ / "compass", maestro = dir_ / "maestro";
  // The shipped vessel as it is (the fixture's default is an ideal servo in calm water):
  // 40 deg/s servo, noisy 2 Hz compass, waves.
  config_["rudder"]["rate_deg_s"] = 40.0;
  config_["simulation"]["wave"]["torque_std_v_rad"] = 0.3;
  config_["vehicle"] = {
      {"heading", {{"source", "nmea_serial"}, {"device", compass.string()}, {"baud", 4800}}},
      {"rudder",
       {{"actuator", "maestro"},
        {"device", maestro.string()},
        {"baud", 115200},
        {"channel", 0},
        {"centre_us", 1500},
        {"us_per_deg", 14},
        {"feedback_channel", 5},
        {"feedback_centre_counts", 512},
        {"feedback_counts_per_deg", 8}}},
      {"speed_band_mps", 0.5}};
  const std::string cfg = write_config(config_);
  ChildProcess vessel(
      {HELMTUNE_VESSEL, "--config", cfg, "--nmea-pty", compass.string(), "--maestro-pty",
       maestro.string(), "--feedback-channel", "5", "--us-per-deg", "14", "--sog-kn", "3.0"},
      dir_ / "vessel.log");
  for (int i = 0; i < 200 && !(fs::exists(compass) && fs::exists(maestro)); ++i) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(fs::exists(compass) && fs::exists(maestro)) << "the vessel made no ptys";
  start_agent(1.0, cfg);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();

  // Both devices up, the compass fresh, the GPS speed in telemetry.
  const auto up = client.wait_for(
      client.status_r,
      [](auto& s) {
        if (s.devices().size() != 2 || !s.compass_healthy()) return false;
        for (const auto& d : s.devices()) {
          if (!d.connected()) return false;
        }
        return true;
      },
      15s);
  ASSERT_TRUE(up.has_value()) << agent_log();
  EXPECT_FALSE(up->simulated());
  EXPECT_EQ(up->devices()[0].bad_checksum(), 0u);
  EXPECT_GT(up->devices()[0].sentences_ok(), 0u);

  ASSERT_TRUE(accepted(client.heading(90.0))) << agent_log();
  const auto held = client.wait_for(
      client.telemetry_r, [](auto& t) { return t.loop_time_s() > 30.0; }, 40s);
  ASSERT_TRUE(held.has_value());
  EXPECT_EQ(held->mode(), msg::MODE_HEADING_HOLD);
  EXPECT_NEAR(held->speed_over_ground_mps(), 3.0 * 1852.0 / 3600.0, 0.01);
  // Dead-reckoned along the true heading: the course is the heading, within its wander.
  EXPECT_LT(
      std::abs(std::remainder(held->course_over_ground_rad() - held->heading_rad(), 2.0 * M_PI)),
      rad(5.0));
  ASSERT_TRUE(held->rudder_measured());
  // The sensor reads the rudder the servo reached: within a few degrees of the command.
  EXPECT_NEAR(held->rudder_measured_rad(), held->rudder_cmd_rad(), rad(5.0));
  EXPECT_LT(std::abs(held->heading_error_rad()), rad(3.0));

  ASSERT_TRUE(accepted(client.send(msg::CMD_START_EXPERIMENT))) << agent_log();
  const auto proposal = client.wait_for(
      client.proposal_r, [](auto& p) { return p.state() == msg::PROPOSAL_PENDING; }, 200s);
  ASSERT_TRUE(proposal.has_value()) << agent_log();
  // The same figures as the in-process simulation (agent_process_test.cpp): the refined
  // model against the vessel's truth, config/charlie.json's simulation.
  EXPECT_EQ(proposal->method(), msg::METHOD_REFINED) << proposal->fit().warning();
  EXPECT_NEAR(proposal->inertia() / 285.51, 1.0, 0.05);
  EXPECT_NEAR(proposal->quadratic_drag() / 1140.4, 1.0, 0.15);
  EXPECT_NEAR(proposal->bias_torque(), 1.0996, 0.02 * 36.0 * rad(25.0));
  EXPECT_GT(proposal->paper_df().inertia().value() / 285.51, 1.10);  // the DF's servo bias
  EXPECT_NEAR(proposal->predicted_first_max_s(), 14.7, 0.05 * 14.7);

  ASSERT_TRUE(accepted(client.decide(msg::CMD_APPROVE_PROPOSAL, proposal->proposal_id())))
      << agent_log();
  client.telemetry_r.take_all();  // samples queued while the experiment ran
  const double approved_s = client
                                .wait_for(
                                    client.telemetry_r, [](auto&) { return true; }, 2s)
                                ->loop_time_s();
  client.wait_for(
      client.telemetry_r, [&](auto& t) { return t.loop_time_s() > approved_s + 25.0; }, 35s);
  msg::Command validate;
  validate.kind(msg::CMD_VALIDATE_STEP);
  ASSERT_TRUE(accepted(client.send(validate))) << agent_log();
  const auto judged = client.wait_for(
      client.gains_r,
      [](auto& g) {
        return g.validation().state() == msg::VALIDATION_INSIDE ||
               g.validation().state() == msg::VALIDATION_OUTSIDE;
      },
      80s);
  ASSERT_TRUE(judged.has_value()) << agent_log();
  const msg::StepValidation& v = judged->validation();
  EXPECT_NEAR(v.rise_ratio().measured(), proposal->predicted_kf().rise_ratio(), 0.3) << v.summary();
  EXPECT_LT(v.overshoot().measured(), 0.10) << v.summary();
  EXPECT_EQ(stop_agent(SIGTERM), 0) << agent_log();
  EXPECT_EQ(vessel.stop(SIGTERM), 0);  // a clean exit
}

// "$HCHDT,<deg>,T*hh\r\n"
std::string hdt(double deg) {
  char body[32];
  std::snprintf(body, sizeof body, "HCHDT,%.1f,T", deg);
  unsigned sum = 0;
  for (const char* p = body; *p; ++p) sum ^= static_cast<unsigned char>(*p);
  char line[48];
  std::snprintf(line, sizeof line, "$%s*%02X\r\n", body, sum);
  return line;
}

// The compass unplugged under a holding agent: FAILSAFE within compass.stale_s, the device
// reported DOWN; plugged in again: healthy without a restart, reconnect counted, and the
// operator's heading holds again. The Maestro is the vessel process's; the compass is a
// socat pair this test writes HDT into at 2 Hz.
TEST_F(AgentFixture, UnpluggedCompassFailsSafeAndRecoversWithoutARestart) {
  ScratchDir scratch("helmtune-hil-unplug");
  PtyPair compass(scratch, "compass");
  ASSERT_TRUE(compass.start());
  const fs::path maestro = dir_ / "maestro";
  config_["rudder"]["rate_deg_s"] = 40.0;  // the shipped vessel, not the fixture's ideal servo
  config_["simulation"]["wave"]["torque_std_v_rad"] = 0.3;
  config_["vehicle"] = {
      {"heading", {{"source", "nmea_serial"}, {"device", compass.a()}, {"retry_s", 0.2}}},
      {"rudder", {{"actuator", "maestro"}, {"device", maestro.string()}}}};
  const std::string cfg = write_config(config_);
  ChildProcess vessel(
      {HELMTUNE_VESSEL, "--config", cfg, "--maestro-pty", maestro.string(), "--us-per-deg", "14"},
      dir_ / "vessel.log");
  for (int i = 0; i < 200 && !fs::exists(maestro); ++i) std::this_thread::sleep_for(20ms);
  start_agent(1.0, cfg);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();

  std::atomic<bool> writing{true};
  auto writer = [&] {
    helmtune::io::SerialPort port(compass.b(), 4800);
    while (writing) {
      if (port.write_all(hdt(90.0), 200).status != helmtune::io::IoStatus::kOk) return;
      std::this_thread::sleep_for(500ms);
    }
  };
  // Joined however the test ends.
  struct Feed {
    Feed(std::atomic<bool>& flag, std::thread thread) : on(flag), t(std::move(thread)) {}
    Feed(const Feed&) = delete;
    Feed& operator=(const Feed&) = delete;
    std::atomic<bool>& on;
    std::thread t;
    ~Feed() {
      on = false;
      if (t.joinable()) t.join();
    }
  };
  std::optional<Feed> feed;
  feed.emplace(writing, std::thread(writer));
  const auto healthy = client.wait_for(
      client.status_r,
      [](auto& s) {
        return s.compass_healthy() && s.devices().size() == 2 && s.devices()[0].connected() &&
               s.devices()[1].connected();
      },
      10s);
  ASSERT_TRUE(healthy.has_value()) << agent_log();
  ASSERT_TRUE(accepted(client.heading(90.0))) << agent_log();

  feed.reset();
  compass.kill();
  const auto unplugged = std::chrono::steady_clock::now();
  const auto failsafe = client.wait_for(
      client.telemetry_r, [](auto& t) { return t.mode() == msg::MODE_FAILSAFE; }, 6s);
  ASSERT_TRUE(failsafe.has_value()) << agent_log();
  const double after_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - unplugged).count();
  EXPECT_LT(after_s, 2.0 + 1.0);  // compass.stale_s 2 s, plus a sample period
  EXPECT_DOUBLE_EQ(failsafe->rudder_cmd_rad(), 0.0);
  const auto down = client.wait_for(
      client.status_r, [](auto& s) { return !s.devices().empty() && !s.devices()[0].connected(); },
      5s);
  ASSERT_TRUE(down.has_value()) << agent_log();
  EXPECT_NE(down->warning().find(compass.a()), std::string::npos) << down->warning();

  ASSERT_TRUE(compass.start());
  writing = true;
  feed.emplace(writing, std::thread(writer));
  const auto back = client.wait_for(
      client.status_r,
      [](auto& s) { return s.compass_healthy() && s.devices()[0].reconnects() == 1; }, 10s);
  ASSERT_TRUE(back.has_value()) << agent_log();
  EXPECT_TRUE(accepted(client.heading(90.0))) << agent_log();
  const auto hold = client.wait_for(
      client.telemetry_r, [](auto& t) { return t.mode() == msg::MODE_HEADING_HOLD; }, 5s);
  EXPECT_TRUE(hold.has_value());
  feed.reset();
  EXPECT_EQ(stop_agent(SIGTERM), 0) << agent_log();
}

}  // namespace
