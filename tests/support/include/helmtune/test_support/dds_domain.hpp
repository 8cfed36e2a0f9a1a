// DDS domain ids for test processes: each suite draws from its own block, and each process
// claims an id of it that no other running process holds (a lock file per id), so that test
// processes run at the same time (ctest --parallel, two runs at once) never meet; and the
// cleaning of Fast DDS shared memory.
#pragma once

namespace helmtune::test_support {

// Ids first .. first + count - 1; `env`, when set in the environment, overrides the id.
struct DomainBlock {
  int first;
  int count;
  const char* env = nullptr;
};

// The blocks (valid ids are 0-232; 0, the programs' default, is left to people).
//   ids      suite
//   1-19     tests/onboard/ctl           (HELMTUNE_CTL_TEST_DOMAIN_ID)
//   20-59    tests/idl/transport           (HELMTUNE_TEST_DOMAIN_ID)
//   60-99    tests/e2e/ground
//   100-119  tests/ground/app
//   120-129  tests/ground/log           (replay)
//   130-139  tests/ground/log           (identify: an agent records an experiment)
//   140-229  tests/e2e/agent
//   230-232  tests/e2e/netns         (agent and client in their own network namespaces)
inline constexpr DomainBlock kCtlDomains{1, 19, "HELMTUNE_CTL_TEST_DOMAIN_ID"};
inline constexpr DomainBlock kTransportDomains{20, 40, "HELMTUNE_TEST_DOMAIN_ID"};
inline constexpr DomainBlock kGroundE2eDomains{60, 40};
inline constexpr DomainBlock kGroundReplayDomains{100, 20};
inline constexpr DomainBlock kLogDomains{120, 10};
inline constexpr DomainBlock kLogAgentDomains{130, 10};
inline constexpr DomainBlock kAgentDomains{140, 90};
inline constexpr DomainBlock kNetnsDomains{230, 3};

// This process's id in `block` (`block.env`, when set, gives it): the same for every call of
// the process; the first free one from first + getpid() % count on, held until the process
// ends (/tmp/helmtune-test-domain-<id>.lock). When all are held, the pid's, with a warning.
int test_domain(const DomainBlock& block);

// Removes shared-memory segments that crashed Fast DDS processes left behind (fastdds shm
// clean); does nothing without the fastdds tool.
void clean_shared_memory();

}  // namespace helmtune::test_support
