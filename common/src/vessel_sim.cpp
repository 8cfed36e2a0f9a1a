#include "helmtune/vessel_sim.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "helmtune/angles.hpp"

namespace helmtune {
namespace {

void require(bool ok, const char* name, double value, const char* allowed) {
  if (!ok) {
    std::ostringstream msg;
    msg << "simulated vessel: " << name << " must be " << allowed << ", got " << value;
    throw std::invalid_argument(msg.str());
  }
}

}  // namespace

void VesselSimConfig::validate() const {
  truth.validate();
  require(std::isfinite(propeller_n2) && propeller_n2 > 0.0, "propeller_n2", propeller_n2, "> 0");
  require(std::isfinite(compass.rate_hz) && compass.rate_hz > 0.0 && compass.rate_hz <= 100.0,
          "compass.rate_hz", compass.rate_hz, "in (0, 100]");
  require(std::isfinite(compass.noise_std_rad) && compass.noise_std_rad >= 0.0,
          "compass.noise_std_rad", compass.noise_std_rad, ">= 0");
  require(std::isfinite(compass.quantisation_rad) && compass.quantisation_rad >= 0.0,
          "compass.quantisation_rad", compass.quantisation_rad, ">= 0");
  require(std::isfinite(compass.delay_s) && compass.delay_s >= 0.0 && compass.delay_s <= 5.0,
          "compass.delay_s", compass.delay_s, "in [0, 5]");
  require(std::isfinite(rudder.max_rad) && rudder.max_rad > 0.0 && rudder.max_rad < kPi / 2,
          "rudder.max_rad", rudder.max_rad, "in (0, pi/2)");
  require(std::isfinite(rudder.rate_rps) && rudder.rate_rps > 0.0, "rudder.rate_rps",
          rudder.rate_rps, "> 0");
  require(std::isfinite(wave.torque_std) && wave.torque_std >= 0.0, "wave.torque_std",
          wave.torque_std, ">= 0");
  require(std::isfinite(wave.correlation_time_s) && wave.correlation_time_s > 0.0,
          "wave.correlation_time_s", wave.correlation_time_s, "> 0");
  require(
      std::isfinite(integration_step_s) && integration_step_s > 0.0 && integration_step_s <= 0.1,
      "integration_step_s", integration_step_s, "in (0, 0.1]");
  require(std::isfinite(initial_heading_rad), "initial_heading_rad", initial_heading_rad, "finite");
  require(std::isfinite(initial_yaw_rate_rps), "initial_yaw_rate_rps", initial_yaw_rate_rps,
          "finite");
  for (const CompassOutage& o : compass_outages) {
    require(std::isfinite(o.start_s) && o.start_s >= 0.0, "compass_outages.start_s", o.start_s,
            ">= 0");
    require(std::isfinite(o.duration_s) && o.duration_s > 0.0, "compass_outages.duration_s",
            o.duration_s, "> 0");
  }
}

SimulatedVessel::SimulatedVessel(const VesselSimConfig& config)
    : config_(config), rng_(config.seed) {
  config_.validate();
  psi_rad_ = config_.initial_heading_rad;
  r_rps_ = config_.initial_yaw_rate_rps;
  wave_torque_ = config_.wave.torque_std * normal_(rng_);
  const auto capacity =
      static_cast<std::size_t>(std::ceil(config_.compass.delay_s / config_.integration_step_s) +
                               std::ceil(config_.compass.delay_s * config_.compass.rate_hz) + 4.0);
  hist_t_.assign(capacity, 0.0);
  hist_psi_.assign(capacity, 0.0);
  hist_t_[0] = 0.0;
  hist_psi_[0] = psi_rad_;
  hist_size_ = 1;
  deliver_compass(0.0);
}

void SimulatedVessel::command_rudder(double rudder_rad) {
  if (!std::isfinite(rudder_rad)) return;
  rudder_cmd_rad_ = std::clamp(rudder_rad, -config_.rudder.max_rad, config_.rudder.max_rad);
}

double SimulatedVessel::true_heading_rad() const { return wrap_2pi(psi_rad_); }

void SimulatedVessel::advance(double dt_s) {
  if (!(dt_s > 0.0)) return;
  const double t_end = t_s_ + dt_s;
  constexpr double kEps = 1e-12;
  while (t_s_ < t_end - kEps) {
    double h = std::min(config_.integration_step_s, t_end - t_s_);
    if (next_compass_s_ > t_s_ + kEps) h = std::min(h, next_compass_s_ - t_s_);
    integrate_step(h);
    if (t_s_ >= next_compass_s_ - kEps) deliver_compass(t_s_);
  }
}

void SimulatedVessel::integrate_step(double h_s) {
  // Servo: slew towards the command, then hold the mid-step angle for the torque.
  const double max_move = config_.rudder.rate_rps * h_s;
  const double before = rudder_rad_;
  rudder_rad_ += std::clamp(rudder_cmd_rad_ - rudder_rad_, -max_move, max_move);
  const double torque = config_.propeller_n2 * 0.5 * (before + rudder_rad_) + wave_torque_;

  // RK4 on (psi, r) with eq. (1); the bias torque is inside the model.
  const YawModel& m = config_.truth;
  const double r0 = r_rps_;
  const double k1p = r0, k1r = m.yaw_acceleration(r0, torque);
  const double r1 = r0 + 0.5 * h_s * k1r;
  const double k2p = r1, k2r = m.yaw_acceleration(r1, torque);
  const double r2 = r0 + 0.5 * h_s * k2r;
  const double k3p = r2, k3r = m.yaw_acceleration(r2, torque);
  const double r3 = r0 + h_s * k3r;
  const double k4p = r3, k4r = m.yaw_acceleration(r3, torque);
  psi_rad_ += h_s / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
  r_rps_ += h_s / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r);
  t_s_ += h_s;

