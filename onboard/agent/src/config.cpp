#include "helmtune/agent/config.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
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

#include "helmtune/agent/limits.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/transport/address.hpp"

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

// A value as quoted in a message: JSON, invalid UTF-8 replaced, a long value cut short.
std::string shown(const json& v) {
  constexpr std::size_t kMaxChars = 64;
  const auto dump = [](const json& j) {
    return j.dump(-1, ' ', false, json::error_handler_t::replace);
  };
  if (v.is_string() && v.get_ref<const std::string&>().size() > kMaxChars) {
    const std::string& s = v.get_ref<const std::string&>();
    std::string head = dump(json(s.substr(0, kMaxChars)));
    head.insert(head.size() - 1, "...");
    return head + " (" + std::to_string(s.size()) + " characters)";
  }
  const std::string text = dump(v);
  return text.size() > kMaxChars ? text.substr(0, kMaxChars) + "..." : text;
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

// The rules shared by a file's key and the command-line option that replaces it.
constexpr std::int64_t kDomainMin = 0;
constexpr std::int64_t kDomainMax = 232;  // the largest domain id Fast DDS maps to ports
const char* const kVehicleIdRule = "must be 1 to 64 letters, digits, '_' or '-'";
const char* const kPathRule = "must be a non-empty path";
constexpr std::size_t kMaxDdsAddresses = 16;  // dds.peers, dds.interfaces

std::string integer_rule(std::int64_t lo, std::int64_t hi) {
  return "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
}

bool valid_vehicle_id(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  for (const char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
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

  // An array of at most `max_size` objects, each one a section named key[i].
  std::vector<Section> sections(const char* key, std::size_t max_size,
                                std::initializer_list<const char*> keys) const {
    const json& v = require(key);
    if (!v.is_array() || v.size() > max_size) {
      fail(key, "must be an array of at most " + std::to_string(max_size) + " objects", v);
    }
    std::vector<Section> out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string item = std::string(key) + "[" + std::to_string(i) + "]";
      if (!v[i].is_object()) fail(item.c_str(), "must be an object", v[i]);
      out.emplace_back(v[i], join_path(path_, item), source_, keys);
    }
    return out;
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
    const std::string rule = integer_rule(lo, hi);
    if (!v.is_number_integer()) fail(key, rule, v);
    if (v.is_number_unsigned()) {
      const auto u = v.get<std::uint64_t>();
      if (hi < 0 || u > static_cast<std::uint64_t>(hi)) fail(key, rule, v);
      if (static_cast<std::int64_t>(u) < lo) fail(key, rule, v);
      return static_cast<std::int64_t>(u);
    }
    const auto x = v.get<std::int64_t>();
    if (x < lo || x > hi) fail(key, rule, v);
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
  std::string path(const char* key) const {
    const std::string p = string(key);
    if (p.empty()) fail(key, kPathRule, j_.at(key));
    return p;
  }
  std::string path_or(const char* key, const std::string& fallback) const {
    return has(key) ? path(key) : fallback;
  }

  // One of the strings of `choices` (name, value); the message lists the names.
  template <typename T>
  T choice(const char* key, std::initializer_list<std::pair<const char*, T>> choices) const {
    const json& v = require(key);
    std::string names;
    for (const auto& [name, value] : choices) {
      if (v.is_string() && v.get_ref<const std::string&>() == name) return value;
      names += (names.empty() ? "\"" : " or \"") + std::string(name) + "\"";
    }
    fail(key, "must be " + names, v);
  }
  template <typename T>
  T choice_or(const char* key, T fallback,
              std::initializer_list<std::pair<const char*, T>> choices) const {
    return has(key) ? choice(key, choices) : fallback;
  }

  // An array of at most `max_size` strings, each accepted by `valid` (else `rule`, naming
  // key[i]).
  template <typename Valid>
  std::vector<std::string> strings(const char* key, std::size_t max_size, Valid&& valid,
                                   const std::string& rule) const {
    const json& v = require(key);
    if (!v.is_array() || v.size() > max_size) {
      fail(key, "must be an array of at most " + std::to_string(max_size) + " strings", v);
    }
    std::vector<std::string> out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string item = std::string(key) + "[" + std::to_string(i) + "]";
      if (!v[i].is_string() || !valid(v[i].get_ref<const std::string&>())) {
        fail(item.c_str(), rule, v[i]);
      }
      out.push_back(v[i].get<std::string>());
    }
    return out;
  }

  bool boolean_or(const char* key, bool fallback) const {
    if (!has(key)) return fallback;
    const json& v = j_.at(key);
    if (!v.is_boolean()) fail(key, "must be true or false", v);
    return v.get<bool>();
  }

  [[noreturn]] void fail(const char* key, const std::string& what, const json& got) const {
    throw ConfigError(*source_ + ": " + join_path(path_, key) + " " + what + ", got " + shown(got));
  }

  [[noreturn]] void fail(const char* key, const std::string& what) const {
    fail(key, what, j_.at(key));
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

// Deeper nesting is refused before parsing (no config needs more than 4 levels; nlohmann
// builds a deep tree slowly and recursively).
constexpr int kMaxDepth = 16;

// One pass over the text without building anything: refuses nesting deeper than kMaxDepth
// and numbers a double (or, for an integer, 64 bits) cannot hold, naming the key. The
// parser would make the first slow, and the second inf or a silent float, or fail without
// naming the key. Syntax errors are left to the parser.
void prescan(const std::string& text, const std::string& source) {
  struct Frame {
    bool object = false;
    bool expect_key = false;
    std::string path;       // of this container
    std::string key;        // object: the key of the current value
    std::size_t index = 0;  // array: the index of the current value
  };
  std::vector<Frame> frames;
  const auto value_path = [&frames]() -> std::string {
    if (frames.empty()) return "the top-level value";
    const Frame& f = frames.back();
    if (f.object) return join_path(f.path, f.key);
    return f.path + "[" + std::to_string(f.index) + "]";
  };
  const auto position = [&text](std::size_t at) {
    const std::size_t line = 1 + std::count(text.begin(), text.begin() + at, '\n');
    const std::size_t line_start = text.rfind('\n', at == 0 ? 0 : at - 1);
    const std::size_t column =
        line_start == std::string::npos || at == 0 ? at + 1 : at - line_start;
    return "line " + std::to_string(line) + ", column " + std::to_string(column);
  };
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n; ++i) {
    const char c = text[i];
    if (c == '"') {
      const std::size_t start = i + 1;
      for (++i; i < n && text[i] != '"'; ++i) {
        if (text[i] == '\\') ++i;
      }
      if (!frames.empty() && frames.back().object && frames.back().expect_key) {
        constexpr std::size_t kMaxKeyChars = 64;  // for the message; a longer key is a typo
        const std::size_t length = std::min(i, n) - start;
        frames.back().key = length > kMaxKeyChars ? text.substr(start, kMaxKeyChars) + "..."
                                                  : text.substr(start, length);
        frames.back().expect_key = false;
      }
    } else if (c == '{' || c == '[') {
      if (static_cast<int>(frames.size()) >= kMaxDepth) {
        throw ConfigError(source + ": nesting deeper than " + std::to_string(kMaxDepth) +
                          " levels at " + position(i));
      }
      std::string path = frames.empty() ? std::string() : value_path();
      frames.push_back({c == '{', c == '{', std::move(path), {}, 0});
    } else if (c == '}' || c == ']') {
      if (!frames.empty()) frames.pop_back();
    } else if (c == ',') {
      if (!frames.empty()) {
        if (frames.back().object) {
          frames.back().expect_key = true;
        } else {
          ++frames.back().index;
        }
      }
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      std::size_t end = i;
      bool integer = true;
      while (end < n && std::strchr("+-.eE0123456789", text[end]) != nullptr) {
        if (text[end] == '.' || text[end] == 'e' || text[end] == 'E') integer = false;
        ++end;
      }
      const char* first = text.data() + i;
      const char* last = text.data() + end;
      std::from_chars_result r{};
      if (integer && c == '-') {
        std::int64_t v = 0;
        r = std::from_chars(first, last, v);
      } else if (integer) {
        std::uint64_t v = 0;
        r = std::from_chars(first, last, v);
      } else {
        double v = 0.0;
        r = std::from_chars(first, last, v);
      }
      // Also when the number is followed by more of these characters ("1e400e"): nlohmann
      // reads the number before the error after it, and fails on its overflow unnamed.
      if (r.ec == std::errc::result_out_of_range) {
        std::string token(first, last);
        if (token.size() > 64) token = token.substr(0, 64) + "...";
        throw ConfigError(source + ": " + value_path() + " is not a representable number (" +
                          (integer ? "an integer must fit in 64 bits"
                                   : "a double holds magnitudes from 2.2e-308 to 1.8e308") +
                          "), got " + token);
      }
      i = end - 1;
    }
  }
}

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

// Bounds of the physical keys (config/README.md gives the reasons).
constexpr double kMaxInertia = 1e6;  // [V rad s^2]
constexpr double kMinInertia = 1e-3;
constexpr double kMaxDrag = 1e5;    // k_rr [V rad s^2], k_r [V rad s]
constexpr double kMaxTorque = 1e6;  // bias torques, wave torque [V rad]
constexpr double kMaxGain = 1e6;    // K_I, K_P, K_D
// The fastest yaw time constant of a model is checked up to this yaw rate at least.
constexpr double kTimeConstantYawRate = 0.5;  // [rad/s]

// The smallest inertia for which the model's linearised yaw time constant
// I_r / (k_r + 2 k_rr |r|) is at least `step_s` for every |r| up to the larger of
// kTimeConstantYawRate and the model's steady turn rate under `torque` (full rudder plus
// bias): a faster model makes the Kalman filter's (or the simulator's) step diverge.
double min_inertia(double quadratic_drag, double linear_drag, double torque, double step_s) {
  double rate = kTimeConstantYawRate;
  if (quadratic_drag > 0.0) rate = std::max(rate, std::sqrt(torque / quadratic_drag));
  return std::max(kMinInertia, step_s * (linear_drag + 2.0 * quadratic_drag * rate));
}

// `torque`: the largest torque the model turns under [V rad]; `step_s`: the step of the
// filter or simulator that integrates it; `step_note` names where the step comes from.
YawModel read_model(const Section& s, double torque, double step_s, const std::string& step_note) {
  YawModel m;
  m.quadratic_drag = s.number("quadratic_drag_v_rad_s2", closed(0.0, kMaxDrag));
  m.linear_drag = s.number("linear_drag_v_rad_s", closed(0.0, kMaxDrag));
  m.bias_torque = s.number("bias_torque_v_rad", closed(-kMaxTorque, kMaxTorque));
  const double lo =
      min_inertia(m.quadratic_drag, m.linear_drag, torque + std::abs(m.bias_torque), step_s);
  const std::string note = lo > kMinInertia
                               ? "yaw time constant at least " + step_note + " with these drags"
                               : std::string();
  m.inertia = s.number("inertia_v_rad_s2", between(lo, false, kMaxInertia, false, note));
  return m;
}

// An optional key whose value 0 turns a check off; any other value must be in `allowed`.
double zero_or(const Section& s, const char* key, double fallback, const Interval& allowed) {
  if (!s.has(key)) return fallback;
  const double v = s.number(key, Interval{});
  if (v != 0.0 && !allowed.contains(v)) s.fail(key, "must be 0 (off) or " + allowed.text);
  return v;
}

constexpr std::initializer_list<const char*> kModelKeys = {
    "inertia_v_rad_s2", "quadratic_drag_v_rad_s2", "linear_drag_v_rad_s", "bias_torque_v_rad"};

std::string resolve(const std::string& path, const std::filesystem::path& base) {
  if (path.empty()) return path;
  const std::filesystem::path p(path);
  if (p.is_absolute()) return p.lexically_normal().string();
  return (base / p).lexically_normal().string();
}
std::string resolve(const std::string& path, const std::string& source) {
  return resolve(path, std::filesystem::path(source).parent_path());
}

}  // namespace

const char* to_string(DdsTransport transport) {
  switch (transport) {
    case DdsTransport::kLocal:
      return "local";
    case DdsTransport::kNetwork:
      return "network";
    case DdsTransport::kUdp:
      return "udp";
  }
  return "?";
}

const char* to_string(EndRule rule) {
  switch (rule) {
    case EndRule::kConsistency:
      return "consistency";
    case EndRule::kIntervals:
      return "intervals";
  }
  return "?";
}

const char* to_string(LinkLossAction action) {
  switch (action) {
    case LinkLossAction::kContinue:
      return "continue";
    case LinkLossAction::kHeadingHold:
      return "heading_hold";
    case LinkLossAction::kIdle:
      return "idle";
  }
  return "?";
}

const char* to_string(HeadingSourceKind kind) {
  switch (kind) {
    case HeadingSourceKind::kSim:
      return "sim";
    case HeadingSourceKind::kNmeaSerial:
      return "nmea_serial";
    case HeadingSourceKind::kNmeaUdp:
      return "nmea_udp";
    case HeadingSourceKind::kGpsd:
      return "gpsd";
  }
  return "?";
}

namespace {

constexpr std::int64_t kBauds[] = {4800, 9600, 19200, 38400, 57600, 115200, 230400};

SerialPortConfig read_serial(const Section& s, const SerialPortConfig& defaults) {
  SerialPortConfig out = defaults;
  out.device = s.path_or("device", defaults.device);
  if (s.has("baud")) {
    const std::int64_t b = s.integer("baud", 1, 4000000);
    if (std::find(std::begin(kBauds), std::end(kBauds), b) == std::end(kBauds)) {
      s.fail("baud", "must be one of 4800, 9600, 19200, 38400, 57600, 115200, 230400");
    }
    out.baud = static_cast<int>(b);
  }
  return out;
}

// vehicle: {heading: {...}, propeller: {...}, rudder: {...}, speed_band_mps}
void read_vehicle(const Section& top, VehicleConfig& vc, double rudder_max_rad,
                  const std::string& source_name) {
  const Section vehicle =
      top.section("vehicle", {"heading", "propeller", "rudder", "speed_band_mps"});
  if (vehicle.has("heading")) {
    const Section h = vehicle.section(
        "heading", {"source", "device", "baud", "bind_address", "port", "source_address",
                    "require_checksum", "declination_deg", "gpsd_host", "gpsd_port", "retry_s"});
    HeadingSourceConfig& hc = vc.heading;
    hc.kind =
        h.choice<HeadingSourceKind>("source", {{"sim", HeadingSourceKind::kSim},
                                               {"nmea_serial", HeadingSourceKind::kNmeaSerial},
                                               {"nmea_udp", HeadingSourceKind::kNmeaUdp},
                                               {"gpsd", HeadingSourceKind::kGpsd}});
    // Each key belongs to its source: a key of another source is a mistake worth naming.
    auto only_for = [&](const char* key, std::initializer_list<HeadingSourceKind> kinds,
                        const char* sources) {
      if (h.has(key) && std::find(kinds.begin(), kinds.end(), hc.kind) == kinds.end()) {
        h.fail(key, std::string("is only for vehicle.heading.source ") + sources);
      }
    };
    only_for("device", {HeadingSourceKind::kNmeaSerial}, "\"nmea_serial\"");
    only_for("baud", {HeadingSourceKind::kNmeaSerial}, "\"nmea_serial\"");
    only_for("bind_address", {HeadingSourceKind::kNmeaUdp}, "\"nmea_udp\"");
    only_for("port", {HeadingSourceKind::kNmeaUdp}, "\"nmea_udp\"");
    only_for("source_address", {HeadingSourceKind::kNmeaUdp}, "\"nmea_udp\"");
    only_for("require_checksum", {HeadingSourceKind::kNmeaSerial, HeadingSourceKind::kNmeaUdp},
             "\"nmea_serial\" or \"nmea_udp\"");
    only_for("declination_deg", {HeadingSourceKind::kNmeaSerial, HeadingSourceKind::kNmeaUdp},
             "\"nmea_serial\" or \"nmea_udp\"");
    only_for("gpsd_host", {HeadingSourceKind::kGpsd}, "\"gpsd\"");
    only_for("gpsd_port", {HeadingSourceKind::kGpsd}, "\"gpsd\"");
    hc.serial = read_serial(h, hc.serial);
    hc.bind_address = h.string_or("bind_address", hc.bind_address);
    hc.udp_port = static_cast<int>(h.integer_or("port", hc.udp_port, 1, 65535));
    hc.source_address = h.string_or("source_address", hc.source_address);
    hc.require_checksum = h.boolean_or("require_checksum", hc.require_checksum);
    if (h.has("declination_deg")) {
      hc.declination_rad = deg_to_rad(h.number("declination_deg", closed(-180.0, 180.0)));
    }
    hc.gpsd_host = h.string_or("gpsd_host", hc.gpsd_host);
    if (h.has("gpsd_port")) {
      hc.gpsd_port = std::to_string(h.integer("gpsd_port", 1, 65535));
    }
    hc.retry_s = h.number_or("retry_s", hc.retry_s, closed(0.1, 60.0));
  }
  if (vehicle.has("propeller")) {
    const Section p = vehicle.section("propeller", {"source", "n2_per_rpm2", "stale_s"});
    PropellerSourceConfig& pc = vc.propeller;
    pc.kind = p.choice<PropellerSourceKind>(
        "source",
        {{"config", PropellerSourceKind::kConfig}, {"nmea_rpm", PropellerSourceKind::kNmeaRpm}});
    if (pc.kind == PropellerSourceKind::kNmeaRpm) {
      pc.n2_per_rpm2 = p.number("n2_per_rpm2", open_closed(0.0, 1e3));
      pc.stale_s = p.number_or("stale_s", pc.stale_s, closed(0.5, 600.0));
      if (vc.heading.kind != HeadingSourceKind::kNmeaSerial &&
          vc.heading.kind != HeadingSourceKind::kNmeaUdp) {
        p.fail("source",
               "\"nmea_rpm\" needs an NMEA heading source (vehicle.heading.source "
               "\"nmea_serial\" or \"nmea_udp\"): RPM arrives on the same stream");
      }
    } else if (p.has("n2_per_rpm2")) {
      p.fail("n2_per_rpm2", "is only for vehicle.propeller.source \"nmea_rpm\"");
    }
  }
  if (vehicle.has("rudder")) {
    const Section r =
        vehicle.section("rudder", {"actuator", "device", "baud", "channel", "centre_us",
                                   "us_per_deg", "sign", "min_us", "max_us", "feedback_channel",
                                   "feedback_centre_counts", "feedback_counts_per_deg"});
    vc.rudder = r.choice<RudderActuatorKind>(
        "actuator", {{"sim", RudderActuatorKind::kSim}, {"maestro", RudderActuatorKind::kMaestro}});
    MaestroConfig& m = vc.maestro;
    m.serial = read_serial(r, m.serial);
    m.channel = static_cast<int>(r.integer_or("channel", m.channel, 0, 23));
    m.min_us = r.number_or("min_us", m.min_us, closed(400.0, 2600.0));
    m.max_us =
        r.number_or("max_us", m.max_us, between(m.min_us, false, 2600.0, true, "rudder.min_us"));
    m.centre_us =
        r.number_or("centre_us", m.centre_us,
                    between(m.min_us, false, m.max_us, false, "vehicle.rudder.min_us .. max_us"));
    m.us_per_deg = r.number_or("us_per_deg", m.us_per_deg, open_closed(0.0, 200.0));
    m.sign = static_cast<int>(r.integer_or("sign", m.sign, -1, 1));
    if (m.sign == 0) r.fail("sign", "must be 1 or -1");
    // A pulse range narrower than the rudder limit would clamp the rudder short of what the
    // controller, the identification and the predictions assume.
    const double reach_us = m.us_per_deg * rad_to_deg(rudder_max_rad);
    if (m.centre_us - reach_us < m.min_us - 1e-9 || m.centre_us + reach_us > m.max_us + 1e-9) {
      std::ostringstream msg;
      msg << source_name
          << ": vehicle.rudder pulses centre_us +- us_per_deg * rudder.max_deg = " << m.centre_us
          << " +- " << reach_us << " us must lie in [min_us, max_us] = [" << m.min_us << ", "
          << m.max_us << "]";
      throw ConfigError(msg.str());
    }
    m.feedback_channel =
        static_cast<int>(r.integer_or("feedback_channel", m.feedback_channel, -1, 23));
    if (m.feedback_channel == m.channel) {
      r.fail("feedback_channel", "must differ from vehicle.rudder.channel (the servo output)");
    }
    m.feedback_centre_counts =
        r.number_or("feedback_centre_counts", m.feedback_centre_counts, closed(0.0, 1023.0));
    m.feedback_counts_per_deg =
        r.number_or("feedback_counts_per_deg", m.feedback_counts_per_deg, closed(-100.0, 100.0));
    if (m.feedback_counts_per_deg == 0.0) {
      r.fail("feedback_counts_per_deg", "must be nonzero (counts per rudder degree, signed)");
    }
  }
  vc.speed_band_mps = vehicle.number_or("speed_band_mps", vc.speed_band_mps, closed(0.0, 20.0));
  if (vc.simulated() != (vc.rudder == RudderActuatorKind::kSim)) {
    throw ConfigError(source_name + ": vehicle " +
                      (vc.simulated()
                           ? "has vehicle.rudder.actuator \"maestro\" with the simulated heading: "
                             "the simulated vessel is steered as a whole (use the HIL vessel, "
                             "helmtune-vessel, to drive a Maestro)"
                           : "has a real heading source with vehicle.rudder.actuator \"sim\": a "
                             "field vehicle needs its rudder (\"maestro\")"));
  }
}

}  // namespace

AgentConfig parse_config(const std::string& json_text, const std::string& source_name) {
  prescan(json_text, source_name);
  const json root = parse_strict(json_text, source_name);
  if (!root.is_object()) {
    throw ConfigError(source_name + ": the top level must be a JSON object, got " +
                      std::string(root.type_name()));
  }
  const Section top(
      root, "", &source_name,
      {"vehicle_id", "control_rate_hz", "status_rate_hz", "telemetry_rate_hz", "state_dir",
       "propeller_n2_v", "rudder", "compass", "estimator", "experiment", "design", "prior_model",
       "initial_gains", "simulation", "safety", "dds", "recording", "validation", "vehicle"});
  AgentConfig c;
  AutopilotConfig& a = c.autopilot;
  VesselSimConfig& v = c.simulation;

  c.vehicle_id = top.string("vehicle_id");
  if (!valid_vehicle_id(c.vehicle_id)) top.fail("vehicle_id", kVehicleIdRule);
  c.control_rate_hz = top.number("control_rate_hz", closed(1.0, 100.0));
  c.status_rate_hz = top.number_or("status_rate_hz", c.status_rate_hz,
                                   open_closed(0.0, c.control_rate_hz, "control_rate_hz"));
  c.telemetry_rate_hz = top.number_or("telemetry_rate_hz", c.control_rate_hz,
                                      open_closed(0.0, c.control_rate_hz, "control_rate_hz"));
  c.state_dir = resolve(top.path("state_dir"), source_name);

  a.propeller_n2 = top.number("propeller_n2_v", open_closed(0.0, 1e6));
  v.propeller_n2 = a.propeller_n2;

  const Section rudder = top.section("rudder", {"max_deg", "rate_deg_s"});
  const double rudder_max_deg = rudder.number("max_deg", open(0.0, 90.0));
  a.rudder_max_rad = deg_to_rad(rudder_max_deg);
  v.rudder.max_rad = a.rudder_max_rad;
  v.rudder.rate_rps = deg_to_rad(rudder.number("rate_deg_s", open_closed(0.0, 1000.0)));
  a.rudder_rate_rps = v.rudder.rate_rps;  // the servo the experiment record assumes
  const double full_rudder_torque = a.propeller_n2 * a.rudder_max_rad;  // [V rad]

  const Section compass = top.section(
      "compass", {"rate_hz", "noise_std_deg", "quantisation_deg", "delay_s", "stale_s"});
  v.compass.rate_hz = compass.number("rate_hz", closed(0.1, 100.0));
  a.compass_rate_hz = v.compass.rate_hz;  // for the oscillation it expects
  v.compass.noise_std_rad = deg_to_rad(compass.number("noise_std_deg", closed(0.01, 10.0)));
  a.compass_noise_std_rad = v.compass.noise_std_rad;
  v.compass.quantisation_rad = deg_to_rad(compass.number("quantisation_deg", closed(0.0, 10.0)));
  v.compass.delay_s = compass.number("delay_s", closed(0.0, 5.0));
  a.compass_delay_s = v.compass.delay_s;  // the compass latency it assumes
  // Below two sample periods a healthy compass would look stale between samples.
  a.compass_stale_s = compass.number(
      "stale_s", between(2.0 / v.compass.rate_hz, false, 60.0, false, "2 / compass.rate_hz"));

  const Section estimator = top.section("estimator", {"kind", "torque_noise_std_v_rad"});
  a.estimator = estimator.choice<EstimatorKind>(
      "kind", {{"KF", EstimatorKind::kKalman}, {"EB", EstimatorKind::kEulerBackward}});
  a.torque_noise_std =
      estimator.number("torque_noise_std_v_rad", between(1e-3, false, full_rudder_torque, false,
                                                         "the full rudder torque, propeller_n2_v "
                                                         "times rudder.max_deg in rad"));

  const Section experiment =
      top.section("experiment",
                  {"relay_deg", "hysteresis_deg", "consistent_measurements", "max_relative_spread",
                   "time_limit_s", "safety_band_deg", "time_limit_periods", "stall_half_periods",
                   "max_time_ratio", "max_bias_fraction", "end_rule", "interval_target"});
  MonitorConfig& monitor = a.experiment.monitor;
  const double safety_band_deg = experiment.number("safety_band_deg", open_closed(0.0, 180.0));
  monitor.safety_band_rad = deg_to_rad(safety_band_deg);
  a.experiment.relay_rudder_rad = deg_to_rad(
      experiment.number("relay_deg", open_closed(0.0, rudder_max_deg, "rudder.max_deg")));
  a.experiment.hysteresis_rad = deg_to_rad(experiment.number(
      "hysteresis_deg", open(0.0, safety_band_deg, "experiment.safety_band_deg")));
  monitor.required = static_cast<int>(experiment.integer("consistent_measurements", 2, 50));
  monitor.max_relative_spread = experiment.number("max_relative_spread", open(0.0, 1.0));
  monitor.time_limit_s = experiment.number("time_limit_s", closed(kTimeLimitMinS, kTimeLimitMaxS));
  c.identification.end_rule = experiment.choice_or<EndRule>(
      "end_rule", c.identification.end_rule,
      {{"intervals", EndRule::kIntervals}, {"consistency", EndRule::kConsistency}});
  c.identification.interval_target =
      experiment.number_or("interval_target", c.identification.interval_target, closed(0.001, 0.5));
  // N + 1 half-periods after the discarded first one, and a period to spare: the least the
  // monitor keeps in force.
  monitor.time_limit_periods =
      zero_or(experiment, "time_limit_periods", monitor.time_limit_periods,
              between(0.5 * (monitor.required + 1) + 1.0, false, 100.0, false,
                      "(experiment.consistent_measurements + 1) / 2 + 1"));
  monitor.stall_half_periods = zero_or(experiment, "stall_half_periods", monitor.stall_half_periods,
                                       open_closed(1.0, 100.0));
  monitor.max_time_ratio =
      zero_or(experiment, "max_time_ratio", monitor.max_time_ratio, open_closed(1.0, 100.0));
  monitor.max_bias_fraction =
      experiment.number_or("max_bias_fraction", monitor.max_bias_fraction, open_closed(0.0, 1.0));

  const Section design = top.section("design", {"omega_rad_s", "inertia_margin", "drag_margin"});
  // The design's own ranges, so that a setting that would make every design fail is refused
  // here: eq. (12)'s limit is positive only while (1 - m_I) a2/a3 a1 > 1 (Bessel: 6.0).
  const DesiredModel unit = DesiredModel::bessel3(1.0);
  const double max_inertia_margin = 1.0 - 1.0 / (unit.a2 / unit.a3 * unit.a1);
  a.design.omega_rps = design.number("omega_rad_s", open(0.0, 10.0));
  a.design.inertia_margin = design.number(
      "inertia_margin",
      between(0.0, false, max_inertia_margin, true, "eq. (12) has no positive limit beyond"));
  a.design.drag_margin = design.number("drag_margin", open(0.0, 1.0));

  a.prior_model = read_model(top.section("prior_model", kModelKeys), full_rudder_torque,
                             1.0 / c.control_rate_hz, "one control period (1 / control_rate_hz)");

  const Section gains = top.section(
      "initial_gains", {"k_i_v_rad_per_rad_s", "k_p_v_rad_per_rad", "k_d_v_rad_s_per_rad",
                        "drag_compensation_v_rad_s2", "yaw_rate_limit_deg_s", "bias_torque_v_rad"});
  HeadingGains& g = a.initial_gains;
  g.k_i = gains.number("k_i_v_rad_per_rad_s", open_closed(0.0, kMaxGain));
  g.k_p = gains.number("k_p_v_rad_per_rad", closed(0.0, kMaxGain));
  g.k_d = gains.number("k_d_v_rad_s_per_rad", closed(0.0, kMaxGain));
  g.drag_compensation = gains.number("drag_compensation_v_rad_s2", closed(0.0, kMaxDrag));
  g.yaw_rate_limit_rps = deg_to_rad(gains.number("yaw_rate_limit_deg_s", closed(0.1, 1000.0)));
  g.bias_torque = gains.number("bias_torque_v_rad", closed(-kMaxTorque, kMaxTorque));

  if (top.has("vehicle")) read_vehicle(top, c.vehicle, a.rudder_max_rad, source_name);
  if (c.vehicle.simulated() && !top.has("simulation")) {
    throw ConfigError(source_name +
                      ": missing required key simulation (needed while "
                      "vehicle.heading.source is \"sim\")");
  }
  if (top.has("simulation")) {
    const Section sim =
        top.section("simulation", {"truth", "wave", "integration_step_s", "initial_heading_deg",
                                   "initial_yaw_rate_deg_s", "seed", "compass_outages"});
    const Section wave = sim.section("wave", {"torque_std_v_rad", "correlation_time_s"});
    v.wave.torque_std = wave.number("torque_std_v_rad", closed(0.0, kMaxTorque));
    v.wave.correlation_time_s = wave.number("correlation_time_s", open_closed(0.0, 3600.0));
    v.integration_step_s = sim.number("integration_step_s", closed(0.001, 0.1));
    v.initial_heading_rad = deg_to_rad(sim.number("initial_heading_deg", closed_open(0.0, 360.0)));
    v.initial_yaw_rate_rps = deg_to_rad(sim.number("initial_yaw_rate_deg_s", closed(-90.0, 90.0)));
    // The simulated vessel turns under full rudder, its bias and 4 sigma of wave torque.
    v.truth =
        read_model(sim.section("truth", kModelKeys), full_rudder_torque + 4.0 * v.wave.torque_std,
                   v.integration_step_s, "simulation.integration_step_s");
    v.seed = sim.unsigned_integer("seed");
    if (sim.has("compass_outages")) {
      for (const Section& o : sim.sections("compass_outages", 16, {"start_s", "duration_s"})) {
        CompassOutage outage;
        outage.start_s = o.number("start_s", non_negative());
        outage.duration_s = o.number("duration_s", positive());
        v.compass_outages.push_back(outage);
      }
    }
  }

  if (top.has("safety")) {
    const Section safety = top.section("safety", {"ground_link_timeout_s", "manual_link_loss",
                                                  "heading_hold_link_loss", "command_max_age_s"});
    // The ground station sends a heartbeat every second: one lost is not a lost link.
    c.safety.ground_link_timeout_s =
        safety.number_or("ground_link_timeout_s", c.safety.ground_link_timeout_s,
                         between(2.0, false, 3600.0, false, "two ground heartbeats, 1 s apart"));
    c.safety.manual_link_loss = safety.choice_or<LinkLossAction>(
        "manual_link_loss", c.safety.manual_link_loss,
        {{"heading_hold", LinkLossAction::kHeadingHold}, {"idle", LinkLossAction::kIdle}});
    c.safety.heading_hold_link_loss = safety.choice_or<LinkLossAction>(
        "heading_hold_link_loss", c.safety.heading_hold_link_loss,
        {{"continue", LinkLossAction::kContinue}, {"idle", LinkLossAction::kIdle}});
    c.safety.command_max_age_s =
        safety.number_or("command_max_age_s", c.safety.command_max_age_s, open_closed(0.0, 600.0));
  }
  if (top.has("validation")) {
    const Section val =
        top.section("validation", {"step_deg", "duration_s", "settle_s", "overshoot_tolerance",
                                   "first_max_tolerance", "rise_tolerance", "smoothing_s"});
    ValidationConfig& vc = c.validation;
    vc.step_rad =
        deg_to_rad(val.number_or("step_deg", rad_to_deg(vc.step_rad), open_closed(0.0, 90.0)));
    vc.duration_s = val.number_or("duration_s", vc.duration_s, closed(10.0, 600.0));
    vc.settle_s = val.number_or("settle_s", vc.settle_s, closed(0.0, 600.0));
    ValidationTolerance& t = vc.tolerance;
    t.overshoot = val.number_or("overshoot_tolerance", t.overshoot, closed_open(0.0, 1.0));
    t.first_max_ratio =
        val.number_or("first_max_tolerance", t.first_max_ratio, closed_open(0.0, 5.0));
    t.rise_ratio = val.number_or("rise_tolerance", t.rise_ratio, closed_open(0.0, 5.0));
    t.smoothing_s = val.number_or("smoothing_s", t.smoothing_s, closed(0.0, 10.0));
  }
  // The validation step must give the loop time to reach its first maximum (G_m's, with
  // the margin ValidationSetup asks for).
  {
    const double gm_first_max_s =
        model_step_response(DesiredModel::bessel3(a.design.omega_rps)).metrics.first_maximum_s;
    if (c.validation.duration_s < 1.5 * gm_first_max_s) {
      std::ostringstream msg;
      msg << source_name << ": validation.duration_s must be at least 1.5 times G_m's first "
          << "maximum (" << 1.5 * gm_first_max_s << " s at design.omega_rad_s "
          << a.design.omega_rps << "), got " << c.validation.duration_s;
      throw ConfigError(msg.str());
    }
  }
  if (top.has("dds")) {
    const Section dds = top.section("dds", {"domain_id", "profiles_file", "profile", "transport",
                                            "network", "peers", "interfaces", "security"});
    c.dds.domain_id =
        static_cast<int>(dds.integer_or("domain_id", c.dds.domain_id, kDomainMin, kDomainMax));
    c.dds.profiles_file = dds.string_or("profiles_file", c.dds.profiles_file);
    if (dds.has("profile")) {
      c.dds.profile = dds.string("profile");
      if (c.dds.profile.empty()) dds.fail("profile", "must be a non-empty profile name");
    }
    c.dds.transport = dds.choice_or<DdsTransport>("transport", c.dds.transport,
                                                  {{"local", DdsTransport::kLocal},
                                                   {"network", DdsTransport::kNetwork},
                                                   {"udp", DdsTransport::kUdp}});
    // dds.network is the older form of dds.transport "network".
    if (dds.has("network")) {
      if (dds.has("transport")) {
        dds.fail("network",
                 "is the older form of dds.transport \"network\"; give only "
                 "dds.transport");
      }
      if (dds.boolean_or("network", false)) c.dds.transport = DdsTransport::kNetwork;
    }
    if (dds.has("peers")) {
      c.dds.peers = dds.strings(
          "peers", kMaxDdsAddresses,
          [](const std::string& p) { return transport::parse_peer(p).has_value(); },
          transport::kPeerRule);
    }
    if (dds.has("interfaces")) {
      c.dds.interfaces = dds.strings(
          "interfaces", kMaxDdsAddresses,
          [](const std::string& i) { return transport::valid_interface(i); },
          transport::kInterfaceRule);
    }
    if (!c.dds.profiles_file.empty() && c.dds.transport != DdsTransport::kLocal) {
      dds.fail(dds.has("transport") ? "transport" : "network",
               "must be left out with dds.profiles_file: the profile sets the transports");
    }
    const bool code_local = c.dds.profiles_file.empty() && c.dds.transport == DdsTransport::kLocal;
    if (code_local && !c.dds.peers.empty()) {
      dds.fail("peers", "needs dds.transport \"udp\" or \"network\" (or dds.profiles_file)");
    }
    if (code_local && !c.dds.interfaces.empty()) {
      dds.fail("interfaces", "needs dds.transport \"udp\" or \"network\" (or dds.profiles_file)");
    }
    if (dds.has("security")) {
      const Section security = dds.section("security", {"directory"});
      c.dds.security_dir = security.path("directory");
      if (c.dds.security_dir.empty()) {
        security.fail("directory", "must name the vehicle's identity directory (helmtune-certs)");
      }
    }
  }
  c.dds.network = c.dds.transport == DdsTransport::kNetwork;
  c.dds.profiles_file = resolve(c.dds.profiles_file, source_name);
  c.dds.security_dir = resolve(c.dds.security_dir, source_name);
  if (top.has("recording")) {
    const Section rec =
        top.section("recording", {"enabled", "directory", "rotate_mb", "rotate_minutes",
                                  "min_free_mb", "max_total_mb", "compression"});
    c.recording.enabled = rec.boolean_or("enabled", c.recording.enabled);
    c.recording.directory = rec.path_or("directory", c.recording.directory);
    c.recording.rotate_mb =
        rec.number_or("rotate_mb", c.recording.rotate_mb, open_closed(0.0, 1e6));
    c.recording.rotate_minutes =
        rec.number_or("rotate_minutes", c.recording.rotate_minutes, open_closed(0.0, 1440.0));
    c.recording.min_free_mb =
        rec.number_or("min_free_mb", c.recording.min_free_mb, closed(0.0, 1e7));
    c.recording.max_total_mb =
        rec.number_or("max_total_mb", c.recording.max_total_mb, closed(0.0, 1e7));
    // A cap below one file would delete every older file at each rotation.
    if (c.recording.max_total_mb > 0.0 && c.recording.max_total_mb < c.recording.rotate_mb) {
      rec.fail("max_total_mb", "must be 0 (no cap) or at least recording.rotate_mb (" +
                                   format_number(c.recording.rotate_mb) + ")");
    }
    c.recording.compression =
        rec.choice_or<RecordingCompression>("compression", c.recording.compression,
                                            {{"zstd", RecordingCompression::kZstd},
                                             {"lz4", RecordingCompression::kLz4},
                                             {"none", RecordingCompression::kNone}});
  }
  c.recording.directory = resolve(c.recording.directory, source_name);
  c.source_text = json_text;

  // A backstop: the key ranges above are at least as strict as the common validators, so a
  // message from one of these means the two have drifted apart.
  try {
    a.validate();
    if (top.has("simulation")) v.validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source_name + ": " + e.what());
  }
  return c;
}

