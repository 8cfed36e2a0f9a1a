// --replay: a recording fed to a view-model in replay mode up to the replay clock, which is
// also its "now". The first screen comes after the file's summary and its first chunk; the
// rest is decoded between frames, and the timeline shows how far. The transport keys (pause,
// step, seek, speed, next and previous event) are taken here; the others go to the view-model.
#pragma once

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "front_end.hpp"
#include "helmtune/ground/view_model.hpp"
#include "replay.hpp"

namespace helmtune::ground {

class Terminal;

struct ReplayerOptions {
  // A copy of the view-model every this much log time: a seek feeds at most this much.
  double checkpoint_interval_s = 120.0;
  // A seek forward over more messages than this starts from a copy instead (when there is
  // one past the messages fed): feeding runs at about 1 us a message.
  std::size_t forward_feed_limit = 20000;
};

class Replayer {
 public:
  // `config.replay` should be set. Reads the summary of `path` and decodes its first chunk.
  // Throws std::runtime_error naming the path when it is not MCAP.
  Replayer(const std::filesystem::path& path, ViewModelConfig config, ReplayerOptions options = {});

  // Runs the terminal loop until quit or SIGINT/SIGTERM (stop_on_signals()). Returns the exit
  // code.
  int run();

  // Decodes the next chunk; false once everything is decoded.
  bool load_chunk();
  // Decodes chunks until `deadline` or the end; true when everything is decoded.
  bool load_until(Clock::time_point deadline);
  bool loaded() const { return loader_.done(); }
  std::size_t decoded() const { return loader_.messages().size(); }

  // A key as the terminal gives it (after map_key for the view-model's keys).
  void key(int ch);
  // Feeds the view-model the messages due, from the nearest checkpoint when going back or far
  // forward.
  void catch_up();
  // The view-model's screen at the position, the timeline in the status line, `width` wide.
  Screen screen(int width = 118) const;

  ReplayController& controller() { return controller_; }
  const ReplayController& controller() const { return controller_; }
  const ReplayLoader& loader() const { return loader_; }
  const ViewModel& view_model() const { return vm_; }
  std::size_t fed() const { return fed_; }
  // How many catch-ups started from a checkpoint.
  std::size_t restores() const { return restores_; }

 private:
  bool transport_key(int ch);
  void jump(bool forward);
  std::string mark_text(const ReplayMark& mark) const;  // the vehicle named when there are two
  void sync();  // what the loader decoded to the controller, the checkpoints, the event log
  // An event of the replay itself. `positional`: shown again after a seek only when the
  // position is past it (a jump's); else always (a warning about the file).
  void note(double t_s, Severity severity, std::string text, bool positional = false);

  ReplayerOptions options_;
  ReplayLoader loader_;
  ReplayController controller_;
  std::string trial_vehicle_;  // whose telemetry gives the trial clock
  double window_s_;
  ViewModel vm_;
  ReplayCheckpoints checkpoints_;
  std::size_t fed_ = 0;
  std::size_t restores_ = 0;
  std::size_t synced_messages_ = 0, synced_marks_ = 0, synced_warnings_ = 0;
  Clock::time_point opened_;
  struct Note {
    double t_s;
    Severity severity;
    std::string text;
    bool positional;
  };
  std::vector<Note> notes_;           // since the file was opened: given again after a restore
  std::optional<ReplayMark> jumped_;  // the last n/p landing, shown while the position is there
};

}  // namespace helmtune::ground
