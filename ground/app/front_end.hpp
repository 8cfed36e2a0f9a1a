// What the live station and the replayer share: the clocks, the frame pacing, the stop flag
// set by SIGINT/SIGTERM, and the front end's own events on the screen.
#pragma once

#include <chrono>
#include <cstdint>
#include <ctime>
#include <string>

namespace helmtune::ground {

using Clock = std::chrono::steady_clock;

inline constexpr std::chrono::milliseconds kFramePeriod{100};

// Monotonic time: the view-model's "now" in the live station.
double mono_s();
// CLOCK_MONOTONIC in ns: the stamp of commands and heartbeats.
std::int64_t mono_ns();
// Wall-clock minus monotonic time [s]: turns event times into wall-clock times.
double wall_minus_mono_s();
// Log time of the recordings: ns since the Unix epoch.
std::uint64_t unix_ns();
// "HH:MM:SS" of `now` in local time.
std::string clock_text(std::time_t now = std::time(nullptr));

// After this, SIGINT and SIGTERM end the loops at the next frame.
void stop_on_signals();
bool stop_requested();

// Moves `next_frame` one frame period on and sleeps until then; when behind (suspended) the
// next frame starts now, so that no burst of frames follows.
void wait_for_next_frame(Clock::time_point& next_frame);

}  // namespace helmtune::ground
