// The vessel behind its devices, without a clock: the NMEA schedule (one HDT per compass
// sample, RMC and RPM at 1 Hz), known answers for dead reckoning and shaft speed, the Maestro
// pulse steering the rudder through the servo model (rate limit, the Maestro's own speed
// limit, pulses off holding), the feedback potentiometer, garbage on the Maestro line, and
// the pty device (symlink, raw bytes both ways, renewal after the host closes it).
#include "helmtune/vessel/hil_vessel.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>

#include "helmtune/angles.hpp"
#include "helmtune/field/nmea.hpp"
#include "helmtune/field/nmea_format.hpp"
#include "helmtune/io/maestro.hpp"
#include "helmtune/io/serial_port.hpp"
#include "helmtune/test_support/errors.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/vessel/pty_device.hpp"

namespace helmtune::vessel {
namespace {

// Checksums required, as the agent reads its sensors.
field::ParseOptions strict() {
  field::ParseOptions o;
  o.require_checksum = true;
  return o;
}

namespace fs = std::filesystem;
namespace maestro = io::maestro;

constexpr double kEarthRadiusM = 6371000.0;

// Charlie's dynamics without disturbances: no bias, no waves, an exact compass.
HilVesselConfig calm_config() {
  HilVesselConfig c;
  c.vessel.truth.inertia = 285.51;
  c.vessel.truth.quadratic_drag = 1140.4;
  c.vessel.truth.bias_torque = 0.0;
  c.vessel.propeller_n2 = 36.0;
  c.vessel.compass.rate_hz = 2.0;
  c.vessel.rudder.max_rad = deg_to_rad(35.0);
  c.vessel.rudder.rate_rps = deg_to_rad(40.0);
  c.vessel.integration_step_s = 0.025;
  return c;
}

void run_for(HilVessel& hil, double seconds, std::vector<std::string>* out = nullptr) {
  const long steps = std::lround(seconds / hil.tick_s());
  for (long i = 0; i < steps; ++i) {
    auto s = hil.advance(hil.tick_s(), 1.7e9);
    if (out != nullptr) out->insert(out->end(), s.begin(), s.end());
  }
}

field::Sentence parse_ok(const std::string& sentence) {
  const field::ParseResult r = field::parse(sentence.substr(0, sentence.size() - 2), strict());
  if (!r.ok()) ADD_FAILURE() << sentence << ": " << r.error()->text;
  return r.ok() ? *r.sentence() : field::Sentence{};
}

using test_support::error_of;

TEST(HilVesselConfig, ValidateNamesTheField) {
  HilVesselConfig c = calm_config();
  c.sign = 0;
  EXPECT_EQ(error_of([&] { c.validate(); }), "sign must be 1 or -1, got 0");
  c = calm_config();
  c.feedback_channel = 0;
  EXPECT_EQ(error_of([&] { c.validate(); }),
            "feedback_channel must differ from maestro_channel, both are 0");
  c = calm_config();
  c.us_per_deg = 0.0;
  EXPECT_EQ(error_of([&] { c.validate(); }), "us_per_deg must be finite and > 0, got 0");
  c = calm_config();
  c.maestro_channel = 24;
  EXPECT_EQ(error_of([&] { HilVessel h(c); }), "maestro_channel must be in [0, 23], got 24");
  c = calm_config();
  c.compass_talker = "he";
  EXPECT_EQ(error_of([&] { c.validate(); }),
            "compass_talker must be two upper-case letters or digits, got 'he'");
  c = calm_config();
  c.vessel.compass.rate_hz = 0.0;
  EXPECT_NE(error_of([&] { c.validate(); }).find("rate_hz"), std::string::npos);
}

TEST(HilVessel, OneHdtPerCompassSampleAndRmcRpmAtOneHertz) {
  HilVesselConfig c = calm_config();
  c.vessel.compass.noise_std_rad = deg_to_rad(0.5);
  c.vessel.compass.quantisation_rad = deg_to_rad(0.1);
  c.vessel.truth.bias_torque = 1.0996;  // turning, so that headings differ
  HilVessel hil(c);
  EXPECT_DOUBLE_EQ(hil.tick_s(), 0.025);
  std::vector<std::string> sentences;
  std::vector<double> sample_headings_deg;
  std::uint64_t seq = 0;
  for (int i = 0; i < 399; ++i) {  // 9.975 s: GNSS at 0.025 s, then 1 s to 9 s
    const auto s = hil.advance(hil.tick_s(), 1.7e9);
    if (hil.vessel().compass().seq != seq) {
      seq = hil.vessel().compass().seq;
      sample_headings_deg.push_back(rad_to_deg(hil.vessel().compass().heading_rad));
    }
    sentences.insert(sentences.end(), s.begin(), s.end());
  }
  std::vector<double> hdt_deg;
  int rmc = 0, rpm = 0;
  for (const auto& s : sentences) {
    const field::Sentence parsed = parse_ok(s);
    if (const auto* h = std::get_if<field::HdtSentence>(&parsed)) {
      EXPECT_EQ(h->talker, "HE");
      hdt_deg.push_back(h->heading_deg_true);
    }
    if (std::holds_alternative<field::RmcSentence>(parsed)) ++rmc;
    if (std::holds_alternative<field::RpmSentence>(parsed)) ++rpm;
  }
  EXPECT_GE(seq, 19u);  // 2 Hz
  EXPECT_LE(seq, 20u);
  ASSERT_EQ(hdt_deg.size(), sample_headings_deg.size());
  EXPECT_EQ(hil.counters().hdt, seq);
  for (std::size_t i = 0; i < hdt_deg.size(); ++i) {
    EXPECT_NEAR(std::remainder(hdt_deg[i] - sample_headings_deg[i], 360.0), 0.0, 0.05 + 1e-9);
  }
  EXPECT_GT(std::abs(std::remainder(hdt_deg.back() - hdt_deg.front(), 360.0)), 2.0);
  EXPECT_EQ(rmc, 10);
  EXPECT_EQ(rpm, 10);
}

TEST(HilVessel, ShaftSpeedFromThePropellerCommand) {
  HilVessel hil(calm_config());  // n^2 = 36 V, 1.6e-5 V/rpm^2: sqrt(36 / 1.6e-5) = 1500 rpm
  EXPECT_DOUBLE_EQ(hil.rpm(), 1500.0);
  const auto s = hil.advance(hil.tick_s(), 1.7e9);
  ASSERT_EQ(s.size(), 3u);  // HDT, RMC, RPM at the first step
  EXPECT_EQ(s[2], field::nmea_sentence("ERRPM,S,0,1500.0,,A"));
}

TEST(HilVessel, RmcCarriesTheUtcTimeAndDate) {
  HilVessel hil(calm_config());
  // 2024-03-15 12:34:56.25 UTC = 1710506096.25
  const auto s = hil.advance(hil.tick_s(), 1710506096.25);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_NE(s[1].find("$GPRMC,123456.25,A,"), std::string::npos) << s[1];
  EXPECT_NE(s[1].find(",150324,,,A*"), std::string::npos) << s[1];
}

TEST(HilVessel, DeadReckoningAlongTheTrueHeading) {
  HilVesselConfig north = calm_config();
  HilVessel n(north);
  run_for(n, 100.0);
  const double d_m = 3.0 * kMpsPerKnot * 100.0;
  EXPECT_NEAR(n.latitude_deg(), 45.0 + rad_to_deg(d_m / kEarthRadiusM), 1e-9);
  EXPECT_NEAR(n.longitude_deg(), 14.0, 1e-12);

  HilVesselConfig east = calm_config();
  east.vessel.initial_heading_rad = deg_to_rad(90.0);
  east.sog_mps = 2.0;
  HilVessel e(east);
  std::vector<std::string> sentences;
  run_for(e, 100.0, &sentences);
  EXPECT_NEAR(e.latitude_deg(), 45.0, 1e-9);
  // cos(lat) stays cos(45 deg) to 1e-12 on the way.
  EXPECT_NEAR(e.longitude_deg(), 14.0 + rad_to_deg(200.0 / (kEarthRadiusM * std::cos(kPi / 4))),
              1e-9);
  // The last RMC (t = 100 s, GNSS at 0.025 s and then every whole second) gives the final
  // position to its 5 decimals of a minute, course 90 deg and 2 m/s.
  const std::string* last_rmc = nullptr;
  for (const auto& s : sentences) {
    if (s.find("RMC") != std::string::npos) last_rmc = &s;
  }
  ASSERT_NE(last_rmc, nullptr);
  const auto rmc = std::get<field::RmcSentence>(parse_ok(*last_rmc));
  EXPECT_NEAR(rmc.longitude_deg, e.longitude_deg(), 0.5e-5 / 60.0 + 1e-12);
  EXPECT_NEAR(rmc.latitude_deg, 45.0, 0.5e-5 / 60.0 + 1e-12);
  EXPECT_NEAR(*rmc.course_over_ground_deg_true, 90.0, 0.05);
  EXPECT_NEAR(*rmc.speed_over_ground_mps, 2.0, 0.005 * kMpsPerKnot);
}

TEST(HilVessel, PulseSteersTheRudderThroughTheServoModel) {
  HilVessel hil(calm_config());
  run_for(hil, 1.0);
  EXPECT_FALSE(hil.servo_engaged());
  EXPECT_EQ(hil.vessel().rudder_rad(), 0.0);

  // +10 deg: 1500 + 10 * 20 us.
  EXPECT_EQ(hil.maestro_input(maestro::encode_set_target(0, 4 * 1700)), "");
  const std::string reply = hil.maestro_input(maestro::encode_get_position(0));
  EXPECT_EQ(maestro::decode_position_qus(reply), 4 * 1700);
  run_for(hil, 0.1);
  EXPECT_TRUE(hil.servo_engaged());
  EXPECT_DOUBLE_EQ(hil.rudder_command_deg(), 10.0);
  EXPECT_NEAR(rad_to_deg(hil.vessel().rudder_rad()), 4.0, 1e-9);  // 40 deg/s for 0.1 s
  run_for(hil, 0.4);
  EXPECT_NEAR(rad_to_deg(hil.vessel().rudder_rad()), 10.0, 1e-9);
  // Positive rudder, positive torque: the heading rises.
  run_for(hil, 3.0);
  EXPECT_GT(hil.vessel().true_yaw_rate_rps(), deg_to_rad(2.0));

  // Pulses off: the rudder stays.
  hil.maestro_input(maestro::encode_set_target(0, 0));
  run_for(hil, 1.0);
  EXPECT_DOUBLE_EQ(hil.rudder_command_deg(), 10.0);
  EXPECT_NEAR(rad_to_deg(hil.vessel().rudder_rad()), 10.0, 1e-9);
}

TEST(HilVessel, SignAndTheMaestroSpeedLimit) {
  HilVesselConfig c = calm_config();
  c.sign = -1;
  c.maestro_channel = 3;
  HilVessel hil(c);
  hil.maestro_input(maestro::encode_set_target(3, 4 * 1500));  // starts pulses at 1500 us
  hil.maestro_input(maestro::encode_set_speed(3, 10));         // 2.5 us / 10 ms = 250 us/s
  hil.maestro_input(maestro::encode_set_target(3, 4 * 1700));
  run_for(hil, 0.4);  // the pulse has moved 100 us
  EXPECT_NEAR(hil.maestro().position_qus(3) / 4.0, 1600.0, 0.25);
  EXPECT_NEAR(hil.rudder_command_deg(), -5.0, 0.25 / 20.0 + 1e-9);
  run_for(hil, 1.0);
  EXPECT_DOUBLE_EQ(hil.rudder_command_deg(), -10.0);
  // Beyond the servo's saturation: 1500 + 50 * 20 us is 50 deg, the servo stops at 35.
  hil.maestro_input(maestro::encode_set_speed(3, 0));
  hil.maestro_input(maestro::encode_set_target(3, 4 * 2500));
  run_for(hil, 2.0);
  EXPECT_DOUBLE_EQ(hil.rudder_command_deg(), -50.0);
  EXPECT_NEAR(rad_to_deg(hil.vessel().rudder_rad()), -35.0, 1e-9);
}

TEST(HilVessel, FeedbackAnswersTheTrueRudderAsCounts) {
  HilVesselConfig c = calm_config();
  c.feedback_channel = 5;
  HilVessel hil(c);
  EXPECT_EQ(maestro::decode_position_qus(hil.maestro_input(maestro::encode_get_position(5))), 512);
  hil.maestro_input(maestro::encode_set_target(0, 4 * 1700));
  run_for(hil, 0.125);  // 5 deg of the way: 512 + 5 * 8
  EXPECT_EQ(hil.feedback_counts(), 552);
  EXPECT_EQ(maestro::decode_position_qus(hil.maestro_input(maestro::encode_get_position(5))), 552);
  run_for(hil, 1.0);
  EXPECT_EQ(maestro::decode_position_qus(hil.maestro_input(maestro::encode_get_position(5))), 592);
  EXPECT_EQ(hil.maestro().errors(), 0);

  c.feedback_counts_per_deg = 100.0;  // 512 + 1000 is beyond the input's 1023
  HilVessel wide(c);
  wide.maestro_input(maestro::encode_set_target(0, 4 * 1700));
  run_for(wide, 1.0);
  EXPECT_EQ(maestro::decode_position_qus(wide.maestro_input(maestro::encode_get_position(5))),
            1023);
}

TEST(HilVessel, CommandsSplitByteByByteAreNotCutByTheFeedback) {
  HilVesselConfig c = calm_config();
  c.feedback_channel = 1;
  HilVessel hil(c);
  const std::string cmd = maestro::encode_set_target(0, 4 * 1600) + maestro::encode_get_position(1);
  std::string reply;
  for (const char b : cmd) reply += hil.maestro_input(std::string(1, b));
  EXPECT_EQ(maestro::decode_position_qus(reply), 512);
  EXPECT_EQ(hil.maestro().target_qus(0), 4 * 1600);
  EXPECT_EQ(hil.maestro().errors(), 0);
}

TEST(HilVessel, GarbageSetsTheProtocolErrorAndNeverStopsIt) {
  HilVesselConfig c = calm_config();
  c.feedback_channel = 2;
  HilVessel hil(c);
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int chunk = 0; chunk < 100; ++chunk) {
    std::string junk;
    for (int i = 0; i < 100; ++i) junk.push_back(static_cast<char>(byte(rng)));
    EXPECT_NO_THROW(hil.maestro_input(junk));
    hil.advance(hil.tick_s(), 1.7e9);
  }
  EXPECT_NE(hil.maestro().errors() & maestro::kErrorSerialProtocol, 0);
  // Get Errors reads and clears the register; then the line works as before.
  const std::string errors = hil.maestro_input(maestro::encode_get_errors());
  ASSERT_GE(errors.size(), 2u);
  EXPECT_NE(
      maestro::decode_errors(errors.substr(errors.size() - 2)) & maestro::kErrorSerialProtocol, 0);
  hil.maestro_input(maestro::encode_set_target(2, 0));  // the host may write an input: refreshed
  const std::string reply = hil.maestro_input(maestro::encode_get_position(2));
  ASSERT_EQ(reply.size(), 2u);
  EXPECT_EQ(maestro::decode_position_qus(reply), static_cast<unsigned>(hil.feedback_counts()));
  EXPECT_EQ(hil.maestro().errors(), 0);
}

TEST(HilVessel, ZeroNegativeAndNonFiniteStepsHold) {
  HilVessel hil(calm_config());
  EXPECT_TRUE(hil.advance(0.0, 1.7e9).empty());
  EXPECT_TRUE(hil.advance(-1.0, 1.7e9).empty());
  EXPECT_TRUE(hil.advance(std::nan(""), 1.7e9).empty());
  EXPECT_EQ(hil.time_s(), 0.0);
  // A clock that cannot be read sends an invalid fix rather than a wrong time.
  const auto s = hil.advance(hil.tick_s(), std::nan(""));
  ASSERT_EQ(s.size(), 3u);
  const field::ParseResult r = field::parse(s[1].substr(0, s[1].size() - 2));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error()->kind, field::ParseErrorKind::kInvalid);
}

