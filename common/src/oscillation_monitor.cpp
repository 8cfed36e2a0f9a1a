#include "helmtune/oscillation_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>

#include "helmtune/angles.hpp"
#include "helmtune/text.hpp"

namespace helmtune {
namespace {

// Sample standard deviation over the mean; infinite when the mean is ~0.
double relative_spread(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  double mean = 0.0;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  double ss = 0.0;
  for (double x : v) ss += (x - mean) * (x - mean);
  const double sd = std::sqrt(ss / static_cast<double>(v.size() - 1));
  if (std::abs(mean) < 1e-12) return INFINITY;
  return sd / std::abs(mean);
}

struct Spreads {
  double period = 0.0, amplitude = 0.0, hysteresis = 0.0;
  bool under(double threshold) const {
    return period < threshold && amplitude < threshold && hysteresis < threshold;
  }
};

}  // namespace

void MonitorConfig::validate() const {
  auto fail = [](const char* name, double v, const char* allowed) {
    std::ostringstream msg;
    msg << "experiment: " << name << " must be " << allowed << ", got " << v;
    throw std::invalid_argument(msg.str());
  };
  if (required < 2 || required > 50) fail("half_periods_required", required, "in [2, 50]");
  if (!(max_relative_spread > 0.0 && max_relative_spread < 1.0)) {
    fail("spread_threshold", max_relative_spread, "in (0, 1)");
  }
  if (!(time_limit_s > 0.0 && time_limit_s <= 3600.0)) {
    fail("time_limit_s", time_limit_s, "in (0, 3600]");
  }
  if (!(safety_band_rad > 0.0 && safety_band_rad <= kPi)) {
    fail("safety_band_rad", safety_band_rad, "in (0, pi]");
  }
  if (!(time_limit_periods == 0.0 || (time_limit_periods >= 1.0 && time_limit_periods <= 100.0))) {
    fail("time_limit_periods", time_limit_periods, "0 (off) or in [1, 100]");
  }
  if (!(stall_half_periods == 0.0 || (stall_half_periods > 1.0 && stall_half_periods <= 100.0))) {
    fail("stall_half_periods", stall_half_periods, "0 (off) or in (1, 100]");
  }
  if (!(max_time_ratio == 0.0 || (max_time_ratio > 1.0 && max_time_ratio <= 100.0))) {
    fail("max_time_ratio", max_time_ratio, "0 (off) or in (1, 100]");
  }
  if (!(max_bias_fraction > 0.0 && max_bias_fraction <= 1.0)) {
    fail("max_bias_fraction", max_bias_fraction, "in (0, 1]");
  }
}

OscillationMonitor::OscillationMonitor(const MonitorConfig& config) : config_(config) {
  config_.validate();
  progress_.required = config_.required;
  progress_.threshold = config_.max_relative_spread;
  progress_.time_limit_s = config_.time_limit_s;
}

void OscillationMonitor::start(double relay_torque, double relay_input_rad, int relay_state,
                               double expected_half_period_s) {
  relay_torque_ = relay_torque;
  expected_half_period_s_ = std::isfinite(expected_half_period_s) && expected_half_period_s > 0.0
                                ? expected_half_period_s
                                : 0.0;
  state_ = relay_state;
  current_duration_s_ = 0.0;
  current_extreme_rad_ = relay_input_rad;
  current_rate_sq_integral_ = 0.0;
  sample_t_s_.clear();
  sample_e_rad_.clear();
  recent_count_ = 0;
  first_discarded_ = false;
  history_.clear();
  mean_period_s_ = 0.0;
  progress_ = MonitorProgress{};
  progress_.phase = MonitorPhase::kCollecting;
  progress_.required = config_.required;
  progress_.threshold = config_.max_relative_spread;
  progress_.time_limit_s = config_.time_limit_s;
  progress_.expected_half_period_s = expected_half_period_s_;
}

void OscillationMonitor::stop() {
  history_.clear();
  progress_.phase = MonitorPhase::kIdle;
}

double OscillationMonitor::time_limit_periods() const {
  // N + 1 half-periods after the discarded first one, and a period to spare.
  if (config_.time_limit_periods <= 0.0) return 0.0;
  return std::max(config_.time_limit_periods, 0.5 * (config_.required + 1) + 1.0);
}

double OscillationMonitor::expected_half_period(int polarity) const {
  // The prediction, or the half-periods of this polarity measured so far if they are longer
  // (a bias lengthens one of them; a rough model may be short).
  if (expected_half_period_s_ <= 0.0) return 0.0;
  double sum = 0.0;
  int n = 0;
  for (const HalfPeriod& hp : history_) {
    if (hp.polarity == polarity) {
      sum += hp.duration_s;
      ++n;
    }
  }
  return n > 0 ? std::max(expected_half_period_s_, sum / n) : expected_half_period_s_;
}

std::string OscillationMonitor::window_summary() const {
  std::ostringstream msg;
  msg << progress_.consistent << " of " << config_.required << " consistent half-period pairs";
  if (progress_.collected < 2) {
    msg << " (" << progress_.collected << " recorded, too few for a spread)";
  } else {
    msg << " (spread over the last " << progress_.collected << ": period "
        << percent(progress_.spread_period) << ", amplitude " << percent(progress_.spread_amplitude)
        << ", x_a* " << percent(progress_.spread_hysteresis) << "; threshold "
        << percent(config_.max_relative_spread) << ")";
  }
  return msg.str();
}

bool OscillationMonitor::update(double relay_input_rad, int relay_state, double dt_s,
                                bool new_sample) {
  if (progress_.phase != MonitorPhase::kCollecting) return false;
  if (!std::isfinite(relay_input_rad) || !(dt_s >= 0.0)) return false;
  progress_.elapsed_s += dt_s;
  current_duration_s_ += dt_s;

  if (std::abs(relay_input_rad) > config_.safety_band_rad) {
    std::ostringstream msg;
    msg << "heading error " << rad_to_deg(relay_input_rad) << " deg left the safety band of +-"
        << rad_to_deg(config_.safety_band_rad) << " deg";
    // Pushing back towards zero for longer than a half-period: not an overshoot.
    const double expected = expected_half_period(state_);
    if (relay_state == state_ && relay_state * relay_input_rad > 0.0 && expected > 0.0 &&
        current_duration_s_ > expected) {
      msg << "; the relay has pushed back for " << fixed(current_duration_s_, 1)
          << " s, longer than the expected half-period of " << fixed(expected, 1)
          << " s: the relay torque C = " << fixed(relay_torque_, 2)
          << " V rad is too weak against the disturbance";
    }
    fail(MonitorFailure::kSafetyBand, msg.str());
    return true;
  }

  if (new_sample) {
    // psi = ref - e, so r = -de/dt, taken over kRateSpan sample intervals (a secant that
    // keeps the noise of r well below that of a one-step difference); r|r| is integrated
    // over the latest interval.
    const double t = progress_.elapsed_s;
    if (recent_count_ >= kRateSpan && t > recent_t_s_[recent_count_ % kRateSpan]) {
      const std::size_t oldest = recent_count_ % kRateSpan;
      const std::size_t newest = (recent_count_ + kRateSpan - 1) % kRateSpan;
      const double r = -(relay_input_rad - recent_e_rad_[oldest]) / (t - recent_t_s_[oldest]);
      current_rate_sq_integral_ += r * std::abs(r) * (t - recent_t_s_[newest]);
    }
    recent_t_s_[recent_count_ % kRateSpan] = t;
    recent_e_rad_[recent_count_ % kRateSpan] = relay_input_rad;
    ++recent_count_;
  }

  bool recorded = false;
  if (relay_state != state_) {
    const double extreme = fitted_extreme(state_, current_extreme_rad_, current_duration_s_);
    HalfPeriod hp{state_, current_duration_s_, extreme, relay_input_rad, current_rate_sq_integral_};
    state_ = relay_state;
    current_duration_s_ = 0.0;
    current_extreme_rad_ = relay_input_rad;
    current_rate_sq_integral_ = 0.0;
    sample_t_s_.clear();
    sample_e_rad_.clear();
    if (first_discarded_) {
      record(hp);
      recorded = true;
    } else {
      first_discarded_ = true;
    }
  } else if (state_ > 0) {
    current_extreme_rad_ = std::max(current_extreme_rad_, relay_input_rad);
  } else {
    current_extreme_rad_ = std::min(current_extreme_rad_, relay_input_rad);
  }
  if (new_sample) {
    sample_t_s_.push_back(progress_.elapsed_s);
    sample_e_rad_.push_back(relay_input_rad);
  }
  if (progress_.phase != MonitorPhase::kCollecting) return true;

  const double expected = expected_half_period(state_);
  if (config_.stall_half_periods > 0.0 && expected > 0.0 &&
      current_duration_s_ > config_.stall_half_periods * expected) {
    std::ostringstream msg;
    msg << "no relay switch for " << fixed(current_duration_s_, 1) << " s ("
        << config_.stall_half_periods << " x the expected half-period of " << fixed(expected, 1)
        << " s): the relay torque C = " << fixed(relay_torque_, 2)
        << " V rad is too weak against the disturbance; heading error "
        << fixed(rad_to_deg(relay_input_rad), 1) << " deg";
    fail(MonitorFailure::kStalled, msg.str());
    return true;
  }

  // The limit in force: seconds, or periods of the measured T once there is one.
  double limit_s = config_.time_limit_s;
  const double periods = time_limit_periods();
  bool by_periods = false;
  if (periods > 0.0 && mean_period_s_ > 0.0 && periods * mean_period_s_ < limit_s) {
    limit_s = periods * mean_period_s_;
    by_periods = true;
  }
  progress_.time_limit_s = limit_s;
  if (progress_.elapsed_s > limit_s) {
    std::ostringstream msg;
    if (by_periods) {
      msg << "time limit " << periods << " periods (" << fixed(limit_s, 1)
          << " s at the measured T of " << fixed(mean_period_s_, 1) << " s) reached: ";
    } else {
      msg << "time limit " << config_.time_limit_s << " s reached: ";
    }
    msg << window_summary();
    fail(MonitorFailure::kTimeLimit, msg.str());
    return true;
  }
  return recorded;
}

double OscillationMonitor::fitted_extreme(int polarity, double raw_extreme,
                                          double duration_s) const {
  // Samples of the current half-period within 0.3 of its duration of the largest one.
  const std::size_t n = sample_e_rad_.size();
  if (n < 4) return raw_extreme;
  std::size_t best = 0;
  for (std::size_t i = 1; i < n; ++i) {
    if (polarity * sample_e_rad_[i] > polarity * sample_e_rad_[best]) best = i;
  }
  const double half_window = 0.3 * duration_s;
  // Fit about the largest sample, then once more about the fitted vertex.
  double centre_s = sample_t_s_[best];
  double extreme = raw_extreme;
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    int used = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double tau = sample_t_s_[i] - centre_s;
      if (std::abs(tau) > half_window) continue;
      const Eigen::Vector3d row(1.0, tau, tau * tau);
      ata += row * row.transpose();
      atb += row * sample_e_rad_[i];
      ++used;
    }
    if (used < 4) return extreme;
    const Eigen::Vector3d c = ata.ldlt().solve(atb);
    // A turning point of the right kind inside the window, else keep what we have.
    if (!(polarity * c(2) < 0.0)) return extreme;
    const double tau_v = -c(1) / (2.0 * c(2));
    if (!(std::abs(tau_v) <= half_window)) return extreme;
    extreme = c(0) - c(1) * c(1) / (4.0 * c(2));
    centre_s += tau_v;
  }
  return extreme;
}