void apply_overrides(AgentConfig& config, const ConfigOverrides& o) {
  const auto refuse = [](const char* option, const std::string& rule, const json& got) {
    throw ConfigError(std::string(option) + " " + rule + ", got " + shown(got));
  };
  const auto path = [&refuse](const char* option, const std::string& p) {
    if (p.empty()) refuse(option, kPathRule, json(p));
    std::error_code ec;
    const std::filesystem::path cwd = std::filesystem::current_path(ec);
    if (ec) throw ConfigError(std::string(option) + ": " + ec.message());
    return resolve(p, cwd);
  };
  if (o.domain_id && (*o.domain_id < kDomainMin || *o.domain_id > kDomainMax)) {
    refuse("--domain", integer_rule(kDomainMin, kDomainMax), json(*o.domain_id));
  }
  if (o.vehicle_id && !valid_vehicle_id(*o.vehicle_id)) {
    refuse("--vehicle", kVehicleIdRule, json(*o.vehicle_id));
  }
  std::string state_dir, record_dir;
  if (o.state_dir) state_dir = path("--state-dir", *o.state_dir);
  if (o.record_dir) record_dir = path("--record-dir", *o.record_dir);

  const auto addresses = [&refuse](const char* option, const std::vector<std::string>& list,
                                   auto&& valid, const char* rule) {
    if (list.size() > kMaxDdsAddresses) {
      refuse(option, "may be given at most " + std::to_string(kMaxDdsAddresses) + " times",
             json(list.size()));
    }
    for (const std::string& item : list) {
      if (!valid(item)) refuse(option, rule, json(item));
    }
  };
  if (o.peers) {
    addresses(
        "--peer", *o.peers,
        [](const std::string& p) { return transport::parse_peer(p).has_value(); },
        transport::kPeerRule);
  }
  if (o.interfaces) {
    addresses(
        "--interface", *o.interfaces,
        [](const std::string& i) { return transport::valid_interface(i); },
        transport::kInterfaceRule);
  }
  if (o.profile && o.profile->empty()) {
    refuse("--profile", "must be a non-empty profile name", json(*o.profile));
  }
  std::string profiles_file, security_dir;
  if (o.profiles_file) profiles_file = path("--profiles", *o.profiles_file);
  if (o.security_dir) security_dir = path("--security", *o.security_dir);

  if (o.domain_id) config.dds.domain_id = *o.domain_id;
  DdsConfig& dds = config.dds;
  if (o.transport) {
    dds.transport = *o.transport;
    dds.profiles_file.clear();
  }
  if (o.profiles_file) {
    dds.profiles_file = profiles_file;
    dds.transport = DdsTransport::kLocal;
  }
  if (o.profile) dds.profile = *o.profile;
  if (o.security_dir) dds.security_dir = security_dir;
  if (o.peers) dds.peers = *o.peers;
  if (o.interfaces) dds.interfaces = *o.interfaces;
  if ((o.peers || o.interfaces) && dds.profiles_file.empty() &&
      dds.transport == DdsTransport::kLocal) {
    dds.transport = DdsTransport::kUdp;
  }
  dds.network = dds.transport == DdsTransport::kNetwork;
  if (o.vehicle_id) config.vehicle_id = *o.vehicle_id;
  if (o.state_dir) config.state_dir = state_dir;
  if (o.record_dir) config.recording.directory = record_dir;
  if (o.no_record) config.recording.enabled = false;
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
