// helmtune-ground --replay on a long recording: a field trial's black box of 30 MB (5.6 h) written
// with the Recorder as the agent writes it (8 Hz steps of acks, events, telemetry with GPS and
// a rudder sensor, status with three devices, identification, proposals, gains; two stations'
// commands and heartbeats; an experiment's record at each end; zstd chunks of 1 s), then the
// replayer measured as the station runs it, without the terminal:
//   - first frame: open (the summary), decode the first chunk, feed, screen();
//   - fully decoded: every chunk decoded, indexed for n/p and fed to the checkpoints;
//   - seeks: to the end, back to the start, to the middle (and 50 random positions): the
//     position set, the view-model restored from a checkpoint and fed on, screen().
// Each figure is the median of --runs (first frame, decoding) or --seeks (each seek) repeats.
//   bench_replay [--hours H] [--runs N] [--seeks N] [--dir DIR] [--keep]
// The default 5.6 hours make a file of 30 MB.
// --benchmark_* options (./dev bench passes them to every bench_*) are ignored.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "helmtune/recording/recorder.hpp"
#include "replay.hpp"
#include "replayer.hpp"

namespace {

namespace fs = std::filesystem;
namespace hg = helmtune::ground;
namespace msg = helmtune::msg;
using Clock = std::chrono::steady_clock;

constexpr std::uint64_t kT0 = 1'765'000'000'000'000'000ull;
constexpr std::uint64_t kStepNs = 125'000'000ull;  // 8 Hz
constexpr int kCycleSteps = 8 * 1200;              // one twenty-minute cycle
constexpr double kDeg = std::numbers::pi / 180.0;

double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}

double resident_mib() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  }
  return NAN;
}

// The trial, cycle after cycle: a heading hold, a relay experiment of two minutes, its
// proposal approved, heading changes; the compass at 0.5 deg noise, waves, a 40 deg/s servo's
// rudder measured beside the command.
class FieldTrial {
 public:
  FieldTrial(const fs::path& dir, double hours) : rng_(5) {
    helmtune::recording::RecorderOptions ro;
    ro.directory = dir;
    ro.vehicle_id = "charlie";
    ro.role = "agent";
    ro.min_free_bytes = 0;
    ro.rotate_seconds = 1e9;
    ro.rotate_bytes = 1ull << 40;
    ro.queue_capacity = 1u << 16;
    ro.compression = helmtune::mcap::Compression::kZstd;
    ro.header = {{"vehicle_id", "charlie"}, {"agent_version", "0.1.0"}};
    recorder_ = std::make_unique<helmtune::recording::Recorder>(ro);
    steps_ = static_cast<int>(std::lround(hours * 3600.0 * 8.0));
    for (int k = 0; k < steps_; ++k) step(k);
    recorder_->close();
    const helmtune::recording::RecorderStatus st = recorder_->status();
    if (!st.files.empty()) path_ = st.files.back();
    messages_ = st.messages;
    dropped_ = st.dropped;
  }

  const fs::path& path() const { return path_; }
  double hours() const { return steps_ / 8.0 / 3600.0; }
  std::uint64_t messages() const { return messages_; }
  std::uint64_t dropped() const { return dropped_; }

