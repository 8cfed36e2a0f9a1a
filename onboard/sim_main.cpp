// helmtune-sim: the whole method on the simulated vessel, in the terminal. Holds a heading,
// runs the self-oscillation experiment, shows the identified model and the proposed gains,
// approves them, and steps the heading on the new gains with each estimator. With
// --config FILE the vessel is the one an agent config describes (its `propeller_n2_v`,
// `rudder`, `compass` and `simulation` sections) instead of the built-in Charlie.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "helmtune/analysis.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/refined_identification.hpp"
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
  std::fprintf(stderr, "usage: %s [--config FILE] [--seed N] [--relay DEG] [--hysteresis DEG]\n",
               argv0);
  return 2;
}

// The few keys of an agent config that describe the simulated boat. Each is checked here,
// with its dotted path in the message; the rest of the file belongs to the agent.
class ConfigReader {
 public:
  ConfigReader(const std::string& path) : path_(path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("config " + path + ": cannot be opened");
    try {
      root_ = nlohmann::json::parse(in);
    } catch (const nlohmann::json::parse_error& e) {
      throw std::runtime_error("config " + path + ": not valid JSON: " + e.what());
    }
  }

  // A number at a dotted path; `fallback` when absent and not required.
  double number(const std::string& dotted, bool required, double fallback = 0.0) const {
    const nlohmann::json* node = &root_;
    std::size_t from = 0;
    while (true) {
      const std::size_t dot = dotted.find('.', from);
      const std::string key = dotted.substr(from, dot == std::string::npos ? dot : dot - from);
      if (!node->is_object() || !node->contains(key)) {
        if (!required) return fallback;
        throw std::runtime_error("config " + path_ + ": missing key " + dotted);
      }
      node = &(*node)[key];
      if (dot == std::string::npos) break;
      from = dot + 1;
    }
    if (!node->is_number()) {
      throw std::runtime_error("config " + path_ + ": " + dotted + " must be a number, got " +
                               node->dump());
    }
    return node->get<double>();
  }
  // The same, required to lie in [lo, hi] (lo excluded when `lo_open`).
  double number_in(const std::string& dotted, bool required, double fallback, double lo, double hi,
                   bool lo_open = false) const {
    const double v = number(dotted, required, fallback);
    if (!(lo_open ? v > lo : v >= lo) || !(v <= hi)) {
      std::ostringstream msg;
      msg << "config " << path_ << ": " << dotted << " must be in " << (lo_open ? "(" : "[") << lo
          << ", " << hi << "], got " << v;
      throw std::runtime_error(msg.str());
    }
    return v;
  }
  bool has(const std::string& key) const { return root_.contains(key); }

 private:
  std::string path_;
  nlohmann::json root_;
};

