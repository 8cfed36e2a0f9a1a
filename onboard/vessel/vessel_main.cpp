// helmtune-vessel: the simulated vessel as its own process, for rehearsing a trial at the
// desk. It serves the agent the boat's devices: an NMEA 0183 compass, GNSS receiver and shaft
// tachometer on a pty (and/or UDP), and a Pololu Maestro servo controller on another pty,
// whose rudder channel steers the vessel. Runs in real time on CLOCK_MONOTONIC, at absolute
// deadlines, until --duration or SIGINT/SIGTERM.
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <exception>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "helmtune/agent/config.hpp"
#include "helmtune/trial.hpp"
#include "helmtune/version.hpp"
#include "helmtune/vessel/hil_vessel.hpp"
#include "helmtune/vessel/pty_device.hpp"

namespace {

using helmtune::vessel::HilVessel;
using helmtune::vessel::HilVesselConfig;
using helmtune::vessel::PtyDevice;

constexpr int kUsageExit = 2;
constexpr double kResyncLagS = 1.0;  // behind by more than this: skip ahead, do not race

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_signal(int /*signal*/) { g_stop.store(true); }

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;  // no SA_RESTART: a wait ends with EINTR
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

struct Options {
  std::string config_path;
  std::string nmea_pty;
  std::string nmea_udp;
  std::string maestro_pty;
  int maestro_channel = 0;
  double centre_us = 1500.0;
  double us_per_deg = 20.0;
  int sign = 1;
  int feedback_channel = -1;
  double feedback_centre = 512.0;
  double feedback_counts_per_deg = 8.0;
  double sog_kn = 3.0;
  double lat_deg = 45.0;
  double lon_deg = 14.0;
  double n2_per_rpm2 = 1.6e-5;
  double duration_s = 0.0;
  std::optional<std::uint64_t> seed;
  double status_every_s = 0.0;
};

void configure(CLI::App& app, Options& o) {
  app.description(
      "The simulated vessel as its own process (hardware in the loop): NMEA 0183 heading (HDT "
      "at the compass rate), position (RMC) and shaft speed (RPM) at 1 Hz, and a Pololu Maestro "
      "whose servo channel steers the rudder.\nExit codes: 0 done, 1 failure while running, 2 "
      "bad option or config.");
  app.add_option("--config", o.config_path,
                 "Agent config: its simulation, rudder, compass and propeller_n2_v give the "
                 "vessel (default: the built-in Charlie)");
  app.add_option("--nmea-pty", o.nmea_pty, "Serve NMEA on a pty, this path a symlink to it");
  app.add_option("--nmea-udp", o.nmea_udp, "Send each NMEA sentence as a datagram to HOST:PORT");
  app.add_option("--maestro-pty", o.maestro_pty, "Serve the Maestro on a pty, this path a symlink");
  app.add_option("--maestro-channel", o.maestro_channel, "Maestro channel of the rudder servo")
      ->check(CLI::Range(0, 23))
      ->capture_default_str();
  app.add_option("--centre-us", o.centre_us, "Pulse width at rudder 0 [us]")
      ->check(CLI::Range(1.0, 4095.75))
      ->capture_default_str();
  app.add_option("--us-per-deg", o.us_per_deg, "Pulse width per rudder degree [us/deg]")
      ->check(CLI::Range(1e-3, 1e3))
      ->capture_default_str();
  app.add_option("--sign", o.sign, "1 or -1: the rudder direction of a longer pulse")
      ->check(CLI::IsMember({1, -1}))
      ->capture_default_str();
  app.add_option("--feedback-channel", o.feedback_channel,
                 "Maestro input channel of a rudder-angle potentiometer (-1: none)")
      ->check(CLI::Range(-1, 23))
      ->capture_default_str();
  app.add_option("--feedback-centre", o.feedback_centre, "Feedback counts at rudder 0")
      ->check(CLI::Range(0.0, 1023.0))
      ->capture_default_str();
  app.add_option("--feedback-counts-per-deg", o.feedback_counts_per_deg,
                 "Feedback counts per rudder degree")
      ->check(CLI::Range(1e-3, 1023.0))
      ->capture_default_str();
  app.add_option("--sog-kn", o.sog_kn, "Speed over ground [kn], along the true heading")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--lat", o.lat_deg, "Start latitude [deg], north positive")
      ->check(CLI::Range(-90.0, 90.0))
      ->capture_default_str();
  app.add_option("--lon", o.lon_deg, "Start longitude [deg], east positive")
      ->check(CLI::Range(-180.0, 180.0))
      ->capture_default_str();
  app.add_option("--n2-per-rpm2", o.n2_per_rpm2, "Propeller n^2 [V] per rpm^2 (RPM sentence)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--duration", o.duration_s, "Seconds to run (0: until SIGINT or SIGTERM)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--seed", o.seed, "Random seed (overrides the config's simulation.seed)");
  app.add_option("--status-every", o.status_every_s,
                 "Print a line of state every this many seconds (0: never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

HilVesselConfig hil_config(const Options& o) {
  HilVesselConfig c;
  if (o.config_path.empty()) {
    c.vessel = helmtune::charlie_vessel();
  } else {
    try {
      c.vessel = helmtune::agent::load_config(o.config_path).simulation;
    } catch (const std::exception& e) {
      throw UsageError("--config " + o.config_path + ": " + e.what());
    }
  }
  if (o.seed) c.vessel.seed = *o.seed;
  if (o.nmea_pty.empty() && o.nmea_udp.empty() && o.maestro_pty.empty()) {
    throw UsageError("nothing to serve: give --nmea-pty, --nmea-udp or --maestro-pty");
  }
  if (!o.nmea_pty.empty() && o.nmea_pty == o.maestro_pty) {
    throw UsageError("--nmea-pty and --maestro-pty must differ, both are " + o.nmea_pty);
  }
  if (o.feedback_channel == o.maestro_channel) {
    throw UsageError("--feedback-channel must differ from --maestro-channel, both are " +
                     std::to_string(o.maestro_channel));
  }
  c.maestro_channel = o.maestro_channel;
  c.centre_us = o.centre_us;
  c.us_per_deg = o.us_per_deg;
  c.sign = o.sign;
  c.feedback_channel = o.feedback_channel;
  c.feedback_centre_counts = o.feedback_centre;
  c.feedback_counts_per_deg = o.feedback_counts_per_deg;
  c.sog_mps = o.sog_kn * helmtune::vessel::kMpsPerKnot;
  c.start_lat_deg = o.lat_deg;
  c.start_lon_deg = o.lon_deg;
  c.n2_per_rpm2 = o.n2_per_rpm2;
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  return c;
}

// NMEA over UDP: one datagram per sentence. Send failures (nobody listening) are counted.
class UdpSender {
 public:
  explicit UdpSender(const std::string& host_port) {
    helmtune::vessel::HostPort hp;
    try {
      hp = helmtune::vessel::parse_host_port(host_port);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--nmea-udp ") + e.what());
    }
    addrinfo hints{};
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_DGRAM;
    addrinfo* found = nullptr;
    const int rc = ::getaddrinfo(hp.host.c_str(), std::to_string(hp.port).c_str(), &hints, &found);
    if (rc != 0) {
      throw UsageError("--nmea-udp " + host_port + ": cannot resolve '" + hp.host +
                       "': " + ::gai_strerror(rc));
    }
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    const bool ok = fd_ >= 0 && ::connect(fd_, found->ai_addr, found->ai_addrlen) == 0;
    const int err = errno;
    ::freeaddrinfo(found);
    if (!ok) {
      throw std::runtime_error("--nmea-udp " + host_port + ": " + std::strerror(err));
    }
    text_ = host_port;
  }
  ~UdpSender() {
    if (fd_ >= 0) ::close(fd_);
  }
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;

  void send(const std::string& datagram) {
    if (::send(fd_, datagram.data(), datagram.size(), 0) < 0) ++failed_;
  }
  const std::string& text() const { return text_; }
  std::uint64_t failed() const { return failed_; }

 private:
  int fd_ = -1;
  std::string text_;
  std::uint64_t failed_ = 0;
};

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

double utc_unix_s() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

timespec to_timespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}

// Answers the Maestro's host until the deadline (CLOCK_MONOTONIC [ns]) or a signal.
void serve_until(std::int64_t deadline_ns, HilVessel& hil, PtyDevice* maestro) {
  while (!g_stop.load()) {
    const std::int64_t now_ns = monotonic_ns();
    if (now_ns >= deadline_ns) return;
    if (maestro == nullptr) {
      const timespec deadline = to_timespec(deadline_ns);
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr);
      continue;
    }
    pollfd pfd{maestro->master_fd(), POLLIN, 0};
    const timespec wait = to_timespec(deadline_ns - now_ns);
    if (ppoll(&pfd, 1, &wait, nullptr) <= 0) continue;  // timeout or signal
    if ((pfd.revents & POLLIN) != 0) {
      const std::string bytes = maestro->read_available();
      if (!bytes.empty()) {
        maestro->write_some(hil.maestro_input(bytes));
        continue;
      }
    }
    // Hung up (no host): nothing to serve until the device is renewed after this tick.
    const timespec deadline = to_timespec(deadline_ns);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr);
  }
}

