#include "report_math.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <utility>

#include "helmtune/angles.hpp"

namespace helmtune::log {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kFilterOrder = 8;
constexpr double kCutoffRadPerSample = 0.75 * kPi;  // Sec. 4: 3/4 pi rad/sample

void same_length(std::size_t a, std::size_t b, const char* what) {
  if (a != b) {
    throw std::invalid_argument(std::string(what) + ": lengths differ (" + std::to_string(a) +
                                " and " + std::to_string(b) + ")");
  }
}

std::string mode_label(msg::Mode m) {
  switch (m) {
    case msg::MODE_IDLE:
      return "idle";
    case msg::MODE_MANUAL:
      return "manual";
    case msg::MODE_HEADING_HOLD:
      return "hold";
    case msg::MODE_SELF_OSCILLATION:
      return "relay";
    case msg::MODE_FAILSAFE:
      break;
  }
  return "failsafe";
}

}  // namespace

std::vector<double> trial_times(const std::vector<double>& log_s,
                                const std::vector<double>& loop_time_s) {
  same_length(log_s.size(), loop_time_s.size(), "trial_times");
  std::vector<double> out(log_s.size());
  double offset = 0.0;
  for (std::size_t i = 0; i < log_s.size(); ++i) {
    if (i == 0) {
      out[i] = std::isfinite(loop_time_s[i]) ? loop_time_s[i] : 0.0;
      continue;
    }
    const double t = loop_time_s[i] + offset;
    if (std::isfinite(t) && t >= out[i - 1]) {
      out[i] = t;
      continue;
    }
    // A restart or a bad loop time: continue at the rate seen so far.
    const double log_span = log_s[i - 1] - log_s[0];
    const double rate = log_span > 0.0 ? (out[i - 1] - out[0]) / log_span : 1.0;
    out[i] = out[i - 1] + std::max(0.0, log_s[i] - log_s[i - 1]) * (rate > 0.0 ? rate : 1.0);
    if (std::isfinite(loop_time_s[i])) offset = out[i] - loop_time_s[i];
  }
  return out;
}

TrialClock::TrialClock(std::vector<double> log_s, std::vector<double> trial_s)
    : log_s_(std::move(log_s)), trial_s_(std::move(trial_s)) {
  same_length(log_s_.size(), trial_s_.size(), "TrialClock");
  for (std::size_t i = 1; i < log_s_.size(); ++i) {
    if (log_s_[i] < log_s_[i - 1]) {
      throw std::invalid_argument("TrialClock: log time goes back at sample " + std::to_string(i));
    }
  }
  if (log_s_.size() >= 2 && log_s_.back() > log_s_.front()) {
    rate_ = (trial_s_.back() - trial_s_.front()) / (log_s_.back() - log_s_.front());
  }
}

double TrialClock::at(double log_s) const {
  if (log_s_.empty()) return log_s;
  if (log_s <= log_s_.front()) return trial_s_.front() + (log_s - log_s_.front()) * rate_;
  if (log_s >= log_s_.back()) return trial_s_.back() + (log_s - log_s_.back()) * rate_;
  const auto hi = static_cast<std::size_t>(std::upper_bound(log_s_.begin(), log_s_.end(), log_s) -
                                           log_s_.begin());
  const std::size_t lo = hi - 1;
  const double span = log_s_[hi] - log_s_[lo];
  if (span <= 0.0) return trial_s_[lo];
  return trial_s_[lo] + (log_s - log_s_[lo]) / span * (trial_s_[hi] - trial_s_[lo]);
}

std::vector<double> unwrap_rad(const std::vector<double>& wrapped_rad) {
  std::vector<double> out(wrapped_rad.size(), kNaN);
  bool started = false;
  double prev_wrapped = 0.0, prev = 0.0;
  for (std::size_t i = 0; i < wrapped_rad.size(); ++i) {
    const double a = wrapped_rad[i];
    if (!std::isfinite(a)) continue;
    prev = started ? prev + heading_error(a, prev_wrapped) : wrap_2pi(a);
    prev_wrapped = a;
    started = true;
    out[i] = prev;
  }
  return out;
}

std::vector<double> unwrap_near(const std::vector<double>& angle_rad,
                                const std::vector<double>& near_rad) {
  same_length(angle_rad.size(), near_rad.size(), "unwrap_near");
  std::vector<double> out = unwrap_rad(angle_rad);
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!std::isfinite(out[i]) || !std::isfinite(near_rad[i])) continue;
    const double turns = std::round((near_rad[i] - out[i]) / (2.0 * kPi));
    for (double& v : out) v += turns * 2.0 * kPi;
    break;
  }
  return out;
}

