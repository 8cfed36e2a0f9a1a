// What the two-host tests share: the agent in the namespace "boat" with `--udp --peer <shore>
// --interface <its veth>`, helmtune-ctl (and the ground station) in "shore" with `--udp
// --peer <boat>`, a veth pair between them (helmtune/test_support/netns.hpp); polling with a
// bound, line counting in the programs' output, and the figures the tests print. Skipped,
// with the reason, where network namespaces cannot be made.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "helmtune/test_support/netns.hpp"
#include "helmtune/test_support/process.hpp"
#include "helmtune/test_support/scratch_dir.hpp"

namespace helmtune::netns_test {

using Clock = std::chrono::steady_clock;

inline constexpr double kFieldAnnouncementPeriod_s = 3.0;  // the agent's (transport/node.hpp)

double since_s(Clock::time_point t);
// Polls `done` every 50 ms until it holds or `timeout_s` passed.
bool wait_until(const std::function<bool()>& done, double timeout_s);

std::size_t count_lines(const std::string& text, const std::string& prefix);
std::string last_line(const std::string& text, const std::string& prefix);
// Every complete line starting with `prefix` and holding each of `parts`.
std::vector<std::string> lines_with(const std::string& text, const std::string& prefix,
                                    const std::vector<std::string>& parts = {});
// The value of ` key=value` in a line of helmtune-ctl's `watch` or `status` output.
std::optional<std::string> field(const std::string& line, const std::string& key);

// One measured figure, printed as "netns figure: <text>" (ctest -L netns -V | grep 'netns
// figure' collects them).
void figure(const std::string& text);
// `value` with `decimals` decimals.
std::string fixed(double value, int decimals);

class NetnsLink : public ::testing::Test {
 protected:
  struct AgentRun {
    std::string speed = "1";
    std::filesystem::path config;    // empty: config/charlie.json as shipped
    std::vector<std::string> extra;  // more arguments
  };

  void SetUp() override;
  void TearDown() override;

  std::string agent_log() const;
  std::string log(const std::string& name) const;
  // The agent on the boat, UDP to the shore on the boat's veth only; true once it is up and
  // its first periodic announcement has gone (docs/network.md, "Known limitation").
  bool start_agent(const AgentRun& run);
  bool start_agent() { return start_agent(AgentRun{}); }

  // helmtune-ctl on the shore, UDP to the boat.
  test_support::ProgramResult ctl(const std::vector<std::string>& args, double timeout_s) const;
  // helmtune-ctl watch on the shore, its output in the scratch file `name`, stopped in
  // TearDown; with `heartbeat`, it is a ground station to the agent (1 Hz heartbeats).
  void start_watcher(const std::string& name, const std::string& topics, bool heartbeat,
                     const std::vector<std::string>& extra = {});

  void start_watch() { start_watcher("watch.log", "telemetry", false); }
  std::size_t telemetry_lines() const { return count_lines(log("watch.log"), "telemetry "); }

  std::unique_ptr<test_support::NetnsPair> link_;
  std::unique_ptr<test_support::ScratchDir> scratch_;
  int domain_ = 0;
  test_support::ChildProcess agent_;
  std::map<std::string, test_support::ChildProcess> watchers_;
};

}  // namespace helmtune::netns_test