void OscillationMonitor::record(const HalfPeriod& hp) {
  history_.push_back(hp);
  while (history_.size() > static_cast<std::size_t>(config_.required) + 1) history_.pop_front();
  progress_.half_periods += 1;
  evaluate();
}

void OscillationMonitor::evaluate() {
  std::vector<double> period, amplitude, hysteresis;
  for (std::size_t i = 1; i < history_.size(); ++i) {
    const HalfPeriod& a = history_[i - 1];
    const HalfPeriod& b = history_[i];
    period.push_back(a.duration_s + b.duration_s);
    amplitude.push_back(0.5 * std::abs(a.extreme_rad - b.extreme_rad));
    hysteresis.push_back(0.5 * std::abs(a.switch_input_rad - b.switch_input_rad));
  }
  const auto spreads_of_last = [&](std::size_t k) {
    const auto tail = [k](const std::vector<double>& v) {
      return relative_spread(
          std::vector<double>(v.end() - static_cast<std::ptrdiff_t>(k), v.end()));
    };
    return Spreads{tail(period), tail(amplitude), tail(hysteresis)};
  };
  const std::size_t n = period.size();
  progress_.collected = static_cast<int>(n);
  const Spreads window = spreads_of_last(n);
  progress_.spread_period = window.period;
  progress_.spread_amplitude = window.amplitude;
  progress_.spread_hysteresis = window.hysteresis;
  mean_period_s_ = 0.0;
  for (double t : period) mean_period_s_ += t / static_cast<double>(n);
  // The consistent run: the most of the newest measurements that are consistent together
  // (a single one always is).
  progress_.consistent = n > 0 ? 1 : 0;
  for (std::size_t k = n; k >= 2; --k) {
    if (spreads_of_last(k).under(config_.max_relative_spread)) {
      progress_.consistent = static_cast<int>(k);
      break;
    }
  }
  if (check_lopsided()) return;
  if (progress_.consistent >= config_.required) progress_.phase = MonitorPhase::kConverged;
}