double text_width_px(const std::string& text) {
  double chars = 0.0;
  for (const char c : text) {
    // UTF-8 continuation bytes take no width of their own.
    if ((static_cast<unsigned char>(c) & 0xC0U) != 0x80U) chars += 1.0;
  }
  return 7.0 * chars;
}

std::string tick_label(double value, double step) {
  int decimals = 0;
  if (step > 0.0 && std::isfinite(step)) {
    decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(step) - 1e-9)), 0, 9);
  }
  if (std::fabs(value) < 0.5 * std::pow(10.0, -decimals)) value = 0.0;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  std::string s = buf;
  if (s.size() > 1 && s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::vector<Tick> axis_ticks(double lo, double hi, double length_px, bool vertical,
                             TickStyle style) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo) || !(length_px > 0.0)) return {};
  const double span = hi - lo;
  const double base = std::pow(10.0, std::floor(std::log10(span / 10.0)));
  std::vector<double> steps;
  for (int k = 0; k < 12; ++k) {
    const double step = base * std::pow(10.0, k / 3) * (k % 3 == 0 ? 1.0 : k % 3 == 1 ? 2.0 : 5.0);
    // Compass degrees from 10 up go by divisors of 360.
    if (style != TickStyle::kCompass || step < 10.0) steps.push_back(step);
  }
  if (style == TickStyle::kCompass) {
    for (const double step : {10.0, 15.0, 30.0, 45.0, 90.0, 180.0, 360.0, 720.0, 1800.0, 3600.0}) {
      if (step >= base) steps.push_back(step);
    }
  }
  for (const double step : steps) {
    std::vector<Tick> out;
    const double first = std::ceil(lo / step - 1e-9);
    for (double n = first;; n += 1.0) {
      const double v = n * step;
      if (v > hi + 1e-9 * span) break;
      Tick t;
      t.value = std::fabs(v) < 1e-9 * step ? 0.0 : v;
      double shown = t.value;
      if (style == TickStyle::kCompass) {
        shown = std::fmod(t.value, 360.0);
        if (shown < 0.0) shown += 360.0;
        if (shown >= 360.0 - 1e-9) shown = 0.0;
      }
      t.label = tick_label(shown, step);
      out.push_back(std::move(t));
    }
    if (out.size() > 10) continue;
    const double spacing_px = step / span * length_px;
    double need_px = 18.0;  // 12 px text and a gap
    if (!vertical) {
      double widest = 0.0;
      for (const Tick& t : out) widest = std::max(widest, text_width_px(t.label));
      need_px = widest + 10.0;
    }
    if (spacing_px >= need_px) return out;
  }
  return {};
}

std::vector<std::size_t> thin_to_pixels(const std::vector<double>& x, const std::vector<double>& y,
                                        double x0, double x1, int columns) {
  same_length(x.size(), y.size(), "thin_to_pixels");
  if (columns < 1) {
    throw std::invalid_argument("thin_to_pixels: columns must be >= 1, got " +
                                std::to_string(columns));
  }
  std::vector<std::size_t> out;
  const double width = x1 > x0 ? x1 - x0 : 1.0;
  long column = std::numeric_limits<long>::min();
  std::size_t lo = 0, hi = 0;
  bool open = false;
  const auto flush = [&] {
    if (!open) return;
    if (lo == hi) {
      out.push_back(lo);
    } else {
      out.push_back(std::min(lo, hi));
      out.push_back(std::max(lo, hi));
    }
  };
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(y[i]) || !std::isfinite(x[i])) continue;
    const long c = std::lround(std::floor((x[i] - x0) / width * columns));
    if (!open || c != column) {
      flush();
      column = c;
      lo = hi = i;
      open = true;
      continue;
    }
    if (y[i] < y[lo]) lo = i;
    if (y[i] > y[hi]) hi = i;
  }
  flush();
  return out;
}

