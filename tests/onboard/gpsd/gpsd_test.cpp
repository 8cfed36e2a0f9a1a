// The gpsd client against a real gpsd: each test starts its own daemon (read-only, on a port
// of its own) on a pty whose master side the test feeds with NMEA: a heading at 5 Hz and RMC
// at 1 Hz with a valid fix, 3.0 kn, course 77.0. Heading, speed, course, stamps and counters;
// gpsd killed and restarted on the same port; heading from the track; the device filter;
// the HE talker that gpsd 3.22 drops; no daemon; bad configuration.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <functional>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "helmtune/gpsd/gpsd_client.hpp"
#include "helmtune/test_support/process.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/test_support/shell.hpp"

namespace helmtune::gpsd {

// Readable enum values in failure messages.
void PrintTo(PollStatus s, std::ostream* os) { *os << to_string(s); }
void PrintTo(FixMode m, std::ostream* os) { *os << to_string(m); }
void PrintTo(HeadingSource h, std::ostream* os) { *os << to_string(h); }

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using test_support::ChildProcess;
using test_support::ScratchDir;

constexpr double kKnotMps = 1852.0 / 3600.0;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string gpsd_program() {
  if (fs::exists("/usr/sbin/gpsd")) return "/usr/sbin/gpsd";
  return test_support::have_program("gpsd") ? "gpsd" : "";
}

// "$body*hh\r\n" with the NMEA checksum (XOR of the bytes between '$' and '*').
std::string nmea(const std::string& body) {
  unsigned char sum = 0;
  for (const char c : body) sum = static_cast<unsigned char>(sum ^ static_cast<unsigned char>(c));
  char tail[8];
  std::snprintf(tail, sizeof(tail), "*%02X\r\n", static_cast<unsigned>(sum));
  return "$" + body + tail;
}

// An RMC with a valid fix at the current UTC time.
std::string rmc(double speed_kn, double course_deg) {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char body[128];
  std::snprintf(body, sizeof(body),
                "GPRMC,%02d%02d%02d.00,A,4807.038,N,01131.000,E,%.1f,%.1f,%02d%02d%02d,,,A",
                utc.tm_hour, utc.tm_min, utc.tm_sec, speed_kn, course_deg, utc.tm_mday,
                utc.tm_mon + 1, utc.tm_year % 100);
  return nmea(body);
}

// A pty: the test writes to the master, gpsd reads the slave. The test keeps the slave open
// (raw) so that the master never sees a hangup while gpsd is down.
class Pty {
 public:
  Pty() {
    master_ = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0) {
      throw std::runtime_error("cannot create a pty");
    }
    char name[128];
    if (ptsname_r(master_, name, sizeof(name)) != 0) throw std::runtime_error("no pty name");
    slave_path_ = name;
    slave_ = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (slave_ < 0) throw std::runtime_error("cannot open " + slave_path_);
    termios t{};
    tcgetattr(slave_, &t);
    cfmakeraw(&t);
    tcsetattr(slave_, TCSANOW, &t);
  }
  ~Pty() {
    ::close(slave_);
    ::close(master_);
  }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;

  const std::string& slave_path() const { return slave_path_; }
  // Writes what fits; a full buffer (nobody reading) drops the rest.
  void write(const std::string& bytes) const {
    [[maybe_unused]] const ssize_t n = ::write(master_, bytes.data(), bytes.size());
  }
  // Drops what piled up while nobody read.
  void flush() const { tcflush(slave_, TCIOFLUSH); }

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_path_;
};

// Writes `heading_body` (e.g. "HCHDT,123.4,T"; "" for none) at 5 Hz and an RMC at 1 Hz.
class Feeder {
 public:
  Feeder(const Pty& pty, std::string heading_body, double speed_kn, double course_deg)
      : thread_([this, &pty, heading_body, speed_kn, course_deg] {
          for (int tick = 0; !stop_; ++tick) {
            if (!heading_body.empty()) pty.write(nmea(heading_body));
            if (tick % 5 == 0) pty.write(rmc(speed_kn, course_deg));
            std::this_thread::sleep_for(std::chrono::milliseconds(200));
          }
        }) {}
  ~Feeder() {
    stop_ = true;
    thread_.join();
  }
  Feeder(const Feeder&) = delete;
  Feeder& operator=(const Feeder&) = delete;

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

bool port_free(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) == 0;
  ::close(fd);
  return ok;
}

