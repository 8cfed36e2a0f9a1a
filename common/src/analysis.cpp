// Signal analysis of Section 4 / Fig. 8 of the paper: high-pass Butterworth filtering and
// Welch PSD of the rudder signal, plus the step-response figures used to compare controllers.
#include "helmtune/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <unsupported/Eigen/FFT>

#include "helmtune/angles.hpp"

namespace helmtune {
namespace {

using Complex = std::complex<double>;

// Section response B(z)/A(z) evaluated at z = e^{j w}.
Complex section_response(const Biquad& s, double w_rad_per_sample) {
  const Complex z1 = std::polar(1.0, -w_rad_per_sample);  // z^-1
  const Complex z2 = z1 * z1;
  return (s.b0 + s.b1 * z1 + s.b2 * z2) / (1.0 + s.a1 * z1 + s.a2 * z2);
}

// Throws unless t_s and values are equally long, have >= 2 samples and t_s strictly increases.
void check_time_series(const char* where, const std::vector<double>& t_s,
                       const std::vector<double>& values) {
  if (t_s.size() != values.size()) {
    throw std::invalid_argument(std::string(where) + ": time and value lengths differ (" +
                                std::to_string(t_s.size()) + " vs " +
                                std::to_string(values.size()) + ")");
  }
  if (t_s.size() < 2) {
    throw std::invalid_argument(std::string(where) + ": need at least 2 samples, got " +
                                std::to_string(t_s.size()));
  }
  for (std::size_t i = 1; i < t_s.size(); ++i) {
    if (!(t_s[i] > t_s[i - 1])) {
      throw std::invalid_argument(std::string(where) + ": time must strictly increase (index " +
                                  std::to_string(i) + ")");
    }
  }
}

// Time at which the normalised response r first reaches `level`, linearly interpolated between
// samples; infinity if it never does.
double first_reach_time(const std::vector<double>& t_s, const std::vector<double>& r,
                        double level) {
  if (r[0] >= level) return t_s[0];
  for (std::size_t i = 1; i < r.size(); ++i) {
    if (r[i] >= level) {
      const double frac = (level - r[i - 1]) / (r[i] - r[i - 1]);
      return t_s[i - 1] + frac * (t_s[i] - t_s[i - 1]);
    }
  }
  return std::numeric_limits<double>::infinity();
}

}  // namespace

std::vector<Biquad> butterworth_highpass(int order, double cutoff_rad_per_sample) {
  if (order <= 0 || order % 2 != 0) {
    throw std::invalid_argument("butterworth_highpass: order must be even and positive, got " +
                                std::to_string(order));
  }
  if (!(cutoff_rad_per_sample > 0.0 && cutoff_rad_per_sample < kPi)) {
    throw std::invalid_argument("butterworth_highpass: cutoff must be in (0, pi) rad/sample, got " +
                                std::to_string(cutoff_rad_per_sample));
  }
  // Pre-warped analog cut-off for the bilinear transform s = 2 (1 - z^-1) / (1 + z^-1) (T = 1).
  const double wc_analog = 2.0 * std::tan(cutoff_rad_per_sample / 2.0);
  const double n = static_cast<double>(order);

  std::vector<Biquad> sections;
  sections.reserve(static_cast<std::size_t>(order / 2));
  for (int k = 0; k < order / 2; ++k) {
    // Left-half-plane pole of the normalised analog low-pass prototype; its conjugate is the
    // other pole of this section.
    const Complex p_lp = std::polar(1.0, kPi * (2.0 * k + n + 1.0) / (2.0 * n));
    // Low-pass -> high-pass, s -> wc / s: the pole moves to wc / p, a double zero appears at s = 0.
    const Complex p_hp = wc_analog / p_lp;
    // Bilinear transform: s = 0 maps to z = 1, the pole to (2 + s) / (2 - s).
    const Complex z_pole = (2.0 + p_hp) / (2.0 - p_hp);

    Biquad s;
    s.b0 = 1.0;
    s.b1 = -2.0;
    s.b2 = 1.0;
    s.a1 = -2.0 * z_pole.real();
    s.a2 = std::norm(z_pole);
    // Unit gain at Nyquist (z = -1).
    const double gain = std::abs(section_response(s, kPi));
    s.b0 /= gain;
    s.b1 /= gain;
    s.b2 /= gain;
    sections.push_back(s);
  }
  return sections;
}

double frequency_response_magnitude(const std::vector<Biquad>& sections, double w_rad_per_sample) {
  double magnitude = 1.0;
  for (const Biquad& s : sections) magnitude *= std::abs(section_response(s, w_rad_per_sample));
  return magnitude;
}

std::vector<double> filter(const std::vector<Biquad>& sections, const std::vector<double>& x) {
  std::vector<double> y = x;
  for (const Biquad& s : sections) {
    double state1 = 0.0;
    double state2 = 0.0;
    for (double& v : y) {
      const double in = v;
      const double out = s.b0 * in + state1;
      state1 = s.b1 * in - s.a1 * out + state2;
      state2 = s.b2 * in - s.a2 * out;
      v = out;
    }
  }
  return y;
}

Psd welch_psd(const std::vector<double>& x, double sample_rate_hz, int segment_length) {
  if (segment_length < 8) {
    throw std::invalid_argument("welch_psd: segment_length must be >= 8, got " +
                                std::to_string(segment_length));
  }
  if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz)) {
    throw std::invalid_argument("welch_psd: sample rate must be positive, got " +
                                std::to_string(sample_rate_hz));
  }
  const auto len = static_cast<std::size_t>(segment_length);
  if (x.size() < len) {
    throw std::invalid_argument("welch_psd: signal has " + std::to_string(x.size()) +
                                " samples, shorter than segment_length " +
                                std::to_string(segment_length));
  }

  // Periodic Hann window and its power sum for the density scaling.
  const double len_d = static_cast<double>(len);
  std::vector<double> window(len);
  double window_power = 0.0;
  for (std::size_t i = 0; i < len; ++i) {
    window[i] = 0.5 - 0.5 * std::cos(2.0 * kPi * static_cast<double>(i) / len_d);
    window_power += window[i] * window[i];
  }

  const std::size_t hop = len / 2;  // 50 % overlap
  const std::size_t n_segments = (x.size() - len) / hop + 1;
  const std::size_t n_bins = len / 2 + 1;

  Eigen::FFT<double> fft;
  std::vector<double> segment(len);
  std::vector<Complex> spectrum;
  std::vector<double> accumulated(n_bins, 0.0);
  for (std::size_t seg = 0; seg < n_segments; ++seg) {
    const double* first = x.data() + seg * hop;
    double mean = 0.0;
    for (std::size_t i = 0; i < len; ++i) mean += first[i];
    mean /= len_d;
    for (std::size_t i = 0; i < len; ++i) segment[i] = (first[i] - mean) * window[i];
    fft.fwd(spectrum, segment);
    for (std::size_t k = 0; k < n_bins; ++k) accumulated[k] += std::norm(spectrum[k]);
  }

  Psd psd;
  psd.frequency_hz.resize(n_bins);
  psd.density.resize(n_bins);
  const double scale = 1.0 / (sample_rate_hz * window_power * static_cast<double>(n_segments));
  for (std::size_t k = 0; k < n_bins; ++k) {
    psd.frequency_hz[k] = static_cast<double>(k) * sample_rate_hz / len_d;
    // One-sided: fold the negative frequencies onto the positive ones, except DC and (for an
    // even length) the Nyquist bin, which have no mirror image.
    const bool has_mirror = k != 0 && !(len % 2 == 0 && k == len / 2);
    psd.density[k] = accumulated[k] * scale * (has_mirror ? 2.0 : 1.0);
  }
  return psd;
}

