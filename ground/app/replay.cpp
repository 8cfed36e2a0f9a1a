#include "replay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <numbers>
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
bool decode(const mcap::Message& raw, T& m, ReplayMessage& out) {
  if (!transport::from_cdr(raw.data.data(), raw.data.size(), m)) return false;
  out.vehicle = m.vehicle_id();
  if constexpr (std::is_same_v<T, msg::Command>) {
    out.payload = RecordedCommand{m.sender(), from_msg(m)};
  } else if constexpr (std::is_same_v<T, msg::GainsProposal>) {
    out.payload = std::make_shared<const Proposal>(from_msg(m));
  } else if constexpr (std::is_same_v<T, msg::AgentLimits>) {
    out.payload = std::make_shared<const AgentLimits>(from_msg(m));
  } else if constexpr (!std::is_same_v<T, msg::Heartbeat>) {
    out.payload = from_msg(m);
  }
  return true;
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
  void operator()(const std::shared_ptr<const Proposal>& p) const {
    vm.on_proposal(vehicle, *p, now_s);
  }
  void operator()(const ActiveGains& g) const { vm.on_active_gains(vehicle, g, now_s); }
  void operator()(const Ack& a) const { vm.on_ack(vehicle, a, now_s); }
  void operator()(const AgentStatus& s) const { vm.on_status(vehicle, s, now_s); }
  void operator()(const AgentEvent& e) const { vm.on_agent_event(vehicle, e, now_s); }
  void operator()(const std::shared_ptr<const AgentLimits>& l) const {
    vm.on_limits(vehicle, *l, now_s);
  }
};

std::string degrees(double rad) {
  char buf[32];
  std::snprintf(buf, sizeof buf, " %.1f deg", rad * 180.0 / std::numbers::pi);
  return buf;
}

// "someone sent APPROVE_PROPOSAL 7 (#3)", as the view-model's event log has it.
std::string command_text(const RecordedCommand& c) {
  std::string detail;
  switch (c.command.kind) {
    case CommandKind::kSetHeading:
      detail = degrees(c.command.heading_rad);
      break;
    case CommandKind::kManualRudder:
      detail = degrees(c.command.rudder_rad);
      break;
    case CommandKind::kApprove:
    case CommandKind::kReject:
    case CommandKind::kChooseModel:
      detail = " " + std::to_string(c.command.proposal_id);
      break;
    default:
      break;
  }
  return c.sender + " sent " + to_string(c.command.kind) + detail + " (#" +
         std::to_string(c.command.command_id) + ")";
}

}  // namespace

double to_seconds(std::uint64_t ns) { return static_cast<double>(ns) * 1e-9; }

void feed(ViewModel& vm, const ReplayMessage& m) {
  std::visit(Feeder{vm, m.vehicle, to_seconds(m.log_time_ns)}, m.payload);
}

std::string duration_text(double seconds) {
  const long total = static_cast<long>(std::floor(std::max(seconds, 0.0)));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld:%02ld", total / 3600, total / 60 % 60, total % 60);
  return buf;
}

// ---- ReplayIndexer ----------------------------------------------------------------------

std::vector<std::string> ReplayIndexer::events(const ReplayMessage& m) {
  std::vector<std::string> out;
  Seen& seen = seen_[m.vehicle];
  if (const auto* t = std::get_if<Telemetry>(&m.payload)) {
    if (seen.mode && *seen.mode != t->mode) {
      out.push_back(std::string("mode ") + to_string(*seen.mode) + " -> " + to_string(t->mode));
    }
    seen.mode = t->mode;
  } else if (const auto* s = std::get_if<Identification>(&m.payload)) {
    const std::string experiment = "experiment " + std::to_string(s->experiment_id);
    const bool collecting = s->phase == Phase::kCollecting;
    if (!seen.experiment) {
      // The first status of a recording: only a start is news, not an earlier outcome.
      if (collecting) out.push_back(experiment + " starts");
    } else if (seen.experiment->first != s->experiment_id || seen.experiment->second != s->phase) {
      if (collecting) {
        out.push_back(experiment + " starts");
      } else if (s->phase != Phase::kNotStarted) {
        out.push_back(experiment + " " + to_string(s->phase));
      }
    }
    seen.experiment.emplace(s->experiment_id, s->phase);
  } else if (const auto* shared = std::get_if<std::shared_ptr<const Proposal>>(&m.payload)) {
    const Proposal& p = **shared;
    if (seen.proposals.insert(p.proposal_id).second && p.state == ProposalState::kPending) {
      out.push_back("proposal #" + std::to_string(p.proposal_id) + " of experiment " +
                    std::to_string(p.experiment_id));
    }
  } else if (const auto* g = std::get_if<ActiveGains>(&m.payload)) {
    if (seen.gains_source && *seen.gains_source != g->source_proposal_id) {
      out.push_back(g->source_proposal_id == 0
                        ? std::string("configured gains in force")
                        : "gains of proposal #" + std::to_string(g->source_proposal_id) +
                              " in force");
    }
    seen.gains_source = g->source_proposal_id;
  } else if (const auto* c = std::get_if<RecordedCommand>(&m.payload)) {
    // A recording holds every resend of a command: the first is the event.
    if (commands_.insert({c->sender, c->command.command_id}).second) {
      out.push_back(command_text(*c));
    }
  }
  return out;
}

