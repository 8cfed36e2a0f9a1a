// The agent as a systemd service (config/systemd/helmtune-agent.service, Type=notify): READY
// once it is up, WATCHDOG from the control loop, STATUS for `systemctl status`, STOPPING on the
// way out. Outside systemd (no NOTIFY_SOCKET) every call does nothing.
#pragma once

#include <cstdint>
#include <string>

namespace helmtune::agent {

class ServiceNotifier {
 public:
  ServiceNotifier();

  bool watchdog_enabled() const { return watchdog_period_s_ > 0.0; }
  // The watchdog period systemd asks for (WatchdogSec), 0 without one.
  double watchdog_period_s() const { return watchdog_period_s_; }

  void ready(const std::string& status);
  // Called every control step with a monotonic time; sends WATCHDOG=1 at most every half
  // period, so a loop that stops stepping is killed after WatchdogSec.
  void step(double now_s);
  void status(const std::string& text);
  void stopping(const std::string& status);

 private:
  double watchdog_period_s_ = 0.0;
  double last_watchdog_s_ = -1e300;
};

}  // namespace helmtune::agent
