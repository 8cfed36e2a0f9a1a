// Time of the closed-loop prediction and of the design against it on the shipped plant
// (config/charlie.json: n^2 36, 40 deg/s servo, 2 Hz compass, 0.125 s control period, the
// Charlie model of Table 1 row 4): one predict_step() (a 30 deg step, KF or EB), and
// design_for_loop() for the KF at 0.45 rad/s, with a 0.5 s compass delay (the lag design
// is searched too) and with a 1 deg/s servo (the failing search, which searches again with
// a faster servo to name the cause).
#include <benchmark/benchmark.h>

#include "helmtune/angles.hpp"
#include "helmtune/prediction.hpp"
#include "helmtune/trial.hpp"

namespace {

const helmtune::YawModel kModel{285.51, 1140.4, 0.0, 1.0996};

helmtune::LoopSetup shipped() {
  return helmtune::loop_setup(helmtune::charlie_autopilot(), 2.0, 0.125);
}

void PredictStep(benchmark::State& state, helmtune::EstimatorKind kind) {
  const helmtune::DesignOptions options;
  const helmtune::HeadingGains gains = helmtune::design_gains(kModel, options).value();
  const helmtune::LoopSetup setup = shipped();
  for (auto _ : state) {
    benchmark::DoNotOptimize(helmtune::predict_step(kModel, gains, options, kind, setup));
  }
}

void DesignForLoop(benchmark::State& state, double compass_delay_s, double servo_deg_s) {
  helmtune::LoopSetup setup = shipped();
  setup.actuator.compass_delay_s = compass_delay_s;
  setup.actuator.rudder_rate_rps = helmtune::deg_to_rad(servo_deg_s);
  int predictions = 0;
  for (auto _ : state) {
    const auto r = helmtune::design_for_loop(kModel, helmtune::DesignOptions{}, setup);
    predictions = r.ok() ? r->predictions : -1;
    benchmark::DoNotOptimize(r);
  }
  state.counters["predictions"] = predictions;
}

}  // namespace

BENCHMARK_CAPTURE(PredictStep, kalman, helmtune::EstimatorKind::kKalman)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(10)
    ->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(PredictStep, euler_backward, helmtune::EstimatorKind::kEulerBackward)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(10)
    ->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(DesignForLoop, shipped, 0.0, 40.0)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(10)
    ->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(DesignForLoop, compass_delay_0_5s, 0.5, 40.0)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(10)
    ->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(DesignForLoop, servo_1_deg_s_fails, 0.0, 1.0)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(10)
    ->ReportAggregatesOnly(true);

BENCHMARK_MAIN();