void ReplayIndexer::close(Open& open, std::vector<ReplayMark>& out) const {
  open.mark.land_ns = last_ns_;
  out.push_back(std::move(open.mark));
}

void ReplayIndexer::add(const ReplayMessage& m, std::vector<ReplayMark>& out) {
  const bool telemetry = std::holds_alternative<Telemetry>(m.payload);
  const std::vector<std::string> texts = events(m);
  const bool mode_change = telemetry && !texts.empty();
  // A message past the span, or the vehicle's next step's telemetry, ends an open mark at
  // the message before it; but the agent answers a command in one step and its telemetry
  // shows the new mode in the next, so a mode change in the next step joins.
  for (auto it = open_.begin(); it != open_.end();) {
    Open& open = it->second;
    bool ends = m.log_time_ns > open.mark.event_ns + kMaxSpanNs;
    if (!ends && telemetry && it->first == m.vehicle && open.telemetry > 0) {
      ends = !(mode_change && open.telemetry == 1);
    }
    if (ends) {
      close(open, out);
      it = open_.erase(it);
    } else {
      ++it;
    }
  }
  auto it = open_.find(m.vehicle);
  if (it == open_.end() && !texts.empty()) {
    it = open_.emplace(m.vehicle, Open{}).first;
    it->second.mark.event_ns = m.log_time_ns;
    it->second.mark.vehicle = m.vehicle;
  }
  if (it != open_.end()) {
    Open& open = it->second;
    if (telemetry) ++open.telemetry;
    for (const std::string& text : texts) {
      open.mark.text += (open.mark.text.empty() ? "" : "; ") + text;
    }
  }
  last_ns_ = m.log_time_ns;
}

void ReplayIndexer::finish(std::vector<ReplayMark>& out) {
  for (auto& [vehicle, open] : open_) close(open, out);
  open_.clear();
}

std::vector<ReplayMark> find_marks(const std::vector<ReplayMessage>& messages) {
  ReplayIndexer indexer;
  std::vector<ReplayMark> marks;
  for (const ReplayMessage& m : messages) indexer.add(m, marks);
  indexer.finish(marks);
  std::stable_sort(marks.begin(), marks.end(),
                   [](const ReplayMark& a, const ReplayMark& b) { return a.land_ns < b.land_ns; });
  return marks;
}

// ---- ReplayLoader -----------------------------------------------------------------------

// One message of each type, decoded into again and again: constructing a generated type
// registers every type of the IDL with Fast DDS, which takes longer than the decoding.
struct ReplayLoader::Decoder {
  msg::Telemetry telemetry;
  msg::IdentificationStatus identification;
  msg::GainsProposal proposal;
  msg::ActiveGains gains;
  msg::CommandAck ack;
  msg::AgentStatus status;
  msg::Command command;
  msg::Heartbeat heartbeat;
  msg::AgentEvent event;
  msg::AgentLimits limits;

  bool decode(std::string_view name, const mcap::Message& raw, ReplayMessage& out) {
    using ground::decode;
    if (name == topic::kTelemetry) return decode(raw, telemetry, out);
    if (name == topic::kIdentification) return decode(raw, identification, out);
    if (name == topic::kProposal) return decode(raw, proposal, out);
    if (name == topic::kActiveGains) return decode(raw, gains, out);
    if (name == topic::kCommandAck) return decode(raw, ack, out);
    if (name == topic::kAgentStatus) return decode(raw, status, out);
    if (name == topic::kCommand) return decode(raw, command, out);
    if (name == topic::kHeartbeat) return decode(raw, heartbeat, out);
    if (name == topic::kEvent) return decode(raw, event, out);
    if (name == topic::kAgentLimits) return decode(raw, limits, out);
    return false;
  }
};

