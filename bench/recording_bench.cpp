// Recording and replay: writing one hour of the agent's telemetry (8 Hz) and status (1 Hz)
// to MCAP, reading it back, and seeking to a time in it.
#include <benchmark/benchmark.h>
#include <unistd.h>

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

// Writes one hour; returns the number of bytes of messages.
std::uint64_t write_hour(const fs::path& path, bool fsync) {
  msg::Telemetry t;
  t.vehicle_id("charlie");
  msg::AgentStatus s;
  s.vehicle_id("charlie");
  s.version("0.1.0");
  mcap::Writer w;
  mcap::WriterOptions o;
  o.fsync = fsync;
  w.open(path, o);
  const auto ts = w.add_schema("helmtune::msg::Telemetry", "omgidl", "struct Telemetry {};");
  const auto ss = w.add_schema("helmtune::msg::AgentStatus", "omgidl", "struct AgentStatus {};");
  const auto tc = w.add_channel("helmtune/telemetry", "cdr", ts);
  const auto sc = w.add_channel("helmtune/agent_status", "cdr", ss);
  std::uint64_t bytes = 0;
  for (int k = 0; k < kHourSteps; ++k) {
    const std::uint64_t now = kT0 + static_cast<std::uint64_t>(k) * 125'000'000ull;
    t.seq(static_cast<std::uint32_t>(k));
    t.loop_time_s(0.125 * k);
    t.heading_rad(0.001 * k);
    const auto cdr = helmtune::transport::to_cdr(t);
    w.write_message(tc, static_cast<std::uint32_t>(k), now, now, cdr);
    bytes += cdr.size();
    if (k % 8 == 0) {
      const auto sb = helmtune::transport::to_cdr(s);
      w.write_message(sc, static_cast<std::uint32_t>(k / 8), now, now, sb);
      bytes += sb.size();
    }
  }
  w.close();
  return bytes;
}

void RecordOneHour(benchmark::State& state) {
  const fs::path path = hour_file();
  std::uint64_t bytes = 0;
  for (auto _ : state) bytes = write_hour(path, state.range(0) != 0);
  const double messages = kHourSteps + kHourSteps / 8.0;
  state.counters["messages_per_s"] =
      benchmark::Counter(messages * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
  state.counters["payload_MB_per_s"] = benchmark::Counter(
      1e-6 * static_cast<double>(bytes * state.iterations()), benchmark::Counter::kIsRate);
  state.counters["file_MB"] = 1e-6 * static_cast<double>(fs::file_size(path));
  fs::remove(path);
}

void ReplayOneHour(benchmark::State& state) {
  const fs::path path = hour_file();
  write_hour(path, false);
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
  state.counters["messages_per_s"] = benchmark::Counter(
      static_cast<double>(n * state.iterations()), benchmark::Counter::kIsRate);
  fs::remove(path);
}

// Opening the file and reaching the first message at a random time in the hour.
void SeekInOneHour(benchmark::State& state) {
  const fs::path path = hour_file();
  write_hour(path, false);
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

BENCHMARK(RecordOneHour)->Arg(0)->Arg(1)->ArgName("fsync")->Unit(benchmark::kMillisecond);
BENCHMARK(ReplayOneHour)->Unit(benchmark::kMillisecond);
BENCHMARK(SeekInOneHour)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
