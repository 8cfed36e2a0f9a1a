// The field transports: peer and interface rules, what a Node is configured with for each
// transport and for the boat/shore profiles, the shared command-line options, and round
// trips over UDP with unicast discovery on loopback. (The two-host tests, through a veth
// link between network namespaces, are tests/e2e/netns.)
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "helmtune/test_support/dds_domain.hpp"
#include "helmtune/test_support/errors.hpp"
#include "helmtune/transport/network_options.hpp"
#include "helmtune/transport/transport.hpp"

namespace helmtune::transport {
namespace {

using std::chrono::seconds;
using test_support::error_of;
using Strings = std::vector<std::string>;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

NodeOptions options_of(Transport transport, Strings peers = {}, Strings interfaces = {}) {
  NodeOptions options;
  options.domain_id = test_support::test_domain(test_support::kTransportDomains);
  options.transport = transport;
  options.peers = std::move(peers);
  options.interfaces = std::move(interfaces);
  return options;
}

TEST(TransportAddress, PeersAreUnicastIpv4WithAnOptionalPort) {
  const auto plain = parse_peer("10.0.0.2");
  ASSERT_TRUE(plain.has_value());
  EXPECT_EQ(plain->ipv4, "10.0.0.2");
  EXPECT_EQ(plain->port, 0);
  const auto with_port = parse_peer("192.168.50.1:7412");
  ASSERT_TRUE(with_port.has_value());
  EXPECT_EQ(with_port->ipv4, "192.168.50.1");
  EXPECT_EQ(with_port->port, 7412);
  EXPECT_EQ(parse_peer("10.0.0.2:65535")->port, 65535);
  for (const char* bad : {"", "10.0.0", "10.0.0.256", "boat", "10.0.0.2:", "10.0.0.2:0",
                          "10.0.0.2:65536", "10.0.0.2:74x", "10.0.0.2:-1", "0.0.0.0",
                          "255.255.255.255", "239.255.0.1", " 10.0.0.2", "10.0.0.2 "}) {
    EXPECT_FALSE(parse_peer(bad).has_value()) << "'" << bad << "'";
  }
}

TEST(TransportAddress, InterfacesAreAddressesOrLinuxNames) {
  for (const char* good : {"wlan0", "lo", "10.0.0.1", "enp3s0.100", "abcdefghijklmno"}) {
    EXPECT_TRUE(valid_interface(good)) << good;
  }
  for (const char* bad : {"", "abcdefghijklmnop", "wl an0", "a/b", "eth0:1", "wlan0\n"}) {
    EXPECT_FALSE(valid_interface(bad)) << "'" << bad << "'";
  }
}

TEST(TransportSummary, EachTransportHasItsSharedMemoryDiscoveryAndTiming) {
  const ParticipantSummary local = summarize(options_of(Transport::Local));
  EXPECT_EQ(local.transport, "local");
  EXPECT_TRUE(local.shared_memory);
  EXPECT_TRUE(local.multicast_discovery);
  EXPECT_EQ(local.interfaces, Strings{"127.0.0.1"});
  EXPECT_EQ(local.lease_duration_s, 20.0);  // Fast DDS's default, kept on one machine
  EXPECT_EQ(local.announcement_period_s, 3.0);

  const ParticipantSummary network = summarize(options_of(Transport::Network));
  EXPECT_EQ(network.transport, "network");
  EXPECT_TRUE(network.shared_memory);
  EXPECT_TRUE(network.multicast_discovery);
  EXPECT_TRUE(network.interfaces.empty());
  EXPECT_EQ(network.lease_duration_s, kFieldLeaseDuration_s);
  EXPECT_EQ(network.announcement_period_s, kFieldAnnouncementPeriod_s);

  const ParticipantSummary udp = summarize(options_of(Transport::Udp));
  EXPECT_EQ(udp.transport, "udp");
  EXPECT_FALSE(udp.shared_memory);
  EXPECT_TRUE(udp.multicast_discovery);  // no peers: multicast still finds the others
  EXPECT_TRUE(udp.peers.empty());
  EXPECT_EQ(udp.lease_duration_s, 30.0);
  EXPECT_EQ(udp.announcement_period_s, 3.0);
}

TEST(TransportSummary, PeersTurnMulticastOffAndInterfaceNamesResolve) {
  const ParticipantSummary udp =
      summarize(options_of(Transport::Udp, {"10.0.0.2", "10.0.0.3:7412"}, {"lo"}));
  EXPECT_EQ(udp.peers, (Strings{"10.0.0.2", "10.0.0.3:7412"}));
  EXPECT_FALSE(udp.multicast_discovery);
  EXPECT_FALSE(udp.shared_memory);
  EXPECT_EQ(udp.interfaces, Strings{"127.0.0.1"});
  EXPECT_EQ(to_string(udp),
            "udp, no shared memory, peers 10.0.0.2 10.0.0.3:7412, interfaces 127.0.0.1, no "
            "multicast, lease 30 s, announcements every 3 s, security off");

  // Network with an allow-list keeps shared memory beside the restricted UDP.
  const ParticipantSummary network = summarize(options_of(Transport::Network, {}, {"127.0.0.1"}));
  EXPECT_TRUE(network.shared_memory);
  EXPECT_EQ(network.interfaces, Strings{"127.0.0.1"});
  EXPECT_TRUE(network.multicast_discovery);
}

TEST(TransportSummary, BadPeersAndInterfacesThrowNamingTheValue) {
  EXPECT_TRUE(contains(error_of([] { summarize(options_of(Transport::Udp, {"10.0.0.2:99999"})); }),
                       "peer '10.0.0.2:99999' must be a unicast IPv4 address"));
  EXPECT_TRUE(
      contains(error_of([] { Node node(options_of(Transport::Udp, {"boat"})); }), "peer 'boat'"));
  const std::string unknown =
      error_of([] { summarize(options_of(Transport::Udp, {}, {"nosuchif0"})); });
  EXPECT_TRUE(contains(unknown, "no network interface 'nosuchif0' with an IPv4 address"))
      << unknown;
  EXPECT_TRUE(contains(unknown, "lo 127.0.0.1")) << unknown;  // what the machine has
  EXPECT_TRUE(contains(error_of([] { summarize(options_of(Transport::Udp, {}, {"192.0.2.77"})); }),
                       "no network interface has the address '192.0.2.77'"));
  EXPECT_TRUE(contains(error_of([] { summarize(options_of(Transport::Udp, {}, {"a/b"})); }),
                       "interface 'a/b' must be an IPv4 address or an interface name"));
  EXPECT_TRUE(contains(error_of([] { summarize(options_of(Transport::Local, {"10.0.0.2"})); }),
                       "peer '10.0.0.2' needs transport network or udp, not local"));
  EXPECT_TRUE(contains(error_of([] { summarize(options_of(Transport::Local, {}, {"lo"})); }),
                       "interface 'lo' needs transport network or udp, not local"));
}

// The boat and shore profiles as written: their own addresses are only read here, never
// used (no participant is created on them, nothing is sent to 192.168.50.x).
TEST(TransportProfiles, BoatAndShoreProfilesAsShipped) {
  struct Case {
    const char* file;
    const char* profile;
    const char* own;
    const char* peer;
  };
  for (const Case& c :
       {Case{HELMTUNE_BOAT_PROFILES, "helmtune_boat", "192.168.50.1", "192.168.50.2"},
        Case{HELMTUNE_SHORE_PROFILES, "helmtune_shore", "192.168.50.2", "192.168.50.1"}}) {
    NodeOptions options;
    options.profiles_file = c.file;
    options.profile = c.profile;
    const ParticipantSummary s = summarize(options);
    EXPECT_EQ(s.transport, std::string("profile ") + c.profile + " in " + c.file);
    EXPECT_FALSE(s.shared_memory) << c.file;
    EXPECT_FALSE(s.multicast_discovery) << c.file;
    EXPECT_EQ(s.peers, Strings{c.peer}) << c.file;
    EXPECT_EQ(s.interfaces, Strings{c.own}) << c.file;
    EXPECT_EQ(s.lease_duration_s, kFieldLeaseDuration_s) << c.file;
    EXPECT_EQ(s.announcement_period_s, kFieldAnnouncementPeriod_s) << c.file;
  }
}

// A peer given without a port reaches the first four participant ids of each host, and
// Fast DDS numbers the participants of one process in order: after the other tests of this
// binary, two new participants would have ids beyond them. So a round trip runs in a fresh
// copy of this process (a death test in threadsafe style), its participants numbered from 0.
template <typename F>
void in_fresh_process(F&& round_trip) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(std::exit(round_trip() ? 0 : 1), ::testing::ExitedWithCode(0), "");
}

// A reliable ack from `from` arrives at `to`; false (and why, on stderr) otherwise.
bool ack_crosses(const Node& from, const Node& to) {
  const std::string topic = "helmtune/test/network" + std::to_string(getpid());
  Writer<msg::CommandAck> writer(from, topic, Qos::Command);
  Reader<msg::CommandAck> reader(to, topic, Qos::Command);
  if (!writer.wait_for_matched(1, seconds(10))) {
    std::fprintf(stderr, "no match within 10 s\n");
    return false;
  }
  msg::CommandAck ack;
  ack.vehicle_id("charlie");
  ack.command_id(42);
  if (!writer.write(ack) || !writer.wait_for_acknowledgments(seconds(10))) {
    std::fprintf(stderr, "the ack was not acknowledged within 10 s\n");
    return false;
  }
  for (int i = 0; i < 100; ++i) {
    reader.wait_for_data(std::chrono::milliseconds(50));
    for (const msg::CommandAck& got : reader.take_all()) {
      if (got.command_id() == 42 && got.vehicle_id() == "charlie") return true;
    }
  }
  std::fprintf(stderr, "the ack did not arrive\n");
  return false;
}

// Both profiles on real participants, their addresses replaced by loopback: a reliable
// ack crosses between them by unicast discovery only.
TEST(TransportProfiles, BoatAndShoreProfilesTalkOverUnicastUdp) {
  NodeOptions boat_options;
  boat_options.domain_id = test_support::test_domain(test_support::kTransportDomains);
  boat_options.name = "boat";
  boat_options.profiles_file = HELMTUNE_BOAT_PROFILES;
  boat_options.profile = "helmtune_boat";
  boat_options.peers = {"127.0.0.1"};
  boat_options.interfaces = {"lo"};
  NodeOptions shore_options = boat_options;
  shore_options.name = "shore";
  shore_options.profiles_file = HELMTUNE_SHORE_PROFILES;
  shore_options.profile = "helmtune_shore";

  for (const NodeOptions* o : {&boat_options, &shore_options}) {
    const ParticipantSummary s = summarize(*o);
    EXPECT_EQ(s.peers, Strings{"127.0.0.1"});
    EXPECT_EQ(s.interfaces, Strings{"127.0.0.1"});
    EXPECT_FALSE(s.shared_memory);
    EXPECT_FALSE(s.multicast_discovery);
    EXPECT_EQ(s.lease_duration_s, 30.0);
  }
  in_fresh_process([&] {
    Node boat(boat_options);
    Node shore(shore_options);
    return ack_crosses(shore, boat) && ack_crosses(boat, shore);
  });
}

TEST(TransportUdp, CodeConfiguredNodesFindEachOtherThroughTheirPeers) {
  in_fresh_process([] {
    Node a(options_of(Transport::Udp, {"127.0.0.1"}, {"127.0.0.1"}));
    Node b(options_of(Transport::Udp, {"127.0.0.1"}, {"lo"}));
    return ack_crosses(a, b) && ack_crosses(b, a);
  });
}

// ---------------------------------------------------------------------------------------
// The shared command-line options

struct Parsed {
  NetworkCli cli;
  std::string error;
};

Parsed parse(const std::vector<std::string>& args) {
  Parsed p;
  CLI::App app{"test"};
  add_network_options(app, p.cli);
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    p.error = e.what();
  }
  return p;
}

