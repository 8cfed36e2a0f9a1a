// Replay of a recorded trial (an MCAP file of the agent or of the station) on the live screen.
// ReplayLoader opens the file from its summary (start, end, message count, chunk index) and
// decodes it chunk by chunk into view-model inputs; ReplayIndexer finds the events `n` and `p`
// jump to as they are decoded; ReplayCheckpoints keeps copies of a view-model fed every
// message, so that a seek starts from the nearest earlier copy; ReplayController is the pure
// transport (position in log time, speed, pause, seek targets, next and previous event).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "helmtune/ground/view_model.hpp"

namespace helmtune::mcap {
class Reader;
class MessageCursor;
}  // namespace helmtune::mcap

namespace helmtune::ground {

// A command as recorded, with the station that sent it.
struct RecordedCommand {
  std::string sender;
  CommandOut command;
};

// One recorded message, converted to the view-model's struct. Heartbeats carry nothing the
// view-model takes (std::monostate) but still count as positions. Proposals and limits, ten
// times the size of the others and rare, are held apart: a five-hour recording is 250,000
// messages.
struct ReplayMessage {
  std::uint64_t log_time_ns = 0;
  std::string vehicle;
  std::variant<std::monostate, Telemetry, Identification, std::shared_ptr<const Proposal>,
               ActiveGains, Ack, AgentStatus, AgentEvent, std::shared_ptr<const AgentLimits>,
               RecordedCommand>
      payload;
};

// Gives `m` to the view-model with its log time as the time of receipt.
void feed(ViewModel& vm, const ReplayMessage& m);

// Log time as view-model seconds.
double to_seconds(std::uint64_t ns);

// "HH:MM:SS" of a duration in seconds (hours not wrapped).
std::string duration_text(double seconds);

// Where `n` and `p` land: one or more events of a vehicle in the same agent step (a mode
// change, an experiment starting or changing phase, a new proposal, gains coming into force,
// a command), at the position where the screen shows all of them applied.
struct ReplayMark {
  std::uint64_t event_ns = 0;  // log time of the first event
  std::uint64_t land_ns = 0;   // log time of the last message of its step
  std::string vehicle;
  std::string text;  // "mode SELF_OSCILLATION -> HEADING_HOLD; experiment 3 CONVERGED"
};

// Finds the marks in messages given in log-time order. The agent publishes a step as acks,
// events, telemetry, identification, proposals, gains, and the mode a command changes shows
// in the next step's telemetry: the events of a step are one mark, which takes in the next
// step's telemetry when that changes the mode and ends before the telemetry after (or
// kMaxSpanNs after its first event). Landing there, the identification that ends an
// experiment is on the screen with the telemetry whose mode says so.
class ReplayIndexer {
 public:
  static constexpr std::uint64_t kMaxSpanNs = 500'000'000;

  // The next message; marks that are complete are appended to `out`.
  void add(const ReplayMessage& m, std::vector<ReplayMark>& out);
  // The end of the messages: the marks still open are appended to `out`.
  void finish(std::vector<ReplayMark>& out);
  // Vehicles seen so far.
  std::size_t vehicles() const { return seen_.size(); }

 private:
  struct Seen {  // what a vehicle's previous messages said
    std::optional<Mode> mode;
    std::optional<std::pair<std::uint32_t, Phase>> experiment;
    std::set<std::uint32_t> proposals;
    std::optional<std::uint32_t> gains_source;
  };
  struct Open {
    ReplayMark mark;
    int telemetry = 0;  // of its vehicle, taken in
  };
  std::vector<std::string> events(const ReplayMessage& m);
  void close(Open& open, std::vector<ReplayMark>& out) const;

