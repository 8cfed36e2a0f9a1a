// Numbers in the messages common/ writes for people: fixed decimals, percentages.
#pragma once

#include <cmath>
#include <iomanip>
#include <sstream>
#include <string>

namespace helmtune {

inline std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

// A fraction as "12.3 %"; "inf" when not finite.
inline std::string percent(double fraction) {
  return std::isfinite(fraction) ? fixed(100.0 * fraction, 1) + " %" : "inf";
}

}  // namespace helmtune
