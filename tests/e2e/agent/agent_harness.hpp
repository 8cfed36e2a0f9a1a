// The agent as a separate process on loopback DDS (own domain id and vehicle id per test
// process), and a test client speaking the topics a ground station uses. Shared by the
// agent's process tests.
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "helmtune/mcap/mcap.hpp"
#include "helmtune/test_support/dds_domain.hpp"
#include "helmtune/transport/transport.hpp"

namespace helmtune::agent_test {

namespace fs = std::filesystem;
namespace tp = helmtune::transport;
namespace msg = helmtune::msg;
using namespace std::chrono_literals;

constexpr double kPi = 3.14159265358979323846;
inline double rad(double deg) { return deg * kPi / 180.0; }

// This test process's domain, held for as long as it runs (tests/support).
inline int test_domain() { return test_support::test_domain(test_support::kAgentDomains); }

// The agent's arguments for UDP on loopback only, without shared memory; the Client then takes
// tp::Transport::Udp. For tests that kill -9 the agent while a client reads it: a Fast DDS 2.9
// participant still reading a killed peer's shared-memory segments can crash.
inline const std::vector<std::string> kLoopbackUdp = {"--udp", "--peer", "127.0.0.1", "--interface",
                                                      "127.0.0.1"};

// A scratch directory, a config derived from config/charlie.json, and the agent process.
class AgentFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    // Leftovers of crashed participants are cleaned once per run (tests/CMakeLists.txt).
    dir_ = fs::temp_directory_path() /
           ("helmtune-agent-test-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    vehicle_ = "itest" + std::to_string(getpid());
    std::ifstream in(std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json");
    config_ = nlohmann::json::parse(in);
    // The identification bounds hold for the paper's model: no servo lag, no waves.
    config_["rudder"]["rate_deg_s"] = 1000.0;
    config_["simulation"]["wave"]["torque_std_v_rad"] = 0.0;
    config_["safety"]["ground_link_timeout_s"] = 2.0;
    config_["state_dir"] = (dir_ / "state").string();
    config_["recording"]["directory"] = (dir_ / "logs").string();
  }
  void TearDown() override {
    stop_agent();
    fs::remove_all(dir_);
  }

  std::string write_config(const nlohmann::json& j, const std::string& name = "agent.json") {
    const fs::path p = dir_ / name;
    std::ofstream(p) << j.dump(2);
    return p.string();
  }

  // Starts the agent with its output in agent.log (or on `stdout_fd` if >= 0) and `extra`
  // arguments after the usual ones.
  void start_agent(double speed = 40.0, const std::string& config_path = {},
                   const std::vector<std::string>& extra = {}, int stdout_fd = -1) {
    const std::string cfg = config_path.empty() ? write_config(config_) : config_path;
    log_ = (dir_ / "agent.log").string();
    const std::string domain = std::to_string(test_domain());  // before fork: the pid changes
    const std::string spd = std::to_string(speed);
    std::vector<std::string> args = {HELMTUNE_AGENT, "--config", cfg,         "--speed", spd,
                                     "--domain",     domain,     "--vehicle", vehicle_};
    args.insert(args.end(), extra.begin(), extra.end());
    pid_ = fork();
    ASSERT_GE(pid_, 0);
    if (pid_ == 0) {
      if (stdout_fd >= 0) {
        dup2(stdout_fd, STDOUT_FILENO);
        dup2(stdout_fd, STDERR_FILENO);
      } else {
        FILE* f = std::freopen(log_.c_str(), "a", stdout);
        (void)f;
        dup2(fileno(stdout), STDERR_FILENO);
      }
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(HELMTUNE_AGENT, argv.data());
      _exit(127);
    }
  }

  // Waits for the agent to exit by itself; returns its exit status (-1: killed by a signal
  // or still running after the timeout, then killed).
  int wait_exit(std::chrono::milliseconds timeout) {
    if (pid_ <= 0) return -2;
    int status = 0;
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(20ms);
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return -1;
  }

  // Returns the exit status, or -1 if it had to be killed.
  int stop_agent(int sig = SIGTERM) {
    if (pid_ <= 0) return -2;
    kill(pid_, sig);
    int status = 0;
    for (int i = 0; i < 100; ++i) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(50ms);
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return -1;
  }

  std::string agent_log() const {
    std::ifstream in(log_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  fs::path dir_;
  std::string vehicle_;
  nlohmann::json config_;
  std::string log_;
  pid_t pid_ = -1;
};

inline std::int64_t mono_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// What a ground station sees and sends: one session, commands numbered from 1.
class Client {
 public:
  // `security_dir`: a station identity of the fleet (helmtune-certs); empty: security off.
  // `transport`: Local (shared memory and loopback UDP) or Udp on loopback only, to match an
  // agent started with kLoopbackUdp.
  explicit Client(const std::string& vehicle, const std::string& sender = "test-ground",
                  const std::string& security_dir = {},
                  tp::Transport transport = tp::Transport::Local)
      : node_(station_node(sender, security_dir, transport)),
        command_w(node_),
        heartbeat_w(node_),
        ack_r(node_),
        status_r(node_),
        event_r(node_),
        telemetry_r(node_),
        ident_r(node_),
        proposal_r(node_),
        gains_r(node_),
        vehicle_(vehicle),
        sender_(sender) {}

  bool wait_matched() {
    return command_w.wait_for_matched(1, 10s) && heartbeat_w.wait_for_matched(1, 10s) &&
           ack_r.wait_for_matched(1, 10s) && gains_r.wait_for_matched(1, 10s);
  }

  // Sends and waits for the ack of this command id. Matching is seen from this side first:
  // the agent's ack writer may not know this reader yet, so the same command (same id and
  // stamp) is sent again every 500 ms; the agent answers a repeat without executing it twice.
  std::optional<msg::CommandAck> send(msg::Command c, std::chrono::milliseconds timeout = 5s) {
    c.command_id(++next_id_);
    c.stamp_ns(mono_ns());
    return send_as_is(c, timeout);
  }
  // Sends `c` with its own command_id and stamp_ns (this client's sender and session).
  std::optional<msg::CommandAck> send_as_is(msg::Command c,
                                            std::chrono::milliseconds timeout = 5s) {
    c.vehicle_id(vehicle_);
    c.sender(sender_);
    c.session(session_);
    next_id_ = std::max(next_id_, c.command_id());
    const auto end = std::chrono::steady_clock::now() + timeout;
    auto next_send = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() < end) {
      if (std::chrono::steady_clock::now() >= next_send) {
        command_w.write(c);
        next_send += 500ms;
      }
      ack_r.wait_for_data(50ms);
      for (const msg::CommandAck& a : ack_r.take_all()) {
        if (a.command_id() == c.command_id() && a.sender() == sender_ && a.session() == session_) {
          return a;
        }
      }
    }
    return std::nullopt;
  }
  std::optional<msg::CommandAck> send(msg::CommandKind kind) {
    msg::Command c;
    c.kind(kind);
    return send(c);
  }
  std::optional<msg::CommandAck> heading(double deg) {
    msg::Command c;
    c.kind(msg::CMD_SET_HEADING);
    c.heading_rad(rad(deg));
    return send(c);
  }
  std::optional<msg::CommandAck> decide(msg::CommandKind kind, std::uint32_t id) {
    msg::Command c;
    c.kind(kind);
    c.proposal_id(id);
    return send(c);
  }
  void heartbeat() {
    msg::Heartbeat h;
    h.vehicle_id(vehicle_);
    h.sender(sender_);
    h.session(session_);
    h.stamp_ns(mono_ns());
    heartbeat_w.write(h);
  }
  std::uint64_t session() const { return session_; }
  std::uint64_t last_id() const { return next_id_; }
  const tp::Node& node() const { return node_; }

  // Polls `pred` on arriving samples of `reader` until it holds or the timeout passes,
  // sending a heartbeat every 200 ms when `keep_alive`.
  template <class T, class Pred>
  std::optional<T> wait_for(tp::Reader<T>& reader, Pred pred, std::chrono::milliseconds timeout,
                            bool keep_alive = true) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    auto next_beat = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() < end) {
      if (keep_alive && std::chrono::steady_clock::now() >= next_beat) {
        heartbeat();
        next_beat += 200ms;
      }
      reader.wait_for_data(50ms);
      for (const T& s : reader.take_all()) {
        if (s.vehicle_id() == vehicle_ && pred(s)) return s;
      }
    }
    return std::nullopt;
  }

