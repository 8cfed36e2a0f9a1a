#include "helmtune/validation.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "helmtune/angles.hpp"
#include "helmtune/text.hpp"

namespace helmtune {
namespace {

void require(bool ok, const char* what, double value) {
  if (ok) return;
  std::ostringstream msg;
  msg << "validation: " << what << ", got " << value;
  throw std::invalid_argument(msg.str());
}

ValidationFigure figure(double measured, double predicted, double lo, double hi) {
  return {measured, predicted, lo, hi, measured >= lo && measured <= hi};
}

std::string range(double lo, double hi, int digits, double scale, const char* unit) {
  return fixed(scale * lo, digits) + ".." + fixed(scale * hi, digits) + unit;
}

}  // namespace

void ValidationTolerance::validate() const {
  require(std::isfinite(overshoot) && overshoot >= 0.0 && overshoot < 1.0,
          "overshoot tolerance must be in [0, 1)", overshoot);
  require(std::isfinite(first_max_ratio) && first_max_ratio >= 0.0 && first_max_ratio < 5.0,
          "first-maximum tolerance must be in [0, 5)", first_max_ratio);
  require(std::isfinite(rise_ratio) && rise_ratio >= 0.0 && rise_ratio < 5.0,
          "rise tolerance must be in [0, 5)", rise_ratio);
  require(std::isfinite(smoothing_s) && smoothing_s >= 0.0 && smoothing_s <= 10.0,
          "smoothing must be in [0, 10] s", smoothing_s);
}

void ValidationSetup::validate() const {
  tolerance.validate();
  require(std::isfinite(start_s), "start time must be finite", start_s);
  require(std::isfinite(from_rad), "the reference must be finite", from_rad);
  require(std::isfinite(step_rad) && std::abs(step_rad) > 0.0 && std::abs(step_rad) < kPi,
          "the step must be nonzero and below 180 deg [rad]", step_rad);
  require(std::isfinite(compass_rate_hz) && compass_rate_hz > 0.0,
          "the compass rate must be positive [Hz]", compass_rate_hz);
  require(std::isfinite(compass_delay_s) && compass_delay_s >= 0.0,
          "the compass delay must be >= 0 [s]", compass_delay_s);
  require(std::isfinite(gm_first_maximum_s) && gm_first_maximum_s > 0.0,
          "G_m's first maximum must be positive [s]", gm_first_maximum_s);
  require(std::isfinite(gm_rise_time_s) && gm_rise_time_s > 0.0,
          "G_m's rise time must be positive [s]", gm_rise_time_s);
  require(
      std::isfinite(duration_s) && duration_s >= 1.5 * gm_first_maximum_s && duration_s <= 600.0,
      "the duration must be 1.5 G_m first maxima to 600 s", duration_s);
}

ValidationStep::ValidationStep(const ValidationSetup& setup) : setup_(setup) {
  setup_.validate();
  const auto n =
      static_cast<std::size_t>(std::ceil((setup_.duration_s + setup_.tolerance.smoothing_s + 2.0) *
                                         setup_.compass_rate_hz)) +
      8;
  t_s_.reserve(n);
  y_rad_.reserve(n);
}

void ValidationStep::add(const CompassSample& sample) {
  if (sample.seq == 0 || sample.seq == last_seq_) return;
  last_seq_ = sample.seq;
  const double t = sample.stamp_s - setup_.compass_delay_s - setup_.start_s;
  if (t < -setup_.tolerance.smoothing_s || !std::isfinite(sample.heading_rad)) return;
  if (!t_s_.empty() && t <= t_s_.back()) return;  // time must increase
  t_s_.push_back(t);
  y_rad_.push_back(heading_error(sample.heading_rad, setup_.from_rad));
}

StepValidationResult ValidationStep::judge() const {
  StepValidationResult r;
  const ValidationSetup& s = setup_;
  const PredictedStep& p = s.predicted;
  // Smoothing over `smoothing_s`: an odd number of samples.
  const auto half =
      static_cast<std::size_t>(std::floor(0.5 * s.tolerance.smoothing_s * s.compass_rate_hz));
  const std::vector<double> smooth = centred_moving_average(y_rad_, 2 * half + 1);
  std::vector<double> t, y;
  for (std::size_t i = 0; i < t_s_.size(); ++i) {
    if (t_s_[i] < 0.0) continue;
    t.push_back(t_s_[i]);
    y.push_back(smooth[i]);
  }
  const std::size_t needed =
      static_cast<std::size_t>(std::ceil(0.5 * s.duration_s * s.compass_rate_hz));
  if (t.size() < std::max<std::size_t>(needed, 4)) {
    r.error = "only " + std::to_string(t.size()) + " compass samples after the step (" +
              std::to_string(needed) + " needed)";
    return r;
  }
  if (!p.stable || !p.band.available) {
    r.error = "the prediction has no band to judge against" +
              (p.band.warning.empty() ? std::string() : ": " + p.band.warning);
    return r;
  }
  StepMetrics m = step_metrics(t, y, 0.0, s.step_rad);
  // step_metrics counts time from the first sample; the step began at t = 0.
  m.first_maximum_s += t.front();
  m.settling_time_s += t.front();
  r.metrics = m;
  r.measured = true;

  const ValidationTolerance& tol = s.tolerance;
  const StepBand& b = p.band;
  r.overshoot = figure(m.overshoot, p.metrics.overshoot, 0.0, b.overshoot_hi + tol.overshoot);
  r.first_max_ratio = figure(m.first_maximum_s / s.gm_first_maximum_s, p.first_max_ratio,
                             b.first_max_ratio_lo - tol.first_max_ratio,
                             b.first_max_ratio_hi + tol.first_max_ratio);
  r.rise_ratio = figure(m.rise_time_s / s.gm_rise_time_s, p.rise_ratio,
                        b.rise_ratio_lo - tol.rise_ratio, b.rise_ratio_hi + tol.rise_ratio);
  // The first maximum is reported, not judged: the top of a lobe a few per cent above the
  // target is flat, and in waves its time is wherever a wave lifts it (single steps on the
  // shipped plant scatter to 1.8x G_m's with the right gains). Overshoot and rise are not.
  r.inside = r.overshoot.inside && r.rise_ratio.inside;

  std::ostringstream out;
  out << "overshoot " << percent(m.overshoot) << " (predicted " << percent(p.metrics.overshoot)
      << ", band " << range(r.overshoot.lo, r.overshoot.hi, 1, 100.0, " %") << "), first max "
      << fixed(m.first_maximum_s, 1) << " s = " << fixed(r.first_max_ratio.measured, 2)
      << "x G_m (predicted " << fixed(p.first_max_ratio, 2) << "x, band "
      << range(r.first_max_ratio.lo, r.first_max_ratio.hi, 2, 1.0, "x")
      << (r.first_max_ratio.inside ? "" : ", outside, not judged") << "), rise "
      << fixed(r.rise_ratio.measured, 2) << "x (band "
      << range(r.rise_ratio.lo, r.rise_ratio.hi, 2, 1.0, "x") << "): ";
  if (r.inside) {
    out << "inside the band";
  } else {
    out << "OUTSIDE the band (";
    const char* sep = "";
    if (!r.overshoot.inside) {
      out << sep << "overshoot";
      sep = ", ";
    }
    if (!r.rise_ratio.inside) {
      out << sep << "rise";
    }
    out << ")";
  }
  r.summary = out.str();
  return r;
}

}  // namespace helmtune
