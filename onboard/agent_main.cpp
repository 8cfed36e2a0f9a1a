// helmtune-agent: the onboard process. Runs the autopilot at a fixed rate on absolute
// deadlines, on the simulated vessel until real sensors are wired, and speaks DDS: telemetry,
// identification status, gains proposal and active gains, command acks, events and agent
// status. Commands pass the CommandGate (repeats, age) before the supervisor executes them.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <memory>
#include <optional>
#include <string>

#include "dds_adapter.hpp"
#include "helmtune/agent/command_gate.hpp"
#include "helmtune/agent/config.hpp"
#include "helmtune/agent/gains_store.hpp"
#include "helmtune/agent/supervisor.hpp"
#include "helmtune/agent/vehicle_io.hpp"
#include "helmtune/recording/recorder.hpp"
#include "helmtune/transport/transport.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

constexpr const char* kVersion = "0.1.0";

double mono_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The stamp of every message: CLOCK_MONOTONIC, comparable across processes on one machine.
std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Log time of the recordings: ns since the Unix epoch.
std::uint64_t unix_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void sleep_until(double deadline_s) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(std::floor(deadline_s));
  ts.tv_nsec = static_cast<long>((deadline_s - std::floor(deadline_s)) * 1e9);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && !g_stop) {
  }
}

// Loop timing: period between wake-ups, jitter, overruns, CPU per step.
struct LoopStats {
  double sum = 0, sum_sq = 0, max = 0, cpu_sum = 0, cpu_max = 0;
  std::uint64_t n = 0, overruns = 0;
  void add_period(double period_s) {
    sum += period_s;
    sum_sq += period_s * period_s;
    max = std::max(max, period_s);
    ++n;
  }
  void add_cpu(double cpu_s) {
    cpu_sum += cpu_s;
    cpu_max = std::max(cpu_max, cpu_s);
  }
  double mean() const { return n ? sum / static_cast<double>(n) : 0.0; }
  double jitter() const {
    if (n < 2) return 0.0;
    const double m = mean();
    return std::sqrt(std::max(0.0, sum_sq / static_cast<double>(n) - m * m));
  }
};

std::string format_speed(double speed) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", speed);
  return buf;
}

void log_line(double t_s, const std::string& text) {
  std::printf("[%9.3f] %s\n", t_s, text.c_str());
  std::fflush(stdout);
}