ReplayLoader::ReplayLoader(const std::filesystem::path& path)
    : reader_(std::make_unique<mcap::Reader>()), decoder_(std::make_unique<Decoder>()) {
  try {
    reader_->open(path);
  } catch (const mcap::Error& e) {
    throw std::runtime_error(e.what());
  }
  const mcap::Statistics& stats = reader_->statistics();
  start_ns_ = stats.message_start_time;
  end_ns_ = std::max(stats.message_start_time, stats.message_end_time);
  message_count_ = stats.message_count;
  chunk_count_ = stats.chunk_count;
  indexed_ = reader_->used_summary();
  for (const auto& [id, channel] : reader_->channels()) topics_[id] = channel.topic;
  take_warnings();
  if (!indexed_) {
    warnings_.push_back(path.string() +
                        " has no summary (not closed: a crash or a power cut); it was read "
                        "whole before the first screen");
  }
  cursor_ = std::make_unique<mcap::MessageCursor>(reader_->messages());
}

ReplayLoader::~ReplayLoader() = default;
ReplayLoader::ReplayLoader(ReplayLoader&&) noexcept = default;
ReplayLoader& ReplayLoader::operator=(ReplayLoader&&) noexcept = default;

std::size_t ReplayLoader::chunks_read() const { return cursor_->chunks_read(); }

void ReplayLoader::take_warnings() {
  const std::vector<mcap::Warning>& all = reader_->warnings();
  for (; reader_warnings_ < all.size(); ++reader_warnings_) {
    warnings_.push_back(all[reader_warnings_].text);
  }
}

bool ReplayLoader::load_chunk() {
  if (done_) return false;
  const std::size_t first = cursor_->chunks_read();
  for (std::optional<mcap::Message> raw = cursor_->next(); raw; raw = cursor_->next()) {
    const auto channel = topics_.find(raw->channel_id);
    // An experiment's record is for helmtune-log identify; the screen has nothing to show.
    if (channel == topics_.end() || channel->second != topic::kExperimentData) {
      ReplayMessage m;
      m.log_time_ns = raw->log_time;
      if (channel != topics_.end() && decoder_->decode(channel->second, *raw, m)) {
        indexer_.add(m, marks_);
        messages_.push_back(std::move(m));
      } else {
        ++skipped_;
      }
    }
    // Stop at the first message of the next chunk: one chunk per call (the first call: the
    // first chunk whole).
    if (cursor_->chunks_read() > std::max<std::size_t>(first, 1)) {
      take_warnings();
      return true;
    }
  }
  indexer_.finish(marks_);
  take_warnings();
  if (skipped_ > 0) {
    warnings_.push_back(std::to_string(skipped_) +
                        " messages not decoded (unknown topic or bad CDR)");
  }
  done_ = true;
  return false;
}

ReplayFile load_replay(const std::filesystem::path& path) {
  ReplayLoader loader(path);
  while (loader.load_chunk()) {
  }
  return ReplayFile{loader.messages(), loader.warnings()};
}

// ---- ReplayCheckpoints ------------------------------------------------------------------

ReplayCheckpoints::ReplayCheckpoints(ViewModel initial, double interval_s)
    : interval_ns_(interval_s * 1e9), builder_(std::move(initial)) {
  if (!(interval_s > 0.0)) {
    throw std::invalid_argument("replay checkpoint interval must be > 0 s, got " +
                                std::to_string(interval_s));
  }
  checkpoints_.push_back(Checkpoint{0, builder_});
}

void ReplayCheckpoints::feed(const std::vector<ReplayMessage>& messages) {
  for (; fed_ < messages.size(); ++fed_) {
    const ReplayMessage& m = messages[fed_];
    ground::feed(builder_, m);
    if (!last_copy_ns_) {
      last_copy_ns_ = m.log_time_ns;
    } else if (static_cast<double>(m.log_time_ns - *last_copy_ns_) >= interval_ns_) {
      checkpoints_.push_back(Checkpoint{fed_ + 1, builder_});
      last_copy_ns_ = m.log_time_ns;
    }
  }
}