std::vector<TrialEvent> trial_events(const std::vector<TrialSample>& samples,
                                     const std::vector<TrialEvent>& other, double step_min_rad) {
  std::vector<TrialEvent> out;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    const TrialSample& a = samples[i - 1];
    const TrialSample& b = samples[i];
    if (a.mode != b.mode) out.push_back({b.t_s, EventKind::kMode, mode_label(b.mode)});
    if (a.estimator != b.estimator) {
      out.push_back(
          {b.t_s, EventKind::kEstimator, b.estimator == msg::ESTIMATOR_KALMAN ? "KF" : "EB"});
    }
    if (std::fabs(heading_error(b.reference_rad, a.reference_rad)) > step_min_rad) {
      const double deg = std::round(rad_to_deg(wrap_2pi(b.reference_rad)));
      out.push_back({b.t_s, EventKind::kStep,
                     "step " + tick_label(deg >= 360.0 ? 0.0 : deg, 1.0) + "\xC2\xB0"});
    }
  }
  out.insert(out.end(), other.begin(), other.end());
  std::stable_sort(out.begin(), out.end(),
                   [](const TrialEvent& l, const TrialEvent& r) { return l.t_s < r.t_s; });
  return out;
}

std::vector<Segment> hold_segments(const std::vector<TrialSample>& samples,
                                   const std::vector<TrialEvent>& unsorted_events,
                                   const SegmentOptions& options) {
  if (!(options.settle_s >= 0.0) || !(options.min_length_s >= 0.0) || !(options.max_gap_s > 0.0)) {
    throw std::invalid_argument(
        "hold_segments: settle_s and min_length_s must be >= 0 and "
        "max_gap_s > 0");
  }
  std::vector<TrialEvent> events = unsorted_events;
  std::stable_sort(events.begin(), events.end(),
                   [](const TrialEvent& l, const TrialEvent& r) { return l.t_s < r.t_s; });
  std::vector<double> times;
  std::vector<int> gains_before;  // kGains events up to and including each event
  int gains = 0;
  for (const TrialEvent& e : events) {
    times.push_back(e.t_s);
    if (e.kind == EventKind::kGains) ++gains;
    gains_before.push_back(gains);
  }
  // The latest event at or before t.
  const auto last_event = [&](double t) -> std::ptrdiff_t {
    return (std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
  };
  std::vector<Segment> out;
  const auto close = [&](std::size_t begin, std::size_t end, double opened_s) {
    std::size_t b = begin;
    while (b < end && samples[b].t_s < opened_s + options.settle_s) ++b;
    if (end - b < 2) return;
    Segment s;
    s.begin = b;
    s.end = end;
    s.start_s = samples[b].t_s;
    s.end_s = samples[end - 1].t_s;
    if (s.length_s() < options.min_length_s) return;
    s.estimator = samples[b].estimator;
    s.reference_rad = samples[b].reference_rad;
    const std::ptrdiff_t e = last_event(s.start_s);
    s.gains_version = e < 0 ? 0 : gains_before[static_cast<std::size_t>(e)];
    out.push_back(s);
  };
  std::size_t begin = 0;
  double opened_s = samples.empty() ? 0.0 : samples[0].t_s;
  bool in_hold = false;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const bool hold = samples[i].mode == msg::MODE_HEADING_HOLD && samples[i].heading_valid;
    bool cut = false;
    double cut_s = samples[i].t_s;
    if (i > 0) {
      const double prev_s = samples[i - 1].t_s;
      if (samples[i].t_s - prev_s > options.max_gap_s) cut = true;
      // An event in (prev, now] cuts before this sample.
      const std::ptrdiff_t e = last_event(samples[i].t_s);
      if (e >= 0 && times[static_cast<std::size_t>(e)] > prev_s) {
        cut = true;
        cut_s = times[static_cast<std::size_t>(e)];
      }
    }
    if (in_hold && (cut || !hold)) {
      close(begin, i, opened_s);
      in_hold = false;
    }
    if (cut || i == 0) opened_s = cut_s;
    if (hold && !in_hold) {
      begin = i;
      in_hold = true;
      if (i > 0 && !cut) opened_s = samples[i].t_s;
    }
  }
  if (in_hold) close(begin, samples.size(), opened_s);
  return out;
}

std::vector<Segment> comparable_segments(const std::vector<Segment>& segments) {
  // (gains version, reference in 0.1 deg) -> seconds on EB and on KF.
  using Key = std::pair<int, long>;
  std::map<Key, std::pair<double, double>> total;
  const auto key = [](const Segment& s) {
    return Key{s.gains_version, std::lround(rad_to_deg(wrap_2pi(s.reference_rad)) * 10.0)};
  };
  for (const Segment& s : segments) {
    auto& t = total[key(s)];
    (s.estimator == msg::ESTIMATOR_KALMAN ? t.second : t.first) += s.length_s();
  }
  std::optional<Key> both;
  double best = 0.0;
  for (const auto& [k, t] : total) {
    const double shorter = std::min(t.first, t.second);
    if (shorter > best) {
      best = shorter;
      both = k;
    }
  }
  std::optional<Key> eb, kf;
  if (!both) {
    double best_eb = 0.0, best_kf = 0.0;
    for (const auto& [k, t] : total) {
      if (t.first > best_eb) {
        best_eb = t.first;
        eb = k;
      }
      if (t.second > best_kf) {
        best_kf = t.second;
        kf = k;
      }
    }
  }
  std::vector<Segment> out;
  for (const Segment& s : segments) {
    const Key k = key(s);
    const bool is_kf = s.estimator == msg::ESTIMATOR_KALMAN;
    if ((both && k == *both) ||
        (!both && ((is_kf && kf && k == *kf) || (!is_kf && eb && k == *eb)))) {
      out.push_back(s);
    }
  }
  return out;
}

