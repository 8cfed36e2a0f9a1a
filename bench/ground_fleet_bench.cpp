// The ground station in front of a fleet of 16 vehicles, each at 8 Hz.
//   FleetViewModel: the view-model and the drawing in this process, on simulated time: every
//     100 ms frame takes in the telemetry due (8 Hz each), status (1 Hz), identification
//     (1 Hz, the eight vehicles in an experiment) and an agent event every 30 s per vehicle,
//     sends the heartbeats, computes screen() and draws it with ncurses at 120x40 into
//     /dev/null. Counters: CPU per simulated second as % of one core (in total and per part),
//     and the resident memory growth from minute 3 (the 180 s charts are full) to minute 10.
//   StationBinary: helmtune-ground itself in a tmux pane of 120x40, the 16 vehicles' telemetry,
//     status and identification published from a thread here on a domain of its own; the
//     station's CPU from /proc/<pid>/stat over 20 s, after 3 s to discover the vehicles.
#include <benchmark/benchmark.h>
#include <curses.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iterator>
#include <memory>
#include <numbers>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds_adapter.hpp"
#include "helmtune/ground/view_model.hpp"
#include "helmtune/transport/transport.hpp"
#include "screen_draw.hpp"

namespace {

namespace gr = helmtune::ground;
namespace tp = helmtune::transport;
namespace msg = helmtune::msg;
using namespace std::chrono_literals;

constexpr int kVehicles = 16;
constexpr double kTelemetryRateHz = 8.0;
constexpr double kFramePeriodS = 0.1;
constexpr double kChartFullS = 180.0;  // ViewModelConfig::chart_window_s
constexpr double kSimulatedS = 600.0;
constexpr double kEventEveryS = 30.0;
constexpr int kColumns = 120, kRows = 40;

std::string vehicle_id(int i) {
  char id[16];
  std::snprintf(id, sizeof id, "fleet-%02d", i);
  return id;
}

// Half the fleet holds a heading, the other half runs a relay experiment.
bool in_experiment(int i) { return i % 2 == 1; }

// Vehicle i's telemetry sample k, at its loop time t_s.
msg::Telemetry telemetry(int i, std::uint32_t k, double t_s, std::int64_t stamp_ns) {
  const double pi = std::numbers::pi;
  const double ref = std::fmod(0.4 * i, 2.0 * pi);
  const double swing = in_experiment(i) ? 0.3 : 0.02;
  const double err = swing * std::sin(0.5 * t_s + i);
  msg::Telemetry m;
  m.vehicle_id(vehicle_id(i));
  m.stamp_ns(stamp_ns);
  m.loop_time_s(t_s);
  m.mode(in_experiment(i) ? msg::MODE_SELF_OSCILLATION : msg::MODE_HEADING_HOLD);
  m.heading_rad(std::fmod(ref - err + 2.0 * pi, 2.0 * pi));
  m.reference_rad(ref);
  m.heading_error_rad(err);
  m.yaw_rate_rps(-0.5 * swing * std::cos(0.5 * t_s + i));
  m.rudder_max_rad(0.61);
  if (in_experiment(i)) {
    m.relay_state(err > 0.0 ? msg::RELAY_HIGH : msg::RELAY_LOW);
    m.rudder_cmd_rad(err > 0.0 ? 0.44 : -0.44);
    m.relay_input_rad(err);
    m.relay_output_rad(0.44);
    m.relay_hysteresis_rad(0.17);
  } else {
    m.relay_state(msg::RELAY_OFF);
    m.rudder_cmd_rad(3.0 * err);
  }
  m.estimator(msg::ESTIMATOR_KALMAN);
  m.compass_age_s(0.25);
  m.seq(k);
  m.speed_over_ground_mps(-1.0);
  m.course_over_ground_rad(-1.0);
  return m;
}

msg::AgentStatus status(int i, double t_s, std::int64_t stamp_ns) {
  msg::AgentStatus m;
  m.vehicle_id(vehicle_id(i));
  m.stamp_ns(stamp_ns);
  m.version("0.1.0");
  m.uptime_s(t_s);
  m.loop_period_mean_s(0.125);
  m.compass_healthy(true);
  m.compass_age_s(0.25);
  m.simulated(true);
  m.speed_factor(1.0);
  m.ground_stations_seen(1);
  m.heartbeats_received(static_cast<std::uint64_t>(t_s));
  return m;
}

msg::IdentificationStatus identification(int i, double t_s, std::int64_t stamp_ns) {
  msg::IdentificationStatus m;
  m.vehicle_id(vehicle_id(i));
  m.stamp_ns(stamp_ns);
  m.experiment_id(1);
  m.phase(msg::PHASE_COLLECTING);
  m.half_periods_collected(static_cast<std::uint32_t>(t_s / 6.0) % 50);
  m.half_periods_required(50);
  m.spread_amplitude(0.04);
  m.spread_period(0.03);
  m.spread_hysteresis(0.05);
  m.spread_threshold(0.10);
  m.amplitude_rad(0.3);
  m.period_s(12.0);
  m.hysteresis_measured_rad(0.17);
  m.time_high_s(6.1);
  m.time_low_s(5.9);
  m.bias_torque(1.1);
  m.elapsed_s(t_s);
  m.time_limit_s(3600.0);
  return m;
}

msg::AgentEvent agent_event(int i, double t_s, std::int64_t stamp_ns) {
  msg::AgentEvent m;
  m.vehicle_id(vehicle_id(i));
  m.stamp_ns(stamp_ns);
  m.loop_time_s(t_s);
  m.severity(msg::EVENT_INFO);
  m.source("autopilot");
  m.text("half-period " + std::to_string(static_cast<int>(t_s / 6.0)) +
         ": 6.0 s, amplitude 17.2 deg");
  return m;
}

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Resident memory of this process [KiB].
double rss_kib() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1024.0;
}

