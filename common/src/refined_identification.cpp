#include "helmtune/refined_identification.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <sstream>
#include <vector>

#include <Eigen/Dense>

#include "helmtune/angles.hpp"

namespace helmtune {
namespace {

// The recorded experiment on an integration grid: nodes t_i with the applied torque
// n^2 delta at the nodes and the midpoints (RK4), and the compass samples as (interval,
// fraction) on that grid, with headings unwrapped.
struct Prepared {
  std::vector<double> t, u, u_mid;
  std::vector<double> obs_t, obs_y;  // measurement time stamp - delay, unwrapped heading
  std::vector<std::size_t> obs_k;    // t[k] <= obs_t < t[k+1]
  std::vector<double> relay_torque;  // |C| per step, to scale the bias
};

// The applied rudder at `t` within step k: between two reported angles, linear; otherwise
// the servo model from the step's applied angle towards its command.
double rudder_in_step(const std::vector<RecordedStep>& s, std::size_t k, double t,
                      const ActuatorModel& a) {
  if (k + 1 < s.size() && s[k].applied_reported && s[k + 1].applied_reported) {
    const double w = (t - s[k].t_s) / (s[k + 1].t_s - s[k].t_s);
    return s[k].applied_rad + w * (s[k + 1].applied_rad - s[k].applied_rad);
  }
  return ExperimentRecord::servo(s[k].applied_rad, s[k].command_rad, t - s[k].t_s, a);
}

Result<Prepared> prepare(const ExperimentRecord& rec, double max_step_s, double from_s,
                         double to_s) {
  const auto& steps = rec.steps();
  const ActuatorModel& a = rec.actuator();
  std::size_t first = 0;
  while (first < steps.size() && steps[first].t_s < from_s) ++first;
  std::size_t last = first;
  while (last + 1 < steps.size() && steps[last + 1].t_s <= to_s) ++last;
  if (steps.size() < 2 || last <= first) {
    return make_error("refined identification: the record holds fewer than two control steps");
  }
  if (!(max_step_s > 0.0)) return make_error("refined identification: max_step_s must be > 0");
  Prepared p;
  p.t.push_back(steps[first].t_s);
  p.u.push_back(steps[first].propeller_n2 * steps[first].applied_rad);
  for (std::size_t k = first; k < last; ++k) {
    const double t0 = steps[k].t_s, t1 = steps[k + 1].t_s;
    const int m = std::max(1, static_cast<int>(std::ceil((t1 - t0) / max_step_s - 1e-9)));
    const double h = (t1 - t0) / m;
    const double n2 = steps[k].propeller_n2;
    for (int i = 0; i < m; ++i) {
      const double ta = t0 + i * h;
      p.u_mid.push_back(n2 * rudder_in_step(steps, k, ta + 0.5 * h, a));
      const double tb = i + 1 == m ? t1 : ta + h;
      p.t.push_back(tb);
      p.u.push_back(n2 * rudder_in_step(steps, k, tb, a));
    }
  }
  const double t_begin = p.t.front(), t_end = p.t.back();
  std::size_t k = 0;
  double prev = 0.0;
  bool have_prev = false;
  for (const RecordedCompass& c : rec.compass()) {
    const double s = c.stamp_s - a.compass_delay_s;
    if (s < t_begin || s > t_end) continue;
    while (k + 2 < p.t.size() && p.t[k + 1] <= s) ++k;
    const double y = have_prev ? prev + heading_error(c.heading_rad, prev) : c.heading_rad;
    prev = y;
    have_prev = true;
    p.obs_t.push_back(s);
    p.obs_y.push_back(y);
    p.obs_k.push_back(k);
  }
  if (p.obs_t.size() < 12) {
    return make_error("refined identification: only ", p.obs_t.size(),
                      " compass samples inside the record; at least 12 are needed");
  }
  return p;
}

// Parameters: I_r, k_rr, tau*, psi0, r0 [, k_r].
struct Params {
  double inertia, quadratic_drag, bias, psi0, r0, linear_drag;
};

Params unpack(const Eigen::VectorXd& x) {
  return {x[0], x[1], x[2], x[3], x[4], x.size() > 5 ? x[5] : 0.0};
}

// Simulated heading at the observation times; false when the simulation left the finite.
bool simulate(const Prepared& p, const Params& q, Eigen::VectorXd& yhat) {
  if (!(q.inertia > 0.0)) return false;
  const double inv_i = 1.0 / q.inertia;
  auto acc = [&](double r, double u) {
    return (u + q.bias - q.quadratic_drag * r * std::abs(r) - q.linear_drag * r) * inv_i;
  };
  const std::size_t n = p.t.size();
  std::size_t j = 0;
  const std::size_t nobs = p.obs_t.size();
  double psi = q.psi0, r = q.r0;
  for (std::size_t k = 0; k + 1 < n && j < nobs; ++k) {
    const double h = p.t[k + 1] - p.t[k];
    const double k1 = acc(r, p.u[k]);
    const double r2 = r + 0.5 * h * k1;
    const double k2 = acc(r2, p.u_mid[k]);
    const double r3 = r + 0.5 * h * k2;
    const double k3 = acc(r3, p.u_mid[k]);
    const double r4 = r + h * k3;
    const double k4 = acc(r4, p.u[k + 1]);
    const double psi1 = psi + h / 6.0 * (r + 2.0 * r2 + 2.0 * r3 + r4);
    const double r1 = r + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    // Cubic Hermite between the nodes (heading and its derivative r at both ends).
    while (j < nobs && p.obs_k[j] == k) {
      const double s = (p.obs_t[j] - p.t[k]) / h;
      const double s2 = s * s, s3 = s2 * s;
      yhat[static_cast<Eigen::Index>(j)] = (2 * s3 - 3 * s2 + 1) * psi + (s3 - 2 * s2 + s) * h * r +
                                           (-2 * s3 + 3 * s2) * psi1 + (s3 - s2) * h * r1;
      ++j;
    }
    psi = psi1;
    r = r1;
    if (!std::isfinite(psi) || !std::isfinite(r)) return false;
  }
  while (j < nobs) yhat[static_cast<Eigen::Index>(j++)] = psi;
  return true;
}

bool residuals(const Prepared& p, const Eigen::VectorXd& x, Eigen::VectorXd& e) {
  Eigen::VectorXd yhat(static_cast<Eigen::Index>(p.obs_t.size()));
  if (!simulate(p, unpack(x), yhat)) return false;
  for (Eigen::Index j = 0; j < yhat.size(); ++j) {
    e[j] = wrap_pi(p.obs_y[static_cast<std::size_t>(j)] - yhat[j]);
  }
  return true;
}

struct LmResult {
  Eigen::VectorXd x, e;
  Eigen::MatrixXd jac;
  double ssr = 0.0;
  int iterations = 0;
  bool converged = false;
};

// Central-difference Jacobian of the residuals.
bool jacobian(const Prepared& p, const Eigen::VectorXd& x, const Eigen::VectorXd& scale,
              Eigen::MatrixXd& jac) {
  const Eigen::Index n = static_cast<Eigen::Index>(p.obs_t.size());
  Eigen::VectorXd ep(n), em(n);
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double h = 1e-5 * std::max(std::abs(x[i]), scale[i]);
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    if (!residuals(p, xp, ep) || !residuals(p, xm, em)) return false;
    jac.col(i) = (ep - em) / (2.0 * h);
  }
  return true;
}

LmResult levenberg_marquardt(const Prepared& p, Eigen::VectorXd x, const Eigen::VectorXd& scale,
                             int max_iterations) {
  const Eigen::Index n = static_cast<Eigen::Index>(p.obs_t.size());
  LmResult out;
  out.e.resize(n);
  out.jac.resize(n, x.size());
  if (!residuals(p, x, out.e)) {
    out.x = x;
    out.ssr = INFINITY;
    return out;
  }
  double ssr = out.e.squaredNorm();
  double lambda = 1e-3;
  Eigen::VectorXd trial_e(n);
  for (int it = 0; it < max_iterations; ++it) {
    out.iterations = it + 1;
    if (!jacobian(p, x, scale, out.jac)) break;
    const Eigen::MatrixXd a = out.jac.transpose() * out.jac;
    const Eigen::VectorXd g = out.jac.transpose() * out.e;
    bool accepted = false;
    while (lambda < 1e12) {
      Eigen::MatrixXd damped = a;
      damped.diagonal() += lambda * a.diagonal().cwiseMax(1e-30);
      Eigen::VectorXd xt = x + damped.ldlt().solve(-g);
      // The drags are >= 0 (YawModel): steps are projected onto that bound.
      xt[1] = std::max(xt[1], 0.0);
      if (xt.size() > 5) xt[5] = std::max(xt[5], 0.0);
      const Eigen::VectorXd step = xt - x;
      if (residuals(p, xt, trial_e) && xt[0] > 0.0) {
        const double ssr_t = trial_e.squaredNorm();
        if (ssr_t < ssr) {
          const double drop = (ssr - ssr_t) / ssr;
          const bool tiny = (step.cwiseQuotient(x.cwiseAbs().cwiseMax(scale))).norm() < 1e-9;
          x = xt;
          out.e = trial_e;
          ssr = ssr_t;
          lambda = std::max(lambda / 3.0, 1e-12);
          accepted = true;
          if (drop < 1e-10 || tiny) out.converged = true;
          break;
        }
      }
      lambda *= 4.0;
    }
    if (!accepted) {
      // No descent from here at any damping: a (local) minimum to working precision.
      out.converged = true;
      break;
    }
    if (out.converged) break;
  }
  jacobian(p, x, scale, out.jac);
  out.x = x;
  out.ssr = ssr;
  return out;
}

double autocorrelation(const Eigen::VectorXd& e, Eigen::Index lag) {
  const double mean = e.mean();
  double num = 0.0, den = 0.0;
  for (Eigen::Index t = 0; t < e.size(); ++t) {
    den += (e[t] - mean) * (e[t] - mean);
    if (t >= lag) num += (e[t] - mean) * (e[t - lag] - mean);
  }
  return den > 0.0 ? num / den : 0.0;
}

// Chi-square 95 % point (Wilson-Hilferty).
double chi2_95(int dof) {
  const double k = dof, z = 1.6449;
  const double c = 1.0 - 2.0 / (9.0 * k) + z * std::sqrt(2.0 / (9.0 * k));
  return k * c * c * c;
}

// F(1, dof) 95 % point: the square of Student's t 97.5 % point (Cornish-Fisher expansion).
double f_crit_1(double dof) {
  const double z = 1.95996, z3 = z * z * z, z5 = z3 * z * z;
  const double t =
      z + (z3 + z) / (4.0 * dof) + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * dof * dof);
  return t * t;
}