double band_mean(const Psd& psd, double f_lo_hz, double f_hi_hz) {
  if (psd.frequency_hz.size() != psd.density.size()) {
    throw std::invalid_argument("band_mean: frequency and density lengths differ");
  }
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < psd.frequency_hz.size(); ++k) {
    if (psd.frequency_hz[k] >= f_lo_hz && psd.frequency_hz[k] <= f_hi_hz) {
      sum += psd.density[k];
      ++count;
    }
  }
  if (count == 0) {
    throw std::invalid_argument("band_mean: no frequency bin in [" + std::to_string(f_lo_hz) +
                                ", " + std::to_string(f_hi_hz) + "] Hz");
  }
  return sum / static_cast<double>(count);
}

StepMetrics step_metrics(const std::vector<double>& t_s, const std::vector<double>& y,
                         double initial, double target, double settling_band) {
  check_time_series("step_metrics", t_s, y);
  const double step = target - initial;
  if (!(step != 0.0) || !std::isfinite(step)) {
    throw std::invalid_argument("step_metrics: target must differ from initial, got step " +
                                std::to_string(step));
  }
  if (!(settling_band > 0.0)) {
    throw std::invalid_argument("step_metrics: settling_band must be positive, got " +
                                std::to_string(settling_band));
  }

  // Normalised response: 0 at `initial`, 1 at `target`, whatever the sign of the step.
  std::vector<double> r(y.size());
  for (std::size_t i = 0; i < y.size(); ++i) r[i] = (y[i] - initial) / step;
  const double t0 = t_s[0];

  StepMetrics m;
  const auto peak = std::max_element(r.begin(), r.end());
  m.overshoot = std::max(0.0, *peak - 1.0);

  const auto cross = std::find_if(r.begin(), r.end(), [](double v) { return v >= 1.0; });
  m.crossed_target = cross != r.end();
  std::size_t i_max = static_cast<std::size_t>(peak - r.begin());
  if (m.crossed_target) {
    // Largest value of the first lobe above the target (from the first crossing until the
    // response falls back below it): a ripple on the way up is not the first maximum.
    i_max = static_cast<std::size_t>(cross - r.begin());
    for (std::size_t i = i_max; i < r.size() && r[i] >= 1.0; ++i) {
      if (r[i] > r[i_max]) i_max = i;
    }
  }
  m.first_maximum_s = t_s[i_max] - t0;

  m.settling_time_s = 0.0;
  for (std::size_t i = r.size(); i-- > 0;) {
    if (std::abs(r[i] - 1.0) > settling_band) {
      m.settling_time_s = t_s[i] - t0;
      break;
    }
  }

  const double t10 = first_reach_time(t_s, r, 0.1);
  const double t90 = first_reach_time(t_s, r, 0.9);
  m.rise_time_s = std::isinf(t90) ? std::numeric_limits<double>::infinity() : t90 - t10;
  return m;
}

RudderActivity rudder_activity(const std::vector<double>& t_s, const std::vector<double>& rudder) {
  check_time_series("rudder_activity", t_s, rudder);
  RudderActivity a;
  for (std::size_t i = 1; i < rudder.size(); ++i) {
    a.total_variation += std::abs(rudder[i] - rudder[i - 1]);
  }
  a.mean_abs_rate = a.total_variation / (t_s.back() - t_s.front());
  return a;
}

// The heading through a short centred window: a step's shape without the compass jitter.
std::vector<double> centred_moving_average(const std::vector<double>& x, std::size_t width) {
  std::vector<double> out(x.size());
  const std::size_t half = width / 2;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const std::size_t lo = i >= half ? i - half : 0;
    const std::size_t hi = std::min(x.size() - 1, i + half);
    double sum = 0.0;
    for (std::size_t j = lo; j <= hi; ++j) sum += x[j];
    out[i] = sum / static_cast<double>(hi - lo + 1);
  }
  return out;
}

}  // namespace helmtune
