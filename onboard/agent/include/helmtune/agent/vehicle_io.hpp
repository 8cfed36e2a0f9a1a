// The vehicle as the agent sees it: a heading source, a rudder actuator and the propeller
// rate. Real sensors and actuators implement these; until they are wired, the simulated
// vessel does, and the loop advances it to its own time each step.
#pragma once

#include "helmtune/compass.hpp"
#include "helmtune/vessel_sim.hpp"

namespace helmtune::agent {

class HeadingSource {
 public:
  virtual ~HeadingSource() = default;
  // The newest sample; its seq changes when a new one has arrived.
  virtual CompassSample latest_heading() const = 0;
};

class RudderActuator {
 public:
  virtual ~RudderActuator() = default;
  virtual void command_rudder(double rudder_rad) = 0;
};

class PropellerRate {
 public:
  virtual ~PropellerRate() = default;
  virtual double propeller_n2() const = 0;  // n^2 [V]
};

class SimulatedVehicle final : public HeadingSource, public RudderActuator, public PropellerRate {
 public:
  explicit SimulatedVehicle(const VesselSimConfig& config) : vessel_(config) {}

  // Advances the simulation to loop time `t_s` (no-op for a time already passed).
  void advance_to(double t_s) { vessel_.advance(t_s - vessel_.time_s()); }

  CompassSample latest_heading() const override { return vessel_.compass(); }
  void command_rudder(double rudder_rad) override { vessel_.command_rudder(rudder_rad); }
  double propeller_n2() const override { return vessel_.propeller_n2(); }

  const SimulatedVessel& vessel() const { return vessel_; }

 private:
  SimulatedVessel vessel_;
};

}  // namespace helmtune::agent
