// helmtune-study: Monte Carlo study of the three identification methods (the paper's DF,
// the DF corrected for the applied torque and compass delay, the refined output-error fit)
// over seeded simulated experiments on several vessels. For each vessel and method: mean
// bias and standard deviation of I_r, k_rr and tau*, 95 % interval coverage (refined fit),
// and the time to convergence in oscillation periods. Then, for each method (and the true
// model), the 30 deg step on the true, noisy vessel with the gains proposed from that model,
// both eqs. (8)-(10) at the target and design_for_loop() (KF), against G_m: the predicted
// and the measured first-max ratio, overshoot and rise time, and the figures of the mean
// response over the seeds (the noise averaged out). See docs/identification.md.
//
// With --validation: per method, the validation step as the agent measures and judges it
// (validation.hpp: the compass smoothed, the band over the model's intervals plus the
// tolerances): how often gains proposed from each model are judged inside their band.
//
//   helmtune-study [--seeds N] [--vessel NAME] [--list] [--no-steps] [--validation]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "helmtune/analysis.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/prediction.hpp"
#include "helmtune/refined_identification.hpp"
#include "helmtune/trial.hpp"
#include "helmtune/tuning.hpp"
#include "helmtune/validation.hpp"

namespace {

using helmtune::deg_to_rad;

struct Vessel {
  std::string name;
  std::string description;
  std::function<void(helmtune::VesselSimConfig&, helmtune::AutopilotConfig&)> modify;
};

std::vector<Vessel> vessels() {
  using V = helmtune::VesselSimConfig;
  using A = helmtune::AutopilotConfig;
  return {
      {"charlie", "shipped config: 40 deg/s servo, 2 Hz compass 0.5 deg, waves 0.3", [](V&, A&) {}},
      {"ideal", "1000 deg/s servo, 10 Hz compass 0.2 deg, calm",
       [](V& v, A&) {
         v.rudder.rate_rps = deg_to_rad(1000.0);
         v.compass.rate_hz = 10.0;
         v.compass.noise_std_rad = deg_to_rad(0.2);
         v.wave.torque_std = 0.0;
       }},
      {"slow-servo", "20 deg/s servo, otherwise shipped",
       [](V& v, A&) { v.rudder.rate_rps = deg_to_rad(20.0); }},
      {"delay", "0.5 s compass delay, otherwise shipped",
       [](V& v, A&) { v.compass.delay_s = 0.5; }},
      {"coarse-compass", "1 Hz compass, 1 deg noise, otherwise shipped",
       [](V& v, A&) {
         v.compass.rate_hz = 1.0;
         v.compass.noise_std_rad = deg_to_rad(1.0);
       }},
      {"small", "I_r 80, k_rr 300, 10 Hz compass, 60 deg/s servo, relay 15 deg",
       [](V& v, A& a) {
         v.truth.inertia = 80.0;
         v.truth.quadratic_drag = 300.0;
         v.truth.bias_torque = 0.05 * 36.0 * deg_to_rad(15.0);
         v.compass.rate_hz = 10.0;
         v.rudder.rate_rps = deg_to_rad(60.0);
         a.experiment.relay_rudder_rad = deg_to_rad(15.0);
       }},
      {"large", "I_r 1200, k_rr 4000, 2 Hz compass, 20 deg/s servo",
       [](V& v, A&) {
         v.truth.inertia = 1200.0;
         v.truth.quadratic_drag = 4000.0;
         v.rudder.rate_rps = deg_to_rad(20.0);
       }},
      {"linear-drag", "k_r 100, k_rr 500 (drag split at one amplitude is weak)",
       [](V& v, A&) {
         v.truth.linear_drag = 100.0;
         v.truth.quadratic_drag = 500.0;
       }},
      {"negative-bias", "bias -10 % of the relay torque",
       [](V& v, A&) { v.truth.bias_torque = -0.10 * 36.0 * deg_to_rad(25.0); }},
      {"rough", "waves 1.0 V rad, 5 Hz compass 0.5 deg, 0.2 s delay",
       [](V& v, A&) {
         v.wave.torque_std = 1.0;
         v.compass.rate_hz = 5.0;
         v.compass.delay_s = 0.2;
       }},
  };
}

struct Stats {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  double mean() const {
    double s = 0.0;
    for (double x : v) s += x;
    return v.empty() ? NAN : s / static_cast<double>(v.size());
  }
  double sd() const {
    if (v.size() < 2) return NAN;
    const double m = mean();
    double s = 0.0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / static_cast<double>(v.size() - 1));
  }
  double median() const {
    if (v.empty()) return NAN;
    std::vector<double> w = v;
    std::sort(w.begin(), w.end());
    return w[w.size() / 2];
  }
};

