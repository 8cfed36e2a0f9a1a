#include "helmtune/agent/tuning_worker.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <chrono>
#include <ctime>

namespace helmtune::agent {
namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

TuningWorker::TuningWorker() : thread_([this] { run(); }) {}

TuningWorker::~TuningWorker() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

bool TuningWorker::submit(TuningJob job) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (job_ || running_ || stopping_) return false;
    job_ = std::move(job);
    outcome_.reset();
  }
  wake_.notify_one();
  return true;
}

std::optional<TuningWorker::Outcome> TuningWorker::poll() {
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || !outcome_) return std::nullopt;
  std::optional<Outcome> out = std::move(outcome_);
  outcome_.reset();
  return out;
}

std::optional<TuningWorker::Outcome> TuningWorker::wait(double timeout_s) {
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                 [this] { return outcome_.has_value(); });
  std::optional<Outcome> out = std::move(outcome_);
  outcome_.reset();
  return out;
}

bool TuningWorker::busy() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return job_.has_value() || running_;
}

void TuningWorker::run() {
  // Below the control thread: on a loaded machine the fit waits, not the loop.
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 10);
  for (;;) {
    TuningJob job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || job_.has_value(); });
      if (!job_) return;  // stopping, nothing queued
      job = std::move(*job_);
      job_.reset();
      running_ = true;
    }
    const double cpu0 = thread_cpu_s();
    Outcome o;
    o.tuning = tune_experiment(job.experiment_id, job.measurement, job.record, job.setup);
    o.interim = job.interim;
    o.cpu_s = thread_cpu_s() - cpu0;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      outcome_ = std::move(o);
      running_ = false;
    }
    done_.notify_all();
  }
}

}  // namespace helmtune::agent