void load_config(const std::string& path, helmtune::VesselSimConfig& v,
                 helmtune::AutopilotConfig& a) {
  const ConfigReader c(path);
  constexpr double kBig = 1e12;
  v.propeller_n2 = c.number_in("propeller_n2_v", true, 0.0, 0.0, kBig, true);
  v.rudder.max_rad = deg_to_rad(c.number_in("rudder.max_deg", true, 0.0, 0.0, 89.0, true));
  v.rudder.rate_rps = deg_to_rad(c.number_in("rudder.rate_deg_s", true, 0.0, 0.0, kBig, true));
  v.compass.rate_hz = c.number_in("compass.rate_hz", true, 0.0, 0.0, 100.0, true);
  v.compass.noise_std_rad = deg_to_rad(c.number_in("compass.noise_std_deg", true, 0.0, 0.0, 90.0));
  v.compass.quantisation_rad =
      deg_to_rad(c.number_in("compass.quantisation_deg", true, 0.0, 0.0, 90.0));
  v.compass.delay_s = c.number_in("compass.delay_s", false, 0.0, 0.0, 5.0);
  v.truth.inertia = c.number_in("simulation.truth.inertia_v_rad_s2", true, 0.0, 0.0, kBig, true);
  v.truth.quadratic_drag =
      c.number_in("simulation.truth.quadratic_drag_v_rad_s2", true, 0.0, 0.0, kBig);
  v.truth.linear_drag = c.number_in("simulation.truth.linear_drag_v_rad_s", false, 0.0, 0.0, kBig);
  v.truth.bias_torque = c.number("simulation.truth.bias_torque_v_rad", false, 0.0);
  v.wave.torque_std = c.number_in("simulation.wave.torque_std_v_rad", false, 0.0, 0.0, kBig);
  v.wave.correlation_time_s =
      c.number_in("simulation.wave.correlation_time_s", false, 2.0, 0.0, kBig, true);
  v.integration_step_s = c.number("simulation.integration_step_s", false, v.integration_step_s);
  v.initial_heading_rad = deg_to_rad(c.number("simulation.initial_heading_deg", false, 0.0));
  v.initial_yaw_rate_rps = deg_to_rad(c.number("simulation.initial_yaw_rate_deg_s", false, 0.0));
  const double seed = c.number("simulation.seed", false, static_cast<double>(v.seed));
  if (!(seed >= 0.0 && seed == std::floor(seed))) {
    throw std::runtime_error("config " + path + ": simulation.seed must be a whole number >= 0");
  }
  v.seed = static_cast<std::uint64_t>(seed);
  try {
    v.validate();
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("config " + path + ": " + e.what());
  }
  a.propeller_n2 = v.propeller_n2;
  a.rudder_max_rad = v.rudder.max_rad;
  a.rudder_rate_rps = v.rudder.rate_rps;
  a.compass_delay_s = v.compass.delay_s;
  a.compass_rate_hz = v.compass.rate_hz;  // the expected oscillation (refusals, no-switch check)
  a.compass_noise_std_rad = std::max(v.compass.noise_std_rad, deg_to_rad(0.05));
  a.experiment.relay_rudder_rad = deg_to_rad(
      c.number("experiment.relay_deg", false, rad_to_deg(a.experiment.relay_rudder_rad)));
  a.experiment.hysteresis_rad = deg_to_rad(
      c.number("experiment.hysteresis_deg", false, rad_to_deg(a.experiment.hysteresis_rad)));
  if (c.has("prior_model")) {
    a.prior_model.inertia = c.number("prior_model.inertia_v_rad_s2", true);
    a.prior_model.quadratic_drag = c.number("prior_model.quadratic_drag_v_rad_s2", true);
    a.prior_model.linear_drag = c.number("prior_model.linear_drag_v_rad_s", false, 0.0);
    a.prior_model.bias_torque = c.number("prior_model.bias_torque_v_rad", false, 0.0);
    const auto gains = helmtune::design_gains(a.prior_model, a.design);
    if (!gains.ok()) throw std::runtime_error("config " + path + ": prior_model: " + gains.error());
    a.initial_gains = *gains;
  }
  try {
    a.validate();
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error("config " + path + ": " + e.what());
  }
}

void print_report(const helmtune::IdentificationReport& r, const helmtune::YawModel& truth,
                  double relay_torque) {
  auto pct = [](double est, double ref) { return ref != 0.0 ? 100.0 * (est / ref - 1.0) : 0.0; };
  auto line = [&](const char* name, double i, double k, double kr, double tau) {
    std::printf(
        "  %-13s I_r=%7.1f (%+6.1f%%)  k_rr=%7.1f (%+6.1f%%)  k_r=%6.1f  tau*=%6.3f "
        "(%+.2f%% of C)\n",
        name, i, pct(i, truth.inertia), k, pct(k, truth.quadratic_drag), kr, tau,
        100.0 * (tau - truth.bias_torque) / relay_torque);
  };
  std::printf("identification of the recorded experiment (errors against the simulated truth):\n");
  if (r.paper.ok()) {
    line("DF paper", r.paper->inertia, r.paper->quadratic_drag, 0.0, r.paper->bias_torque);
  }
  if (r.corrected.ok()) {
    const auto& p = r.corrected->parameters;
    line("DF corrected", p.inertia, p.quadratic_drag, 0.0, p.bias_torque);
  } else {
    std::printf("  DF corrected: %s\n", r.corrected.error().c_str());
  }
  if (!r.refined.ok()) {
    std::printf("  refined: %s\n", r.refined.error().c_str());
    return;
  }
  const helmtune::RefinedFit& f = *r.refined;
  const helmtune::YawModel m = f.model();
  line("refined", m.inertia, m.quadratic_drag, m.linear_drag, m.bias_torque);
  std::printf(
      "  refined 95%%: I_r [%.1f, %.1f]  k_rr [%.1f, %.1f]  tau* [%.3f, %.3f]; k_r %s "
      "(tested: [%.1f, %.1f], SSR -%.1f%%)\n",
      f.inertia.lower95, f.inertia.upper95, f.quadratic_drag.lower95, f.quadratic_drag.upper95,
      f.bias_torque.lower95, f.bias_torque.upper95, f.linear_drag_included ? "kept" : "left out",
      f.linear_drag.lower95, f.linear_drag.upper95, 100.0 * f.linear_drag_ssr_drop);
  std::printf(
      "  fit: %d samples, rms %.2f deg, NRMSE %.3f, Ljung-Box Q %.0f (5%% limit %.0f), "
      "%d iterations%s%s\n",
      f.quality.samples, rad_to_deg(f.quality.rms_residual_rad), f.quality.nrmse,
      f.quality.ljung_box_q, f.quality.ljung_box_critical, f.iterations, f.poor ? "; POOR: " : "",
      f.poor ? f.warning.c_str() : "");
}

}  // namespace

