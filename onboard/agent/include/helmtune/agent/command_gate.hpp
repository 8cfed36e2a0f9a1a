// The command gate: what the agent decides about a command before the supervisor executes
// it. Exactly-once execution per (sender, session, command_id), the age limit, and ground
// contact. Pure: no DDS, no clock; `now_s` is the agent's monotonic time in seconds.
//
// Rules, per session (sender, session):
//   * Every command_id it answered is remembered with its reply and a digest of its content.
//     A repeat is answered with the same reply and not executed again, however many other
//     commands have passed; the same id with different content is rejected ("command_id N
//     reused with different content").
//   * At most `max_replies_per_session` replies are remembered; beyond that the oldest are
//     forgotten, and an id at or below the highest seen that is no longer remembered is
//     refused as expired (never executed twice).
//   * Age. stamp_ns is on the sender's own monotonic clock, so the gate estimates the clock
//     offset as the minimum over the session's commands and heartbeats of (received - sent):
//     the least-delayed sample. A command whose age (received - sent - offset) exceeds
//     `max_age_s` is EXPIRED and not executed: DDS delivers late after a link outage, and
//     the sender's intent may be stale by then. No synchronised host clocks are assumed. The
//     first sample of a session sets the offset, so it is never judged late. (A sender clock
//     drifting slow by d ppm adds d * 1e-6 of apparent age per second of session.)
//   * A command admitted for execution is "in progress" until complete(); a repeat meanwhile
//     gets no reply and is not executed.
//   * At most `max_sessions` sessions are tracked; a new one evicts the least recently heard
//     (counted). The highest command_id of an evicted session is kept in a bounded list, so
//     that if the session comes back its old commands are refused as expired, not re-executed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>

#include "helmtune/agent/command.hpp"

namespace helmtune::agent {

struct CommandGateConfig {
  double max_age_s = 3.0;  // SafetyConfig::command_max_age_s
  std::size_t max_sessions = 64;
  std::size_t max_replies_per_session = 256;
  std::size_t evicted_sessions_kept = 4096;  // highest ids of evicted sessions
};

struct CommandCounters {
  std::uint64_t received = 0;  // command samples, repeats included
  std::uint64_t rejected = 0;  // executed and refused, or content conflicts
  std::uint64_t expired = 0;
  std::uint64_t duplicate = 0;  // repeats answered again (or in progress), not executed
  std::uint64_t dropped = 0;    // lost in the transport before the gate saw them
  std::uint64_t heartbeats = 0;
  std::uint64_t evicted = 0;  // sessions forgotten to make room
};

class CommandGate {
 public:
  enum class Admission {
    kExecute,     // new: execute it, then complete()
    kRepeat,      // answered before: send `reply` again
    kInProgress,  // being executed: no reply yet
    kExpired,     // too old, or forgotten: send `reply` (EXPIRED)
    kConflict,    // command_id reused with different content: send `reply` (REJECTED)
  };
  struct Gate {
    Admission admission = Admission::kExecute;
    CommandReply reply;  // valid for kRepeat, kExpired, kConflict
  };

  // Throws std::invalid_argument for a max_age_s that is not positive and finite, or a zero
  // bound.
  explicit CommandGate(CommandGateConfig config = {});

  Gate admit(const CommandRequest& c, double now_s);
  // The reply to a command admitted with kExecute, possibly steps later. Ignored if the
  // session or the id has been forgotten meanwhile.
  void complete(const CommandRequest& c, const CommandReply& reply, double now_s);
  void heartbeat(const std::string& sender, std::uint64_t session, std::int64_t stamp_ns,
                 double now_s);
  // Commands the transport dropped before the gate saw them.
  void count_dropped(std::uint64_t n) { counters_.dropped += n; }
  // A command refused before the gate (malformed: no sender, session 0, unknown kind).
  void count_malformed() {
    ++counters_.received;
    ++counters_.rejected;
  }

  // Seconds since any command or heartbeat was heard; infinite if never.
  double since_contact_s(double now_s) const;
  std::size_t senders_tracked() const { return sessions_.size(); }
  // Sessions heard within the last `window_s`.
  std::size_t senders_heard_within(double window_s, double now_s) const;
  const CommandCounters& counters() const { return counters_; }
  const CommandGateConfig& config() const { return config_; }

 private:
  struct Entry {
    std::uint64_t digest = 0;
    bool in_progress = true;
    CommandReply reply;
  };
  struct Session {
    double last_heard_s = 0.0;
    std::optional<double> offset_s;  // min over samples of (received - sent)
    std::uint64_t highest_id = 0;
    std::map<std::uint64_t, Entry> entries;  // remembered replies by command_id
    std::deque<std::uint64_t> order;         // ids in the order they were admitted
  };
  using Key = std::pair<std::string, std::uint64_t>;

  Session& hear(const std::string& sender, std::uint64_t session, std::int64_t stamp_ns,
                double now_s);
  void evict_least_recent();
  void remember(Session& s, std::uint64_t id, Entry entry);

  CommandGateConfig config_;
  std::map<Key, Session> sessions_;
  // Highest command_id of evicted sessions, by a hash of their key; oldest first in order.
  std::unordered_map<std::uint64_t, std::uint64_t> evicted_highest_;
  std::deque<std::uint64_t> evicted_order_;
  double last_contact_s_ = 0.0;
  bool contact_ = false;
  CommandCounters counters_;
};

}  // namespace helmtune::agent
