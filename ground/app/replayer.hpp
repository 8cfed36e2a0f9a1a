// --replay: a recording fed to a view-model in replay mode up to the replay clock, which is
// also its "now". The transport keys (pause, step, seek, speed, next mark) are taken here; the
// others go to the view-model.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "helmtune/ground/view_model.hpp"
#include "replay.hpp"

namespace helmtune::ground {

class Terminal;

class Replayer {
 public:
  // `config.replay` should be set; `path` names the recording in the first event.
  Replayer(ReplayFile file, ViewModelConfig config, const std::string& path);

  // Runs the terminal loop until quit or SIGINT/SIGTERM (stop_on_signals()). Returns the exit
  // code.
  int run();

 private:
  void read_keys(const Terminal& terminal);
  bool transport_key(int ch);
  void catch_up();
  void note(double t_s, Severity severity, std::string text);

  std::vector<ReplayMessage> messages_;
  ReplayController controller_;
  ViewModelConfig config_;
  double window_s_;
  std::unique_ptr<ViewModel> vm_;
  std::size_t fed_ = 0;
  struct Note {
    double t_s;
    Severity severity;
    std::string text;
  };
  std::vector<Note> notes_;
};

}  // namespace helmtune::ground
