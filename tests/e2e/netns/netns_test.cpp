// Boat and shore as two hosts: the agent (shipped config, simulated vessel, real time) in
// the namespace "boat" with `--udp --peer <shore> --interface <its veth>`, helmtune-ctl in
// "shore" with `--udp --peer <boat>`, a veth pair between them (helmtune/test_support/
// netns.hpp). What it costs to join and to watch telemetry, a heading command under 20 %
// loss each way, and a 15 s cut during heading hold. Skipped, with the reason, where network
// namespaces cannot be made (not root, no `ip netns`). Label "netns".
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "helmtune/test_support/shell.hpp"
#include "netns_fixture.hpp"

namespace helmtune::netns_test {
namespace {

using test_support::NetnsPair;
using test_support::ProgramResult;

// (a) status and a heading command answered across the link; the bytes it takes to join and
// per second of 8 Hz telemetry.
TEST_F(NetnsLink, StatusAndHeadingAnsweredWithTheBytesTheyCost) {
  ASSERT_TRUE(start_agent()) << agent_log();
  EXPECT_NE(agent_log().find("dds: udp, no shared memory, peers " + link_->shore_address() +
                             ", interfaces " + link_->boat_address() + ", no multicast"),
            std::string::npos)
      << agent_log();

  const NetnsPair::Bytes before = link_->boat_bytes();
  const ProgramResult status = ctl({"status"}, 20.0);
  const NetnsPair::Bytes after = link_->boat_bytes();
  ASSERT_EQ(status.status, 0) << status.out << status.err;
  EXPECT_NE(status.out.find("vehicle=charlie"), std::string::npos) << status.out;
  const std::uint64_t join_bytes = after.total() - before.total();
  figure("status over udp: answered in " + std::to_string(status.seconds) + " s, " +
         std::to_string(join_bytes) + " bytes on the link (boat sent " +
         std::to_string(after.sent - before.sent) + ", received " +
         std::to_string(after.received - before.received) + ")");
  EXPECT_LT(status.seconds, 10.0);
  EXPECT_GT(join_bytes, 2000U);    // discovery and the samples did cross the veth
  EXPECT_LT(join_bytes, 400000U);  // generous: a join must not cost a slow radio minutes

  const ProgramResult heading = ctl({"heading", "90"}, 20.0);
  ASSERT_EQ(heading.status, 0) << heading.out << heading.err;
  EXPECT_EQ(heading.out.rfind("ACCEPTED SET_HEADING", 0), 0U) << heading.out;
  figure("heading 90 over udp: accepted in " + std::to_string(heading.seconds) + " s");

  // The shore's profile (its addresses replaced by the link's) talks to the boat as well.
  const ProgramResult profiled = link_->run_in(
      link_->shore(), {HELMTUNE_CTL, "--domain", std::to_string(domain_), "--profiles",
                       std::string(HELMTUNE_SOURCE_DIR) + "/config/dds/shore.xml", "--profile",
                       "helmtune_shore", "--peer", link_->boat_address(), "--interface",
                       link_->shore_interface(), "--timeout", "20", "status"});
  EXPECT_EQ(profiled.status, 0) << profiled.out << profiled.err;

  // Telemetry at 8 Hz: bytes per second once the watcher receives.
  start_watch();
  ASSERT_TRUE(wait_until([this] { return telemetry_lines() >= 1; }, 20.0));
  const std::size_t lines0 = telemetry_lines();
  const NetnsPair::Bytes bytes0 = link_->boat_bytes();
  const Clock::time_point t0 = Clock::now();
  ASSERT_TRUE(wait_until([&] { return telemetry_lines() >= lines0 + 40; }, 15.0));
  const double elapsed_s = since_s(t0);
  const NetnsPair::Bytes bytes1 = link_->boat_bytes();
  const double rate_hz = static_cast<double>(telemetry_lines() - lines0) / elapsed_s;
  const double bytes_per_s = static_cast<double>(bytes1.total() - bytes0.total()) / elapsed_s;
  figure("telemetry: " + std::to_string(rate_hz) + " Hz, " + std::to_string(bytes_per_s) +
         " bytes/s on the link (boat sent " +
         std::to_string(static_cast<double>(bytes1.sent - bytes0.sent) / elapsed_s) + "/s)");
  EXPECT_GT(rate_hz, 6.0);
  EXPECT_LT(rate_hz, 10.0);
  EXPECT_GT(bytes_per_s, 8.0 * 100.0);  // the telemetry crossed the veth, not shared memory
  EXPECT_LT(bytes_per_s, 20000.0);      // a 160 kbit/s radio would carry it
}

// (a') The same link with DDS Security: the boat with its vehicle identity, the shore's
// station commands and watches; a shore without a certificate reaches nothing; a viewer
// watches and may not command. What authentication and encryption cost on the link.
TEST_F(NetnsLink, SecureBoatAndShoreAndNothingForOthers) {
  const std::filesystem::path fleet = scratch_->file("fleet.json");
  std::ofstream(fleet) << R"({"fleet": "netns", "vehicles": ["charlie"],
                             "stations": ["operator"], "viewers": ["desk"]})";
  const ProgramResult made = test_support::run_program(
      {HELMTUNE_CERTS, "create", fleet.string(), scratch_->file("keys").string()});
  ASSERT_EQ(made.status, 0) << made.out << made.err;
  auto identity = [&](const std::string& name) {
    return scratch_->file("keys").string() + "/identities/" + name;
  };
  AgentRun secure;
  secure.extra = {"--security", identity("charlie")};
  ASSERT_TRUE(start_agent(secure)) << agent_log();
  EXPECT_NE(agent_log().find("security: identity charlie (vehicle) of fleet netns"),
            std::string::npos)
      << agent_log();

