#include "service_notify.hpp"

#include <systemd/sd-daemon.h>

namespace helmtune::agent {

ServiceNotifier::ServiceNotifier() {
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
    watchdog_period_s_ = static_cast<double>(usec) * 1e-6;
  }
}

void ServiceNotifier::ready(const std::string& status) {
  sd_notify(0, ("READY=1\nSTATUS=" + status).c_str());
}

void ServiceNotifier::step(double now_s) {
  if (!watchdog_enabled() || now_s - last_watchdog_s_ < watchdog_period_s_ / 2.0) return;
  last_watchdog_s_ = now_s;
  sd_notify(0, "WATCHDOG=1");
}

void ServiceNotifier::status(const std::string& text) { sd_notify(0, ("STATUS=" + text).c_str()); }

void ServiceNotifier::stopping(const std::string& status) {
  sd_notify(0, ("STOPPING=1\nSTATUS=" + status).c_str());
}

}  // namespace helmtune::agent