  // Exact discretisation of the first-order Gauss-Markov wave torque.
  if (config_.wave.torque_std > 0.0) {
    const double phi = std::exp(-h_s / config_.wave.correlation_time_s);
    wave_torque_ =
        phi * wave_torque_ + config_.wave.torque_std * std::sqrt(1.0 - phi * phi) * normal_(rng_);
  }

  hist_head_ = (hist_head_ + 1) % hist_t_.size();
  hist_t_[hist_head_] = t_s_;
  hist_psi_[hist_head_] = psi_rad_;
  hist_size_ = std::min(hist_size_ + 1, hist_t_.size());
}

double SimulatedVessel::heading_at(double t_s) const {
  std::size_t i = hist_head_;
  for (std::size_t n = 0; n + 1 < hist_size_; ++n) {
    const std::size_t prev = (i + hist_t_.size() - 1) % hist_t_.size();
    if (hist_t_[prev] <= t_s) {
      const double span = hist_t_[i] - hist_t_[prev];
      const double w = span > 0.0 ? (t_s - hist_t_[prev]) / span : 1.0;
      return hist_psi_[prev] + std::clamp(w, 0.0, 1.0) * (hist_psi_[i] - hist_psi_[prev]);
    }
    i = prev;
  }
  return hist_psi_[i];
}

void SimulatedVessel::deliver_compass(double t_sample_s) {
  next_compass_s_ = t_sample_s + 1.0 / config_.compass.rate_hz;
  for (const CompassOutage& o : config_.compass_outages) {
    if (t_sample_s >= o.start_s && t_sample_s < o.start_s + o.duration_s) return;
  }
  double psi = heading_at(t_sample_s - config_.compass.delay_s);
  if (config_.compass.noise_std_rad > 0.0) psi += config_.compass.noise_std_rad * normal_(rng_);
  const double q = config_.compass.quantisation_rad;
  if (q > 0.0) psi = std::round(psi / q) * q;
  compass_.heading_rad = wrap_2pi(psi);
  compass_.stamp_s = t_sample_s;
  compass_.seq += 1;
}

}  // namespace helmtune