// An ncurses screen of 120x40 whose output goes to /dev/null: the drawing is done, the
// escapes written, nothing shown. Made once per process.
bool make_null_terminal() {
  static const bool made = [] {
    setenv("COLUMNS", std::to_string(kColumns).c_str(), 1);
    setenv("LINES", std::to_string(kRows).c_str(), 1);
    FILE* out = std::fopen("/dev/null", "w");
    FILE* in = std::fopen("/dev/null", "r");
    if (out == nullptr || in == nullptr) return false;
    SCREEN* screen = newterm("xterm-256color", out, in);
    if (screen == nullptr) return false;
    set_term(screen);
    gr::init_colors();
    return LINES == kRows && COLS == kColumns;
  }();
  return made;
}

void FleetViewModel(benchmark::State& state) {
  if (!make_null_terminal()) {
    state.SkipWithError("no 120x40 ncurses screen on /dev/null (xterm-256color terminfo?)");
    return;
  }
  const int frames = static_cast<int>(std::lround(kSimulatedS / kFramePeriodS));
  double feed_s = 0.0, screen_s = 0.0, draw_s = 0.0, total_s = 0.0;
  double rss_full = 0.0, rss_end = 0.0;
  std::size_t heading_points = 0, events = 0, rows = 0;
  for (auto _ : state) {
    gr::ViewModelConfig config;
    config.sender = "bench";
    gr::ViewModel vm(config);
    std::array<std::uint32_t, kVehicles> seq{};
    std::array<double, kVehicles> next_telemetry_s{}, next_status_s{}, next_event_s{};
    for (int i = 0; i < kVehicles; ++i) {
      const double offset_s = i / (kTelemetryRateHz * kVehicles);  // not all at once
      next_telemetry_s[static_cast<std::size_t>(i)] = offset_s;
      next_status_s[static_cast<std::size_t>(i)] = offset_s;
      next_event_s[static_cast<std::size_t>(i)] = offset_s;
    }
    gr::DrawContext ctx;
    ctx.color = true;
    ctx.clock = "12:00:00";
    ctx.bell = false;
    const double start_s = thread_cpu_s();
    for (int f = 1; f <= frames; ++f) {
      const double now = f * kFramePeriodS;
      const auto stamp = static_cast<std::int64_t>(now * 1e9);
      const double t0 = thread_cpu_s();
      for (int i = 0; i < kVehicles; ++i) {
        const auto v = static_cast<std::size_t>(i);
        const std::string id = vehicle_id(i);
        for (; next_telemetry_s[v] <= now; next_telemetry_s[v] += 1.0 / kTelemetryRateHz) {
          vm.on_telemetry(id, gr::from_msg(telemetry(i, seq[v]++, next_telemetry_s[v], stamp)),
                          now);
        }
        for (; next_status_s[v] <= now; next_status_s[v] += 1.0) {
          vm.on_status(id, gr::from_msg(status(i, now, stamp)), now);
          if (in_experiment(i)) {
            vm.on_identification(id, gr::from_msg(identification(i, now, stamp)), now);
          }
        }
        for (; next_event_s[v] <= now; next_event_s[v] += kEventEveryS) {
          vm.on_agent_event(id, gr::from_msg(agent_event(i, now, stamp)), now);
        }
      }
      vm.on_telemetry_writers(kVehicles, now);
      const double t1 = thread_cpu_s();
      benchmark::DoNotOptimize(vm.heartbeats(now));
      const gr::Screen s = vm.screen(now);
      const double t2 = thread_cpu_s();
      ctx.now_s = now;
      gr::draw_screen(s, ctx);
      const double t3 = thread_cpu_s();
      feed_s += t1 - t0;
      screen_s += t2 - t1;
      draw_s += t3 - t2;
      if (f == static_cast<int>(std::lround(kChartFullS / kFramePeriodS))) rss_full = rss_kib();
      if (f == frames) {
        rss_end = rss_kib();
        heading_points = s.heading_chart.size();
        events = s.events.size();
        rows = s.vehicles.size();
      }
    }
    total_s += thread_cpu_s() - start_s;
  }
  const double simulated_s = kSimulatedS * static_cast<double>(state.iterations());
  state.counters["cpu_pct"] = 100.0 * total_s / simulated_s;
  state.counters["feed_pct"] = 100.0 * feed_s / simulated_s;
  state.counters["screen_pct"] = 100.0 * screen_s / simulated_s;
  state.counters["draw_pct"] = 100.0 * draw_s / simulated_s;
  state.counters["rss_growth_kib"] = rss_end - rss_full;
  state.counters["rss_mib"] = rss_end / 1024.0;
  state.counters["chart_points"] = static_cast<double>(heading_points);
  state.counters["events"] = static_cast<double>(events);
  state.counters["vehicles"] = static_cast<double>(rows);
}
BENCHMARK(FleetViewModel)->Iterations(1)->Unit(benchmark::kMillisecond);