helmtune::agent::CommandGateConfig gate_config(const helmtune::agent::SafetyConfig& safety) {
  helmtune::agent::CommandGateConfig g;
  g.max_age_s = safety.command_max_age_s;
  return g;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"helmtune-agent: onboard identification and heading control"};
  std::string config_path = "config/charlie.json";
  double speed = 1.0;
  double duration_s = 0.0;
  int domain = -1;
  std::string vehicle, state_dir, record_dir;
  bool no_record = false;
  app.add_option("-c,--config", config_path, "configuration file (JSON)");
  app.add_option("--speed", speed, "simulation speed-up: the loop runs on simulated time")
      ->check(CLI::Range(0.01, 1000.0));
  app.add_option("--duration", duration_s, "stop after this much loop time [s] (0: run)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--domain", domain, "DDS domain id (overrides the configuration)")
      ->check(CLI::Range(0, 232));
  app.add_option("--vehicle", vehicle, "vehicle id (overrides the configuration)");
  app.add_option("--state-dir", state_dir, "directory of the approved gains");
  app.add_option("--record-dir", record_dir, "directory of the recordings (overrides the config)");
  app.add_flag("--no-record", no_record, "do not record (the black box is on by default)");
  CLI11_PARSE(app, argc, argv);

  helmtune::agent::AgentConfig config;
  try {
    config = helmtune::agent::load_config(config_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "helmtune-agent: %s\n", e.what());
    return 2;
  }
  if (domain >= 0) config.dds.domain_id = domain;
  if (!vehicle.empty()) config.vehicle_id = vehicle;
  if (!state_dir.empty()) config.state_dir = state_dir;
  if (!record_dir.empty()) config.recording.directory = record_dir;
  if (no_record) config.recording.enabled = false;
  const std::string& vid = config.vehicle_id;

  try {
    helmtune::agent::GainsStore store(config.state_dir);
    std::string restore_error;
    const std::optional<helmtune::agent::StoredGains> restored = store.load(&restore_error);
    if (!restore_error.empty()) {
      std::fprintf(stderr, "helmtune-agent: warning: %s; using the configured gains\n",
                   restore_error.c_str());
    }
    helmtune::agent::Supervisor sup(config, restored);
    // The vehicle behind its interfaces; the simulated vessel until sensors are wired.
    helmtune::agent::SimulatedVehicle simulation(config.simulation);
    helmtune::agent::HeadingSource& heading = simulation;
    helmtune::agent::RudderActuator& rudder = simulation;
    helmtune::agent::PropellerRate& propeller = simulation;

    namespace tp = helmtune::transport;
    tp::NodeOptions node_options;
    node_options.domain_id = config.dds.domain_id;
    node_options.name = "helmtune-agent/" + vid;
    node_options.profiles_file = config.dds.profiles_file;
    node_options.transport = config.dds.network ? tp::Transport::Network : tp::Transport::Local;
    tp::Node node(node_options);
    tp::Writer<helmtune::msg::Telemetry> telemetry_w(node);
    tp::Writer<helmtune::msg::IdentificationStatus> ident_w(node);
    tp::Writer<helmtune::msg::GainsProposal> proposal_w(node);
    tp::Writer<helmtune::msg::ActiveGains> gains_w(node);
    tp::Writer<helmtune::msg::CommandAck> ack_w(node);
    tp::Writer<helmtune::msg::AgentStatus> status_w(node);
    tp::Writer<helmtune::msg::AgentEvent> event_w(node);
    // One queue per sender: a flooding sender loses its own commands, not another's.
    tp::FairReader<helmtune::msg::Command> command_r(node);
    tp::FairReader<helmtune::msg::Heartbeat> heartbeat_r(node,
                                                         {.per_instance = 1, .max_instances = 64});
    helmtune::agent::CommandGate gate(gate_config(config.safety));
    std::uint64_t commands_dropped = 0;
    std::string standing_warning =
        restore_error.empty() ? "" : restore_error + "; using the configured gains";

    // The black box. A recorder that cannot start is reported; the vehicle still runs.
    std::unique_ptr<helmtune::recording::Recorder> recorder;
    if (config.recording.enabled) {
      helmtune::recording::RecorderOptions ro;
      ro.directory = config.recording.directory;
      ro.vehicle_id = vid;
      ro.role = "agent";
      ro.rotate_bytes = static_cast<std::uint64_t>(config.recording.rotate_mb * 1048576.0);
      ro.rotate_seconds = 60.0 * config.recording.rotate_minutes;
      ro.min_free_bytes = static_cast<std::uint64_t>(config.recording.min_free_mb * 1048576.0);
      ro.header = {{"vehicle_id", vid},
                   {"agent_version", kVersion},
                   {"config_file", config_path},
                   {"config", config.source_text},
                   {"speed_factor", format_speed(speed)}};
      try {
        recorder = std::make_unique<helmtune::recording::Recorder>(ro);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "helmtune-agent: warning: not recording: %s\n", e.what());
      }
    }
    std::string last_record_warning;
    // Publishes and records: the recording holds exactly the CDR that went out.
    auto publish = [&](auto& writer, const auto& m) {
      writer.write(m);
      if (recorder) recorder->record(m, unix_ns());
    };
    // Logged and published for operators.
    auto report = [&](const helmtune::AutopilotEvent& e, const std::string& source) {
      log_line(e.time_s, e.text);
      publish(event_w, helmtune::agent::to_msg(e, vid, source, mono_ns()));
    };
    using Severity = helmtune::AutopilotEvent::Severity;

    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);

    log_line(0.0, std::string("helmtune-agent ") + kVersion + " vehicle " + vid + " domain " +
                      std::to_string(node.domain_id()) + (restored ? ", restored proposal " +
                      std::to_string(restored->proposal_id) + " gains" : ", configured gains") +
                      ", simulated vessel at " + format_speed(speed) + "x real time");

    const double period_s = 1.0 / config.control_rate_hz;
    const double status_every_s = 1.0 / config.status_rate_hz;
    const double wall0 = mono_s();
    double next_status_s = 0.0;
    double last_wake = wall0;
    std::uint32_t seq = 0;
    std::string last_propeller_err;
    LoopStats stats;
    for (std::uint64_t k = 0; !g_stop; ++k) {
      const double sim_t = static_cast<double>(k) * period_s;
      if (duration_s > 0.0 && sim_t > duration_s) break;
      const double deadline = wall0 + sim_t / speed;
      sleep_until(deadline);
      const double wake = mono_s();
      if (k > 0) stats.add_period(wake - last_wake);
      if (wake > deadline + period_s / speed) ++stats.overruns;
      last_wake = wake;
      const double cpu0 = thread_cpu_s();
      const double link_t = wake - wall0;

      simulation.advance_to(sim_t);
      // A bad propeller reading keeps the last good n^2; it is reported once, not per step.
      const std::string propeller_err = sup.autopilot().set_propeller_n2(propeller.propeller_n2());
      if (propeller_err != last_propeller_err && !propeller_err.empty()) {
        log_line(sim_t, "warning: " + propeller_err);
      }
      last_propeller_err = propeller_err;
      rudder.command_rudder(sup.step(sim_t, heading.latest_heading(), link_t));
      // Commands after the step: the step has taken in the newest sensor data (the first
      // compass sample included), and what a command changes is published below and acts
      // from the next step on. One ack each.
      for (const helmtune::msg::Heartbeat& m : heartbeat_r.take_all()) {
        if (m.vehicle_id() != vid) continue;
        if (recorder) recorder->record(m, unix_ns());
        gate.heartbeat(m.sender(), m.session(), m.stamp_ns(), link_t);
        sup.ground_contact(link_t);
      }
      for (const helmtune::msg::Command& m : command_r.take_all()) {
        if (m.vehicle_id() != vid) continue;
        if (recorder) recorder->record(m, unix_ns());
        helmtune::agent::CommandRequest req;
        std::string err;
        if (!helmtune::agent::from_msg(m, req, err)) {
          gate.count_malformed();
          publish(ack_w, helmtune::agent::rejection_msg(m, err, mono_ns()));
          log_line(sim_t, "command from " + m.sender() + " rejected: " + err);
          continue;
        }
        sup.ground_contact(link_t);
        helmtune::agent::CommandGate::Gate g = gate.admit(req, link_t);
        using Admission = helmtune::agent::CommandGate::Admission;
        if (g.admission == Admission::kInProgress) continue;
        if (g.admission == Admission::kExecute) {
          g.reply = sup.handle(req, link_t);
          gate.complete(req, g.reply, link_t);
        }
        publish(ack_w, helmtune::agent::to_msg(g.reply, vid, mono_ns()));
        if (g.admission != Admission::kRepeat) {
          const helmtune::agent::CommandReply& r = g.reply;
          log_line(sim_t, std::string(to_string(r.kind)) + " id=" + std::to_string(r.command_id) +
                              " from " + r.sender + ": " + to_string(r.result) +
                              (r.reason.empty() ? "" : ": " + r.reason));
        }
      }
      const helmtune::Autopilot& ap = sup.autopilot();
      for (const auto& e : sup.autopilot().take_events()) report(e, "autopilot");

      publish(telemetry_w, helmtune::agent::to_msg(ap, vid, mono_ns(), seq++));
      if (ap.experiment_progressed()) {
        publish(ident_w, helmtune::agent::identification_msg(ap, vid, mono_ns()));
      }
      if (sup.take_proposal_changed() && sup.proposal()) {
        publish(proposal_w, helmtune::agent::to_msg(*sup.proposal(), vid, mono_ns()));
      }
      if (auto g = sup.take_gains_to_persist()) {
        g->approved_unix_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                                  std::chrono::system_clock::now().time_since_epoch())
                                  .count();
        try {
          store.save(*g);
        } catch (const std::exception& e) {
          report({Severity::kError, sim_t, std::string("approved gains not saved: ") + e.what()},
                 "gains");
          standing_warning = std::string("approved gains not saved: ") + e.what();
        }
      }
      if (sup.take_active_gains_changed()) {
        publish(gains_w, helmtune::agent::to_msg(sup.active_gains(), vid, mono_ns()));
      }
      // Health is for people: at its rate on the wall clock, whatever the simulation speed.
      if (link_t >= next_status_s) {
        next_status_s = link_t + status_every_s;
        helmtune::msg::AgentStatus s;
        s.vehicle_id(vid);
        s.stamp_ns(mono_ns());
        s.version(kVersion);
        s.uptime_s(wake - wall0);
        s.loop_period_mean_s(stats.mean() * speed);
        s.loop_period_jitter_s(stats.jitter() * speed);
        s.loop_period_max_s(stats.max * speed);
        s.overruns(stats.overruns);
        s.cpu_per_step_mean_s(stats.n ? stats.cpu_sum / static_cast<double>(stats.n) : 0.0);
        s.cpu_per_step_max_s(stats.cpu_max);
        s.compass_healthy(ap.compass_healthy());
        s.compass_age_s(std::isfinite(ap.telemetry().compass_age_s) ? ap.telemetry().compass_age_s
                                                                    : -1.0);
        s.simulated(true);
        s.speed_factor(speed);
        if (command_r.dropped() > commands_dropped) {
          const std::uint64_t n = command_r.dropped() - commands_dropped;
          commands_dropped = command_r.dropped();
          gate.count_dropped(n);
          std::string who;
          for (const auto& d : command_r.drops()) {
            who += (who.empty() ? "" : ", ") + d.newest.sender() + " (" +
                   std::to_string(d.dropped) + ")";
          }
          report({Severity::kWarning, sim_t,
                  std::to_string(n) + " commands dropped: more than the agent reads per sender" +
                      (who.empty() ? std::string() : "; dropped so far from " + who)},
                 "commands");
        }
        if (recorder) {
          const std::string w = recorder->status().warning;
          if (!w.empty() && w != last_record_warning) {
            report({Severity::kWarning, sim_t, w}, "recording");
            standing_warning = w;
          }
          last_record_warning = w;
        }
        const helmtune::agent::CommandCounters& cc = gate.counters();
        s.ground_stations_seen(static_cast<std::uint32_t>(
            gate.senders_heard_within(config.safety.ground_link_timeout_s, link_t)));
        const double since = gate.since_contact_s(link_t);
        s.last_ground_contact_s(std::isfinite(since) ? since : -1.0);
        s.commands_received(cc.received);
        s.commands_rejected(cc.rejected);
        s.commands_expired(cc.expired);
        s.commands_duplicate(cc.duplicate);
        s.commands_dropped(cc.dropped);
        s.heartbeats_received(cc.heartbeats);
        s.senders_tracked(static_cast<std::uint32_t>(gate.senders_tracked()));
        s.senders_evicted(cc.evicted);
        s.warning(standing_warning);
        publish(status_w, s);
      }
      stats.add_cpu(thread_cpu_s() - cpu0);
    }

    // Safe stop: rudder centred and announced; approved gains are already on disk.
    sup.autopilot().set_idle();
    const double t_end = simulation.vessel().time_s();
    rudder.command_rudder(sup.step(t_end, heading.latest_heading(), mono_s() - wall0));
    publish(telemetry_w, helmtune::agent::to_msg(sup.autopilot(), vid, mono_ns(), seq++));
    if (recorder) recorder->close();
    log_line(t_end, "stopped: rudder centred");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "helmtune-agent: %s\n", e.what());
    return 1;
  }
  return 0;
}