const ReplayCheckpoints::Checkpoint& ReplayCheckpoints::before(std::size_t due) const {
  const auto it = std::upper_bound(checkpoints_.begin(), checkpoints_.end(), due,
                                   [](std::size_t n, const Checkpoint& c) { return n < c.fed; });
  return *std::prev(it);  // the first has fed 0
}

// ---- ReplayController -------------------------------------------------------------------

ReplayController::ReplayController(std::uint64_t start_ns, std::uint64_t end_ns)
    : start_ns_(start_ns),
      end_ns_(std::max(start_ns, end_ns)),
      position_ns_(start_ns),
      loading_(true) {}

ReplayController::ReplayController(std::vector<std::uint64_t> times, std::vector<ReplayMark> marks)
    : times_(std::move(times)), marks_(std::move(marks)) {
  if (!times_.empty()) {
    start_ns_ = times_.front();
    end_ns_ = std::max(start_ns_, times_.back());
  }
  position_ns_ = start_ns_;
  std::stable_sort(marks_.begin(), marks_.end(),
                   [](const ReplayMark& a, const ReplayMark& b) { return a.land_ns < b.land_ns; });
}

void ReplayController::append(std::uint64_t log_time_ns) {
  if (!times_.empty()) log_time_ns = std::max(log_time_ns, times_.back());
  times_.push_back(log_time_ns);
}

void ReplayController::add_trial_time(std::uint64_t log_time_ns, double loop_time_s) {
  if (!std::isfinite(loop_time_s)) return;
  if (anchors_.empty()) {
    anchors_.push_back({log_time_ns, loop_time_s});
    last_loop_s_ = loop_time_s;
    return;
  }
  const TrialAnchor& last = anchors_.back();
  if (log_time_ns <= last.log_ns) return;  // one anchor per log time
  // A loop time that went back is a restart: continue at the log time's pace.
  const double step = loop_time_s >= last_loop_s_ ? loop_time_s - last_loop_s_
                                                  : to_seconds(log_time_ns - last.log_ns);
  last_loop_s_ = loop_time_s;
  if (step <= 0.0) return;  // the loop time stood still: no new anchor
  anchors_.push_back({log_time_ns, last.trial_s + step});
}

double ReplayController::trial_s(std::uint64_t ns) const {
  if (anchors_.empty()) {  // log time, from the start
    return ns >= start_ns_ ? to_seconds(ns - start_ns_) : -to_seconds(start_ns_ - ns);
  }
  if (ns <= anchors_.front().log_ns) {
    return anchors_.front().trial_s - to_seconds(anchors_.front().log_ns - ns);
  }
  if (ns >= anchors_.back().log_ns) {
    return anchors_.back().trial_s + to_seconds(ns - anchors_.back().log_ns);
  }
  const auto hi =
      std::upper_bound(anchors_.begin(), anchors_.end(), ns,
                       [](std::uint64_t t, const TrialAnchor& a) { return t < a.log_ns; });
  const auto lo = std::prev(hi);
  const double f =
      static_cast<double>(ns - lo->log_ns) / static_cast<double>(hi->log_ns - lo->log_ns);
  return lo->trial_s + f * (hi->trial_s - lo->trial_s);
}

std::uint64_t ReplayController::log_ns(double trial) const {
  const auto from_s = [](double seconds) {
    return seconds <= 0.0 ? std::uint64_t{0}
                          : static_cast<std::uint64_t>(std::llround(seconds * 1e9));
  };
  if (anchors_.empty()) {
    return trial >= 0.0 ? start_ns_ + from_s(trial)
                        : start_ns_ - std::min(start_ns_, from_s(-trial));
  }
  const auto before = [&](const TrialAnchor& a, double by) {
    const std::uint64_t d = from_s(by);
    return d >= a.log_ns ? std::uint64_t{0} : a.log_ns - d;
  };
  if (trial <= anchors_.front().trial_s)
    return before(anchors_.front(), anchors_.front().trial_s - trial);
  if (trial >= anchors_.back().trial_s)
    return anchors_.back().log_ns + from_s(trial - anchors_.back().trial_s);
  const auto hi = std::upper_bound(anchors_.begin(), anchors_.end(), trial,
                                   [](double t, const TrialAnchor& a) { return t < a.trial_s; });
  const auto lo = std::prev(hi);
  const double f = (trial - lo->trial_s) / (hi->trial_s - lo->trial_s);
  return lo->log_ns +
         static_cast<std::uint64_t>(std::llround(f * static_cast<double>(hi->log_ns - lo->log_ns)));
}

