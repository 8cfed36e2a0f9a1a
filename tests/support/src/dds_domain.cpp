#include "helmtune/test_support/dds_domain.hpp"

#include <unistd.h>

#include <cstdlib>

namespace helmtune::test_support {

namespace {

constexpr bool disjoint(const DomainBlock& a, const DomainBlock& b) {
  return a.first + a.count <= b.first || b.first + b.count <= a.first;
}

constexpr DomainBlock kBlocks[] = {kCtlDomains,          kTransportDomains, kGroundE2eDomains,
                                   kGroundReplayDomains, kLogDomains,       kLogAgentDomains,
                                   kAgentDomains};

constexpr bool all_valid_and_disjoint() {
  for (const DomainBlock& a : kBlocks) {
    if (a.first < 1 || a.count < 1 || a.first + a.count - 1 > 232) return false;
    for (const DomainBlock& b : kBlocks) {
      if (&a != &b && !disjoint(a, b)) return false;
    }
  }
  return true;
}
static_assert(all_valid_and_disjoint(), "test domain blocks must lie in 1-232 and not overlap");

}  // namespace

int test_domain(const DomainBlock& block) {
  if (block.env != nullptr) {
    if (const char* value = std::getenv(block.env)) return std::atoi(value);
  }
  return block.first + static_cast<int>(::getpid() % block.count);
}

void clean_shared_memory() {
  const int ignored =
      std::system("command -v fastdds >/dev/null 2>&1 && fastdds shm clean >/dev/null 2>&1");
  static_cast<void>(ignored);
}

}  // namespace helmtune::test_support
