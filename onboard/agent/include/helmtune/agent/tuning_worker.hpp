// The identification worker: runs a converged experiment's tune_experiment() (the refined
// fit and the designs, up to a few hundred milliseconds) on its own thread at a lower
// priority, so the control step never waits for it. One job at a time.
#pragma once

#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>

#include "helmtune/agent/supervisor.hpp"

namespace helmtune::agent {

class TuningWorker {
 public:
  struct Outcome {
    ExperimentTuning tuning;
    bool interim = false;  // as in the job
    double cpu_s = 0.0;    // CPU time of the job on the worker thread
  };

  TuningWorker();
  ~TuningWorker();  // finishes the job in flight (bounded by the fit's iterations)

  TuningWorker(const TuningWorker&) = delete;
  TuningWorker& operator=(const TuningWorker&) = delete;

  // False (and nothing queued) while another job is queued or running.
  bool submit(TuningJob job);
  // The finished job, if any. Never waits for the worker (tries its lock only).
  std::optional<Outcome> poll();
  // Waits up to `timeout_s` for the finished job (tests, shutdown).
  std::optional<Outcome> wait(double timeout_s);
  bool busy() const;

 private:
  void run();

  mutable std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::optional<TuningJob> job_;
  std::optional<Outcome> outcome_;
  bool running_ = false;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace helmtune::agent