// ---- The real station -------------------------------------------------------------------

std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

bool sh(const std::string& command) { return std::system(command.c_str()) == 0; }

std::string shell_out(const std::string& command) {
  std::string out;
  FILE* p = popen(command.c_str(), "r");
  if (p == nullptr) return out;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  pclose(p);
  return out;
}

// utime + stime of a process [s]; < 0 when it is gone.
double process_cpu_s(long pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  if (!std::getline(in, stat)) return -1.0;
  std::istringstream fields(stat.substr(stat.rfind(')') + 2));  // from field 3, the state
  std::string skip;
  for (int k = 3; k < 14; ++k) fields >> skip;
  double utime = 0.0, stime = 0.0;
  fields >> utime >> stime;
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// VmRSS of a process [KiB].
double process_rss_kib(long pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atof(line.c_str() + 6);
  }
  return 0.0;
}

// The 16 vehicles' telemetry at 8 Hz (spread over the period), status and identification at
// 1 Hz, until `stop`.
void publish_fleet(int domain, const std::atomic<bool>& stop) {
  // One node per vehicle, each in its own partition, as the station takes them.
  struct Vehicle {
    explicit Vehicle(const tp::NodeOptions& options)
        : node(options), telemetry_w(node), status_w(node), identification_w(node) {}
    tp::Node node;
    tp::Writer<msg::Telemetry> telemetry_w;
    tp::Writer<msg::AgentStatus> status_w;
    tp::Writer<msg::IdentificationStatus> identification_w;
  };
  std::vector<std::unique_ptr<Vehicle>> fleet;
  for (int i = 0; i < kVehicles; ++i) {
    fleet.push_back(std::make_unique<Vehicle>(tp::vehicle_options(domain, vehicle_id(i))));
  }
  const auto start = std::chrono::steady_clock::now();
  const auto slot = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / (kTelemetryRateHz * kVehicles)));
  std::uint64_t n = 0;
  for (auto next = start; !stop.load(); next += slot, ++n) {
    std::this_thread::sleep_until(next);
    const int i = static_cast<int>(n % kVehicles);
    const auto k = static_cast<std::uint32_t>(n / kVehicles);
    const double t_s = k / kTelemetryRateHz;
    const std::int64_t stamp = mono_ns();
    Vehicle& v = *fleet[static_cast<std::size_t>(i)];
    v.telemetry_w.write(telemetry(i, k, t_s, stamp));
    if (k % 8 == 0) {
      v.status_w.write(status(i, t_s, stamp));
      if (in_experiment(i)) v.identification_w.write(identification(i, t_s, stamp));
    }
  }
}

