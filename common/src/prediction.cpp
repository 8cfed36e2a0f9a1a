#include "helmtune/prediction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "helmtune/angles.hpp"
#include "helmtune/text.hpp"
#include "helmtune/trial.hpp"

namespace helmtune {
namespace {

void require(bool ok, const char* name, double value, const char* allowed) {
  if (!ok) {
    std::ostringstream msg;
    msg << "loop setup: " << name << " must be " << allowed << ", got " << value;
    throw std::invalid_argument(msg.str());
  }
}

// G_m's step figures, sampled finely enough for any omega.
StepMetrics desired_metrics(double omega_rps) {
  const double first_max_guess_s = 6.62 / omega_rps;  // the Bessel's 14.7 s at 0.45 rad/s
  return model_step_response(DesiredModel::bessel3(omega_rps), 4.0 * first_max_guess_s,
                             first_max_guess_s / 1500.0)
      .metrics;
}

}  // namespace

void LoopSetup::validate() const {
  require(std::isfinite(propeller_n2) && propeller_n2 > 0.0, "propeller_n2", propeller_n2, "> 0");
  try {
    actuator.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("loop setup: ") + e.what());
  }
  require(std::isfinite(compass_rate_hz) && compass_rate_hz > 0.0 && compass_rate_hz <= 100.0,
          "compass_rate_hz", compass_rate_hz, "in (0, 100]");
  require(std::isfinite(compass_noise_std_rad) && compass_noise_std_rad > 0.0,
          "compass_noise_std_rad", compass_noise_std_rad, "finite and > 0");
  require(std::isfinite(torque_noise_std) && torque_noise_std > 0.0, "torque_noise_std",
          torque_noise_std, "finite and > 0");
  require(std::isfinite(control_period_s) && control_period_s > 0.0 && control_period_s <= 1.0,
          "control_period_s", control_period_s, "in (0, 1] s");
  require(std::isfinite(step_rad) && step_rad != 0.0 && std::abs(step_rad) < kPi, "step_rad",
          step_rad, "non-zero and within (-pi, pi)");
  require(std::isfinite(duration_s) && duration_s >= 10.0 && duration_s <= 3600.0, "duration_s",
          duration_s, "in [10, 3600] s");
}

LoopSetup loop_setup(const AutopilotConfig& autopilot, double compass_rate_hz,
                     double control_period_s) {
  LoopSetup s;
  s.propeller_n2 = autopilot.propeller_n2;
  s.actuator = {autopilot.rudder_max_rad, autopilot.rudder_rate_rps, autopilot.compass_delay_s};
  s.compass_rate_hz = compass_rate_hz;
  s.compass_noise_std_rad = autopilot.compass_noise_std_rad;
  s.torque_noise_std = autopilot.torque_noise_std;
  s.control_period_s = control_period_s;
  return s;
}

StepPrediction predict_step(const YawModel& model, const HeadingGains& gains,
                            const DesignOptions& design, EstimatorKind estimator,
                            const LoopSetup& setup) {
  return predict_step_on(model, model, gains, design, estimator, setup);
}

