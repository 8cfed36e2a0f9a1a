#include "helmtune/agent/config.hpp"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "helmtune/angles.hpp"

namespace helmtune::agent {
namespace {

using nlohmann::json;

std::string format_number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string join_path(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

// The allowed values of a number, with the text shown when a value is outside.
struct Interval {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  std::string text;

  bool contains(double v) const {
    if (!std::isfinite(v)) return false;
    if (lo_open ? !(v > lo) : !(v >= lo)) return false;
    if (hi_open ? !(v < hi) : !(v <= hi)) return false;
    return true;
  }
};

// "in (lo, hi]" and friends; `note` (e.g. "rudder.max_deg") explains a bound taken from
// another key.
Interval between(double lo, bool lo_open, double hi, bool hi_open, const std::string& note = {}) {
  Interval i{lo, hi, lo_open, hi_open, {}};
  i.text = std::string("in ") + (lo_open ? "(" : "[") + format_number(lo) + ", " +
           format_number(hi) + (hi_open ? ")" : "]");
  if (!note.empty()) i.text += " (" + note + ")";
  return i;
}
Interval open_closed(double lo, double hi, const std::string& note = {}) {
  return between(lo, true, hi, false, note);
}
Interval closed(double lo, double hi) { return between(lo, false, hi, false); }
Interval open(double lo, double hi, const std::string& note = {}) {
  return between(lo, true, hi, true, note);
}
Interval closed_open(double lo, double hi) { return between(lo, false, hi, true); }
Interval positive() {
  Interval i;
  i.lo = 0.0;
  i.lo_open = true;
  i.text = "> 0";
  return i;
}
Interval non_negative() {
  Interval i;
  i.lo = 0.0;
  i.text = ">= 0";
  return i;
}
Interval any_finite() {
  Interval i;
  i.text = "a finite number";
  return i;
}

// One JSON object of the file: checks its keys against the list it may hold and reads them
// with messages that name the full dotted key.
class Section {
 public:
  Section(const json& j, std::string path, const std::string* source,
          std::initializer_list<const char*> keys)
      : j_(j), path_(std::move(path)), source_(source), keys_(keys.begin(), keys.end()) {
    for (const auto& item : j_.items()) {
      if (keys_.count(item.key()) == 0) {
        std::string expected;
        for (const char* k : keys) expected += (expected.empty() ? "" : ", ") + std::string(k);
        throw ConfigError(*source_ + ": unknown key " + join_path(path_, item.key()) +
                          " (expected one of: " + expected + ")");
      }
    }
  }

  bool has(const char* key) const { return j_.contains(key); }

  Section section(const char* key, std::initializer_list<const char*> keys) const {
    const json& v = require(key);
    if (!v.is_object()) fail(key, "must be an object", v);
    return Section(v, join_path(path_, key), source_, keys);
  }

  double number(const char* key, const Interval& allowed) const {
    const json& v = require(key);
    if (!v.is_number()) fail(key, "must be a number", v);
    const double x = v.get<double>();
    if (!allowed.contains(x)) fail(key, "must be " + allowed.text, v);
    return x;
  }
  double number_or(const char* key, double fallback, const Interval& allowed) const {
    return has(key) ? number(key, allowed) : fallback;
  }

  std::int64_t integer(const char* key, std::int64_t lo, std::int64_t hi) const {
    const json& v = require(key);
    const std::string allowed =
        "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!v.is_number_integer()) fail(key, "must be " + allowed, v);
    if (v.is_number_unsigned()) {
      const auto u = v.get<std::uint64_t>();
      if (hi < 0 || u > static_cast<std::uint64_t>(hi)) fail(key, "must be " + allowed, v);
      return static_cast<std::int64_t>(u);
    }
    const auto x = v.get<std::int64_t>();
    if (x < lo || x > hi) fail(key, "must be " + allowed, v);
    return x;
  }
  std::int64_t integer_or(const char* key, std::int64_t fallback, std::int64_t lo,
                          std::int64_t hi) const {
    return has(key) ? integer(key, lo, hi) : fallback;
  }

  std::uint64_t unsigned_integer(const char* key) const {
    const json& v = require(key);
    if (!v.is_number_unsigned()) fail(key, "must be an integer in [0, 2^64)", v);
    return v.get<std::uint64_t>();
  }

  std::string string(const char* key) const {
    const json& v = require(key);
    if (!v.is_string()) fail(key, "must be a string", v);
    return v.get<std::string>();
  }
  std::string string_or(const char* key, const std::string& fallback) const {
    return has(key) ? string(key) : fallback;
  }

  bool boolean_or(const char* key, bool fallback) const {
    if (!has(key)) return fallback;
    const json& v = j_.at(key);
    if (!v.is_boolean()) fail(key, "must be true or false", v);
    return v.get<bool>();
  }

  [[noreturn]] void fail(const char* key, const std::string& what, const json& got) const {
    throw ConfigError(*source_ + ": " + join_path(path_, key) + " " + what + ", got " + got.dump());
  }

 private:
  const json& require(const char* key) const {
    if (keys_.count(key) == 0) throw std::logic_error(std::string("config: undeclared key ") + key);
    if (!j_.contains(key)) {
      throw ConfigError(*source_ + ": missing required key " + join_path(path_, key));
    }
    return j_.at(key);
  }

  const json& j_;
  std::string path_;
  const std::string* source_;
  std::set<std::string> keys_;
};

// Parses with a callback that rejects duplicate keys (nlohmann keeps the last one silently).
json parse_strict(const std::string& text, const std::string& source) {
  struct Frame {
    std::string path;
    std::set<std::string> keys;
    std::string last_key;
  };
  std::vector<Frame> frames;
  std::string duplicate;
  const json::parser_callback_t callback = [&](int /*depth*/, json::parse_event_t event,
                                               json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start: {
        std::string path;
        if (!frames.empty()) path = join_path(frames.back().path, frames.back().last_key);
        frames.push_back({path, {}, {}});
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!frames.empty()) frames.pop_back();
        break;
      case json::parse_event_t::key: {
        const std::string key = parsed.get<std::string>();
        if (!frames.back().keys.insert(key).second && duplicate.empty()) {
          duplicate = join_path(frames.back().path, key);
        }
        frames.back().last_key = key;
        break;
      }
      case json::parse_event_t::value:
        break;
    }
    return true;
  };
  json j;
  try {
    j = json::parse(text, callback, /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const json::parse_error& e) {
    throw ConfigError(source + ": invalid JSON at byte " + std::to_string(e.byte) + ": " +
                      e.what());
  }
  if (!duplicate.empty()) throw ConfigError(source + ": duplicate key " + duplicate);
  return j;
}

YawModel read_model(const Section& s) {
  YawModel m;
  m.inertia = s.number("inertia_v_rad_s2", positive());
  m.quadratic_drag = s.number("quadratic_drag_v_rad_s2", non_negative());
  m.linear_drag = s.number("linear_drag_v_rad_s", non_negative());
  m.bias_torque = s.number("bias_torque_v_rad", any_finite());
  return m;
}

constexpr std::initializer_list<const char*> kModelKeys = {
    "inertia_v_rad_s2", "quadratic_drag_v_rad_s2", "linear_drag_v_rad_s", "bias_torque_v_rad"};

bool valid_vehicle_id(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  for (const char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

std::string resolve(const std::string& path, const std::string& source) {
  if (path.empty()) return path;
  const std::filesystem::path p(path);
  if (p.is_absolute()) return p.lexically_normal().string();
  const std::filesystem::path base = std::filesystem::path(source).parent_path();
  return (base / p).lexically_normal().string();
}

}  // namespace

const char* to_string(LinkLossAction action) {
  switch (action) {
    case LinkLossAction::kContinue: return "continue";
    case LinkLossAction::kHeadingHold: return "heading_hold";
    case LinkLossAction::kIdle: return "idle";
  }
  return "?";
}

AgentConfig parse_config(const std::string& json_text, const std::string& source_name) {
  const json root = parse_strict(json_text, source_name);
  if (!root.is_object()) {
    throw ConfigError(source_name + ": the top level must be a JSON object, got " +
                      std::string(root.type_name()));
  }
  const Section top(root, "", &source_name,
                    {"vehicle_id", "control_rate_hz", "status_rate_hz", "state_dir",
                     "propeller_n2_v", "rudder", "compass", "estimator", "experiment", "design",
                     "prior_model", "initial_gains", "simulation", "safety", "dds",
                     "recording"});
  AgentConfig c;
  AutopilotConfig& a = c.autopilot;
  VesselSimConfig& v = c.simulation;

  c.vehicle_id = top.string("vehicle_id");
  if (!valid_vehicle_id(c.vehicle_id)) {
    top.fail("vehicle_id", "must be 1 to 64 letters, digits, '_' or '-'", root.at("vehicle_id"));
  }
  c.control_rate_hz = top.number("control_rate_hz", closed(1.0, 100.0));
  c.status_rate_hz = top.number_or("status_rate_hz", c.status_rate_hz,
                                   open_closed(0.0, c.control_rate_hz, "control_rate_hz"));
  const std::string state_dir = top.string("state_dir");
  if (state_dir.empty()) top.fail("state_dir", "must be a non-empty path", root.at("state_dir"));
  c.state_dir = resolve(state_dir, source_name);

  a.propeller_n2 = top.number("propeller_n2_v", positive());
  v.propeller_n2 = a.propeller_n2;

  const Section rudder = top.section("rudder", {"max_deg", "rate_deg_s"});
  const double rudder_max_deg = rudder.number("max_deg", open(0.0, 90.0));
  a.rudder_max_rad = deg_to_rad(rudder_max_deg);
  v.rudder.max_rad = a.rudder_max_rad;
  v.rudder.rate_rps = deg_to_rad(rudder.number("rate_deg_s", open_closed(0.0, 1000.0)));

  const Section compass = top.section(
      "compass", {"rate_hz", "noise_std_deg", "quantisation_deg", "delay_s", "stale_s"});
  v.compass.rate_hz = compass.number("rate_hz", open_closed(0.0, 100.0));
  v.compass.noise_std_rad = deg_to_rad(compass.number("noise_std_deg", open_closed(0.0, 10.0)));
  a.compass_noise_std_rad = v.compass.noise_std_rad;
  v.compass.quantisation_rad = deg_to_rad(compass.number("quantisation_deg", closed(0.0, 10.0)));
  v.compass.delay_s = compass.number("delay_s", closed(0.0, 5.0));
  a.compass_stale_s = compass.number("stale_s", open_closed(0.0, 60.0));

  const Section estimator = top.section("estimator", {"kind", "torque_noise_std_v_rad"});
  const std::string kind = estimator.string("kind");
  if (kind == "KF") {
    a.estimator = EstimatorKind::kKalman;
  } else if (kind == "EB") {
    a.estimator = EstimatorKind::kEulerBackward;
  } else {
    estimator.fail("kind", "must be \"KF\" or \"EB\"", json(kind));
  }
  a.torque_noise_std = estimator.number("torque_noise_std_v_rad", positive());

  const Section experiment =
      top.section("experiment", {"relay_deg", "hysteresis_deg", "consistent_measurements",
                                 "max_relative_spread", "time_limit_s", "safety_band_deg"});
  MonitorConfig& monitor = a.experiment.monitor;
  const double safety_band_deg = experiment.number("safety_band_deg", open_closed(0.0, 180.0));
  monitor.safety_band_rad = deg_to_rad(safety_band_deg);
  a.experiment.relay_rudder_rad = deg_to_rad(
      experiment.number("relay_deg", open_closed(0.0, rudder_max_deg, "rudder.max_deg")));
  a.experiment.hysteresis_rad = deg_to_rad(experiment.number(
      "hysteresis_deg", open(0.0, safety_band_deg, "experiment.safety_band_deg")));
  monitor.required = static_cast<int>(experiment.integer("consistent_measurements", 2, 50));
  monitor.max_relative_spread = experiment.number("max_relative_spread", open(0.0, 1.0));
  monitor.time_limit_s = experiment.number("time_limit_s", open_closed(0.0, 3600.0));

  const Section design = top.section("design", {"omega_rad_s", "inertia_margin", "drag_margin"});
  a.design.omega_rps = design.number("omega_rad_s", open_closed(0.0, 10.0));
  a.design.inertia_margin = design.number("inertia_margin", closed_open(0.0, 1.0));
  a.design.drag_margin = design.number("drag_margin", closed_open(0.0, 1.0));

  a.prior_model = read_model(top.section("prior_model", kModelKeys));

  const Section gains = top.section(
      "initial_gains", {"k_i_v_rad_per_rad_s", "k_p_v_rad_per_rad", "k_d_v_rad_s_per_rad",
                        "drag_compensation_v_rad_s2", "yaw_rate_limit_deg_s", "bias_torque_v_rad"});
  HeadingGains& g = a.initial_gains;
  g.k_i = gains.number("k_i_v_rad_per_rad_s", positive());
  g.k_p = gains.number("k_p_v_rad_per_rad", non_negative());
  g.k_d = gains.number("k_d_v_rad_s_per_rad", non_negative());
  g.drag_compensation = gains.number("drag_compensation_v_rad_s2", non_negative());
  g.yaw_rate_limit_rps = deg_to_rad(gains.number("yaw_rate_limit_deg_s", positive()));
  g.bias_torque = gains.number("bias_torque_v_rad", any_finite());

  const Section sim =
      top.section("simulation", {"truth", "wave", "integration_step_s", "initial_heading_deg",
                                 "initial_yaw_rate_deg_s", "seed"});
  v.truth = read_model(sim.section("truth", kModelKeys));
  const Section wave = sim.section("wave", {"torque_std_v_rad", "correlation_time_s"});
  v.wave.torque_std = wave.number("torque_std_v_rad", non_negative());
  v.wave.correlation_time_s = wave.number("correlation_time_s", positive());
  v.integration_step_s = sim.number("integration_step_s", open_closed(0.0, 0.1));
  v.initial_heading_rad = deg_to_rad(sim.number("initial_heading_deg", closed_open(0.0, 360.0)));
  v.initial_yaw_rate_rps = deg_to_rad(sim.number("initial_yaw_rate_deg_s", closed(-90.0, 90.0)));
  v.seed = sim.unsigned_integer("seed");

  if (top.has("safety")) {
    const Section safety = top.section("safety", {"ground_link_timeout_s"});
    c.safety.ground_link_timeout_s = safety.number_or(
        "ground_link_timeout_s", c.safety.ground_link_timeout_s, open_closed(0.0, 3600.0));
  }
  if (top.has("dds")) {
    const Section dds = top.section("dds", {"domain_id", "profiles_file", "network"});
    c.dds.domain_id = static_cast<int>(dds.integer_or("domain_id", c.dds.domain_id, 0, 232));
    c.dds.profiles_file = dds.string_or("profiles_file", c.dds.profiles_file);
    c.dds.network = dds.boolean_or("network", c.dds.network);
  }
  c.dds.profiles_file = resolve(c.dds.profiles_file, source_name);
  if (top.has("recording")) {
    const Section rec = top.section(
        "recording", {"enabled", "directory", "rotate_mb", "rotate_minutes", "min_free_mb"});
    c.recording.enabled = rec.boolean_or("enabled", c.recording.enabled);
    c.recording.directory = rec.string_or("directory", c.recording.directory);
    if (c.recording.directory.empty()) {
      rec.fail("directory", "must be a non-empty path", root.at("recording").at("directory"));
    }
    c.recording.rotate_mb = rec.number_or("rotate_mb", c.recording.rotate_mb,
                                          open_closed(0.0, 1e6));
    c.recording.rotate_minutes = rec.number_or("rotate_minutes", c.recording.rotate_minutes,
                                               open_closed(0.0, 1440.0));
    c.recording.min_free_mb = rec.number_or("min_free_mb", c.recording.min_free_mb,
                                            closed(0.0, 1e7));
  }
  c.recording.directory = resolve(c.recording.directory, source_name);
  c.source_text = json_text;

  // The common validators check what the key ranges above cannot (and guard against a
  // range here drifting from theirs).
  try {
    a.validate();
    v.validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source_name + ": " + e.what());
  }
  return c;
}

void apply_overrides(AgentConfig& c, const ConfigOverrides& o) {
  if (o.domain_id) {
    if (*o.domain_id < 0 || *o.domain_id > 232) {
      throw ConfigError("--domain must be in [0, 232], got " + std::to_string(*o.domain_id));
    }
    c.dds.domain_id = *o.domain_id;
  }
  if (o.vehicle_id) {
    if (!valid_vehicle_id(*o.vehicle_id)) {
      throw ConfigError("--vehicle must be 1 to 64 letters, digits, '_' or '-', got \"" +
                        *o.vehicle_id + "\"");
    }
    c.vehicle_id = *o.vehicle_id;
  }
  if (o.state_dir) {
    if (o.state_dir->empty()) throw ConfigError("--state-dir must be a non-empty path");
    c.state_dir = *o.state_dir;
  }
  if (o.record_dir) {
    if (o.record_dir->empty()) throw ConfigError("--record-dir must be a non-empty path");
    c.recording.directory = *o.record_dir;
  }
  if (o.no_record) c.recording.enabled = false;
}

AgentConfig load_config(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ConfigError(path + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ConfigError("cannot open " + path + ": " + std::generic_category().message(errno));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError("cannot read " + path);
  return parse_config(text.str(), path);
}

}  // namespace helmtune::agent
