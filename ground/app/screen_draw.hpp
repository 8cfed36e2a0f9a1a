// ncurses drawing of the view-model's Screen on stdscr: header, heading, rudder, relay,
// identification, gains and events panels, footer, and overlays as a centred box. Two columns
// when the terminal is at least 120 columns wide, stacked and abbreviated below (80x24 works).
// Without colour, severity shows as bold/reverse and text markers ("!!" alarm, "!" warning).
// Standing alarms share one style in the header; old values (link lost) are drawn dimmed.
#pragma once

#include <string>

#include "helmtune/ground/view_model.hpp"

namespace helmtune::ground {

struct DrawContext {
  bool color = false;              // colour pairs from init_colors()
  double now_s = 0.0;              // local monotonic time: the charts' right edge
  double chart_window_s = 180.0;   // the charts' width in time
  double wall_minus_mono_s = 0.0;  // turns event times into wall-clock times
  std::string clock;               // "HH:MM:SS", shown at the right of the header
  bool bell = true;                // ring (or flash) when a new alarm is raised
};

// After initscr(): sets up the colour pairs unless the terminal has no colours or NO_COLOR is
// set. Returns whether colour is used.
bool init_colors();

// beep() (flash() when the terminal cannot beep) once when Screen::alarms_raised grew since
// the last call, if ctx.bell; draw_screen calls it each frame.
void ring_new_alarms(const Screen& s, const DrawContext& ctx);

// erase(), draws everything, then wnoutrefresh() + doupdate(): no full clear, no flicker.
void draw_screen(const Screen& s, const DrawContext& ctx);

}  // namespace helmtune::ground
