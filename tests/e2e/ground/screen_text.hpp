// Reading a captured tmux pane of helmtune-ground: its lines, and lines holding given words.
#pragma once

#include <cctype>
#include <initializer_list>
#include <sstream>
#include <string>
#include <vector>

namespace helmtune::ground_e2e {

inline std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

inline std::vector<std::string> lines_of(const std::string& screen) {
  std::vector<std::string> lines;
  std::istringstream in(screen);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// A line holding every word (case-insensitive).
inline bool has_line_with(const std::string& screen, std::initializer_list<const char*> words) {
  for (const std::string& line : lines_of(screen)) {
    const std::string l = lower(line);
    bool all = true;
    for (const char* w : words) all = all && l.find(lower(w)) != std::string::npos;
    if (all) return true;
  }
  return false;
}

}  // namespace helmtune::ground_e2e
