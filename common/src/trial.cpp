#include "helmtune/trial.hpp"

#include <stdexcept>

#include "helmtune/angles.hpp"

namespace helmtune {

SimulatedTrial::SimulatedTrial(const VesselSimConfig& vessel, const AutopilotConfig& autopilot,
                               double control_period_s)
    : vessel_(vessel), autopilot_(autopilot), period_s_(control_period_s) {
  if (!(control_period_s > 0.0 && control_period_s <= 1.0)) {
    throw std::invalid_argument("trial: control period must be in (0, 1] s");
  }
  autopilot_.step(vessel_.time_s(), vessel_.compass());
}

void SimulatedTrial::step() {
  ++steps_;
  // Time from the step count: no accumulated rounding over an hour.
  const double t_next = static_cast<double>(steps_) * period_s_;
  vessel_.advance(t_next - vessel_.time_s());
  const double rudder = autopilot_.step(vessel_.time_s(), vessel_.compass());
  vessel_.command_rudder(rudder);
  if (recording_) {
    const AutopilotTelemetry& t = autopilot_.telemetry();
    record_.push_back({vessel_.time_s(), vessel_.true_heading_unwrapped_rad(), t.heading_rad,
                       t.reference_rad, rudder, vessel_.true_yaw_rate_rps(), t.yaw_rate_rps, t.mode,
                       t.relay_state});
  }
}

void SimulatedTrial::run_for(double duration_s) {
  const double end = time_s() + duration_s - 1e-9;
  while (time_s() < end) step();
}

bool SimulatedTrial::run_until(const std::function<bool()>& done, double max_s) {
  const double end = time_s() + max_s - 1e-9;
  while (time_s() < end) {
    step();
    if (done()) return true;
  }
  return false;
}

VesselSimConfig charlie_vessel() {
  VesselSimConfig v;
  v.truth.inertia = 285.51;
  v.truth.quadratic_drag = 1140.4;
  v.propeller_n2 = 36.0;
  v.truth.bias_torque = 0.07 * v.propeller_n2 * deg_to_rad(25.0);
  v.compass.rate_hz = 2.0;
  v.compass.noise_std_rad = deg_to_rad(0.5);
  v.compass.quantisation_rad = deg_to_rad(0.1);
  v.compass.delay_s = 0.0;
  v.rudder.max_rad = deg_to_rad(35.0);
  v.rudder.rate_rps = deg_to_rad(40.0);
  v.wave.torque_std = 0.3;
  v.wave.correlation_time_s = 2.0;
  v.seed = 7;
  return v;
}

AutopilotConfig charlie_autopilot() {
  AutopilotConfig a;
  a.propeller_n2 = 36.0;
  a.rudder_max_rad = deg_to_rad(35.0);
  a.compass_noise_std_rad = deg_to_rad(0.5);
  a.prior_model = {200.0, 800.0, 0.0, 0.0};  // a first guess, before any experiment
  a.initial_gains = design_gains(a.prior_model, a.design).value();
  a.experiment.relay_rudder_rad = deg_to_rad(25.0);
  a.experiment.hysteresis_rad = deg_to_rad(10.0);
  return a;
}

}  // namespace helmtune