  const NetnsPair::Bytes before = link_->boat_bytes();
  const ProgramResult status = ctl({"--security", identity("operator"), "status"}, 20.0);
  const NetnsPair::Bytes after = link_->boat_bytes();
  ASSERT_EQ(status.status, 0) << status.out << status.err;
  EXPECT_NE(status.out.find("vehicle=charlie"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("security=\"identity charlie (vehicle) of fleet netns\""),
            std::string::npos)
      << status.out;
  figure("secure status over udp: answered in " + std::to_string(status.seconds) + " s, " +
         std::to_string(after.total() - before.total()) + " bytes on the link");
  const ProgramResult heading = ctl({"--security", identity("operator"), "heading", "90"}, 20.0);
  ASSERT_EQ(heading.status, 0) << heading.out << heading.err;
  EXPECT_EQ(heading.out.rfind("ACCEPTED SET_HEADING", 0), 0U) << heading.out;
  figure("secure heading 90 over udp: accepted in " + std::to_string(heading.seconds) + " s");

  // No certificate: nothing matches within the timeout.
  const ProgramResult open_status = ctl({"status"}, 8.0);
  EXPECT_EQ(open_status.status, 2) << open_status.out << open_status.err;  // timeout
  const ProgramResult open_heading = ctl({"heading", "180"}, 8.0);
  EXPECT_EQ(open_heading.status, 2) << open_heading.out << open_heading.err;
  // A viewer reads the status, and may not send.
  const ProgramResult viewer_status = ctl({"--security", identity("desk"), "status"}, 20.0);
  EXPECT_EQ(viewer_status.status, 0) << viewer_status.out << viewer_status.err;
  const ProgramResult viewer_heading =
      ctl({"--security", identity("desk"), "heading", "180"}, 20.0);
  EXPECT_EQ(viewer_heading.status, 64);  // usage
  EXPECT_NE(viewer_heading.err.find("security identity 'desk' in " + identity("desk") +
                                    " is a viewer; helmtune-ctl, to send, needs a station "
                                    "identity"),
            std::string::npos)
      << viewer_heading.err;
  // Nothing reached the agent from either.
  const ProgramResult last = ctl({"--security", identity("operator"), "status"}, 20.0);
  EXPECT_NE(last.out.find(" refused_sender=0 "), std::string::npos) << last.out;

  // Encrypted telemetry at 8 Hz: bytes per second once the watcher receives.
  start_watcher("watch-secure.log", "telemetry", false, {"--security", identity("desk")});
  auto lines_of = [this](const std::string& name) { return count_lines(log(name), "telemetry "); };
  ASSERT_TRUE(wait_until([&] { return lines_of("watch-secure.log") >= 1; }, 20.0));
  const std::size_t lines0 = lines_of("watch-secure.log");
  const NetnsPair::Bytes bytes0 = link_->boat_bytes();
  const Clock::time_point t0 = Clock::now();
  ASSERT_TRUE(wait_until([&] { return lines_of("watch-secure.log") >= lines0 + 40; }, 15.0));
  const double elapsed_s = since_s(t0);
  const NetnsPair::Bytes bytes1 = link_->boat_bytes();
  const double bytes_per_s = static_cast<double>(bytes1.total() - bytes0.total()) / elapsed_s;
  figure("secure telemetry: " +
         std::to_string(static_cast<double>(lines_of("watch-secure.log") - lines0) / elapsed_s) +
         " Hz, " + std::to_string(bytes_per_s) + " bytes/s on the link");
  EXPECT_LT(bytes_per_s, 20000.0);  // a 160 kbit/s radio still carries it
}

// (b) 20 % of the packets lost each way: heading commands are still answered; then a
// 64 kbit/s limit.
TEST_F(NetnsLink, HeadingCommandAnsweredUnderTwentyPercentLossEachWay) {
  ASSERT_TRUE(start_agent()) << agent_log();
  link_->set_loss(20);
  double worst_s = 0.0;
  for (const char* heading : {"30", "60", "120"}) {
    const ProgramResult r = ctl({"heading", heading}, 30.0);
    ASSERT_EQ(r.status, 0) << "heading " << heading << ": " << r.out << r.err;
    EXPECT_EQ(r.out.rfind("ACCEPTED SET_HEADING", 0), 0U) << r.out;
    figure("heading " + std::string(heading) + " at 20 % loss each way: accepted in " +
           std::to_string(r.seconds) + " s (a new participant: discovery included)");
    worst_s = std::max(worst_s, r.seconds);
  }
  EXPECT_LT(worst_s, 25.0);
  link_->set_loss(0);
  const ProgramResult clean = ctl({"heading", "180"}, 20.0);
  EXPECT_EQ(clean.status, 0) << clean.out << clean.err;
  figure("heading 180 with the loss removed: accepted in " + std::to_string(clean.seconds) + " s");

  // A slow radio: 64 kbit/s each way (tc tbf), more than the 8 Hz telemetry needs.
  link_->set_rate_limit(64);
  const ProgramResult slow = ctl({"status"}, 20.0);
  EXPECT_EQ(slow.status, 0) << slow.out << slow.err;
  figure("status at 64 kbit/s each way: answered in " + std::to_string(slow.seconds) + " s");
  EXPECT_LT(slow.seconds, 15.0);
  link_->set_rate_limit(0);
}

// (c) A 15 s cut during heading hold: the shore's watcher rides it out (lease 30 s) and a
// new status is answered soon after the link returns; the boat kept holding.
TEST_F(NetnsLink, FifteenSecondCutDuringHeadingHold) {
  ASSERT_TRUE(start_agent()) << agent_log();
  const ProgramResult heading = ctl({"heading", "45"}, 20.0);
  ASSERT_EQ(heading.status, 0) << heading.out << heading.err;
  start_watch();
  ASSERT_TRUE(wait_until([this] { return telemetry_lines() >= 8; }, 20.0));

  link_->set_link_up(false);
  const Clock::time_point cut = Clock::now();
  // Nothing crosses: a status asked during the cut times out (exit 2).
  const ProgramResult during = ctl({"status"}, 3.0);
  EXPECT_EQ(during.status, 2) << during.out << during.err;
  const std::size_t lines_in_cut = telemetry_lines();
  wait_until([&] { return since_s(cut) >= 15.0; }, 16.0);
  EXPECT_EQ(telemetry_lines(), lines_in_cut) << "telemetry arrived through a cut link";

  link_->set_link_up(true);
  const Clock::time_point up = Clock::now();
  ASSERT_TRUE(wait_until([&] { return telemetry_lines() > lines_in_cut; }, 20.0))
      << "telemetry did not resume within 20 s of the link returning";
  const double telemetry_back_s = since_s(up);

  std::optional<double> status_back_s;
  int attempts = 0;
  while (!status_back_s && since_s(up) < 30.0) {
    ++attempts;
    if (ctl({"status"}, 5.0).status == 0) status_back_s = since_s(up);
  }
  ASSERT_TRUE(status_back_s.has_value()) << "no status within 30 s of the link returning";
  figure("15 s cut: telemetry back " + std::to_string(telemetry_back_s) +
         " s after the link returned, a new status answered " + std::to_string(*status_back_s) +
         " s after (" + std::to_string(attempts) + " attempt(s))");
  EXPECT_LT(telemetry_back_s, 5.0);  // the watcher's match outlived the cut: no rediscovery
  EXPECT_LT(*status_back_s, 10.0);

  const std::string last =
      last_line(test_support::read_file(scratch_->file("watch.log")), "telemetry ");
  EXPECT_NE(last.find("mode=HEADING_HOLD"), std::string::npos) << last;
  EXPECT_NE(last.find("ref=45.00"), std::string::npos) << last;
}

}  // namespace
}  // namespace helmtune::netns_test
