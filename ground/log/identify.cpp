#include "identify.hpp"
#include <algorithm>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "helmtune/angles.hpp"

namespace helmtune::log {
namespace {

std::string g(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

}  // namespace

DesignOptions read_design_options(const std::filesystem::path& config) {
  const std::string where = "config " + config.string() + ": ";
  std::ifstream in(config);
  if (!in) throw std::runtime_error(where + "cannot be opened");
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(where + "not valid JSON: " + e.what());
  }
  if (!root.is_object() || !root.contains("design") || !root.at("design").is_object()) {
    throw std::runtime_error(where + "no \"design\" section");
  }
  const nlohmann::json& design = root.at("design");
  for (const auto& [key, value] : design.items()) {
    if (key != "omega_rad_s" && key != "inertia_margin" && key != "drag_margin") {
      throw std::runtime_error(where + "unknown key design." + key +
                               " (expected omega_rad_s, inertia_margin, drag_margin)");
    }
  }
  // The agent's ranges (onboard/agent/src/config.cpp): eq. (12) has a positive limit only
  // while (1 - inertia_margin) a2 a1 / a3 > 1 for the unit Bessel model.
  const DesiredModel unit = DesiredModel::bessel3(1.0);
  const double max_inertia_margin = 1.0 - 1.0 / (unit.a2 / unit.a3 * unit.a1);
  auto number = [&](const char* key, double lo, bool lo_closed, double hi) {
    if (!design.contains(key)) throw std::runtime_error(where + "missing key design." + key);
    const nlohmann::json& v = design.at(key);
    if (!v.is_number()) {
      throw std::runtime_error(where + "design." + key + " must be a number, got " + v.dump());
    }
    const double x = v.get<double>();
    if (!((lo_closed ? x >= lo : x > lo) && x < hi)) {
      throw std::runtime_error(where + "design." + key + " must be in " + (lo_closed ? "[" : "(") +
                               g(lo) + ", " + g(hi) + "), got " + g(x, 6));
    }
    return x;
  };
  DesignOptions o;
  o.omega_rps = number("omega_rad_s", 0.0, false, 10.0);
  o.inertia_margin = number("inertia_margin", 0.0, true, max_inertia_margin);
  o.drag_margin = number("drag_margin", 0.0, false, 1.0);
  return o;
}

std::optional<LoopSetup> recorded_loop(const RecordedExperiment& e) {
  auto median_step = [](std::vector<double> t) {
    std::vector<double> dt;
    for (std::size_t i = 1; i < t.size(); ++i) dt.push_back(t[i] - t[i - 1]);
    if (dt.empty()) return 0.0;
    std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
    return dt[dt.size() / 2];
  };
  std::vector<double> steps, compass;
  for (const auto& s : e.steps) steps.push_back(s.t_s);
  for (const auto& c : e.compass) compass.push_back(c.stamp_s);
  const double period = median_step(steps), compass_dt = median_step(compass);
  if (!(period > 0.0 && compass_dt > 0.0) || e.steps.empty()) return std::nullopt;
  LoopSetup l;
  l.propeller_n2 = e.steps.back().propeller_n2;
  l.actuator = e.actuator;
  l.compass_rate_hz = 1.0 / compass_dt;
  l.control_period_s = period;
  try {
    l.validate();
  } catch (const std::invalid_argument&) {
    return std::nullopt;
  }
  return l;
}

IdentificationReport identify_recorded(const RecordedExperiment& e,
                                       std::vector<std::string>* warnings, const FitOptions& fit) {
  const ExperimentRecord record = to_record(e, warnings);
  IdentificationReport r = identify_experiment(e.measurement, record, fit);
  if (!e.measurement_valid) {
    r.paper =
        Error{"the monitor's window did not converge (" + (e.reason.empty() ? e.phase : e.reason) +
              "): no measurement for the describing function"};
  }
  return r;
}

bool DeskIdentification::identified() const {
  for (const IdentificationMethod m : methods) {
    if (method_model(report, m).ok()) return true;
  }
  return false;
}

DeskIdentification identify_file(const std::filesystem::path& file, const DeskOptions& options) {
  DeskIdentification d;
  d.methods = options.methods;
  if (d.methods.empty()) throw std::runtime_error("no identification method chosen");
  if (!options.config.empty()) d.design = read_design_options(options.config);
  if (options.omega_rps) {
    if (!(std::isfinite(*options.omega_rps) && *options.omega_rps > 0.0 &&
          *options.omega_rps < 10.0)) {
      throw std::runtime_error("--omega must be in (0, 10) rad/s, got " + g(*options.omega_rps, 6));
    }
    d.design.omega_rps = *options.omega_rps;
  }
  LoadedExperiment loaded = load_experiment(file, options.experiment);
  d.experiment = std::move(loaded.experiment);
  d.warnings = std::move(loaded.warnings);
  d.note = std::move(loaded.note);
  d.report = identify_recorded(d.experiment, &d.warnings);
  d.loop = recorded_loop(d.experiment);
  d.gains = design_from(d.report, d.methods, d.design, d.loop);
  return d;
}

std::string describe(const RecordedExperiment& e) {
  std::ostringstream out;
  out << "experiment " << e.experiment_id << " of " << (e.vehicle_id.empty() ? "?" : e.vehicle_id)
      << " (" << e.phase << (e.reason.empty() ? "" : ": " + e.reason) << "): " << e.steps.size()
      << " control steps, " << e.compass.size() << " compass samples";
  if (!e.steps.empty()) {
    out << " over " << g(e.steps.back().t_s - e.steps.front().t_s) << " s";
  }
  out << "\n  servo " << g(rad_to_deg(e.actuator.rudder_max_rad)) << " deg at "
      << g(rad_to_deg(e.actuator.rudder_rate_rps)) << " deg/s, compass delay "
      << g(e.actuator.compass_delay_s) << " s, n^2 " << g(e.propeller_n2) << " V, relay "
      << g(rad_to_deg(e.relay_rudder_rad)) << " deg, hysteresis "
      << g(rad_to_deg(e.relay_hysteresis_rad)) << " deg, reference "
      << g(rad_to_deg(e.reference_rad)) << " deg\n";
  if (e.measurement_valid) {
    const OscillationMeasurement& m = e.measurement;
    out << "  measured: X_m " << g(rad_to_deg(m.amplitude_rad)) << " deg, X_0 "
        << g(rad_to_deg(m.offset_rad)) << " deg, x_a* " << g(rad_to_deg(m.hysteresis_rad))
        << " deg, T_H " << g(m.time_high_s) << " s, T_L " << g(m.time_low_s) << " s, C "
        << g(m.relay_torque) << " V rad\n";
  } else {
    out << "  measured: the monitor's window did not converge\n";
  }
  return out.str();
}

void print_identification(const DeskIdentification& d, std::ostream& out) {
  if (!d.note.empty()) out << d.note << "\n";
  out << describe(d.experiment) << "\n";
  out << format_identification(d.report, d.methods, d.gains, d.design, d.loop);
  for (const std::string& w : d.warnings) out << "warning: " << w << "\n";
}

}  // namespace helmtune::log
