#include "replay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <type_traits>

#include "dds_adapter.hpp"
#include "helmtune/mcap/mcap.hpp"
#include "helmtune/transport/cdr.hpp"
#include "helmtune/transport/topics.hpp"

namespace helmtune::ground {
namespace {

namespace topic = transport::topic;

template <typename T>
bool decode(const mcap::Message& raw, ReplayMessage& out) {
  T m;
  if (!transport::from_cdr(raw.data.data(), raw.data.size(), m)) return false;
  out.vehicle = m.vehicle_id();
  if constexpr (std::is_same_v<T, msg::Command>) {
    out.payload = RecordedCommand{m.sender(), from_msg(m)};
  } else if constexpr (!std::is_same_v<T, msg::Heartbeat>) {
    out.payload = from_msg(m);
  }
  return true;
}

bool decode(std::string_view topic_name, const mcap::Message& raw, ReplayMessage& out) {
  if (topic_name == topic::kTelemetry) return decode<msg::Telemetry>(raw, out);
  if (topic_name == topic::kIdentification) return decode<msg::IdentificationStatus>(raw, out);
  if (topic_name == topic::kProposal) return decode<msg::GainsProposal>(raw, out);
  if (topic_name == topic::kActiveGains) return decode<msg::ActiveGains>(raw, out);
  if (topic_name == topic::kCommandAck) return decode<msg::CommandAck>(raw, out);
  if (topic_name == topic::kAgentStatus) return decode<msg::AgentStatus>(raw, out);
  if (topic_name == topic::kCommand) return decode<msg::Command>(raw, out);
  if (topic_name == topic::kHeartbeat) return decode<msg::Heartbeat>(raw, out);
  if (topic_name == topic::kEvent) return decode<msg::AgentEvent>(raw, out);
  if (topic_name == topic::kAgentLimits) return decode<msg::AgentLimits>(raw, out);
  return false;
}

struct Feeder {
  ViewModel& vm;
  const std::string& vehicle;
  double now_s;
  void operator()(std::monostate /*heartbeat*/) const {}
  void operator()(const RecordedCommand& c) const {
    vm.on_recorded_command(vehicle, c.sender, c.command, now_s);
  }
  void operator()(const Telemetry& t) const { vm.on_telemetry(vehicle, t, now_s); }
  void operator()(const Identification& s) const { vm.on_identification(vehicle, s, now_s); }
  void operator()(const Proposal& p) const { vm.on_proposal(vehicle, p, now_s); }
  void operator()(const ActiveGains& g) const { vm.on_active_gains(vehicle, g, now_s); }
  void operator()(const Ack& a) const { vm.on_ack(vehicle, a, now_s); }
  void operator()(const AgentStatus& s) const { vm.on_status(vehicle, s, now_s); }
  void operator()(const AgentEvent& e) const { vm.on_agent_event(vehicle, e, now_s); }
  void operator()(const AgentLimits& l) const { vm.on_limits(vehicle, l, now_s); }
};

}  // namespace

ReplayFile load_replay(const std::filesystem::path& path) {
  mcap::Reader reader;
  try {
    reader.open(path);
  } catch (const mcap::Error& e) {
    throw std::runtime_error(e.what());
  }
  ReplayFile file;
  std::size_t skipped = 0;
  const auto& channels = reader.channels();
  auto cursor = reader.messages();
  for (std::optional<mcap::Message> raw = cursor.next(); raw; raw = cursor.next()) {
    const auto channel = channels.find(raw->channel_id);
    // An experiment's record is for helmtune-log identify; the screen has nothing to show.
    if (channel != channels.end() && channel->second.topic == topic::kExperimentData) continue;
    ReplayMessage m;
    m.log_time_ns = raw->log_time;
    if (channel == channels.end() || !decode(channel->second.topic, *raw, m)) {
      ++skipped;
      continue;
    }
    file.messages.push_back(std::move(m));
  }
  for (const mcap::Warning& w : reader.warnings()) file.warnings.push_back(w.text);
  if (skipped > 0) {
    file.warnings.push_back(std::to_string(skipped) +
                            " messages not decoded (unknown topic or bad CDR)");
  }
  return file;
}

double to_seconds(std::uint64_t ns) { return static_cast<double>(ns) * 1e-9; }

void feed(ViewModel& vm, const ReplayMessage& m) {
  std::visit(Feeder{vm, m.vehicle, to_seconds(m.log_time_ns)}, m.payload);
}

std::vector<ReplayIndexEntry> build_index(const std::vector<ReplayMessage>& messages) {
  std::vector<ReplayIndexEntry> index;
  index.reserve(messages.size());
  std::map<std::string, Mode> modes;
  std::map<std::string, std::pair<std::uint32_t, Phase>> experiments;
  for (const ReplayMessage& m : messages) {
    ReplayIndexEntry e{m.log_time_ns, false};
    if (const auto* t = std::get_if<Telemetry>(&m.payload)) {
      const auto it = modes.find(m.vehicle);
      e.mark = it != modes.end() && it->second != t->mode;
      modes[m.vehicle] = t->mode;
    } else if (const auto* s = std::get_if<Identification>(&m.payload)) {
      const auto it = experiments.find(m.vehicle);
      const bool collecting = s->phase == Phase::kCollecting;
      if (it == experiments.end()) {
        e.mark = collecting;
      } else {
        e.mark = collecting &&
                 (it->second.first != s->experiment_id || it->second.second != Phase::kCollecting);
      }
      experiments[m.vehicle] = {s->experiment_id, s->phase};
    }
    index.push_back(e);
  }
  // One step of the agent publishes an experiment's start, then the telemetry of its new
  // mode: when that vehicle's next telemetry is a mode change, the two marks are one, at the
  // telemetry, where the screen shows both.
  std::map<std::string, std::size_t> start_mark;  // vehicle -> its experiment-start mark
  for (std::size_t i = 0; i < messages.size(); ++i) {
    const ReplayMessage& m = messages[i];
    if (std::holds_alternative<Identification>(m.payload)) {
      if (index[i].mark) start_mark[m.vehicle] = i;
    } else if (std::holds_alternative<Telemetry>(m.payload)) {
      const auto it = start_mark.find(m.vehicle);
      if (it == start_mark.end()) continue;
      if (index[i].mark) index[it->second].mark = false;
      start_mark.erase(it);
    }
  }
  return index;
}

ReplayController::ReplayController(std::vector<ReplayIndexEntry> index) : index_(std::move(index)) {
  if (!index_.empty()) {
    start_ns_ = index_.front().log_time_ns;
    end_ns_ = std::max(start_ns_, index_.back().log_time_ns);
  }
  position_ns_ = start_ns_;
}

double ReplayController::speed() const { return std::ldexp(1.0, speed_exponent_); }

void ReplayController::toggle_pause() {
  if (paused_ && at_end()) seek_to(start_ns_);  // play again from the start
  paused_ = !paused_;
}

void ReplayController::faster() {
  speed_exponent_ = std::min(speed_exponent_ + 1, kMaxSpeedExponent);
}

void ReplayController::slower() {
  speed_exponent_ = std::max(speed_exponent_ - 1, kMinSpeedExponent);
}

void ReplayController::advance(double wall_s) {
  if (paused_ || wall_s <= 0.0) return;
  seek_by(wall_s * speed());
  if (at_end()) paused_ = true;
}

void ReplayController::step() {
  if (!paused_) {
    seek_by(1.0);
    return;
  }
  const std::size_t next = due();
  if (next < index_.size()) position_ns_ = index_[next].log_time_ns;
}

void ReplayController::seek_by(double seconds) {
  const double span = static_cast<double>(end_ns_ - start_ns_);
  const double at = static_cast<double>(position_ns_ - start_ns_) + seconds * 1e9;
  if (at <= 0.0) {
    position_ns_ = start_ns_;
  } else if (at >= span) {
    position_ns_ = end_ns_;
  } else {
    position_ns_ = start_ns_ + static_cast<std::uint64_t>(at);
  }
}

void ReplayController::seek_to(std::uint64_t ns) {
  position_ns_ = std::clamp(ns, start_ns_, end_ns_);
}

bool ReplayController::next_mark() {
  const auto it = std::find_if(index_.begin(), index_.end(), [&](const ReplayIndexEntry& e) {
    return e.mark && e.log_time_ns > position_ns_;
  });
  if (it == index_.end()) return false;
  position_ns_ = it->log_time_ns;
  return true;
}

std::size_t ReplayController::due() const {
  const auto it = std::upper_bound(
      index_.begin(), index_.end(), position_ns_,
      [](std::uint64_t t, const ReplayIndexEntry& e) { return t < e.log_time_ns; });
  return static_cast<std::size_t>(it - index_.begin());
}

std::string duration_text(double seconds) {
  const long total = static_cast<long>(std::floor(std::max(seconds, 0.0)));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld:%02ld", total / 3600, total / 60 % 60, total % 60);
  return buf;
}

std::string ReplayController::timeline(int width) const {
  const double at = to_seconds(position_ns_ - start_ns_);
  const double span = to_seconds(end_ns_ - start_ns_);
  char speed_text[16];
  std::snprintf(speed_text, sizeof speed_text, "x%g", speed());
  std::string text = "REPLAY " + duration_text(at) + " / " + duration_text(span) + "  " +
                     speed_text +
                     (at_end()  ? "  END"
                      : paused_ ? "  PAUSED"
                                : "");
  const int bar = width - static_cast<int>(text.size()) - 4;
  if (bar >= 10) {
    const double fraction = span > 0.0 ? at / span : 1.0;
    const auto filled = static_cast<std::size_t>(std::lround(fraction * bar));
    text += "  [" + std::string(filled, '#') +
            std::string(static_cast<std::size_t>(bar) - filled, '.') + "]";
  }
  if (width >= 0 && text.size() > static_cast<std::size_t>(width)) {
    text.resize(static_cast<std::size_t>(width));
  }
  return text;
}

}  // namespace helmtune::ground
