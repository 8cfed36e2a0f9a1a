// Time of the identification from one default experiment on the shipped plant (Charlie,
// config/charlie.json: 40 deg/s servo, 2 Hz compass, waves): the refined output-error fit
// (both with and without k_r, as identify_experiment runs it) and the corrected DF.
#include <benchmark/benchmark.h>

#include "helmtune/angles.hpp"
#include "helmtune/refined_identification.hpp"
#include "helmtune/trial.hpp"

namespace {

struct Recorded {
  helmtune::OscillationMeasurement measurement;
  helmtune::ExperimentRecord record;
};

const Recorded& default_experiment() {
  static const Recorded rec = [] {
    helmtune::SimulatedTrial trial(helmtune::charlie_vessel(), helmtune::charlie_autopilot());
    auto& ap = trial.autopilot();
    trial.run_for(1.0);
    ap.set_heading(helmtune::deg_to_rad(90.0));
    trial.run_for(30.0);
    ap.start_experiment(ap.config().experiment);
    trial.run_until([&] { return ap.mode() != helmtune::Mode::kSelfOscillation; }, 300.0);
    return Recorded{ap.experiment_measurement(), ap.experiment_record()};
  }();
  return rec;
}

void RefinedFit(benchmark::State& state) {
  const Recorded& rec = default_experiment();
  const auto start = helmtune::identify_harmonic(rec.record).value().parameters.model();
  for (auto _ : state) {
    benchmark::DoNotOptimize(helmtune::fit_yaw_model(rec.record, start));
  }
  state.counters["compass_samples"] = static_cast<double>(rec.record.compass().size());
  state.counters["steps"] = static_cast<double>(rec.record.steps().size());
}

void HarmonicDf(benchmark::State& state) {
  const Recorded& rec = default_experiment();
  for (auto _ : state) benchmark::DoNotOptimize(helmtune::identify_harmonic(rec.record));
}

void WholeReport(benchmark::State& state) {
  const Recorded& rec = default_experiment();
  for (auto _ : state) {
    benchmark::DoNotOptimize(helmtune::identify_experiment(rec.measurement, rec.record));
  }
}

}  // namespace

BENCHMARK(RefinedFit)->Unit(benchmark::kMillisecond)->Repetitions(10)->ReportAggregatesOnly(true);
BENCHMARK(HarmonicDf)->Unit(benchmark::kMicrosecond);
BENCHMARK(WholeReport)->Unit(benchmark::kMillisecond)->Repetitions(10)->ReportAggregatesOnly(true);

BENCHMARK_MAIN();
