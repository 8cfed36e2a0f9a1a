// Two hosts on one machine for network tests: the network namespaces "ht-boat-<pid>-<k>" and
// "ht-shore-<pid>-<k>" joined by a veth pair, boat 10.77.<n>.1/24 and shore 10.77.<n>.2/24,
// both ends and loopback up. Programs run inside with `ip netns exec`; the link can be made
// lossy (nftables, both ways), slow (tc tbf) or cut (ip link down/up), and its byte counters
// read. The destructor removes both namespaces (the veth pair and the rules go with them),
// also after a failed test. Needs root, iproute2 and, for loss, nft.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "helmtune/test_support/process.hpp"

namespace helmtune::test_support {

class NetnsPair {
 public:
  // Why two namespaces cannot be made here ("not root (uid 1000): ...", "ip netns add
  // failed: ..."), or "" when they can: for GTEST_SKIP. Tries once per process.
  static std::string unavailable_reason();

  // Creates the pair; throws std::runtime_error naming the command that failed, after
  // removing whatever it had made.
  NetnsPair();
  ~NetnsPair();
  NetnsPair(const NetnsPair&) = delete;
  NetnsPair& operator=(const NetnsPair&) = delete;

  const std::string& boat() const { return boat_; }  // namespace names
  const std::string& shore() const { return shore_; }
  const std::string& boat_address() const { return boat_address_; }  // "10.77.<n>.1"
  const std::string& shore_address() const { return shore_address_; }
  const std::string& boat_interface() const { return boat_if_; }  // veth names
  const std::string& shore_interface() const { return shore_if_; }

  // argv run inside namespace `ns`: {"ip", "netns", "exec", ns, argv...}.
  static std::vector<std::string> in(const std::string& ns, const std::vector<std::string>& argv);
  // Runs and waits (ip netns exec execs the program itself, so its exit status is theirs).
  ProgramResult run_in(const std::string& ns, const std::vector<std::string>& argv) const;
  // Starts a program inside `ns`, output appended to `log`; stop it before the pair goes.
  ChildProcess start_in(const std::string& ns, const std::vector<std::string>& argv,
                        const std::filesystem::path& log) const;

  // Drops `percent` % of the packets at random on the boat's end, leaving and arriving
  // (nftables numgen), so each direction loses that share; 0 removes the rule. Throws
  // std::runtime_error if nft fails.
  void set_loss(int percent);
  // A token bucket on both ends (tc tbf, rate in kbit/s); 0 removes it.
  void set_rate_limit(int kbit_s);
  // The cut: both ends of the link administratively down, or up again.
  void set_link_up(bool up);

  struct Bytes {
    std::uint64_t sent = 0;      // by the boat, on its veth end
    std::uint64_t received = 0;  // by the boat
    std::uint64_t total() const { return sent + received; }
  };
  // The boat end's counters (ip -s -j link).
  Bytes boat_bytes() const;

 private:
  void must(const std::vector<std::string>& argv) const;
  void remove() noexcept;

  std::string boat_, shore_;
  std::string boat_if_, shore_if_;
  std::string boat_address_, shore_address_;
  int loss_percent_ = 0;
  bool rate_limited_ = false;
};

}  // namespace helmtune::test_support