struct Covariance {
  Eigen::MatrixXd cov;
  FitQuality quality;
};

// Newey-West sandwich (A^-1 S A^-1) with Bartlett weights over `lags` lags (clamped to
// [1, N/2]). The 95 % critical value is the fixed-b one of Kiefer and Vogelsang (2005) for the
// Bartlett kernel, cv(b) = 1.96 + 2.9694 b + 0.4160 b^2 - 0.5324 b^3 with b = lags / N: a wide
// bandwidth on a short record makes the covariance itself uncertain.
Covariance hac_covariance(const LmResult& lm, const Prepared& p, Eigen::Index lags) {
  const Eigen::Index n = lm.e.size(), np = lm.x.size();
  Covariance c;
  FitQuality& q = c.quality;
  q.samples = static_cast<int>(n);
  q.rms_residual_rad = std::sqrt(lm.ssr / static_cast<double>(n));
  double mean_y = 0.0;
  for (double y : p.obs_y) mean_y += y;
  mean_y /= static_cast<double>(n);
  double var_y = 0.0;
  for (double y : p.obs_y) var_y += (y - mean_y) * (y - mean_y);
  var_y /= static_cast<double>(n);
  q.nrmse = var_y > 0.0 ? q.rms_residual_rad / std::sqrt(var_y) : INFINITY;
  q.lag1_autocorrelation = autocorrelation(lm.e, 1);
  q.ljung_box_lags = static_cast<int>(std::clamp<Eigen::Index>(n / 10, 5, 20));
  double lb = 0.0;
  for (int l = 1; l <= q.ljung_box_lags; ++l) {
    const double rho = autocorrelation(lm.e, l);
    lb += rho * rho / static_cast<double>(n - l);
  }
  q.ljung_box_q = static_cast<double>(n) * (static_cast<double>(n) + 2.0) * lb;
  q.ljung_box_critical = chi2_95(q.ljung_box_lags);
  q.residuals_white = q.ljung_box_q < q.ljung_box_critical;

  lags = std::clamp<Eigen::Index>(lags, 1, std::max<Eigen::Index>(1, n / 2));
  q.hac_lags = static_cast<int>(lags);
  const double b = static_cast<double>(lags) / static_cast<double>(n);
  q.critical_value = 1.96 + 2.9694 * b + 0.4160 * b * b - 0.5324 * b * b * b;
  double rho_sum = 0.0;
  for (Eigen::Index l = 1; l <= lags; ++l) {
    rho_sum +=
        (1.0 - static_cast<double>(l) / static_cast<double>(lags + 1)) * autocorrelation(lm.e, l);
  }
  q.effective_samples = static_cast<double>(n) / std::max(1.0, 1.0 + 2.0 * rho_sum);

  const Eigen::MatrixXd g = lm.jac.array().colwise() * lm.e.array();  // rows g_t^T
  Eigen::MatrixXd s = g.transpose() * g;
  for (Eigen::Index l = 1; l <= lags; ++l) {
    const double w = 1.0 - static_cast<double>(l) / static_cast<double>(lags + 1);
    const Eigen::MatrixXd cross = g.bottomRows(n - l).transpose() * g.topRows(n - l);
    s += w * (cross + cross.transpose());
  }
  const Eigen::MatrixXd a = lm.jac.transpose() * lm.jac;
  const Eigen::MatrixXd a_inv = a.ldlt().solve(Eigen::MatrixXd::Identity(np, np));
  c.cov = a_inv * s * a_inv * (static_cast<double>(n) / static_cast<double>(n - np));
  return c;
}

