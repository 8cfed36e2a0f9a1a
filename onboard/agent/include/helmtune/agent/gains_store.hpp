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
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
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

}  // namespace helmtune::agent