struct MethodStats {
  Stats inertia, drag, bias, periods;  // relative errors; bias in fractions of C
  Stats drag_at;                       // relative error of k_r + (8 / 3 pi) k_rr R
  int cover_i = 0, cover_k = 0, cover_tau = 0, n = 0, poor = 0, kr = 0;
};

struct Experiment {
  helmtune::OscillationMeasurement measurement;
  helmtune::ExperimentRecord record;
  double elapsed_s = 0.0;
};

bool run_experiment(const helmtune::VesselSimConfig& v, const helmtune::AutopilotConfig& a,
                    Experiment& out) {
  helmtune::SimulatedTrial trial(v, a);
  auto& ap = trial.autopilot();
  trial.run_for(1.0);
  ap.set_heading(deg_to_rad(90.0));
  trial.run_for(30.0);
  if (!ap.start_experiment(ap.config().experiment).empty()) return false;
  trial.run_until([&] { return ap.mode() != helmtune::Mode::kSelfOscillation; },
                  a.experiment.monitor.time_limit_s + 10.0);
  if (!ap.take_proposal()) return false;
  out.measurement = ap.experiment_measurement();
  out.record = ap.experiment_record();
  out.elapsed_s = ap.experiment_progress().elapsed_s;
  return true;
}

// Periods of the record the refined fit needs: the fewest whole periods from the start after
// which both I_r and k_rr have 95 % half-intervals within 5 % and stay within 5 % of the
// fit on the whole record.
double refined_periods(const Experiment& e, const helmtune::RefinedFit& full,
                       const helmtune::YawModel& start, double period_s) {
  const double t0 = e.record.start_s();
  const double length = e.record.steps().back().t_s - t0;
  for (int k = 1; k * period_s < length + period_s; ++k) {
    helmtune::FitOptions o;
    o.end_s = t0 + k * period_s;
    const auto f = helmtune::fit_yaw_model(e.record, start, o);
    if (!f.ok()) continue;
    const bool tight =
        f->inertia.upper95 - f->inertia.value <= 0.05 * f->inertia.value &&
        f->quadratic_drag.upper95 - f->quadratic_drag.value <= 0.05 * f->quadratic_drag.value;
    const bool close =
        std::abs(f->inertia.value / full.inertia.value - 1.0) <= 0.05 &&
        std::abs(f->quadratic_drag.value / std::max(full.quadratic_drag.value, 1e-9) - 1.0) <= 0.05;
    if (tight && close) return std::min(static_cast<double>(k), length / period_s);
  }
  return length / period_s;
}

// The step figures of one design on the true vessel, over the seeds.
struct StepStats {
  Stats omega_ratio, predicted_ratio, predicted_overshoot, ratio, overshoot;
  Stats predicted_rise, rise;  // 10-90 % rise time / G_m's
  int n = 0, failed = 0, in_spec = 0;
  std::string error;               // the first design error
  std::vector<double> t_s, sum_y;  // for the mean response over the seeds
};

// The 30 deg step on the true (noisy) vessel with `gains` applied and the KF on `model`,
// as after an approval: hold 90 deg for 40 s, step, 90 s of the true heading through a 2 s
// centred moving average (the 2 Hz jitter is not the manoeuvre).
struct TrueStep {
  std::vector<double> t_s, y;  // y: the true heading from the old reference, unwrapped
  helmtune::StepMetrics metrics;
};