  std::map<std::string, Seen> seen_;
  std::map<std::string, Open> open_;                          // by vehicle
  std::set<std::pair<std::string, std::uint64_t>> commands_;  // (sender, command_id) seen
  std::uint64_t last_ns_ = 0;                                 // of the previous message
};

// All the marks of `messages` (log-time order), by landing time.
std::vector<ReplayMark> find_marks(const std::vector<ReplayMessage>& messages);

// Decodes a recording progressively. The constructor reads only the summary (a file that was
// not closed has none: the reader then scans it whole, and warnings() says so); each
// load_chunk() decodes about one chunk more, in log-time order.
class ReplayLoader {
 public:
  // Throws std::runtime_error naming the path when it cannot be read or is not MCAP.
  explicit ReplayLoader(const std::filesystem::path& path);
  ~ReplayLoader();
  ReplayLoader(ReplayLoader&&) noexcept;
  ReplayLoader& operator=(ReplayLoader&&) noexcept;

  // From the summary's statistics (or the scan's): of every recorded message.
  std::uint64_t start_ns() const { return start_ns_; }
  std::uint64_t end_ns() const { return end_ns_; }
  std::uint64_t message_count() const { return message_count_; }
  std::size_t chunk_count() const { return chunk_count_; }
  // Whether the summary was there (false: the file was not closed, and was scanned).
  bool indexed() const { return indexed_; }

  // Decodes the messages of the next chunk; false once everything is decoded.
  bool load_chunk();
  bool done() const { return done_; }
  std::size_t chunks_read() const;

  // Decoded so far, in log-time order; grows with load_chunk().
  const std::vector<ReplayMessage>& messages() const { return messages_; }
  // Found so far, in the order they were completed (landing times ascending per vehicle).
  const std::vector<ReplayMark>& marks() const { return marks_; }
  std::size_t vehicles() const { return indexer_.vehicles(); }
  // The reader's warnings and messages that did not decode, so far; the count of those
  // skipped is added once everything is decoded.
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  void take_warnings();
  struct Decoder;

  std::unique_ptr<mcap::Reader> reader_;
  std::unique_ptr<Decoder> decoder_;
  std::unique_ptr<mcap::MessageCursor> cursor_;
  std::map<std::uint16_t, std::string> topics_;  // by channel id
  std::uint64_t start_ns_ = 0, end_ns_ = 0, message_count_ = 0;
  std::size_t chunk_count_ = 0;
  bool indexed_ = false;
  bool done_ = false;
  std::size_t skipped_ = 0;
  std::size_t reader_warnings_ = 0;  // of reader_->warnings() already taken
  std::vector<ReplayMessage> messages_;
  ReplayIndexer indexer_;
  std::vector<ReplayMark> marks_;
  std::vector<std::string> warnings_;
};

struct ReplayFile {
  std::vector<ReplayMessage> messages;  // log-time order
  std::vector<std::string> warnings;    // the reader's, and messages that did not decode
};

// Reads and decodes the whole of `path`; throws std::runtime_error naming the path when it is
// not MCAP.
ReplayFile load_replay(const std::filesystem::path& path);

// Copies of a view-model fed every message in order, one every `interval_s` of log time: a
// seek restores the nearest copy at or before its position and feeds on from there.
class ReplayCheckpoints {
 public:
  struct Checkpoint {
    std::size_t fed = 0;  // messages [0, fed) given to it
    ViewModel vm;
  };

  // `initial`: the view-model before the first message (the replay's opening events given).
  // Throws std::invalid_argument unless interval_s > 0.
  ReplayCheckpoints(ViewModel initial, double interval_s);

  // Feeds messages[fed(), messages.size()) to the builder, copying it whenever the log time
  // has moved interval_s past the last copy.
  void feed(const std::vector<ReplayMessage>& messages);
  std::size_t fed() const { return fed_; }
  std::size_t size() const { return checkpoints_.size(); }

  // The copy with the most messages fed, at most `due` (the first one, with none, at worst).
  const Checkpoint& before(std::size_t due) const;

