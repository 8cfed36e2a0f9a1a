// Several recordings read as one: their messages merged in log-time order, and the messages
// that more than one source recorded (the boat's and the station's copy) found. Internal to
// helmtune_log_core.
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "helmtune/mcap/mcap.hpp"

namespace helmtune::log {

// The state a rotated file restates at its start (helmtune/recording/recorder.hpp): that many
// messages, the first at that log time; nullopt for a file without (a first file, or not
// the recorder's).
struct Restated {
  std::uint64_t messages = 0;
  std::uint64_t log_time_ns = 0;
};
std::optional<Restated> restated_of(const std::vector<mcap::Metadata>& metadata);

struct Input {
  std::filesystem::path path;
  mcap::Reader reader;
  std::string source;          // source_label()
  std::size_t source_index;    // the same for files of the same source
  std::uint64_t first_ns = 0;  // its first and last message (statistics)
  std::uint64_t last_ns = 0;
  std::uint64_t messages = 0;
};

// Opens every file (mcap::Error naming the first that cannot be read).
std::vector<std::unique_ptr<Input>> open_inputs(const std::vector<std::filesystem::path>& paths);

// The log time of the first message of all inputs (0 without messages).
std::uint64_t first_log_time(const std::vector<std::unique_ptr<Input>>& inputs);

class MergedMessages {
 public:
  struct Item {
    std::size_t input;  // index into the inputs
    mcap::Message message;
  };

  // Messages with start_ns <= log_time <= end_ns. With a window, a message whose channel topic
  // and bytes equal those of a message already returned from another source at most
  // `dedupe_window_ns` earlier is dropped; a source's own repeats are all kept. The inputs
  // must outlive this object.
  MergedMessages(const std::vector<std::unique_ptr<Input>>& inputs, std::uint64_t start_ns = 0,
                 std::uint64_t end_ns = std::numeric_limits<std::uint64_t>::max(),
                 std::optional<std::uint64_t> dedupe_window_ns = std::nullopt);

  std::optional<Item> next();
  std::uint64_t duplicates() const { return duplicates_; }
  // State a rotated file restated at its start (helmtune/recording/recorder.hpp) and that
  // is left out because the file before it, of the same source, is among the inputs.
  std::uint64_t restated() const { return restated_; }

 private:
  struct Seen {
    std::uint64_t log_time;
    std::size_t hash;
    std::size_t source;
    std::string topic;
    std::vector<std::uint8_t> data;
  };
  bool duplicate(const Item& item);

  const std::vector<std::unique_ptr<Input>>& inputs_;
  std::vector<mcap::MessageCursor> cursors_;
  std::vector<std::optional<mcap::Message>> heads_;
  std::optional<std::uint64_t> window_ns_;
  std::deque<Seen> seen_;  // returned within the window, oldest first
  std::uint64_t duplicates_ = 0;
  std::vector<Restated> restated_of_;  // per input: still to leave out
  std::uint64_t restated_ = 0;
};

}  // namespace helmtune::log
