// Node: one DDS DomainParticipant for a helmtune program (agent, client, ground station).
#pragma once

#include <memory>
#include <string>

namespace helmtune::transport {

namespace detail {
class NodeImpl;
}  // namespace detail

// How a Node configured from code (no profiles file) talks.
enum class Transport {
  Local,    // shared memory + UDPv4 on 127.0.0.1 only: this machine only, nothing is sent
            // on any other interface (default; tests, simulation, bench)
  Network,  // Fast DDS built-in: shared memory + UDPv4 on every interface, multicast discovery
};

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
};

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

  // For Writer<T> / Reader<T>.
  const std::shared_ptr<detail::NodeImpl>& impl() const { return impl_; }

 private:
  std::shared_ptr<detail::NodeImpl> impl_;
};

}  // namespace helmtune::transport
