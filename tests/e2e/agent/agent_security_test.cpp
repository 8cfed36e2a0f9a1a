// DDS Security end to end: a fleet keystore made by helmtune-certs, the agent with its vehicle
// identity, and in the same run an authorised station, an unauthenticated participant, a
// station posing as another and a viewer. Also identities the agent must refuse at start and
// publishers that may not pose as the vehicle.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "agent_harness.hpp"
#include "helmtune/test_support/process.hpp"

namespace helmtune::agent_test {
namespace {

namespace ts = helmtune::test_support;

constexpr int kHostile = 1000;  // commands from each hostile sender

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// One keystore per test process: making keys takes a while, every test reads it.
class SecureAgent : public AgentFixture {
 protected:
  static void SetUpTestSuite() {
    keys_ = new fs::path(fs::temp_directory_path() /
                         ("helmtune-security-test-" + std::to_string(getpid())));
    fs::remove_all(*keys_);
    fs::create_directories(*keys_);
    const std::string vehicle = "itest" + std::to_string(getpid());  // the fixture's vehicle_
    const fs::path fleet = *keys_ / "fleet.json";
    std::ofstream(fleet) << nlohmann::json{
        {"fleet", "security-test"},
        {"vehicles", {vehicle, "otherboat"}},
        {"stations", {"operator", "ctl"}},
        {"viewers", {"desk"}},
        {"replays",
         {"desk-replay"}}}.dump(2);
    const ts::ProgramResult made =
        ts::run_program({HELMTUNE_CERTS, "create", fleet.string(), (*keys_ / "fleet").string()});
    ASSERT_EQ(made.status, 0) << made.out << made.err;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*keys_);
    delete keys_;
    keys_ = nullptr;
  }

  static std::string identity(const std::string& name) {
    return (*keys_ / "fleet" / "identities" / name).string();
  }
  static fs::path ca_dir() { return *keys_ / "fleet" / "ca"; }

  void SetUp() override {
    AgentFixture::SetUp();
    config_["dds"]["security"]["directory"] = identity(vehicle_);
  }

  // The agent's latest status, sending heartbeats meanwhile.
  std::optional<msg::AgentStatus> status_after(Client& client, std::int64_t after_ns) {
    return client.wait_for(
        client.status_r, [&](auto& s) { return s.stamp_ns() > after_ns; }, 5s);
  }

