#include "helmtune/identification.hpp"

#include <cmath>
#include <sstream>

#include "helmtune/angles.hpp"

namespace helmtune {

Result<IdentifiedParameters> identify(const OscillationMeasurement& m) {
  const double c = m.relay_torque, xa = m.hysteresis_rad, xm = m.amplitude_rad,
               x0 = m.offset_rad, th = m.time_high_s, tl = m.time_low_s;
  for (double v : {c, xa, xm, x0, th, tl, m.mean_rate_sq}) {
    if (!std::isfinite(v)) return make_error("identification: non-finite measurement");
  }
  if (c <= 0.0) return make_error("identification: relay torque must be > 0, got ", c);
  if (xa <= 0.0) return make_error("identification: measured hysteresis x_a* must be > 0, got ", xa);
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
  p.inertia = p.describing_p / w2;                                // eq. (2)
  p.quadratic_drag = -3.0 * kPi * p.describing_q / (8.0 * xm * w2);  // eq. (3)
  p.linear_drag = -p.describing_q / p.omega_rps;                  // eq. (14)
  // Eq. (4). The half-period in which the relay pushes with the disturbance is the shorter,
  // so a positive disturbance in eq. (1) makes T_L > T_H.
  p.bias_torque_eq4 = c * (tl - th) / (th + tl);
  p.bias_torque = p.bias_torque_eq4 + p.quadratic_drag * m.mean_rate_sq;
  return p;
}

}  // namespace helmtune
