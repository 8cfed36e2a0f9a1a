// The simulated vessel behind the agent's vehicle interfaces.
#include <gtest/gtest.h>

#include "helmtune/agent/vehicle_io.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/trial.hpp"

namespace helmtune::agent {
namespace {

TEST(SimulatedVehicle, InterfacesReachTheVessel) {
  SimulatedVehicle sim(charlie_vessel());
  HeadingSource& heading = sim;
  RudderActuator& rudder = sim;
  PropellerRate& propeller = sim;
  EXPECT_DOUBLE_EQ(propeller.propeller_n2(), 36.0);
  const std::uint64_t first = heading.latest_heading().seq;
  rudder.command_rudder(deg_to_rad(10.0));
  sim.advance_to(2.0);
  EXPECT_EQ(heading.latest_heading().seq, first + 4);  // 2 Hz
  EXPECT_NEAR(heading.latest_heading().stamp_s, 2.0, 1e-12);
  EXPECT_NEAR(sim.vessel().rudder_rad(), deg_to_rad(10.0), 1e-12);
  EXPECT_GT(sim.vessel().true_yaw_rate_rps(), 0.0);
  sim.advance_to(1.0);  // the past: nothing happens
  EXPECT_NEAR(sim.vessel().time_s(), 2.0, 1e-12);
}

}  // namespace
}  // namespace helmtune::agent