StepPrediction predict_step_on(const YawModel& plant, const YawModel& model,
                               const HeadingGains& gains, const DesignOptions& design,
                               EstimatorKind estimator, const LoopSetup& setup) {
  setup.validate();
  plant.validate();
  model.validate();
  gains.validate();
  if (!(std::isfinite(design.omega_rps) && design.omega_rps > 0.0 && design.omega_rps < 10.0)) {
    std::ostringstream msg;
    msg << "prediction: design.omega_rps must be in (0, 10) rad/s, got " << design.omega_rps;
    throw std::invalid_argument(msg.str());
  }

  StepPrediction out;
  out.estimator = estimator;
  const StepMetrics gm = desired_metrics(design.omega_rps);
  out.gm_first_maximum_s = gm.first_maximum_s;

  const double trim_rad = -plant.bias_torque / setup.propeller_n2;
  if (std::abs(trim_rad) >= setup.actuator.rudder_max_rad) {
    out.warning = "the bias torque needs " + fixed(rad_to_deg(trim_rad), 1) +
                  " deg of rudder, beyond the limit of " +
                  fixed(rad_to_deg(setup.actuator.rudder_max_rad), 1) + " deg";
    return out;
  }

  VesselSimConfig v;
  v.truth = plant;
  v.propeller_n2 = setup.propeller_n2;
  v.compass.rate_hz = setup.compass_rate_hz;
  v.compass.delay_s = setup.actuator.compass_delay_s;
  v.rudder.max_rad = setup.actuator.rudder_max_rad;
  v.rudder.rate_rps = setup.actuator.rudder_rate_rps;

  AutopilotConfig a;
  a.propeller_n2 = setup.propeller_n2;
  a.rudder_max_rad = setup.actuator.rudder_max_rad;
  a.rudder_rate_rps = setup.actuator.rudder_rate_rps;
  a.compass_delay_s = setup.actuator.compass_delay_s;
  a.compass_stale_s = std::clamp(3.0 / setup.compass_rate_hz, 2.0, 60.0);
  a.max_step_s = std::max(a.max_step_s, 2.0 * setup.control_period_s);
  a.estimator = estimator;
  a.compass_noise_std_rad = setup.compass_noise_std_rad;
  a.torque_noise_std = setup.torque_noise_std;
  a.prior_model = model;
  a.initial_gains = gains;
  a.design = design;
  a.experiment.relay_rudder_rad = std::min(a.experiment.relay_rudder_rad, a.rudder_max_rad);

  SimulatedTrial trial(v, a, setup.control_period_s);
  Autopilot& ap = trial.autopilot();
  // Trimmed against the bias, then holding: the step starts from a settled loop.
  ap.set_manual(trim_rad);
  trial.step();
  ap.set_heading(trial.vessel().true_heading_rad());
  trial.run_for(std::max(10.0, 2.0 * gm.first_maximum_s));

  const double from_rad = ap.telemetry().reference_rad;
  const double psi0 = trial.vessel().true_heading_unwrapped_rad();
  const double offset = heading_error(trial.vessel().true_heading_rad(), from_rad) - psi0;
  const double duration = std::max(setup.duration_s, 6.0 * gm.first_maximum_s);
  const auto n = static_cast<std::size_t>(std::ceil(duration / setup.control_period_s)) + 1;
  std::vector<double> t, y;
  t.reserve(n);
  y.reserve(n);
  const double t0 = trial.time_s();
  t.push_back(0.0);
  y.push_back(psi0 + offset);
  ap.set_heading(from_rad + setup.step_rad);
  double prev_rudder = ap.telemetry().rudder_cmd_rad;
  bool held = true;
  while (t.size() < n) {
    trial.step();
    const double psi = trial.vessel().true_heading_unwrapped_rad();
    if (!std::isfinite(psi) || ap.mode() != Mode::kHeadingHold) {
      held = false;
      break;
    }
    t.push_back(trial.time_s() - t0);
    y.push_back(psi + offset);
    const double rudder = ap.telemetry().rudder_cmd_rad;
    out.max_rudder_rate_rps =
        std::max(out.max_rudder_rate_rps, std::abs(rudder - prev_rudder) / setup.control_period_s);
    prev_rudder = rudder;
  }
  const char* name = to_string(estimator);
  if (!held) {
    out.warning =
        std::string(name) + " loop left heading hold (" + to_string(ap.mode()) + ") after the step";
    return out;
  }

  out.metrics = step_metrics(t, y, 0.0, setup.step_rad);
  out.first_max_ratio = out.metrics.first_maximum_s / gm.first_maximum_s;
  out.rise_ratio = out.metrics.rise_time_s / gm.rise_time_s;

  // Settled: inside the 2 % band over the last quarter of the record.
  const double tail_s = 0.25 * duration;
  if (out.metrics.settling_time_s > duration - tail_s) {
    // Peak error of the last and the previous quarter: growing is divergence.
    double last = 0.0, before = 0.0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double e = std::abs(y[i] - setup.step_rad);
      if (t[i] > duration - tail_s) {
        last = std::max(last, e);
      } else if (t[i] > duration - 2.0 * tail_s) {
        before = std::max(before, e);
      }
    }
    std::ostringstream w;
    w << name << " loop ";
    if (last > 1.1 * before) {
      w << "diverges: the heading error grows to +-" << fixed(rad_to_deg(last), 1)
        << " deg after the step";
    } else if (last > 0.9 * before) {
      w << "limit-cycles: +-" << fixed(rad_to_deg(last), 1) << " deg about the reference "
        << fixed(duration, 0) << " s after the step";
    } else {
      w << "does not settle within 2 % of the step in " << fixed(duration, 0) << " s (still +-"
        << fixed(rad_to_deg(last), 2) << " deg)";
    }
    out.warning = w.str();
    return out;
  }
  out.stable = true;

  std::ostringstream w;
  if (!out.metrics.crossed_target) {
    w << name << " loop creeps to the reference without reaching it (G_m overshoots by "
      << percent(gm.overshoot) << ")";
  } else if (out.first_max_ratio < 0.8 || out.first_max_ratio > 1.25 ||
             out.metrics.overshoot > 0.10) {
    w << name << " loop far off G_m(" << fixed(design.omega_rps, 3) << " rad/s): first maximum "
      << fixed(out.metrics.first_maximum_s, 1) << " s (" << fixed(out.first_max_ratio, 2)
      << "x G_m's " << fixed(gm.first_maximum_s, 1) << " s), overshoot "
      << percent(out.metrics.overshoot) << " (G_m " << percent(gm.overshoot) << ")";
  }
  out.warning = w.str();
  return out;
}

