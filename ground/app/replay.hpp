// Replay of a recorded trial (an MCAP file of the agent or of the station) on the live screen.
// load_replay() decodes the file into view-model inputs; ReplayController is the pure
// transport (position in log time, speed, pause, seek targets, next mode change or experiment
// start); the front end feeds the view-model every message up to the position.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <variant>
#include <vector>

#include "helmtune/ground/view_model.hpp"

namespace helmtune::ground {

// A command as recorded, with the station that sent it.
struct RecordedCommand {
  std::string sender;
  CommandOut command;
};

// One recorded message, converted to the view-model's struct. Heartbeats carry nothing the
// view-model takes (std::monostate) but still count as positions.
struct ReplayMessage {
  std::uint64_t log_time_ns = 0;
  std::string vehicle;
  std::variant<std::monostate, Telemetry, Identification, Proposal, ActiveGains, Ack, AgentStatus,
               AgentEvent, AgentLimits, RecordedCommand>
      payload;
};

struct ReplayFile {
  std::vector<ReplayMessage> messages;  // log-time order
  std::vector<std::string> warnings;    // the reader's, and messages that did not decode
};

// Reads and decodes `path`; throws std::runtime_error naming the path when it is not MCAP.
ReplayFile load_replay(const std::filesystem::path& path);

// Gives `m` to the view-model with its log time as the time of receipt.
void feed(ViewModel& vm, const ReplayMessage& m);

// Log time as view-model seconds.
double to_seconds(std::uint64_t ns);

// A message's place on the timeline; `mark`: a vehicle's mode changes or an experiment starts.
struct ReplayIndexEntry {
  std::uint64_t log_time_ns = 0;
  bool mark = false;
};

// The index of `messages`: a mark at each telemetry whose mode differs from that vehicle's
// previous one, and at each identification of a new experiment (or one collecting again);
// an experiment's start whose vehicle's next telemetry changes mode is one mark, there.
std::vector<ReplayIndexEntry> build_index(const std::vector<ReplayMessage>& messages);

class ReplayController {
 public:
  static constexpr int kMinSpeedExponent = -2;  // 0.25x
  static constexpr int kMaxSpeedExponent = 6;   // 64x

  // `index` in log-time order. Starts at the first message, playing at 1x.
  explicit ReplayController(std::vector<ReplayIndexEntry> index);

  std::uint64_t start_ns() const { return start_ns_; }
  std::uint64_t end_ns() const { return end_ns_; }
  std::uint64_t position_ns() const { return position_ns_; }
  double speed() const;
  bool paused() const { return paused_; }
  bool at_end() const { return position_ns_ >= end_ns_; }

  void toggle_pause();
  void faster();  // doubles the speed, up to 64x
  void slower();  // halves it, down to 0.25x
  // Moves the clock by `wall_s` of real time at the speed unless paused; stops (paused) at
  // the end.
  void advance(double wall_s);
  // Paused: to the next message (at least one more is due). Playing: one second on.
  void step();
  // By `seconds` (negative: back), within [start, end].
  void seek_by(double seconds);
  void seek_to(std::uint64_t ns);
  // To the first mark after the position; false (not moved) when there is none.
  bool next_mark();

  // Messages due at the position: the index entries with log time <= position.
  std::size_t due() const;

  // "REPLAY 00:03:12 / 00:10:00  x4  PAUSED  [#####.....]" fitted to `width` columns; times
  // from the first message.
  std::string timeline(int width) const;

 private:
  std::vector<ReplayIndexEntry> index_;
  std::uint64_t start_ns_ = 0, end_ns_ = 0, position_ns_ = 0;
  int speed_exponent_ = 0;
  bool paused_ = false;
};

// "HH:MM:SS" of a duration in seconds (hours not wrapped).
std::string duration_text(double seconds);

}  // namespace helmtune::ground