  static fs::path* keys_;
};

fs::path* SecureAgent::keys_ = nullptr;

// 1000 commands each from an unauthenticated participant, a station sending under the
// operator's name (with its session and next ids, the pre-sent id attack) and a viewer reach
// nothing, while the operator's experiment and approval go through.
TEST_F(SecureAgent, OnlyTheAuthorisedStationCommandsTheBoat) {
  start_agent(40.0);
  Client op(vehicle_, "operator", identity("operator"));
  ASSERT_TRUE(op.wait_matched()) << agent_log();
  ASSERT_TRUE(accepted(op.heading(90.0))) << agent_log();

  // Unauthenticated: no certificate at all. Its writer never matches the secure agent.
  std::uint64_t intruder_sent = 0;
  {
    const tp::Node intruder(tp::station_options(test_domain(), "intruder"));
    tp::Writer<msg::Command> w(intruder);
    tp::Writer<msg::Heartbeat> hb(intruder);
    EXPECT_FALSE(w.wait_for_matched(1, 3s));
    for (int i = 0; i < kHostile; ++i) {
      msg::Command c;
      c.vehicle_id(vehicle_);
      c.sender("intruder");
      c.session(7);
      c.command_id(static_cast<std::uint64_t>(i) + 1);
      c.stamp_ns(mono_ns());
      c.kind(i % 2 == 0 ? msg::CMD_MANUAL_RUDDER : msg::CMD_SET_HEADING);
      c.rudder_rad(rad(35.0));
      c.heading_rad(rad(200.0));
      if (w.write(c)) ++intruder_sent;
      msg::Heartbeat h;
      h.vehicle_id(vehicle_);
      h.sender("intruder");
      h.session(7);
      h.stamp_ns(mono_ns());
      hb.write(h);
    }
  }
  EXPECT_EQ(intruder_sent, static_cast<std::uint64_t>(kHostile));  // DDS took them all

  // An authenticated station ("ctl") posing as "operator": same session, the next ids.
  {
    const tp::Node ctl([&] {
      tp::NodeOptions o = tp::station_options(test_domain(), "ctl");
      o.security_dir = identity("ctl");
      return o;
    }());
    tp::Writer<msg::Command> w(ctl);
    ASSERT_TRUE(w.wait_for_matched(1, 20s)) << agent_log();
    for (int i = 0; i < kHostile; ++i) {
      msg::Command c;
      c.vehicle_id(vehicle_);
      c.sender("operator");
      c.session(op.session());
      c.command_id(op.last_id() + 1 + static_cast<std::uint64_t>(i));
      c.stamp_ns(mono_ns());
      c.kind(msg::CMD_MANUAL_RUDDER);
      c.rudder_rad(rad(35.0));
      ASSERT_TRUE(w.write(c));
      if (i % 100 == 99) std::this_thread::sleep_for(20ms);  // within the agent's queue
    }
    ASSERT_TRUE(w.wait_for_acknowledgments(10s));
  }

  // A viewer may not even create a command writer: its own permissions refuse it.
  {
    const tp::Node desk([&] {
      tp::NodeOptions o = tp::station_options(test_domain(), "desk");
      o.security_dir = identity("desk");
      return o;
    }());
    EXPECT_THROW(tp::Writer<msg::Command>{desk}, std::runtime_error);
    tp::NodeOptions viewer = tp::station_options(test_domain(), "desk2");
    tp::set_viewer_role(viewer);
    viewer.security_dir = identity("desk");
    const tp::Node desk_viewer(viewer);
    EXPECT_THROW(tp::Writer<msg::Command>{desk_viewer}, std::runtime_error);
  }

  // The operator's next command id, the one the posing station pre-sent, still executes.
  const auto after = op.heading(100.0);
  ASSERT_TRUE(accepted(after)) << agent_log();
  EXPECT_EQ(after->command_id(), op.last_id());

  // The operator's own first command id again (a replayed repeat): answered with the first
  // reply, not executed again.
  msg::Command again;
  again.kind(msg::CMD_SET_HEADING);
  again.heading_rad(rad(90.0));
  again.command_id(1);
  again.stamp_ns(mono_ns());
  const auto repeated = op.send_as_is(again);
  ASSERT_TRUE(repeated.has_value()) << agent_log();
  EXPECT_EQ(repeated->result(), msg::RESULT_ACCEPTED);
  const std::int64_t answered_ns = mono_ns();
  const auto still = op.wait_for(
      op.telemetry_r, [&](auto& t) { return t.stamp_ns() > answered_ns + 500'000'000; }, 5s);
  ASSERT_TRUE(still.has_value());
  EXPECT_NEAR(still->reference_rad(), rad(100.0), 1e-9);

  // The operator's experiment and approval.
  op.wait_for(
      op.telemetry_r, [](auto& t) { return t.loop_time_s() > 40.0; }, 10s);
  ASSERT_TRUE(accepted(op.send(msg::CMD_START_EXPERIMENT))) << agent_log();
  const auto proposal = op.wait_for(
      op.proposal_r, [](auto& p) { return p.state() == msg::PROPOSAL_PENDING; }, 40s);
  ASSERT_TRUE(proposal.has_value()) << agent_log();
  op.wait_for(
      op.telemetry_r, [](auto& t) { return t.mode() == msg::MODE_HEADING_HOLD; }, 5s);
  ASSERT_TRUE(accepted(op.decide(msg::CMD_APPROVE_PROPOSAL, proposal->proposal_id())));
  const auto active = op.wait_for(
      op.gains_r, [&](auto& g) { return g.source_proposal_id() == proposal->proposal_id(); }, 5s);
  ASSERT_TRUE(active.has_value()) << agent_log();

  // What the agent counted: every posing command refused, none of the intruder's heard.
  const auto status = status_after(op, mono_ns());
  ASSERT_TRUE(status.has_value()) << agent_log();
  EXPECT_EQ(status->commands_refused_sender(), static_cast<std::uint64_t>(kHostile));
  EXPECT_EQ(status->security(), "identity " + vehicle_ + " (vehicle) of fleet security-test");
  // Never manual, never the intruder's 200 deg: the telemetry the agent recorded, all of it.
  const auto telemetry = recorded<msg::Telemetry>(dir_ / "logs", "helmtune/telemetry");
  ASSERT_GT(telemetry.size(), 100U);
  int manual = 0, intruder_heading = 0;
  for (const auto& t : telemetry) {
    if (t.mode() == msg::MODE_MANUAL) ++manual;
    if (std::abs(t.reference_rad() - rad(200.0)) < 1e-6) ++intruder_heading;
  }
  EXPECT_EQ(manual, 0);
  EXPECT_EQ(intruder_heading, 0);
  std::set<std::string> senders;
  for (const auto& c : recorded<msg::Command>(dir_ / "logs", "helmtune/command")) {
    senders.insert(c.sender());
  }
  EXPECT_EQ(senders, std::set<std::string>{"operator"});  // the refused are not recorded
  std::cout << "applied: operator's heading, experiment, approval; refused: " << kHostile << " of "
            << kHostile << " unauthenticated (never matched), " << status->commands_refused_sender()
            << " of " << kHostile << " posing as operator, viewer: no writer\n";
  EXPECT_NE(agent_log().find("commands/heartbeats refused: sent as 'operator' by station 'ctl'"),
            std::string::npos)
      << agent_log();
}

// A vehicle identity whose permissions were edited, or have expired, or a station's identity:
// the agent does not start, and says why.
TEST_F(SecureAgent, TamperedExpiredOrWrongIdentityIsRefusedAtStart) {
  // Tampered: one partition widened in the signed permissions.
  const fs::path tampered = dir_ / "tampered";
  fs::copy(identity(vehicle_), tampered);
  std::string p7s = slurp(tampered / "permissions.p7s");
  const std::string own = "vehicle/" + vehicle_;
  const std::size_t at = p7s.find(own);
  ASSERT_NE(at, std::string::npos);
  p7s.replace(at, own.size(), "vehicle/*" + std::string(own.size() - 9, ' '));
  std::ofstream(tampered / "permissions.p7s", std::ios::binary) << p7s;
  config_["dds"]["security"]["directory"] = tampered.string();
  start_agent(40.0, write_config(config_, "tampered.json"));
  EXPECT_EQ(wait_exit(20s), 1);
  EXPECT_NE(agent_log().find("cannot create DomainParticipant"), std::string::npos) << agent_log();
  EXPECT_NE(agent_log().find(tampered.string()), std::string::npos) << agent_log();

  // Expired: the same grant, validity ended in 2020, signed by the fleet CA itself.
  const fs::path expired = dir_ / "expired";
  fs::copy(identity(vehicle_), expired);
  std::string xml = slurp(expired / "permissions.xml");
  const std::size_t nb = xml.find("<not_before>");
  const std::size_t na_end = xml.find("</not_after>");
  ASSERT_NE(nb, std::string::npos);
  ASSERT_NE(na_end, std::string::npos);
  xml.replace(nb, na_end - nb,
              "<not_before>2019-01-01T00:00:00</not_before><not_after>2020-01-01T00:00:00");
  std::ofstream(expired / "permissions.xml") << xml;
  const ts::ProgramResult signed_ = ts::run_program(
      {"openssl", "smime", "-sign", "-text", "-in", (expired / "permissions.xml").string(), "-out",
       (expired / "permissions.p7s").string(), "-signer", (ca_dir() / "ca.cert.pem").string(),
       "-inkey", (ca_dir() / "ca.key.pem").string()});
  ASSERT_EQ(signed_.status, 0) << signed_.err;
  {
    tp::NodeOptions o = tp::vehicle_options(test_domain(), vehicle_);
    o.security_dir = expired.string();
    try {
      const tp::Node node(o);
      ADD_FAILURE() << "a participant with expired permissions was created";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("has expired or is not yet valid"), std::string::npos)
          << e.what();
    }
  }

