// helmtune-sim: the whole method on the simulated vessel, in the terminal. Holds a heading,
// runs the self-oscillation experiment, shows the identified model and the proposed gains,
// approves them, and steps the heading on the new gains with each estimator.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "helmtune/analysis.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/trial.hpp"

namespace {

using helmtune::deg_to_rad;
using helmtune::rad_to_deg;

struct StepFigures {
  helmtune::StepMetrics metrics;
  double rudder_mean_abs_rate_dps = 0.0;
};

StepFigures heading_step(helmtune::SimulatedTrial& trial, double step_deg, double duration_s) {
  auto& ap = trial.autopilot();
  const double from = ap.telemetry().reference_rad;
  const double to = from + deg_to_rad(step_deg);
  trial.clear_record();
  trial.set_recording(true);
  ap.set_heading(to);
  trial.run_for(duration_s);
  trial.set_recording(false);
  std::vector<double> t, y, rudder;
  const double t0 = trial.record().front().t_s;
  const double psi0 = trial.record().front().true_heading_rad;
  for (const auto& s : trial.record()) {
    t.push_back(s.t_s - t0);
    // Heading relative to the start, unwrapped; the step is `step_deg` away.
    y.push_back(helmtune::wrap_pi(from - psi0) + s.true_heading_rad - psi0);
    rudder.push_back(s.rudder_cmd_rad);
  }
  StepFigures f;
  f.metrics = helmtune::step_metrics(t, y, helmtune::wrap_pi(from - psi0),
                                     helmtune::wrap_pi(from - psi0) + deg_to_rad(step_deg));
  f.rudder_mean_abs_rate_dps = rad_to_deg(helmtune::rudder_activity(t, rudder).mean_abs_rate);
  return f;
}

void print_events(helmtune::Autopilot& ap) {
  for (const auto& e : ap.take_events()) std::printf("  [%7.1f s] %s\n", e.time_s, e.text.c_str());
}

int usage(const char* argv0) {
  std::fprintf(stderr, "usage: %s [--seed N] [--relay DEG] [--hysteresis DEG]\n", argv0);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  helmtune::VesselSimConfig vessel = helmtune::charlie_vessel();
  helmtune::AutopilotConfig config = helmtune::charlie_autopilot();
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    char* end = nullptr;
    if (std::strcmp(argv[i], "--seed") == 0 && has_value) {
      vessel.seed = std::strtoull(argv[++i], &end, 10);
    } else if (std::strcmp(argv[i], "--relay") == 0 && has_value) {
      config.experiment.relay_rudder_rad = deg_to_rad(std::strtod(argv[++i], &end));
    } else if (std::strcmp(argv[i], "--hysteresis") == 0 && has_value) {
      config.experiment.hysteresis_rad = deg_to_rad(std::strtod(argv[++i], &end));
    } else {
      return usage(argv[0]);
    }
    if (end == nullptr || *end != '\0') return usage(argv[0]);
  }

  try {
    helmtune::SimulatedTrial trial(vessel, config);
    auto& ap = trial.autopilot();
    std::printf("helmtune simulated trial (Charlie-like vessel: I_r=%.1f, k_rr=%.1f, bias %.0f%% "
                "of relay torque, seed %llu)\n",
                vessel.truth.inertia, vessel.truth.quadratic_drag,
                100.0 * vessel.truth.bias_torque /
                    (vessel.propeller_n2 * config.experiment.relay_rudder_rad),
                static_cast<unsigned long long>(vessel.seed));

    trial.run_for(1.0);
    ap.set_heading(deg_to_rad(90.0));
    trial.run_for(30.0);
    print_events(ap);
    std::printf("holding 90 deg on the initial gains: heading %.1f deg\n",
                rad_to_deg(ap.telemetry().heading_rad));

    const std::string refused = ap.start_experiment(config.experiment);
    if (!refused.empty()) {
      std::fprintf(stderr, "experiment refused: %s\n", refused.c_str());
      return 1;
    }
    int last = -1;
    trial.run_until(
        [&] {
          const auto& p = ap.experiment_progress();
          if (ap.experiment_progressed() && p.half_periods != last) {
            last = p.half_periods;
            std::printf("  t=%6.1f s half-period %2d  window %d/%d  spreads: amplitude %4.1f%% "
                        "period %4.1f%% x_a* %4.1f%% (threshold %.0f%%)\n",
                        p.elapsed_s, p.half_periods, p.collected, p.required,
                        100 * p.spread_amplitude, 100 * p.spread_period,
                        100 * p.spread_hysteresis, 100 * p.threshold);
          }
          return ap.mode() != helmtune::Mode::kSelfOscillation;
        },
        config.experiment.monitor.time_limit_s + 10.0);
    print_events(ap);
    auto proposal = ap.take_proposal();
    if (!proposal) {
      std::fprintf(stderr, "no proposal: %s\n", ap.experiment_progress().reason.c_str());
      return 1;
    }
    const auto& m = proposal->measurement;
    const auto& id = proposal->identified;
    std::printf("measured: X_m=%.2f deg X_0=%.2f deg x_a*=%.2f deg T_H=%.2f s T_L=%.2f s\n",
                rad_to_deg(m.amplitude_rad), rad_to_deg(m.offset_rad),
                rad_to_deg(m.hysteresis_rad), m.time_high_s, m.time_low_s);
    std::printf("identified: I_r=%.1f (truth %.1f, %+.1f%%)  k_rr=%.1f (truth %.1f, %+.1f%%)  "
                "tau*=%.3f (truth %.3f)  k_r=%.1f\n",
                id.inertia, vessel.truth.inertia,
                100 * (id.inertia / vessel.truth.inertia - 1), id.quadratic_drag,
                vessel.truth.quadratic_drag,
                100 * (id.quadratic_drag / vessel.truth.quadratic_drag - 1), id.bias_torque,
                vessel.truth.bias_torque, id.linear_drag);
    const auto& g = proposal->gains;
    std::printf("proposed gains: K_I=%.2f K_P=%.2f K_D=%.2f |r| limit %.2f rad/s "
                "(predicted overshoot %.2f%%, first maximum %.1f s)\n",
                g.k_i, g.k_p, g.k_d, g.yaw_rate_limit_rps, 100 * proposal->predicted.overshoot,
                proposal->predicted.first_maximum_s);

    trial.run_for(20.0);
    std::printf("approving the proposal of experiment %u\n", proposal->experiment_id);
    const std::string apply_err = ap.apply_gains(g, id.model());
    if (!apply_err.empty()) {
      std::fprintf(stderr, "approval refused: %s\n", apply_err.c_str());
      return 1;
    }
    print_events(ap);
    for (auto kind : {helmtune::EstimatorKind::kEulerBackward, helmtune::EstimatorKind::kKalman}) {
      ap.set_estimator(kind);
      trial.run_for(20.0);
      const StepFigures f = heading_step(trial, 30.0, 80.0);
      std::printf("30 deg step, %s: overshoot %.2f%%, first maximum %.1f s, settling (2%%) "
                  "%.1f s, rudder activity %.2f deg/s\n",
                  helmtune::to_string(kind), 100 * f.metrics.overshoot,
                  f.metrics.first_maximum_s, f.metrics.settling_time_s,
                  f.rudder_mean_abs_rate_dps);
    }
    print_events(ap);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "helmtune-sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
