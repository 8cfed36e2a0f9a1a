// helmtune-agent: the onboard process. Runs the supervisor at a fixed rate on absolute
// deadlines, on the vehicle the config describes (the simulated vessel until real sensors
// are wired), and speaks DDS: telemetry, identification status, gains proposal and active
// gains, command acks and agent status. Whatever ends it, the last rudder command is 0.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dds_adapter.hpp"
#include "helmtune/agent/command_gate.hpp"
#include "helmtune/agent/config.hpp"
#include "helmtune/agent/gains_store.hpp"
#include "helmtune/agent/supervisor.hpp"
#include "helmtune/agent/tuning_worker.hpp"
#include "helmtune/agent/vehicle_io.hpp"
#include "helmtune/recording/recorder.hpp"
#include "helmtune/transport/network_options.hpp"
#include "helmtune/transport/transport.hpp"
#include "helmtune/version.hpp"
#include "service_notify.hpp"

namespace {

// The signal that asked for the stop (0: none).
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int sig) { g_stop = sig; }

// Every signal that would otherwise end the process without a safe stop stops it safely;
// SIGPIPE (a closed stdout) is ignored.
void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1, SIGUSR2}) {
    sigaction(sig, &sa, nullptr);
  }
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  sigaction(SIGPIPE, &ignore, nullptr);
}

// A GPS speed older than this is no speed.
constexpr double kSpeedMaxAgeS = 5.0;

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

// A crash (kill -9) loses at most max(1 s of trial time, 50 ms): chunks are written at half
// that, so the bound holds with the time a write takes; their fsync runs beside, not in the
// way of the next chunk (recorder.hpp). At --speed 40 a second of trial is 25 ms: 25 ms chunks.
std::chrono::milliseconds recording_flush_interval(double speed) {
  return std::chrono::milliseconds(std::max(25L, std::lround(500.0 / speed)));
}

void log_line(double t_s, const std::string& text) {
  std::printf("[%9.3f] %s\n", t_s, text.c_str());
  std::fflush(stdout);
}

struct Options {
  std::string config_path = "config/charlie.json";
  double speed = 1.0;
  double duration_s = 0.0;
  helmtune::agent::ConfigOverrides overrides;
};

int run(const Options& opt, const helmtune::agent::AgentConfig& config);

