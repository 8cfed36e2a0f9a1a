#include "identification_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>

#include "helmtune/angles.hpp"

namespace helmtune {
namespace {

// printf into a std::string.
[[gnu::format(printf, 1, 2)]] std::string format(const char* fmt, ...) {
  char buf[512];
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return n < 0 ? std::string() : std::string(buf, std::min<std::size_t>(n, sizeof buf - 1));
}

std::string g6(double v) { return format("%.6g", v); }

bool has(const std::vector<IdentificationMethod>& methods, IdentificationMethod m) {
  return std::find(methods.begin(), methods.end(), m) != methods.end();
}

void add_error_lines(const IdentificationReport& r, const std::vector<IdentificationMethod>& ms,
                     std::string& out) {
  for (const IdentificationMethod m : ms) {
    const Result<YawModel> model = method_model(r, m);
    if (!model.ok())
      out += "  " + std::string(method_label(m)) + " failed: " + model.error() + "\n";
  }
}

}  // namespace

std::string_view method_label(IdentificationMethod m) {
  switch (m) {
    case IdentificationMethod::kPaper:
      return "DF (paper)";
    case IdentificationMethod::kCorrected:
      return "DF corrected";
    case IdentificationMethod::kRefined:
      return "refined";
  }
  return "?";
}

std::optional<std::vector<IdentificationMethod>> parse_methods(std::string_view text) {
  using M = IdentificationMethod;
  if (text == "df") return std::vector<M>{M::kPaper};
  if (text == "corrected") return std::vector<M>{M::kCorrected};
  if (text == "refined") return std::vector<M>{M::kRefined};
  if (text == "all") return std::vector<M>{M::kPaper, M::kCorrected, M::kRefined};
  return std::nullopt;
}

Result<YawModel> method_model(const IdentificationReport& r, IdentificationMethod m) {
  switch (m) {
    case IdentificationMethod::kPaper:
      if (!r.paper.ok()) return Error{r.paper.error()};
      return r.paper->model();
    case IdentificationMethod::kCorrected:
      if (!r.corrected.ok()) return Error{r.corrected.error()};
      return r.corrected->parameters.model();
    case IdentificationMethod::kRefined:
      if (!r.refined.ok()) return Error{r.refined.error()};
      return r.refined->model();
  }
  return Error{"unknown method"};
}

std::vector<MethodGains> design_from(const IdentificationReport& r,
                                     const std::vector<IdentificationMethod>& methods,
                                     const DesignOptions& design,
                                     const std::optional<LoopSetup>& loop) {
  std::vector<MethodGains> out;
  for (const IdentificationMethod m : methods) {
    MethodGains g;
    g.method = m;
    if (loop) {
      if (const Result<YawModel> model = method_model(r, m); model.ok()) {
        const Result<LoopDesign> d = design_for_loop(*model, design, *loop);
        g.gains =
            d.ok() ? Result<HeadingGains>(d->gains) : design_gains_for_lag(*model, design, 0.0);
      } else {
        g.gains = Error{"no model: " + model.error()};
      }
    } else if (m == IdentificationMethod::kPaper && r.paper.ok()) {
      g.gains = design_gains(*r.paper, design);
    } else if (m == IdentificationMethod::kCorrected && r.corrected.ok()) {
      g.gains = design_gains(r.corrected->parameters, design);
    } else if (const Result<YawModel> model = method_model(r, m); model.ok()) {
      g.gains = design_gains(*model, design);
    } else {
      g.gains = Error{"no model: " + model.error()};
    }
    out.push_back(std::move(g));
  }
  return out;
}

std::string format_identification(const IdentificationReport& r,
                                  const std::vector<IdentificationMethod>& methods,
                                  const std::vector<MethodGains>& gains,
                                  const DesignOptions& design,
                                  const std::optional<LoopSetup>& loop) {
  using M = IdentificationMethod;
  std::string out;
  const bool refined = has(methods, M::kRefined);
  const RefinedFit* fit = refined && r.refined.ok() ? &*r.refined : nullptr;

  // Parameters.
  out += format("%-18s", "parameter");
  for (const M m : methods) out += format(" %14s", std::string(method_label(m)).c_str());
  if (refined) out += "   refined 95 % interval";
  out += "\n";
  enum Row { kInertia, kDrag, kLinear, kBias, kOmega };
  const char* names[] = {"I_r [V rad s^2]", "k_rr [V rad s^2]", "k_r [V rad s]", "tau* [V rad]",
                         "omega [rad/s]"};
  for (const Row row : {kInertia, kDrag, kLinear, kBias, kOmega}) {
    out += format("%-18s", names[row]);
    for (const M m : methods) {
      // "-": the method has no such parameter; "failed": it gave no model.
      std::string cell = "failed";
      if (m == M::kPaper && r.paper.ok()) {
        const IdentifiedParameters& p = *r.paper;
        const double v[] = {p.inertia, p.quadratic_drag, p.linear_drag, p.bias_torque, p.omega_rps};
        cell = row == kLinear ? "-" : g6(v[row]);
      } else if (m == M::kCorrected && r.corrected.ok()) {
        const IdentifiedParameters& p = r.corrected->parameters;
        const double v[] = {p.inertia, p.quadratic_drag, p.linear_drag, p.bias_torque, p.omega_rps};
        cell = row == kLinear ? "-" : g6(v[row]);
      } else if (m == M::kRefined && fit != nullptr) {
        const double v[] = {fit->inertia.value, fit->quadratic_drag.value,
                            fit->linear_drag_included ? fit->linear_drag.value : 0.0,
                            fit->bias_torque.value, 0.0};
        cell = row == kOmega ? "-" : g6(v[row]);
      }
      out += format(" %14s", cell.c_str());
    }
    if (fit != nullptr && row != kOmega) {
      const Estimate* e[] = {&fit->inertia, &fit->quadratic_drag, &fit->linear_drag,
                             &fit->bias_torque};
      out += format("   [%s, %s]", g6(e[row]->lower95).c_str(), g6(e[row]->upper95).c_str());
      if (row == kLinear) out += fit->linear_drag_included ? " kept" : " tested, left out";
    }
    out += "\n";
  }
  add_error_lines(r, methods, out);
  if (r.paper.ok() && has(methods, M::kPaper)) {
    out += format(
        "  DF (paper): eq. (4) alone gives tau* %s; k_r %s is the linear model's drag "
        "(eq. 14), for comparison\n",
        g6(r.paper->bias_torque_eq4).c_str(), g6(r.paper->linear_drag).c_str());
  }

  // Fit quality.
  if (fit != nullptr) {
    const FitQuality& q = fit->quality;
    out += "\nrefined fit:\n";
    out += format("  samples %d, effective samples %.1f, NRMSE %.4f (rms residual %.3f deg)\n",
                  q.samples, q.effective_samples, q.nrmse, rad_to_deg(q.rms_residual_rad));
    out += format(
        "  residuals %s: Ljung-Box Q %.1f %s %.1f (%d lags), lag-1 autocorrelation "
        "%.3f\n",
        q.residuals_white ? "white" : "coloured", q.ljung_box_q,
        q.residuals_white ? "below" : "above", q.ljung_box_critical, q.ljung_box_lags,
        q.lag1_autocorrelation);
    out += format("  intervals: Newey-West with %d lags, critical value %.3f\n", q.hac_lags,
                  q.critical_value);
    out +=
        format("  k_r %s: the residual sum of squares fell %.1f %% with it\n",
               fit->linear_drag_included ? "kept" : "left out", 100.0 * fit->linear_drag_ssr_drop);
    out += format("  %d iterations, %s%s\n", fit->iterations,
                  fit->converged ? "converged" : "NOT converged",
                  fit->poor ? "; POOR: do not use unchecked" : "");
    if (!fit->warning.empty()) out += "  warning: " + fit->warning + "\n";
  }

  // Gains.
  if (!gains.empty()) {
    out += format("\ngains designed at omega %s rad/s (inertia margin %s, drag margin %s)",
                  g6(design.omega_rps).c_str(), g6(design.inertia_margin).c_str(),
                  g6(design.drag_margin).c_str());
    if (loop) {
      out += format(
          ",\n  for the loop as recorded (KF, servo %s deg/s, compass %s Hz delayed %s s,"
          " control period %s s), as the agent proposes them",
          g6(rad_to_deg(loop->actuator.rudder_rate_rps)).c_str(), g6(loop->compass_rate_hz).c_str(),
          g6(loop->actuator.compass_delay_s).c_str(), g6(loop->control_period_s).c_str());
    }
    out += ":\n";
    out += format("%-14s %10s %10s %10s %10s %10s %10s\n", "method", "K_I", "K_P", "K_D",
                  "k_rr comp", "|r| limit", "tau*");
    for (const MethodGains& g : gains) {
      const std::string label(method_label(g.method));
      if (!g.gains.ok()) {
        out += format("%-14s %s\n", label.c_str(), g.gains.error().c_str());
        continue;
      }
      const HeadingGains& h = *g.gains;
      const std::string limit = h.yaw_rate_limit_rps >= std::numeric_limits<double>::max()
                                    ? std::string("none")
                                    : format("%.2f", rad_to_deg(h.yaw_rate_limit_rps));
      out += format("%-14s %10.4g %10.5g %10.5g %10.5g %10s %10.4g\n", label.c_str(), h.k_i, h.k_p,
                    h.k_d, h.drag_compensation, limit.c_str(), h.bias_torque);
    }
    out +=
        "  (K_I [V rad/(rad s)], K_P [V rad/rad], K_D [V rad s/rad], k_rr comp [V rad s^2], "
        "|r| limit of eq. (12) [deg/s], tau* [V rad])\n";
    if (fit != nullptr && fit->linear_drag_included) {
      out += "  (the design compensates k_rr only, eq. 13; the refined k_r is not used)\n";
    }
  }
  return out;
}

}  // namespace helmtune
