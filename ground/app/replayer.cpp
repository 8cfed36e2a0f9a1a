#include "replayer.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <optional>
#include <string>
#include <utility>
#include <variant>

#include "screen_draw.hpp"
#include "terminal.hpp"

namespace helmtune::ground {
namespace {

// The view-model before the first message: the replay's opening events in its log.
ViewModel opening(const ReplayLoader& loader, ViewModelConfig config,
                  const std::filesystem::path& path) {
  ViewModel vm(std::move(config));
  const double start = to_seconds(loader.start_ns());
  vm.on_local_event(start, Severity::kNormal,
                    "replay of " + path.string() + ": " + std::to_string(loader.message_count()) +
                        " messages, " +
                        duration_text(to_seconds(loader.end_ns() - loader.start_ns())));
  for (const std::string& w : loader.warnings()) {
    vm.on_local_event(start, Severity::kWarning, "replay: " + w);
  }
  return vm;
}

}  // namespace

Replayer::Replayer(const std::filesystem::path& path, ViewModelConfig config,
                   ReplayerOptions options)
    : options_(options),
      loader_(path),
      controller_(loader_.start_ns(), loader_.end_ns()),
      window_s_(config.chart_window_s),
      vm_(opening(loader_, std::move(config), path)),
      checkpoints_(vm_, options_.checkpoint_interval_s),
      synced_warnings_(loader_.warnings().size()),
      opened_(Clock::now()) {
  load_chunk();  // the first screen's messages
}

void Replayer::note(double t_s, Severity severity, std::string text, bool positional) {
  vm_.on_local_event(t_s, severity, text);
  notes_.push_back({t_s, severity, std::move(text), positional});
}

bool Replayer::load_chunk() {
  if (loader_.done()) return false;
  const bool more = loader_.load_chunk();
  sync();
  return more;
}

bool Replayer::load_until(Clock::time_point deadline) {
  while (!loader_.done() && Clock::now() < deadline) load_chunk();
  return loader_.done();
}

void Replayer::sync() {
  const std::vector<ReplayMessage>& messages = loader_.messages();
  for (; synced_messages_ < messages.size(); ++synced_messages_) {
    const ReplayMessage& m = messages[synced_messages_];
    controller_.append(m.log_time_ns);
    // The trial clock from the first vehicle's telemetry.
    if (const auto* t = std::get_if<Telemetry>(&m.payload)) {
      if (trial_vehicle_.empty()) trial_vehicle_ = m.vehicle;
      if (m.vehicle == trial_vehicle_) controller_.add_trial_time(m.log_time_ns, t->loop_time_s);
    }
  }
  checkpoints_.feed(messages);
  const std::vector<ReplayMark>& marks = loader_.marks();
  for (; synced_marks_ < marks.size(); ++synced_marks_) controller_.add_mark(marks[synced_marks_]);
  const double now = to_seconds(controller_.position_ns());
  const std::vector<std::string>& warnings = loader_.warnings();
  for (; synced_warnings_ < warnings.size(); ++synced_warnings_) {
    note(now, Severity::kWarning, "replay: " + warnings[synced_warnings_]);
  }
  if (loader_.done() && controller_.loading()) {
    controller_.loading_done();
    char text[160];
    std::snprintf(text, sizeof text, "replay: %zu messages decoded in %.1f s, %zu events for n/p",
                  messages.size(), std::chrono::duration<double>(Clock::now() - opened_).count(),
                  controller_.marks().size());
    note(now, Severity::kNormal, text);
  }
}

int Replayer::run() {
  Terminal terminal;
  auto last = Clock::now();
  auto next_frame = last;
  while (!stop_requested() && !vm_.quit_requested()) {
    const auto wall = Clock::now();
    controller_.advance(std::chrono::duration<double>(wall - last).count());
    last = wall;
    for (std::optional<int> ch = terminal.read_key(); ch; ch = terminal.read_key()) key(*ch);
    catch_up();
    const Screen s = screen(terminal.columns() - 2);  // the status line, unused in replay
    const double now = to_seconds(controller_.position_ns());
    DrawContext ctx;
    ctx.color = terminal.color();
    ctx.now_s = now;
    ctx.chart_window_s = window_s_;
    ctx.wall_minus_mono_s = 0.0;  // log time is wall-clock time
    ctx.bell = false;             // a recording's alarms are read, not rung
    ctx.clock = clock_text(static_cast<std::time_t>(now));
    draw_screen(s, ctx);
    // The rest of the frame decodes the file on (a chunk takes well under a millisecond).
    load_until(next_frame + kFramePeriod - std::chrono::milliseconds(5));
    wait_for_next_frame(next_frame);
  }
  return 0;
}

Screen Replayer::screen(int width) const {
  Screen s = vm_.screen(to_seconds(controller_.position_ns()));
  const bool there = jumped_ && jumped_->land_ns == controller_.position_ns();
  s.pending = controller_.timeline(width, there ? mark_text(*jumped_) : std::string());
  return s;
}

std::string Replayer::mark_text(const ReplayMark& mark) const {
  return (loader_.vehicles() > 1 ? mark.vehicle + ": " : std::string()) + mark.text;
}

void Replayer::key(int ch) {
  if (transport_key(ch)) return;
  const std::optional<int> key = map_key(ch);
  if (!key) return;
  catch_up();  // the view-model answers at the position the key was pressed
  vm_.on_key(*key, to_seconds(controller_.position_ns()));
}

void Replayer::jump(bool forward) {
  const std::optional<ReplayMark> mark =
      forward ? controller_.next_mark() : controller_.previous_mark();
  const double now = to_seconds(controller_.position_ns());
  if (!mark) {
    std::string text = forward ? "replay: no later event" : "replay: no earlier event";
    if (forward && controller_.loading()) text += " decoded yet (loading)";
    note(now, Severity::kNormal, std::move(text), true);
    return;
  }
  catch_up();  // the screen shows the event applied; the note comes after it in the log
  note(now, Severity::kNormal,
       "replay: " + duration_text(to_seconds(mark->land_ns - controller_.start_ns())) + " " +
           mark_text(*mark),
       true);
  jumped_ = mark;
}

bool Replayer::transport_key(int ch) {
  switch (ch) {
    case ' ':
      controller_.toggle_pause();
      return true;
    case '.':
      controller_.step();
      return true;
    case ',':
    case '<':
      controller_.seek_by(-10.0);
      return true;
    case '>':
      controller_.seek_by(10.0);
      return true;
    case '[':
      controller_.seek_by(-60.0);
      return true;
    case ']':
      controller_.seek_by(60.0);
      return true;
    case 'n':
      jump(true);
      return true;
    case 'p':
      jump(false);
      return true;
    case '+':
    case '=':
      controller_.faster();
      return true;
    case '-':
      controller_.slower();
      return true;
    default:
      return false;
  }
}

void Replayer::catch_up() {
  const std::size_t due = controller_.due();
  const bool back = due < fed_;
  if (back || due - fed_ > options_.forward_feed_limit) {
    const ReplayCheckpoints::Checkpoint& from = checkpoints_.before(due);
    if (back || from.fed > fed_) {
      vm_ = from.vm;
      fed_ = from.fed;
      ++restores_;
      // The replay's own events again, in log-time order among the messages fed: those about
      // the file, and the jumps made to before here.
      const double now = to_seconds(controller_.position_ns());
      std::vector<const Note*> again;
      for (const Note& n : notes_) {
        if (!n.positional || n.t_s <= now) again.push_back(&n);
      }
      std::stable_sort(again.begin(), again.end(),
                       [](const Note* a, const Note* b) { return a->t_s < b->t_s; });
      auto next = again.begin();
      const std::vector<ReplayMessage>& messages = loader_.messages();
      for (; fed_ < due; ++fed_) {
        const double t = to_seconds(messages[fed_].log_time_ns);
        for (; next != again.end() && (*next)->t_s < t; ++next) {
          vm_.on_local_event((*next)->t_s, (*next)->severity, (*next)->text);
        }
        feed(vm_, messages[fed_]);
      }
      for (; next != again.end(); ++next) {
        vm_.on_local_event((*next)->t_s, (*next)->severity, (*next)->text);
      }
      return;
    }
  }
  const std::vector<ReplayMessage>& messages = loader_.messages();
  for (; fed_ < due; ++fed_) feed(vm_, messages[fed_]);
}

}  // namespace helmtune::ground