// The agent's readers take commands and heartbeats only from the station they name.
template <typename T>
helmtune::transport::SenderCheck<T> station_check() {
  return [](const T& sample, const std::optional<std::string>& writer_partition) {
    return helmtune::agent::sender_refusal(sample.sender(), writer_partition);
  };
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"helmtune-agent: onboard identification and heading control"};
  app.set_version_flag("--version", helmtune::version_text("helmtune-agent"));
  Options opt;
  int domain = -1;
  std::string vehicle, state_dir, record_dir;
  auto finite_positive = CLI::Validator(
      [](std::string& v) -> std::string {
        const double x = std::strtod(v.c_str(), nullptr);
        return std::isfinite(x) && x > 0.0 ? std::string() : "must be a finite number > 0";
      },
      "FINITE > 0");
  auto finite_non_negative = CLI::Validator(
      [](std::string& v) -> std::string {
        const double x = std::strtod(v.c_str(), nullptr);
        return std::isfinite(x) && x >= 0.0 ? std::string() : "must be a finite number >= 0";
      },
      "FINITE >= 0");
  app.add_option("-c,--config", opt.config_path, "configuration file (JSON)");
  app.add_option("--speed", opt.speed, "simulation speed-up: the loop runs on simulated time")
      ->check(finite_positive & CLI::Range(0.01, 1000.0));
  app.add_option("--duration", opt.duration_s, "stop after this much loop time [s] (0: run)")
      ->check(finite_non_negative);
  app.add_option("--domain", domain, "DDS domain id (overrides the configuration)");
  app.add_option("--vehicle", vehicle, "vehicle id (overrides the configuration)");
  app.add_option("--state-dir", state_dir, "directory of the approved gains");
  app.add_option("--record-dir", record_dir, "directory of the recordings (overrides the config)");
  app.add_flag("--no-record", opt.overrides.no_record,
               "do not record (the black box is on by default)");
  for (CLI::Option* o : app.get_options()) o->take_last();  // a repeated option: the last wins
  // After take_last: --peer and --interface are repeatable. They replace the dds keys.
  helmtune::transport::NetworkCli net;
  helmtune::transport::add_network_options(app, net);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // --help: 0; every bad option: 2, like a bad config
  }
  if (app.count("--domain") > 0) opt.overrides.domain_id = domain;
  if (app.count("--vehicle") > 0) opt.overrides.vehicle_id = vehicle;
  if (app.count("--state-dir") > 0) opt.overrides.state_dir = state_dir;
  if (app.count("--record-dir") > 0) opt.overrides.record_dir = record_dir;
  if (net.network) opt.overrides.transport = helmtune::agent::DdsTransport::kNetwork;
  if (net.udp) opt.overrides.transport = helmtune::agent::DdsTransport::kUdp;
  if (app.count("--peer") > 0) opt.overrides.peers = net.peers;
  if (app.count("--interface") > 0) opt.overrides.interfaces = net.interfaces;
  if (app.count("--profiles") > 0) opt.overrides.profiles_file = net.profiles_file;
  if (app.count("--profile") > 0) opt.overrides.profile = net.profile;
  if (app.count("--security") > 0) opt.overrides.security_dir = net.security_dir;

  helmtune::agent::AgentConfig config;
  try {
    config = helmtune::agent::load_config(opt.config_path);
    helmtune::agent::apply_overrides(config, opt.overrides);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "helmtune-agent: %s\n", e.what());
    return 2;
  }
  return run(opt, config);
}

