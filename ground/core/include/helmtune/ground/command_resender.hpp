// The station's command-resend protocol. The agent's ack writer may not have matched the
// station's reader when it answers a command; the agent answers a resend (same session,
// command_id and stamp) with its first reply without executing it twice, so a command is sent
// again every resend_period_s until it is acknowledged or resend_for_s have passed since its
// first send. A resent command may be acknowledged more than once: the last remembered_acks
// acknowledged ids are kept so that the view-model hears of each acknowledgement once.
// No DDS and no clock: times are passed in (seconds, one monotonic clock); the command is an
// opaque payload that is handed back unchanged for each resend.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <utility>
#include <vector>

namespace helmtune::ground {

struct CommandResenderConfig {
  double resend_period_s = 0.5;       // between two sends of an unacknowledged command
  double resend_for_s = 5.0;          // after the first send, then the command is given up
  std::size_t remembered_acks = 256;  // acknowledged ids kept to report a repeated ack once
};

// Throws std::invalid_argument naming the field and its value: resend_period_s must be finite
// and > 0, resend_for_s finite and >= 0, remembered_acks >= 1.
void check_config(const CommandResenderConfig& config);

// The last `capacity` acknowledged command ids, oldest forgotten first.
class AcknowledgedIds {
 public:
  explicit AcknowledgedIds(std::size_t capacity);

  // Remembers `command_id`; false (nothing changed) when it is remembered already.
  bool insert(std::uint64_t command_id);
  bool contains(std::uint64_t command_id) const;
  std::size_t size() const { return ids_.size(); }

 private:
  std::size_t capacity_;
  std::deque<std::uint64_t> ids_;
};

template <typename Payload>
class CommandResender {
 public:
  // Throws as check_config() does.
  explicit CommandResender(CommandResenderConfig config = {})
      : config_(checked(config)), acked_(config_.remembered_acks) {}

  // `command_id` was sent for the first time at now_s. A command with the same id that is
  // still outstanding is replaced. A non-finite now_s: sent once, never resent.
  void on_sent(std::uint64_t command_id, Payload payload, double now_s) {
    if (!std::isfinite(now_s)) {
      outstanding_.erase(command_id);
      return;
    }
    outstanding_.insert_or_assign(
        command_id, Entry{std::move(payload), now_s, now_s + config_.resend_period_s});
  }

  // The payloads to send again at now_s, in command_id order; commands first sent more than
  // resend_for_s before now_s are given up (forgotten, not returned). The next resend of each
  // is resend_period_s after now_s. A non-finite now_s returns nothing and changes nothing.
  std::vector<Payload> due(double now_s) {
    std::vector<Payload> resend;
    if (!std::isfinite(now_s)) return resend;
    for (auto it = outstanding_.begin(); it != outstanding_.end();) {
      Entry& e = it->second;
      if (now_s - e.first_sent_s > config_.resend_for_s) {
        given_up_.push_back(it->first);
        it = outstanding_.erase(it);
        continue;
      }
      if (now_s >= e.next_send_s) {
        resend.push_back(e.payload);
        e.next_send_s = now_s + config_.resend_period_s;
      }
      ++it;
    }
    return resend;
  }

  // An acknowledgement of `command_id` (also of one never sent or given up): its resending
  // stops. True when it is the first among the remembered ones, to be passed on; false for a
  // repeat.
  bool on_ack(std::uint64_t command_id) {
    outstanding_.erase(command_id);
    return acked_.insert(command_id);
  }

  // The commands given up without an acknowledgement since the last call, in the order due()
  // gave them up: not delivered (the agent refuses them as expired from then on when
  // resend_for_s is its command age limit).
  std::vector<std::uint64_t> take_given_up() { return std::exchange(given_up_, {}); }
  // The agent's command age limit (its published limits): resending longer is useless, the
  // agent refuses such a command as expired. Ignored unless finite and >= 0.
  void set_resend_for_s(double resend_for_s) {
    if (std::isfinite(resend_for_s) && resend_for_s >= 0.0) config_.resend_for_s = resend_for_s;
  }
  bool outstanding(std::uint64_t command_id) const { return outstanding_.contains(command_id); }
  std::size_t outstanding_count() const { return outstanding_.size(); }
  const CommandResenderConfig& config() const { return config_; }

 private:
  static CommandResenderConfig checked(const CommandResenderConfig& config) {
    check_config(config);
    return config;
  }

  struct Entry {
    Payload payload;
    double first_sent_s = 0.0;
    double next_send_s = 0.0;
  };

  CommandResenderConfig config_;
  std::map<std::uint64_t, Entry> outstanding_;
  std::vector<std::uint64_t> given_up_;
  AcknowledgedIds acked_;
};

}  // namespace helmtune::ground
