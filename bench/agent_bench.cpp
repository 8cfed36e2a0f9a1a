// helmtune-agent over one minute of loop time: end-to-end telemetry latency (agent write to
// client receive, loopback DDS on one machine, both stamps CLOCK_MONOTONIC), telemetry loss,
// and the agent's CPU time and peak memory, black box recording on. The minute holds a
// heading and runs a relay
// experiment, with a heartbeat every second as a ground station would send.
//   agent_bench [--seconds S] [--speed K] [--domain N]
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include "helmtune/transport/transport.hpp"

namespace {

namespace tp = helmtune::transport;
namespace msg = helmtune::msg;
using namespace std::chrono_literals;

std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)));
  return v[i];
}

int usage() {
  std::fprintf(stderr, "usage: agent_bench [--seconds S] [--speed K] [--domain N]\n");
  return 64;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 60.0, speed = 1.0;
  int domain = static_cast<int>(getpid() % 90) + 140;
  for (int i = 1; i < argc; ++i) {
    if (i + 1 >= argc) return usage();
    if (std::strcmp(argv[i], "--seconds") == 0) {
      seconds = std::atof(argv[++i]);
    } else if (std::strcmp(argv[i], "--speed") == 0) {
      speed = std::atof(argv[++i]);
    } else if (std::strcmp(argv[i], "--domain") == 0) {
      domain = std::atoi(argv[++i]);
    } else {
      return usage();
    }
  }
  if (!(seconds > 0.0) || !(speed > 0.0)) return usage();

  const std::filesystem::path state =
      std::filesystem::temp_directory_path() / ("helmtune-agent-bench-" + std::to_string(getpid()));
  const std::string vehicle = "bench" + std::to_string(getpid());
  const std::string config = std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json";
  const std::string dom = std::to_string(domain), spd = std::to_string(speed),
                    dur = std::to_string(seconds);
  const pid_t agent = fork();
  if (agent < 0) return 1;
  if (agent == 0) {
    if (!std::freopen("/dev/null", "w", stdout)) _exit(126);
    execl(HELMTUNE_AGENT, HELMTUNE_AGENT, "--config", config.c_str(), "--speed", spd.c_str(),
          "--duration", dur.c_str(), "--domain", dom.c_str(), "--vehicle", vehicle.c_str(),
          "--state-dir", state.c_str(), "--record-dir", (state / "logs").c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }

  std::vector<double> latency_us;
  std::uint32_t first_seq = 0, last_seq = 0;
  std::uint64_t received = 0;
  msg::AgentStatus last_status;
  bool have_status = false;
  bool experiment_started = false;
  rusage usage_agent{};
  int status = 0;
  {
    const tp::Node node(tp::station_options(domain, "agent-bench"));
    tp::Writer<msg::Command> commands(node);
    tp::Writer<msg::Heartbeat> heartbeats(node);
    tp::Reader<msg::Telemetry> telemetry(node);
    tp::Reader<msg::AgentStatus> agent_status(node);
    std::uint64_t next_id = 1;
    const auto session = static_cast<std::uint64_t>(getpid());
    auto send = [&](msg::CommandKind kind, double heading_rad = 0.0) {
      msg::Command c;
      c.vehicle_id(vehicle);
      c.sender("agent-bench");
      c.session(session);
      c.command_id(next_id++);
      c.kind(kind);
      c.heading_rad(heading_rad);
      c.stamp_ns(mono_ns());
      commands.write(c);
    };
    if (!commands.wait_for_matched(1, 10s)) {
      std::fprintf(stderr, "agent_bench: the agent did not appear on domain %d\n", domain);
      kill(agent, SIGKILL);
      waitpid(agent, nullptr, 0);
      return 1;
    }
    bool heading_sent = false;
    auto next_beat = std::chrono::steady_clock::now();
    while (wait4(agent, &status, WNOHANG, &usage_agent) == 0) {
      if (std::chrono::steady_clock::now() >= next_beat) {
        msg::Heartbeat beat;
        beat.vehicle_id(vehicle);
        beat.sender("agent-bench");
        beat.session(session);
        beat.stamp_ns(mono_ns());
        heartbeats.write(beat);
        next_beat += 1s;
      }
      telemetry.wait_for_data(20ms);
      const std::int64_t now = mono_ns();
      for (const msg::Telemetry& t : telemetry.take_all()) {
        if (t.vehicle_id() != vehicle) continue;
        latency_us.push_back(1e-3 * static_cast<double>(now - t.stamp_ns()));
        if (received++ == 0) first_seq = t.seq();
        last_seq = t.seq();
        // Heading hold from the start, the experiment after 10 s (sent again until seen).
        if (t.mode() == msg::MODE_IDLE && !heading_sent) send(msg::CMD_SET_HEADING, 1.0);
        heading_sent = heading_sent || t.mode() == msg::MODE_HEADING_HOLD;
        if (t.loop_time_s() > 10.0 && t.mode() == msg::MODE_HEADING_HOLD && !experiment_started) {
          send(msg::CMD_START_EXPERIMENT);
        }
        experiment_started = experiment_started || t.mode() == msg::MODE_SELF_OSCILLATION;
      }
      for (const msg::AgentStatus& s : agent_status.take_all()) {
        if (s.vehicle_id() == vehicle) {
          last_status = s;
          have_status = true;
        }
      }
    }
  }
  std::filesystem::remove_all(state);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "agent_bench: the agent failed (status %d)\n", status);
    return 1;
  }
  const double cpu_s =
      static_cast<double>(usage_agent.ru_utime.tv_sec + usage_agent.ru_stime.tv_sec) +
      1e-6 * static_cast<double>(usage_agent.ru_utime.tv_usec + usage_agent.ru_stime.tv_usec);
  const double wall_s = seconds / speed;
  const std::uint64_t expected = received ? last_seq - first_seq + 1 : 0;
  std::printf("agent over %.0f s of loop time at %gx (%.0f s wall), experiment %s\n", seconds,
              speed, wall_s, experiment_started ? "run" : "NOT started");
  std::printf(
      "telemetry latency, write to receive: median %.0f us, p90 %.0f us, p99 %.0f us, "
      "max %.0f us (%llu samples)\n",
      percentile(latency_us, 0.5), percentile(latency_us, 0.9), percentile(latency_us, 0.99),
      percentile(latency_us, 1.0), static_cast<unsigned long long>(latency_us.size()));
  std::printf("telemetry received %llu of %llu sent in that span (%.2f %% lost)\n",
              static_cast<unsigned long long>(received), static_cast<unsigned long long>(expected),
              expected
                  ? 100.0 * static_cast<double>(expected - received) / static_cast<double>(expected)
                  : 0.0);
  std::printf("agent CPU %.2f s = %.2f %% of one core; peak resident memory %.1f MiB\n", cpu_s,
              100.0 * cpu_s / wall_s, static_cast<double>(usage_agent.ru_maxrss) / 1024.0);
  if (have_status) {
    std::printf(
        "agent loop: period mean %.4f s, jitter %.1f us, max %.4f s, overruns %llu, "
        "CPU per step mean %.1f us, max %.1f us\n",
        last_status.loop_period_mean_s(), 1e6 * last_status.loop_period_jitter_s(),
        last_status.loop_period_max_s(), static_cast<unsigned long long>(last_status.overruns()),
        1e6 * last_status.cpu_per_step_mean_s(), 1e6 * last_status.cpu_per_step_max_s());
  }
  return 0;
}
