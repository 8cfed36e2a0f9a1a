// Signal analysis used to judge a heading controller (Section 4, Fig. 8 of the paper):
// the high-pass Butterworth filter and Welch power spectral density applied to the rudder,
// and the step-response figures (overshoot, first maximum, settling, rudder activity).
#pragma once

#include <vector>

namespace helmtune {

// One second-order section: y = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2) x.
struct Biquad {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0, a1 = 0.0, a2 = 0.0;
};

// Digital Butterworth high-pass of even `order`, designed by the bilinear transform with a
// pre-warped cut-off. `cutoff_rad_per_sample` is in (0, pi); the paper uses 3/4 pi.
// Throws std::invalid_argument naming the bad argument.
std::vector<Biquad> butterworth_highpass(int order, double cutoff_rad_per_sample);

// Magnitude of the cascade's frequency response at `w_rad_per_sample`.
double frequency_response_magnitude(const std::vector<Biquad>& sections, double w_rad_per_sample);

// Causal filtering through the cascade (direct form II transposed), zero initial state.
std::vector<double> filter(const std::vector<Biquad>& sections, const std::vector<double>& x);

struct Psd {
  std::vector<double> frequency_hz;  // 0 .. fs/2
  std::vector<double> density;       // one-sided, [unit^2 / Hz]
};

// Welch's method: Hann window of `segment_length` samples, 50% overlap, mean removed per
// segment, one-sided density scaled so that its integral over frequency is the variance.
// Bins are at k * fs / segment_length for k = 0 .. segment_length / 2.
// Throws std::invalid_argument when the signal is shorter than one segment, segment_length < 8
// or sample_rate_hz <= 0.
Psd welch_psd(const std::vector<double>& x, double sample_rate_hz, int segment_length = 64);

// Mean density over [f_lo_hz, f_hi_hz] (inclusive bins).
// Throws std::invalid_argument when no bin lies in the band.
double band_mean(const Psd& psd, double f_lo_hz, double f_hi_hz);

struct StepMetrics {
  double overshoot = 0.0;        // fraction of the step (0.0075 = 0.75 %)
  double first_maximum_s = 0.0;  // time of the largest value in the first lobe above the target
                                 // (time of the largest value if it never crosses)
  double settling_time_s = 0.0;  // last time the response is outside +-band of the target
  double rise_time_s = 0.0;      // 10 % to 90 % of the step, linearly interpolated
                                 // (infinity if 90 % is never reached)
  bool crossed_target = false;
};

// Figures of a step response y(t) from `initial` to `target` (any sign of step).
// `settling_band` is a fraction of the step (default 2 %). Times are relative to t[0].
// Throws std::invalid_argument unless t_s and y have equal lengths >= 2, t_s strictly increases,
// target != initial and settling_band > 0.
StepMetrics step_metrics(const std::vector<double>& t_s, const std::vector<double>& y,
                         double initial, double target, double settling_band = 0.02);

// Rudder activity over a record: mean absolute rate [unit/s] and total variation [unit].
// The mean rate is the total variation divided by the record duration. Throws
// std::invalid_argument on the same malformed inputs as step_metrics.
struct RudderActivity {
  double mean_abs_rate = 0.0;
  double total_variation = 0.0;
};
RudderActivity rudder_activity(const std::vector<double>& t_s, const std::vector<double>& rudder);

// The centred moving average of `x` over `width` samples (fewer where the window meets
// an end).
std::vector<double> centred_moving_average(const std::vector<double>& x, std::size_t width);

}  // namespace helmtune