TEST(NetworkOptions, DefaultIsThisMachineOnly) {
  const Parsed p = parse({});
  ASSERT_EQ(p.error, "");
  const NodeOptions o = to_node_options(p.cli);
  EXPECT_EQ(o.transport, Transport::Local);
  EXPECT_TRUE(o.peers.empty());
  EXPECT_TRUE(o.interfaces.empty());
  EXPECT_EQ(o.profiles_file, "");
  EXPECT_EQ(o.profile, "helmtune_participant");
}

TEST(NetworkOptions, UdpPeersAndInterfacesFillTheNodeOptions) {
  const Parsed p = parse({"--udp", "--peer", "10.0.0.2", "--peer", "10.0.0.3:7412", "--interface",
                          "wlan0", "--interface", "10.0.0.1"});
  ASSERT_EQ(p.error, "");
  const NodeOptions o = to_node_options(p.cli);
  EXPECT_EQ(o.transport, Transport::Udp);
  EXPECT_EQ(o.peers, (Strings{"10.0.0.2", "10.0.0.3:7412"}));
  EXPECT_EQ(o.interfaces, (Strings{"wlan0", "10.0.0.1"}));

  EXPECT_EQ(to_node_options(parse({"--network"}).cli).transport, Transport::Network);
  EXPECT_EQ(to_node_options(parse({"--network", "--peer", "10.0.0.2"}).cli).transport,
            Transport::Network);
  // A peer or an interface alone means the field link: udp.
  EXPECT_EQ(to_node_options(parse({"--peer", "10.0.0.2"}).cli).transport, Transport::Udp);
  EXPECT_EQ(to_node_options(parse({"--interface", "wlan0"}).cli).transport, Transport::Udp);
}

