// The agent's network keys (dds.transport, dds.peers, dds.interfaces, dds.profile and the
// older dds.network) and the command-line options that replace them.
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "helmtune/agent/config.hpp"

namespace helmtune::agent {
namespace {

using nlohmann::json;
using Strings = std::vector<std::string>;

const std::string kSource = "charlie.json";

json charlie_with(const json& dds) {
  std::ifstream in(std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json");
  json j = json::parse(in);
  j["dds"] = dds;
  return j;
}

AgentConfig load(const json& dds) { return parse_config(charlie_with(dds).dump(), kSource); }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

std::string load_error(const json& dds) {
  return error_of([&] { load(dds); });
}

TEST(AgentDdsConfig, ShippedFileIsLocal) {
  std::ifstream in(std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json");
  const AgentConfig c = parse_config(json::parse(in).dump(), kSource);
  EXPECT_EQ(c.dds.transport, DdsTransport::kLocal);
  EXPECT_TRUE(c.dds.peers.empty());
  EXPECT_TRUE(c.dds.interfaces.empty());
  EXPECT_EQ(c.dds.profile, "helmtune_participant");
}

TEST(AgentDdsConfig, TransportPeersAndInterfaces) {
  const AgentConfig c = load({{"transport", "udp"},
                              {"peers", {"192.168.50.2", "192.168.50.3:7412"}},
                              {"interfaces", {"wlan0", "192.168.50.1"}}});
  EXPECT_EQ(c.dds.transport, DdsTransport::kUdp);
  EXPECT_EQ(c.dds.peers, (Strings{"192.168.50.2", "192.168.50.3:7412"}));
  EXPECT_EQ(c.dds.interfaces, (Strings{"wlan0", "192.168.50.1"}));
  EXPECT_FALSE(c.dds.network);
  EXPECT_STREQ(to_string(c.dds.transport), "udp");

  const AgentConfig network = load({{"transport", "network"}});
  EXPECT_EQ(network.dds.transport, DdsTransport::kNetwork);
  EXPECT_TRUE(network.dds.network);
  EXPECT_EQ(load({{"transport", "local"}}).dds.transport, DdsTransport::kLocal);
}

TEST(AgentDdsConfig, NetworkTrueIsTransportNetwork) {
  EXPECT_EQ(load({{"network", true}}).dds.transport, DdsTransport::kNetwork);
  EXPECT_EQ(load({{"network", false}}).dds.transport, DdsTransport::kLocal);
  EXPECT_EQ(load_error({{"network", true}, {"transport", "udp"}}),
            kSource +
                ": dds.network is the older form of dds.transport \"network\"; give only "
                "dds.transport, got true");
}

TEST(AgentDdsConfig, BadValuesNameTheKey) {
  EXPECT_EQ(load_error({{"transport", "wifi"}}),
            kSource + ": dds.transport must be \"local\" or \"network\" or \"udp\", got \"wifi\"");
  EXPECT_EQ(load_error({{"transport", "udp"}, {"peers", {"10.0.0.2", "10.0.0.2:0"}}}),
            kSource +
                ": dds.peers[1] must be a unicast IPv4 address with an optional port in "
                "[1, 65535] (\"10.0.0.2\" or \"10.0.0.2:7412\"), got \"10.0.0.2:0\"");
  EXPECT_EQ(load_error({{"transport", "udp"}, {"peers", "10.0.0.2"}}),
            kSource + ": dds.peers must be an array of at most 16 strings, got \"10.0.0.2\"");
  EXPECT_EQ(load_error({{"transport", "udp"}, {"interfaces", {"wlan 0"}}}),
            kSource +
                ": dds.interfaces[0] must be an IPv4 address or an interface name (1 to 15 "
                "characters, no '/', ':' or spaces), got \"wlan 0\"");
  EXPECT_EQ(load_error({{"transport", "udp"}, {"interfaces", {7}}})
                .find(kSource + ": dds.interfaces[0] must be an IPv4 address"),
            0U);
  EXPECT_EQ(load_error({{"peers", {"10.0.0.2"}}}),
            kSource +
                ": dds.peers needs dds.transport \"udp\" or \"network\" (or "
                "dds.profiles_file), got [\"10.0.0.2\"]");
  EXPECT_EQ(load_error({{"interfaces", {"wlan0"}}}).find(kSource + ": dds.interfaces needs"), 0U);
  EXPECT_EQ(load_error({{"transport", "udp"}, {"profiles_file", "dds/boat.xml"}}),
            kSource +
                ": dds.transport must be left out with dds.profiles_file: the profile sets "
                "the transports, got \"udp\"");
  EXPECT_EQ(load_error({{"profile", ""}}),
            kSource + ": dds.profile must be a non-empty profile name, got \"\"");
  EXPECT_NE(load_error({{"peer", {"10.0.0.2"}}}).find("unknown key dds.peer (expected one of"),
            std::string::npos);
}

// dds.security names the vehicle's identity directory, relative to the file; --security
// replaces it.
TEST(AgentDdsConfig, SecurityDirectoryIsRelativeToTheFile) {
  const AgentConfig c =
      parse_config(charlie_with({{"security", {{"directory", "keys/charlie"}}}}).dump(),
                   "/etc/helmtune/charlie.json");
  EXPECT_EQ(c.dds.security_dir, "/etc/helmtune/keys/charlie");
  EXPECT_TRUE(load(json::object()).dds.security_dir.empty());
  EXPECT_EQ(load_error({{"security", {{"directory", ""}}}})
                .find(kSource + ": dds.security.directory must"),
            0U)
      << load_error({{"security", {{"directory", ""}}}});
  EXPECT_NE(load_error({{"security", {{"dir", "keys"}}}})
                .find("unknown key dds.security.dir (expected one of"),
            std::string::npos)
      << load_error({{"security", {{"dir", "keys"}}}});
  AgentConfig o = c;
  ConfigOverrides overrides;
  overrides.security_dir = "/srv/keys/charlie";
  apply_overrides(o, overrides);
  EXPECT_EQ(o.dds.security_dir, "/srv/keys/charlie");
}

TEST(AgentDdsConfig, ProfilesFileTakesPeersAndInterfaces) {
  const AgentConfig c = load(
      {{"profiles_file", "dds/boat.xml"}, {"profile", "helmtune_boat"}, {"peers", {"10.0.0.2"}}});
  EXPECT_EQ(c.dds.transport, DdsTransport::kLocal);  // the profile decides
  EXPECT_EQ(c.dds.peers, Strings{"10.0.0.2"});
  EXPECT_EQ(c.dds.profiles_file, "dds/boat.xml");  // relative to the file's directory ("")
  EXPECT_EQ(c.dds.profile, "helmtune_boat");
}

TEST(AgentDdsOverrides, UdpPeerAndInterfaceReplaceTheKeys) {
  AgentConfig c = load({{"transport", "network"}, {"peers", {"10.0.0.9"}}});
  ConfigOverrides o;
  o.transport = DdsTransport::kUdp;
  o.peers = Strings{"10.77.1.2"};
  o.interfaces = Strings{"htb1x0"};
  apply_overrides(c, o);
  EXPECT_EQ(c.dds.transport, DdsTransport::kUdp);
  EXPECT_EQ(c.dds.peers, Strings{"10.77.1.2"});
  EXPECT_EQ(c.dds.interfaces, Strings{"htb1x0"});
  EXPECT_FALSE(c.dds.network);
}

TEST(AgentDdsOverrides, APeerAloneMakesALocalConfigUdp) {
  AgentConfig c = load({{"transport", "local"}});
  ConfigOverrides o;
  o.peers = Strings{"10.0.0.2"};
  apply_overrides(c, o);
  EXPECT_EQ(c.dds.transport, DdsTransport::kUdp);

  AgentConfig network = load({{"transport", "network"}});
  apply_overrides(network, o);
  EXPECT_EQ(network.dds.transport, DdsTransport::kNetwork);
}

TEST(AgentDdsOverrides, TransportDropsTheFilesProfileAndProfilesReplaceIt) {
  AgentConfig c = load({{"profiles_file", "/etc/helmtune/boat.xml"}});
  ConfigOverrides udp;
  udp.transport = DdsTransport::kUdp;
  apply_overrides(c, udp);
  EXPECT_EQ(c.dds.profiles_file, "");
  EXPECT_EQ(c.dds.transport, DdsTransport::kUdp);

  ConfigOverrides profiles;
  profiles.profiles_file = "/etc/helmtune/shore.xml";
  profiles.profile = "field";
  apply_overrides(c, profiles);
  EXPECT_EQ(c.dds.profiles_file, "/etc/helmtune/shore.xml");
  EXPECT_EQ(c.dds.profile, "field");
  EXPECT_EQ(c.dds.transport, DdsTransport::kLocal);
}

TEST(AgentDdsOverrides, BadOptionsNameTheOption) {
  AgentConfig c = load({{"transport", "udp"}});
  ConfigOverrides peer;
  peer.peers = Strings{"boat"};
  EXPECT_EQ(error_of([&] { apply_overrides(c, peer); }),
            "--peer must be a unicast IPv4 address with an optional port in [1, 65535] "
            "(\"10.0.0.2\" or \"10.0.0.2:7412\"), got \"boat\"");
  ConfigOverrides interface;
  interface.interfaces = Strings{"a/b"};
  EXPECT_EQ(error_of([&] { apply_overrides(c, interface); }).find("--interface must be an IPv4"),
            0U);
  ConfigOverrides many;
  many.peers = Strings(17, "10.0.0.2");
  EXPECT_EQ(error_of([&] { apply_overrides(c, many); }),
            "--peer may be given at most 16 times, got 17");
  EXPECT_EQ(c.dds.transport, DdsTransport::kUdp);  // a refused override changes nothing
  EXPECT_TRUE(c.dds.peers.empty());
}

}  // namespace
}  // namespace helmtune::agent
