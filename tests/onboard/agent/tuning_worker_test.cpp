// The identification worker: one job at a time off the caller's thread, its result polled
// without waiting.
#include <gtest/gtest.h>

#include "helmtune/agent/tuning_worker.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/trial.hpp"

namespace helmtune::agent {
namespace {

// A converged experiment on the shipped vessel (40 deg/s servo, noisy 2 Hz compass, waves).
TuningJob shipped_job() {
  AutopilotConfig a = charlie_autopilot();
  SimulatedTrial trial(charlie_vessel(), a);
  EXPECT_EQ(trial.autopilot().set_heading(0.0), "");
  trial.run_for(20.0);
  EXPECT_EQ(trial.autopilot().start_experiment(a.experiment), "");
  std::optional<Proposal> p;
  trial.run_until([&] { return (p = trial.autopilot().take_proposal()).has_value(); }, 300.0);
  EXPECT_TRUE(p.has_value());
  TuningJob job;
  job.experiment_id = p ? p->experiment_id : 0;
  job.measurement = p ? p->measurement : OscillationMeasurement{};
  job.record = trial.autopilot().experiment_record();
  job.setup.design = a.design;
  return job;
}

TEST(TuningWorker, IdentifiesOffTheCallersThreadOneJobAtATime) {
  TuningWorker worker;
  EXPECT_FALSE(worker.poll().has_value());
  const TuningJob job = shipped_job();
  ASSERT_TRUE(worker.submit(job));
  EXPECT_FALSE(worker.submit(job));  // one at a time: the second is refused, not queued
  const std::optional<TuningWorker::Outcome> o = worker.wait(30.0);
  ASSERT_TRUE(o.has_value());
  EXPECT_FALSE(worker.busy());
  EXPECT_FALSE(worker.poll().has_value());  // taken once
  EXPECT_EQ(o->tuning.experiment_id, job.experiment_id);
  EXPECT_FALSE(o->interim);
  EXPECT_GT(o->cpu_s, 0.0);
  const ModelCandidate& refined = o->tuning.candidate(ModelMethod::kRefined);
  ASSERT_TRUE(refined.available) << refined.error;
  EXPECT_NEAR(refined.inertia.value / charlie_vessel().truth.inertia, 1.0, 0.05);
  EXPECT_EQ(o->tuning.default_method(), ModelMethod::kRefined);
  // Free again.
  TuningJob interim = job;
  interim.interim = true;
  interim.setup.designs = false;
  ASSERT_TRUE(worker.submit(interim));
  const std::optional<TuningWorker::Outcome> look = worker.wait(30.0);
  ASSERT_TRUE(look.has_value());
  EXPECT_TRUE(look->interim);
  EXPECT_FALSE(look->tuning.design(ModelMethod::kRefined).available);
}

}  // namespace
}  // namespace helmtune::agent