Estimate estimate(const Eigen::VectorXd& x, const Covariance& c, Eigen::Index i) {
  Estimate e;
  e.value = x[i];
  e.std_error = std::sqrt(std::max(c.cov(i, i), 0.0));
  e.lower95 = e.value - c.quality.critical_value * e.std_error;
  e.upper95 = e.value + c.quality.critical_value * e.std_error;
  return e;
}

// Compass samples in one oscillation period, from the relay switches of the record.
Eigen::Index samples_per_period(const ExperimentRecord& rec, const Prepared& p) {
  const auto& steps = rec.steps();
  std::vector<double> switches;
  for (std::size_t k = 1; k < steps.size(); ++k) {
    if ((steps[k].command_rad > 0.0) != (steps[k - 1].command_rad > 0.0)) {
      switches.push_back(steps[k].t_s);
    }
  }
  const auto n = static_cast<Eigen::Index>(p.obs_t.size());
  if (switches.size() < 3) return n / 4;
  const double period =
      2.0 * (switches.back() - switches.front()) / static_cast<double>(switches.size() - 1);
  const double rate = static_cast<double>(n - 1) / (p.obs_t.back() - p.obs_t.front());
  return static_cast<Eigen::Index>(std::lround(period * rate));
}

}  // namespace

Result<HarmonicIdentification> identify_harmonic(const ExperimentRecord& record) {
  const auto& steps = record.steps();
  // Relay switches: sign changes of the command.
  std::vector<std::size_t> switches;
  for (std::size_t k = 1; k < steps.size(); ++k) {
    if ((steps[k].command_rad > 0.0) != (steps[k - 1].command_rad > 0.0)) switches.push_back(k);
  }
  if (switches.size() < 4) {
    return make_error("harmonic identification: ", switches.size(),
                      " relay switches recorded; at least 4 (one whole period after the first two "
                      "half-periods) are needed");
  }
  // From the second switch to the last that closes a whole number of periods: the first
  // half-period starts wherever the vessel was, and the second still carries its transient.
  constexpr std::size_t skip = 1;
  const std::size_t half_periods = (switches.size() - 1 - skip) / 2 * 2;
  const std::size_t k0 = switches[skip], k1 = switches[skip + half_periods];
  const double t0 = steps[k0].t_s, t1 = steps[k1].t_s, span = t1 - t0;
  const double periods = static_cast<double>(half_periods) / 2.0;
  const double w = 2.0 * kPi * periods / span;
  const ActuatorModel& act = record.actuator();

  // First harmonic and mean of the applied torque: U = (2/T) int u e^{-j w t} dt, by the
  // midpoint rule on a fine grid through the servo model.
  std::complex<double> u1 = 0.0;
  double u_mean = 0.0;
  for (std::size_t k = k0; k < k1; ++k) {
    const double ta = steps[k].t_s, tb = steps[k + 1].t_s;
    const int m = std::max(1, static_cast<int>(std::ceil((tb - ta) / 0.005)));
    const double h = (tb - ta) / m;
    for (int i = 0; i < m; ++i) {
      const double t = ta + (i + 0.5) * h;
      double rudder;
      if (k + 1 < steps.size() && steps[k].applied_reported && steps[k + 1].applied_reported) {
        rudder = steps[k].applied_rad +
                 (t - ta) / (tb - ta) * (steps[k + 1].applied_rad - steps[k].applied_rad);
      } else {
        rudder = ExperimentRecord::servo(steps[k].applied_rad, steps[k].command_rad, t - ta, act);
      }
      const double u = steps[k].propeller_n2 * rudder;
      u1 += u * std::polar(1.0, -w * (t - t0)) * h;
      u_mean += u * h;
    }
  }
  u1 *= 2.0 / span;
  u_mean /= span;

  // Heading: least squares on mean, trend and three harmonics over the same window (in the
  // compass's own time; the delay is removed from the phasor afterwards).
  std::vector<double> ts, ys;
  double prev = 0.0;
  for (const RecordedCompass& c : record.compass()) {
    if (c.stamp_s < t0 || c.stamp_s > t1) continue;
    const double y = ts.empty() ? c.heading_rad : prev + heading_error(c.heading_rad, prev);
    prev = y;
    ts.push_back(c.stamp_s - t0);
    ys.push_back(y);
  }
  constexpr int kHarmonics = 3;
  const Eigen::Index ncol = 2 + 2 * kHarmonics;
  if (static_cast<Eigen::Index>(ts.size()) < 2 * ncol) {
    return make_error("harmonic identification: only ", ts.size(),
                      " compass samples in the whole periods; at least ", 2 * ncol, " are needed");
  }
  Eigen::MatrixXd basis(static_cast<Eigen::Index>(ts.size()), ncol);
  Eigen::VectorXd yv(basis.rows());
  for (Eigen::Index i = 0; i < basis.rows(); ++i) {
    const double t = ts[static_cast<std::size_t>(i)];
    basis(i, 0) = 1.0;
    basis(i, 1) = t / span - 0.5;
    for (int h = 1; h <= kHarmonics; ++h) {
      basis(i, 2 * h) = std::cos(h * w * t);
      basis(i, 2 * h + 1) = std::sin(h * w * t);
    }
    yv[i] = ys[static_cast<std::size_t>(i)];
  }
  const Eigen::VectorXd c = basis.colPivHouseholderQr().solve(yv);
  // a cos + b sin = Re((a - j b) e^{j w t}); measured psi(t - d), so Psi = Psi_meas e^{j w d}.
  const double delay_phase = w * act.compass_delay_s;
  const std::complex<double> psi1 =
      std::complex<double>(c[2], -c[3]) * std::polar(1.0, delay_phase);
  const double x = std::abs(psi1);
  if (!(x > 1e-6)) return make_error("harmonic identification: the heading shows no oscillation");

  const std::complex<double> g = u1 / psi1;
  HarmonicIdentification out;
  IdentifiedParameters& p = out.parameters;
  p.omega_rps = w;
  p.period_s = span / periods;
  p.describing_p = -g.real();
  p.describing_q = -g.imag();
  p.inertia = -g.real() / (w * w);
  p.quadratic_drag = 3.0 * kPi * g.imag() / (8.0 * x * w * w);
  p.linear_drag = g.imag() / w;
  // Mean torque balance over whole periods: <u> + tau* - k_rr <r|r|> = I_r (r(t1)-r(t0))/T,
  // with r from the fitted series (the trend term included).
  auto rate = [&](double t) {
    double r = c[1] / span;
    for (int h = 1; h <= kHarmonics; ++h) {
      r += h * w * (-c[2 * h] * std::sin(h * w * t) + c[2 * h + 1] * std::cos(h * w * t));
    }
    return r;
  };
  constexpr int kGrid = 2000;
  double rr = 0.0;
  for (int i = 0; i < kGrid; ++i) {
    const double r = rate((i + 0.5) * span / kGrid);
    rr += r * std::abs(r);
  }
  rr /= kGrid;
  p.bias_torque = -u_mean + p.quadratic_drag * rr + p.inertia * (rate(span) - rate(0.0)) / span;
  p.bias_torque_eq4 = -u_mean;
  if (!(p.inertia > 0.0) || !std::isfinite(p.quadratic_drag)) {
    return make_error("harmonic identification: the torque and heading harmonics give I_r = ",
                      p.inertia, "; the oscillation is not that of eq. (1)");
  }
  out.periods = periods;
  out.window_start_s = t0;
  out.window_end_s = t1;
  out.heading_amplitude_rad = x;
  out.torque_amplitude = std::abs(u1);
  out.torque_phase_rad = std::arg(g);
  out.delay_phase_rad = delay_phase;
  return out;
}

