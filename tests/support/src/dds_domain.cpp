#include "helmtune/test_support/dds_domain.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <string>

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
  static std::mutex mutex;
  static std::map<int, int> taken;  // block.first -> this process's id
  std::lock_guard<std::mutex> lock(mutex);
  if (auto it = taken.find(block.first); it != taken.end()) return it->second;
  // Claim an id with an exclusive lock on its file, held (the descriptor left open) until the
  // process ends; the kernel drops it then, even after a crash.
  const int start = static_cast<int>(::getpid() % block.count);
  for (int i = 0; i < block.count; ++i) {
    const int id = block.first + (start + i) % block.count;
    const std::string path = "/tmp/helmtune-test-domain-" + std::to_string(id) + ".lock";
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      taken[block.first] = id;
      return id;
    }
    ::close(fd);
  }
  const int shared = block.first + start;
  std::fprintf(stderr, "test_support: every DDS domain of %d-%d is in use; sharing %d\n",
               block.first, block.first + block.count - 1, shared);
  taken[block.first] = shared;
  return shared;
}

void clean_shared_memory() {
  const int ignored =
      std::system("command -v fastdds >/dev/null 2>&1 && fastdds shm clean >/dev/null 2>&1");
  static_cast<void>(ignored);
}

}  // namespace helmtune::test_support
