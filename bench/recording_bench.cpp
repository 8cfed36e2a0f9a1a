// Recording and replay: writing one hour of the agent's telemetry (8 Hz) and status (1 Hz)
// to MCAP, with each chunk compression (none, zstd at a level, lz4), reading it back, and
// seeking to a time in it. The telemetry is a heading-hold trial's: a 2 Hz compass of 0.1 deg
// resolution over a slow turn and waves, the estimated yaw rate and the rudder following.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "helmtune/mcap/mcap.hpp"
#include "helmtune/transport/cdr.hpp"

namespace {

namespace fs = std::filesystem;
namespace mcap = helmtune::mcap;
namespace msg = helmtune::msg;

constexpr std::uint64_t kT0 = 1'765'000'000'000'000'000;
constexpr int kHourSteps = 8 * 3600;

fs::path hour_file() {
  return fs::temp_directory_path() / ("helmtune-bench-hour-" + std::to_string(getpid()) + ".mcap");
}

mcap::Compression compression_arg(std::int64_t arg) {
  return arg == 1   ? mcap::Compression::kZstd
         : arg == 2 ? mcap::Compression::kLz4
                    : mcap::Compression::kNone;
}

// Step k of the trial (seeded: every run writes the same hour).
void trial_step(int k, std::mt19937_64& rng, msg::Telemetry& t) {
  std::normal_distribution<double> wave(0.0, 0.004);
  const double s = 0.125 * k;
  const double truth = 0.5 + 0.02 * std::sin(0.01 * s) + 0.01 * std::sin(0.9 * s) + wave(rng);
  if (k % 4 == 0) {  // a new 2 Hz compass reading, 0.1 deg resolution
    const double deg = std::round(truth * 1800.0 / M_PI) / 10.0;
    t.heading_rad(deg * M_PI / 180.0);
    t.compass_age_s(0.0);
  } else {
    t.compass_age_s(t.compass_age_s() + 0.125);
  }
  t.stamp_ns(static_cast<std::int64_t>(kT0) + static_cast<std::int64_t>(k) * 125'000'000);
  t.seq(static_cast<std::uint32_t>(k));
  t.loop_time_s(s);
  t.mode(msg::MODE_HEADING_HOLD);
  t.estimator(msg::ESTIMATOR_KALMAN);
  t.reference_rad(0.5);
  t.heading_error_rad(t.reference_rad() - t.heading_rad());
  t.yaw_rate_rps(0.9 * t.yaw_rate_rps() + 0.1 * (0.009 * std::cos(0.9 * s) + wave(rng)));
  t.rudder_cmd_rad(std::clamp(1.2 * t.heading_error_rad() - 4.0 * t.yaw_rate_rps(), -0.61, 0.61));
  t.rudder_max_rad(0.6109);
  t.speed_over_ground_mps(-1.0);
  t.course_over_ground_rad(-1.0);
}

// Writes one hour; returns the number of bytes of messages.
std::uint64_t write_hour(const fs::path& path, bool fsync,
                         mcap::Compression compression = mcap::Compression::kZstd,
                         int zstd_level = mcap::kDefaultZstdLevel) {
  msg::Telemetry t;
  t.vehicle_id("charlie");
  msg::AgentStatus s;
  s.vehicle_id("charlie");
  s.version("0.1.0");
  mcap::Writer w;
  mcap::WriterOptions o;
  o.fsync = fsync;
  o.compression = compression;
  o.zstd_level = zstd_level;
  w.open(path, o);
  const auto ts = w.add_schema("helmtune::msg::Telemetry", "omgidl", "struct Telemetry {};");
  const auto ss = w.add_schema("helmtune::msg::AgentStatus", "omgidl", "struct AgentStatus {};");
  const auto tc = w.add_channel("helmtune/telemetry", "cdr", ts);
  const auto sc = w.add_channel("helmtune/agent_status", "cdr", ss);
  std::mt19937_64 rng(7);
  std::uint64_t bytes = 0;
  for (int k = 0; k < kHourSteps; ++k) {
    const std::uint64_t now = kT0 + static_cast<std::uint64_t>(k) * 125'000'000ull;
    trial_step(k, rng, t);
    const auto cdr = helmtune::transport::to_cdr(t);
    w.write_message(tc, static_cast<std::uint32_t>(k), now, now, cdr);
    bytes += cdr.size();
    if (k % 8 == 0) {
      s.uptime_s(0.125 * k);
      const auto sb = helmtune::transport::to_cdr(s);
      w.write_message(sc, static_cast<std::uint32_t>(k / 8), now, now, sb);
      bytes += sb.size();
    }
  }
  w.close();
  return bytes;
}

// Args: fsync (0/1), compression (0 none, 1 zstd, 2 lz4), zstd level. One iteration is one
// trial-hour: its CPU time is the write CPU per trial-hour.
void RecordOneHour(benchmark::State& state) {
  const fs::path path = hour_file();
  const mcap::Compression compression = compression_arg(state.range(1));
  const int level = static_cast<int>(state.range(2));
  std::uint64_t bytes = 0;
  for (auto _ : state) bytes = write_hour(path, state.range(0) != 0, compression, level);
  const double messages = kHourSteps + kHourSteps / 8.0;
  state.counters["messages_per_s"] = benchmark::Counter(
      messages * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["payload_MB_per_s"] = benchmark::Counter(
      1e-6 * static_cast<double>(bytes * state.iterations()), benchmark::Counter::kIsRate);
  state.counters["file_MB"] = 1e-6 * static_cast<double>(fs::file_size(path));
  state.counters["payload_MB"] = 1e-6 * static_cast<double>(bytes);
  fs::remove(path);
}

void ReplayOneHour(benchmark::State& state) {
  const fs::path path = hour_file();
  write_hour(path, false, compression_arg(state.range(0)));
  std::uint64_t n = 0;
  for (auto _ : state) {
    mcap::Reader r;
    r.open(path);
    auto cursor = r.messages();
    n = 0;
    msg::Telemetry t;
    while (auto m = cursor.next()) {
      if (m->channel_id == 0) helmtune::transport::from_cdr(m->data.data(), m->data.size(), t);
      ++n;
    }
  }
  state.counters["messages_per_s"] =
      benchmark::Counter(static_cast<double>(n * state.iterations()), benchmark::Counter::kIsRate);
  fs::remove(path);
}

// Opening the file and reaching the first message at a random time in the hour (arg: the
// compression, as for ReplayOneHour).
void SeekInOneHour(benchmark::State& state) {
  const fs::path path = hour_file();
  write_hour(path, false, compression_arg(state.range(0)));
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<std::uint64_t> at(0, 3600ull * 1'000'000'000ull);
  for (auto _ : state) {
    mcap::Reader r;
    r.open(path);
    auto cursor = r.messages(kT0 + at(rng));
    benchmark::DoNotOptimize(cursor.next());
  }
  fs::remove(path);
}

}  // namespace

BENCHMARK(RecordOneHour)
    ->ArgNames({"fsync", "compression", "zstd_level"})
    ->Args({0, 0, 0})
    ->Args({0, 1, 1})
    ->Args({0, 1, 3})
    ->Args({0, 2, 0})
    ->Args({1, 0, 0})
    ->Args({1, 1, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(ReplayOneHour)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("compression")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(SeekInOneHour)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("compression")
    ->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