bool port_listening(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) == 0;
  ::close(fd);
  return ok;
}

// A free loopback port derived from the pid, so that parallel test processes differ.
int free_port() {
  const int base = 20000 + static_cast<int>(::getpid() % 20000);
  for (int i = 0; i < 200; ++i) {
    const int port = 20000 + (base - 20000 + i * 97) % 20000;
    if (port_free(port)) return port;
  }
  throw std::runtime_error("no free port");
}

// gpsd in the foreground, read-only, on `port`, reading `device`.
class Gpsd {
 public:
  Gpsd(const ScratchDir& dir, int port, std::string device)
      : dir_(dir), port_(port), device_(std::move(device)) {}

  // Starts it and waits up to 5 s for its port.
  bool start() {
    const fs::path sock = dir_.file("gpsd.sock");
    std::error_code ec;
    fs::remove(sock, ec);
    process_ = ChildProcess({gpsd_program(), "-N", "-n", "-b", "-S", std::to_string(port_), "-F",
                             sock.string(), device_},
                            dir_.file("gpsd.log"));
    const auto t0 = Clock::now();
    while (seconds_since(t0) < 5.0) {
      if (port_listening(port_)) return true;
      if (!process_.running()) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  void kill() { process_.stop(SIGKILL); }
  std::string log() const { return test_support::read_file(dir_.file("gpsd.log")); }

 private:
  const ScratchDir& dir_;
  int port_;
  std::string device_;
  ChildProcess process_;
};

// Polls every client (100 ms each) until `done` or `timeout_s`; true if done.
bool poll_until(const std::vector<GpsdClient*>& clients, const std::function<bool()>& done,
                double timeout_s) {
  const auto t0 = Clock::now();
  while (seconds_since(t0) < timeout_s) {
    for (GpsdClient* c : clients) c->poll(100);
    if (done()) return true;
  }
  return done();
}

GpsdClientConfig local(int port, std::string device = {}) {
  GpsdClientConfig c;
  c.host = "127.0.0.1";
  c.port = std::to_string(port);
  c.device = std::move(device);
  return c;
}

class GpsdTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (gpsd_program().empty()) GTEST_SKIP() << "gpsd is not installed (./dev installs it)";
    port_ = free_port();
  }

  ScratchDir dir_{"helmtune-gpsd"};
  Pty pty_;
  int port_ = 0;
};