Result<HeadingGains> design_gains_for_lag(const YawModel& model, const DesignOptions& options,
                                          double lag_s) {
  Result<HeadingGains> paper = design_gains(model, options);
  if (!paper.ok()) return paper;
  if (!(std::isfinite(lag_s) && lag_s >= 0.0)) {
    return make_error("design: lag must be finite and >= 0 s, got ", lag_s);
  }
  const DesiredModel m = DesiredModel::bessel3(options.omega_rps);
  const double lag_max = 0.5 * m.a3 / m.a2;
  if (!(lag_s < lag_max)) {
    return make_error("design: lag ", lag_s, " s is too long for model frequency ",
                      options.omega_rps, " rad/s (must be below ", lag_max, " s)");
  }
  if (lag_s == 0.0 && model.linear_drag == 0.0) return paper;
  const double c = lag_s * m.a3 / (m.a3 - lag_s * m.a2);
  // The polynomial K_I s^0 .. I_r s^3 of the lag-free loop: (1 + c s) G_m^-1 without s^4.
  const DesiredModel lag_free{m.a1 + c, m.a2 + c * m.a1, m.a3 + c * m.a2};
  HeadingGains g = *paper;
  g.k_i = model.inertia / lag_free.a3;
  g.k_p = lag_free.a1 * g.k_i;
  // The linear drag adds to K_D in the loop's s^2 coefficient (it is not compensated).
  g.k_d = lag_free.a2 * g.k_i - model.linear_drag;
  if (!(g.k_d >= 0.0)) {
    return make_error("design: the linear drag ", model.linear_drag, " V rad s exceeds K_D ",
                      lag_free.a2 * g.k_i, " of eq. (10); choose a higher model frequency");
  }
  g.yaw_rate_limit_rps = model.quadratic_drag > 0.0
                             ? derivative_limit(lag_free, model.inertia, model.quadratic_drag,
                                                options.inertia_margin, options.drag_margin)
                             : std::numeric_limits<double>::max();
  if (!(g.yaw_rate_limit_rps > 0.0)) {
    return make_error("design: the derivative-channel limit of eq. (12) is not positive (",
                      g.yaw_rate_limit_rps, " rad/s) for lag ", lag_s, " s");
  }
  return g;
}

namespace {

constexpr double kFirstMaxTolerance = 0.05;
constexpr double kMaxOvershoot = 0.02;
constexpr double kRiseTolerance = 0.20;

struct Candidate {
  double omega_rps = 0.0;
  double lag_s = 0.0;
  HeadingGains gains;
  StepPrediction prediction;
};

bool meets(const StepPrediction& p) {
  return p.stable && p.metrics.crossed_target &&
         std::abs(p.first_max_ratio - 1.0) <= kFirstMaxTolerance &&
         p.metrics.overshoot <= kMaxOvershoot && std::abs(p.rise_ratio - 1.0) <= kRiseTolerance;
}

// How far a stable candidate is from the specification, in units of its tolerances.
double miss(const StepPrediction& p) {
  if (!p.stable || !p.metrics.crossed_target) return std::numeric_limits<double>::infinity();
  return std::max({std::abs(p.first_max_ratio - 1.0) / kFirstMaxTolerance,
                   p.metrics.overshoot / kMaxOvershoot,
                   std::abs(p.rise_ratio - 1.0) / kRiseTolerance});
}

double log_ratio(const Candidate& c) { return std::abs(std::log(c.prediction.first_max_ratio)); }

// best: meets the specification, first maximum closest to G_m's; closest: the smallest
// miss; damped: overshoot <= 2 % with the first maximum closest to G_m's (those gains meet
// the G_m of another omega).
struct Search {
  std::optional<Candidate> best, closest, damped;
  int predictions = 0;

