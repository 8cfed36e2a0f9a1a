// The agent's field devices on socat pty pairs: an NMEA compass/GPS stream decoded on its
// thread (stamped on arrival, counted, unplugged and plugged in again), a Maestro rudder
// against the Maestro emulator on the other end, and the config's vehicle section.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "helmtune/agent/config.hpp"
#include "helmtune/agent/field_devices.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/io/maestro.hpp"
#include "helmtune/io/serial_port.hpp"
#include "helmtune/test_support/pty_pair.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/test_support/shell.hpp"

namespace helmtune::agent {
namespace {

using test_support::PtyPair;
using test_support::ScratchDir;
using namespace std::chrono_literals;

// "$<body>*hh\r\n"
std::string sentence(const std::string& body) {
  unsigned sum = 0;
  for (char ch : body) sum ^= static_cast<unsigned char>(ch);
  char tail[8];
  std::snprintf(tail, sizeof tail, "*%02X\r\n", sum);
  return "$" + body + tail;
}

// Polls `done` every 10 ms for up to `timeout`.
bool eventually(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < timeout) {
    if (done()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return done();
}

class FieldDevices : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test_support::have_program("socat")) GTEST_SKIP() << "socat is not installed";
    ASSERT_TRUE(pair_.start());
  }
  HeadingSourceConfig serial_source(const std::string& device) const {
    HeadingSourceConfig c;
    c.kind = HeadingSourceKind::kNmeaSerial;
    c.serial = {device, 4800};
    c.retry_s = 0.2;
    return c;
  }
  void write(io::SerialPort& port, const std::string& bytes) {
    ASSERT_EQ(port.write_all(bytes, 1000).status, io::IoStatus::kOk);
  }

  ScratchDir dir_{"helmtune-field-devices"};
  PtyPair pair_{dir_};
  VehicleClock clock_;
};

TEST_F(FieldDevices, NmeaStreamGivesHeadingSpeedAndRpmStampedOnArrival) {
  NmeaStream stream(serial_source(pair_.a()), clock_);
  io::SerialPort other(pair_.b(), 4800);
  ASSERT_TRUE(eventually([&] { return stream.status().connected; }, 3s));
  const double before = clock_.now_s();
  write(other, sentence("HEHDT,123.4,T") +
                   sentence("GPRMC,120000.00,A,4500.000,N,01400.000,E,3.0,77.0,201226,,,A") +
                   sentence("ERRPM,S,1,1500.0,10.0,A"));
  ASSERT_TRUE(eventually([&] { return stream.latest_rpm().has_value(); }, 2s));
  const double after = clock_.now_s();
  const CompassSample h = stream.latest_heading();
  EXPECT_EQ(h.seq, 1u);
  EXPECT_NEAR(rad_to_deg(h.heading_rad), 123.4, 1e-9);
  EXPECT_GE(h.stamp_s, before);
  EXPECT_LE(h.stamp_s, after);
  ASSERT_TRUE(stream.latest_speed().has_value());
  EXPECT_NEAR(stream.latest_speed()->track.speed_mps, 3.0 * 1852.0 / 3600.0, 1e-9);
  EXPECT_NEAR(rad_to_deg(stream.latest_speed()->track.course_rad.value()), 77.0, 1e-9);
  EXPECT_DOUBLE_EQ(stream.latest_rpm()->rpm, 1500.0);
  EXPECT_EQ(stream.status().sentences_ok, 3u);

  // Garbage, a bad checksum and a sentence split across writes: counted, the heading moves on.
  write(other, std::string("\x01\xff\x7f noise\r\n", 11) + "$HEHDT,200.0,T*00\r\n");
  const std::string split = sentence("HCHDT,10.5,T");
  write(other, split.substr(0, 7));
  std::this_thread::sleep_for(50ms);
  write(other, split.substr(7));
  ASSERT_TRUE(eventually([&] { return stream.latest_heading().seq == 2; }, 2s));
  EXPECT_NEAR(rad_to_deg(stream.latest_heading().heading_rad), 10.5, 1e-9);
  const DeviceStatus s = stream.status();
  EXPECT_EQ(s.sentences_ok, 4u);
  EXPECT_EQ(s.bad_checksum, 1u);
  EXPECT_EQ(s.unparsable, 1u);
  EXPECT_NE(s.last_error.find("checksum"), std::string::npos) << s.last_error;
}

