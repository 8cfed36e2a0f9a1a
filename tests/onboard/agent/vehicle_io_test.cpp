// The simulated vessel behind the agent's vehicle interfaces.
#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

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

// An actuator that records what it was told, and can be made to fail.
class RecordingActuator final : public RudderActuator {
 public:
  void command_rudder(double rudder_rad) override {
    if (fail) throw std::runtime_error("servo controller not answering");
    commands.push_back(rudder_rad);
  }
  double last_command_rad() const override { return commands.empty() ? 0.0 : commands.back(); }
  std::vector<double> commands;
  bool fail = false;
};

TEST(RudderCentring, AnExceptionLeavingTheLoopCentresTheRudder) {
  RecordingActuator servo;
  try {
    const RudderCentring centring(servo);
    servo.command_rudder(deg_to_rad(20.0));
    throw std::runtime_error("Not enough memory in the buffer stream");
  } catch (const std::runtime_error&) {
  }
  ASSERT_EQ(servo.commands.size(), 2u);
  EXPECT_DOUBLE_EQ(servo.commands[0], deg_to_rad(20.0));
  EXPECT_DOUBLE_EQ(servo.last_command_rad(), 0.0);
}

TEST(RudderCentring, AFailingActuatorDoesNotThrowFromTheGuard) {
  RecordingActuator servo;
  servo.command_rudder(deg_to_rad(-25.0));
  {
    const RudderCentring centring(servo);
    servo.fail = true;
  }                                                               // must not terminate
  EXPECT_DOUBLE_EQ(servo.last_command_rad(), deg_to_rad(-25.0));  // and says it is not centred
}

}  // namespace
}  // namespace helmtune::agent
