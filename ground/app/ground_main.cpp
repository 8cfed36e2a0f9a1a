// helmtune-ground: the ncurses ground station. Every 100 ms: drain the DDS readers into the
// view-model, feed it the pending keys, send its commands (resending unacknowledged ones) and
// heartbeats, and draw its screen. --record writes everything received and sent to MCAP files;
// --replay FILE shows a recording on the same screen, driven by the replay clock.
#include <curses.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <clocale>
#include <csignal>
#include <cstdint>
#include <ctime>
#include <deque>
#include <exception>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "dds_adapter.hpp"
#include "helmtune/ground/view_model.hpp"
#include "helmtune/recording/recorder.hpp"
#include "helmtune/transport/transport.hpp"
#include "replay.hpp"
#include "screen_draw.hpp"

namespace helmtune::ground {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr int kExitUsage = 2;
constexpr milliseconds kFramePeriod{100};
// The agent's ack writer may not have matched our reader when it answers; it answers a resend
// (same session, command_id and stamp) with its first reply without executing it twice, so
// unacknowledged commands are resent.
constexpr double kResendPeriodS = 0.5;
constexpr double kResendForS = 5.0;
constexpr std::size_t kRememberedAcks = 256;

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_signal(int /*signal*/) { g_stop.store(true); }

double mono_s() {
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

std::int64_t mono_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

double wall_minus_mono_s() {
  const double wall =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  return wall - mono_s();
}

// Log time of the recordings: ns since the Unix epoch.
std::uint64_t unix_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

std::string clock_text(std::time_t now = std::time(nullptr)) {
  std::tm tm{};
  localtime_r(&now, &tm);
  char buffer[16];
  std::strftime(buffer, sizeof buffer, "%H:%M:%S", &tm);
  return buffer;
}

std::uint64_t random_session() {
  std::random_device device;
  std::uniform_int_distribution<std::uint64_t> any(1, std::numeric_limits<std::uint64_t>::max());
  return any(device);
}

std::string default_sender() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  return "ground-" + std::string(host[0] != '\0' ? host : "host") + "-" +
         std::to_string(getpid());
}

// The experiment form's prefill from the agent's configuration file; throws naming what is
// missing or wrong.
void read_agent_config(const std::string& path, ViewModelConfig& config) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path + ": not JSON: " + e.what());
  }
  auto number = [&](const char* key) {
    const nlohmann::json* experiment =
        j.is_object() && j.contains("experiment") ? &j.at("experiment") : nullptr;
    if (experiment == nullptr || !experiment->is_object() || !experiment->contains(key)) {
      throw std::runtime_error(path + ": missing key experiment." + key);
    }
    const nlohmann::json& v = experiment->at(key);
    if (!v.is_number()) throw std::runtime_error(path + ": experiment." + key + " is not a number");
    return v.get<double>();
  };
  config.relay_deg = number("relay_deg");
  config.hysteresis_deg = number("hysteresis_deg");
  const double half_periods = number("consistent_measurements");
  if (half_periods < 1.0 || half_periods > 1000.0) {
    throw std::runtime_error(path + ": experiment.consistent_measurements out of range");
  }
  config.half_periods = static_cast<int>(half_periods);
  config.time_limit_s = number("time_limit_s");
}

// ncurses key -> view-model key code; nullopt for keys the view-model does not take.
std::optional<int> map_key(int ch) {
  switch (ch) {
    case KEY_UP:
      return kKeyUp;
    case KEY_DOWN:
      return kKeyDown;
    case KEY_ENTER:
    case '\n':
    case '\r':
      return kKeyEnter;
    case 27:
      return kKeyEscape;
    case KEY_BACKSPACE:
    case 127:
    case 8:
      return kKeyBackspace;
    case '\t':
      return kKeyTab;
    default:
      break;
  }
  if (ch >= 32 && ch < 127) return ch;
  return std::nullopt;
}

// initscr() .. endwin(), also when the loop ends by an exception.
class Terminal {
 public:
  Terminal() {
    std::setlocale(LC_ALL, "");  // line characters follow the terminal's encoding
    initscr();
    cbreak();
    noecho();
    keypad(stdscr, true);
    nodelay(stdscr, true);
    set_escdelay(25);
    curs_set(0);
    color_ = init_colors();
  }
  ~Terminal() { endwin(); }
  Terminal(const Terminal&) = delete;
  Terminal& operator=(const Terminal&) = delete;
  bool color() const { return color_; }

 private:
  bool color_ = false;
};

struct Options {
  int domain = -1;
  std::string vehicle;
  std::string sender;
  std::string config_file;
  double link_timeout_s = 3.0;
  bool record = false;
  std::string record_dir = "logs";
  std::string replay_file;
};

