// Simulated vessel: the stand-in for Charlie until real sensors are wired.
// Yaw dynamics of eq. (1) with bias and a coloured wave torque, integrated by RK4; a rudder
// servo with saturation and rate limit; a compass sampled at its own rate with delay,
// Gaussian noise and quantisation. Deterministic for a given seed; no clock, simulated time.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "helmtune/compass.hpp"
#include "helmtune/yaw_model.hpp"

namespace helmtune {

struct CompassConfig {
  double rate_hz = 2.0;           // KVH Azimuth Gyrotrac on Charlie: 2 Hz
  double noise_std_rad = 0.0;     // white Gaussian noise
  double quantisation_rad = 0.0;  // 0: none
  double delay_s = 0.0;           // measurement-to-delivery latency
};

struct RudderServoConfig {
  double max_rad = 0.61;   // saturation, symmetric (35 deg)
  double rate_rps = 0.70;  // slew-rate limit (40 deg/s)
};

// First-order Gauss-Markov torque: a coloured disturbance with the given standard
// deviation and correlation time.
struct WaveConfig {
  double torque_std = 0.0;  // [V rad]
  double correlation_time_s = 2.0;
};

// A window of simulated time in which the compass delivers nothing (a test of the
// agent's stale-compass failsafe).
struct CompassOutage {
  double start_s = 0.0;
  double duration_s = 0.0;
};

struct VesselSimConfig {
  YawModel truth;              // includes the constant bias torque
  double propeller_n2 = 36.0;  // n^2 [V], constant (Section 1.1)
  CompassConfig compass;
  RudderServoConfig rudder;
  WaveConfig wave;
  double integration_step_s = 0.025;  // RK4 step
  double initial_heading_rad = 0.0;
  double initial_yaw_rate_rps = 0.0;
  std::uint64_t seed = 1;
  std::vector<CompassOutage> compass_outages;  // no compass samples inside these

  void validate() const;  // throws std::invalid_argument naming the field
};

class SimulatedVessel {
 public:
  explicit SimulatedVessel(const VesselSimConfig& config);

  // Servo target; saturated by the servo, NaN is ignored (the servo holds).
  void command_rudder(double rudder_rad);
  // Advances simulated time by dt_s (>= 0), delivering compass samples on schedule.
  void advance(double dt_s);

  double time_s() const { return t_s_; }
  const CompassSample& compass() const { return compass_; }
  double true_heading_rad() const;  // [0, 2 pi)
  double true_heading_unwrapped_rad() const { return psi_rad_; }
  double true_yaw_rate_rps() const { return r_rps_; }
  double rudder_rad() const { return rudder_rad_; }
  double rudder_command_rad() const { return rudder_cmd_rad_; }
  double propeller_n2() const { return config_.propeller_n2; }
  double wave_torque() const { return wave_torque_; }  // the disturbance now [V rad]
  const VesselSimConfig& config() const { return config_; }

 private:
  void integrate_step(double h_s);
  void deliver_compass(double t_sample_s);
  double heading_at(double t_s) const;  // from the history, for the delayed compass

  VesselSimConfig config_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double t_s_ = 0.0;
  double psi_rad_ = 0.0;
  double r_rps_ = 0.0;
  double rudder_rad_ = 0.0;
  double rudder_cmd_rad_ = 0.0;
  double wave_torque_ = 0.0;
  double next_compass_s_ = 0.0;
  CompassSample compass_;
  // Ring buffer of (t, psi) for the compass delay.
  std::vector<double> hist_t_, hist_psi_;
  std::size_t hist_head_ = 0, hist_size_ = 0;
};

}  // namespace helmtune