bool OscillationMonitor::check_lopsided() {
  const int run = progress_.consistent;
  if (run < 1) return false;
  const OscillationMeasurement m = measurement(run);
  if (!(m.time_high_s > 0.0 && m.time_low_s > 0.0)) return false;
  const double ratio = std::max(m.time_high_s / m.time_low_s, m.time_low_s / m.time_high_s);
  const std::string over =
      run == 1 ? std::string(" over the last half-period pair")
               : " over the last " + std::to_string(run) + " consistent half-period pairs";
  if (config_.max_time_ratio > 0.0 && ratio > config_.max_time_ratio) {
    std::ostringstream msg;
    msg << "oscillation too lopsided to identify: "
        << (m.time_high_s > m.time_low_s ? "T_H / T_L = " : "T_L / T_H = ") << fixed(ratio, 2)
        << " (T_H " << fixed(m.time_high_s, 1) << " s, T_L " << fixed(m.time_low_s, 1) << " s)"
        << over << ", above the limit of " << config_.max_time_ratio
        << ": the disturbance is too strong for the relay torque C = " << fixed(relay_torque_, 2)
        << " V rad";
    fail(MonitorFailure::kLopsided, msg.str());
    return true;
  }
  // Eq. (4) with the drag balance, as identify() gives it; eq. (4) alone if it cannot.
  const Result<IdentifiedParameters> id = identify(m);
  const double bias =
      id.ok() ? id->bias_torque
              : m.relay_torque * (m.time_low_s - m.time_high_s) / (m.time_low_s + m.time_high_s);
  if (std::abs(bias) > config_.max_bias_fraction * m.relay_torque) {
    std::ostringstream msg;
    msg << "bias torque too large: tau* = " << fixed(bias, 2) << " V rad"
        << (id.ok() ? " (eq. 4 with the drag balance)" : " (eq. 4)") << over << " is "
        << fixed(100.0 * std::abs(bias) / m.relay_torque, 0)
        << " % of the relay torque C = " << fixed(m.relay_torque, 2)
        << " V rad, above the limit of " << fixed(100.0 * config_.max_bias_fraction, 0) << " %";
    fail(MonitorFailure::kLopsided, msg.str());
    return true;
  }
  return false;
}