// The vessel holding 90 deg for 40 s on `gains`, the KF on `model`: as after an approval.
std::unique_ptr<helmtune::SimulatedTrial> holding_trial(const helmtune::VesselSimConfig& v,
                                                        helmtune::AutopilotConfig a,
                                                        const helmtune::YawModel& model,
                                                        const helmtune::HeadingGains& gains) {
  a.prior_model = model;
  a.initial_gains = gains;
  a.estimator = helmtune::EstimatorKind::kKalman;
  auto trial = std::make_unique<helmtune::SimulatedTrial>(v, a);
  trial->run_for(1.0);
  trial->autopilot().set_heading(deg_to_rad(90.0));
  trial->run_for(40.0);
  return trial;
}

TrueStep true_step(const helmtune::VesselSimConfig& v, const helmtune::AutopilotConfig& a,
                   const helmtune::YawModel& model, const helmtune::HeadingGains& gains) {
  const std::unique_ptr<helmtune::SimulatedTrial> held = holding_trial(v, a, model, gains);
  helmtune::SimulatedTrial& trial = *held;
  auto& ap = trial.autopilot();
  const double from = ap.telemetry().reference_rad;
  trial.set_recording(true);
  ap.set_heading(from + deg_to_rad(30.0));
  trial.run_for(90.0);
  TrueStep out;
  const helmtune::TrialSample& first = trial.record().front();
  const double offset =
      helmtune::heading_error(first.true_heading_rad, from) - first.true_heading_rad;
  for (const helmtune::TrialSample& s : trial.record()) {
    out.t_s.push_back(s.t_s - first.t_s);
    out.y.push_back(s.true_heading_rad + offset);
  }
  out.metrics = helmtune::step_metrics(out.t_s, helmtune::centred_moving_average(out.y, 17), 0.0,
                                       deg_to_rad(30.0));
  return out;
}

