// Angle helpers. Every heading difference in helmtune goes through wrap_pi().
#pragma once

#include <cmath>
#include <numbers>

namespace helmtune {

inline constexpr double kPi = std::numbers::pi;

constexpr double deg_to_rad(double deg) { return deg * kPi / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / kPi; }

// Wraps an angle to (-pi, pi].
inline double wrap_pi(double angle_rad) {
  double a = std::remainder(angle_rad, 2.0 * kPi);  // [-pi, pi]
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

// Wraps an angle to [0, 2 pi): compass convention.
inline double wrap_2pi(double angle_rad) {
  double a = std::fmod(angle_rad, 2.0 * kPi);
  if (a < 0.0) a += 2.0 * kPi;
  if (a >= 2.0 * kPi) a = 0.0;
  return a;
}

// Shortest signed rotation from `from_rad` to `to_rad`, in (-pi, pi].
inline double heading_error(double to_rad, double from_rad) { return wrap_pi(to_rad - from_rad); }

}  // namespace helmtune
