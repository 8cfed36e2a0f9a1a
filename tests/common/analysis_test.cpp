// Known-answer tests of the Fig. 8 analysis chain (high-pass Butterworth + Welch PSD) and of the
// step-response figures.
#include "helmtune/analysis.hpp"

#include <cmath>
#include <complex>
#include <cstddef>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "helmtune/angles.hpp"

namespace helmtune {
namespace {

constexpr double kPaperCutoffRadPerSample = 0.75 * kPi;  // Fig. 8: 3/4 pi rad/sample
constexpr int kPaperOrder = 8;

// Analytic magnitude of a digital Butterworth high-pass built with a pre-warped bilinear
// transform.
double analytic_highpass_magnitude(int order, double cutoff_rad, double w_rad) {
  const double ratio = std::tan(cutoff_rad / 2.0) / std::tan(w_rad / 2.0);
  return 1.0 / std::sqrt(1.0 + std::pow(ratio, 2.0 * order));
}

std::vector<double> sinusoid(std::size_t n, double amplitude, double w_rad_per_sample,
                             double phase_rad = 0.0) {
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = amplitude * std::cos(w_rad_per_sample * static_cast<double>(i) + phase_rad);
  }
  return x;
}

// Steady-state amplitude of a sinusoid from its RMS over [first, x.size()).
double steady_amplitude(const std::vector<double>& x, std::size_t first) {
  double sum_sq = 0.0;
  for (std::size_t i = first; i < x.size(); ++i) sum_sq += x[i] * x[i];
  return std::sqrt(2.0 * sum_sq / static_cast<double>(x.size() - first));
}

double variance(const std::vector<double>& x) {
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double sum_sq = 0.0;
  for (double v : x) sum_sq += (v - mean) * (v - mean);
  return sum_sq / static_cast<double>(x.size());
}

double integral(const Psd& psd) {
  const double df_hz = psd.frequency_hz[1] - psd.frequency_hz[0];
  double sum = 0.0;
  for (double d : psd.density) sum += d;
  return sum * df_hz;
}

TEST(AnalysisButterworth, SecondOrderHalfNyquistMatchesClosedForm) {
  // Wc = 2 tan(pi/4) = 2, H(s) = s^2 / (s^2 + 2 sqrt(2) s + 4), bilinear with T = 1.
  const auto sections = butterworth_highpass(2, kPi / 2.0);
  ASSERT_EQ(sections.size(), 1U);
  const double b0 = 1.0 / (2.0 + std::sqrt(2.0));
  EXPECT_NEAR(sections[0].b0, b0, 1e-14);
  EXPECT_NEAR(sections[0].b1, -2.0 * b0, 1e-14);
  EXPECT_NEAR(sections[0].b2, b0, 1e-14);
  EXPECT_NEAR(sections[0].a1, 0.0, 1e-14);
  EXPECT_NEAR(sections[0].a2, (2.0 - std::sqrt(2.0)) / (2.0 + std::sqrt(2.0)), 1e-14);
}

TEST(AnalysisButterworth, PaperFilterHasFourStableSections) {
  const auto sections = butterworth_highpass(kPaperOrder, kPaperCutoffRadPerSample);
  ASSERT_EQ(sections.size(), 4U);
  for (const Biquad& s : sections) {
    // Conjugate pair inside the unit circle: 0 < a2 = |z|^2 < 1, |a1| < 1 + a2.
    EXPECT_GT(s.a2, 0.0);
    EXPECT_LT(s.a2, 1.0);
    EXPECT_LT(std::abs(s.a1), 1.0 + s.a2);
    // Double zero at z = 1.
    EXPECT_NEAR(s.b0 + s.b1 + s.b2, 0.0, 1e-15);
    EXPECT_NEAR(s.b1, -2.0 * s.b0, 1e-15);
  }
}

TEST(AnalysisButterworth, PaperFilterMagnitudeAtKeyFrequencies) {
  const auto sections = butterworth_highpass(kPaperOrder, kPaperCutoffRadPerSample);
  EXPECT_NEAR(frequency_response_magnitude(sections, kPaperCutoffRadPerSample),
              1.0 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(frequency_response_magnitude(sections, kPi), 1.0, 1e-12);
  EXPECT_NEAR(frequency_response_magnitude(sections, kPi / 2.0),
              analytic_highpass_magnitude(kPaperOrder, kPaperCutoffRadPerSample, kPi / 2.0), 1e-9);
  EXPECT_NEAR(frequency_response_magnitude(sections, 1e-9), 0.0, 1e-12);
}

TEST(AnalysisButterworth, MagnitudeMatchesAnalyticAcrossBandForSeveralDesigns) {
  for (int order : {2, 4, 6, 8, 10}) {
    for (double cutoff : {0.1 * kPi, 0.5 * kPi, 0.75 * kPi, 0.95 * kPi}) {
      const auto sections = butterworth_highpass(order, cutoff);
      for (int i = 1; i < 100; ++i) {
        const double w = kPi * i / 100.0;
        EXPECT_NEAR(frequency_response_magnitude(sections, w),
                    analytic_highpass_magnitude(order, cutoff, w), 1e-9)
            << "order " << order << " cutoff " << cutoff << " w " << w;
      }
    }
  }
}

TEST(AnalysisButterworth, LowFrequencySinusoidAttenuatedByDesignGain) {
  const auto sections = butterworth_highpass(kPaperOrder, kPaperCutoffRadPerSample);
  const double w = 0.1 * kPi;  // period 20 samples
  const double expected = analytic_highpass_magnitude(kPaperOrder, kPaperCutoffRadPerSample, w);
  ASSERT_LT(expected, 1e-9);  // about 190 dB of attenuation
  const auto y = filter(sections, sinusoid(4000, 1.0, w));
  EXPECT_NEAR(steady_amplitude(y, 1000) / expected, 1.0, 1e-6);
}

TEST(AnalysisButterworth, PassbandSinusoidKeepsDesignGain) {
  const auto sections = butterworth_highpass(kPaperOrder, kPaperCutoffRadPerSample);
  const double w = 0.9 * kPi;  // period 20/9 samples: 9 periods every 20 samples
  const double expected = analytic_highpass_magnitude(kPaperOrder, kPaperCutoffRadPerSample, w);
  const auto y = filter(sections, sinusoid(4000, 2.5, w, 0.3));
  EXPECT_NEAR(steady_amplitude(y, 1000), 2.5 * expected, 1e-9);
}

TEST(AnalysisButterworth, ImpulseResponseSpectrumMatchesFrequencyResponse) {
  const auto sections = butterworth_highpass(kPaperOrder, kPaperCutoffRadPerSample);
  std::vector<double> impulse(1024, 0.0);
  impulse[0] = 1.0;
  const auto h = filter(sections, impulse);
  EXPECT_LT(std::abs(h.back()), 1e-14);  // decayed: the truncated DTFT is exact to round-off
  for (double w : {0.05 * kPi, 0.3 * kPi, 0.6 * kPi, 0.75 * kPi, 0.8 * kPi, kPi}) {
    std::complex<double> dtft = 0.0;
    for (std::size_t n = 0; n < h.size(); ++n) {
      dtft += h[n] * std::polar(1.0, -w * static_cast<double>(n));
    }
    EXPECT_NEAR(std::abs(dtft), frequency_response_magnitude(sections, w), 1e-9) << "w " << w;
  }
}

TEST(AnalysisButterworth, EmptyCascadeIsIdentity) {
  const std::vector<double> x = {1.0, -2.0, 3.5, 0.25};
  EXPECT_EQ(filter({}, x), x);
  EXPECT_DOUBLE_EQ(frequency_response_magnitude({}, 1.0), 1.0);
}

TEST(AnalysisButterworth, RejectsBadArguments) {
  EXPECT_THROW(butterworth_highpass(7, kPaperCutoffRadPerSample), std::invalid_argument);
  EXPECT_THROW(butterworth_highpass(0, kPaperCutoffRadPerSample), std::invalid_argument);
  EXPECT_THROW(butterworth_highpass(-2, kPaperCutoffRadPerSample), std::invalid_argument);
  EXPECT_THROW(butterworth_highpass(8, 0.0), std::invalid_argument);
  EXPECT_THROW(butterworth_highpass(8, kPi), std::invalid_argument);
  EXPECT_THROW(butterworth_highpass(8, -1.0), std::invalid_argument);
  EXPECT_THROW(butterworth_highpass(8, std::nan("")), std::invalid_argument);
  try {
    butterworth_highpass(7, 1.0);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find('7'), std::string::npos) << e.what();
  }
}

TEST(AnalysisWelch, FrequencyGrid) {
  const auto psd = welch_psd(std::vector<double>(1000, 0.0), 10.0, 64);
  ASSERT_EQ(psd.frequency_hz.size(), 33U);
  ASSERT_EQ(psd.density.size(), 33U);
  for (std::size_t k = 0; k < psd.frequency_hz.size(); ++k) {
    EXPECT_DOUBLE_EQ(psd.frequency_hz[k], static_cast<double>(k) * 10.0 / 64.0);
    EXPECT_EQ(psd.density[k], 0.0);
  }
}

TEST(AnalysisWelch, WhiteNoiseDensityIsVarianceOverHalfSampleRate) {
  const double sigma = 2.0;
  const double fs_hz = 10.0;
  std::mt19937_64 rng(20240611);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<double> x(1 << 16);
  for (double& v : x) v = noise(rng);
  const auto psd = welch_psd(x, fs_hz, 256);
  const double df_hz = fs_hz / 256.0;
  // Interior bins (DC is removed per segment and Nyquist is not folded).
  const double expected = sigma * sigma / (fs_hz / 2.0);
  EXPECT_NEAR(band_mean(psd, df_hz, fs_hz / 2.0 - df_hz) / expected, 1.0, 0.03);
  EXPECT_NEAR(band_mean(psd, 0.5, 1.5) / expected, 1.0, 0.05);
  EXPECT_NEAR(integral(psd) / variance(x), 1.0, 0.02);
}

TEST(AnalysisWelch, BinCentredSinusoidHasHannKnownAnswer) {
  // A cos(2 pi k0 n / L): periodic-Hann DFT is A L/4 at k0 and A L/8 at k0 +- 1, so the one-sided
  // density is A^2 L / (3 fs) at k0 and A^2 L / (12 fs) at the neighbours.
  const double amplitude = 1.5;
  const double fs_hz = 10.0;
  const int len = 64;
  const std::size_t k0 = 13;
  const auto x = sinusoid(2000, amplitude, 2.0 * kPi * static_cast<double>(k0) / len, 0.4);
  const auto psd = welch_psd(x, fs_hz, len);
  const double a2 = amplitude * amplitude;
  EXPECT_NEAR(psd.frequency_hz[k0], 13.0 * 10.0 / 64.0, 1e-12);
  EXPECT_NEAR(psd.density[k0], a2 * len / (3.0 * fs_hz), 1e-9);
  EXPECT_NEAR(psd.density[k0 - 1], a2 * len / (12.0 * fs_hz), 1e-9);
  EXPECT_NEAR(psd.density[k0 + 1], a2 * len / (12.0 * fs_hz), 1e-9);
  for (std::size_t k = 0; k < psd.density.size(); ++k) {
    if (k + 1 < k0 || k > k0 + 1) {
      EXPECT_NEAR(psd.density[k], 0.0, 1e-9) << "bin " << k;
    }
  }
  EXPECT_NEAR(integral(psd), a2 / 2.0, 1e-9);
}

TEST(AnalysisWelch, OffBinSinusoidPeaksAtNearestBinAndConservesPower) {
  const double fs_hz = 50.0;
  const int len = 128;
  const double f0_hz = 7.3;  // bin spacing 0.390625 Hz: nearest bin 19 (7.421875 Hz)
  const auto x = sinusoid(20000, 0.8, 2.0 * kPi * f0_hz / fs_hz);
  const auto psd = welch_psd(x, fs_hz, len);
  std::size_t peak = 0;
  for (std::size_t k = 1; k < psd.density.size(); ++k) {
    if (psd.density[k] > psd.density[peak]) peak = k;
  }
  EXPECT_EQ(peak, 19U);
  EXPECT_NEAR(integral(psd) / (0.8 * 0.8 / 2.0), 1.0, 0.01);
}

TEST(AnalysisWelch, PaperChainRemovesLowFrequencyRudderMotion) {
  // A slow, large rudder swing plus small high-frequency chatter: after the Fig. 8 high-pass only
  // the chatter is left in the spectrum.
  const double fs_hz = 10.0;
  std::vector<double> rudder(8192);
  for (std::size_t i = 0; i < rudder.size(); ++i) {
    const double n = static_cast<double>(i);
    rudder[i] = 20.0 * std::sin(0.02 * kPi * n) + 0.1 * std::cos(0.875 * kPi * n);
  }
  const auto sections = butterworth_highpass(kPaperOrder, kPaperCutoffRadPerSample);
  // Drop the filter's start-up transient before estimating the spectrum.
  const auto filtered = filter(sections, rudder);
  const auto psd =
      welch_psd(std::vector<double>(filtered.begin() + 512, filtered.end()), fs_hz, 64);
  const double gain =
      analytic_highpass_magnitude(kPaperOrder, kPaperCutoffRadPerSample, 0.875 * kPi);
  // 0.875 pi rad/sample is bin 28 of 64; its power (0.1 gain)^2 / 2 is the whole integral.
  EXPECT_NEAR(integral(psd) / (0.01 * gain * gain / 2.0), 1.0, 0.01);
  EXPECT_LT(band_mean(psd, 0.0, 3.0), 1e-6 * psd.density[28]);
}

TEST(AnalysisWelch, RejectsBadArguments) {
  EXPECT_THROW(welch_psd(std::vector<double>(63, 1.0), 10.0, 64), std::invalid_argument);
  EXPECT_THROW(welch_psd(std::vector<double>(100, 1.0), 10.0, 7), std::invalid_argument);
  EXPECT_THROW(welch_psd(std::vector<double>(100, 1.0), 0.0, 16), std::invalid_argument);
  EXPECT_NO_THROW(welch_psd(std::vector<double>(64, 1.0), 10.0, 64));
  const auto psd = welch_psd(std::vector<double>(100, 1.0), 10.0, 16);
  EXPECT_THROW(band_mean(psd, 0.1, 0.2), std::invalid_argument);
}

TEST(AnalysisBandMean, AveragesInclusiveBins) {
  Psd psd;
  psd.frequency_hz = {0.0, 1.0, 2.0, 3.0, 4.0};
  psd.density = {10.0, 1.0, 2.0, 3.0, 40.0};
  EXPECT_DOUBLE_EQ(band_mean(psd, 1.0, 3.0), 2.0);
  EXPECT_DOUBLE_EQ(band_mean(psd, 0.5, 2.5), 1.5);
  EXPECT_DOUBLE_EQ(band_mean(psd, 4.0, 4.0), 40.0);
}

// Unit step response of wn^2 / (s^2 + 2 zeta wn s + wn^2), 0 < zeta < 1.
double second_order_step(double zeta, double wn, double t) {
  const double wd = wn * std::sqrt(1.0 - zeta * zeta);
  return 1.0 - std::exp(-zeta * wn * t) / std::sqrt(1.0 - zeta * zeta) *
                   std::sin(wd * t + std::acos(zeta));
}

// Root of f on [lo, hi] by bisection; f(lo) and f(hi) have opposite signs.
template <typename F>
double bisect(F f, double lo, double hi) {
  const bool lo_negative = f(lo) < 0.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if ((f(mid) < 0.0) == lo_negative) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

constexpr double kZeta = 0.5;
constexpr double kWnRadPerS = 1.0;
constexpr double kDtS = 1e-3;
constexpr double kDurationS = 30.0;

struct Record {
  std::vector<double> t_s;
  std::vector<double> y;
};

// Samples initial + (target - initial) * unit(t) on a kDtS grid starting at t0_s.
template <typename Unit>
Record sample_step(Unit unit, double initial, double target, double t0_s = 0.0,
                   double duration_s = kDurationS) {
  Record r;
  const auto n = static_cast<std::size_t>(std::lround(duration_s / kDtS)) + 1;
  for (std::size_t i = 0; i < n; ++i) {
    const double tau = static_cast<double>(i) * kDtS;
    r.t_s.push_back(t0_s + tau);
    r.y.push_back(initial + (target - initial) * unit(tau));
  }
  return r;
}

struct SecondOrderAnswer {
  double overshoot, peak_time_s, settling_time_s, rise_time_s;
};

SecondOrderAnswer second_order_answer(double band) {
  const auto y = [](double t) { return second_order_step(kZeta, kWnRadPerS, t); };
  const double root = std::sqrt(1.0 - kZeta * kZeta);
  const double wd = kWnRadPerS * root;
  SecondOrderAnswer a;
  a.overshoot = std::exp(-kPi * kZeta / root);
  a.peak_time_s = kPi / wd;
  // Extrema at n pi / wd with |y - 1| = exp(-zeta wn n pi / wd); y is monotonic between them,
  // so the last exit from the band lies after the last extremum outside it.
  int n = 1;
  while (std::exp(-kZeta * kWnRadPerS * (n + 1) * kPi / wd) > band) ++n;
  const double sign = (n % 2 == 1) ? 1.0 : -1.0;  // odd extrema are overshoots
  a.settling_time_s =
      bisect([&](double t) { return y(t) - 1.0 - sign * band; }, n * kPi / wd, (n + 1) * kPi / wd);
  a.rise_time_s = bisect([&](double t) { return y(t) - 0.9; }, 0.0, a.peak_time_s) -
                  bisect([&](double t) { return y(t) - 0.1; }, 0.0, a.peak_time_s);
  return a;
}

TEST(AnalysisStepMetrics, UnderdampedSecondOrderMatchesAnalytic) {
  const auto rec =
      sample_step([](double t) { return second_order_step(kZeta, kWnRadPerS, t); }, 0.0, 1.0);
  const auto m = step_metrics(rec.t_s, rec.y, 0.0, 1.0);
  const auto want = second_order_answer(0.02);
  EXPECT_NEAR(want.overshoot, 0.163, 5e-4);  // the textbook 16.3 %
  EXPECT_NEAR(want.peak_time_s, 3.6276, 1e-4);
  EXPECT_TRUE(m.crossed_target);
  EXPECT_NEAR(m.overshoot, want.overshoot, 1e-6);
  EXPECT_NEAR(m.first_maximum_s, want.peak_time_s, kDtS);
  EXPECT_LE(m.settling_time_s, want.settling_time_s);
  EXPECT_GT(m.settling_time_s, want.settling_time_s - kDtS);
  EXPECT_NEAR(m.rise_time_s, want.rise_time_s, 1e-6);
}

TEST(AnalysisStepMetrics, NegativeStepWithTimeOffsetGivesSameFigures) {
  const auto up =
      sample_step([](double t) { return second_order_step(kZeta, kWnRadPerS, t); }, 0.0, 1.0);
  const auto down = sample_step([](double t) { return second_order_step(kZeta, kWnRadPerS, t); },
                                deg_to_rad(90.0), deg_to_rad(30.0), 125.0);
  const auto m_up = step_metrics(up.t_s, up.y, 0.0, 1.0);
  const auto m_down = step_metrics(down.t_s, down.y, deg_to_rad(90.0), deg_to_rad(30.0));
  EXPECT_TRUE(m_down.crossed_target);
  EXPECT_NEAR(m_down.overshoot, m_up.overshoot, 1e-9);
  EXPECT_NEAR(m_down.first_maximum_s, m_up.first_maximum_s, 1e-9);
  EXPECT_NEAR(m_down.settling_time_s, m_up.settling_time_s, 1e-9);
  EXPECT_NEAR(m_down.rise_time_s, m_up.rise_time_s, 1e-6);
}

TEST(AnalysisStepMetrics, WiderBandSettlesEarlier) {
  const auto rec =
      sample_step([](double t) { return second_order_step(kZeta, kWnRadPerS, t); }, 0.0, 1.0);
  const auto m = step_metrics(rec.t_s, rec.y, 0.0, 1.0, 0.05);
  const auto want = second_order_answer(0.05);
  EXPECT_LE(m.settling_time_s, want.settling_time_s);
  EXPECT_GT(m.settling_time_s, want.settling_time_s - kDtS);
  EXPECT_LT(m.settling_time_s, second_order_answer(0.02).settling_time_s);
}

TEST(AnalysisStepMetrics, FirstOrderNeverCrosses) {
  const double duration_s = 10.0;
  const auto rec =
      sample_step([](double t) { return 1.0 - std::exp(-t); }, 2.0, 5.0, 0.0, duration_s);
  const auto m = step_metrics(rec.t_s, rec.y, 2.0, 5.0);
  EXPECT_FALSE(m.crossed_target);
  EXPECT_EQ(m.overshoot, 0.0);
  EXPECT_NEAR(m.first_maximum_s, duration_s, 1e-9);  // largest value is the last sample
  EXPECT_NEAR(m.rise_time_s, std::log(9.0), 1e-6);   // ln(0.9 / 0.1) time constants
  EXPECT_LE(m.settling_time_s, std::log(50.0));      // exp(-t) = 0.02
  EXPECT_GT(m.settling_time_s, std::log(50.0) - kDtS);
}

TEST(AnalysisStepMetrics, FirstMaximumIsFirstPeakNotLargest) {
  // Crosses at 1 s, first local maximum 1.1 at 2 s, later a larger 1.3 peak at 5 s.
  const std::vector<double> t = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  const std::vector<double> y = {0.0, 1.0, 1.1, 0.95, 1.0, 1.3, 1.0, 1.0, 1.0};
  const auto m = step_metrics(t, y, 0.0, 1.0);
  EXPECT_TRUE(m.crossed_target);
  EXPECT_DOUBLE_EQ(m.first_maximum_s, 2.0);
  EXPECT_NEAR(m.overshoot, 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(m.settling_time_s, 5.0);
  EXPECT_NEAR(m.rise_time_s, 0.8, 1e-12);  // 0.1 s -> 0.9 s on the linear first segment
}

TEST(AnalysisStepMetrics, AlwaysInsideBandSettlesAtZeroAndNeverRisingIsInfinite) {
  const std::vector<double> t = {0.0, 0.5, 1.0};
  const auto inside = step_metrics(t, {1.0, 1.01, 0.99}, 0.0, 1.0);
  EXPECT_EQ(inside.settling_time_s, 0.0);
  EXPECT_EQ(inside.rise_time_s, 0.0);
  const auto stuck = step_metrics(t, {0.0, 0.2, 0.3}, 0.0, 1.0);
  EXPECT_FALSE(stuck.crossed_target);
  EXPECT_TRUE(std::isinf(stuck.rise_time_s));
  EXPECT_DOUBLE_EQ(stuck.settling_time_s, 1.0);
  EXPECT_DOUBLE_EQ(stuck.first_maximum_s, 1.0);
}

TEST(AnalysisStepMetrics, RejectsBadArguments) {
  const std::vector<double> t = {0.0, 1.0, 2.0};
  const std::vector<double> y = {0.0, 0.5, 1.0};
  EXPECT_THROW(step_metrics(t, {0.0, 1.0}, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(step_metrics({0.0}, {0.0}, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(step_metrics(t, y, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(step_metrics({0.0, 1.0, 1.0}, y, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(step_metrics(t, y, 0.0, 1.0, 0.0), std::invalid_argument);
  EXPECT_NO_THROW(step_metrics(t, y, 0.0, 1.0));
}

TEST(AnalysisRudderActivity, TriangleWave) {
  // 0 -> 10 -> -10 -> 0 over 4 s: total variation 40, mean |rate| 10 per second.
  const std::vector<double> t = {0.0, 1.0, 2.0, 3.0, 4.0};
  const std::vector<double> rudder = {0.0, 10.0, 0.0, -10.0, 0.0};
  const auto a = rudder_activity(t, rudder);
  EXPECT_DOUBLE_EQ(a.total_variation, 40.0);
  EXPECT_DOUBLE_EQ(a.mean_abs_rate, 10.0);
}

TEST(AnalysisRudderActivity, SinusoidMeanRate) {
  // A sin(w t) over whole periods: mean |rate| = 2 A w / pi, total variation 4 A per period.
  const double amplitude_deg = 5.0;
  const double w_rad_per_s = 2.0 * kPi / 4.0;  // 4 s period
  std::vector<double> t;
  std::vector<double> rudder;
  for (int i = 0; i <= 40000; ++i) {
    t.push_back(40.0 + i * 1e-3);
    rudder.push_back(amplitude_deg * std::sin(w_rad_per_s * i * 1e-3));
  }
  const auto a = rudder_activity(t, rudder);
  EXPECT_NEAR(a.total_variation, 10.0 * 4.0 * amplitude_deg, 1e-6);
  EXPECT_NEAR(a.mean_abs_rate, 2.0 * amplitude_deg * w_rad_per_s / kPi, 1e-7);
}

TEST(AnalysisRudderActivity, RejectsBadArguments) {
  EXPECT_THROW(rudder_activity({0.0, 1.0}, {0.0}), std::invalid_argument);
  EXPECT_THROW(rudder_activity({0.0}, {0.0}), std::invalid_argument);
  EXPECT_THROW(rudder_activity({1.0, 0.0}, {0.0, 1.0}), std::invalid_argument);
}

}  // namespace
}  // namespace helmtune
