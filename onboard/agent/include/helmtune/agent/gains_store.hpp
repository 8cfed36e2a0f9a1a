// Approved gains on disk. Written atomically (write a temporary file, fsync, rename, fsync
// the directory) so that a restart comes back on the last approved gains and never on half
// a file. A file that does not parse is reported and ignored (the configured gains are used).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "helmtune/design.hpp"
#include "helmtune/yaw_model.hpp"

namespace helmtune::agent {

struct StoredGains {
  HeadingGains gains;
  YawModel model;                       // the identified model they were designed from
  std::uint32_t proposal_id = 0;
  std::uint32_t experiment_id = 0;
  std::string approved_by;              // command sender
  std::int64_t approved_unix_ms = 0;
};

class GainsStore {
 public:
  explicit GainsStore(std::string directory);  // creates it if missing

  // Throws std::runtime_error naming the path and the errno text; the previous file stays.
  void save(const StoredGains& g) const;
  // nullopt when there is no file; `error` (if non-null) explains a file that was rejected.
  std::optional<StoredGains> load(std::string* error = nullptr) const;
  std::string path() const;

 private:
  std::string dir_;
};

}  // namespace helmtune::agent
