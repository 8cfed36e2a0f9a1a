// The boat's own devices behind the vehicle interfaces (vehicle_io.hpp): an NMEA 0183 stream
// (serial port or UDP) giving heading, speed over ground and propeller rpm, and a Pololu
// Maestro steering the rudder servo. Each device runs on its own thread, so the control loop
// never waits for a port: it reads the newest sample (stamped on arrival on the vehicle's
// clock) and hands over the newest rudder command. A device that is missing or goes away is
// reopened every retry period; while it is gone its data ages (the heading goes stale, the
// autopilot fails safe) and rudder commands are not queued: only the newest is ever sent.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "helmtune/agent/config.hpp"
#include "helmtune/agent/vehicle_io.hpp"

namespace helmtune::agent {

// The vehicle's clock: seconds since `epoch` on CLOCK_MONOTONIC.
class VehicleClock {
 public:
  VehicleClock() : epoch_(std::chrono::steady_clock::now()) {}
  double now_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_).count();
  }
  // A CLOCK_MONOTONIC stamp [ns] (steady_clock's on Linux) on this clock.
  double from_monotonic_ns(std::int64_t ns) const {
    return 1e-9 * static_cast<double>(ns) -
           std::chrono::duration<double>(epoch_.time_since_epoch()).count();
  }

 private:
  std::chrono::steady_clock::time_point epoch_;
};

struct SpeedSample {
  GroundTrack track;
  double stamp_s = 0.0;
};

struct RpmSample {
  double rpm = 0.0;
  double stamp_s = 0.0;
};

// Where heading, speed and rpm come from: a device read on its own thread, which stores the
// newest samples here; the control loop reads them under a short lock.
class SensorStream {
 public:
  virtual ~SensorStream() = default;
  SensorStream(const SensorStream&) = delete;
  SensorStream& operator=(const SensorStream&) = delete;

  CompassSample latest_heading() const;
  std::optional<SpeedSample> latest_speed() const;
  std::optional<RpmSample> latest_rpm() const;
  DeviceStatus status() const;

 protected:
  SensorStream(const HeadingSourceConfig& config, const VehicleClock& clock);
  // Runs `body` on the thread; stop() (from the subclass's destructor) ends and joins it.
  void start(std::function<void()> body);
  void stop();
  // Sleeps the retry period, or less when stopping; false when stopping.
  bool wait_retry();
  bool stopping() const;

  HeadingSourceConfig config_;
  const VehicleClock& clock_;
  mutable std::mutex mutex_;  // guards everything below
  std::condition_variable wake_;
  bool stop_ = false;
  CompassSample heading_;
  std::optional<SpeedSample> speed_;
  std::optional<RpmSample> rpm_;
  DeviceStatus status_;

 private:
  std::thread thread_;
};

// An NMEA stream on a serial port or a UDP port, decoded on its own thread.
class NmeaStream final : public SensorStream {
 public:
  NmeaStream(const HeadingSourceConfig& config, const VehicleClock& clock);
  ~NmeaStream() override { stop(); }

 private:
  void run();
};

// gpsd's heading (ATT: a compass or a dual-antenna GNSS) and TPV speed and course, through
// helmtune_gpsd on its own thread. gpsd 3.22 drops the gyro talker HE (helmtune_gpsd).
class GpsdStream final : public SensorStream {
 public:
  GpsdStream(const HeadingSourceConfig& config, const VehicleClock& clock);
  ~GpsdStream() override { stop(); }

 private:
  void run();
};

// The rudder on a Pololu Maestro channel; with a rudder-angle potentiometer on an input
// channel when configured (the Maestro's own position is the pulse it sends, not the rudder).
class MaestroRudder final : public RudderActuator {
 public:
  MaestroRudder(const MaestroConfig& config, double rudder_max_rad, double rudder_rate_rps);
  ~MaestroRudder() override;  // centres, then stops the thread
  MaestroRudder(const MaestroRudder&) = delete;
  MaestroRudder& operator=(const MaestroRudder&) = delete;

  // Hands the command to the device thread; throws std::runtime_error while the port is
  // down (the command is dropped, never queued).
  void command_rudder(double rudder_rad) override;
  double last_command_rad() const override;
  std::string fault() const override;
  // The measured rudder angle [rad], when a feedback channel is configured and read.
  std::optional<double> measured_rad() const override;
  DeviceStatus status() const;

  // The pulse for a rudder angle, clamped to [min_us, max_us] (public for the tests).
  static double pulse_us(const MaestroConfig& c, double rudder_rad);

 private:
  void run();

  MaestroConfig config_;
  double rudder_max_rad_;
  int speed_units_;  // the Maestro's own slew limit for the configured servo rate
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  bool connected_ = false;
  std::optional<double> pending_rad_;  // newest command not written yet
  double last_rad_ = 0.0;
  std::optional<double> measured_rad_;
  DeviceStatus status_;
  std::thread thread_;
};

// A vehicle made of the config's field devices.
class FieldVehicle final : public Vehicle, public HeadingSource, public PropellerRate {
 public:
  explicit FieldVehicle(const AgentConfig& config);

  HeadingSource& heading() override { return *this; }
  RudderActuator& rudder() override { return *rudder_; }
  PropellerRate& propeller() override { return *this; }
  void advance_to(double) override {}  // the boat moves by itself
  double now_s() const override { return clock_.now_s(); }
  bool simulated() const override { return false; }
  std::string describe() const override;
  std::vector<DeviceStatus> devices() const override;
  std::optional<GroundTrack> ground_track(double max_age_s) const override;

  CompassSample latest_heading() const override { return stream_->latest_heading(); }
  double propeller_n2() const override;

 private:
  AgentConfig config_;
  VehicleClock clock_;
  std::unique_ptr<SensorStream> stream_;
  std::unique_ptr<MaestroRudder> rudder_;
};

}  // namespace helmtune::agent
