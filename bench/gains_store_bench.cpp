// Cost of an approval to the control thread: a synchronous GainsStore::save() (write, fsync,
// rename, fsync the directory) against AsyncGainsSaver::submit(), and poll() while the
// worker is saving, next to the machine's own jitter. Each benchmark reports the median,
// 99th and 99.9th percentiles and the largest call.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>
#include <vector>

#include "helmtune/agent/gains_store.hpp"

namespace {

namespace fs = std::filesystem;
using helmtune::agent::AsyncGainsSaver;
using helmtune::agent::GainsStore;
using helmtune::agent::StoredGains;
using Clock = std::chrono::steady_clock;

StoredGains sample(std::uint32_t proposal_id) {
  StoredGains g;
  g.gains = {0.3, 0.25, 314.0, 1140.4, 1.25, -0.5};
  g.model = {285.5, 1140.4, 0.0, -0.5};
  g.proposal_id = proposal_id;
  g.experiment_id = 17;
  g.approved_by = "ground-station-1";
  g.approved_unix_ms = 1712345678901;
  return g;
}

// A fresh store directory, removed at the end of the benchmark.
class BenchDir {
 public:
  BenchDir()
      : path_(fs::temp_directory_path() / ("helmtune-bench-gains-" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
  }
  ~BenchDir() { fs::remove_all(path_); }
  std::string str() const { return path_.string(); }

 private:
  fs::path path_;
};

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

void report(benchmark::State& state, std::vector<double> samples_s) {
  if (samples_s.empty()) return;
  std::sort(samples_s.begin(), samples_s.end());
  const auto at = [&](double q) {
    return samples_s[static_cast<std::size_t>(q * static_cast<double>(samples_s.size() - 1))];
  };
  state.counters["median_us"] = 1e6 * at(0.5);
  state.counters["p99_us"] = 1e6 * at(0.99);
  state.counters["p999_us"] = 1e6 * at(0.999);
  state.counters["max_us"] = 1e6 * samples_s.back();
}

void SyncSave(benchmark::State& state) {
  const BenchDir dir;
  const GainsStore store(dir.str());
  std::vector<double> samples;
  std::uint32_t id = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    store.save(sample(++id));
    const double dt = seconds(Clock::now() - t0);
    state.SetIterationTime(dt);
    samples.push_back(dt);
  }
  report(state, std::move(samples));
}
BENCHMARK(SyncSave)->UseManualTime()->Iterations(200)->Unit(benchmark::kMicrosecond);

// submit() alone; the result is awaited outside the timed part.
void AsyncSubmit(benchmark::State& state) {
  const BenchDir dir;
  const GainsStore store(dir.str());
  AsyncGainsSaver saver(store);
  std::vector<double> samples;
  std::uint32_t id = 0;
  const StoredGains g = sample(0);
  for (auto _ : state) {
    StoredGains next = g;
    next.proposal_id = ++id;
    const auto t0 = Clock::now();
    const std::uint64_t ticket = saver.submit(next);
    const double dt = seconds(Clock::now() - t0);
    state.SetIterationTime(dt);
    samples.push_back(dt);
    if (ticket == 0 || !saver.wait(std::chrono::seconds(10))) {
      state.SkipWithError("save did not complete");
      break;
    }
  }
  report(state, std::move(samples));
}
BENCHMARK(AsyncSubmit)->UseManualTime()->Iterations(200)->Unit(benchmark::kMicrosecond);

// What a control loop pays per tick while a save is in flight: one poll() per iteration,
// spinning until the result arrives, then the next submit() (untimed).
void AsyncPollDuringSave(benchmark::State& state) {
  const BenchDir dir;
  const GainsStore store(dir.str());
  AsyncGainsSaver saver(store);
  std::vector<double> samples;
  std::uint32_t id = 0;
  saver.submit(sample(++id));
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const auto r = saver.poll();
    const double dt = seconds(Clock::now() - t0);
    state.SetIterationTime(dt);
    samples.push_back(dt);
    if (r) saver.submit(sample(++id));
  }
  state.counters["saves"] = static_cast<double>(id);
  report(state, std::move(samples));
}
BENCHMARK(AsyncPollDuringSave)->UseManualTime()->Iterations(200000)->Unit(benchmark::kMicrosecond);

// The machine's own jitter for comparison: an empty timed region, same clock and loop, while
// another thread saves synchronously (the same disk traffic, no shared mutex).
void IdleTickDuringSave(benchmark::State& state) {
  const BenchDir dir;
  const GainsStore store(dir.str());
  std::atomic<bool> stop{false};
  std::thread saver([&] {
    for (std::uint32_t id = 1; !stop.load(); ++id) store.save(sample(id));
  });
  std::vector<double> samples;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    benchmark::ClobberMemory();
    const double dt = seconds(Clock::now() - t0);
    state.SetIterationTime(dt);
    samples.push_back(dt);
  }
  stop = true;
  saver.join();
  report(state, std::move(samples));
}
BENCHMARK(IdleTickDuringSave)->UseManualTime()->Iterations(200000)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