Event note(double t_s, Severity severity, std::string text) {
  Event e;
  e.t_s = t_s;
  e.severity = severity;
  e.text = std::move(text);
  return e;
}

// Events of the front end (recorder, replay), shown among the view-model's by time.
void merge_events(Screen& s, const std::vector<Event>& extra) {
  if (extra.empty()) return;
  s.events.insert(s.events.end(), extra.begin(), extra.end());
  std::stable_sort(s.events.begin(), s.events.end(),
                   [](const Event& a, const Event& b) { return a.t_s < b.t_s; });
}

// A command sent and not acknowledged yet.
struct Outstanding {
  msg::Command command;
  double first_sent_s = 0.0;
  double next_send_s = 0.0;
};

class Station {
 public:
  Station(const Options& options, ViewModelConfig config,
          std::unique_ptr<recording::Recorder> recorder)
      : sender_(config.sender),
        session_(config.session),
        preselect_(options.vehicle),
        window_s_(config.chart_window_s),
        node_(make_node(options)),
        telemetry_(node_),
        identification_(node_),
        proposals_(node_),
        gains_(node_),
        acks_(node_),
        status_(node_),
        events_r_(node_),
        commands_(node_),
        heartbeats_(node_),
        recorder_(std::move(recorder)),
        vm_(with_recording(std::move(config), recorder_ != nullptr)) {}

  int run() {
    Terminal terminal;
    auto next_frame = Clock::now();
    while (!g_stop.load() && !vm_.quit_requested()) {
      const double now = mono_s();
      drain(now);
      read_keys(now);
      if (std::optional<HeartbeatOut> beat = vm_.heartbeat(now)) {
        const msg::Heartbeat m = to_msg(*beat, sender_, session_, mono_ns());
        heartbeats_.write(m);
        record(m);
      }
      resend(now);
      Screen s = vm_.screen(now);
      check_recorder(now, s);
      merge_events(s, events_);
      DrawContext ctx;
      ctx.color = terminal.color();
      ctx.now_s = now;
      ctx.chart_window_s = window_s_;
      ctx.wall_minus_mono_s = wall_minus_mono_s();
      ctx.clock = clock_text();
      draw_screen(s, ctx);
      next_frame += kFramePeriod;
      const auto late = Clock::now();
      if (next_frame < late) next_frame = late;  // behind (suspended): no burst of frames
      std::this_thread::sleep_until(next_frame);
    }
    if (recorder_) recorder_->close();
    return 0;
  }

 private:
  static ViewModelConfig with_recording(ViewModelConfig config, bool recording) {
    config.recording = recording;
    return config;
  }

  template <typename T>
  void record(const T& m) {
    if (recorder_) recorder_->record(m, unix_ns());
  }

  void write(const msg::Command& command) {
    commands_.write(command);
    record(command);
  }

  // REC follows the recorder; why it stopped becomes an event, once.
  void check_recorder(double now, Screen& s) {
    if (!recorder_) return;
    const recording::RecorderStatus status = recorder_->status();
    s.recording = status.recording;
    if (!status.warning.empty() && status.warning != recorder_warning_) {
      events_.push_back(note(now, Severity::kAlarm, status.warning));
    }
    recorder_warning_ = status.warning;
  }

  static transport::NodeOptions make_node(const Options& options) {
    transport::NodeOptions node;
    node.domain_id = options.domain;
    node.name = "helmtune-ground";
    return node;
  }

  // Until the preselected vehicle has been seen, other vehicles are held back so that it
  // becomes the view-model's first, current vehicle.
  bool admit(const std::string& vehicle) {
    if (preselect_seen_ || preselect_.empty()) return true;
    if (vehicle != preselect_) return false;
    preselect_seen_ = true;
    return true;
  }

