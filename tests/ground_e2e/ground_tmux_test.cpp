// helmtune-ground end to end: helmtune-agent (simulated vessel, 20x) and helmtune-ground as
// separate processes on loopback DDS; the ground station runs in a detached tmux session of
// its own (own socket), is driven with send-keys and read with capture-pane. Each test process
// uses its own DDS domain id and vehicle id.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// 60-99: clear of most of the other suites' ranges for the usual pids.
int test_domain() { return 60 + static_cast<int>(getpid() % 40); }

constexpr double kLinkTimeoutS = 3.0;

std::string quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

// Runs a shell command; returns its standard output.
std::string run(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) out.append(buffer.data(), n);
  pclose(pipe);
  return out;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> lines_of(const std::string& screen) {
  std::vector<std::string> lines;
  std::istringstream in(screen);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// A line holding every word (case-insensitive).
bool has_line_with(const std::string& screen, std::initializer_list<const char*> words) {
  for (const std::string& line : lines_of(screen)) {
    const std::string l = lower(line);
    bool all = true;
    for (const char* w : words) all = all && l.find(lower(w)) != std::string::npos;
    if (all) return true;
  }
  return false;
}

// The numbers of the first gains row named `name`: active, then proposed when shown.
std::vector<double> gain_row(const std::string& screen, const std::string& name) {
  const std::string number = R"((-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?))";
  const std::regex row(name + R"(\s+)" + number + R"((?:\s+)" + number + ")?");
  for (const std::string& line : lines_of(screen)) {
    std::smatch m;
    if (!std::regex_search(line, m, row)) continue;
    std::vector<double> values{std::stod(m[1].str())};
    if (m[2].matched) values.push_back(std::stod(m[2].str()));
    return values;
  }
  return {};
}

std::optional<unsigned> pending_proposal(const std::string& screen) {
  std::smatch m;
  if (std::regex_search(screen, m, std::regex(R"(proposal #(\d+) PENDING)"))) {
    return static_cast<unsigned>(std::stoul(m[1].str()));
  }
  return std::nullopt;
}

class GroundE2e : public ::testing::Test {
 protected:
  void SetUp() override {
    // Leftovers of crashed participants; failure (no fastdds tool) does not matter.
    [[maybe_unused]] const int rc =
        std::system("command -v fastdds >/dev/null 2>&1 && fastdds shm clean >/dev/null 2>&1");
    ASSERT_EQ(std::system("command -v tmux >/dev/null 2>&1"), 0) << "tmux is required";
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = fs::temp_directory_path() / ("helmtune-ground-e2e-" + std::to_string(getpid()) + "-" +
                                        name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    vehicle_ = "gse2e" + std::to_string(getpid());
    socket_ = "helmtune-ground-e2e-" + std::to_string(getpid());

    std::ifstream in(std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json");
    nlohmann::json config = nlohmann::json::parse(in);
    config["rudder"]["rate_deg_s"] = 1000.0;
    config["simulation"]["wave"]["torque_std_v_rad"] = 0.0;
    config["state_dir"] = (dir_ / "state").string();
    config["recording"]["directory"] = (dir_ / "logs").string();
    config_path_ = (dir_ / "agent.json").string();
    std::ofstream(config_path_) << config.dump(2);
  }

  void TearDown() override {
    run(tmux() + " kill-server >/dev/null 2>&1");
    stop_agent();
    if (HasFailure()) {
      std::cerr << "---- last screen\n" << last_screen_ << "---- ground stderr\n"
                << read_text(dir_ / "ground.err") << "---- agent log (tail)\n";
      const std::string log = read_text(dir_ / "agent.log");
      std::cerr << log.substr(log.size() > 3000 ? log.size() - 3000 : 0) << "\n";
    }
    fs::remove_all(dir_);
  }

  std::string tmux() const { return "tmux -L " + quote(socket_) + " -f /dev/null"; }

  void start_agent() {
    const std::string domain = std::to_string(test_domain());  // before fork: the pid changes
    const std::string log = (dir_ / "agent.log").string();
    agent_ = fork();
    ASSERT_GE(agent_, 0);
    if (agent_ == 0) {
      FILE* f = std::freopen(log.c_str(), "a", stdout);
      static_cast<void>(f);
      dup2(fileno(stdout), STDERR_FILENO);
      execl(HELMTUNE_AGENT, HELMTUNE_AGENT, "--config", config_path_.c_str(), "--speed", "20",
            "--domain", domain.c_str(), "--vehicle", vehicle_.c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
  }

  void stop_agent(int sig = SIGTERM) {
    if (agent_ <= 0) return;
    kill(agent_, sig);
    int status = 0;
    for (int i = 0; i < 100; ++i) {
      if (waitpid(agent_, &status, WNOHANG) == agent_) {
        agent_ = -1;
        return;
      }
      std::this_thread::sleep_for(50ms);
    }
    kill(agent_, SIGKILL);
    waitpid(agent_, &status, 0);
    agent_ = -1;
  }

  // The ground station in a detached 120x40 tmux session; the pane stays after it exits.
  void start_ground(const std::string& env = {}) {
    const std::string command =
        env + " " + quote(HELMTUNE_GROUND) + " --domain " + std::to_string(test_domain()) +
        " --vehicle " + quote(vehicle_) + " --sender " + quote("e2e-" + vehicle_) +
        " --link-timeout " + std::to_string(kLinkTimeoutS) + " 2>" +
        quote((dir_ / "ground.err").string()) + "; echo GROUND EXITED $?; sleep 600";
    const int rc = std::system((tmux() + " new-session -d -s gs -x 120 -y 40 " +
                                quote("env -u TMUX " + command) + " >/dev/null 2>&1")
                                   .c_str());
    ASSERT_EQ(rc, 0) << "tmux new-session failed";
  }

  void keys(const std::string& tmux_keys) {
    run(tmux() + " send-keys -t gs " + tmux_keys + " >/dev/null 2>&1");
  }
  void type(const std::string& text) {
    run(tmux() + " send-keys -t gs -l " + quote(text) + " >/dev/null 2>&1");
  }

  std::string screen() {
    last_screen_ = run(tmux() + " capture-pane -p -t gs 2>/dev/null");
    return last_screen_;
  }

  // Polls the screen until `pred` holds; the screen then, or nullopt on timeout.
  std::optional<std::string> wait_for(const std::function<bool(const std::string&)>& pred,
                                      std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      std::string s = screen();
      if (pred(s)) return s;
      if (s.find("GROUND EXITED") != std::string::npos) return std::nullopt;
      std::this_thread::sleep_for(100ms);
    }
    return std::nullopt;
  }
  std::optional<std::string> wait_for_text(const std::string& text,
                                           std::chrono::milliseconds timeout) {
    return wait_for([&](const std::string& s) { return s.find(text) != std::string::npos; },
                    timeout);
  }

  // Agent and station up, the link shown OK, heading hold on 90 deg.
  void bring_up() {
    start_agent();
    start_ground();
    ASSERT_TRUE(wait_for_text("LINK OK", 60s)) << "no telemetry on the screen";
    keys("h");
    ASSERT_TRUE(wait_for_text("SET HEADING", 10s)) << "no heading form";
    type("90");
    keys("Enter");
    ASSERT_TRUE(wait_for_text("HEADING_HOLD", 30s));
    // The agent refuses an experiment until the heading has come close to the reference.
    const std::regex err_field(R"(err\s+([-+]?[0-9]+\.[0-9]))");
    ASSERT_TRUE(wait_for(
        [&](const std::string& s) {
          std::smatch m;
          return std::regex_search(s, m, err_field) && std::abs(std::stod(m[1].str())) < 5.0;
        },
        60s))
        << "the heading did not settle on 90 deg";
  }

  // Starts an experiment with the form's defaults; returns the pending proposal's id.
  unsigned run_experiment() {
    keys("e");
    EXPECT_TRUE(wait_for_text("START EXPERIMENT", 10s)) << "no experiment form";
    keys("Enter");
    const auto s = wait_for([](const std::string& x) { return pending_proposal(x).has_value(); },
                            90s);
    if (!s) {
      ADD_FAILURE() << "no pending proposal on the screen";
      return 0;
    }
    return *pending_proposal(*s);
  }

  fs::path dir_;
  std::string vehicle_;
  std::string socket_;
  std::string config_path_;
  std::string last_screen_;
  pid_t agent_ = -1;
};

TEST_F(GroundE2e, ApprovalSwitchesToTheProposedGains) {
  ASSERT_NO_FATAL_FAILURE(bring_up());
  const unsigned id = run_experiment();
  ASSERT_GT(id, 0u);
  const std::vector<double> k_i = gain_row(screen(), "K_I");
  ASSERT_EQ(k_i.size(), 2u) << "K_I row without a proposed value";
  const double proposed = k_i[1];

  keys("a");
  const std::string confirm = "approve proposal " + std::to_string(id);
  ASSERT_TRUE(wait_for([&](const std::string& s) { return has_line_with(s, {confirm.c_str()}); },
                       10s))
      << "the confirmation does not show the proposal id";
  keys("y");
  EXPECT_TRUE(wait_for([](const std::string& s) { return has_line_with(s, {"approve", "accept"}); },
                       30s))
      << "no acknowledgement of the approval";
  EXPECT_TRUE(wait_for(
      [&](const std::string& s) {
        const std::vector<double> row = gain_row(s, "K_I");
        return !row.empty() && std::fabs(row[0] - proposed) <= 1e-3 * std::fabs(proposed);
      },
      30s))
      << "active K_I did not become " << proposed;
  EXPECT_TRUE(wait_for_text("proposal #" + std::to_string(id) + " APPROVED", 10s));
}

TEST_F(GroundE2e, RejectionKeepsTheActiveGains) {
  ASSERT_NO_FATAL_FAILURE(bring_up());
  const unsigned id = run_experiment();
  ASSERT_GT(id, 0u);
  const std::vector<double> before = gain_row(screen(), "K_I");
  ASSERT_FALSE(before.empty());

  keys("r");
  const std::string confirm = "reject proposal " + std::to_string(id);
  ASSERT_TRUE(wait_for([&](const std::string& s) { return has_line_with(s, {confirm.c_str()}); },
                       10s))
      << "the confirmation does not show the proposal id";
  keys("y");
  EXPECT_TRUE(wait_for([](const std::string& s) { return has_line_with(s, {"reject", "accept"}); },
                       30s))
      << "no acknowledgement of the rejection";
  const auto s = wait_for_text("proposal #" + std::to_string(id) + " REJECTED", 30s);
  ASSERT_TRUE(s);
  const std::vector<double> after = gain_row(*s, "K_I");
  ASSERT_FALSE(after.empty());
  EXPECT_DOUBLE_EQ(after[0], before[0]);
  EXPECT_NE(s->find("active from config"), std::string::npos);
}

// Also the monochrome path: NO_COLOR set.
TEST_F(GroundE2e, KilledAgentShowsTheLinkLost) {
  start_agent();
  start_ground("NO_COLOR=1");
  ASSERT_TRUE(wait_for_text("LINK OK", 60s)) << "no telemetry on the screen";
  kill(agent_, SIGKILL);
  int status = 0;
  waitpid(agent_, &status, 0);
  agent_ = -1;
  const auto killed = Clock::now();
  const auto s = wait_for_text("LINK LOST", std::chrono::milliseconds(
                                                static_cast<int>((kLinkTimeoutS + 2.0) * 1000)));
  ASSERT_TRUE(s) << "the link is not shown LOST within " << kLinkTimeoutS + 2.0 << " s";
  EXPECT_GE(std::chrono::duration<double>(Clock::now() - killed).count(), kLinkTimeoutS - 0.5);
}

}  // namespace