int main(int argc, char** argv) {
  helmtune::VesselSimConfig vessel = helmtune::charlie_vessel();
  helmtune::AutopilotConfig config = helmtune::charlie_autopilot();
  // The config first, so that the other options override it whatever their order.
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--config") == 0) {
      try {
        load_config(argv[i + 1], vessel, config);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "helmtune-sim: %s\n", e.what());
        return 2;
      }
    }
  }
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    char* end = nullptr;
    if (std::strcmp(argv[i], "--config") == 0 && has_value) {
      ++i;
      continue;
    } else if (std::strcmp(argv[i], "--seed") == 0 && has_value) {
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
    std::printf(
        "helmtune simulated trial (vessel: I_r=%.1f, k_rr=%.1f, k_r=%.1f, bias %.0f%% "
        "of relay torque, servo %.0f deg/s, compass %.1f Hz delay %.2f s, seed %llu)\n",
        vessel.truth.inertia, vessel.truth.quadratic_drag, vessel.truth.linear_drag,
        100.0 * vessel.truth.bias_torque /
            (vessel.propeller_n2 * config.experiment.relay_rudder_rad),
        rad_to_deg(vessel.rudder.rate_rps), vessel.compass.rate_hz, vessel.compass.delay_s,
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
            std::printf(
                "  t=%6.1f s half-period %2d  window %d/%d  spreads: amplitude %4.1f%% "
                "period %4.1f%% x_a* %4.1f%% (threshold %.0f%%)\n",
                p.elapsed_s, p.half_periods, p.collected, p.required, 100 * p.spread_amplitude,
                100 * p.spread_period, 100 * p.spread_hysteresis, 100 * p.threshold);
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
                rad_to_deg(m.amplitude_rad), rad_to_deg(m.offset_rad), rad_to_deg(m.hysteresis_rad),
                m.time_high_s, m.time_low_s);
    std::printf(
        "identified: I_r=%.1f (truth %.1f, %+.1f%%)  k_rr=%.1f (truth %.1f, %+.1f%%)  "
        "tau*=%.3f (truth %.3f)  k_r=%.1f\n",
        id.inertia, vessel.truth.inertia, 100 * (id.inertia / vessel.truth.inertia - 1),
        id.quadratic_drag, vessel.truth.quadratic_drag,
        100 * (id.quadratic_drag / vessel.truth.quadratic_drag - 1), id.bias_torque,
        vessel.truth.bias_torque, id.linear_drag);
    print_report(helmtune::identify_experiment(m, ap.experiment_record()), vessel.truth,
                 m.relay_torque);
    const auto& g = proposal->gains;
    std::printf(
        "proposed gains: K_I=%.2f K_P=%.2f K_D=%.2f |r| limit %.2f rad/s "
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
      std::printf(
          "30 deg step, %s: overshoot %.2f%%, first maximum %.1f s, settling (2%%) "
          "%.1f s, rudder activity %.2f deg/s\n",
          helmtune::to_string(kind), 100 * f.metrics.overshoot, f.metrics.first_maximum_s,
          f.metrics.settling_time_s, f.rudder_mean_abs_rate_dps);
    }
    print_events(ap);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "helmtune-sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
