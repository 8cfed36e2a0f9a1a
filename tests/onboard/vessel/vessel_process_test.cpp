// helmtune-vessel as a child process, each test with its own scratch directory and ptys,
// talked to as the agent does: io::SerialPort with field::NmeaDecoder on the NMEA pty,
// io::MaestroClient on the Maestro pty, io::UdpReceiver for NMEA over UDP. Rates (HDT at the
// 2 Hz compass of config/charlie.json, RMC and RPM at 1 Hz), values, checksums, the rudder
// servo and its feedback, the heading answering the rudder, garbage and a host that closes
// and reopens, and bad options refused with exit code 2.
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "helmtune/field/nmea.hpp"
#include "helmtune/io/maestro.hpp"
#include "helmtune/io/serial_port.hpp"
#include "helmtune/io/udp_receiver.hpp"
#include "helmtune/test_support/process.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/test_support/shell.hpp"

namespace helmtune {
namespace {

// Checksums required, as the agent reads its sensors.
field::ParseOptions strict() {
  field::ParseOptions o;
  o.require_checksum = true;
  return o;
}

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using test_support::ChildProcess;
using test_support::ScratchDir;

constexpr double kMpsPerKnot = 1852.0 / 3600.0;
const std::string kVessel = HELMTUNE_VESSEL;
const std::string kCharlie = std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json";

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void sleep_s(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

bool wait_for(const fs::path& link, double timeout_s = 5.0) {
  const auto t0 = Clock::now();
  while (seconds_since(t0) < timeout_s) {
    if (fs::exists(link)) return true;  // follows the symlink to the slave
    sleep_s(0.01);
  }
  return false;
}

double heading_change_deg(double to_deg, double from_deg) {
  return std::remainder(to_deg - from_deg, 360.0);
}

// What one NMEA source delivered, by sentence type.
struct NmeaTally {
  int hdt = 0, rmc = 0, rpm = 0, other = 0;
  std::vector<double> hdt_deg;
  std::optional<field::RmcSentence> last_rmc;
  std::optional<field::RpmSentence> last_rpm;

  void add(const field::Sentence& s) {
    if (const auto* h = std::get_if<field::HdtSentence>(&s)) {
      ++hdt;
      hdt_deg.push_back(h->heading_deg_true);
    } else if (const auto* r = std::get_if<field::RmcSentence>(&s)) {
      ++rmc;
      last_rmc = *r;
    } else if (const auto* p = std::get_if<field::RpmSentence>(&s)) {
      ++rpm;
      last_rpm = *p;
    } else {
      ++other;
    }
  }
};

// Reads the NMEA port for `seconds`, into `tally` through `decoder`.
void read_nmea(io::SerialPort& port, field::NmeaDecoder& decoder, NmeaTally& tally,
               double seconds) {
  const auto t0 = Clock::now();
  char buf[512];
  while (seconds_since(t0) < seconds) {
    const io::IoResult r = port.read_some(buf, sizeof buf, 20);
    for (const auto& s : decoder.feed(std::string_view(buf, r.bytes))) tally.add(s);
  }
}

std::string log_of(const ScratchDir& dir) {
  return test_support::read_file(dir.file("vessel.log"));
}

TEST(VesselProcess, NmeaOnPtyAndUdpAtTheCompassRateAndOneHertz) {
  ScratchDir dir("helmtune-vessel-hil");
  const fs::path link = dir.file("compass");
  io::UdpReceiverConfig udp_config;
  udp_config.bind_address = "127.0.0.1";
  io::UdpReceiver udp(udp_config);
  ChildProcess vessel({kVessel, "--config", kCharlie, "--nmea-pty", link.string(), "--nmea-udp",
                       "127.0.0.1:" + std::to_string(udp.port()), "--duration", "30"},
                      dir.file("vessel.log"));
  ASSERT_TRUE(wait_for(link)) << log_of(dir);
  io::SerialPort port(link.string(), 4800);
  field::NmeaDecoder decoder(strict());
  NmeaTally pty, net;
  int datagrams = 0;
  const auto t0 = Clock::now();
  char buf[512];
  while (seconds_since(t0) < 3.0) {
    const io::IoResult r = port.read_some(buf, sizeof buf, 10);
    for (const auto& s : decoder.feed(std::string_view(buf, r.bytes))) pty.add(s);
    while (const auto d = udp.receive(0)) {
      ++datagrams;
      ASSERT_GE(d->payload.size(), 2u);
      EXPECT_EQ(d->payload.substr(d->payload.size() - 2), "\r\n");  // one whole sentence
      const field::ParseResult p =
          field::parse(d->payload.substr(0, d->payload.size() - 2), strict());
      ASSERT_TRUE(p.ok()) << d->payload << ": " << p.error()->text;
      net.add(*p.sentence());
    }
  }
  // 2 Hz compass over 3 s; GNSS and shaft at 1 Hz.
  EXPECT_GE(pty.hdt, 5);
  EXPECT_LE(pty.hdt, 7);
  EXPECT_GE(pty.rmc, 2);
  EXPECT_LE(pty.rmc, 4);
  // RPM follows RMC each second: the window's end may fall between the two of a pair.
  EXPECT_GE(pty.rpm, 2);
  EXPECT_LE(std::abs(pty.rpm - pty.rmc), 1);
  EXPECT_EQ(pty.other, 0);
  const field::NmeaCounters& c = decoder.counters();
  EXPECT_EQ(c.bad_checksum, 0u);
  EXPECT_EQ(c.missing_checksum, 0u);
  EXPECT_EQ(c.unparsable, 0u);
  EXPECT_EQ(c.invalid, 0u);
  EXPECT_LE(c.garbage, 1u) << c.last_error;  // at most a sentence cut by opening mid-write
  EXPECT_GE(net.hdt, 5);
  EXPECT_LE(net.hdt, 7);
  EXPECT_GE(net.rmc, 2);
  EXPECT_LE(net.rmc, 4);
  EXPECT_EQ(datagrams, net.hdt + net.rmc + net.rpm);

  // The values: charlie starts at heading 0 (its bias turns it a few degrees), at 45 N 14 E,
  // 3 kn, n^2 = 36 V -> 1500 rpm.
  ASSERT_FALSE(pty.hdt_deg.empty());
  for (const double h : pty.hdt_deg) EXPECT_LT(std::abs(heading_change_deg(h, 0.0)), 20.0) << h;
  ASSERT_TRUE(pty.last_rmc && pty.last_rpm);
  EXPECT_NEAR(pty.last_rmc->latitude_deg, 45.0, 0.01);
  EXPECT_NEAR(pty.last_rmc->longitude_deg, 14.0, 0.01);
  EXPECT_NEAR(*pty.last_rmc->speed_over_ground_mps, 3.0 * kMpsPerKnot, 0.005 * kMpsPerKnot);
  EXPECT_EQ(pty.last_rpm->talker, "ER");
  EXPECT_EQ(pty.last_rpm->source, field::RpmSource::kShaft);
  EXPECT_DOUBLE_EQ(pty.last_rpm->rpm, 1500.0);

  // The host closes the port and opens it again: the NMEA goes on.
  port.close();
  sleep_s(0.3);
  ASSERT_NO_THROW(port.reopen());
  NmeaTally again;
  read_nmea(port, decoder, again, 1.6);
  EXPECT_GE(again.hdt, 2) << log_of(dir);
  EXPECT_TRUE(vessel.running());

  EXPECT_EQ(vessel.stop(SIGTERM), 0);
  EXPECT_FALSE(fs::exists(fs::symlink_status(link)));  // removed at exit
  EXPECT_NE(log_of(dir).find("NMEA host closed " + link.string() + "; renewed"), std::string::npos)
      << log_of(dir);
}

TEST(VesselProcess, MaestroSteersTheRudderAndTheFeedbackAndHeadingFollow) {
  ScratchDir dir("helmtune-vessel-hil");
  const fs::path nmea_link = dir.file("compass");
  const fs::path maestro_link = dir.file("maestro");
  ChildProcess vessel(
      {kVessel, "--config", kCharlie, "--nmea-pty", nmea_link.string(), "--maestro-pty",
       maestro_link.string(), "--feedback-channel", "5", "--duration", "30"},
      dir.file("vessel.log"));
  ASSERT_TRUE(wait_for(nmea_link) && wait_for(maestro_link)) << log_of(dir);
  io::SerialPort nmea(nmea_link.string(), 4800);
  io::SerialPort line(maestro_link.string(), 115200);
  io::MaestroClient maestro(line);
  field::NmeaDecoder decoder(strict());

  EXPECT_EQ(maestro.get_position_us(0, 500), 0.0);          // no pulses yet
  EXPECT_EQ(maestro.get_position_us(5, 500) * 4.0, 512.0);  // rudder 0: the centre count

  NmeaTally before;
  read_nmea(nmea, decoder, before, 1.2);
  ASSERT_FALSE(before.hdt_deg.empty());
  const double heading0_deg = before.hdt_deg.back();

  // +10 deg: 1500 + 10 * 20 us. The servo slews at 40 deg/s: the feedback reaches
  // 512 + 10 * 8 counts after 0.25 s.
  maestro.set_target_us(0, 1700.0);
  const auto t_cmd = Clock::now();
  EXPECT_EQ(maestro.get_position_us(0, 500), 1700.0);
  double counts = 0.0, max_counts = 0.0;
  while (seconds_since(t_cmd) < 1.5 && counts != 592.0) {
    counts = maestro.get_position_us(5, 500) * 4.0;
    max_counts = std::max(max_counts, counts);
    sleep_s(0.02);
  }
  EXPECT_EQ(counts, 592.0);
  EXPECT_LE(max_counts, 592.0);
  EXPECT_LT(seconds_since(t_cmd), 1.0);

  // The heading turns toward starboard (up). Charlie's model gives 18.6 deg in 6 s and
  // 4.1 deg/s over the last 3 s with the rudder, 5.4 deg and 1.2 deg/s on its bias alone.
  NmeaTally after;
  read_nmea(nmea, decoder, after, 6.0 - seconds_since(t_cmd));
  ASSERT_GE(after.hdt_deg.size(), 8u);
  const double turned_deg = heading_change_deg(after.hdt_deg.back(), heading0_deg);
  EXPECT_GT(turned_deg, 10.0);
  // Least-squares rate over the last 7 samples (3 s at 2 Hz), through the 0.5 deg noise.
  const std::size_t n = after.hdt_deg.size();
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t i = n - 7; i < n; ++i) {
    const double t_s = 0.5 * (static_cast<double>(i) - static_cast<double>(n - 4));
    sxy += t_s * heading_change_deg(after.hdt_deg[i], after.hdt_deg[n - 4]);
    sxx += t_s * t_s;
  }
  EXPECT_GT(sxy / sxx, 2.5) << "turned " << turned_deg << " deg";
  EXPECT_LT(sxy / sxx, 6.0) << "turned " << turned_deg << " deg";
  EXPECT_EQ(decoder.counters().bad_checksum, 0u);
  EXPECT_EQ(maestro.get_errors(500), 0);
  EXPECT_EQ(vessel.stop(SIGINT), 0);
}

TEST(VesselProcess, GarbageAndAReopenedLineLeaveTheMaestroAnswering) {
  ScratchDir dir("helmtune-vessel-hil");
  const fs::path link = dir.file("maestro");
  ChildProcess vessel(
      {kVessel, "--config", kCharlie, "--maestro-pty", link.string(), "--maestro-channel", "2",
       "--sign", "-1", "--feedback-channel", "1", "--status-every", "0.5", "--duration", "30"},
      dir.file("vessel.log"));
  ASSERT_TRUE(wait_for(link)) << log_of(dir);
  io::SerialPort line(link.string(), 115200);
  io::MaestroClient maestro(line);

  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int> byte(0, 255);
  std::string junk;
  for (int i = 0; i < 4096; ++i) junk.push_back(static_cast<char>(byte(rng)));
  ASSERT_EQ(line.write_all(junk, 1000).status, io::IoStatus::kOk);
  sleep_s(0.2);
  ASSERT_TRUE(vessel.running()) << log_of(dir);
  EXPECT_NE(maestro.get_errors(500) & io::maestro::kErrorSerialProtocol, 0);
  EXPECT_EQ(maestro.get_errors(500), 0);  // read and cleared

  // --sign -1: a longer pulse is port rudder; the potentiometer reads the true angle.
  maestro.set_speed(2, 0);
  maestro.set_target_us(2, 1700.0);
  EXPECT_EQ(maestro.get_position_us(2, 500), 1700.0);
  const auto t0 = Clock::now();
  double counts = 0.0;
  while (seconds_since(t0) < 1.5 && counts != 432.0) {
    counts = maestro.get_position_us(1, 500) * 4.0;
    sleep_s(0.02);
  }
  EXPECT_EQ(counts, 432.0);  // 512 - 10 * 8

  line.close();
  sleep_s(0.2);
  ASSERT_NO_THROW(line.reopen());
  EXPECT_EQ(maestro.get_position_us(2, 500), 1700.0);
  EXPECT_EQ(maestro.get_position_us(1, 500) * 4.0, 432.0);
  sleep_s(0.6);
  EXPECT_TRUE(vessel.running());
  EXPECT_EQ(vessel.stop(SIGTERM), 0);
  const std::string log = log_of(dir);
  EXPECT_NE(log.find("rudder -10.0 deg (command -10.0 deg)"), std::string::npos) << log;
  EXPECT_NE(log.find("Maestro host closed"), std::string::npos) << log;
}

TEST(VesselProcess, RunsForItsDurationAndSaysWhatItServes) {
  ScratchDir dir("helmtune-vessel-hil");
  const fs::path link = dir.file("gps");
  const auto r = test_support::run_program({kVessel, "--nmea-pty", link.string(), "--duration", "1",
                                            "--status-every", "0.5", "--seed", "9"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_GT(r.seconds, 0.95);
  EXPECT_LT(r.seconds, 3.0);
  EXPECT_EQ(r.out.rfind("helmtune-vessel: NMEA on " + link.string() + " (-> /dev/pts/", 0), 0u)
      << r.out;
  EXPECT_NE(r.out.find("seed 9"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nt=0.5 s "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nt=1.0 s "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stopped at t=1.0 s"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(fs::symlink_status(link)));
}

TEST(VesselProcess, BadOptionsExitTwoNamingTheOption) {
  ScratchDir dir("helmtune-vessel-hil");
  const std::string udp = "127.0.0.1:9";
  const std::string regular = dir.file("regular").string();
  std::ofstream(regular) << "not a tty";
  const std::string bad_config = dir.file("bad.json").string();
  {
    std::ifstream in(kCharlie);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string key = "\"rate_hz\": 2";
    ASSERT_NE(text.find(key), std::string::npos);
    text.replace(text.find(key), key.size(), "\"rate_hz\": 0");
    std::ofstream(bad_config) << text;
  }
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--sign", "2", "--nmea-udp", udp}, "--sign"},
      {{"--maestro-channel", "24", "--nmea-udp", udp}, "--maestro-channel"},
      {{"--lat", "91", "--nmea-udp", udp}, "--lat"},
      {{"--us-per-deg", "abc", "--nmea-udp", udp}, "--us-per-deg"},
      {{"--bogus", "--nmea-udp", udp}, "--bogus"},
      {{"--nmea-udp", "localhost"}, "--nmea-udp"},
      {{"--nmea-udp", "127.0.0.1:70000"}, "--nmea-udp"},
      {{"--config", dir.file("missing.json").string(), "--nmea-udp", udp}, "--config"},
      {{"--config", bad_config, "--nmea-udp", udp}, "compass.rate_hz"},
      {{"--feedback-channel", "0", "--nmea-udp", udp}, "--feedback-channel"},
      {{"--nmea-pty", regular}, "--nmea-pty " + regular},
      {{"--nmea-pty", dir.file("x").string(), "--maestro-pty", dir.file("x").string()},
       "--maestro-pty"},
      {{}, "--nmea-pty, --nmea-udp or --maestro-pty"},
  };
  for (const auto& [args, named] : cases) {
    std::vector<std::string> argv{kVessel};
    argv.insert(argv.end(), args.begin(), args.end());
    const auto r = test_support::run_program(argv);
    EXPECT_EQ(r.status, 2) << named << ": " << r.err;
    EXPECT_NE(r.err.find(named), std::string::npos) << r.err;
    EXPECT_LT(r.seconds, 2.0) << named;
  }
  EXPECT_TRUE(fs::is_regular_file(regular));  // not replaced by a link
}

}  // namespace
}  // namespace helmtune