// A magnetic heading with nothing to make it true (HDM, no declination configured) is
// refused and said so, never taken as the true heading; with a declination it is true.
TEST_F(FieldDevices, AMagneticHeadingWithoutDeclinationIsNeverTakenAsTrue) {
  NmeaStream stream(serial_source(pair_.a()), clock_);
  io::SerialPort other(pair_.b(), 4800);
  ASSERT_TRUE(eventually([&] { return stream.status().connected; }, 3s));
  write(other, sentence("HCHDM,100.0,M") + sentence("HEHDT,50.0,T"));
  ASSERT_TRUE(eventually([&] { return stream.latest_heading().seq == 1; }, 2s));
  EXPECT_NEAR(rad_to_deg(stream.latest_heading().heading_rad), 50.0, 1e-9);
  EXPECT_EQ(stream.status().unparsable, 1u);
  EXPECT_EQ(stream.status().sentences_ok, 1u);  // each line counted once
  EXPECT_NE(stream.status().last_error.find("HDM gives a magnetic heading"), std::string::npos)
      << stream.status().last_error;

  HeadingSourceConfig with = serial_source(pair_.a());
  with.declination_rad = deg_to_rad(3.0);
  pair_.kill();
  ASSERT_TRUE(pair_.start());
  NmeaStream declined(with, clock_);
  io::SerialPort again(pair_.b(), 4800);
  ASSERT_TRUE(eventually([&] { return declined.status().connected; }, 3s));
  write(again, sentence("HCHDM,100.0,M"));
  ASSERT_TRUE(eventually([&] { return declined.latest_heading().seq == 1; }, 2s));
  EXPECT_NEAR(rad_to_deg(declined.latest_heading().heading_rad), 103.0, 1e-9);
}

TEST_F(FieldDevices, UnpluggedCompassIsReopenedAndItsHeadingResumes) {
  NmeaStream stream(serial_source(pair_.a()), clock_);
  ASSERT_TRUE(eventually([&] { return stream.status().connected; }, 3s));
  {
    io::SerialPort other(pair_.b(), 4800);
    write(other, sentence("HEHDT,45.0,T"));
    ASSERT_TRUE(eventually([&] { return stream.latest_heading().seq == 1; }, 2s));
  }
  pair_.kill();
  ASSERT_TRUE(eventually([&] { return !stream.status().connected; }, 2s));
  EXPECT_NE(stream.status().last_error.find(pair_.a()), std::string::npos)
      << stream.status().last_error;
  ASSERT_TRUE(pair_.start());
  ASSERT_TRUE(eventually([&] { return stream.status().connected; }, 3s));
  io::SerialPort other(pair_.b(), 4800);
  // The reader may reopen a moment after the link appears: repeat until it is read.
  ASSERT_TRUE(eventually(
      [&] {
        write(other, sentence("HEHDT,46.0,T"));
        return stream.latest_heading().seq >= 2;
      },
      3s));
  EXPECT_NEAR(rad_to_deg(stream.latest_heading().heading_rad), 46.0, 1e-9);
  EXPECT_EQ(stream.status().reconnects, 1u);
}

TEST_F(FieldDevices, AMissingCompassIsWaitedForAndNamed) {
  NmeaStream stream(serial_source(dir_.file("no-such-tty").string()), clock_);
  ASSERT_TRUE(eventually(
      [&] { return stream.status().last_error.find("waiting for the device") == 0; }, 2s));
  const DeviceStatus s = stream.status();
  EXPECT_FALSE(s.connected);
  EXPECT_NE(s.last_error.find("no-such-tty"), std::string::npos) << s.last_error;
  EXPECT_EQ(stream.latest_heading().seq, 0u);
}

// The Maestro emulator on the far end of the pair, served by a thread.
class EmulatedMaestro {
 public:
  explicit EmulatedMaestro(const std::string& device) : port_(device, 115200) {
    thread_ = std::thread([this] {
      char buf[256];
      while (!stop_) {
        const io::IoResult r = port_.read_some(buf, sizeof buf, 20);
        std::lock_guard<std::mutex> lock(mutex_);
        if (r.status == io::IoStatus::kOk) {
          const std::string reply = emulator_.feed(std::string_view(buf, r.bytes));
          if (!reply.empty()) port_.write_all(reply, 100);
        }
        emulator_.advance(0.02);
      }
    });
  }
  ~EmulatedMaestro() {
    stop_ = true;
    thread_.join();
  }
  template <typename F>
  auto with(F&& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    return f(emulator_);
  }