std::vector<EstimatorPsd> rudder_psd(const std::vector<TrialSample>& samples,
                                     const std::vector<Segment>& segments, double rate_hz,
                                     int welch_samples) {
  if (!(rate_hz > 0.0)) {
    throw std::invalid_argument("rudder_psd: rate_hz must be > 0, got " + std::to_string(rate_hz));
  }
  if (welch_samples < 8) {
    throw std::invalid_argument("rudder_psd: welch_samples must be >= 8, got " +
                                std::to_string(welch_samples));
  }
  const auto sections = butterworth_highpass(kFilterOrder, kCutoffRadPerSample);
  const auto window = static_cast<std::size_t>(welch_samples);
  const std::size_t transient = window / 8;
  std::vector<EstimatorPsd> out;
  for (const msg::Estimator est : {msg::ESTIMATOR_EULER_BACKWARD, msg::ESTIMATOR_KALMAN}) {
    EstimatorPsd r;
    r.estimator = est;
    std::vector<double> sum;
    for (const Segment& s : segments) {
      if (s.estimator != est || s.end > samples.size() || s.end <= s.begin) continue;
      std::vector<double> x;
      for (std::size_t k = s.begin; k < s.end; ++k) x.push_back(rad_to_deg(samples[k].rudder_rad));
      if (x.size() < window + transient) continue;
      double mean = 0.0;
      for (const double v : x) mean += v;
      mean /= static_cast<double>(x.size());
      for (double& v : x) v -= mean;
      std::vector<double> y = filter(sections, x);
      y.erase(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(transient));
      const Psd p = welch_psd(y, rate_hz, welch_samples);
      const std::size_t n = (y.size() - window) / (window / 2) + 1;
      if (sum.empty()) {
        sum.assign(p.density.size(), 0.0);
        r.psd.frequency_hz = p.frequency_hz;
      }
      for (std::size_t k = 0; k < sum.size(); ++k) {
        sum[k] += p.density[k] * static_cast<double>(n);
      }
      r.windows += n;
      r.segments.push_back(s);
    }
    if (r.windows == 0) continue;
    r.psd.density.resize(sum.size());
    for (std::size_t k = 0; k < sum.size(); ++k) {
      r.psd.density[k] = sum[k] / static_cast<double>(r.windows);
    }
    r.upper_band_mean = band_mean(r.psd, rate_hz / 4.0, rate_hz / 2.0);
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<HalfPeriod> half_periods(const std::vector<TrialSample>& samples, std::size_t begin,
                                     std::size_t end) {
  std::vector<HalfPeriod> out;
  end = std::min(end, samples.size());
  std::optional<std::size_t> last_switch;
  double peak = 0.0;
  for (std::size_t i = begin; i < end; ++i) {
    const TrialSample& s = samples[i];
    const bool on = s.relay_state != msg::RELAY_OFF;
    if (i > begin && on && s.relay_state != samples[i - 1].relay_state &&
        samples[i - 1].relay_state != msg::RELAY_OFF) {
      if (last_switch) {
        out.push_back({s.t_s, s.t_s - samples[*last_switch].t_s,
                       samples[i - 1].relay_state == msg::RELAY_HIGH, peak});
      }
      last_switch = i;
      peak = 0.0;
    }
    if (s.heading_valid) {
      peak = std::max(peak, std::fabs(heading_error(s.reference_rad, s.heading_rad)));
    }
  }
  return out;
}

double median_rate_hz(const std::vector<TrialSample>& samples) {
  std::vector<double> dt;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    const double d = samples[i].t_s - samples[i - 1].t_s;
    if (d > 0.0) dt.push_back(d);
  }
  if (dt.empty()) return 0.0;
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  return 1.0 / dt[dt.size() / 2];
}

}  // namespace helmtune::log
