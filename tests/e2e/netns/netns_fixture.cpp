#include "netns_fixture.hpp"

#include <cstdio>
#include <sstream>
#include <thread>

#include "helmtune/test_support/dds_domain.hpp"
#include "helmtune/test_support/shell.hpp"

namespace helmtune::netns_test {

using test_support::NetnsPair;
using test_support::ProgramResult;

double since_s(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

bool wait_until(const std::function<bool()>& done, double timeout_s) {
  const Clock::time_point start = Clock::now();
  while (!done()) {
    if (since_s(start) > timeout_s) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return true;
}

std::size_t count_lines(const std::string& text, const std::string& prefix) {
  return lines_with(text, prefix).size();
}

std::string last_line(const std::string& text, const std::string& prefix) {
  const std::vector<std::string> lines = lines_with(text, prefix);
  return lines.empty() ? std::string() : lines.back();
}

std::vector<std::string> lines_with(const std::string& text, const std::string& prefix,
                                    const std::vector<std::string>& parts) {
  std::vector<std::string> out;
  // A line still being written (no newline yet) is left for the next read.
  std::istringstream in(text.substr(0, text.rfind('\n') + 1));
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix, 0) != 0) continue;
    bool all = true;
    for (const std::string& p : parts) all = all && line.find(p) != std::string::npos;
    if (all) out.push_back(line);
  }
  return out;
}

std::optional<std::string> field(const std::string& line, const std::string& key) {
  const std::string marker = " " + key + "=";
  const std::size_t at = line.find(marker);
  if (at == std::string::npos) return std::nullopt;
  const std::size_t begin = at + marker.size();
  return line.substr(begin, line.find(' ', begin) - begin);
}

void figure(const std::string& text) {
  std::printf("netns figure: %s\n", text.c_str());
  std::fflush(stdout);
}

std::string fixed(double value, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

void NetnsLink::SetUp() {
  const std::string reason = NetnsPair::unavailable_reason();
  if (!reason.empty()) GTEST_SKIP() << "two-host tests skipped: " << reason;
  link_ = std::make_unique<NetnsPair>();
  scratch_ = std::make_unique<test_support::ScratchDir>("helmtune-netns");
  domain_ = test_support::test_domain(test_support::kNetnsDomains);
}

void NetnsLink::TearDown() {
  for (auto& [name, w] : watchers_) {
    if (w.started()) w.stop();
  }
  if (agent_.started()) agent_.stop();
  if (HasFailure() && scratch_) {
    std::printf("--- agent log ---\n%s", agent_log().c_str());
    for (const auto& [name, w] : watchers_) {
      const std::string text = log(name);
      // The tail: a watcher at 80 Hz writes thousands of lines.
      std::printf("--- %s (last 4000 bytes) ---\n%s", name.c_str(),
                  text.substr(text.size() > 4000 ? text.size() - 4000 : 0).c_str());
    }
  }
}

std::string NetnsLink::agent_log() const { return log("agent.log"); }

std::string NetnsLink::log(const std::string& name) const {
  return test_support::read_file(scratch_->file(name));
}

bool NetnsLink::start_agent(const AgentRun& run) {
  const std::string config = run.config.empty()
                                 ? std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json"
                                 : run.config.string();
  std::vector<std::string> argv{HELMTUNE_AGENT,
                                "--config",
                                config,
                                "--speed",
                                run.speed,
                                "--domain",
                                std::to_string(domain_),
                                "--state-dir",
                                scratch_->file("state").string(),
                                "--no-record",
                                "--udp",
                                "--peer",
                                link_->shore_address(),
                                "--interface",
                                link_->boat_interface()};
  argv.insert(argv.end(), run.extra.begin(), run.extra.end());
  agent_ = link_->start_in(link_->boat(), argv, scratch_->file("agent.log"));
  if (!agent_.started() ||
      !wait_until([this] { return agent_log().find("dds: udp") != std::string::npos; }, 20.0)) {
    return false;
  }
  // A shore participant that starts within about a second of the agent's (while the agent
  // still sends its first announcements) is never matched across the two namespaces with
  // Debian's Fast DDS 2.9.1, over UDP with or without peers; one that starts later is.
  // Until that is understood, the shore starts after the agent's first periodic
  // announcement (docs/network.md, "Known limitation").
  const Clock::time_point up = Clock::now();
  return wait_until([&] { return since_s(up) >= kFieldAnnouncementPeriod_s; }, 5.0);
}

ProgramResult NetnsLink::ctl(const std::vector<std::string>& args, double timeout_s) const {
  std::vector<std::string> argv{
      HELMTUNE_CTL,          "--domain",  std::to_string(domain_),  "--udp", "--peer",
      link_->boat_address(), "--timeout", std::to_string(timeout_s)};
  argv.insert(argv.end(), args.begin(), args.end());
  return link_->run_in(link_->shore(), argv);
}

void NetnsLink::start_watcher(const std::string& name, const std::string& topics, bool heartbeat,
                              const std::vector<std::string>& extra) {
  std::vector<std::string> argv{HELMTUNE_CTL, "--domain", std::to_string(domain_),
                                "--udp",      "--peer",   link_->boat_address()};
  argv.insert(argv.end(), extra.begin(), extra.end());
  for (const char* a : {"watch", "--topics"}) argv.emplace_back(a);
  argv.push_back(topics);
  argv.emplace_back("--duration");
  argv.emplace_back("200");
  if (heartbeat) argv.push_back("--heartbeat");
  watchers_[name] = link_->start_in(link_->shore(), argv, scratch_->file(name));
}

}  // namespace helmtune::netns_test