TEST(HilVessel, StatusLineSaysTheState) {
  HilVessel hil(calm_config());
  run_for(hil, 1.0);
  const std::string line = hil.status_line();
  EXPECT_NE(line.find("t=1.0 s heading 0.0 deg"), std::string::npos) << line;
  EXPECT_NE(line.find("no pulses yet"), std::string::npos) << line;
}

TEST(ParseHostPort, SplitsAndChecks) {
  const HostPort hp = parse_host_port("127.0.0.1:10110");
  EXPECT_EQ(hp.host, "127.0.0.1");
  EXPECT_EQ(hp.port, 10110);
  EXPECT_EQ(parse_host_port("localhost:1").port, 1);
  EXPECT_EQ(error_of([] { parse_host_port("localhost"); }), "'localhost' is not HOST:PORT: no ':'");
  EXPECT_EQ(error_of([] { parse_host_port(":10110"); }), "':10110' is not HOST:PORT: empty host");
  for (const char* bad : {"h:0", "h:65536", "h:x", "h:", "h:12x"}) {
    EXPECT_NE(error_of([&] { parse_host_port(bad); }).find("port must be in [1, 65535]"),
              std::string::npos)
        << bad;
  }
}

// ---- PtyDevice --------------------------------------------------------------------------------

std::string link_target(const fs::path& link) { return fs::read_symlink(link).string(); }

