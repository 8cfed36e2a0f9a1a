// Approved gains on disk: the current approved gains and the ones approved before them, so
// that a REVERT can walk back. One file, written atomically (write a temporary file in the
// same directory, fsync, rename, fsync the directory), so that a restart comes back on the
// last approved gains and never on half a file. A file that does not parse is reported and
// ignored (the configured gains are used); it is never deleted by loading.
//
// File (format_version 2, `approved_gains.json`):
//   {"format_version": 2,
//    "current": {"gains": {...}, "model": {...}, "proposal_id": ..., "experiment_id": ...,
//                "approved_by": "...", "approved_unix_ms": ...},
//    "history": [ <same record>, ... ]}          // newest first, at most kHistoryDepth
// A format_version 1 file (one record at the top level) reads as current, empty history.
//
// One writer per directory: while an AsyncGainsSaver runs, send every save and revert
// through it (two writers would share the temporary file).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "helmtune/design.hpp"
#include "helmtune/yaw_model.hpp"

namespace helmtune::agent {

struct StoredGains {
  HeadingGains gains;
  YawModel model;  // the identified model they were designed from
  std::uint32_t proposal_id = 0;
  std::uint32_t experiment_id = 0;
  std::string approved_by;  // command sender
  std::int64_t approved_unix_ms = 0;
};

struct GainsHistory {
  std::optional<StoredGains> current;  // nullopt when there is no file
  std::vector<StoredGains> previous;   // newest first, at most GainsStore::kHistoryDepth
};

class GainsStore {
 public:
  static constexpr std::size_t kHistoryDepth = 10;

  explicit GainsStore(std::string directory);  // creates it if missing

  // Makes `g` current and pushes the old current to the front of the history (the oldest
  // beyond kHistoryDepth is dropped). A file that cannot be read is replaced, starting a new
  // history. Throws std::runtime_error naming the path and the errno text; on any failure
  // the temporary file is removed and the previous file stays as it was.
  void save(const StoredGains& g) const;
  // Makes previous[0] current again and drops the current; returns the new current. Durable
  // and failure-safe like save(). Throws when there is nothing to revert to or the file
  // cannot be read.
  StoredGains revert() const;
  // The same, except that with no history `fallback` (e.g. the configured gains) becomes
  // current and the history stays empty: the first approval can be reverted too.
  StoredGains revert(const StoredGains& fallback) const;

  // The current gains; nullopt when there is no file. `error` (if non-null) explains a file
  // that was rejected, and is cleared otherwise.
  std::optional<StoredGains> load(std::string* error = nullptr) const;
  // The current gains and their history; empty when there is no file or it was rejected.
  GainsHistory load_history(std::string* error = nullptr) const;

  // Removes what an interrupted save left behind (this store's temporary file, only if it
  // is a regular file; nothing else) and returns one line per leftover for the operator, e.g.
  // "removed <dir>/approved_gains.json.tmp (412 bytes) left by an interrupted save". A
  // leftover that cannot be removed is reported, not thrown. Call at start, before saving.
  std::vector<std::string> recover() const;

  std::string path() const;       // the gains file
  std::string temp_path() const;  // where a save writes before the rename

 private:
  void write(const GainsHistory& h) const;

  std::string dir_;
};

// Saves approved gains on a worker thread, so that the control loop never waits for the
// disk. The caller submits and later polls for the result; only then may it tell the
// ground station that the gains are approved.
//
// The worker and the callers share no lock: tickets and results pass through atomic
// counters and fixed slots, so a worker preempted in the middle of a save cannot hold up
// the control thread. submit(), submit_revert() and poll() make no system call except a
// futex wake when the worker sleeps, and no allocation beyond copying `approved_by` into a
// slot that keeps its capacity (64 characters are reserved). Callers on several threads
// are serialised by a mutex that only they take.
class AsyncGainsSaver {
 public:
  static constexpr std::size_t kMaxPending = 5;

  struct Result {
    std::uint64_t ticket = 0;
    bool ok = false;
    std::string error;                   // when !ok: names the path and the errno text
    std::optional<StoredGains> current;  // when ok: the gains now current on disk
  };

  explicit AsyncGainsSaver(const GainsStore& store);  // keeps a copy of the store
  // Finishes the job in flight and every queued one, then joins: a stop never loses an
  // approval that was submitted. Blocks as long as the disk does.
  ~AsyncGainsSaver();

  AsyncGainsSaver(const AsyncGainsSaver&) = delete;
  AsyncGainsSaver& operator=(const AsyncGainsSaver&) = delete;

  // Queues GainsStore::save(g). Returns the ticket (1, 2, ...), or 0 when kMaxPending
  // tickets are outstanding: the caller must then refuse the approval.
  std::uint64_t submit(const StoredGains& g);
  // Queues GainsStore::revert(), with the same tickets and limit as submit().
  std::uint64_t submit_revert();
  // Queues GainsStore::revert(fallback).
  std::uint64_t submit_revert(const StoredGains& fallback);

  // The next result in ticket order, or nullopt if it is not ready. Never blocks on disk.
  std::optional<Result> poll();
  // Like poll(), but waits up to `timeout` for the next result (tests, shutdown).
  std::optional<Result> wait(std::chrono::milliseconds timeout);
  // True while a job is being written or waits to be.
  bool busy() const;

 private:
  enum class Job { kSave, kRevert, kRevertOrFallback };
  struct Slot {
    Job job = Job::kSave;
    StoredGains gains;
    Result result;
  };

  void run();
  std::uint64_t enqueue(Job job, const StoredGains* g);
  Slot& slot(std::uint64_t ticket) { return slots_[ticket % kMaxPending]; }
  std::optional<Result> take_next();

  const GainsStore store_;
  std::array<Slot, kMaxPending> slots_;
  std::mutex callers_;                         // serialises callers; the worker never takes it
  std::uint64_t next_poll_ = 1;                // the next ticket poll() returns (callers_)
  std::atomic<std::uint64_t> next_ticket_{1};  // the next ticket submit() hands out
  std::atomic<std::uint64_t> done_upto_{1};    // tickets below this are written (or failed)
  std::atomic<std::uint32_t> wake_{0};         // bumped to wake the worker
  std::atomic<bool> stopping_{false};
  std::mutex done_mutex_;  // for wait() only
  std::condition_variable done_cv_;
  std::thread worker_;  // last: starts once the rest is initialised
};

}  // namespace helmtune::agent