  void consider(const Candidate& c) {
    const StepPrediction& p = c.prediction;
    if (meets(p) && (!best || log_ratio(c) < log_ratio(*best))) best = c;
    if (miss(p) < std::numeric_limits<double>::infinity() &&
        (!closest || miss(p) < miss(closest->prediction))) {
      closest = c;
    }
    // Against G_m(omega / ratio) the rise ratio scales by the same 1 / ratio.
    if (p.stable && p.metrics.crossed_target && p.metrics.overshoot <= kMaxOvershoot &&
        std::abs(p.rise_ratio / p.first_max_ratio - 1.0) <= kRiseTolerance &&
        (!damped || log_ratio(c) < log_ratio(*damped))) {
      damped = c;
    }
  }
};

// The paper's design first, then longer design lags. For each lag: a scan of w_d over
// 0.5 .. 2.5 times the target, then bisection of every bracket of first-max ratio 1 between
// stable neighbours (the ratio falls with w_d but jumps where the first lobe appears or
// vanishes, so brackets are not always roots). A lag is accepted at once when a candidate
// is within 2 % of G_m's first maximum; a looser match lets the longer lags compete.
Search search_design(const YawModel& model, const DesignOptions& options, const LoopSetup& setup,
                     EstimatorKind target) {
  Search s;
  auto evaluate = [&](double omega_rps, double lag_s) -> std::optional<Candidate> {
    DesignOptions o = options;
    o.omega_rps = omega_rps;
    Result<HeadingGains> g = design_gains_for_lag(model, o, lag_s);
    if (!g.ok()) return std::nullopt;
    ++s.predictions;
    Candidate c{omega_rps, lag_s, *g, predict_step(model, *g, options, target, setup)};
    s.consider(c);
    return c;
  };
  constexpr double kLags[] = {0.0, 0.125, 0.25, 0.375, 0.5, 0.75, 1.0};
  constexpr int kScan = 15;
  constexpr int kBisections = 8;
  for (double lag : kLags) {
    std::vector<Candidate> scan;
    for (int i = 0; i < kScan; ++i) {
      const double f = 0.5 * std::pow(5.0, static_cast<double>(i) / (kScan - 1));
      if (std::optional<Candidate> c = evaluate(f * options.omega_rps, lag)) scan.push_back(*c);
    }
    auto above = [](const Candidate& c) { return c.prediction.first_max_ratio > 1.0; };
    for (std::size_t i = 0; i + 1 < scan.size(); ++i) {
      Candidate lo = scan[i], hi = scan[i + 1];
      if (!lo.prediction.stable || !hi.prediction.stable || above(lo) == above(hi)) continue;
      for (int k = 0; k < kBisections; ++k) {
        std::optional<Candidate> mid = evaluate(std::sqrt(lo.omega_rps * hi.omega_rps), lag);
        if (!mid || !mid->prediction.stable) break;
        if (std::abs(mid->prediction.first_max_ratio - 1.0) <= 0.005) break;
        (above(*mid) == above(lo) ? lo : hi) = *mid;
      }
    }
    if (s.best && std::abs(s.best->prediction.first_max_ratio - 1.0) <= 0.02) break;
  }
  return s;
}

}  // namespace