void ReplayController::add_mark(ReplayMark mark) {
  const auto at =
      std::upper_bound(marks_.begin(), marks_.end(), mark.land_ns,
                       [](std::uint64_t t, const ReplayMark& m) { return t < m.land_ns; });
  marks_.insert(at, std::move(mark));
}

void ReplayController::loading_done() {
  loading_ = false;
  if (!times_.empty()) end_ns_ = std::max(end_ns_, times_.back());
}

std::uint64_t ReplayController::limit_ns() const {
  if (!loading_) return end_ns_;
  if (times_.empty()) return start_ns_;
  return std::clamp(times_.back(), start_ns_, end_ns_);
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
  if (next < times_.size()) position_ns_ = times_[next];
}

void ReplayController::seek_by(double seconds) {
  const double target = trial_s(position_ns_) + seconds;
  if (target <= trial_s(start_ns_)) {
    position_ns_ = start_ns_;
  } else if (target >= trial_s(limit_ns())) {
    position_ns_ = limit_ns();
  } else {
    // Forward never stands still on rounding: at least 1 ns on.
    const std::uint64_t at = std::clamp(log_ns(target), start_ns_, limit_ns());
    position_ns_ = seconds > 0.0 ? std::max(at, std::min(position_ns_ + 1, limit_ns())) : at;
  }
}

void ReplayController::seek_to(std::uint64_t ns) {
  position_ns_ = std::clamp(ns, start_ns_, limit_ns());
}

std::optional<ReplayMark> ReplayController::next_mark() {
  const auto it =
      std::upper_bound(marks_.begin(), marks_.end(), position_ns_,
                       [](std::uint64_t t, const ReplayMark& m) { return t < m.land_ns; });
  if (it == marks_.end() || it->land_ns > limit_ns()) return std::nullopt;
  position_ns_ = it->land_ns;
  return *it;
}

std::optional<ReplayMark> ReplayController::previous_mark() {
  const auto it =
      std::lower_bound(marks_.begin(), marks_.end(), position_ns_,
                       [](const ReplayMark& m, std::uint64_t t) { return m.land_ns < t; });
  if (it == marks_.begin()) return std::nullopt;
  position_ns_ = std::prev(it)->land_ns;
  return *std::prev(it);
}

std::size_t ReplayController::due() const {
  const auto it = std::upper_bound(times_.begin(), times_.end(), position_ns_);
  return static_cast<std::size_t>(it - times_.begin());
}

std::string ReplayController::timeline(int width, const std::string& label) const {
  const double first = trial_s(start_ns_);
  const double at = trial_s(position_ns_) - first;
  const double span = trial_s(end_ns_) - first;
  const double loaded = trial_s(limit_ns()) - first;
  char speed_text[16];
  std::snprintf(speed_text, sizeof speed_text, "x%g", speed());
  std::string text = "REPLAY " + duration_text(at) + " / " + duration_text(span) + "  " +
                     speed_text +
                     (at_end()  ? "  END"
                      : paused_ ? "  PAUSED"
                                : "");
  if (loading_) {
    char percent[32];
    std::snprintf(percent, sizeof percent, "  LOADING %d%%",
                  static_cast<int>(span > 0.0 ? std::floor(100.0 * loaded / span) : 0.0));
    text += percent;
  }
  constexpr int kMinBar = 10;
  if (!label.empty()) {
    // The label takes what the bar can spare.
    const int room = width - static_cast<int>(text.size()) - 2 - (kMinBar + 4);
    if (room > 0) {
      text += "  " + label.substr(0, static_cast<std::size_t>(room));
    } else if (width < 0) {
      text += "  " + label;
    }
  }
  const int bar = width - static_cast<int>(text.size()) - 4;
  if (bar >= kMinBar) {
    const auto cells = [&](double seconds) {
      const double fraction = span > 0.0 ? std::clamp(seconds / span, 0.0, 1.0) : 1.0;
      return static_cast<std::size_t>(std::lround(fraction * bar));
    };
    const std::size_t played = cells(at);
    const std::size_t ready = std::max(played, cells(loaded));
    text += "  [" + std::string(played, '#') + std::string(ready - played, '.') +
            std::string(static_cast<std::size_t>(bar) - ready, ' ') + "]";
  }
  if (width >= 0 && text.size() > static_cast<std::size_t>(width)) {
    text.resize(static_cast<std::size_t>(width));
  }
  return text;
}

}  // namespace helmtune::ground
