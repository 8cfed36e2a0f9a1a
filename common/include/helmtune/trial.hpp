// A simulated trial: the autopilot in closed loop with the simulated vessel, stepped at the
// control period on simulated time. Used by the tests, the benchmark and the demo.
#pragma once

#include <functional>
#include <vector>

#include "helmtune/autopilot.hpp"
#include "helmtune/vessel_sim.hpp"

namespace helmtune {

struct TrialSample {
  double t_s = 0.0;
  double true_heading_rad = 0.0;  // unwrapped
  double heading_rad = 0.0;       // estimate, [0, 2 pi)
  double reference_rad = 0.0;
  double rudder_cmd_rad = 0.0;
  double true_yaw_rate_rps = 0.0;
  double yaw_rate_rps = 0.0;  // estimate
  Mode mode = Mode::kIdle;
  int relay_state = 0;
};

class SimulatedTrial {
 public:
  SimulatedTrial(const VesselSimConfig& vessel, const AutopilotConfig& autopilot,
                 double control_period_s = 0.125);

  void step();  // one control period
  void run_for(double duration_s);
  // Steps until `done()` or `max_s` of simulated time; returns whether `done()` held.
  bool run_until(const std::function<bool()>& done, double max_s);

  Autopilot& autopilot() { return autopilot_; }
  SimulatedVessel& vessel() { return vessel_; }
  double time_s() const { return vessel_.time_s(); }
  double control_period_s() const { return period_s_; }

  void set_recording(bool on) { recording_ = on; }
  const std::vector<TrialSample>& record() const { return record_; }
  void clear_record() { record_.clear(); }

 private:
  SimulatedVessel vessel_;
  Autopilot autopilot_;
  double period_s_;
  long long steps_ = 0;
  bool recording_ = false;
  std::vector<TrialSample> record_;
};

// The paper's Charlie (Table 1, row 4 as truth) with a 7 % bias torque, 2 Hz compass with
// 0.5 deg noise, and initial gains designed from a rough first guess of the model.
VesselSimConfig charlie_vessel();
AutopilotConfig charlie_autopilot();

}  // namespace helmtune