TEST(NetworkOptions, ProfilesKeepTheirTransportAndTakePeers) {
  const Parsed p = parse(
      {"--profiles", HELMTUNE_SHORE_PROFILES, "--profile", "helmtune_shore", "--peer", "10.0.0.9"});
  ASSERT_EQ(p.error, "");
  const NodeOptions o = to_node_options(p.cli);
  EXPECT_EQ(o.profiles_file, HELMTUNE_SHORE_PROFILES);
  EXPECT_EQ(o.peers, Strings{"10.0.0.9"});
  EXPECT_EQ(summarize(o).peers, Strings{"10.0.0.9"});
}

TEST(NetworkOptions, BadValuesAndConflictsAreUsageErrorsNamingThem) {
  EXPECT_TRUE(contains(parse({"--peer", "10.0.0.2:0"}).error, "'10.0.0.2:0' must be a unicast"));
  EXPECT_TRUE(contains(parse({"--interface", "a/b"}).error, "'a/b' must be an IPv4 address"));
  EXPECT_TRUE(contains(parse({"--udp", "--network"}).error, "excludes"));
  EXPECT_TRUE(contains(parse({"--profiles", HELMTUNE_BOAT_PROFILES, "--udp"}).error, "excludes"));
  EXPECT_TRUE(contains(parse({"--profiles", "/no/such.xml"}).error, "/no/such.xml"));
  EXPECT_TRUE(contains(parse({"--profile", "x"}).error, "requires --profiles"));
}

}  // namespace
}  // namespace helmtune::transport