// Designs from `model` (eqs. 8-10 at the target, or design_for_loop), predicts, and measures
// the step on the true vessel. `design` caches the design of a model that does not change.
void add_step(StepStats& st, bool for_loop, const helmtune::YawModel& model,
              const helmtune::VesselSimConfig& v, const helmtune::AutopilotConfig& a,
              const helmtune::LoopSetup& setup, const helmtune::StepMetrics& gm,
              std::optional<helmtune::Result<helmtune::LoopDesign>>* design = nullptr) {
  helmtune::HeadingGains gains;
  helmtune::StepPrediction predicted;
  double omega = a.design.omega_rps;
  if (for_loop) {
    std::optional<helmtune::Result<helmtune::LoopDesign>> local;
    auto& d = design ? *design : local;
    if (!d) d = helmtune::design_for_loop(model, a.design, setup);
    if (!d->ok()) {
      ++st.failed;
      if (st.error.empty()) st.error = d->error();
      return;
    }
    gains = (*d)->gains;
    predicted = (*d)->kf;
    omega = (*d)->design_omega_rps;
  } else {
    const auto g = helmtune::design_gains(model, a.design);
    if (!g.ok()) {
      ++st.failed;
      if (st.error.empty()) st.error = g.error();
      return;
    }
    gains = *g;
    predicted =
        helmtune::predict_step(model, gains, a.design, helmtune::EstimatorKind::kKalman, setup);
  }
  const TrueStep step = true_step(v, a, model, gains);
  const helmtune::StepMetrics& m = step.metrics;
  const double ratio = m.first_maximum_s / gm.first_maximum_s;
  st.predicted_rise.add(predicted.metrics.rise_time_s / gm.rise_time_s);
  st.rise.add(m.rise_time_s / gm.rise_time_s);
  if (st.sum_y.empty()) {
    st.t_s = step.t_s;
    st.sum_y.assign(step.y.size(), 0.0);
  }
  for (std::size_t i = 0; i < st.sum_y.size() && i < step.y.size(); ++i) st.sum_y[i] += step.y[i];
  st.omega_ratio.add(omega / a.design.omega_rps);
  st.predicted_ratio.add(predicted.first_max_ratio);
  st.predicted_overshoot.add(predicted.metrics.overshoot);
  st.ratio.add(ratio);
  st.overshoot.add(m.overshoot);
  st.in_spec += std::abs(ratio - 1.0) <= 0.05 && m.overshoot <= 0.02;
  ++st.n;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

void print_step_row(const char* model, const char* design, const StepStats& s,
                    const helmtune::StepMetrics& gm) {
  // The mean response over the seeds: what is left of the step when the noise averages out.
  helmtune::StepMetrics mean;
  if (s.n > 0) {
    std::vector<double> y = s.sum_y;
    for (double& x : y) x /= s.n;
    mean = helmtune::step_metrics(s.t_s, y, 0.0, deg_to_rad(30.0));
  }
  std::printf(
      "| %-12s | %-13s | %3d | %3d | %5.3f | %5.3f | %5.2f | %5.3f | %5.3f | "
      "%5.3f .. %5.3f | %5.2f | %5.2f .. %5.2f | %5.3f | %3.0f | %5.3f | %5.2f |\n",
      model, design, s.n, s.failed, s.omega_ratio.median(), s.predicted_ratio.median(),
      100.0 * s.predicted_overshoot.median(), s.predicted_rise.median(), s.ratio.median(),
      quantile(s.ratio.v, 0.25), quantile(s.ratio.v, 0.75), 100.0 * s.overshoot.median(),
      100.0 * quantile(s.overshoot.v, 0.25), 100.0 * quantile(s.overshoot.v, 0.75), s.rise.median(),
      s.n ? 100.0 * s.in_spec / s.n : NAN, s.n ? mean.first_maximum_s / gm.first_maximum_s : NAN,
      s.n ? 100.0 * mean.overshoot : NAN);
}

void print_row(const char* method, const MethodStats& s, bool intervals) {
  auto pct = [](double x) { return 100.0 * x; };
  std::printf("| %-12s | %3d | %+6.1f | %5.1f | %+6.1f | %5.1f | %+6.1f | %5.1f | %+6.2f | %5.2f |",
              method, s.n, pct(s.inertia.mean()), pct(s.inertia.sd()), pct(s.drag.mean()),
              pct(s.drag.sd()), pct(s.drag_at.mean()), pct(s.drag_at.sd()), pct(s.bias.mean()),
              pct(s.bias.sd()));
  if (intervals && s.n > 0) {
    std::printf(" %3.0f / %3.0f / %3.0f | %3d | %3d |", 100.0 * s.cover_i / s.n,
                100.0 * s.cover_k / s.n, 100.0 * s.cover_tau / s.n, s.poor, s.kr);
  } else {
    std::printf("       -         |   - |   - |");
  }
  std::printf(" %4.1f |\n", s.periods.median());
}

// The validation step on the true vessel as the agent runs it: hold, step, the compass
// samples into a ValidationStep, judged against `predicted`.
helmtune::StepValidationResult validation_step(const helmtune::VesselSimConfig& v,
                                               const helmtune::AutopilotConfig& a,
                                               const helmtune::YawModel& model,
                                               const helmtune::CandidateDesign& design,
                                               const helmtune::StepMetrics& gm) {
  const std::unique_ptr<helmtune::SimulatedTrial> held = holding_trial(v, a, model, design.gains);
  helmtune::SimulatedTrial& trial = *held;
  auto& ap = trial.autopilot();
  helmtune::ValidationSetup s;
  s.start_s = trial.time_s();
  s.from_rad = ap.telemetry().reference_rad;
  s.step_rad = deg_to_rad(30.0);
  s.compass_delay_s = v.compass.delay_s;
  s.compass_rate_hz = v.compass.rate_hz;
  s.gm_first_maximum_s = gm.first_maximum_s;
  s.gm_rise_time_s = gm.rise_time_s;
  s.predicted = design.kalman;
  helmtune::ValidationStep step(s);
  step.add(trial.vessel().compass());
  ap.set_heading(s.from_rad + s.step_rad);
  while (!step.due(trial.time_s())) {
    trial.step();
    step.add(trial.vessel().compass());
  }
  return step.judge();
}

struct ValidationStats {
  Stats overshoot, first_max, rise;
  int n = 0, inside = 0, unmeasured = 0, out_overshoot = 0, out_first_max = 0, out_rise = 0;
  void add(const helmtune::StepValidationResult& r) {
    if (!r.measured) {
      ++unmeasured;
      return;
    }
    ++n;
    inside += r.inside;
    out_overshoot += !r.overshoot.inside;
    out_first_max += !r.first_max_ratio.inside;
    out_rise += !r.rise_ratio.inside;
    overshoot.add(r.overshoot.measured - r.overshoot.predicted);
    first_max.add(r.first_max_ratio.measured - r.first_max_ratio.predicted);
    rise.add(r.rise_ratio.measured - r.rise_ratio.predicted);
  }
};

void print_validation_row(const char* method, const ValidationStats& s) {
  auto pct = [&](int k) { return s.n ? 100.0 * k / s.n : NAN; };
  std::printf(
      "| %-12s | %3d | %3d | %5.1f | %5.1f | %5.1f | %5.1f | %+5.2f | %+5.2f .. %+5.2f "
      "| %+5.2f | %+5.2f |\n",
      method, s.n, s.unmeasured, pct(s.inside), pct(s.out_overshoot), pct(s.out_first_max),
      pct(s.out_rise), 100.0 * s.overshoot.median(), quantile(s.first_max.v, 0.05),
      quantile(s.first_max.v, 0.95), s.first_max.median(), s.rise.median());
}

int usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s [--seeds N] [--vessel NAME] [--list] [--no-steps] [--validation]\n",
               argv0);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 100;
  bool steps = true;
  bool validation = false;
  std::string only;
  const std::vector<Vessel> all = vessels();
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seeds") == 0 && i + 1 < argc) {
      char* end = nullptr;
      seeds = static_cast<int>(std::strtol(argv[++i], &end, 10));
      if (*end != '\0' || seeds < 1) return usage(argv[0]);
    } else if (std::strcmp(argv[i], "--vessel") == 0 && i + 1 < argc) {
      only = argv[++i];
    } else if (std::strcmp(argv[i], "--no-steps") == 0) {
      steps = false;
    } else if (std::strcmp(argv[i], "--validation") == 0) {
      validation = true;
    } else if (std::strcmp(argv[i], "--list") == 0) {
      for (const Vessel& v : all) std::printf("%-15s %s\n", v.name.c_str(), v.description.c_str());
      return 0;
    } else {
      return usage(argv[0]);
    }
  }
  if (!only.empty() &&
      std::none_of(all.begin(), all.end(), [&](const Vessel& v) { return v.name == only; })) {
    std::fprintf(stderr, "helmtune-study: no vessel named '%s' (--list shows them)\n",
                 only.c_str());
    return 2;
  }

  const auto t_start = std::chrono::steady_clock::now();
  std::printf(
      "helmtune-study: %d seeds per vessel. Errors relative to the truth in %%; tau* "
      "error in %% of the relay torque C.\n"
      "D(R): the drag k_r + (8/3pi) k_rr R at the oscillation's yaw-rate amplitude R.\n"
      "Coverage: %% of seeds whose 95 %% interval holds the truth (tau*: the "
      "configured bias). poor: fits flagged poor. k_r: fits that kept k_r. periods: "
      "median oscillation periods to convergence.\n\n",
      seeds);
  for (const Vessel& vessel : all) {
    if (!only.empty() && vessel.name != only) continue;
    helmtune::VesselSimConfig v = helmtune::charlie_vessel();
    helmtune::AutopilotConfig a = helmtune::charlie_autopilot();
    vessel.modify(v, a);
    a.rudder_rate_rps = v.rudder.rate_rps;
    a.compass_delay_s = v.compass.delay_s;
    const double c = v.propeller_n2 * a.experiment.relay_rudder_rad;
    MethodStats paper, corrected, refined;
    int failed = 0;
    // The step: the agent's KF tuned to the vessel's compass; the loop as configured.
    helmtune::AutopilotConfig a_step = a;
    a_step.compass_noise_std_rad = std::max(v.compass.noise_std_rad, deg_to_rad(0.1));
    const helmtune::LoopSetup setup = helmtune::loop_setup(a_step, v.compass.rate_hz, 0.125);
    const helmtune::StepMetrics gm =
        helmtune::model_step_response(helmtune::DesiredModel::bessel3(a.design.omega_rps)).metrics;
    // [model][0: eqs. (8)-(10), 1: design_for_loop]; model 3 is the truth.
    StepStats step_stats[4][2];
    ValidationStats validation_stats[3];
    helmtune::TuningSetup tuning_setup;
    tuning_setup.design = a.design;
    tuning_setup.loop = setup;
    std::optional<helmtune::Result<helmtune::LoopDesign>> truth_design;
    for (int s = 1; s <= seeds; ++s) {
      v.seed = static_cast<std::uint64_t>(s);
      Experiment e;
      if (!run_experiment(v, a, e)) {
        ++failed;
        continue;
      }
      const helmtune::IdentificationReport r =
          helmtune::identify_experiment(e.measurement, e.record);
      if (!r.paper.ok() || !r.corrected.ok() || !r.refined.ok()) {
        ++failed;
        continue;
      }
      const double period = r.paper->period_s;
      // The drag at the oscillation's yaw-rate amplitude R = omega X: what one relay
      // amplitude determines even when the split between k_r and k_rr is weak.
      const double rate = r.corrected->heading_amplitude_rad * r.corrected->parameters.omega_rps;
      auto drag_at = [&](double kr, double krr) {
        return kr + 8.0 / (3.0 * helmtune::kPi) * krr * rate;
      };
      const double true_drag_at = drag_at(v.truth.linear_drag, v.truth.quadratic_drag);
      auto add = [&](MethodStats& m, double i, double k, double tau, double kr = 0.0) {
        m.drag_at.add(drag_at(kr, k) / true_drag_at - 1.0);
        m.inertia.add(i / v.truth.inertia - 1.0);
        m.drag.add(k / v.truth.quadratic_drag - 1.0);
        m.bias.add((tau - v.truth.bias_torque) / c);
        ++m.n;
      };
      add(paper, r.paper->inertia, r.paper->quadratic_drag, r.paper->bias_torque);
      paper.periods.add(e.elapsed_s / period);
      const auto& cp = r.corrected->parameters;
      add(corrected, cp.inertia, cp.quadratic_drag, cp.bias_torque);
      corrected.periods.add(e.elapsed_s / period);
      const helmtune::RefinedFit& f = *r.refined;
      add(refined, f.inertia.value, f.quadratic_drag.value, f.bias_torque.value,
          f.model().linear_drag);
      refined.cover_i += f.inertia.covers(v.truth.inertia);
      refined.cover_k += f.quadratic_drag.covers(v.truth.quadratic_drag);
      refined.cover_tau += f.bias_torque.covers(v.truth.bias_torque);
      refined.poor += f.poor;
      refined.kr += f.linear_drag_included;
      refined.periods.add(refined_periods(e, f, cp.model(), period));
      if (validation) {
        const helmtune::ExperimentTuning t = helmtune::tune_experiment(
            static_cast<std::uint32_t>(s), e.measurement, e.record, tuning_setup);
        for (int k = 0; k < 3; ++k) {
          const auto m = static_cast<helmtune::ModelMethod>(k);
          if (!t.design(m).available) continue;
          validation_stats[k].add(
              validation_step(v, a_step, t.candidate(m).model(), t.design(m), gm));
        }
      }
      if (steps) {
        const helmtune::YawModel models[3] = {r.paper->model(), cp.model(), f.model()};
        for (int k = 0; k < 3; ++k) {
          for (int d = 0; d < 2; ++d) {
            add_step(step_stats[k][d], d == 1, models[k], v, a_step, setup, gm);
          }
        }
        for (int d = 0; d < 2; ++d) {
          add_step(step_stats[3][d], d == 1, v.truth, v, a_step, setup, gm,
                   d == 1 ? &truth_design : nullptr);
        }
      }
    }
    std::printf("### %s: %s (I_r %.0f, k_rr %.0f, k_r %.0f, tau* %+.1f%% of C)%s\n\n",
                vessel.name.c_str(), vessel.description.c_str(), v.truth.inertia,
                v.truth.quadratic_drag, v.truth.linear_drag, 100.0 * v.truth.bias_torque / c,
                failed ? (", " + std::to_string(failed) + " seeds failed").c_str() : "");
    std::printf(
        "| method       |   n | I bias |  I sd | k_rr bias | k_rr sd | D(R) bias | D(R) sd "
        "| tau bias | tau sd | cover I/k/tau %% | poor | k_r | periods |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    print_row("DF paper", paper, false);
    print_row("DF corrected", corrected, false);
    print_row("refined", refined, true);
    std::printf("\n");
    if (validation) {
      const helmtune::ValidationTolerance tol;
      std::printf(
          "Validation step (30 deg, KF, 60 s) with the gains proposed from each model, "
          "judged against its prediction: band over the 95 %% intervals (refined) plus "
          "tolerances overshoot +%.0f %%, first max +-%.2f, rise +-%.2f (ratios to "
          "G_m), compass smoothed over %.1f s. out: %% of steps outside by that figure; "
          "d: measured - predicted (median; first max 5-95 %%). The verdict is overshoot and "
          "rise; the first maximum is reported (out fm), not judged.\n\n",
          100.0 * tol.overshoot, tol.first_max_ratio, tol.rise_ratio, tol.smoothing_s);
      std::printf(
          "| model        |   n | n/m | inside %% | out os %% | out fm %% | out rise %% "
          "| d os %% | d fm 5..95 %% | d fm | d rise |\n");
      std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
      print_validation_row("DF paper", validation_stats[0]);
      print_validation_row("DF corrected", validation_stats[1]);
      print_validation_row("refined", validation_stats[2]);
      std::printf("\n");
    }
    if (steps) {
      std::printf(
          "30 deg step on the true vessel with the proposed gains (KF), against "
          "G_m(%.2f rad/s): first maximum %.1f s, overshoot %.2f %%, rise %.1f s\n\n",
          a.design.omega_rps, gm.first_maximum_s, 100.0 * gm.overshoot, gm.rise_time_s);
      std::printf(
          "| model        | design        |   n | err | w_d/w | pred fm | pred os %% "
          "| pred rise | fm | fm IQR | os %% | os IQR %% | rise | in spec %% | mean fm "
          "| mean os %% |\n");
      std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
      const char* names[4] = {"DF paper", "DF corrected", "refined", "truth"};
      for (int k = 0; k < 4; ++k) {
        print_step_row(names[k], "eqs. (8)-(10)", step_stats[k][0], gm);
        print_step_row(names[k], "for the loop", step_stats[k][1], gm);
      }
      for (int k = 0; k < 4; ++k) {
        for (int d = 0; d < 2; ++d) {
          if (!step_stats[k][d].error.empty()) {
            std::printf("\n%s, %s: %d designs failed, e.g.: %s\n", names[k],
                        d ? "for the loop" : "eqs. (8)-(10)", step_stats[k][d].failed,
                        step_stats[k][d].error.c_str());
          }
        }
      }
      std::printf("\n");
    }
    std::fflush(stdout);
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  std::printf("(%.0f s)\n", wall);
  return 0;
}
