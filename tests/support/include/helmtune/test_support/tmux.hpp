// A terminal program under test in a detached tmux session on a tmux server of its own
// (-L socket, no config file): started at a given size, driven with send-keys, read with
// capture-pane. The server is killed when the session object goes.
#pragma once

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace helmtune::test_support {

class TmuxSession {
 public:
  explicit TmuxSession(std::string socket);
  ~TmuxSession();
  TmuxSession(const TmuxSession&) = delete;
  TmuxSession& operator=(const TmuxSession&) = delete;

  // True if tmux is installed.
  static bool available();

  // Runs the sh command line `command` (without $TMUX, so tmux inside it is not nested) in
  // a new session of `columns` x `rows`; false if tmux refused.
  bool start(const std::string& command, int columns, int rows);
  // send-keys with tmux key names ("Enter", "Space", "h").
  void keys(const std::string& tmux_keys);
  // send-keys -l: `text` typed literally.
  void type(const std::string& text);
  // The pane now; also kept as last_screen().
  std::string screen();
  const std::string& last_screen() const { return last_screen_; }

  // With this text set, waits give up as soon as it is on the screen (the program's exit
  // line), without waiting for the timeout.
  void give_up_on(std::string text) { give_up_text_ = std::move(text); }

  // Polls the screen every 100 ms until `pred` holds: the screen then, or nullopt on timeout.
  std::optional<std::string> wait_for(const std::function<bool(const std::string&)>& pred,
                                      std::chrono::milliseconds timeout);
  std::optional<std::string> wait_for_text(const std::string& text,
                                           std::chrono::milliseconds timeout);
  // Every one of `texts` on the screen at once.
  std::optional<std::string> wait_for_all(const std::vector<std::string>& texts,
                                          std::chrono::milliseconds timeout);

  // Kills the server and everything in it; also done by the destructor.
  void kill();

 private:
  std::string tmux() const;

  std::string socket_;
  std::string last_screen_;
  std::string give_up_text_;
};

}  // namespace helmtune::test_support
