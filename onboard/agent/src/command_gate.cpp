#include "helmtune/agent/command_gate.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace helmtune::agent {
namespace {

std::uint64_t key_hash(const std::string& sender, std::uint64_t session) {
  return std::hash<std::string>{}(sender) ^ (session * 0x9e3779b97f4a7c15ull);
}

std::string seconds(double s) {
  std::ostringstream out;
  out.precision(3);
  out << s << " s";
  return out.str();
}

}  // namespace

CommandGate::CommandGate(CommandGateConfig config) : config_(config) {
  if (!std::isfinite(config_.max_age_s) || config_.max_age_s <= 0.0) {
    std::ostringstream s;
    s << "command gate: max_age_s must be > 0, got " << config_.max_age_s;
    throw std::invalid_argument(s.str());
  }
  if (config_.max_sessions == 0 || config_.max_replies_per_session == 0) {
    throw std::invalid_argument(
        "command gate: max_sessions and max_replies_per_session must be > 0");
  }
}

CommandGate::Session& CommandGate::hear(const std::string& sender, std::uint64_t session,
                                        std::int64_t stamp_ns, double now_s) {
  last_contact_s_ = contact_ ? std::max(last_contact_s_, now_s) : now_s;
  contact_ = true;
  const Key key(sender, session);
  auto it = sessions_.find(key);
  if (it == sessions_.end()) {
    if (sessions_.size() >= config_.max_sessions) evict_least_recent();
    it = sessions_.emplace(key, Session{}).first;
    if (auto old = evicted_highest_.find(key_hash(sender, session));
        old != evicted_highest_.end()) {
      it->second.highest_id = old->second;
    }
  }
  Session& s = it->second;
  s.last_heard_s = now_s;
  const double delay_s = now_s - static_cast<double>(stamp_ns) * 1e-9;
  s.offset_s = s.offset_s ? std::min(*s.offset_s, delay_s) : delay_s;
  return s;
}

void CommandGate::evict_least_recent() {
  auto oldest = std::min_element(
      sessions_.begin(), sessions_.end(),
      [](const auto& a, const auto& b) { return a.second.last_heard_s < b.second.last_heard_s; });
  if (oldest == sessions_.end()) return;
  if (oldest->second.highest_id > 0) {
    const std::uint64_t h = key_hash(oldest->first.first, oldest->first.second);
    if (evicted_highest_.emplace(h, oldest->second.highest_id).second) {
      evicted_order_.push_back(h);
    } else {
      evicted_highest_[h] = std::max(evicted_highest_[h], oldest->second.highest_id);
    }
    while (evicted_order_.size() > config_.evicted_sessions_kept) {
      evicted_highest_.erase(evicted_order_.front());
      evicted_order_.pop_front();
    }
  }
  sessions_.erase(oldest);
  ++counters_.evicted;
}

void CommandGate::remember(Session& s, std::uint64_t id, Entry entry) {
  s.entries[id] = std::move(entry);
  s.order.push_back(id);
  s.highest_id = std::max(s.highest_id, id);
  while (s.order.size() > config_.max_replies_per_session) {
    s.entries.erase(s.order.front());
    s.order.pop_front();
  }
}

CommandGate::Gate CommandGate::admit(const CommandRequest& c, double now_s) {
  ++counters_.received;
  Session& s = hear(c.sender, c.session, c.stamp_ns, now_s);
  const std::uint64_t digest = content_digest(c);

  if (auto it = s.entries.find(c.command_id); it != s.entries.end()) {
    const Entry& e = it->second;
    if (e.digest != digest) {
      ++counters_.rejected;
      return {Admission::kConflict, reply_to(c, CommandResult::kRejected,
                                             "command_id " + std::to_string(c.command_id) +
                                                 " reused with different content")};
    }
    ++counters_.duplicate;
    if (e.in_progress) return {Admission::kInProgress, {}};
    CommandReply again = e.reply;
    return {Admission::kRepeat, std::move(again)};
  }

  if (c.command_id <= s.highest_id) {
    ++counters_.expired;
    return {Admission::kExpired,
            reply_to(c, CommandResult::kExpired,
                     "command_id " + std::to_string(c.command_id) +
                         " is older than the commands this agent still remembers of the "
                         "session (highest " +
                         std::to_string(s.highest_id) + ")")};
  }

  const double age_s = now_s - static_cast<double>(c.stamp_ns) * 1e-9 - *s.offset_s;
  if (age_s > config_.max_age_s) {
    ++counters_.expired;
    CommandReply r = reply_to(c, CommandResult::kExpired,
                              "command is " + seconds(age_s) + " old, beyond the limit of " +
                                  seconds(config_.max_age_s) + ": not executed");
    remember(s, c.command_id, {digest, false, r});
    return {Admission::kExpired, std::move(r)};
  }

  remember(s, c.command_id, {digest, true, {}});
  return {Admission::kExecute, {}};
}

void CommandGate::complete(const CommandRequest& c, const CommandReply& reply, double now_s) {
  if (reply.result == CommandResult::kRejected) ++counters_.rejected;
  if (reply.result == CommandResult::kExpired) ++counters_.expired;
  auto it = sessions_.find(Key(c.sender, c.session));
  if (it == sessions_.end()) return;
  it->second.last_heard_s = std::max(it->second.last_heard_s, now_s);
  auto e = it->second.entries.find(c.command_id);
  if (e == it->second.entries.end()) return;
  e->second.in_progress = false;
  e->second.reply = reply;
}

void CommandGate::heartbeat(const std::string& sender, std::uint64_t session, std::int64_t stamp_ns,
                            double now_s) {
  ++counters_.heartbeats;
  hear(sender, session, stamp_ns, now_s);
}

double CommandGate::since_contact_s(double now_s) const {
  return contact_ ? now_s - last_contact_s_ : std::numeric_limits<double>::infinity();
}

std::size_t CommandGate::senders_heard_within(double window_s, double now_s) const {
  return static_cast<std::size_t>(
      std::count_if(sessions_.begin(), sessions_.end(),
                    [&](const auto& s) { return now_s - s.second.last_heard_s <= window_s; }));
}

}  // namespace helmtune::agent
