// Node: one DDS DomainParticipant for a helmtune program (agent, client, ground station).
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace helmtune::transport {

namespace detail {
class NodeImpl;
}  // namespace detail

// How a Node configured from code (no profiles file) talks.
enum class Transport {
  Local,    // shared memory + UDPv4 on 127.0.0.1 only: this machine only, nothing is sent
            // on any other interface (default; tests, simulation, bench)
  Network,  // shared memory + UDPv4 on every interface (or NodeOptions::interfaces),
            // multicast discovery unless NodeOptions::peers are given
  Udp,      // UDPv4 only, no shared memory: what a boat and a shore station use; two network
            // namespaces of one machine share /dev/shm, so shared memory would bypass the link
};
const char* to_string(Transport transport);  // "local", "network", "udp"

// Discovery timing of the field transports (Network, Udp; a profiles file sets its own, and
// config/dds/boat.xml and shore.xml use these). Fast DDS's defaults are a 20 s lease and a
// 3 s announcement period.
//
// The lease is 30 s so that the usual radio dropouts, up to about 15-20 s when the boat turns
// behind an obstacle or the laptop is carried about, are ridden out: the agent and the shore
// keep each other, reliable writers repeat what was missed as soon as the link is back, best
// effort telemetry flows again at once, and the ground station shows stale values rather than
// an agent that left. Longer would keep a crashed peer's endpoints for longer; ground link
// loss itself is judged by the agent's heartbeat timeout (safety.ground_link_timeout_s), not
// by the lease. A cut longer than 30 s (45 s, say) expires the lease: each side drops the
// other's endpoints, and when the link is back the periodic announcements to the peers find
// them again within one announcement period, plus the endpoint exchange.
//
// Announcements every 3 s give ten chances per lease: at 20 % loss all ten are lost with a
// probability of 1e-7, so a lossy link never expires a lease by itself. Each announcement
// goes to every peer port (four per peer given without a port), some 1-2 kB every 3 s.
inline constexpr double kFieldLeaseDuration_s = 30.0;
inline constexpr double kFieldAnnouncementPeriod_s = 3.0;

// Largest domain id Fast DDS's default UDP port mapping supports.
inline constexpr int kMaxDomainId = 232;

// HELMTUNE_DOMAIN_ID if set, else 0. Throws std::runtime_error if the variable is not an
// integer in [0, kMaxDomainId].
int default_domain_id();

// Assign the members you need (GCC 12 warns, with -Wextra, about designated initializers
// that leave members out).
struct NodeOptions {
  int domain_id = -1;  // < 0: default_domain_id()
  std::string name;    // participant name; empty: "helmtune"
  // Fast DDS XML profiles file. If set, the participant QoS (transports, discovery) comes from
  // `profile` in that file and `transport` is ignored; `domain_id` and `name` still apply.
  std::string profiles_file;
  std::string profile = "helmtune_participant";
  Transport transport = Transport::Local;
  // Unicast initial peers, "10.0.0.2" or "10.0.0.2:7412" (address.hpp). Without a port, the
  // discovery ports of the first four participants of the domain on that host. With peers,
  // discovery is unicast only: no multicast is sent or listened to. Needs Transport::Network
  // or Udp; with a profiles file, they replace the profile's initial peers.
  std::vector<std::string> peers;
  // Interface allow-list: IPv4 addresses of this machine or interface names (resolved to
  // their IPv4 addresses), so that DDS uses the radio and not the boat's other links. Empty:
  // every interface. Needs Transport::Network or Udp; with a profiles file, they replace the
  // allow-list of the profile's UDPv4 transports.
  std::vector<std::string> interfaces;
  // Partitions. The node's writers publish in `publish_partition` (empty: the default
  // partition); its readers read `subscribe_partitions` (empty: every partition, the
  // default one included). The programs set them by role (roles.hpp), which is what the
  // permissions of DDS Security grant: a vehicle publishes only in "vehicle/<its id>", a
  // station only in "station/<its name>".
  std::string publish_partition;
  std::vector<std::string> subscribe_partitions;
  // DDS Security: a directory made by helmtune-certs for one identity (security.hpp). Empty:
  // security off. With it, discovery and every topic are authenticated (PKI-DH), access is
  // controlled by the signed governance and permissions, and data is encrypted (AES-GCM-GMAC).
  std::string security_dir;
};

// What a participant is configured with, for logs and tests.
struct ParticipantSummary {
  std::string transport;  // "local", "network", "udp" or "profile P in F"
  bool shared_memory = false;
  bool multicast_discovery = true;      // false: discovery by the initial peers only
  std::vector<std::string> peers;       // "10.0.0.2" (the well-known ports) or "10.0.0.2:7412"
  std::vector<std::string> interfaces;  // IPv4 allow-list; empty: every interface
  double lease_duration_s = 0.0;
  double announcement_period_s = 0.0;
  std::string security;  // "off", or "identity operator (station) of fleet charlie-trials"
};

// The participant a Node with `options` gets (profile loaded, peers parsed, interface names
// resolved), without creating it. Throws std::runtime_error as Node would, naming the bad
// value: an unparsable peer, an unknown interface, peers with Transport::Local.
ParticipantSummary summarize(const NodeOptions& options);
// One line, e.g. "udp, peers 10.0.0.2, interfaces 10.0.0.1, multicast off, lease 30 s,
// announcements every 3 s, security off".
std::string to_string(const ParticipantSummary& summary);

// Owns the DomainParticipant and one Publisher and Subscriber. Writer<T> and Reader<T> are
// created on a Node and share its participant; they keep it alive, so a Node may be destroyed
// before them. Thread-safe. Throws std::runtime_error naming what failed.
class Node {
 public:
  explicit Node(NodeOptions options = {});
  explicit Node(int domain_id, std::string name = {});
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;
  Node(Node&&) noexcept;
  Node& operator=(Node&&) noexcept;

  int domain_id() const;
  const std::string& name() const;
  const ParticipantSummary& summary() const;
  const std::string& publish_partition() const;

  // For Writer<T> / Reader<T>.
  const std::shared_ptr<detail::NodeImpl>& impl() const { return impl_; }

 private:
  std::shared_ptr<detail::NodeImpl> impl_;
};

}  // namespace helmtune::transport