  // Everything received is recorded, also what the screen does not show.
  void drain(double now) {
    for (const auto& m : telemetry_.take_all()) {
      record(m);
      if (admit(m.vehicle_id())) vm_.on_telemetry(m.vehicle_id(), from_msg(m), now);
    }
    for (const auto& m : identification_.take_all()) {
      record(m);
      if (admit(m.vehicle_id())) vm_.on_identification(m.vehicle_id(), from_msg(m), now);
    }
    for (const auto& m : proposals_.take_all()) {
      record(m);
      if (admit(m.vehicle_id())) vm_.on_proposal(m.vehicle_id(), from_msg(m), now);
    }
    for (const auto& m : gains_.take_all()) {
      record(m);
      if (admit(m.vehicle_id())) vm_.on_active_gains(m.vehicle_id(), from_msg(m), now);
    }
    for (const auto& m : status_.take_all()) {
      record(m);
      if (admit(m.vehicle_id())) vm_.on_status(m.vehicle_id(), from_msg(m), now);
    }
    for (const auto& m : events_r_.take_all()) {
      record(m);
      if (admit(m.vehicle_id())) vm_.on_agent_event(m.vehicle_id(), from_msg(m), now);
    }
    for (const auto& m : acks_.take_all()) {
      record(m);
      // Answers to other stations, or to this station's previous run.
      if (m.sender() != sender_ || m.session() != session_) continue;
      outstanding_.erase(m.command_id());
      // A resent command is acknowledged again: the view-model hears of it once.
      if (std::find(acked_.begin(), acked_.end(), m.command_id()) != acked_.end()) continue;
      acked_.push_back(m.command_id());
      if (acked_.size() > kRememberedAcks) acked_.pop_front();
      vm_.on_ack(m.vehicle_id(), from_msg(m), now);
    }
  }

  void read_keys(double now) {
    for (int ch = getch(); ch != ERR; ch = getch()) {
      const std::optional<int> key = map_key(ch);
      if (!key) continue;  // KEY_RESIZE included: the next frame is drawn at the new size
      for (const CommandOut& c : vm_.on_key(*key, now)) send(c, now);
    }
  }

  void send(const CommandOut& c, double now) {
    const msg::Command command = to_msg(c, sender_, session_, mono_ns());
    write(command);
    outstanding_[c.command_id] = {command, now, now + kResendPeriodS};
  }

  void resend(double now) {
    for (auto it = outstanding_.begin(); it != outstanding_.end();) {
      Outstanding& o = it->second;
      if (now - o.first_sent_s > kResendForS) {
        it = outstanding_.erase(it);
        continue;
      }
      if (now >= o.next_send_s) {
        write(o.command);  // same command_id and stamp: executed once
        o.next_send_s = now + kResendPeriodS;
      }
      ++it;
    }
  }

  std::string sender_;
  std::uint64_t session_;
  std::string preselect_;
  bool preselect_seen_ = false;
  double window_s_;
  transport::Node node_;
  transport::Reader<msg::Telemetry> telemetry_;
  transport::Reader<msg::IdentificationStatus> identification_;
  transport::Reader<msg::GainsProposal> proposals_;
  transport::Reader<msg::ActiveGains> gains_;
  transport::Reader<msg::CommandAck> acks_;
  transport::Reader<msg::AgentStatus> status_;
  transport::Reader<msg::AgentEvent> events_r_;
  transport::Writer<msg::Command> commands_;
  transport::Writer<msg::Heartbeat> heartbeats_;
  std::unique_ptr<recording::Recorder> recorder_;
  std::string recorder_warning_;
  ViewModel vm_;
  std::vector<Event> events_;
  std::map<std::uint64_t, Outstanding> outstanding_;
  std::deque<std::uint64_t> acked_;
};

// --replay: the recording fed to a view-model in replay mode up to the replay clock, which
// is also its "now". The transport keys are taken here; the others go to the view-model.
class Replayer {
 public:
  Replayer(ReplayFile file, ViewModelConfig config, const std::string& path)
      : messages_(std::move(file.messages)),
        controller_(build_index(messages_)),
        config_(std::move(config)),
        window_s_(config_.chart_window_s),
        vm_(std::make_unique<ViewModel>(config_)) {
    const double start = to_seconds(controller_.start_ns());
    const double length = to_seconds(controller_.end_ns() - controller_.start_ns());
    events_.push_back(note(start, Severity::kNormal,
                           "replay of " + path + ": " + std::to_string(messages_.size()) +
                               " messages, " + duration_text(length)));
    for (const std::string& w : file.warnings) {
      events_.push_back(note(start, Severity::kWarning, "replay: " + w));
    }
  }

  int run() {
    Terminal terminal;
    auto last = Clock::now();
    auto next_frame = last;
    while (!g_stop.load() && !vm_->quit_requested()) {
      const auto wall = Clock::now();
      controller_.advance(std::chrono::duration<double>(wall - last).count());
      last = wall;
      read_keys();
      catch_up();
      const double now = to_seconds(controller_.position_ns());
      Screen s = vm_->screen(now);
      merge_events(s, events_);
      s.pending = controller_.timeline(COLS - 2);  // the status line, unused in replay
      DrawContext ctx;
      ctx.color = terminal.color();
      ctx.now_s = now;
      ctx.chart_window_s = window_s_;
      ctx.wall_minus_mono_s = 0.0;  // log time is wall-clock time
      ctx.clock = clock_text(static_cast<std::time_t>(now));
      draw_screen(s, ctx);
      next_frame += kFramePeriod;
      const auto late = Clock::now();
      if (next_frame < late) next_frame = late;
      std::this_thread::sleep_until(next_frame);
    }
    return 0;
  }

