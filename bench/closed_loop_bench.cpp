// One simulated hour of the closed loop: 8 Hz control, 2 Hz compass, KF or EB in heading
// hold with a heading change every five minutes. Reports simulated seconds per wall second.
#include <benchmark/benchmark.h>

#include "helmtune/angles.hpp"
#include "helmtune/trial.hpp"

namespace {

void SimulatedHour(benchmark::State& state, helmtune::EstimatorKind kind) {
  constexpr double kHour = 3600.0;
  for (auto _ : state) {
    helmtune::AutopilotConfig config = helmtune::charlie_autopilot();
    config.estimator = kind;
    helmtune::SimulatedTrial trial(helmtune::charlie_vessel(), config);
    trial.autopilot().set_heading(0.0);
    for (int leg = 0; leg < 12; ++leg) {
      trial.autopilot().set_heading(helmtune::deg_to_rad(30.0 * leg));
      trial.run_for(kHour / 12.0);
    }
    benchmark::DoNotOptimize(trial.autopilot().telemetry().heading_rad);
  }
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(
      kHour * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["control_steps_per_s"] = benchmark::Counter(
      kHour * 8.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void SelfOscillationExperiment(benchmark::State& state) {
  for (auto _ : state) {
    helmtune::SimulatedTrial trial(helmtune::charlie_vessel(), helmtune::charlie_autopilot());
    auto& ap = trial.autopilot();
    ap.set_heading(0.0);
    trial.run_for(10.0);
    ap.start_experiment(ap.config().experiment);
    trial.run_until([&] { return ap.mode() != helmtune::Mode::kSelfOscillation; }, 300.0);
    benchmark::DoNotOptimize(ap.take_proposal());
  }
}

}  // namespace

BENCHMARK_CAPTURE(SimulatedHour, kalman, helmtune::EstimatorKind::kKalman)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(SimulatedHour, euler_backward, helmtune::EstimatorKind::kEulerBackward)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(SelfOscillationExperiment)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
