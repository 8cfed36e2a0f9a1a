#include "replayer.hpp"

#include <chrono>
#include <ctime>
#include <optional>
#include <utility>

#include "front_end.hpp"
#include "screen_draw.hpp"
#include "terminal.hpp"

namespace helmtune::ground {

Replayer::Replayer(ReplayFile file, ViewModelConfig config, const std::string& path)
    : messages_(std::move(file.messages)),
      controller_(build_index(messages_)),
      config_(std::move(config)),
      window_s_(config_.chart_window_s),
      vm_(std::make_unique<ViewModel>(config_)) {
  const double start = to_seconds(controller_.start_ns());
  const double length = to_seconds(controller_.end_ns() - controller_.start_ns());
  note(start, Severity::kNormal,
       "replay of " + path + ": " + std::to_string(messages_.size()) + " messages, " +
           duration_text(length));
  for (const std::string& w : file.warnings) note(start, Severity::kWarning, "replay: " + w);
}

// The replay's own events join the view-model's log, and are given again to the view-model
// a seek back starts over with.
void Replayer::note(double t_s, Severity severity, std::string text) {
  vm_->on_local_event(t_s, severity, text);
  notes_.push_back({t_s, severity, std::move(text)});
}

int Replayer::run() {
  Terminal terminal;
  auto last = Clock::now();
  auto next_frame = last;
  while (!stop_requested() && !vm_->quit_requested()) {
    const auto wall = Clock::now();
    controller_.advance(std::chrono::duration<double>(wall - last).count());
    last = wall;
    read_keys(terminal);
    catch_up();
    const double now = to_seconds(controller_.position_ns());
    Screen s = vm_->screen(now);
    s.pending = controller_.timeline(terminal.columns() - 2);  // the status line, unused in replay
    DrawContext ctx;
    ctx.color = terminal.color();
    ctx.now_s = now;
    ctx.chart_window_s = window_s_;
    ctx.wall_minus_mono_s = 0.0;  // log time is wall-clock time
    ctx.bell = false;             // a recording's alarms are read, not rung
    ctx.clock = clock_text(static_cast<std::time_t>(now));
    draw_screen(s, ctx);
    wait_for_next_frame(next_frame);
  }
  return 0;
}

void Replayer::read_keys(const Terminal& terminal) {
  for (std::optional<int> ch = terminal.read_key(); ch; ch = terminal.read_key()) {
    if (transport_key(*ch)) continue;
    const std::optional<int> key = map_key(*ch);
    if (!key) continue;
    catch_up();  // the view-model answers at the position the key was pressed
    vm_->on_key(*key, to_seconds(controller_.position_ns()));
  }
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
      if (!controller_.next_mark()) {
        note(to_seconds(controller_.position_ns()), Severity::kNormal,
             "replay: no later mode change or experiment start");
      }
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

// Feeds the messages due; behind the messages fed (a seek back), starts over from the
// beginning of the file.
void Replayer::catch_up() {
  const std::size_t due = controller_.due();
  if (due < fed_) {
    vm_ = std::make_unique<ViewModel>(config_);
    fed_ = 0;
    for (const Note& n : notes_) vm_->on_local_event(n.t_s, n.severity, n.text);
  }
  for (; fed_ < due; ++fed_) feed(*vm_, messages_[fed_]);
}

}  // namespace helmtune::ground