 private:
  static tp::NodeOptions station_node(const std::string& sender, const std::string& security_dir,
                                      tp::Transport transport) {
    tp::NodeOptions options = tp::station_options(test_domain(), sender);
    options.security_dir = security_dir;
    options.transport = transport;
    if (transport != tp::Transport::Local) {
      options.peers = {"127.0.0.1"};
      options.interfaces = {"127.0.0.1"};
    }
    return options;
  }

  tp::Node node_;

 public:
  tp::Writer<msg::Command> command_w;
  tp::Writer<msg::Heartbeat> heartbeat_w;
  tp::Reader<msg::CommandAck> ack_r;
  tp::Reader<msg::AgentStatus> status_r;
  tp::Reader<msg::AgentEvent> event_r;
  tp::Reader<msg::Telemetry> telemetry_r;
  tp::Reader<msg::IdentificationStatus> ident_r;
  tp::Reader<msg::GainsProposal> proposal_r;
  tp::Reader<msg::ActiveGains> gains_r;

 private:
  std::string vehicle_;
  std::string sender_;
  // Fixed per test process (no randomness in tests); the agent keys on (sender, session).
  std::uint64_t session_ = 0x5E55'0000'0000ULL + static_cast<std::uint64_t>(getpid());
  std::uint64_t next_id_ = 0;
};

inline ::testing::AssertionResult accepted(const std::optional<msg::CommandAck>& a) {
  if (!a) return ::testing::AssertionFailure() << "no ack";
  if (a->result() != msg::RESULT_ACCEPTED) {
    return ::testing::AssertionFailure() << "rejected: " << a->reason();
  }
  return ::testing::AssertionSuccess();
}

// Every message of type T on `topic` in the agent's recordings under `dir`, in log order.
template <class T>
std::vector<T> recorded(const std::filesystem::path& dir, const std::string& topic) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<T> out;
  for (const auto& f : files) {
    helmtune::mcap::Reader log;
    log.open(f);
    std::uint16_t channel = 0;
    bool found = false;
    for (const auto& [cid, ch] : log.channels()) {
      if (ch.topic == topic) {
        channel = cid;
        found = true;
      }
    }
    if (!found) continue;
    for (const helmtune::mcap::Message& m : log.read_messages()) {
      if (m.channel_id != channel) continue;
      T t;
      if (helmtune::transport::from_cdr(m.data.data(), m.data.size(), t)) out.push_back(t);
    }
  }
  return out;
}

}  // namespace helmtune::agent_test
