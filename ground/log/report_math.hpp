// The pure computations behind `helmtune-log report`: trial time, unwrapped headings, axis
// ticks, events and the steady segments between them, thinning to the pixel and the rudder
// PSD of Fig. 8 over segments. No files, no SVG; part of helmtune_log_core.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "helmtune/analysis.hpp"
#include "helmtune/transport/topics.hpp"

namespace helmtune::log {

// Trial time of every telemetry sample from its loop_time_s: the trial's own clock, whatever
// the wall clock did (a run at --speed 10 logs ten trial seconds per wall second). Where the
// loop time goes back (an agent restart) or is not finite, the axis continues from the
// previous sample by the log-time step scaled by the trial/log rate seen so far.
// Throws std::invalid_argument when the two vectors differ in length.
std::vector<double> trial_times(const std::vector<double>& log_s,
                                const std::vector<double>& loop_time_s);

// Maps log time to trial time for messages without a loop time (IdentificationStatus,
// GainsProposal, ActiveGains, Command): linear between telemetry samples, and beyond either
// end at the recording's mean trial/log rate.
class TrialClock {
 public:
  TrialClock() = default;
  // Throws std::invalid_argument for vectors of different lengths or a log time going back.
  TrialClock(std::vector<double> log_s, std::vector<double> trial_s);
  double at(double log_s) const;

 private:
  std::vector<double> log_s_, trial_s_;
  double rate_ = 1.0;  // trial seconds per log second
};

// A continuous angle from wrapped samples: each step adds the wrapped difference (wrap_pi) to
// the previous value, so 350 deg then 10 deg reads 350, 370. The first finite sample is taken
// in [0, 2 pi); non-finite samples stay NaN and do not break the chain.
std::vector<double> unwrap_rad(const std::vector<double>& wrapped_rad);

// `angle_rad` unwrapped the same way on its own chain, shifted by whole turns so that it
// starts next to `near_rad` (the unwrapped heading) at the first sample where both are
// finite: the reference beside the heading, stepping only where it steps.
// Throws std::invalid_argument when the lengths differ.
std::vector<double> unwrap_near(const std::vector<double>& angle_rad,
                                const std::vector<double>& near_rad);

enum class TickStyle {
  kPlain,
  kCompass,  // labels are the compass degrees [0, 360) of unwrapped degree values
};

struct Tick {
  double value = 0.0;
  std::string label;
};

// About how wide a label is on screen: 12 px sans-serif.
double text_width_px(const std::string& text);

// Round ticks (1, 2, 5 x 10^n) over [lo, hi] on an axis `length_px` long; the finest step
// whose labels keep a gap between them (their measured widths along a horizontal axis, the
// text height along a vertical one) and that gives at most 10 ticks. Labels never read "-0".
std::vector<Tick> axis_ticks(double lo, double hi, double length_px, bool vertical,
                             TickStyle style = TickStyle::kPlain);

// A tick label for `value` on a grid of `step`: as many decimals as the step needs, no "-0".
std::string tick_label(double value, double step);

// Indices of the points a polyline keeps when [x0, x1] is drawn `columns` pixels wide: the
// minimum and the maximum of each pixel column, in their order, so spikes survive and a
// series never carries more than 2 points per column. Non-finite y are left out.
// Throws std::invalid_argument when the lengths differ or columns < 1.
std::vector<std::size_t> thin_to_pixels(const std::vector<double>& x, const std::vector<double>& y,
                                        double x0, double x1, int columns);

// One telemetry sample on the trial's clock.
struct TrialSample {
  double t_s = 0.0;  // trial time
  double heading_rad = 0.0;
  double reference_rad = 0.0;
  double rudder_rad = 0.0;
  msg::Mode mode = msg::MODE_IDLE;
  msg::Estimator estimator = msg::ESTIMATOR_EULER_BACKWARD;
  msg::RelayState relay_state = msg::RELAY_OFF;
  double relay_output_rad = 0.0;
  double relay_hysteresis_rad = 0.0;
  bool heading_valid = true;  // a compass reading existed
};

enum class EventKind { kMode, kEstimator, kStep, kGains, kApproval };

struct TrialEvent {
  double t_s = 0.0;
  EventKind kind = EventKind::kMode;
  std::string label;  // short: "hold", "KF", "step 120°", "gains #7", "approved #7"
};

// Mode, estimator and reference changes (a step of more than `step_min_rad`) seen in the
// telemetry, at the first sample that shows them, merged with `other` (gain changes and
// approvals), sorted by time.
std::vector<TrialEvent> trial_events(const std::vector<TrialSample>& samples,
                                     const std::vector<TrialEvent>& other,
                                     double step_min_rad = 1e-6);

// A steady heading-hold stretch between events: samples [begin, end).
struct Segment {
  std::size_t begin = 0, end = 0;
  double start_s = 0.0;  // trial time of the first and of the last sample
  double end_s = 0.0;
  msg::Estimator estimator = msg::ESTIMATOR_EULER_BACKWARD;
  double reference_rad = 0.0;
  int gains_version = 0;  // gain changes (kGains events) before it
  double length_s() const { return end_s - start_s; }
};

struct SegmentOptions {
  double settle_s = 0.0;      // left out after the event (or gap) that opens a segment
  double min_length_s = 0.0;  // shorter ones are dropped
  double max_gap_s = 1.0;     // a longer telemetry gap cuts
};

// Heading-hold segments cut at every event and telemetry gap; none contains an event
// strictly inside (start_s, end_s]. Throws std::invalid_argument for negative options.
std::vector<Segment> hold_segments(const std::vector<TrialSample>& samples,
                                   const std::vector<TrialEvent>& events,
                                   const SegmentOptions& options);

// The segments Fig. 8 compares: the (gains, reference) group with the most time on both
// estimators (the larger of the two estimators' shorter totals); without a group that has
// both, each estimator's group with the most time.
std::vector<Segment> comparable_segments(const std::vector<Segment>& segments);

struct EstimatorPsd {
  msg::Estimator estimator = msg::ESTIMATOR_EULER_BACKWARD;
  std::vector<Segment> segments;
  Psd psd;                       // [deg^2/Hz]
  std::size_t windows = 0;       // Welch windows averaged
  double upper_band_mean = 0.0;  // over fs/4 .. fs/2 [deg^2/Hz]
};

// Sec. 4, Fig. 8: per estimator, each segment's rudder [deg] with its mean removed goes
// through the 8th-order Butterworth high-pass at 3/4 pi rad/sample (its first
// `welch_samples` / 8 outputs dropped as the filter's transient); the Welch densities of the
// segments are averaged weighted by their windows. Segments too short for one window are
// skipped. Throws std::invalid_argument for rate_hz <= 0 or welch_samples < 8.
std::vector<EstimatorPsd> rudder_psd(const std::vector<TrialSample>& samples,
                                     const std::vector<Segment>& segments, double rate_hz,
                                     int welch_samples);

// A relay half-period from the telemetry (Fig. 3): the relay switched at end_s after
// `duration_s` in `high`; peak is the largest |e| = |wrap(reference - heading)| in it.
struct HalfPeriod {
  double end_s = 0.0;
  double duration_s = 0.0;
  bool high = false;
  double peak_rad = 0.0;
};

// Half-periods between relay switches in samples [begin, end); the stretch before the
// first switch is not a whole half-period and is left out.
std::vector<HalfPeriod> half_periods(const std::vector<TrialSample>& samples, std::size_t begin,
                                     std::size_t end);

// The telemetry's median sample interval as a rate; 0 below two samples.
double median_rate_hz(const std::vector<TrialSample>& samples);

}  // namespace helmtune::log
