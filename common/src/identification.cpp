#include "helmtune/identification.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "helmtune/angles.hpp"

namespace helmtune {

Result<IdentifiedParameters> identify(const OscillationMeasurement& m) {
  const double c = m.relay_torque, xa = m.hysteresis_rad, xm = m.amplitude_rad, x0 = m.offset_rad,
               th = m.time_high_s, tl = m.time_low_s;
  for (double v : {c, xa, xm, x0, th, tl, m.mean_rate_sq}) {
    if (!std::isfinite(v)) return make_error("identification: non-finite measurement");
  }
  if (c <= 0.0) return make_error("identification: relay torque must be > 0, got ", c);
  if (xa <= 0.0)
    return make_error("identification: measured hysteresis x_a* must be > 0, got ", xa);
  if (xm <= 0.0) return make_error("identification: amplitude X_m must be > 0, got ", xm);
  if (th <= 0.0 || tl <= 0.0) {
    return make_error("identification: half-period durations must be > 0, got T_H=", th,
                      " s, T_L=", tl, " s");
  }
  if (xa + std::abs(x0) >= xm) {
    return make_error("identification: x_a* + |X_0| (", rad_to_deg(xa + std::abs(x0)),
                      " deg) must be below the amplitude X_m (", rad_to_deg(xm),
                      " deg); the oscillation never cleared the hysteresis");
  }

  IdentifiedParameters p;
  p.period_s = th + tl;
  p.omega_rps = 2.0 * kPi / p.period_s;
  const double w2 = p.omega_rps * p.omega_rps;
  const double root = 0.5 * (std::sqrt(1.0 - std::pow((xa + x0) / xm, 2)) +
                             std::sqrt(1.0 - std::pow((xa - x0) / xm, 2)));
  p.describing_p = 4.0 * c / (kPi * xm) * root;
  p.describing_q = -4.0 * c * xa / (kPi * xm * xm);
  p.inertia = p.describing_p / w2;                                   // eq. (2)
  p.quadratic_drag = -3.0 * kPi * p.describing_q / (8.0 * xm * w2);  // eq. (3)
  p.linear_drag = -p.describing_q / p.omega_rps;                     // eq. (14)
  // Eq. (4). The half-period in which the relay pushes with the disturbance is the shorter,
  // so a positive disturbance in eq. (1) makes T_L > T_H.
  p.bias_torque_eq4 = c * (tl - th) / (th + tl);
  p.bias_torque = p.bias_torque_eq4 + p.quadratic_drag * m.mean_rate_sq;
  return p;
}

Result<PredictedOscillation> predict_oscillation(const YawModel& model, double relay_torque,
                                                 double hysteresis_rad, double delay_s) {
  try {
    model.validate();
  } catch (const std::invalid_argument& e) {
    return make_error("oscillation prediction: ", e.what());
  }
  if (!(std::isfinite(relay_torque) && relay_torque > 0.0)) {
    return make_error("oscillation prediction: relay torque must be finite and > 0, got ",
                      relay_torque);
  }
  if (!(std::isfinite(hysteresis_rad) && hysteresis_rad > 0.0)) {
    return make_error("oscillation prediction: hysteresis must be finite and > 0, got ",
                      hysteresis_rad);
  }
  if (!(std::isfinite(delay_s) && delay_s >= 0.0)) {
    return make_error("oscillation prediction: delay must be finite and >= 0, got ", delay_s);
  }
  const double i = model.inertia, kr = model.linear_drag, krr = model.quadratic_drag;
  const double xa = hysteresis_rad, nan = std::numeric_limits<double>::quiet_NaN();
  const auto damping = [&](double x, double w) { return kr + 8.0 * krr * x * w / (3.0 * kPi); };
  // Phase balance at omega: asin(x_a / X) + omega delay = atan(damping / (I omega)). In
  // u = x_a / X the left side minus the right grows with u, so bisection finds the one X.
  const auto amplitude_at = [&](double w) {
    const auto g = [&](double u) {
      return std::asin(u) + w * delay_s - std::atan(damping(xa / u, w) / (i * w));
    };
    double lo = 1e-9, hi = 1.0;
    if (!(g(lo) < 0.0 && g(hi) > 0.0)) return nan;
    for (int k = 0; k < 100; ++k) {
      const double mid = 0.5 * (lo + hi);
      (g(mid) < 0.0 ? lo : hi) = mid;
    }
    return xa / (0.5 * (lo + hi));
  };
  // Magnitude balance: |N(X)| = omega |I omega - j damping|.
  const auto mismatch = [&](double w) {
    const double x = amplitude_at(w);
    if (!std::isfinite(x)) return nan;
    return 4.0 * relay_torque / (kPi * x) - w * std::hypot(i * w, damping(x, w));
  };
  // The lowest omega where the magnitude balance changes sign, on a log grid, then bisected.
  const double w_min = 1e-4;
  const double w_max = delay_s > 0.0 ? std::min(1e3, 0.5 * kPi / delay_s) : 1e3;
  constexpr int kGrid = 600;
  const double ratio = std::pow(w_max / w_min, 1.0 / kGrid);
  double w_lo = nan, w_hi = nan;
  double w = w_min, f = mismatch(w);
  for (int k = 0; k < kGrid; ++k) {
    const double w_next = w * ratio, f_next = mismatch(w_next);
    if (f > 0.0 && f_next <= 0.0) {
      w_lo = w;
      w_hi = w_next;
      break;
    }
    w = w_next;
    f = f_next;
  }
  if (!std::isfinite(w_lo)) {
    return make_error("oscillation prediction: no steady oscillation for I_r=", i, " k_rr=", krr,
                      " k_r=", kr, " with relay torque ", relay_torque, ", x_a ", rad_to_deg(xa),
                      " deg and delay ", delay_s, " s");
  }
  for (int k = 0; k < 100; ++k) {
    const double mid = 0.5 * (w_lo + w_hi);
    (mismatch(mid) > 0.0 ? w_lo : w_hi) = mid;
  }
  PredictedOscillation p;
  p.omega_rps = 0.5 * (w_lo + w_hi);
  p.amplitude_rad = amplitude_at(p.omega_rps);
  p.period_s = 2.0 * kPi / p.omega_rps;
  p.half_period_s = 0.5 * p.period_s;
  return p;
}

}  // namespace helmtune