 private:
  // Message `slot_us` of step k; the step starts up to 0.5 ms late (the loop's jitter).
  std::uint64_t at(int k, std::uint64_t slot_us) const {
    return kT0 + static_cast<std::uint64_t>(k) * kStepNs + jitter_ns_ + slot_us * 1000ull;
  }
  template <typename T>
  void record(const T& m, std::uint64_t t) {
    recorder_->record(m, t);
    // The recorder drops what its queue cannot hold; give its thread time to keep up.
    if (++recorded_ % 4096 == 0) {
      while (recorded_ - recorder_->status().messages > 32768) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
  }

  void command(int k, const std::string& sender, msg::CommandKind kind, double heading_rad,
               std::uint32_t proposal) {
    msg::Command c;
    c.vehicle_id("charlie");
    c.sender(sender);
    c.session(sender == "desk" ? 77 : 78);
    c.command_id(++command_id_);
    c.kind(kind);
    c.heading_rad(heading_rad);
    c.proposal_id(proposal);
    c.stamp_ns(static_cast<std::int64_t>(at(k, 40'000)));
    record(c, at(k, 40'000));
    answer_ = c;
  }

  void step(int k) {
    std::normal_distribution<double> unit(0.0, 1.0);
    jitter_ns_ = std::uniform_int_distribution<std::uint64_t>(0, 500'000)(rng_);
    const int cycle = k / kCycleSteps;
    const int in = k % kCycleSteps;
    const double s = in / 8.0;
    const auto experiment = static_cast<std::uint32_t>(cycle + 1);
    // Commands 40 ms into the step before the one that answers them.
    if (in == 30 * 8 - 1) command(k, "desk", msg::CMD_SET_HEADING, reference_ + 0.5, 0);
    if (in == 300 * 8 - 1) command(k, "desk", msg::CMD_START_EXPERIMENT, 0, 0);
    if (in == 480 * 8 - 1) command(k, "desk", msg::CMD_APPROVE_PROPOSAL, 0, experiment);
    if (in == 900 * 8 - 1) command(k, "boat", msg::CMD_SET_HEADING, reference_ - 0.5, 0);
    const bool answering = in == 30 * 8 || in == 300 * 8 || in == 480 * 8 || in == 900 * 8;
    const bool experimenting = s >= 300 && s < 420;
    if (in == 30 * 8) reference_ += 0.5;
    if (in == 900 * 8) reference_ -= 0.5;
    if (answering) {
      msg::CommandAck a;
      a.vehicle_id("charlie");
      a.sender(answer_.sender());
      a.session(answer_.session());
      a.command_id(answer_.command_id());
      a.kind(answer_.kind());
      a.result(msg::RESULT_ACCEPTED);
      record(a, at(k, 0));
      msg::AgentEvent e;
      e.vehicle_id("charlie");
      e.loop_time_s(k / 8.0);
      e.source("commands");
      e.text("command " + std::to_string(answer_.command_id()) + " from " + answer_.sender() +
             " accepted");
      record(e, at(k, 1));
    }
    // Waves and the compass: the heading about the reference, noisy, a yaw rate to match.
    const double wave = 2.0 * kDeg * std::sin(0.7 * s) + 1.0 * kDeg * std::sin(1.9 * s + 1.0);
    const double relay = experimenting ? 12.0 * kDeg * std::sin(0.52 * (s - 300.0)) : 0.0;
    const double heading =
        std::fmod(reference_ + wave + relay + 0.5 * kDeg * unit(rng_) + 4.0 * std::numbers::pi,
                  2.0 * std::numbers::pi);
    rudder_ += std::clamp(-0.8 * (wave + relay) - rudder_, -5.0 * kDeg, 5.0 * kDeg);  // 40 deg/s
    msg::Telemetry t;
    t.vehicle_id("charlie");
    t.stamp_ns(static_cast<std::int64_t>(at(k, 2)));
    t.loop_time_s(k / 8.0);
    t.mode(s < 30 && cycle == 0 ? msg::MODE_IDLE
           : experimenting      ? msg::MODE_SELF_OSCILLATION
                                : msg::MODE_HEADING_HOLD);
    t.heading_rad(heading);
    t.reference_rad(reference_);
    t.heading_error_rad(std::remainder(reference_ - heading, 2.0 * std::numbers::pi));
    t.yaw_rate_rps(1.4 * kDeg * std::cos(0.7 * s) + 0.3 * kDeg * unit(rng_));
    t.rudder_cmd_rad(rudder_);
    t.rudder_max_rad(35.0 * kDeg);
    if (experimenting) {
      t.relay_state(relay > 0.0 ? msg::RELAY_HIGH : msg::RELAY_LOW);
      t.relay_input_rad(t.heading_error_rad());
      t.relay_output_rad(25.0 * kDeg);
      t.relay_hysteresis_rad(10.0 * kDeg);
    }
    t.estimator(msg::ESTIMATOR_KALMAN);
    t.compass_age_s(std::uniform_real_distribution<double>(0.0, 0.1)(rng_));  // 10 Hz compass
    t.seq(static_cast<std::uint32_t>(k));
    t.speed_over_ground_mps(1.6 + 0.05 * unit(rng_));
    t.course_over_ground_rad(
        std::fmod(heading + 0.02 * unit(rng_) + 2.0 * std::numbers::pi, 2.0 * std::numbers::pi));
    t.rudder_measured(true);
    t.rudder_measured_rad(rudder_ + 0.3 * kDeg * unit(rng_));
    record(t, at(k, 2));
    if (in % 8 == 0) status(k);
    // Identification: each half-period (about 6 s) while collecting, and each phase change.
    const bool converged = in == 420 * 8;
    const bool identified = in == 421 * 8;
    if ((experimenting && in % 48 == 0) || converged || identified) {
      msg::IdentificationStatus id;
      id.vehicle_id("charlie");
      id.stamp_ns(static_cast<std::int64_t>(at(k, 4)));
      id.experiment_id(experiment);
      id.phase(experimenting ? msg::PHASE_COLLECTING
               : converged   ? msg::PHASE_CONVERGED
                             : msg::PHASE_IDENTIFIED);
      id.half_periods_required(12);
      id.half_periods_collected(std::min(12u, static_cast<std::uint32_t>((s - 300.0) / 6.0)));
      id.spread_amplitude(0.04 + 0.01 * unit(rng_));
      id.spread_period(0.03 + 0.01 * unit(rng_));
      id.spread_threshold(0.05);
      id.amplitude_rad(12.0 * kDeg + 0.2 * kDeg * unit(rng_));
      id.period_s(12.1 + 0.1 * unit(rng_));
      id.elapsed_s(s - 300.0);
      id.time_limit_s(300.0);
      record(id, at(k, 4));
    }
    if (converged) experiment_record(k, experiment);
    if (identified || in == 480 * 8) {
      msg::GainsProposal p;
      p.vehicle_id("charlie");
      p.proposal_id(experiment);
      p.experiment_id(experiment);
      p.method(msg::METHOD_REFINED);
      p.inertia(285.0 + unit(rng_));
      p.quadratic_drag(1140.0 + 10.0 * unit(rng_));
      p.bias_torque(1.1);
      p.omega_rps(0.52);
      p.gains().k_i(0.8);
      p.gains().k_p(2.1);
      p.gains().k_d(5.2);
      p.state(identified ? msg::PROPOSAL_PENDING : msg::PROPOSAL_APPROVED);
      p.stamp_ns(static_cast<std::int64_t>(at(k, 5)));
      for (msg::ModelEstimate* e : {&p.paper_df(), &p.corrected_df(), &p.refined()}) {
        e->available(true);
        e->designable(true);
        e->inertia().value(285.0 + 30.0 * unit(rng_));
        e->quadratic_drag().value(1140.0 + 100.0 * unit(rng_));
      }
      record(p, at(k, 5));
    }
    if (in == 480 * 8 + 2 || k == 0) {
      msg::ActiveGains g;
      g.vehicle_id("charlie");
      g.gains().k_i(0.8);
      g.gains().k_p(2.1);
      g.gains().k_d(5.2);
      g.source_proposal_id(k == 0 ? 0 : experiment);
      g.since_ns(static_cast<std::int64_t>(at(k, 6)));
      record(g, at(k, 6));
    }
    // Two stations' heartbeats, each once a second.
    for (const char* sender : {"desk", "boat"}) {
      if (in % 8 == (sender[0] == 'd' ? 3 : 6)) {
        msg::Heartbeat h;
        h.vehicle_id("charlie");
        h.sender(sender);
        h.session(sender[0] == 'd' ? 77 : 78);
        h.stamp_ns(static_cast<std::int64_t>(at(k, 70'000)));
        record(h, at(k, 70'000));
      }
    }
  }

  void status(int k) {
    msg::AgentStatus st;
    st.vehicle_id("charlie");
    st.stamp_ns(static_cast<std::int64_t>(at(k, 3)));
    st.version("helmtune-agent 0.1.0 (git 1a2b3c4d5e)");
    st.uptime_s(k / 8.0);
    std::normal_distribution<double> unit(0.0, 1.0);
    st.loop_period_mean_s(0.125 + 1e-6 * unit(rng_));
    st.loop_period_jitter_s(0.00035 + 2e-5 * unit(rng_));
    st.loop_period_max_s(0.1265 + 2e-4 * unit(rng_));
    st.cpu_per_step_mean_s(0.00036 + 1e-5 * unit(rng_));
    st.cpu_per_step_max_s(0.0011 + 1e-4 * unit(rng_));
    st.compass_age_s(0.05 + 0.02 * unit(rng_));
    st.last_ground_contact_s(0.5 + 0.2 * unit(rng_));
    st.compass_healthy(true);
    st.speed_factor(1.0);
    st.ground_stations_seen(2);
    st.commands_received(command_id_);
    st.heartbeats_received(static_cast<std::uint64_t>(k / 4));
    const char* names[] = {"compass nmea_serial /dev/ttyUSB0 4800", "gps gpsd localhost:2947",
                           "rudder maestro /dev/ttyACM0 115200"};
    for (const char* name : names) {
      msg::DeviceHealth d;
      d.name(name);
      d.connected(true);
      d.sentences_ok(static_cast<std::uint64_t>(k) * 10 / 8);
      st.devices().push_back(d);
    }
    st.security("off");
    record(st, at(k, 3));
  }

  // The experiment's record as the agent writes it at the end: every compass sample (10 Hz)
  // and control step of its two minutes.
  void experiment_record(int k, std::uint32_t experiment) {
    std::normal_distribution<double> unit(0.0, 1.0);
    msg::ExperimentData x;
    x.vehicle_id("charlie");
    x.experiment_id(experiment);
    x.phase(msg::PHASE_IDENTIFIED);
    for (int i = 0; i < 1200; ++i) {
      x.compass_stamp_s().push_back(0.1 * i);
      x.compass_heading_rad().push_back(reference_ + 12.0 * kDeg * std::sin(0.052 * i) +
                                        0.5 * kDeg * unit(rng_));
    }
    for (int i = 0; i < 960; ++i) {
      x.step_time_s().push_back(0.125 * i);
      x.step_command_rad().push_back(i % 48 < 24 ? 25.0 * kDeg : -25.0 * kDeg);
      x.step_applied_rad().push_back(x.step_command_rad().back() + 0.3 * kDeg * unit(rng_));
      x.step_applied_reported().push_back(true);
      x.step_propeller_n2().push_back(4.0);
    }
    record(x, at(k, 7));
  }

  std::unique_ptr<helmtune::recording::Recorder> recorder_;
  std::mt19937_64 rng_;
  std::uint64_t recorded_ = 0;
  int steps_ = 0;
  std::uint64_t jitter_ns_ = 0;
  double reference_ = 1.0;
  double rudder_ = 0.0;
  std::uint64_t command_id_ = 0;
  msg::Command answer_;
  fs::path path_;
  std::uint64_t messages_ = 0, dropped_ = 0;
};

hg::ViewModelConfig replay_config() {
  hg::ViewModelConfig config;
  config.replay = true;
  return config;
}

// Position, restore, feed, screen: what a seek key costs before the frame is drawn.
double seek_ms(hg::Replayer& replayer, std::uint64_t to) {
  const auto t = Clock::now();
  replayer.controller().seek_to(to);
  replayer.catch_up();
  const hg::Screen s = replayer.screen(118);
  const double ms = ms_since(t);
  if (!s.have_telemetry) std::fprintf(stderr, "bench_replay: no telemetry on the screen\n");
  return ms;
}

int usage() {
  std::fprintf(stderr,
               "usage: bench_replay [--hours H] [--runs N] [--seeks N] [--dir DIR] [--keep]\n");
  return 64;
}

}  // namespace

int main(int argc, char** argv) {
  double hours = 5.6;
  int runs = 5, seeks = 7;
  bool keep = false;
  // tmpfs when there is one: the Recorder fsyncs every chunk, which measures the disk.
  fs::path dir = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--benchmark", 0) == 0) continue;
    if (a == "--keep") {
      keep = true;
      continue;
    }
    if (i + 1 >= argc) return usage();
    if (a == "--hours") {
      hours = std::atof(argv[++i]);
    } else if (a == "--runs") {
      runs = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--seeks") {
      seeks = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--dir") {
      dir = argv[++i];
    } else {
      return usage();
    }
  }
  if (!(hours > 0.0 && hours <= 1000.0)) return usage();
  dir /= "helmtune-bench-replay-" + std::to_string(getpid());
  fs::create_directories(dir);

  auto t = Clock::now();
  const FieldTrial trial(dir, hours);
  const double write_s = ms_since(t) / 1e3;
  if (trial.dropped() > 0) {
    std::fprintf(stderr, "bench_replay: the recorder dropped %llu messages\n",
                 static_cast<unsigned long long>(trial.dropped()));
    return 1;
  }
  std::printf("recording: %.2f h, %llu messages, %.1f MB (zstd, 1 s chunks), written in %.1f s\n",
              trial.hours(), static_cast<unsigned long long>(trial.messages()),
              1e-6 * static_cast<double>(fs::file_size(trial.path())), write_s);

  // Seeks, on a replayer with everything decoded; its memory is the resident growth.
  {
    const double before_mib = resident_mib();
    hg::Replayer replayer(trial.path(), replay_config());
    while (replayer.load_chunk()) {
    }
    const double loaded_mib = resident_mib() - before_mib;
    hg::ReplayController& c = replayer.controller();
    const std::uint64_t middle = c.start_ns() + (c.end_ns() - c.start_ns()) / 2;
    std::vector<double> to_end, to_start, to_middle;
    for (int i = 0; i < seeks; ++i) {
      to_end.push_back(seek_ms(replayer, c.end_ns()));
      to_start.push_back(seek_ms(replayer, c.start_ns()));
      to_middle.push_back(seek_ms(replayer, middle));
    }
    std::mt19937_64 rng(3);
    std::uniform_int_distribution<std::uint64_t> anywhere(c.start_ns(), c.end_ns());
    std::vector<double> random;
    for (int i = 0; i < 50; ++i) random.push_back(seek_ms(replayer, anywhere(rng)));
    std::printf(
        "seek (median of %d): to the end %.2f ms, back to the start %.2f ms, to the "
        "middle %.2f ms; 50 random positions: median %.2f ms, max %.2f ms\n",
        seeks, median(to_end), median(to_start), median(to_middle), median(random),
        *std::max_element(random.begin(), random.end()));
    std::printf("memory: %.0f MiB resident for %zu messages decoded and %zu events\n", loaded_mib,
                replayer.decoded(), c.marks().size());
  }

  std::vector<double> first, decoded, first_count;
  std::size_t total = 0;
  for (int r = 0; r < runs; ++r) {
    t = Clock::now();
    hg::Replayer replayer(trial.path(), replay_config());
    replayer.catch_up();
    const hg::Screen s = replayer.screen(118);
    first.push_back(ms_since(t));
    first_count.push_back(static_cast<double>(replayer.decoded()));
    if (!s.have_telemetry) std::fprintf(stderr, "bench_replay: first screen without telemetry\n");
    while (replayer.load_chunk()) {
    }
    decoded.push_back(ms_since(t));
    total = replayer.decoded();
  }
  std::printf(
      "first frame (open, first chunk, feed, screen), median of %d: %.2f ms, %.0f of %zu "
      "messages decoded\n",
      runs, median(first), median(first_count), total);
  std::printf("fully decoded (indexed for n/p, checkpoints fed), median of %d: %.0f ms\n", runs,
              median(decoded));
  {
    t = Clock::now();
    const hg::ReplayFile whole = hg::load_replay(trial.path());
    std::printf("load_replay, the whole file at once (no n/p index, no checkpoints): %.0f ms\n",
                ms_since(t));
  }
  // The same file cut at 95 % (not closed: a crash or a power cut), read without a summary.
  {
    const fs::path cut = dir / "cut.mcap";
    {
      std::ifstream in(trial.path(), std::ios::binary);
      std::ofstream out(cut, std::ios::binary);
      std::vector<char> bytes(fs::file_size(trial.path()) * 95 / 100);
      in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      out.write(bytes.data(), in.gcount());
    }
    std::vector<double> cut_first;
    for (int r = 0; r < runs; ++r) {
      t = Clock::now();
      hg::Replayer replayer(cut, replay_config());
      replayer.catch_up();
      const hg::Screen s = replayer.screen(118);
      cut_first.push_back(ms_since(t));
    }
    std::printf(
        "first frame of the file cut at 95 %% (no summary: scanned whole), median of %d: "
        "%.0f ms\n",
        runs, median(cut_first));
    fs::remove(cut);
  }
  if (!keep) fs::remove_all(dir);
  return 0;
}