 private:
  double interval_ns_;
  ViewModel builder_;
  std::size_t fed_ = 0;
  std::optional<std::uint64_t> last_copy_ns_;  // log time of the last copy's last message
  std::vector<Checkpoint> checkpoints_;        // by fed
};

class ReplayController {
 public:
  static constexpr int kMinSpeedExponent = -2;  // 0.25x
  static constexpr int kMaxSpeedExponent = 6;   // 64x

  // A recording spanning [start_ns, end_ns] of which nothing is decoded yet: the position
  // stays within what has been (append()) until loading_done(). Starts at start_ns, playing
  // at 1x.
  ReplayController(std::uint64_t start_ns, std::uint64_t end_ns);
  // A recording decoded whole: its messages' log times (ascending) and marks.
  explicit ReplayController(std::vector<std::uint64_t> times, std::vector<ReplayMark> marks = {});

  // Loading: the next decoded message's log time (not earlier than the previous one), a mark
  // found, and the end of loading.
  void append(std::uint64_t log_time_ns);
  // The trial's own time at a log time: a telemetry's loop_time_s (of one vehicle), in log
  // order. The replay plays, seeks and shows its timeline in trial time, so a trial the
  // agent ran at --speed 10 replays at its own pace; without any, in log time. A loop time
  // that goes back (the agent restarted) continues from the previous one.
  void add_trial_time(std::uint64_t log_time_ns, double loop_time_s);
  // Trial seconds at a log time (interpolated between the anchors, log time's pace beyond);
  // and the log time at a trial second.
  double trial_s(std::uint64_t log_time_ns) const;
  std::uint64_t log_ns(double trial_s) const;
  void add_mark(ReplayMark mark);
  void loading_done();
  bool loading() const { return loading_; }

  std::uint64_t start_ns() const { return start_ns_; }
  std::uint64_t end_ns() const { return end_ns_; }
  std::uint64_t position_ns() const { return position_ns_; }
  // The furthest the position may go now: the end, or while loading the last message decoded.
  std::uint64_t limit_ns() const;
  double speed() const;
  bool paused() const { return paused_; }
  bool at_end() const { return !loading_ && position_ns_ >= end_ns_; }

  void toggle_pause();
  void faster();  // doubles the speed, up to 64x
  void slower();  // halves it, down to 0.25x
  // Moves the clock by `wall_s` of real time at the speed (in trial time) unless paused;
  // stops (paused) at the end; waits at the limit while loading.
  void advance(double wall_s);
  // Paused: to the next message (at least one more is due). Playing: one trial second on.
  void step();
  // By `seconds` of trial time (negative: back), within [start, limit].
  void seek_by(double seconds);
  void seek_to(std::uint64_t ns);
  // To the first mark landing after the position / the last landing before it: that mark,
  // or nullopt (not moved) when there is none (so far).
  std::optional<ReplayMark> next_mark();
  std::optional<ReplayMark> previous_mark();
  const std::vector<ReplayMark>& marks() const { return marks_; }  // by landing time

  // Messages due at the position: those with log time <= position.
  std::size_t due() const;
  std::size_t loaded() const { return times_.size(); }

  // "REPLAY 00:03:12 / 00:10:00  x4  PAUSED  [#####.....]" fitted to `width` columns; trial
  // times from the first message. While loading: "LOADING 37%" and the bar blank past the part
  // decoded. `label` (the event jumped to) goes before the bar, cut to leave it 10 columns.
  std::string timeline(int width, const std::string& label = {}) const;

 private:
  std::vector<std::uint64_t> times_;
  struct TrialAnchor {
    std::uint64_t log_ns;
    double trial_s;  // continuous: restarts of the loop time are stitched on
  };
  std::vector<TrialAnchor> anchors_;  // ascending in both
  double last_loop_s_ = 0.0;          // the last loop time given, as given
  std::vector<ReplayMark> marks_;
  std::uint64_t start_ns_ = 0, end_ns_ = 0, position_ns_ = 0;
  int speed_exponent_ = 0;
  bool paused_ = false;
  bool loading_ = false;
};

}  // namespace helmtune::ground
