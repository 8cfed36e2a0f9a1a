#include "helmtune/agent/vehicle_io.hpp"

#include "helmtune/agent/config.hpp"

namespace helmtune::agent {

std::unique_ptr<Vehicle> make_vehicle(const AgentConfig& config) {
  return std::make_unique<SimulatedVehicle>(config.simulation);
}

}  // namespace helmtune::agent