namespace {

int run(const Options& opt, const helmtune::agent::AgentConfig& config) {
  namespace ag = helmtune::agent;
  namespace tp = helmtune::transport;
  const std::string& vid = config.vehicle_id;
  const double speed = opt.speed;
  install_signal_handlers();

  if (!config.vehicle.simulated() && speed != 1.0) {
    std::fprintf(stderr,
                 "helmtune-agent: --speed %s: only the simulated vessel runs faster than real "
                 "time; vehicle.heading.source is \"%s\"\n",
                 format_speed(speed).c_str(), ag::to_string(config.vehicle.heading.kind));
    return 2;
  }
  std::unique_ptr<ag::Vehicle> vehicle;
  try {
    vehicle = ag::make_vehicle(config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "helmtune-agent: vehicle: %s\n", e.what());
    return 1;
  }
  ag::RudderActuator& rudder = vehicle->rudder();
  const ag::RudderCentring centring(rudder);

  std::optional<ag::Supervisor> sup;
  std::unique_ptr<helmtune::recording::Recorder> recorder;
  std::optional<tp::Node> node;
  std::optional<tp::Writer<helmtune::msg::Telemetry>> telemetry_w;
  std::optional<tp::Writer<helmtune::msg::IdentificationStatus>> ident_w;
  std::optional<tp::Writer<helmtune::msg::GainsProposal>> proposal_w;
  std::optional<tp::Writer<helmtune::msg::ActiveGains>> gains_w;
  std::int64_t gains_since_ns = 0;  // when the gains in force came into force
  std::optional<tp::Writer<helmtune::msg::CommandAck>> ack_w;
  std::optional<tp::Writer<helmtune::msg::AgentStatus>> status_w;
  std::optional<tp::Writer<helmtune::msg::AgentEvent>> event_w;
  std::optional<tp::Writer<helmtune::msg::AgentLimits>> limits_w;
  // One queue per sender: a flooding sender loses its own commands, not another's.
  std::optional<tp::FairReader<helmtune::msg::Command>> command_r;
  std::optional<tp::FairReader<helmtune::msg::Heartbeat>> heartbeat_r;
  std::uint64_t commands_dropped = 0;   // the reader's count at the last step
  std::uint64_t drops_unreported = 0;   // dropped since the last warning
  std::uint64_t refusals_reported = 0;  // commands and heartbeats refused, warned of
  std::uint32_t seq = 0;
  std::uint32_t experiment_recorded = 0;  // the last experiment whose record is in the black box
  double loop_t = 0.0;
  std::string failure;  // why the loop ended early, if it did
  std::string standing_warning;
  std::optional<ag::GroundTrack> track;       // the vehicle's GPS, fresh, this step
  std::optional<double> rudder_measured_rad;  // the rudder sensor's, this step
  std::string rudder_error;                   // the last failed rudder command, reported once
  // Approvals are written on a worker thread; its result comes back into a later step.
  // Declared before the loop's scope so that a stop can wait for a save in flight.
  std::optional<ag::AsyncGainsSaver> saver;
  std::uint64_t save_ticket = 0;
  // Converged experiments are identified (refined fit, designs) on another worker thread.
  ag::TuningWorker tuner;
  ag::ServiceNotifier service;                 // systemd: READY, WATCHDOG, STATUS, STOPPING
  std::optional<ag::TuningJob> tuning_queued;  // waits while an interim look runs

  // Publishes and records: the recording holds exactly the CDR that went out.
  auto publish = [&](auto& writer, const auto& m) {
    if (writer) writer->write(m);
    if (recorder) recorder->record(m, unix_ns());
  };
  // An event for operators: logged, published and recorded. Every line the agent logs is one
  // (like ROS's rosout), except the command answers, which are on helmtune/command_ack.
  using Severity = helmtune::AutopilotEvent::Severity;
  auto report = [&](const ag::SupervisorEvent& e) {
    log_line(e.time_s, (e.severity == Severity::kInfo ? "" : "warning: ") + e.text);
    publish(event_w, ag::to_msg(e, vid, mono_ns()));
  };
  auto say = [&](Severity severity, double t_s, const char* source, const std::string& text) {
    report({severity, t_s, source, text});
  };
  // What was said on stderr before the link and the black box were up: sent as events once
  // they are.
  std::vector<ag::SupervisorEvent> said_early;
  auto warn_early = [&](const char* source, const std::string& text) {
    std::fprintf(stderr, "helmtune-agent: warning: %s\n", text.c_str());
    said_early.push_back({Severity::kWarning, 0.0, source, text});
  };
  // The downlink's telemetry stride (config telemetry_rate_hz); seq numbers every step.
  const std::uint64_t telemetry_stride = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::llround(
             config.control_rate_hz / (config.telemetry_rate_hz > 0.0 ? config.telemetry_rate_hz
                                                                      : config.control_rate_hz))));
  // What a step gave out, except the rudder: published, recorded, logged.
  auto publish_step = [&](const ag::StepOutput& out) {
    const helmtune::Autopilot& ap = sup->autopilot();
    for (const ag::CommandReply& r : out.replies) {
      publish(ack_w, ag::to_msg(r, vid, mono_ns()));
      log_line(ap.telemetry().time_s, std::string(to_string(r.kind)) + " from " + r.sender + ": " +
                                          to_string(r.result) +
                                          (r.reason.empty() ? "" : ": " + r.reason));
    }
    for (const ag::SupervisorEvent& e : out.events) report(e);
    helmtune::msg::Telemetry tm = ag::to_msg(ap, vid, mono_ns(), seq++);
    if (track) {
      tm.speed_over_ground_mps(track->speed_mps);
      if (track->course_rad) tm.course_over_ground_rad(*track->course_rad);
    }
    if (rudder_measured_rad) {
      tm.rudder_measured(true);
      tm.rudder_measured_rad(*rudder_measured_rad);
    }
    // Every step's telemetry goes to the black box; the link gets every stride-th, and each
    // step that answered a command or had an event, so the station sees changes at once.
    if (recorder) recorder->record(tm, unix_ns());
    if (telemetry_w &&
        (tm.seq() % telemetry_stride == 0 || !out.replies.empty() || !out.events.empty())) {
      telemetry_w->write(tm);
    }
    if (out.identification_progressed) {
      publish(ident_w, ag::identification_msg(ap, vid, mono_ns()));
      // An ended experiment's record, once, to the black box only (helmtune-log identify).
      if (recorder && ag::experiment_ended(ap) && ap.experiment_id() != experiment_recorded) {
        experiment_recorded = ap.experiment_id();
        try {
          recorder->record(ag::experiment_msg(ap, vid, mono_ns()), unix_ns());
        } catch (const std::exception& e) {
          say(Severity::kWarning, ap.telemetry().time_s, "recording",
              std::string("experiment not recorded: ") + e.what());
        }
      }
    }
    if (out.proposal_changed && sup->proposal()) {
      const helmtune::EstimatorKind est = sup->autopilot().telemetry().estimator;
      if (out.superseded) publish(proposal_w, ag::to_msg(*out.superseded, vid, mono_ns(), est));
      publish(proposal_w, ag::to_msg(*sup->proposal(), vid, mono_ns(), est));
    }
    if (out.active_gains_changed) gains_since_ns = mono_ns();
    if (out.active_gains_changed || out.validation_changed) {
      publish(gains_w, ag::to_msg(sup->active_gains(), vid, gains_since_ns, sup->validation()));
    }
  };

  try {
    ag::GainsStore store(config.state_dir);
    // Leftovers of a save a crash interrupted: removed and reported.
    for (const std::string& line : store.recover()) {
      warn_early("store", line);
      standing_warning = line;
    }
    std::string restore_error;
    const std::optional<ag::StoredGains> restored = store.load(&restore_error);
    if (!restore_error.empty()) warn_early("store", restore_error + "; using the configured gains");
    sup.emplace(config, restored);
    saver.emplace(store);

    tp::NodeOptions node_options;
    node_options.domain_id = config.dds.domain_id;
    node_options.name = "helmtune-agent/" + vid;
    node_options.profiles_file = config.dds.profiles_file;
    node_options.profile = config.dds.profile;
    node_options.peers = config.dds.peers;
    node_options.interfaces = config.dds.interfaces;
    node_options.security_dir = config.dds.security_dir;
    tp::set_vehicle_role(node_options, vid);
    if (!config.dds.security_dir.empty()) {
      tp::require_role(tp::load_security_identity(config.dds.security_dir),
                       tp::SecurityRole::Vehicle, vid, "helmtune-agent");
    }
    switch (config.dds.transport) {
      case ag::DdsTransport::kLocal:
        node_options.transport = tp::Transport::Local;
        break;
      case ag::DdsTransport::kNetwork:
        node_options.transport = tp::Transport::Network;
        break;
      case ag::DdsTransport::kUdp:
        node_options.transport = tp::Transport::Udp;
        break;
    }
    node.emplace(node_options);
    telemetry_w.emplace(*node);
    ident_w.emplace(*node);
    proposal_w.emplace(*node);
    gains_w.emplace(*node);
    ack_w.emplace(*node);
    status_w.emplace(*node);
    event_w.emplace(*node);
    limits_w.emplace(*node);
    // Only the station a command or heartbeat names may have sent it: its writer publishes in
    // "station/<sender>", which with DDS Security that station's certificate alone may.
    command_r.emplace(*node, tp::FairQueueLimits{}, station_check<helmtune::msg::Command>());
    heartbeat_r.emplace(*node, tp::FairQueueLimits{1, 64},
                        station_check<helmtune::msg::Heartbeat>());

    // The black box. A recorder that cannot start is reported; the vehicle still runs.
    std::string not_recording = "off: recording.enabled is false or --no-record";
    if (config.recording.enabled) {
      helmtune::recording::RecorderOptions ro;
      ro.directory = config.recording.directory;
      ro.vehicle_id = vid;
      ro.role = "agent";
      ro.rotate_bytes = static_cast<std::uint64_t>(config.recording.rotate_mb * 1048576.0);
      ro.rotate_seconds = 60.0 * config.recording.rotate_minutes;
      ro.min_free_bytes = static_cast<std::uint64_t>(config.recording.min_free_mb * 1048576.0);
      ro.flush_interval = recording_flush_interval(speed);
      ro.max_total_bytes = static_cast<std::uint64_t>(config.recording.max_total_mb * 1048576.0);
      switch (config.recording.compression) {
        case helmtune::agent::RecordingCompression::kNone:
          ro.compression = helmtune::mcap::Compression::kNone;
          break;
        case helmtune::agent::RecordingCompression::kZstd:
          ro.compression = helmtune::mcap::Compression::kZstd;
          break;
        case helmtune::agent::RecordingCompression::kLz4:
          ro.compression = helmtune::mcap::Compression::kLz4;
          break;
      }
      ro.header = {{"vehicle_id", vid},
                   {"agent_version", helmtune::version_id()},
                   {"config_file", opt.config_path},
                   {"config", config.source_text},
                   {"speed_factor", format_speed(speed)}};
      try {
        recorder = std::make_unique<helmtune::recording::Recorder>(ro);
      } catch (const std::exception& e) {
        not_recording = std::string("not recording: ") + e.what();
        warn_early("recording", not_recording);
      }
    }
    std::string last_record_warning;
    std::uint64_t record_drops_reported = 0;

    // What the agent accepts, latched for late-joining stations: before the first telemetry,
    // and again should it change.
    ag::AgentLimits limits_published = sup->limits();
    publish(limits_w, ag::to_msg(limits_published, vid, mono_ns()));

    say(Severity::kInfo, 0.0, "agent",
        helmtune::version_text("helmtune-agent") + " vehicle " + vid + " domain " +
            std::to_string(node->domain_id()) +
            (restored ? ", restored proposal " + std::to_string(restored->proposal_id) + " gains"
                      : ", configured gains") +
            ", " + vehicle->describe() + " at " + format_speed(speed) + "x real time");
    say(Severity::kInfo, 0.0, "agent", "dds: " + tp::to_string(node->summary()));
    for (const ag::SupervisorEvent& e : said_early) publish(event_w, ag::to_msg(e, vid, mono_ns()));
    service.ready("vehicle " + vid + " on DDS domain " + std::to_string(node->domain_id()));
    if (service.watchdog_enabled()) {
      say(Severity::kInfo, 0.0, "agent",
          "systemd watchdog: fed every step, " + std::to_string(service.watchdog_period_s()) +
              " s");
    }

    const double period_s = 1.0 / config.control_rate_hz;
    const double status_every_s = 1.0 / config.status_rate_hz;
    const double wall0 = mono_s();
    double next_status_s = 0.0;
    double last_wake = wall0;
    LoopStats stats;
    std::optional<ag::SaveOutcome> save_refused;
    for (std::uint64_t k = 0; g_stop == 0; ++k) {
      const double sim_t = static_cast<double>(k) * period_s;
      if (opt.duration_s > 0.0 && sim_t > opt.duration_s) break;
      const double deadline = wall0 + sim_t / speed;
      sleep_until(deadline);
      if (g_stop != 0) break;
      const double wake = mono_s();
      service.step(wake);
      if (k > 0) stats.add_period(wake - last_wake);
      if (wake > deadline + period_s / speed) ++stats.overruns;
      last_wake = wake;
      const double cpu0 = thread_cpu_s();

      vehicle->advance_to(sim_t);
      ag::StepInput in;
      in.now_s = vehicle->now_s();
      in.compass = vehicle->heading().latest_heading();
      in.propeller_n2 = vehicle->propeller().propeller_n2();
      in.link_s = wake - wall0;
      track = vehicle->ground_track(kSpeedMaxAgeS);
      if (track) in.speed_mps = track->speed_mps;
      in.actuator_fault = rudder.fault();
      rudder_measured_rad = rudder.measured_rad();
      in.rudder_measured_rad = rudder_measured_rad;
      if (save_ticket != 0) {
        if (std::optional<ag::AsyncGainsSaver::Result> r = saver->poll()) {
          in.save = ag::SaveOutcome{r->ok, r->error, r->current};
          save_ticket = 0;
        }
      }
      if (save_refused) in.save = std::exchange(save_refused, std::nullopt);
      if (std::optional<ag::TuningWorker::Outcome> t = tuner.poll()) {
        say(Severity::kInfo, loop_t, "tuning",
            "experiment " + std::to_string(t->tuning.experiment_id) +
                (t->interim ? " looked at" : " identified") + " in " +
                std::to_string(std::lround(t->cpu_s * 1e3)) + " ms of CPU");
        in.tuning = std::move(t->tuning);
        in.tuning_interim = t->interim;
      }
      if (tuning_queued && tuner.submit(*tuning_queued)) tuning_queued.reset();
      for (const helmtune::msg::Heartbeat& m : heartbeat_r->take_all()) {
        if (m.vehicle_id() != vid) continue;
        if (recorder) recorder->record(m, unix_ns());
        in.heartbeats.push_back({m.sender(), m.session(), m.stamp_ns()});
      }
      for (const helmtune::msg::Command& m : command_r->take_all()) {
        if (m.vehicle_id() != vid) continue;
        if (recorder) recorder->record(m, unix_ns());
        ag::CommandRequest req;
        std::string err;
        if (ag::from_msg(m, req, err)) {
          in.commands.push_back(std::move(req));
        } else {
          ++in.commands_malformed;
          const bool answerable = m.sender().size() <= ag::kMaxSenderLength;
          if (answerable) publish(ack_w, ag::rejection_msg(m, err, mono_ns()));
          say(Severity::kWarning, loop_t, "commands",
              "command from " + m.sender().substr(0, ag::kMaxSenderLength) + " rejected: " + err);
        }
      }
      if (command_r->dropped() > commands_dropped) {
        in.commands_dropped = command_r->dropped() - commands_dropped;
        commands_dropped = command_r->dropped();
      }
      const ag::StepOutput out = sup->step(in);
      drops_unreported += in.commands_dropped;
      loop_t = sup->autopilot().telemetry().time_s;
      // A rudder whose port is down refuses the command; the supervisor has its fault.
      try {
        rudder.command_rudder(out.rudder_rad);
        rudder_error.clear();
      } catch (const std::exception& e) {
        if (rudder_error != e.what()) {
          say(Severity::kWarning, loop_t, "rudder", std::string("rudder: ") + e.what());
        }
        rudder_error = e.what();
      }
      publish_step(out);
      if (sup->limits() != limits_published) {
        limits_published = sup->limits();
        publish(limits_w, ag::to_msg(limits_published, vid, mono_ns()));
      }
      // The supervisor asks for one job at a time, but a final identification can follow an
      // interim look still running: it waits for the worker.
      if (out.tuning_to_run && !tuner.submit(*out.tuning_to_run)) tuning_queued = out.tuning_to_run;
      // Approvals and reverts go to the saver, stamped with the wall clock.
      if (out.gains_to_save || out.gains_to_revert) {
        ag::StoredGains g = out.gains_to_save ? *out.gains_to_save : *out.gains_to_revert;
        g.approved_unix_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                                 std::chrono::system_clock::now().time_since_epoch())
                                 .count();
        save_ticket = out.gains_to_save ? saver->submit(g) : saver->submit_revert(g);
        if (save_ticket == 0) save_refused = ag::SaveOutcome{false, "the gains store is busy", {}};
      }
      // Health is for people: at its rate on the wall clock, whatever the simulation speed.
      if (in.link_s >= next_status_s) {
        next_status_s = in.link_s + status_every_s;
        const helmtune::Autopilot& ap = sup->autopilot();
        service.status(std::string(helmtune::to_string(ap.telemetry().mode)) + ", " +
                       std::to_string(sup->commands().senders_heard_within(
                           config.safety.ground_link_timeout_s, in.link_s)) +
                       " ground station(s) heard");
        helmtune::msg::AgentStatus s;
        s.vehicle_id(vid);
        s.stamp_ns(mono_ns());
        s.version(helmtune::version_id());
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
        s.simulated(vehicle->simulated());
        s.speed_factor(speed);
        // The black box: its state, each file the size cap deleted, drops and why it stopped.
        helmtune::msg::RecorderHealth rh;
        if (recorder) {
          const helmtune::recording::RecorderStatus rs = recorder->status();
          rh.recording(rs.recording);
          rh.file(rs.file.filename().string());
          rh.files(static_cast<std::uint32_t>(rs.files.size()));
          rh.messages(rs.messages);
          rh.dropped(rs.dropped);
          rh.bytes(rs.bytes);
          rh.files_deleted(static_cast<std::uint32_t>(rs.deleted.size()));
          rh.warning(rs.warning);
          for (const std::string& n : recorder->take_notices()) {
            say(Severity::kInfo, loop_t, "recording", n);
          }
          if (rs.dropped > record_drops_reported) {
            say(Severity::kWarning, loop_t, "recording",
                std::to_string(rs.dropped - record_drops_reported) +
                    " messages not recorded: the disk did not keep up (" +
                    std::to_string(rs.dropped) + " so far)");
            record_drops_reported = rs.dropped;
          }
          const std::string& w = rs.warning;
          if (!w.empty() && w != last_record_warning) {
            say(Severity::kWarning, loop_t, "recording", w);
            standing_warning = w;
          }
          last_record_warning = w;
        } else {
          rh.warning(not_recording);
        }
        s.recorder(rh);
        // Samples from writers that are not the station they name: one warning per status
        // period at most.
        const tp::SenderRefusals refused_c = command_r->refusals();
        const tp::SenderRefusals refused_h = heartbeat_r->refusals();
        if (refused_c.count + refused_h.count > refusals_reported) {
          report({helmtune::AutopilotEvent::Severity::kWarning, loop_t, "commands",
                  std::to_string(refused_c.count + refused_h.count - refusals_reported) +
                      " commands/heartbeats refused: " +
                      (refused_c.count > 0 ? refused_c.last : refused_h.last)});
          refusals_reported = refused_c.count + refused_h.count;
        }
        s.commands_refused_sender(refused_c.count);
        s.heartbeats_refused_sender(refused_h.count);
        s.security(node->summary().security);
        // Dropped commands: one warning per status period at most, not one per step.
        if (drops_unreported > 0) {
          std::string who;
          for (const auto& d : command_r->drops()) {
            who += (who.empty() ? "" : ", ") + d.newest.sender() + " (" +
                   std::to_string(d.dropped) + ")";
          }
          report({helmtune::AutopilotEvent::Severity::kWarning, loop_t, "commands",
                  std::to_string(drops_unreported) +
                      " commands dropped: more than the agent reads per sender" +
                      (who.empty() ? std::string() : "; dropped so far from " + who)});
          drops_unreported = 0;
        }
        const ag::CommandGate& gate = sup->commands();
        const ag::CommandCounters& cc = gate.counters();
        s.ground_stations_seen(static_cast<std::uint32_t>(
            gate.senders_heard_within(config.safety.ground_link_timeout_s, in.link_s)));
        const double since = sup->since_ground_contact_s(in.link_s);
        s.last_ground_contact_s(std::isfinite(since) ? since : -1.0);
        s.commands_received(cc.received);
        s.commands_rejected(cc.rejected);
        s.commands_expired(cc.expired);
        s.commands_duplicate(cc.duplicate);
        s.commands_dropped(cc.dropped);
        s.heartbeats_received(cc.heartbeats);
        s.senders_tracked(static_cast<std::uint32_t>(gate.senders_tracked()));
        s.senders_evicted(cc.evicted);
        std::string device_warning;
        for (const ag::DeviceStatus& d : vehicle->devices()) {
          helmtune::msg::DeviceHealth h;
          h.name(d.name);
          h.connected(d.connected);
          h.sentences_ok(d.sentences_ok);
          h.bad_checksum(d.bad_checksum);
          h.unparsable(d.unparsable);
          h.reconnects(d.reconnects);
          h.last_error(d.last_error);
          if (s.devices().size() < 8) s.devices().push_back(h);
          if (!d.connected && device_warning.empty()) device_warning = d.name + ": " + d.last_error;
        }
        s.warning(device_warning.empty() ? standing_warning : device_warning);
        publish(status_w, s);
      }
      stats.add_cpu(thread_cpu_s() - cpu0);
    }
  } catch (const std::exception& e) {
    failure = e.what();
  }

  // The safe stop, whatever ended the loop: rudder centred, sent, published and recorded;
  // each part on its own so that one failing does not skip the others.
  std::string why = failure.empty() ? "stopped" : "stopped by an error";
  if (g_stop != 0) why = std::string("stopped by signal ") + strsignal(g_stop);
  // Events from here on: to the link and the black box if they are still up.
  auto event_only = [&](Severity severity, const std::string& source, const std::string& text) {
    try {
      publish(event_w,
              ag::to_msg(ag::SupervisorEvent{severity, loop_t, source, text}, vid, mono_ns()));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "helmtune-agent: event not published: %s\n", e.what());
    }
  };
  if (!failure.empty()) {
    std::fprintf(stderr, "helmtune-agent: %s\n", failure.c_str());
    event_only(Severity::kError, "agent", failure);
  }
  service.stopping(why);
  std::string centre_error;
  if (sup) {
    // A save in flight is finished (the saver never drops one) and answered if it completes
    // soon; the rudder is centred first, in any case.
    try {
      rudder.command_rudder(0.0);
    } catch (const std::exception& e) {
      centre_error = e.what();
    }
    std::optional<ag::SaveOutcome> last_save;
    if (save_ticket != 0 && saver) {
      if (auto r = saver->wait(std::chrono::milliseconds(2000))) {
        last_save = ag::SaveOutcome{r->ok, r->error, r->current};
      }
    }
    ag::StepOutput out = sup->stop(why, last_save);
    try {
      rudder.command_rudder(out.rudder_rad);
      centre_error.clear();
    } catch (const std::exception& e) {
      centre_error = e.what();
    }
    try {
      publish_step(out);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "helmtune-agent: final telemetry not published: %s\n", e.what());
    }
  } else {
    try {
      rudder.command_rudder(0.0);
    } catch (const std::exception& e) {
      centre_error = e.what();
    }
  }
  const bool centred = centre_error.empty() && rudder.last_command_rad() == 0.0;
  const std::string last_line =
      centred ? why + ": rudder centred"
              : why + ": the rudder could NOT be confirmed centred" +
                    (centre_error.empty() ? std::string() : ": " + centre_error);
  event_only(centred ? Severity::kInfo : Severity::kError, "agent", last_line);
  if (recorder) recorder->close();
  log_line(loop_t, last_line);
  return failure.empty() ? 0 : 1;
}

}  // namespace