TEST_F(GpsdTest, HeadingSpeedAndCourseArriveThenALostDaemonIsReportedAndReconnected) {
  Gpsd gpsd(dir_, port_, pty_.slave_path());
  ASSERT_TRUE(gpsd.start()) << gpsd.log();
  GpsdClient client(local(port_, pty_.slave_path()));
  std::string error = "unset";
  ASSERT_TRUE(client.connect(&error)) << error;
  EXPECT_EQ(error, "");
  EXPECT_TRUE(client.connected());
  EXPECT_EQ(client.counters().connects, 1u);
  EXPECT_EQ(client.counters().reconnects, 0u);

  // Without NMEA gpsd only answers the WATCH; then a poll is idle for its whole timeout.
  poll_until(
      {&client}, [&] { return client.counters().reports >= 3; }, 3.0);
  while (client.poll(0) == PollStatus::kData) {
  }
  auto t0 = Clock::now();
  EXPECT_EQ(client.poll(200), PollStatus::kIdle);
  EXPECT_GE(seconds_since(t0), 0.19);
  EXPECT_LT(seconds_since(t0), 0.35);
  EXPECT_FALSE(client.heading().has_value());
  EXPECT_FALSE(client.speed_over_ground().has_value());
  EXPECT_EQ(client.fix_mode(), FixMode::kNotSeen);

  Feeder feeder(pty_, "HCHDT,123.4,T", 3.0, 77.0);
  t0 = Clock::now();
  ASSERT_TRUE(poll_until(
      {&client},
      [&] { return client.heading() && client.speed_over_ground() && client.course_over_ground(); },
      8.0))
      << gpsd.log();
  EXPECT_LT(seconds_since(t0), 5.0);

  const Heading h = *client.heading();
  EXPECT_NEAR(h.heading_deg, 123.4, 0.05);
  EXPECT_EQ(h.source, HeadingSource::kAttitude);
  const GroundValue sog = *client.speed_over_ground();
  const GroundValue cog = *client.course_over_ground();
  EXPECT_NEAR(sog.value, 3.0 * kKnotMps, 0.01);
  EXPECT_NEAR(sog.value, 1.543, 0.01);
  EXPECT_NEAR(cog.value, 77.0, 0.05);
  EXPECT_EQ(sog.mode, FixMode::k2d);  // RMC alone is a 2D fix
  EXPECT_EQ(client.fix_mode(), FixMode::k2d);
  EXPECT_EQ(sog.seq, cog.seq);
  const double utc_now_s = static_cast<double>(std::time(nullptr));
  EXPECT_NEAR(static_cast<double>(sog.fix_time_ns) * 1e-9, utc_now_s, 5.0);

  // Stamps on this machine's monotonic clock, at arrival; sequence numbers count up.
  const std::int64_t now_ns = monotonic_now_ns();
  EXPECT_LE(h.stamp_ns, now_ns);
  EXPECT_GT(h.stamp_ns, now_ns - 500'000'000);
  EXPECT_LE(sog.stamp_ns, now_ns);
  EXPECT_GT(sog.stamp_ns, now_ns - 1'500'000'000);
  std::uint64_t last_seq = h.seq;
  std::int64_t last_stamp = h.stamp_ns;
  const std::uint64_t headings_before = client.counters().heading_updates;
  const std::uint64_t tpv_before = client.counters().tpv_updates;
  t0 = Clock::now();
  while (seconds_since(t0) < 2.0) {
    client.poll(100);
    const Heading& now = *client.heading();
    if (now.seq != last_seq) {
      EXPECT_GT(now.seq, last_seq);
      EXPECT_GE(now.stamp_ns, last_stamp);
      EXPECT_NEAR(now.heading_deg, 123.4, 0.05);
      last_seq = now.seq;
      last_stamp = now.stamp_ns;
    }
  }
  const GpsdCounters& c = client.counters();
  EXPECT_GE(c.heading_updates - headings_before, 6u);  // 10 sent in 2 s at 5 Hz
  EXPECT_LE(c.heading_updates - headings_before, 12u);
  EXPECT_GE(c.tpv_updates - tpv_before, 1u);
  EXPECT_EQ(client.heading()->seq, c.heading_updates);
  EXPECT_GE(c.reports, c.heading_updates + c.tpv_updates);
  EXPECT_EQ(c.filtered, 0u);
  EXPECT_EQ(c.errors, 0u);
  EXPECT_EQ(client.last_error(), "");

  // The daemon dies: the next polls say so within 2 s, none of them hanging.
  gpsd.kill();
  t0 = Clock::now();
  double longest_poll_s = 0.0;
  PollStatus status = PollStatus::kData;
  while (seconds_since(t0) < 3.0 && status != PollStatus::kLost) {
    const auto p0 = Clock::now();
    status = client.poll(100);
    longest_poll_s = std::max(longest_poll_s, seconds_since(p0));
  }
  EXPECT_EQ(status, PollStatus::kLost);
  EXPECT_LT(seconds_since(t0), 2.0);
  EXPECT_LT(longest_poll_s, 0.3);
  EXPECT_FALSE(client.connected());
  EXPECT_EQ(client.counters().errors, 1u);
  EXPECT_EQ(client.last_error(),
            "gpsd at 127.0.0.1:" + std::to_string(port_) + " closed the connection");
  t0 = Clock::now();
  EXPECT_EQ(client.poll(500), PollStatus::kDisconnected);
  EXPECT_LT(seconds_since(t0), 0.05);
  EXPECT_NEAR(client.heading()->heading_deg, 123.4, 0.05);  // kept, with its old stamp

  // While it is down a reconnect fails and is counted.
  EXPECT_FALSE(client.connect(&error));
  EXPECT_NE(error.find("cannot connect to gpsd at 127.0.0.1:" + std::to_string(port_)),
            std::string::npos)
      << error;
  EXPECT_EQ(client.counters().errors, 2u);
  EXPECT_EQ(client.counters().reconnects, 0u);

  // Back on the same port: connect() again, data flows, one reconnect.
  pty_.flush();
  ASSERT_TRUE(gpsd.start()) << gpsd.log();
  ASSERT_TRUE(client.connect(&error)) << error;
  EXPECT_EQ(client.counters().connects, 2u);
  EXPECT_EQ(client.counters().reconnects, 1u);
  const std::uint64_t seq_before = client.heading()->seq;
  const std::uint64_t tpv_at_reconnect = client.counters().tpv_updates;
  ASSERT_TRUE(poll_until(
      {&client},
      [&] {
        return client.heading()->seq >= seq_before + 3 &&
               client.counters().tpv_updates > tpv_at_reconnect;
      },
      6.0))
      << gpsd.log();
  EXPECT_NEAR(client.heading()->heading_deg, 123.4, 0.05);
  EXPECT_GT(client.heading()->stamp_ns, now_ns);
  EXPECT_NEAR(client.speed_over_ground()->value, 1.543, 0.01);
  EXPECT_EQ(client.counters().errors, 2u);
}

TEST_F(GpsdTest, HeadingFromTheTrackAboveTheSpeedThresholdAndTheDeviceFilter) {
  Gpsd gpsd(dir_, port_, pty_.slave_path());
  ASSERT_TRUE(gpsd.start()) << gpsd.log();
  GpsdClientConfig fast = local(port_);
  fast.heading_from_track = true;
  fast.track_min_speed_mps = 1.0;  // below 1.543 m/s
  GpsdClientConfig slow = fast;
  slow.track_min_speed_mps = 2.0;  // above it
  GpsdClient by_track(fast);
  GpsdClient too_slow(slow);
  GpsdClient other_device(local(port_, "/dev/helmtune-no-such-gps"));
  std::string error;
  ASSERT_TRUE(by_track.connect(&error)) << error;
  ASSERT_TRUE(too_slow.connect(&error)) << error;
  ASSERT_TRUE(other_device.connect(&error)) << error;

  Feeder feeder(pty_, "HCHDT,123.4,T", 3.0, 77.0);
  ASSERT_TRUE(poll_until(
      {&by_track, &too_slow, &other_device},
      [&] {
        return by_track.counters().heading_updates >= 2 && too_slow.counters().tpv_updates >= 2 &&
               other_device.counters().errors >= 1;
      },
      8.0))
      << gpsd.log();

  // The track, not the 123.4 of ATT, is the heading; one heading per TPV.
  ASSERT_TRUE(by_track.heading().has_value());
  EXPECT_NEAR(by_track.heading()->heading_deg, 77.0, 0.05);
  EXPECT_EQ(by_track.heading()->source, HeadingSource::kTrack);
  EXPECT_EQ(by_track.heading()->stamp_ns, by_track.course_over_ground()->stamp_ns);
  EXPECT_LE(by_track.counters().heading_updates, by_track.counters().tpv_updates);
  EXPECT_GE(by_track.counters().heading_updates + 1, by_track.counters().tpv_updates);

  // Too slow for the track to count: speed and course, no heading.
  EXPECT_FALSE(too_slow.heading().has_value());
  EXPECT_EQ(too_slow.counters().heading_updates, 0u);
  EXPECT_NEAR(too_slow.course_over_ground()->value, 77.0, 0.05);
  EXPECT_NEAR(too_slow.speed_over_ground()->value, 1.543, 0.01);

  // gpsd refuses to watch a device it does not have, and says so; nothing gets through.
  EXPECT_EQ(other_device.last_error(), "gpsd at 127.0.0.1:" + std::to_string(port_) +
                                           " reports: No such device as /dev/helmtune-no-such-gps");
  EXPECT_EQ(other_device.counters().tpv_updates, 0u);
  EXPECT_EQ(other_device.counters().heading_updates, 0u);
  EXPECT_FALSE(other_device.heading().has_value());
  EXPECT_TRUE(other_device.connected());
}

TEST_F(GpsdTest, WithTwoDevicesTheFilterKeepsOnlyTheConfiguredOne) {
  Pty second;
  const fs::path sock = dir_.file("gpsd.sock");
  ChildProcess gpsd({gpsd_program(), "-N", "-n", "-b", "-S", std::to_string(port_), "-F",
                     sock.string(), pty_.slave_path(), second.slave_path()},
                    dir_.file("gpsd.log"));
  const auto t0 = Clock::now();
  while (!port_listening(port_) && seconds_since(t0) < 5.0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(port_listening(port_)) << test_support::read_file(dir_.file("gpsd.log"));
  GpsdClient only_first(local(port_, pty_.slave_path()));
  GpsdClient every_device(local(port_));
  std::string error;
  ASSERT_TRUE(only_first.connect(&error)) << error;
  ASSERT_TRUE(every_device.connect(&error)) << error;

  // Half a period apart: started together, the two devices' headings would reach gpsd in the
  // same moment each time, and the newest (the one this client keeps) would always be one of
  // them.
  Feeder first_feeder(pty_, "HCHDT,123.4,T", 3.0, 77.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  Feeder second_feeder(second, "GPHDT,250.0,T", 6.0, 10.0);
  bool first_seen = false;
  bool second_seen = false;
  const auto t1 = Clock::now();
  while (seconds_since(t1) < 8.0 &&
         !(first_seen && second_seen && only_first.counters().tpv_updates >= 2)) {
    only_first.poll(50);
    every_device.poll(50);
    if (only_first.heading()) {
      EXPECT_NEAR(only_first.heading()->heading_deg, 123.4, 0.05);
    }
    if (only_first.course_over_ground()) {
      EXPECT_NEAR(only_first.course_over_ground()->value, 77.0, 0.05);
    }
    if (every_device.heading()) {
      const double h = every_device.heading()->heading_deg;
      first_seen = first_seen || std::abs(h - 123.4) < 0.05;
      second_seen = second_seen || std::abs(h - 250.0) < 0.05;
    }
  }
  EXPECT_TRUE(first_seen);
  EXPECT_TRUE(second_seen);
  EXPECT_GE(only_first.counters().tpv_updates, 2u);
  EXPECT_GE(only_first.counters().heading_updates, 5u);
  EXPECT_EQ(only_first.counters().errors, 0u);
  EXPECT_GT(every_device.counters().heading_updates, only_first.counters().heading_updates);
}

TEST_F(GpsdTest, Gpsd322DropsTheGyroTalkerHE) {
  // gpsd 3.22's lexer discards $HEHDT: with it alone there is no heading, only the fix. If this
  // fails, gpsd passes HE on now; the header's note on talkers needs updating.
  Gpsd gpsd(dir_, port_, pty_.slave_path());
  ASSERT_TRUE(gpsd.start()) << gpsd.log();
  GpsdClient client(local(port_));
  std::string error;
  ASSERT_TRUE(client.connect(&error)) << error;
  Feeder feeder(pty_, "HEHDT,123.4,T", 3.0, 77.0);
  ASSERT_TRUE(poll_until(
      {&client}, [&] { return client.counters().tpv_updates >= 2; }, 6.0))
      << gpsd.log();
  EXPECT_EQ(client.counters().heading_updates, 0u);
  EXPECT_FALSE(client.heading().has_value());
  EXPECT_NEAR(client.speed_over_ground()->value, 1.543, 0.01);
}

TEST(GpsdClientErrors, ConnectingWhereNothingListensFailsWithTheAddress) {
  const int port = free_port();
  GpsdClient client(local(port));
  std::string error;
  const auto t0 = Clock::now();
  EXPECT_FALSE(client.connect(&error));
  EXPECT_LT(seconds_since(t0), 1.0);
  EXPECT_EQ(error, "cannot connect to gpsd at 127.0.0.1:" + std::to_string(port) +
                       ": can't connect to host/port pair");
  EXPECT_EQ(client.last_error(), error);
  EXPECT_FALSE(client.connected());
  EXPECT_EQ(client.counters().errors, 1u);
  EXPECT_EQ(client.poll(500), PollStatus::kDisconnected);
  EXPECT_LT(seconds_since(t0), 1.0);
  EXPECT_FALSE(client.connect());
  EXPECT_EQ(client.counters().errors, 2u);
  EXPECT_EQ(client.counters().connects, 0u);
  EXPECT_EQ(client.counters().reconnects, 0u);
  EXPECT_EQ(client.counters().reports, 0u);
}

TEST(GpsdClientErrors, BadConfigurationIsRejectedNamingTheField) {
  const auto message = [](const std::function<void(GpsdClientConfig&)>& change) -> std::string {
    GpsdClientConfig c;
    change(c);
    try {
      GpsdClient client(c);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_EQ(message([](GpsdClientConfig&) {}), "accepted");
  EXPECT_EQ(message([](GpsdClientConfig& c) { c.host = ""; }),
            "gpsd.host must be a host name or address without spaces, got \"\"");
  EXPECT_EQ(message([](GpsdClientConfig& c) { c.host = "shared memory"; }),
            "gpsd.host must be a host name or address without spaces, got \"shared memory\"");
  EXPECT_EQ(message([](GpsdClientConfig& c) { c.port = "gpsd"; }),
            "gpsd.port must be a number in [1, 65535], got \"gpsd\"");
  EXPECT_EQ(message([](GpsdClientConfig& c) { c.port = "0"; }),
            "gpsd.port must be a number in [1, 65535], got \"0\"");
  EXPECT_EQ(message([](GpsdClientConfig& c) { c.port = "65536"; }),
            "gpsd.port must be a number in [1, 65535], got \"65536\"");
  EXPECT_EQ(message([](GpsdClientConfig& c) { c.port = "99999999999"; }),
            "gpsd.port must be a number in [1, 65535], got \"99999999999\"");
  EXPECT_EQ(message([](GpsdClientConfig& c) { c.port = "65535"; }), "accepted");
  EXPECT_NE(message([](GpsdClientConfig& c) {
              c.device = "/dev/tty\"USB0";
            }).find("gpsd.device must be a device path"),
            std::string::npos);
  EXPECT_NE(message([](GpsdClientConfig& c) {
              c.device = "/dev/tty USB0";
            }).find("got \"/dev/tty USB0\""),
            std::string::npos);
  EXPECT_NE(message([](GpsdClientConfig& c) {
              c.device = "/" + std::string(127, 'x');
            }).find("shorter than 128 characters"),
            std::string::npos);
  EXPECT_EQ(message([](GpsdClientConfig& c) { c.device = "/" + std::string(126, 'x'); }),
            "accepted");
  EXPECT_EQ(message([](GpsdClientConfig& c) { c.track_min_speed_mps = -0.1; }),
            "gpsd.track_min_speed_mps must be finite and >= 0, got -0.100000");
  EXPECT_EQ(message([](GpsdClientConfig& c) {
              c.track_min_speed_mps = std::numeric_limits<double>::quiet_NaN();
            }),
            "gpsd.track_min_speed_mps must be finite and >= 0, got nan");
}

TEST(GpsdClientErrors, ANeverConnectedClientPollsAndClosesQuietly) {
  GpsdClient client;
  EXPECT_EQ(client.config().host, "localhost");
  EXPECT_EQ(client.config().port, "2947");
  const auto t0 = Clock::now();
  EXPECT_EQ(client.poll(1000), PollStatus::kDisconnected);
  EXPECT_LT(seconds_since(t0), 0.05);
  client.close();
  EXPECT_FALSE(client.connected());
  EXPECT_EQ(client.counters().errors, 0u);
  EXPECT_EQ(client.last_error(), "");
  EXPECT_STREQ(to_string(FixMode::k3d), "3D");
  EXPECT_STREQ(to_string(HeadingSource::kTrack), "track");
  EXPECT_STREQ(to_string(PollStatus::kLost), "lost");
}

}  // namespace
}  // namespace helmtune::gpsd
