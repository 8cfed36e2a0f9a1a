// The ncurses terminal of the station and the replayer: initscr() .. endwin(), and the keys.
#pragma once

#include <optional>

namespace helmtune::ground {

// initscr() .. endwin(), also when the loop ends by an exception. Keys are read without
// waiting; colours are set up unless the terminal has none or NO_COLOR is set.
class Terminal {
 public:
  Terminal();
  ~Terminal();
  Terminal(const Terminal&) = delete;
  Terminal& operator=(const Terminal&) = delete;

  bool color() const { return color_; }
  // The next key pressed (ncurses code); nullopt when none is pending.
  std::optional<int> read_key() const;
  // The terminal's width in columns.
  int columns() const;

 private:
  bool color_ = false;
};

// ncurses key -> view-model key code; nullopt for keys the view-model does not take.
std::optional<int> map_key(int ch);

}  // namespace helmtune::ground