 private:
  void read_keys() {
    for (int ch = getch(); ch != ERR; ch = getch()) {
      if (transport_key(ch)) continue;
      const std::optional<int> key = map_key(ch);
      if (!key) continue;
      catch_up();  // the view-model answers at the position the key was pressed
      vm_->on_key(*key, to_seconds(controller_.position_ns()));
    }
  }

  bool transport_key(int ch) {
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
          events_.push_back(note(to_seconds(controller_.position_ns()), Severity::kNormal,
                                 "replay: no later mode change or experiment start"));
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
  void catch_up() {
    const std::size_t due = controller_.due();
    if (due < fed_) {
      vm_ = std::make_unique<ViewModel>(config_);
      fed_ = 0;
    }
    for (; fed_ < due; ++fed_) feed(*vm_, messages_[fed_]);
  }

  std::vector<ReplayMessage> messages_;
  ReplayController controller_;
  ViewModelConfig config_;
  double window_s_;
  std::unique_ptr<ViewModel> vm_;
  std::size_t fed_ = 0;
  std::vector<Event> events_;
};

int run(int argc, char** argv) {
  Options options;
  CLI::App app{"helmtune-ground: terminal ground station of helmtune-agent"};
  app.add_option("--domain", options.domain,
                 "DDS domain id (default: HELMTUNE_DOMAIN_ID, else 0)")
      ->check(CLI::Range(0, transport::kMaxDomainId));
  app.add_option("--vehicle", options.vehicle, "vehicle to show first (default: the first seen)");
  app.add_option("--sender", options.sender,
                 "the station's name in commands (default: ground-<hostname>-<pid>)");
  app.add_option("--config", options.config_file,
                 "agent configuration (JSON) to prefill the experiment form from");
  app.add_option("--link-timeout", options.link_timeout_s,
                 "telemetry older than this shows the link as LOST [s]")
      ->check(CLI::PositiveNumber);
  CLI::Option* record =
      app.add_option("--record", options.record_dir,
                     "record everything received and sent to MCAP files in DIR (default: logs)")
          ->expected(0, 1);
  app.add_option("--replay", options.replay_file,
                 "show a recording (MCAP file of the agent or of a station) instead of DDS")
      ->check(CLI::ExistingFile)
      ->excludes(record);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  options.record = record->count() > 0;
  if (options.record_dir.empty()) options.record_dir = "logs";

  ViewModelConfig config;
  config.sender = options.sender.empty() ? default_sender() : options.sender;
  config.lost_after_s = options.link_timeout_s;
  // A new session per run: commands are numbered from 1 in it, and the agent never takes
  // them for repeats of a previous run's with the same sender name.
  config.session = random_session();
  config.stale_after_s = std::min(config.stale_after_s, options.link_timeout_s / 2.0);
  if (!options.config_file.empty()) {
    try {
      read_agent_config(options.config_file, config);
    } catch (const std::exception& e) {
      std::cerr << "helmtune-ground: " << e.what() << "\n";
      return kExitUsage;
    }
  }
  if (!options.replay_file.empty()) {
    config.replay = true;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    try {
      Replayer replayer(load_replay(options.replay_file), std::move(config), options.replay_file);
      return replayer.run();
    } catch (const std::exception& e) {
      std::cerr << "helmtune-ground: " << e.what() << "\n";
      return 1;
    }
  }
  if (options.domain < 0) {
    try {
      options.domain = transport::default_domain_id();
    } catch (const std::exception& e) {
      std::cerr << "helmtune-ground: " << e.what() << "\n";
      return kExitUsage;
    }
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::unique_ptr<recording::Recorder> recorder;
  if (options.record) {
    recording::RecorderOptions ro;
    ro.directory = options.record_dir;
    ro.vehicle_id = options.vehicle.empty() ? "all" : options.vehicle;
    ro.role = "ground";
    ro.header = {{"vehicle_id", ro.vehicle_id}, {"sender", config.sender}};
    try {
      recorder = std::make_unique<recording::Recorder>(ro);
    } catch (const std::exception& e) {
      std::cerr << "helmtune-ground: cannot record: " << e.what() << "\n";
      return 1;
    }
  }
  try {
    Station station(options, std::move(config), std::move(recorder));
    return station.run();
  } catch (const std::exception& e) {
    std::cerr << "helmtune-ground: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace
}  // namespace helmtune::ground

int main(int argc, char** argv) { return helmtune::ground::run(argc, argv); }