Result<RefinedFit> fit_yaw_model(const ExperimentRecord& record, const YawModel& start,
                                 const FitOptions& options) {
  if (!(std::isfinite(start.inertia) && start.inertia > 0.0 &&
        std::isfinite(start.quadratic_drag) && std::isfinite(start.bias_torque))) {
    return make_error("refined identification: the starting model needs a finite I_r > 0, got I_r=",
                      start.inertia, " k_rr=", start.quadratic_drag);
  }
  Result<Prepared> prepared = prepare(record, options.max_step_s, options.start_s, options.end_s);
  if (!prepared.ok()) return Error{prepared.error()};
  const Prepared& p = *prepared;

  // Initial heading and yaw rate from the first samples (a line through the first three).
  const double y0 = p.obs_y[0];
  const double r0 = (p.obs_y[2] - p.obs_y[0]) / (p.obs_t[2] - p.obs_t[0]);
  const double psi0 = y0 - r0 * (p.obs_t[0] - p.t.front());
  double torque_scale = 0.0;
  for (double u : p.u) torque_scale = std::max(torque_scale, std::abs(u));
  torque_scale = std::max(torque_scale, 1e-6);

  Eigen::VectorXd x0(5), scale(5);
  x0 << start.inertia, std::max(start.quadratic_drag, 0.0), start.bias_torque, psi0, r0;
  scale << start.inertia, std::max(start.quadratic_drag, 0.1 * start.inertia), torque_scale, 1.0,
      0.1;
  const LmResult base = levenberg_marquardt(p, x0, scale, options.max_iterations);
  if (!std::isfinite(base.ssr)) {
    return make_error("refined identification: the starting model's simulation diverged");
  }
  const Eigen::Index lags = options.hac_lags > 0 ? options.hac_lags : samples_per_period(record, p);
  LmResult chosen = base;
  Covariance cov = hac_covariance(base, p, lags);
  RefinedFit fit;
  if (options.try_linear_drag) {
    Eigen::VectorXd x1(6), scale1(6);
    x1 << base.x, 0.0;
    scale1 << scale, 0.1 * scale[1];
    const LmResult with = levenberg_marquardt(p, x1, scale1, options.max_iterations);
    if (std::isfinite(with.ssr)) {
      const Covariance cov1 = hac_covariance(with, p, lags);
      const Estimate kr = estimate(with.x, cov1, 5);
      fit.linear_drag = kr;
      fit.linear_drag_ssr_drop = (base.ssr - with.ssr) / base.ssr;
      // The stated test: k_r's 95 % interval excludes 0, the SSR falls by the margin, and
      // the fall is significant at 5 % by an F test on the effective samples.
      const double dof = std::max(1.0, cov1.quality.effective_samples - 6.0);
      const double drop = fit.linear_drag_ssr_drop;
      const double f = drop / std::max(1.0 - drop, 1e-12) * dof;
      if ((kr.lower95 > 0.0 || kr.upper95 < 0.0) && drop >= options.linear_drag_min_ssr_drop &&
          f > f_crit_1(dof) && with.converged) {
        chosen = with;
        cov = cov1;
        fit.linear_drag_included = true;
      }
    }
  }
  fit.inertia = estimate(chosen.x, cov, 0);
  fit.quadratic_drag = estimate(chosen.x, cov, 1);
  fit.bias_torque = estimate(chosen.x, cov, 2);
  fit.initial_heading_rad = estimate(chosen.x, cov, 3);
  fit.initial_yaw_rate_rps = estimate(chosen.x, cov, 4);
  if (!fit.linear_drag_included) {
    const Estimate tested = fit.linear_drag;
    fit.linear_drag = Estimate{};
    fit.linear_drag.lower95 = tested.lower95;
    fit.linear_drag.upper95 = tested.upper95;
    fit.linear_drag.std_error = tested.std_error;
  }
  fit.quality = cov.quality;
  fit.iterations = chosen.iterations;
  fit.converged = chosen.converged;

  std::ostringstream why;
  const double rel_i = 1.96 * fit.inertia.std_error / std::abs(fit.inertia.value);
  const double rel_k =
      1.96 * fit.quadratic_drag.std_error / std::max(std::abs(fit.quadratic_drag.value), 1e-12);
  if (!fit.converged)
    why << "the fit did not converge in " << options.max_iterations << " iterations; ";
  if (fit.quality.nrmse > options.poor_nrmse) {
    why << "NRMSE " << fit.quality.nrmse << " above " << options.poor_nrmse
        << ": the model does not follow the heading; ";
  }
  if (rel_i > options.poor_relative_interval || rel_k > options.poor_relative_interval) {
    why << "95 % intervals of +-" << std::lround(100 * rel_i) << " % (I_r) and +-"
        << std::lround(100 * rel_k) << " % (k_rr) are too wide; ";
  }
  fit.poor = !why.str().empty();
  if (!fit.quality.residuals_white) {
    why << "residuals coloured (Ljung-Box Q " << std::lround(fit.quality.ljung_box_q) << " > "
        << std::lround(fit.quality.ljung_box_critical)
        << "): unmodelled disturbance, intervals from the HAC covariance";
  }
  fit.warning = why.str();
  return fit;
}

IdentificationReport identify_experiment(const OscillationMeasurement& measurement,
                                         const ExperimentRecord& record,
                                         const FitOptions& options) {
  IdentificationReport r;
  r.paper = identify(measurement);
  r.corrected = identify_harmonic(record);
  YawModel start;
  if (r.corrected.ok()) {
    start = r.corrected->parameters.model();
  } else if (r.paper.ok()) {
    start = r.paper->model();
  } else {
    r.refined = Error{"refined identification: no starting model (" + r.corrected.error() + ")"};
    return r;
  }
  r.refined = fit_yaw_model(record, start, options);
  return r;
}

}  // namespace helmtune