  // A station's identity for the agent.
  config_["dds"]["security"]["directory"] = identity("operator");
  start_agent(40.0, write_config(config_, "station.json"));
  EXPECT_EQ(wait_exit(20s), 1);
  EXPECT_NE(agent_log().find("security identity 'operator' in " + identity("operator") +
                             " is a station; helmtune-agent needs a vehicle identity named '" +
                             vehicle_ + "'"),
            std::string::npos)
      << agent_log();
}

// Only the vehicle's own identity publishes as the vehicle: a station, another vehicle and an
// unauthenticated participant cannot, while the vehicle's telemetry reaches a viewer.
TEST_F(SecureAgent, AnImpostorCannotPublishAsTheVehicle) {
  auto secure = [&](tp::NodeOptions o, const std::string& who) {
    o.security_dir = identity(who);
    return o;
  };
  tp::NodeOptions viewer_options = tp::station_options(test_domain(), "desk");
  tp::set_viewer_role(viewer_options);
  const tp::Node viewer(secure(viewer_options, "desk"));
  tp::Reader<msg::Telemetry> seen(viewer);
  // The station's checked reader of the last part, made now so that its secure handshakes run
  // beside the others. A handshake here now and then never completes (Fast DDS 2.9; about one
  // run in twelve of this test alone), and then a wait for a match below fails after 40 s.
  const tp::Node station_view(secure(tp::station_options(test_domain(), "operator"), "operator"));
  tp::Reader<msg::Telemetry> checked(
      station_view, [](const msg::Telemetry& t, const std::optional<std::string>& partition) {
        return tp::vehicle_refusal(t.vehicle_id(), partition);
      });

  {  // gone before the handshakes below, which they would only slow down
    // A station's identity may not publish telemetry at all.
    const tp::Node station(secure(tp::station_options(test_domain(), "operator"), "operator"));
    EXPECT_THROW(tp::Writer<msg::Telemetry>{station}, std::runtime_error);
    // Another vehicle may not publish in this vehicle's partition.
    const tp::Node other(secure(tp::vehicle_options(test_domain(), vehicle_), "otherboat"));
    EXPECT_THROW(tp::Writer<msg::Telemetry>{other}, std::runtime_error);
  }

  // Unauthenticated, in the vehicle's partition: 1000 samples, none received.
  const tp::Node forger(tp::vehicle_options(test_domain(), vehicle_));
  tp::Writer<msg::Telemetry> forged(forger);
  // The vehicle itself: its samples arrive.
  const tp::Node boat(secure(tp::vehicle_options(test_domain(), vehicle_), vehicle_));
  tp::Writer<msg::Telemetry> real(boat);
  ASSERT_TRUE(seen.wait_for_matched(1, 40s));  // the viewer's, not only the station's
  EXPECT_FALSE(forged.wait_for_matched(1, 1s));
  int real_seen = 0, forged_seen = 0;
  for (std::uint32_t i = 0; i < kHostile; ++i) {
    msg::Telemetry t;
    t.vehicle_id(vehicle_);
    t.seq(i);
    t.heading_rad(1.0);
    forged.write(t);
    if (i % 10 == 0) {
      t.heading_rad(2.0);
      real.write(t);
      std::this_thread::sleep_for(2ms);
    }
  }
  const auto end = std::chrono::steady_clock::now() + 3s;
  while (std::chrono::steady_clock::now() < end && real_seen < kHostile / 10) {
    seen.wait_for_data(100ms);
    for (const auto& t : seen.take_all()) (t.heading_rad() == 2.0 ? real_seen : forged_seen)++;
  }
  EXPECT_EQ(forged_seen, 0);
  EXPECT_GE(real_seen, kHostile / 10 * 9 / 10);  // best effort on loopback: most of 100

  // Another boat, in its own partition, naming this vehicle in its samples: a station takes a
  // vehicle's messages only from that vehicle's partition (the ground station's check).
  const tp::Node other_boat(secure(tp::vehicle_options(test_domain(), "otherboat"), "otherboat"));
  tp::Writer<msg::Telemetry> posing(other_boat);
  ASSERT_TRUE(posing.wait_for_matched(1, 40s));
  ASSERT_TRUE(real.wait_for_matched(2, 40s));
  // Both writers matched by the station's reader, so every sample below reaches its check.
  ASSERT_TRUE(checked.wait_for_matched(2, 40s));
  // Headings of their own, so that a late sample of the first part (2.0) counts for neither.
  constexpr double kPosing = 3.0, kReal = 2.5;
  for (std::uint32_t i = 0; i < 100; ++i) {
    msg::Telemetry t;
    t.vehicle_id(vehicle_);
    t.seq(i);
    t.heading_rad(kPosing);
    posing.write(t);
    t.heading_rad(kReal);
    real.write(t);
    std::this_thread::sleep_for(2ms);
  }
  int from_vehicle = 0, from_other = 0;
  const auto until = std::chrono::steady_clock::now() + 3s;
  while (std::chrono::steady_clock::now() < until &&
         (from_vehicle < 90 || checked.refusals().count < 90)) {
    checked.wait_for_data(100ms);
    for (const auto& t : checked.take_all()) {
      if (t.heading_rad() == kReal) ++from_vehicle;
      if (t.heading_rad() == kPosing) ++from_other;
    }
  }
  EXPECT_EQ(from_other, 0);
  EXPECT_GE(from_vehicle, 90);
  EXPECT_GE(checked.refusals().count, 90U);
  EXPECT_EQ(checked.refusals().last,
            "'" + vehicle_ + "' published in partition 'vehicle/otherboat'");
  std::cout << "viewer received " << real_seen << " of " << kHostile / 10 << " from the vehicle, "
            << forged_seen << " of " << kHostile << " forged\n";
}

}  // namespace
}  // namespace helmtune::agent_test
