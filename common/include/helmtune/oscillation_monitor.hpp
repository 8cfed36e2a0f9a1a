// Self-oscillation monitor (Section 3.2, Fig. 3). At each relay switch it records the
// half-period that just ended: its extreme relay input, its duration and the relay input at
// the switch. The experiment has converged when the last N measurements are consistent
// (relative standard deviation under a threshold).
//
// With a bias the high and low half-periods differ systematically (that difference is what
// eq. (4) measures), so consistency is judged on quantities the bias does not alternate: for
// each pair of consecutive half-periods, their summed duration (the period), half the swing
// between their extremes (the amplitude) and half the difference of their switching levels
// (x_a*). The first half-period is discarded: it starts from wherever the vessel was.
//
// The extreme of a half-period is the vertex of a parabola fitted to the compass samples
// around the largest one: with constant torque and r ~ 0 at the turn the heading is close to
// parabolic there, and the fit removes the upward bias that noise gives a sample maximum.
//
// It ends an experiment that cannot work as early as it can tell, with a reason: no relay
// switch within a few expected half-periods (the relay does not overcome the disturbance), an
// oscillation too lopsided for the describing function (T_H / T_L, or the bias torque of
// eq. (4) against C), and the time limits, in seconds and in periods of the measured T.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "helmtune/identification.hpp"

namespace helmtune {

struct MonitorConfig {
  int required = 5;                   // N consistent measurements
  double max_relative_spread = 0.10;  // relative standard deviation threshold
  double time_limit_s = 300.0;        // the experiment gives up after this
  double safety_band_rad = 1.05;      // |relay input| beyond this aborts (60 deg)
  // Gives up after this many periods of the measured T (0: off), but never before
  // (N + 1) / 2 + 1 of them: an N raised by a command still leaves one period to spare.
  double time_limit_periods = 8.0;
  // No relay switch for this many expected half-periods ends it (0: off; else > 1).
  double stall_half_periods = 3.0;
  // max(T_H / T_L, T_L / T_H) over the consistent run beyond this ends it (0: off; else > 1).
  double max_time_ratio = 3.0;
  // |tau*| over the consistent run beyond this fraction of C ends it, in (0, 1]; the autopilot
  // also refuses an experiment whose model's bias is already beyond it.
  double max_bias_fraction = 0.8;

  void validate() const;  // throws std::invalid_argument naming the field
};

enum class MonitorPhase { kIdle, kCollecting, kConverged, kFailed };
enum class MonitorFailure {
  kNone,
  kTimeLimit,
  kSafetyBand,
  kAborted,
  kInconsistent,
  kStalled,   // no relay switch within stall_half_periods expected half-periods
  kLopsided,  // time ratio or bias torque beyond its limit
};

struct HalfPeriod {
  int polarity = 0;  // relay state during it: +1 / -1
  double duration_s = 0.0;
  double extreme_rad = 0.0;       // max input when high, min input when low
  double switch_input_rad = 0.0;  // input when it ended
  double rate_sq_integral = 0.0;  // integral of r|r| dt over it [rad^2/s], from the samples
};

struct MonitorProgress {
  MonitorPhase phase = MonitorPhase::kIdle;
  MonitorFailure failure = MonitorFailure::kNone;
  std::string reason;    // empty unless failed
  int half_periods = 0;  // recorded since the start (discarded one excluded)
  int collected = 0;     // measurements in the window, 0..required
  int consistent = 0;    // the newest of them that are consistent together
  int required = 0;
  double spread_amplitude = 0.0;  // relative standard deviations over the window
  double spread_period = 0.0;
  double spread_hysteresis = 0.0;
  double threshold = 0.0;
  double elapsed_s = 0.0;
  double time_limit_s = 0.0;            // the limit in force: time_limit_s, or fewer periods of T
  double expected_half_period_s = 0.0;  // given at start; 0 when unknown
};

class OscillationMonitor {
 public:
  explicit OscillationMonitor(const MonitorConfig& config = {});

  // Begins a new experiment with relay torque C (for the measurement it reports).
  // `expected_half_period_s` (e.g. predict_oscillation()'s) arms the no-switch check; 0 or
  // not finite leaves it off.
  void start(double relay_torque, double relay_input_rad, int relay_state,
             double expected_half_period_s);
  void start(double relay_torque, double relay_input_rad, int relay_state) {
    start(relay_torque, relay_input_rad, relay_state, 0.0);
  }
  void stop();  // back to idle, keeps nothing
  // Ends a collecting experiment as failed (kAborted) with a reason; keeps the history.
  void abort(MonitorFailure failure, std::string reason);
  // Ends a collecting experiment as converged before the consistency rule says so (the
  // caller judged the record sufficient). False, and nothing changes, unless collecting with
  // at least one half-period of each polarity.
  bool conclude();

  // Feed every control step, after the relay has been updated with the same input;
  // `new_sample` tells whether the input comes from a compass sample not seen before.
  // Returns true when this call recorded a half-period (the caller may publish progress).
  bool update(double relay_input_rad, int relay_state, double dt_s, bool new_sample = true);

  const MonitorProgress& progress() const { return progress_; }
  // Averages over the converged window; valid once phase is kConverged.
  OscillationMeasurement measurement() const;
  // The same over the newest `pairs` measurements only (pairs + 1 half-periods).
  OscillationMeasurement measurement(int pairs) const;
  const std::deque<HalfPeriod>& history() const { return history_; }

 private:
  void record(const HalfPeriod& hp);
  double fitted_extreme(int polarity, double raw_extreme, double duration_s) const;
  void evaluate();
  bool check_lopsided();
  double expected_half_period(int polarity) const;
  double time_limit_periods() const;  // in force: the configured one, raised to fit N
  std::string window_summary() const;
  void fail(MonitorFailure failure, std::string reason);

  MonitorConfig config_;
  MonitorProgress progress_;
  double relay_torque_ = 0.0;
  double expected_half_period_s_ = 0.0;
  int state_ = 0;
  double current_duration_s_ = 0.0;
  double current_extreme_rad_ = 0.0;
  double current_rate_sq_integral_ = 0.0;
  std::vector<double> sample_t_s_, sample_e_rad_;  // compass samples of the current half
  static constexpr std::size_t kRateSpan = 3;
  std::array<double, kRateSpan> recent_t_s_{}, recent_e_rad_{};  // ring of the last samples
  std::size_t recent_count_ = 0;
  bool first_discarded_ = false;
  std::deque<HalfPeriod> history_;  // the last required + 1 half-periods
  double mean_period_s_ = 0.0;      // over the window; 0 before the first pair
};

}  // namespace helmtune
