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
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "helmtune/identification.hpp"

namespace helmtune {

struct MonitorConfig {
  int required = 5;                 // N consistent measurements
  double max_relative_spread = 0.10;  // relative standard deviation threshold
  double time_limit_s = 300.0;      // the experiment gives up after this
  double safety_band_rad = 1.05;    // |relay input| beyond this aborts (60 deg)

  void validate() const;            // throws std::invalid_argument naming the field
};

enum class MonitorPhase { kIdle, kCollecting, kConverged, kFailed };
enum class MonitorFailure { kNone, kTimeLimit, kSafetyBand, kAborted, kInconsistent };

struct HalfPeriod {
  int polarity = 0;                 // relay state during it: +1 / -1
  double duration_s = 0.0;
  double extreme_rad = 0.0;         // max input when high, min input when low
  double switch_input_rad = 0.0;    // input when it ended
  double rate_sq_integral = 0.0;    // integral of r|r| dt over it [rad^2/s], from the samples
};

struct MonitorProgress {
  MonitorPhase phase = MonitorPhase::kIdle;
  MonitorFailure failure = MonitorFailure::kNone;
  std::string reason;               // empty unless failed
  int half_periods = 0;             // recorded since the start (discarded one excluded)
  int collected = 0;                // measurements in the window, 0..required
  int required = 0;
  double spread_amplitude = 0.0;    // relative standard deviations over the window
  double spread_period = 0.0;
  double spread_hysteresis = 0.0;
  double threshold = 0.0;
  double elapsed_s = 0.0;
  double time_limit_s = 0.0;
};

class OscillationMonitor {
 public:
  explicit OscillationMonitor(const MonitorConfig& config = {});

  // Begins a new experiment with relay torque C (for the measurement it reports).
  void start(double relay_torque, double relay_input_rad, int relay_state);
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
  const std::deque<HalfPeriod>& history() const { return history_; }

 private:
  void record(const HalfPeriod& hp);
  double fitted_extreme(int polarity, double raw_extreme, double duration_s) const;
  void evaluate();
  void fail(MonitorFailure failure, std::string reason);

  MonitorConfig config_;
  MonitorProgress progress_;
  double relay_torque_ = 0.0;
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
};

}  // namespace helmtune