TEST(PtyDevice, LinksTheSlaveAndCarriesBytesBothWays) {
  test_support::ScratchDir dir("helmtune-vessel");
  const fs::path link = dir.file("dev");
  fs::create_symlink("/nonexistent", link);  // an old link is replaced
  {
    PtyDevice pty(link.string());
    EXPECT_EQ(link_target(link), pty.slave_path());
    EXPECT_EQ(pty.slave_path().rfind("/dev/pts/", 0), 0u);
    EXPECT_FALSE(pty.service());  // no host yet: no hang-up

    io::SerialPort port(link.string(), 115200);
    std::string all;
    for (int c = 0; c < 256; ++c) all.push_back(static_cast<char>(c));
    EXPECT_EQ(pty.write_some(all), all.size());
    std::string got;
    char buf[512];
    for (int i = 0; i < 50 && got.size() < all.size(); ++i) {
      const io::IoResult r = port.read_some(buf, sizeof buf, 100);
      got.append(buf, r.bytes);
    }
    EXPECT_EQ(got, all);  // raw: every byte value unchanged, nothing echoed back
    EXPECT_EQ(pty.read_available(), "");
    ASSERT_EQ(port.write_all("\x90\x05", 100).status, io::IoStatus::kOk);
    std::string from_host;
    for (int i = 0; i < 50 && from_host.size() < 2; ++i) {
      from_host += pty.read_available();
      usleep(2000);
    }
    EXPECT_EQ(from_host, "\x90\x05");
    EXPECT_FALSE(pty.service());  // host still there

    // The host closes: the device is renewed and the link moves; the host opens it again.
    const std::string old_slave = pty.slave_path();
    port.close();
    EXPECT_EQ(pty.read_available(), "");  // EIO: nothing, no failure
    EXPECT_TRUE(pty.service());
    EXPECT_EQ(pty.renewals(), 1u);
    EXPECT_NE(pty.slave_path(), old_slave);
    EXPECT_EQ(link_target(link), pty.slave_path());
    port.reopen();
    EXPECT_EQ(pty.write_some("$X\r\n"), 4u);
    const io::IoResult r = port.read_some(buf, sizeof buf, 500);
    EXPECT_EQ(std::string(buf, r.bytes), "$X\r\n");
  }
  EXPECT_FALSE(fs::exists(fs::symlink_status(link)));  // removed at the end
}

TEST(PtyDevice, RefusesToReplaceAFileThatIsNotASymlink) {
  test_support::ScratchDir dir("helmtune-vessel");
  const fs::path file = dir.file("regular");
  std::ofstream(file) << "keep me";
  EXPECT_EQ(error_of([&] { PtyDevice pty(file.string()); }),
            file.string() + " exists and is not a symlink; not replacing it");
  EXPECT_TRUE(fs::is_regular_file(file));
  EXPECT_NE(error_of([&] {
              PtyDevice pty((dir.path() / "no-such-dir" / "dev").string());
            }).find("cannot create the symlink"),
            std::string::npos);
}

}  // namespace
}  // namespace helmtune::vessel
