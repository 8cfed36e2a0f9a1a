// The network options every helmtune program takes, the same way (CLI11, header-only):
//
//   helmtune::transport::NetworkCli net;
//   helmtune::transport::add_network_options(app, net);
//   app.parse(argc, argv);
//   helmtune::transport::NodeOptions node = helmtune::transport::to_node_options(net);
//   node.domain_id = ...;  node.name = ...;
//
//   --network            every interface, shared memory too, multicast discovery
//   --udp                UDPv4 only, no shared memory (boat and shore)
//   --peer ADDR          unicast initial peer, repeatable; discovery by the peers only
//   --interface IF       interface allow-list (name or IPv4 address), repeatable
//   --profiles FILE      Fast DDS XML profiles file (config/dds/boat.xml, shore.xml)
//   --profile NAME       participant profile in it
//   --security DIR       DDS Security identity directory (helmtune-certs, docs/security.md)
//
// --peer or --interface without --network or --udp means --udp. With --profiles, the profile
// sets the transports and timing, and --peer / --interface replace its peers / allow-list.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "helmtune/transport/address.hpp"
#include "helmtune/transport/node.hpp"

namespace helmtune::transport {

struct NetworkCli {
  bool network = false;
  bool udp = false;
  std::vector<std::string> peers;
  std::vector<std::string> interfaces;
  std::string profiles_file;
  std::string profile = "helmtune_participant";
  std::string security_dir;
};

// Adds the options above to `app` (help group "Network"), storing into `cli`, which must
// outlive `app`. A bad peer or interface text is a usage error naming it; whether an
// interface exists is checked when the Node is created.
inline void add_network_options(CLI::App& app, NetworkCli& cli) {
  const std::string group = "Network";
  const CLI::Validator peer(
      [](std::string& text) {
        return parse_peer(text) ? std::string() : "'" + text + "' " + kPeerRule;
      },
      "ADDR[:PORT]");
  const CLI::Validator interface(
      [](std::string& text) {
        return valid_interface(text) ? std::string() : "'" + text + "' " + kInterfaceRule;
      },
      "NAME|ADDR");
  CLI::Option* network = app.add_flag("--network", cli.network,
                                      "Talk on every interface (shared memory too), multicast "
                                      "discovery unless --peer (default: this machine only)")
                             ->group(group);
  CLI::Option* udp =
      app.add_flag("--udp", cli.udp, "UDPv4 only, no shared memory: a boat and a shore station")
          ->group(group);
  app.add_option("--peer", cli.peers,
                 "Unicast initial peer ADDR or ADDR:PORT, repeatable; discovery by the peers "
                 "only (implies --udp unless --network)")
      ->check(peer)
      ->group(group);
  app.add_option("--interface", cli.interfaces,
                 "Use only this interface (name or IPv4 address), repeatable (implies --udp "
                 "unless --network)")
      ->check(interface)
      ->group(group);
  CLI::Option* profiles =
      app.add_option("--profiles", cli.profiles_file,
                     "Fast DDS XML profiles file: transports and discovery from --profile "
                     "(config/dds/boat.xml, shore.xml); --peer and --interface replace its own")
          ->check(CLI::ExistingFile)
          ->group(group);
  app.add_option("--profile", cli.profile, "Participant profile in --profiles")
      ->capture_default_str()
      ->needs(profiles)
      ->group(group);
  app.add_option("--security", cli.security_dir,
                 "DDS Security: this identity's directory made by helmtune-certs (CA, "
                 "certificate, key, governance, permissions); authenticated, access-controlled "
                 "and encrypted")
      ->check(CLI::ExistingDirectory)
      ->group(group);
  network->excludes(udp);
  profiles->excludes(network);
  profiles->excludes(udp);
}

// The Node options the parsed command line asks for; domain id and name are the program's.
inline NodeOptions to_node_options(const NetworkCli& cli) {
  NodeOptions options;
  options.profiles_file = cli.profiles_file;
  options.profile = cli.profile;
  options.peers = cli.peers;
  options.interfaces = cli.interfaces;
  options.security_dir = cli.security_dir;
  if (cli.network) {
    options.transport = Transport::Network;
  } else if (cli.udp || !cli.peers.empty() || !cli.interfaces.empty()) {
    options.transport = Transport::Udp;
  }
  return options;
}

}  // namespace helmtune::transport