Result<LoopDesign> design_for_loop(const YawModel& model, const DesignOptions& options,
                                   const LoopSetup& setup, EstimatorKind target) {
  try {
    setup.validate();
    model.validate();
  } catch (const std::invalid_argument& e) {
    return make_error("design for the loop: ", e.what());
  }
  if (Result<HeadingGains> paper = design_gains(model, options); !paper.ok()) {
    return Error{paper.error()};
  }
  const double trim_rad = -model.bias_torque / setup.propeller_n2;
  if (std::abs(trim_rad) >= setup.actuator.rudder_max_rad) {
    return make_error("design for the loop: the bias torque ", model.bias_torque, " V rad needs ",
                      fixed(rad_to_deg(trim_rad), 1), " deg of rudder, beyond the limit of ",
                      fixed(rad_to_deg(setup.actuator.rudder_max_rad), 1), " deg");
  }

  LoopDesign out;
  out.target_omega_rps = options.omega_rps;
  out.desired = desired_metrics(options.omega_rps);
  const Search s = search_design(model, options, setup, target);
  out.predictions = s.predictions;
  const char* name = to_string(target);
  if (!s.best) {
    std::ostringstream msg;
    msg << "design for the loop: no gains give the " << name << " loop G_m("
        << fixed(options.omega_rps, 3) << " rad/s)'s first maximum ("
        << fixed(out.desired.first_maximum_s, 1)
        << " s, within 5 %) with overshoot <= 2 % and its rise time (within 20 %) on "
        << "a " << fixed(rad_to_deg(setup.actuator.rudder_rate_rps), 1) << " deg/s servo and a "
        << fixed(setup.compass_rate_hz, 2) << " Hz compass";
    if (setup.actuator.compass_delay_s > 0.0) {
      msg << " delayed " << fixed(setup.actuator.compass_delay_s, 2) << " s";
    }
    if (s.closest) {
      const StepPrediction& p = s.closest->prediction;
      msg << ". Closest: first maximum " << fixed(p.first_max_ratio, 2) << "x G_m's, overshoot "
          << percent(p.metrics.overshoot) << ", rise " << fixed(p.rise_ratio, 2)
          << "x (design omega " << fixed(s.closest->omega_rps, 3) << " rad/s, lag "
          << fixed(s.closest->lag_s, 3) << " s)";
    } else {
      msg << ". No design frequency gave a stable loop";
    }
    // Would a servo 25 times faster meet it? Then the servo is what limits.
    LoopSetup fast = setup;
    fast.actuator.rudder_rate_rps *= 25.0;
    if (search_design(model, options, fast, target).best) {
      msg << ". The servo is too slow for that omega: a "
          << fixed(rad_to_deg(fast.actuator.rudder_rate_rps), 0) << " deg/s servo would meet it";
    } else {
      msg << ". Not the servo alone: the compass rate, delay and the " << name
          << " estimate lag too much for that omega";
    }
    if (s.damped) {
      const StepPrediction& p = s.damped->prediction;
      msg << ". Best reachable: G_m(" << fixed(options.omega_rps / p.first_max_ratio, 3)
          << " rad/s), met by design omega " << fixed(s.damped->omega_rps, 3) << " rad/s, lag "
          << fixed(s.damped->lag_s, 3) << " s (first maximum "
          << fixed(p.metrics.first_maximum_s, 1) << " s, overshoot " << percent(p.metrics.overshoot)
          << ")";
    }
    return Error{msg.str()};
  }

  out.gains = s.best->gains;
  out.design_omega_rps = s.best->omega_rps;
  out.design_lag_s = s.best->lag_s;
  const EstimatorKind other_kind =
      target == EstimatorKind::kKalman ? EstimatorKind::kEulerBackward : EstimatorKind::kKalman;
  const StepPrediction other = predict_step(model, out.gains, options, other_kind, setup);
  ++out.predictions;
  out.kf = target == EstimatorKind::kKalman ? s.best->prediction : other;
  out.eb = target == EstimatorKind::kKalman ? other : s.best->prediction;
  return out;
}

StepBand band_of(const StepPrediction& nominal) {
  StepBand b;
  b.available = nominal.stable;
  b.overshoot_lo = b.overshoot_hi = nominal.metrics.overshoot;
  b.first_max_ratio_lo = b.first_max_ratio_hi = nominal.first_max_ratio;
  b.rise_ratio_lo = b.rise_ratio_hi = nominal.rise_ratio;
  if (!nominal.stable) b.warning = nominal.warning;
  return b;
}

StepBand predict_step_band(const YawModel& model, const ModelBounds& bounds,
                           const HeadingGains& gains, const DesignOptions& design,
                           EstimatorKind estimator, const LoopSetup& setup,
                           const StepPrediction& nominal) {
  StepBand b = band_of(nominal);
  if (!b.available) return b;
  b.from_intervals = true;
  const double inertia[2] = {bounds.inertia_lo, bounds.inertia_hi};
  const double drag[2] = {bounds.quadratic_drag_lo, bounds.quadratic_drag_hi};
  for (double i : inertia) {
    for (double k : drag) {
      YawModel plant = model;
      plant.inertia = i;
      plant.quadratic_drag = k;
      const StepPrediction p = predict_step_on(plant, model, gains, design, estimator, setup);
      if (!p.stable) {
        b.available = false;
        b.warning = "unstable with I_r " + fixed(i, 1) + ", k_rr " + fixed(k, 1) +
                    " (inside the 95 % intervals): " + p.warning;
        return b;
      }
      b.overshoot_lo = std::min(b.overshoot_lo, p.metrics.overshoot);
      b.overshoot_hi = std::max(b.overshoot_hi, p.metrics.overshoot);
      b.first_max_ratio_lo = std::min(b.first_max_ratio_lo, p.first_max_ratio);
      b.first_max_ratio_hi = std::max(b.first_max_ratio_hi, p.first_max_ratio);
      b.rise_ratio_lo = std::min(b.rise_ratio_lo, p.rise_ratio);
      b.rise_ratio_hi = std::max(b.rise_ratio_hi, p.rise_ratio);
    }
  }
  return b;
}

}  // namespace helmtune
