#include "terminal.hpp"

#include <curses.h>

#include <clocale>

#include "helmtune/ground/view_model.hpp"
#include "screen_draw.hpp"

namespace helmtune::ground {

Terminal::Terminal() {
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

Terminal::~Terminal() { endwin(); }

std::optional<int> Terminal::read_key() const {
  const int ch = getch();
  if (ch == ERR) return std::nullopt;
  return ch;
}

int Terminal::columns() const { return COLS; }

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

}  // namespace helmtune::ground