void StationBinary(benchmark::State& state) {
  if (shell_out("command -v tmux").empty()) {
    state.SkipWithError("tmux is required");
    return;
  }
  unsetenv("TMUX");
  const int domain = static_cast<int>(getpid() % 90) + 140;
  const std::string socket = "helmtune-ground-bench-" + std::to_string(getpid());
  const std::string tmux = "tmux -L " + socket + " -f /dev/null ";
  double cpu_pct = 0.0, tmux_pct = 0.0, rss = 0.0, rss_growth = 0.0, listed = 0.0;
  for (auto _ : state) {
    std::atomic<bool> stop{false};
    std::thread fleet(publish_fleet, domain, std::cref(stop));
    const std::string ground = std::string("exec '") + HELMTUNE_GROUND + "' --domain " +
                               std::to_string(domain) + " --sender ground-bench --no-bell " +
                               "2>/dev/null";
    const bool started = sh(tmux + "new-session -d -s gb -x " + std::to_string(kColumns) + " -y " +
                            std::to_string(kRows) + " \"" + ground + "\"");
    const long pid = std::atol(shell_out(tmux + "list-panes -t gb -F '#{pane_pid}'").c_str());
    const long server = std::atol(shell_out(tmux + "display-message -p '#{pid}'").c_str());
    std::this_thread::sleep_for(3s);
    const double cpu0 = process_cpu_s(pid), tmux0 = process_cpu_s(server);
    const double rss0 = process_rss_kib(pid);
    const auto t0 = std::chrono::steady_clock::now();
    std::this_thread::sleep_for(20s);
    const double cpu1 = process_cpu_s(pid), tmux1 = process_cpu_s(server);
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rss = process_rss_kib(pid);
    state.SetIterationTime(wall_s);
    // The picker lists every vehicle the station has seen.
    sh(tmux + "send-keys -t gb v");
    std::this_thread::sleep_for(500ms);
    const std::string pane = shell_out(tmux + "capture-pane -p -t gb");
    const std::regex row(R"([* ] fleet-\d\d\s+(LINK \w+|NO DATA)\s+\d+\.\ds)");
    const auto rows =
        std::distance(std::sregex_iterator(pane.begin(), pane.end(), row), std::sregex_iterator());
    sh(tmux + "kill-server");
    stop = true;
    fleet.join();
    if (!started || pid <= 0 || cpu0 < 0.0 || cpu1 < 0.0) {
      state.SkipWithError("helmtune-ground did not run in the tmux pane");
      return;
    }
    cpu_pct = 100.0 * (cpu1 - cpu0) / wall_s;
    tmux_pct = 100.0 * (tmux1 - tmux0) / wall_s;
    rss_growth = rss - rss0;
    listed = static_cast<double>(rows);
  }
  state.counters["cpu_pct"] = cpu_pct;
  state.counters["tmux_cpu_pct"] = tmux_pct;
  state.counters["rss_mib"] = rss / 1024.0;
  state.counters["rss_growth_kib"] = rss_growth;
  state.counters["vehicles"] = listed;
}
// About 25 s each: three runs whatever --benchmark_repetitions says.
BENCHMARK(StationBinary)->Iterations(1)->Repetitions(3)->UseManualTime()->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