void OscillationMonitor::abort(MonitorFailure failure, std::string reason) {
  if (progress_.phase == MonitorPhase::kIdle) return;
  fail(failure, std::move(reason));
}

bool OscillationMonitor::conclude() {
  if (progress_.phase != MonitorPhase::kCollecting) return false;
  bool high = false, low = false;
  for (const HalfPeriod& hp : history_) (hp.polarity > 0 ? high : low) = true;
  if (!high || !low) return false;
  progress_.phase = MonitorPhase::kConverged;
  return true;
}

void OscillationMonitor::fail(MonitorFailure failure, std::string reason) {
  progress_.phase = MonitorPhase::kFailed;
  progress_.failure = failure;
  progress_.reason = std::move(reason);
}

OscillationMeasurement OscillationMonitor::measurement() const {
  return measurement(static_cast<int>(history_.size()) - 1);
}

OscillationMeasurement OscillationMonitor::measurement(int pairs) const {
  const std::size_t used =
      std::min(history_.size(), static_cast<std::size_t>(std::max(pairs, 0)) + 1);
  const std::size_t first = history_.size() - used;
  double th = 0, tl = 0, peak_hi = 0, peak_lo = 0, sw_hi = 0, sw_lo = 0, rate_sq = 0;
  int n_hi = 0, n_lo = 0;
  // <r|r|> over whole periods only: an even number of the newest half-periods.
  const std::size_t skip = first + used % 2;
  double rate_sq_time = 0.0;
  for (std::size_t i = skip; i < history_.size(); ++i) {
    rate_sq += history_[i].rate_sq_integral;
    rate_sq_time += history_[i].duration_s;
  }
  for (std::size_t i = first; i < history_.size(); ++i) {
    const HalfPeriod& hp = history_[i];
    if (hp.polarity > 0) {
      th += hp.duration_s;
      peak_hi += hp.extreme_rad;
      sw_hi += hp.switch_input_rad;
      ++n_hi;
    } else {
      tl += hp.duration_s;
      peak_lo += hp.extreme_rad;
      sw_lo += hp.switch_input_rad;
      ++n_lo;
    }
  }
  OscillationMeasurement m;
  m.relay_torque = relay_torque_;
  if (n_hi == 0 || n_lo == 0) return m;
  th /= n_hi;
  peak_hi /= n_hi;
  sw_hi /= n_hi;
  tl /= n_lo;
  peak_lo /= n_lo;
  sw_lo /= n_lo;
  m.mean_rate_sq = rate_sq_time > 0.0 ? rate_sq / rate_sq_time : 0.0;
  m.time_high_s = th;
  m.time_low_s = tl;
  m.amplitude_rad = 0.5 * (peak_hi - peak_lo);
  m.offset_rad = 0.5 * (peak_hi + peak_lo);
  // A high half-period ends when the input falls below -x_a, a low one above +x_a.
  m.hysteresis_rad = 0.5 * (sw_lo - sw_hi);
  return m;
}

}  // namespace helmtune
