#include "front_end.hpp"

#include <atomic>
#include <csignal>
#include <thread>

namespace helmtune::ground {
namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_signal(int /*signal*/) { g_stop.store(true); }

}  // namespace

double mono_s() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

std::int64_t mono_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

double wall_minus_mono_s() {
  const double wall =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  return wall - mono_s();
}

std::uint64_t unix_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

std::string clock_text(std::time_t now) {
  std::tm tm{};
  localtime_r(&now, &tm);
  char buffer[16];
  std::strftime(buffer, sizeof buffer, "%H:%M:%S", &tm);
  return buffer;
}

void stop_on_signals() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

bool stop_requested() { return g_stop.load(); }

void wait_for_next_frame(Clock::time_point& next_frame) {
  next_frame += kFramePeriod;
  const auto late = Clock::now();
  if (next_frame < late) next_frame = late;
  std::this_thread::sleep_until(next_frame);
}

}  // namespace helmtune::ground