 private:
  io::SerialPort port_;
  io::MaestroEmulator emulator_;
  std::mutex mutex_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST_F(FieldDevices, MaestroRudderSendsPulsesAtTheServoRateAndReadsTheRudderSensor) {
  EmulatedMaestro far(pair_.b());
  MaestroConfig m;
  m.serial = {pair_.a(), 115200};
  m.channel = 0;
  m.us_per_deg = 20.0;
  m.feedback_channel = 1;
  MaestroRudder rudder(m, deg_to_rad(35.0), deg_to_rad(40.0));
  ASSERT_TRUE(eventually([&] { return rudder.fault().empty(); }, 3s)) << rudder.fault();
  // 40 deg/s at 20 us/deg = 800 us/s = 32 units of 0.25 us per 10 ms.
  EXPECT_EQ(far.with([](auto& e) { return e.speed(0); }), 32);
  // The potentiometer at +10 deg: 512 + 8 * 10 counts.
  far.with([](auto& e) { return e.feed(io::maestro::encode_set_target(1, 592)); });
  rudder.command_rudder(deg_to_rad(10.0));
  EXPECT_TRUE(
      eventually([&] { return far.with([](auto& e) { return e.target_qus(0); }) == 6800; }, 2s));
  EXPECT_NEAR(rad_to_deg(rudder.last_command_rad()), 10.0, 1e-12);
  ASSERT_TRUE(eventually([&] { return rudder.measured_rad().has_value(); }, 2s));
  EXPECT_NEAR(rad_to_deg(*rudder.measured_rad()), 10.0, 0.01);
  // Beyond the rudder limit and the pulse range: clamped.
  rudder.command_rudder(deg_to_rad(80.0));
  EXPECT_TRUE(
      eventually([&] { return far.with([](auto& e) { return e.target_qus(0); }) == 8000; }, 2s));
  EXPECT_DOUBLE_EQ(MaestroRudder::pulse_us(m, deg_to_rad(-30.0)), 1000.0);
  m.sign = -1;
  EXPECT_DOUBLE_EQ(MaestroRudder::pulse_us(m, deg_to_rad(10.0)), 1300.0);
}

TEST_F(FieldDevices, AnUnpluggedMaestroIsAFaultAndNoCommandIsQueued) {
  MaestroConfig m;
  m.serial = {pair_.a(), 115200};
  std::optional<EmulatedMaestro> far;
  far.emplace(pair_.b());
  MaestroRudder rudder(m, deg_to_rad(35.0), deg_to_rad(40.0));
  ASSERT_TRUE(eventually([&] { return rudder.fault().empty(); }, 3s)) << rudder.fault();
  // The default 14 us/deg at 40 deg/s is 22.4 units: rounded up, never slower than the servo.
  EXPECT_EQ(far->with([](auto& e) { return e.speed(0); }), 23);
  far.reset();
  pair_.kill();
  // The next command finds the port gone.
  ASSERT_TRUE(eventually(
      [&] {
        try {
          rudder.command_rudder(deg_to_rad(5.0));
        } catch (const std::exception&) {
          return true;
        }
        return false;
      },
      3s));
  EXPECT_NE(rudder.fault().find(pair_.a()), std::string::npos) << rudder.fault();
  EXPECT_THROW(rudder.command_rudder(deg_to_rad(20.0)), std::runtime_error);
  ASSERT_TRUE(pair_.start());
  far.emplace(pair_.b());
  ASSERT_TRUE(eventually([&] { return rudder.fault().empty(); }, 5s)) << rudder.fault();
  // Back at the centre, not at a command sent while it was gone.
  EXPECT_EQ(far->with([](auto& e) { return e.target_qus(0); }), 6000);
  EXPECT_EQ(rudder.status().reconnects, 1u);
}

// The field vehicle's n^2 from the RPM sentence (n2_per_rpm2 * rpm^2) while it is fresh,
// the configured n^2 once it is stale; its speed over ground from RMC, none once stale.
TEST_F(FieldDevices, FieldVehicleTakesNSquaredFromRpmAndSpeedFromTheGps) {
  AgentConfig c;
  c.autopilot.propeller_n2 = 30.0;
  c.vehicle.heading = serial_source(pair_.a());
  c.vehicle.propeller.kind = PropellerSourceKind::kNmeaRpm;
  c.vehicle.propeller.n2_per_rpm2 = 1.6e-5;
  c.vehicle.propeller.stale_s = 0.5;
  c.vehicle.rudder = RudderActuatorKind::kMaestro;
  c.vehicle.maestro.serial.device = dir_.file("no-maestro").string();
  FieldVehicle v(c);
  EXPECT_FALSE(v.simulated());
  EXPECT_DOUBLE_EQ(v.propeller_n2(), 30.0);  // no RPM yet
  EXPECT_FALSE(v.ground_track(5.0).has_value());
  EXPECT_FALSE(v.rudder().fault().empty());  // the Maestro is missing
  ASSERT_TRUE(eventually([&] { return v.devices()[0].connected; }, 3s));
  io::SerialPort other(pair_.b(), 4800);
  write(other, sentence("ERRPM,S,1,1500.0,,A") +
                   sentence("GPRMC,120000.00,A,4500.000,N,01400.000,E,2.5,90.0,201226,,,A"));
  ASSERT_TRUE(eventually([&] { return v.ground_track(5.0).has_value(); }, 2s));
  EXPECT_NEAR(v.propeller_n2(), 36.0, 1e-9);
  EXPECT_NEAR(v.ground_track(5.0)->speed_mps, 2.5 * 1852.0 / 3600.0, 1e-9);
  ASSERT_TRUE(v.ground_track(5.0)->course_rad.has_value());
  EXPECT_NEAR(rad_to_deg(*v.ground_track(5.0)->course_rad), 90.0, 1e-9);
  std::this_thread::sleep_for(700ms);
  EXPECT_DOUBLE_EQ(v.propeller_n2(), 30.0);  // stale RPM: the configured n^2
  EXPECT_FALSE(v.ground_track(0.5).has_value());
  EXPECT_NE(v.describe().find("rudder maestro"), std::string::npos) << v.describe();
}

// ---- the config's vehicle section -------------------------------------------------------------

nlohmann::json shipped() {
  std::ifstream in(std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json");
  return nlohmann::json::parse(in);
}

std::string error_of(const nlohmann::json& j) {
  try {
    parse_config(j.dump(), "boat.json");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(FieldConfig, AFieldVehicleNeedsNoSimulationAndEachKeyIsChecked) {
  nlohmann::json j = shipped();
  j.erase("simulation");
  EXPECT_EQ(error_of(j),
            "boat.json: missing required key simulation (needed while vehicle.heading.source is "
            "\"sim\")");
  j["vehicle"] = {
      {"heading", {{"source", "nmea_serial"}, {"device", "/dev/ttyUSB0"}, {"baud", 4800}}},
      {"rudder", {{"actuator", "maestro"}, {"device", "/dev/ttyACM0"}, {"channel", 0}}},
      {"speed_band_mps", 0.3}};
  const AgentConfig c = parse_config(j.dump(), "boat.json");
  EXPECT_FALSE(c.vehicle.simulated());
  EXPECT_EQ(c.vehicle.heading.serial.device, "/dev/ttyUSB0");
  EXPECT_EQ(c.vehicle.rudder, RudderActuatorKind::kMaestro);
  EXPECT_DOUBLE_EQ(c.vehicle.speed_band_mps, 0.3);

  nlohmann::json bad = j;
  bad["vehicle"]["heading"]["baud"] = 4801;
  EXPECT_NE(error_of(bad).find("vehicle.heading.baud must be one of 4800"), std::string::npos)
      << error_of(bad);
  bad = j;
  bad["vehicle"]["heading"]["port"] = 10110;
  EXPECT_NE(
      error_of(bad).find("vehicle.heading.port is only for vehicle.heading.source \"nmea_udp\""),
      std::string::npos)
      << error_of(bad);
  bad = j;
  bad["vehicle"]["heading"]["source"] = "nmea";
  EXPECT_NE(error_of(bad).find("vehicle.heading.source must be \"sim\" or \"nmea_serial\""),
            std::string::npos)
      << error_of(bad);
  bad = j;
  bad["vehicle"]["rudder"]["feedback_channel"] = 0;
  EXPECT_NE(error_of(bad).find("feedback_channel must differ"), std::string::npos) << error_of(bad);
  bad = j;
  bad["vehicle"]["rudder"]["us_per_deg"] = 20;  // 1500 +- 700 us, beyond 1000..2000
  EXPECT_EQ(error_of(bad),
            "boat.json: vehicle.rudder pulses centre_us +- us_per_deg * rudder.max_deg = 1500 +- "
            "700 us must lie in [min_us, max_us] = [1000, 2000]");
  bad = j;
  bad["vehicle"]["rudder"]["actuator"] = "sim";
  EXPECT_NE(error_of(bad).find("a field vehicle needs its rudder"), std::string::npos)
      << error_of(bad);
  bad = j;
  bad["vehicle"]["propeller"] = {{"source", "nmea_rpm"}};
  EXPECT_NE(error_of(bad).find("vehicle.propeller.n2_per_rpm2"), std::string::npos)
      << error_of(bad);
  bad["vehicle"]["heading"] = {{"source", "gpsd"}};
  bad["vehicle"]["propeller"]["n2_per_rpm2"] = 1.6e-5;
  EXPECT_NE(error_of(bad).find("needs an NMEA heading source"), std::string::npos) << error_of(bad);
}

}  // namespace
}  // namespace helmtune::agent
