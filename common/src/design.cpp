#include "helmtune/design.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace helmtune {

DesiredModel DesiredModel::bessel3(double omega_rps) {
  if (!(std::isfinite(omega_rps) && omega_rps > 0.0)) {
    std::ostringstream msg;
    msg << "design: model frequency must be > 0 rad/s, got " << omega_rps;
    throw std::invalid_argument(msg.str());
  }
  const double w = omega_rps;
  return {2.4662 / w, 2.4329 / (w * w), 1.0 / (w * w * w)};
}

void HeadingGains::validate() const {
  auto check = [](double v, const char* name, bool positive) {
    if (!std::isfinite(v) || (positive ? v <= 0.0 : v < 0.0)) {
      std::ostringstream msg;
      msg << "gains: " << name << " must be finite and " << (positive ? "> 0" : ">= 0") << ", got "
          << v;
      throw std::invalid_argument(msg.str());
    }
  };
  check(k_i, "k_i", true);
  check(k_p, "k_p", false);
  check(k_d, "k_d", false);
  check(drag_compensation, "drag_compensation", false);
  check(yaw_rate_limit_rps, "yaw_rate_limit_rps", true);
  if (!std::isfinite(bias_torque)) {
    std::ostringstream msg;
    msg << "gains: bias_torque must be finite, got " << bias_torque;
    throw std::invalid_argument(msg.str());
  }
}

double derivative_limit_exact(const DesiredModel& m, double identified_inertia,
                              double identified_drag, double true_inertia, double true_drag) {
  const double margin = m.a2 / m.a3 * identified_inertia - true_inertia / m.a1;
  const double excess = identified_drag - true_drag;
  if (excess <= 0.0) return std::numeric_limits<double>::infinity();
  return std::max(0.0, margin / excess);
}

double derivative_limit(const DesiredModel& m, double identified_inertia, double identified_drag,
                        double inertia_margin, double drag_margin) {
  // Worst case inside the margins: I_r = I~/(1 - mI), k_rr = k~/(1 + mk).
  return derivative_limit_exact(m, identified_inertia, identified_drag,
                                identified_inertia / (1.0 - inertia_margin),
                                identified_drag / (1.0 + drag_margin));
}

Result<HeadingGains> design_gains(const IdentifiedParameters& id, const DesignOptions& o) {
  if (!(std::isfinite(o.omega_rps) && o.omega_rps > 0.0 && o.omega_rps < 10.0)) {
    return make_error("design: model frequency must be in (0, 10) rad/s, got ", o.omega_rps);
  }
  if (!(o.inertia_margin >= 0.0 && o.inertia_margin < 1.0)) {
    return make_error("design: inertia margin must be in [0, 1), got ", o.inertia_margin);
  }
  if (!(o.drag_margin > 0.0 && o.drag_margin < 10.0)) {
    return make_error("design: drag margin must be in (0, 10), got ", o.drag_margin);
  }
  if (!(std::isfinite(id.inertia) && id.inertia > 0.0)) {
    return make_error("design: identified inertia must be > 0, got ", id.inertia);
  }
  if (!(std::isfinite(id.quadratic_drag) && id.quadratic_drag >= 0.0)) {
    return make_error("design: identified quadratic drag must be >= 0, got ", id.quadratic_drag);
  }
  if (!std::isfinite(id.bias_torque)) return make_error("design: bias torque is not finite");

  const DesiredModel m = DesiredModel::bessel3(o.omega_rps);
  HeadingGains g;
  g.k_i = id.inertia / m.a3;         // eq. (8)
  g.k_p = m.a1 / m.a3 * id.inertia;  // eq. (9)
  g.k_d = m.a2 / m.a3 * id.inertia;  // eq. (10), before - k_rr |r|
  g.drag_compensation = id.quadratic_drag;
  g.bias_torque = id.bias_torque;
  g.yaw_rate_limit_rps =
      id.quadratic_drag > 0.0
          ? derivative_limit(m, id.inertia, id.quadratic_drag, o.inertia_margin, o.drag_margin)
          : std::numeric_limits<double>::max();
  if (!(g.yaw_rate_limit_rps > 0.0)) {
    return make_error("design: the derivative-channel limit of eq. (12) is not positive (",
                      g.yaw_rate_limit_rps, " rad/s); choose a lower model frequency");
  }
  return g;
}

Result<HeadingGains> design_gains(const YawModel& model, const DesignOptions& options) {
  IdentifiedParameters id;
  id.inertia = model.inertia;
  id.quadratic_drag = model.quadratic_drag;
  id.bias_torque = model.bias_torque;
  return design_gains(id, options);
}

ModelStepResponse model_step_response(const DesiredModel& m, double duration_s, double dt_s) {
  // Controllable canonical form of G_m, RK4.
  ModelStepResponse out;
  const auto n = static_cast<std::size_t>(std::ceil(duration_s / dt_s)) + 1;
  out.t_s.reserve(n);
  out.y.reserve(n);
  double x0 = 0.0, x1 = 0.0, x2 = 0.0;  // y, y', y''
  auto f = [&m](double a, double b, double c, double& da, double& db, double& dc) {
    da = b;
    db = c;
    dc = (1.0 - a - m.a1 * b - m.a2 * c) / m.a3;
  };
  for (std::size_t k = 0; k < n; ++k) {
    out.t_s.push_back(static_cast<double>(k) * dt_s);
    out.y.push_back(x0);
    double k1a, k1b, k1c, k2a, k2b, k2c, k3a, k3b, k3c, k4a, k4b, k4c;
    f(x0, x1, x2, k1a, k1b, k1c);
    f(x0 + 0.5 * dt_s * k1a, x1 + 0.5 * dt_s * k1b, x2 + 0.5 * dt_s * k1c, k2a, k2b, k2c);
    f(x0 + 0.5 * dt_s * k2a, x1 + 0.5 * dt_s * k2b, x2 + 0.5 * dt_s * k2c, k3a, k3b, k3c);
    f(x0 + dt_s * k3a, x1 + dt_s * k3b, x2 + dt_s * k3c, k4a, k4b, k4c);
    x0 += dt_s / 6.0 * (k1a + 2 * k2a + 2 * k3a + k4a);
    x1 += dt_s / 6.0 * (k1b + 2 * k2b + 2 * k3b + k4b);
    x2 += dt_s / 6.0 * (k1c + 2 * k2c + 2 * k3c + k4c);
  }
  out.metrics = step_metrics(out.t_s, out.y, 0.0, 1.0);
  return out;
}

}  // namespace helmtune
