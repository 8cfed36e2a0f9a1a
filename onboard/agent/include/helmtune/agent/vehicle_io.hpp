// The vehicle as the agent sees it: a heading source, a rudder actuator and the propeller
// rate. Real sensors and actuators implement these; until they are wired, the simulated
// vessel does, and the loop advances it to its own time each step. The agent builds its
// vehicle from the config (make_vehicle) and sees only these interfaces.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "helmtune/compass.hpp"
#include "helmtune/vessel_sim.hpp"

namespace helmtune::agent {

// One device's health, for AgentStatus and the operator.
struct DeviceStatus {
  std::string name;  // "compass nmea_serial /dev/ttyUSB0", "rudder maestro /dev/ttyACM0"
  bool connected = false;
  std::uint64_t sentences_ok = 0;  // NMEA sentences decoded; Maestro: commands written
  std::uint64_t bad_checksum = 0;
  std::uint64_t unparsable = 0;  // unparsable, invalid, overlong or garbage lines
  std::uint64_t reconnects = 0;
  std::string last_error;  // empty if none yet
};

// Over ground, from a GPS fix.
struct GroundTrack {
  double speed_mps = 0.0;
  std::optional<double> course_rad;  // true, [0, 2 pi); nullopt when the fix gave none
};

class HeadingSource {
 public:
  virtual ~HeadingSource() = default;
  // The newest sample; its seq changes when a new one has arrived.
  virtual CompassSample latest_heading() const = 0;
};

class RudderActuator {
 public:
  virtual ~RudderActuator() = default;
  // Throws std::runtime_error if the command could not be sent.
  virtual void command_rudder(double rudder_rad) = 0;
  // The last command the actuator accepted [rad] (0 before the first).
  virtual double last_command_rad() const = 0;
  // Why the actuator cannot steer now (its port is gone, ...); empty when it can.
  virtual std::string fault() const { return {}; }
  // The rudder angle a rudder-angle sensor measures [rad]; nullopt without one.
  virtual std::optional<double> measured_rad() const { return std::nullopt; }
};

class PropellerRate {
 public:
  virtual ~PropellerRate() = default;
  virtual double propeller_n2() const = 0;  // n^2 [V]
};

// A whole vehicle: its three interfaces and its clock.
class Vehicle {
 public:
  virtual ~Vehicle() = default;
  virtual HeadingSource& heading() = 0;
  virtual RudderActuator& rudder() = 0;
  virtual PropellerRate& propeller() = 0;
  // Brings the vehicle up to loop time `t_s` (the simulation integrates to it).
  virtual void advance_to(double t_s) = 0;
  // The vehicle's own clock, the time base of its samples' stamps.
  virtual double now_s() const = 0;
  virtual bool simulated() const = 0;
  virtual std::string describe() const = 0;  // for the start-up line
  // The real devices' health (none for the simulated vessel).
  virtual std::vector<DeviceStatus> devices() const { return {}; }
  // Speed and course over ground from a GPS fix no older than `max_age_s`; nullopt without one.
  virtual std::optional<GroundTrack> ground_track(double /*max_age_s*/) const {
    return std::nullopt;
  }
};

class SimulatedVehicle final : public Vehicle,
                               public HeadingSource,
                               public RudderActuator,
                               public PropellerRate {
 public:
  explicit SimulatedVehicle(const VesselSimConfig& config) : vessel_(config) {}

  HeadingSource& heading() override { return *this; }
  RudderActuator& rudder() override { return *this; }
  PropellerRate& propeller() override { return *this; }
  // Advances the simulation to loop time `t_s` (no-op for a time already passed).
  void advance_to(double t_s) override { vessel_.advance(t_s - vessel_.time_s()); }
  double now_s() const override { return vessel_.time_s(); }
  bool simulated() const override { return true; }
  std::string describe() const override { return "simulated vessel"; }

  CompassSample latest_heading() const override { return vessel_.compass(); }
  void command_rudder(double rudder_rad) override { vessel_.command_rudder(rudder_rad); }
  double last_command_rad() const override { return vessel_.rudder_command_rad(); }
  double propeller_n2() const override { return vessel_.propeller_n2(); }

  const SimulatedVessel& vessel() const { return vessel_; }

 private:
  SimulatedVessel vessel_;
};

// Centres the rudder when it goes out of scope, however that happens (an exception, an
// early return): the structural half of the agent's safe stop. Never throws; a failure to
// centre is reported on stderr.
class RudderCentring {
 public:
  explicit RudderCentring(RudderActuator& rudder) : rudder_(rudder) {}
  RudderCentring(const RudderCentring&) = delete;
  RudderCentring& operator=(const RudderCentring&) = delete;
  ~RudderCentring();

 private:
  RudderActuator& rudder_;
};

struct AgentConfig;
// The vehicle the config describes: the simulated vessel of its `simulation`, or the field
// devices of its `vehicle` (field_devices.hpp).
std::unique_ptr<Vehicle> make_vehicle(const AgentConfig& config);

}  // namespace helmtune::agent
