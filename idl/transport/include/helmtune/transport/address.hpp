// Peer and interface addresses as the programs' options and the agent's configuration take
// them. Header-only and free of Fast DDS, so that a configuration loader checks them with
// exactly the rules the transport applies.
#pragma once

#include <arpa/inet.h>

#include <charconv>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

namespace helmtune::transport {

// A unicast initial peer.
struct PeerAddress {
  std::string ipv4;        // dotted quad
  std::uint16_t port = 0;  // 0: the discovery ports of the first participants on that host
};

inline constexpr const char* kPeerRule =
    "must be a unicast IPv4 address with an optional port in [1, 65535] (\"10.0.0.2\" or "
    "\"10.0.0.2:7412\")";
inline constexpr const char* kInterfaceRule =
    "must be an IPv4 address or an interface name (1 to 15 characters, no '/', ':' or spaces)";

// A dotted quad (inet_pton's strict form).
inline std::optional<std::uint32_t> parse_ipv4(std::string_view text) {
  if (text.empty() || text.size() > 15) return std::nullopt;
  in_addr address{};
  if (inet_pton(AF_INET, std::string(text).c_str(), &address) != 1) return std::nullopt;
  return ntohl(address.s_addr);
}

// "10.0.0.2" or "10.0.0.2:7412"; nullopt for anything else, 0.0.0.0, broadcast and multicast
// addresses (an initial peer is one host).
inline std::optional<PeerAddress> parse_peer(std::string_view text) {
  const std::size_t colon = text.find(':');
  const std::string_view host = text.substr(0, colon);
  const std::optional<std::uint32_t> ip = parse_ipv4(host);
  if (!ip || *ip == 0 || *ip == 0xffffffffu || (*ip >> 28) == 0xe) return std::nullopt;
  PeerAddress peer{std::string(host), 0};
  if (colon != std::string_view::npos) {
    const std::string_view port = text.substr(colon + 1);
    unsigned value = 0;
    const auto [end, error] = std::from_chars(port.data(), port.data() + port.size(), value);
    if (port.empty() || error != std::errc() || end != port.data() + port.size() || value == 0 ||
        value > 65535) {
      return std::nullopt;
    }
    peer.port = static_cast<std::uint16_t>(value);
  }
  return peer;
}

// An interface allow-list entry: an IPv4 address or a Linux interface name. Whether such an
// interface exists is only known on the machine that runs the program (Node checks).
inline bool valid_interface(std::string_view text) {
  if (parse_ipv4(text)) return true;
  if (text.empty() || text.size() > 15) return false;
  for (const char c : text) {
    if (c == '/' || c == ':' || c <= ' ' || c == '\x7f') return false;
  }
  return true;
}

}  // namespace helmtune::transport
