// The agent as a systemd service: READY, WATCHDOG from the control loop and STOPPING through a
// NOTIFY_SOCKET the test owns (systemd does not run here), and the shipped unit checked by
// systemd-analyze.
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "agent_harness.hpp"
#include "helmtune/test_support/process.hpp"

namespace helmtune::agent_test {
namespace {

// A datagram socket in the role of systemd's notification socket.
class NotifySocket {
 public:
  explicit NotifySocket(const fs::path& path) : path_(path) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path.c_str(), sizeof address.sun_path - 1);
    fs::remove(path);
    bound_ =
        fd_ >= 0 && bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0;
    timeval timeout{0, 100000};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  }
  ~NotifySocket() {
    if (fd_ >= 0) close(fd_);
    fs::remove(path_);
  }
  bool bound() const { return bound_; }

  // The messages received within `for_ms`, each with its arrival time.
  struct Message {
    std::string text;
    std::chrono::steady_clock::time_point at;
  };
  std::vector<Message> receive(std::chrono::milliseconds for_ms) {
    std::vector<Message> out;
    const auto end = std::chrono::steady_clock::now() + for_ms;
    char buffer[4096];
    while (std::chrono::steady_clock::now() < end) {
      const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
      if (n > 0) {
        out.push_back(
            {std::string(buffer, static_cast<std::size_t>(n)), std::chrono::steady_clock::now()});
      }
    }
    return out;
  }

 private:
  fs::path path_;
  int fd_ = -1;
  bool bound_ = false;
};

// READY=1 once DDS is up, WATCHDOG=1 at least every half of WATCHDOG_USEC while the loop runs,
// STATUS with the mode, STOPPING=1 on SIGTERM.
TEST_F(AgentFixture, NotifiesSystemdReadyWatchdogAndStopping) {
  NotifySocket notify(dir_ / "notify.sock");
  ASSERT_TRUE(notify.bound()) << std::strerror(errno);
  setenv("NOTIFY_SOCKET", (dir_ / "notify.sock").c_str(), 1);
  setenv("WATCHDOG_USEC", "1000000", 1);  // 1 s: fed every 0.5 s at most
  start_agent(1.0);
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");

  const auto messages = notify.receive(4000ms);
  ASSERT_FALSE(messages.empty()) << agent_log();
  EXPECT_EQ(
      messages.front().text.rfind("READY=1\nSTATUS=vehicle " + vehicle_ + " on DDS domain ", 0), 0U)
      << messages.front().text;
  std::vector<std::chrono::steady_clock::time_point> beats;
  int statuses = 0;
  for (const auto& m : messages) {
    if (m.text == "WATCHDOG=1") beats.push_back(m.at);
    if (m.text.rfind("STATUS=IDLE, 0 ground station(s) heard", 0) == 0) ++statuses;
  }
  // 4 s at one beat per 0.5 s; the first beat is at the first step.
  EXPECT_GE(beats.size(), 7U) << agent_log();
  EXPECT_LE(beats.size(), 9U);
  for (std::size_t i = 1; i < beats.size(); ++i) {
    const double gap_s = std::chrono::duration<double>(beats[i] - beats[i - 1]).count();
    EXPECT_LT(gap_s, 0.75) << "beat " << i;
  }
  EXPECT_GE(statuses, 3);
  EXPECT_NE(agent_log().find("systemd watchdog: fed every step, 1.000000 s"), std::string::npos)
      << agent_log();

  kill(pid_, SIGTERM);
  const auto last = notify.receive(2000ms);
  bool stopping = false;
  for (const auto& m : last) {
    if (m.text.rfind("STOPPING=1\nSTATUS=stopped by signal ", 0) == 0) stopping = true;
  }
  EXPECT_TRUE(stopping);
  EXPECT_EQ(wait_exit(5s), 0) << agent_log();
}

// The shipped unit: systemd-analyze verify (with ExecStart pointed at the built agent, which
// verify requires to exist) and its exposure score offline.
TEST(AgentServiceUnit, VerifiesAndIsHardened) {
  const fs::path unit = fs::path(HELMTUNE_SOURCE_DIR) / "config/systemd/helmtune-agent.service";
  std::ifstream in(unit);
  std::stringstream text;
  text << in.rdbuf();
  const std::string shipped = text.str();
  ASSERT_NE(shipped.find("ExecStart=/usr/bin/helmtune-agent "), std::string::npos);
  for (const char* line :
       {"Type=notify", "WatchdogSec=5", "Restart=on-failure", "User=helmtune",
        "SupplementaryGroups=dialout", "StateDirectory=helmtune", "LogsDirectory=helmtune",
        "ProtectSystem=strict", "NoNewPrivileges=yes", "DeviceAllow=char-ttyUSB rw"}) {
    EXPECT_NE(shipped.find(std::string("\n") + line + "\n"), std::string::npos) << line;
  }
  const fs::path dir = fs::temp_directory_path() / ("helmtune-unit-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path local = dir / "helmtune-agent.service";
  std::ofstream(local) << std::regex_replace(shipped, std::regex("/usr/bin/helmtune-agent"),
                                             HELMTUNE_AGENT);
  const auto verify =
      helmtune::test_support::run_program({"systemd-analyze", "verify", local.string()});
  EXPECT_EQ(verify.status, 0) << verify.out << verify.err;
  EXPECT_EQ(verify.err, "") << verify.err;
  const auto security = helmtune::test_support::run_program(
      {"systemd-analyze", "security", "--offline=true", "--no-pager", local.string()});
  const std::smatch score = [&] {
    std::smatch m;
    std::regex_search(security.out, m,
                      std::regex("Overall exposure level for "
                                 "helmtune-agent.service: ([0-9.]+) (\\w+)"));
    return m;
  }();
  ASSERT_EQ(score.size(), 3U) << security.out << security.err;
  std::cout << "systemd-analyze security: exposure " << score[1] << " " << score[2] << "\n";
  EXPECT_LT(std::stod(score[1]), 2.5);  // systemd's "OK" band ends at 4.9; aim lower
  fs::remove_all(dir);
}

}  // namespace
}  // namespace helmtune::agent_test