void report_renewal(const char* what, const PtyDevice& pty) {
  std::printf("helmtune-vessel: %s host closed %s; renewed (-> %s)\n", what, pty.link().c_str(),
              pty.slave_path().c_str());
  std::fflush(stdout);
}

int run(const Options& o) {
  const HilVesselConfig config = hil_config(o);
  HilVessel hil(config);
  std::unique_ptr<PtyDevice> nmea;
  std::unique_ptr<PtyDevice> maestro;
  std::unique_ptr<UdpSender> udp;
  const auto open_pty = [](const char* option, const std::string& link) {
    try {
      return std::make_unique<PtyDevice>(link);
    } catch (const std::runtime_error& e) {
      throw UsageError(std::string(option) + " " + link + ": " + e.what());
    }
  };
  if (!o.nmea_pty.empty()) nmea = open_pty("--nmea-pty", o.nmea_pty);
  if (!o.maestro_pty.empty()) maestro = open_pty("--maestro-pty", o.maestro_pty);
  if (!o.nmea_udp.empty()) udp = std::make_unique<UdpSender>(o.nmea_udp);

  std::string serving;
  const auto add = [&serving](const std::string& part) {
    serving += (serving.empty() ? "" : ", ") + part;
  };
  if (nmea) add("NMEA on " + nmea->link() + " (-> " + nmea->slave_path() + ")");
  if (udp) add("NMEA to udp " + udp->text());
  if (maestro) {
    add("Maestro on " + maestro->link() + " (-> " + maestro->slave_path() + ", servo channel " +
        std::to_string(config.maestro_channel) +
        (config.feedback_channel >= 0
             ? ", feedback channel " + std::to_string(config.feedback_channel)
             : std::string()) +
        ")");
  }
  std::printf("helmtune-vessel: %s; compass %.3g Hz, step %.3g s, seed %llu\n", serving.c_str(),
              config.vessel.compass.rate_hz, hil.tick_s(),
              static_cast<unsigned long long>(config.vessel.seed));
  std::fflush(stdout);

  const double tick_s = hil.tick_s();
  const std::int64_t t0_ns = monotonic_ns();
  std::uint64_t ticks = 0;
  std::uint64_t skipped = 0;
  double next_status_s = o.status_every_s;
  std::uint64_t dropped_bytes = 0;
  while (!g_stop.load()) {
    const auto deadline_ns = t0_ns + std::llround(static_cast<double>(ticks + 1) * tick_s * 1e9);
    serve_until(deadline_ns, hil, maestro.get());
    if (g_stop.load()) break;
    ++ticks;
    for (const std::string& sentence : hil.advance(tick_s, utc_unix_s())) {
      if (nmea) dropped_bytes += sentence.size() - nmea->write_some(sentence);
      if (udp) udp->send(sentence);
    }
    if (nmea) {
      // What the host sends the sensors is read and dropped, a bounded amount per tick.
      for (int i = 0; i < 16 && !nmea->read_available().empty(); ++i) {
      }
      if (nmea->service()) report_renewal("NMEA", *nmea);
    }
    if (maestro && maestro->service()) report_renewal("Maestro", *maestro);
    if (o.status_every_s > 0.0 && hil.time_s() >= next_status_s - 1e-9) {
      next_status_s += o.status_every_s;
      std::printf("%s\n", hil.status_line().c_str());
      std::fflush(stdout);
    }
    if (o.duration_s > 0.0 && static_cast<double>(ticks) * tick_s >= o.duration_s - 1e-9) break;
    // Far behind (the machine stalled): skip the lost time instead of racing through it.
    const double lag_s = 1e-9 * static_cast<double>(monotonic_ns() - deadline_ns);
    if (lag_s > kResyncLagS) {
      const auto lost = static_cast<std::uint64_t>(lag_s / tick_s);
      ticks += lost;
      skipped += lost;
    }
  }
  std::printf(
      "helmtune-vessel: stopped at t=%.1f s (%llu compass sentences, %llu NMEA bytes "
      "dropped, %llu ticks skipped)\n",
      hil.time_s(), static_cast<unsigned long long>(hil.counters().hdt),
      static_cast<unsigned long long>(dropped_bytes), static_cast<unsigned long long>(skipped));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("helmtune-vessel");
  app.set_version_flag("--version", helmtune::version_text("helmtune-vessel"));
  Options options;
  configure(app, options);
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "helmtune-vessel: %s\nRun with --help for the options.\n", e.what());
    return kUsageExit;
  }
  install_signal_handlers();
  try {
    return run(options);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "helmtune-vessel: %s\n", e.what());
    return kUsageExit;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "helmtune-vessel: %s\n", e.what());
    return 1;
  }
}
