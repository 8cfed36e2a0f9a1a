#include "experiment.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <limits>
#include <map>
#include <ostream>
#include <set>
#include <sstream>
#include <string_view>
#include <system_error>

#include "fields.hpp"
#include "helmtune/mcap/mcap.hpp"

namespace helmtune::log {
namespace {

constexpr double kMaxAngleRad = 3.141592653589793;  // a rudder angle beyond this is not one

std::string num(double v) {
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), res.ptr);
}

// What is wrong with a sample: the field (CSV column name) and why; empty when fine.
struct Problem {
  std::string field;
  std::string text;
  explicit operator bool() const { return !field.empty(); }
};

Problem check(const RecordedCompass& c, const RecordedCompass* prev) {
  if (!std::isfinite(c.stamp_s)) return {"t_s", "the stamp is not a finite number"};
  if (!std::isfinite(c.heading_rad)) return {"heading_rad", "the heading is not a finite number"};
  if (prev != nullptr && !(c.stamp_s > prev->stamp_s)) {
    return {"t_s",
            num(c.stamp_s) + " is not after the previous compass sample's " + num(prev->stamp_s)};
  }
  return {};
}

Problem check(const RecordedStep& s, const RecordedStep* prev) {
  if (!std::isfinite(s.t_s)) return {"t_s", "the time is not a finite number"};
  if (prev != nullptr && !(s.t_s > prev->t_s)) {
    return {"t_s", num(s.t_s) + " is not after the previous step's " + num(prev->t_s)};
  }
  if (!(std::abs(s.command_rad) <= kMaxAngleRad)) {
    return {"command_rad", num(s.command_rad) + " is not a rudder angle in [-pi, pi]"};
  }
  if (!(std::abs(s.applied_rad) <= kMaxAngleRad)) {
    return {"applied_rad", num(s.applied_rad) + " is not a rudder angle in [-pi, pi]"};
  }
  if (!(std::isfinite(s.propeller_n2) && s.propeller_n2 > 0.0)) {
    return {"propeller_n2", num(s.propeller_n2) + " is not a finite n^2 > 0"};
  }
  return {};
}

// The scalars; the field is the IDL (and CSV key) name.
Problem check_scalars(const RecordedExperiment& e) {
  try {
    e.actuator.validate();
  } catch (const std::invalid_argument& err) {
    const std::string what = err.what();
    for (const char* f : {"rudder_max_rad", "rudder_rate_rps", "compass_delay_s"}) {
      if (what.find(f) != std::string::npos) return {f, what};
    }
    return {"rudder_max_rad", what};
  }
  if (!(std::isfinite(e.propeller_n2) && e.propeller_n2 > 0.0)) {
    return {"propeller_n2", "must be finite and > 0, got " + num(e.propeller_n2)};
  }
  if (!(e.relay_rudder_rad > 0.0 && e.relay_rudder_rad <= e.actuator.rudder_max_rad)) {
    return {"relay_rudder_rad",
            "must be in (0, rudder_max_rad = " + num(e.actuator.rudder_max_rad) + "], got " +
                num(e.relay_rudder_rad)};
  }
  if (!(std::isfinite(e.relay_hysteresis_rad) && e.relay_hysteresis_rad >= 0.0)) {
    return {"relay_hysteresis_rad", "must be finite and >= 0, got " + num(e.relay_hysteresis_rad)};
  }
  const std::pair<const char*, double> finite[] = {{"reference_rad", e.reference_rad},
                                                   {"start_time_s", e.start_time_s},
                                                   {"initial_rudder_rad", e.initial_rudder_rad}};
  for (const auto& [name, v] : finite) {
    if (!std::isfinite(v)) return {name, "must be a finite number, got " + num(v)};
  }
  if (e.measurement_valid) {
    const OscillationMeasurement& m = e.measurement;
    const std::pair<const char*, double> measured[] = {
        {"relay_torque", m.relay_torque},   {"hysteresis_measured_rad", m.hysteresis_rad},
        {"amplitude_rad", m.amplitude_rad}, {"offset_rad", m.offset_rad},
        {"time_high_s", m.time_high_s},     {"time_low_s", m.time_low_s},
        {"mean_rate_sq", m.mean_rate_sq}};
    for (const auto& [name, v] : measured) {
      if (!std::isfinite(v)) {
        return {name, "must be a finite number when measurement_valid is true, got " + num(v)};
      }
    }
  }
  return {};
}

std::optional<msg::IdentificationPhase> phase_from_name(std::string_view name) {
  return describe::parse<msg::IdentificationPhase>(name);
}

// IDL sequence names of the sample fields.
std::string compass_field(const std::string& column) {
  return column == "t_s" ? "compass_stamp_s" : "compass_" + column;
}
std::string step_field(const std::string& column) {
  return column == "t_s" ? "step_time_s" : "step_" + column;
}

}  // namespace

CsvError::CsvError(int line, int column, const std::string& what)
    : std::runtime_error(what), line_(line), column_(column) {}

RecordedExperiment from_msg(const msg::ExperimentData& m) {
  const std::string where = "experiment " + std::to_string(m.experiment_id()) + ": ";
  auto fail = [&](const std::string& text) { throw std::runtime_error(where + text); };
  RecordedExperiment e;
  e.vehicle_id = m.vehicle_id();
  e.experiment_id = m.experiment_id();
  e.phase = enum_name(m.phase());
  e.reason = m.reason();
  e.actuator = {m.rudder_max_rad(), m.rudder_rate_rps(), m.compass_delay_s()};
  e.propeller_n2 = m.propeller_n2();
  e.relay_rudder_rad = m.relay_rudder_rad();
  e.relay_hysteresis_rad = m.relay_hysteresis_rad();
  e.reference_rad = m.reference_rad();
  e.start_time_s = m.start_time_s();
  e.initial_rudder_rad = m.initial_rudder_rad();
  e.truncated = m.truncated();
  e.measurement_valid = m.measurement_valid();
  e.measurement = {m.relay_torque(),  m.hysteresis_measured_rad(),
                   m.amplitude_rad(), m.offset_rad(),
                   m.time_high_s(),   m.time_low_s(),
                   m.mean_rate_sq()};
  if (!phase_from_name(e.phase)) fail("phase " + e.phase + " is not an IdentificationPhase");
  if (const Problem p = check_scalars(e)) fail(p.field + " " + p.text);

  const std::size_t nc = m.compass_stamp_s().size();
  if (m.compass_heading_rad().size() != nc) {
    fail("compass_stamp_s holds " + std::to_string(nc) + " samples but compass_heading_rad " +
         std::to_string(m.compass_heading_rad().size()));
  }
  const std::size_t ns = m.step_time_s().size();
  const std::pair<const char*, std::size_t> lengths[] = {
      {"step_command_rad", m.step_command_rad().size()},
      {"step_applied_rad", m.step_applied_rad().size()},
      {"step_applied_reported", m.step_applied_reported().size()},
      {"step_propeller_n2", m.step_propeller_n2().size()}};
  for (const auto& [name, n] : lengths) {
    if (n != ns) {
      fail("step_time_s holds " + std::to_string(ns) + " steps but " + name + " " +
           std::to_string(n));
    }
  }
  e.compass.reserve(nc);
  for (std::size_t i = 0; i < nc; ++i) {
    e.compass.push_back({m.compass_stamp_s()[i], m.compass_heading_rad()[i]});
    if (const Problem p = check(e.compass.back(), i > 0 ? &e.compass[i - 1] : nullptr)) {
      fail(compass_field(p.field) + "[" + std::to_string(i) + "]: " + p.text);
    }
  }
  e.steps.reserve(ns);
  for (std::size_t i = 0; i < ns; ++i) {
    e.steps.push_back({m.step_time_s()[i], m.step_command_rad()[i], m.step_applied_rad()[i],
                       static_cast<bool>(m.step_applied_reported()[i]), m.step_propeller_n2()[i]});
    if (const Problem p = check(e.steps.back(), i > 0 ? &e.steps[i - 1] : nullptr)) {
      fail(step_field(p.field) + "[" + std::to_string(i) + "]: " + p.text);
    }
  }
  return e;
}

msg::ExperimentData to_msg(const RecordedExperiment& e, std::int64_t stamp_ns) {
  msg::ExperimentData m;
  m.vehicle_id(e.vehicle_id);
  m.stamp_ns(stamp_ns);
  m.experiment_id(e.experiment_id);
  m.phase(phase_from_name(e.phase).value_or(msg::PHASE_FAILED));
  m.reason(e.reason);
  m.rudder_max_rad(e.actuator.rudder_max_rad);
  m.rudder_rate_rps(e.actuator.rudder_rate_rps);
  m.compass_delay_s(e.actuator.compass_delay_s);
  m.propeller_n2(e.propeller_n2);
  m.relay_rudder_rad(e.relay_rudder_rad);
  m.relay_hysteresis_rad(e.relay_hysteresis_rad);
  m.reference_rad(e.reference_rad);
  m.start_time_s(e.start_time_s);
  m.initial_rudder_rad(e.initial_rudder_rad);
  m.truncated(e.truncated);
  m.measurement_valid(e.measurement_valid);
  m.relay_torque(e.measurement.relay_torque);
  m.hysteresis_measured_rad(e.measurement.hysteresis_rad);
  m.amplitude_rad(e.measurement.amplitude_rad);
  m.offset_rad(e.measurement.offset_rad);
  m.time_high_s(e.measurement.time_high_s);
  m.time_low_s(e.measurement.time_low_s);
  m.mean_rate_sq(e.measurement.mean_rate_sq);
  for (const RecordedCompass& c : e.compass) {
    m.compass_stamp_s().push_back(c.stamp_s);
    m.compass_heading_rad().push_back(c.heading_rad);
  }
  for (const RecordedStep& s : e.steps) {
    m.step_time_s().push_back(s.t_s);
    m.step_command_rad().push_back(s.command_rad);
    m.step_applied_rad().push_back(s.applied_rad);
    m.step_applied_reported().push_back(s.applied_reported);
    m.step_propeller_n2().push_back(s.propeller_n2);
  }
  return m;
}

ExperimentRecord to_record(const RecordedExperiment& e, std::vector<std::string>* warnings) {
  ExperimentRecord rec(std::max<std::size_t>(e.steps.size(), 1),
                       std::max<std::size_t>(e.compass.size(), 1));
  rec.start(e.start_time_s, e.reference_rad, e.initial_rudder_rad, e.actuator);
  for (const RecordedCompass& c : e.compass) rec.add_compass(c.stamp_s, c.heading_rad);
  for (const RecordedStep& s : e.steps) {
    rec.add_step(s.t_s, s.command_rad, s.propeller_n2,
                 s.applied_reported ? s.applied_rad : std::numeric_limits<double>::quiet_NaN());
  }
  if (warnings == nullptr) return rec;
  if (rec.steps().size() != e.steps.size() || rec.compass().size() != e.compass.size()) {
    warnings->push_back("the record took " + std::to_string(rec.steps().size()) + " of " +
                        std::to_string(e.steps.size()) + " steps and " +
                        std::to_string(rec.compass().size()) + " of " +
                        std::to_string(e.compass.size()) + " compass samples");
  }
  std::size_t differ = 0, first = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < rec.steps().size() && i < e.steps.size(); ++i) {
    const double d = std::abs(rec.steps()[i].applied_rad - e.steps[i].applied_rad);
    if (!(d <= 1e-9)) {
      if (differ++ == 0) first = i;
      worst = std::max(worst, d);
    }
  }
  if (differ > 0) {
    warnings->push_back(std::to_string(differ) + " steps (the first is step " +
                        std::to_string(first) + ") have an applied_rad up to " + num(worst) +
                        " rad away from the servo model of the record's actuator; the model's "
                        "angles are used");
  }
  return rec;
}

// ---------------------------------------------------------------------------------------
// CSV

namespace {

// The `# key = value` lines, in the order written.
constexpr const char* kKeys[] = {"vehicle_id",
                                 "experiment_id",
                                 "phase",
                                 "reason",
                                 "rudder_max_rad",
                                 "rudder_rate_rps",
                                 "compass_delay_s",
                                 "propeller_n2",
                                 "relay_rudder_rad",
                                 "relay_hysteresis_rad",
                                 "reference_rad",
                                 "start_time_s",
                                 "initial_rudder_rad",
                                 "truncated",
                                 "measurement_valid",
                                 "relay_torque",
                                 "hysteresis_measured_rad",
                                 "amplitude_rad",
                                 "offset_rad",
                                 "time_high_s",
                                 "time_low_s",
                                 "mean_rate_sq",
                                 "compass_samples",
                                 "steps"};

constexpr int kColumns = static_cast<int>(std::size(kExperimentCsvColumns));

std::string one_line(const std::string& text) {
  std::string out = text;
  for (char& c : out) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t from = 0;
  for (;;) {
    const std::size_t comma = line.find(',', from);
    out.push_back(line.substr(from, comma == std::string_view::npos ? comma : comma - from));
    if (comma == std::string_view::npos) return out;
    from = comma + 1;
  }
}

// Any double from_chars reads whole (nan and inf included: the caller checks the range).
std::optional<double> parse_double(std::string_view text) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
  return v;
}

std::string in_quotes(std::string_view text) { return "'" + std::string(text) + "'"; }

[[noreturn]] void cell_error(int line, int column, const std::string& text) {
  throw CsvError(line, column,
                 "line " + std::to_string(line) + ", column " + std::to_string(column) + " (" +
                     kExperimentCsvColumns[column - 1] + "): " + text);
}

[[noreturn]] void line_error(int line, const std::string& text) {
  throw CsvError(line, 0, "line " + std::to_string(line) + ": " + text);
}

struct KeyValue {
  int line = 0;
  std::string value;
};

class Header {
 public:
  void add(int line, std::string_view key, std::string_view value) {
    if (std::find(std::begin(kKeys), std::end(kKeys), key) == std::end(kKeys)) {
      std::string known;
      for (const char* k : kKeys) known += (known.empty() ? "" : ", ") + std::string(k);
      line_error(line, "unknown key " + in_quotes(key) + " (the keys are " + known + ")");
    }
    const auto [it, inserted] =
        values_.emplace(std::string(key), KeyValue{line, std::string(value)});
    if (!inserted) {
      line_error(line, "key " + in_quotes(key) + " given twice (first on line " +
                           std::to_string(it->second.line) + ")");
    }
  }

  // The entry of a required key; `header_line` is where the table starts.
  const KeyValue& at(const std::string& key, int header_line) const {
    const auto it = values_.find(key);
    if (it == values_.end()) {
      line_error(header_line, "the '# " + key + " = ...' line is missing before the table header");
    }
    return it->second;
  }
  std::string text(const std::string& key, int h) const { return at(key, h).value; }
  double number(const std::string& key, int h) const {
    const KeyValue& kv = at(key, h);
    const auto v = parse_double(kv.value);
    if (!v) line_error(kv.line, key + ": " + in_quotes(kv.value) + " is not a number");
    return *v;
  }
  bool boolean(const std::string& key, int h) const {
    const KeyValue& kv = at(key, h);
    if (kv.value == "true") return true;
    if (kv.value == "false") return false;
    line_error(kv.line, key + ": " + in_quotes(kv.value) + " is neither true nor false");
  }
  std::uint64_t count(const std::string& key, int h, std::uint64_t max) const {
    const KeyValue& kv = at(key, h);
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(kv.value.data(), kv.value.data() + kv.value.size(), v);
    if (ec != std::errc() || end != kv.value.data() + kv.value.size() || kv.value.empty() ||
        v > max) {
      line_error(kv.line, key + ": " + in_quotes(kv.value) + " is not a whole number in [0, " +
                              std::to_string(max) + "]");
    }
    return v;
  }
  int line_of(const std::string& key) const {
    const auto it = values_.find(key);
    return it == values_.end() ? 0 : it->second.line;
  }

 private:
  std::map<std::string, KeyValue, std::less<>> values_;
};

}  // namespace

void write_experiment_csv(const RecordedExperiment& e, std::ostream& out) {
  const OscillationMeasurement& m = e.measurement;
  out << kExperimentCsvMagic << "\n";
  auto kv = [&](const char* key, const std::string& value) {
    out << "# " << key << " = " << value << "\n";
  };
  auto flag = [](bool b) { return std::string(b ? "true" : "false"); };
  kv("vehicle_id", one_line(e.vehicle_id));
  kv("experiment_id", std::to_string(e.experiment_id));
  kv("phase", e.phase);
  kv("reason", one_line(e.reason));
  kv("rudder_max_rad", num(e.actuator.rudder_max_rad));
  kv("rudder_rate_rps", num(e.actuator.rudder_rate_rps));
  kv("compass_delay_s", num(e.actuator.compass_delay_s));
  kv("propeller_n2", num(e.propeller_n2));
  kv("relay_rudder_rad", num(e.relay_rudder_rad));
  kv("relay_hysteresis_rad", num(e.relay_hysteresis_rad));
  kv("reference_rad", num(e.reference_rad));
  kv("start_time_s", num(e.start_time_s));
  kv("initial_rudder_rad", num(e.initial_rudder_rad));
  kv("truncated", flag(e.truncated));
  kv("measurement_valid", flag(e.measurement_valid));
  kv("relay_torque", num(m.relay_torque));
  kv("hysteresis_measured_rad", num(m.hysteresis_rad));
  kv("amplitude_rad", num(m.amplitude_rad));
  kv("offset_rad", num(m.offset_rad));
  kv("time_high_s", num(m.time_high_s));
  kv("time_low_s", num(m.time_low_s));
  kv("mean_rate_sq", num(m.mean_rate_sq));
  kv("compass_samples", std::to_string(e.compass.size()));
  kv("steps", std::to_string(e.steps.size()));
  for (int c = 0; c < kColumns; ++c) out << (c ? "," : "") << kExperimentCsvColumns[c];
  out << "\n";
  // Both kinds merged by time; a step before a compass sample of the same time.
  std::size_t i = 0, k = 0;
  while (i < e.compass.size() || k < e.steps.size()) {
    if (k < e.steps.size() && (i == e.compass.size() || e.steps[k].t_s <= e.compass[i].stamp_s)) {
      const RecordedStep& s = e.steps[k++];
      out << "step," << num(s.t_s) << ",," << num(s.command_rad) << "," << num(s.applied_rad) << ","
          << flag(s.applied_reported) << "," << num(s.propeller_n2) << "\n";
    } else {
      const RecordedCompass& c = e.compass[i++];
      out << "compass," << num(c.stamp_s) << "," << num(c.heading_rad) << ",,,,\n";
    }
  }
}

RecordedExperiment read_experiment_csv(std::istream& in) {
  int line_no = 0;
  auto next_line = [&](std::string& line) {
    if (!std::getline(in, line)) return false;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  };
  std::string line;
  if (!next_line(line)) line_error(1, "empty file: not a helmtune experiment CSV");
  if (line != kExperimentCsvMagic) {
    line_error(1, std::string("not a helmtune experiment CSV: the first line must be '") +
                      kExperimentCsvMagic + "', got " + in_quotes(line.substr(0, 80)));
  }

  Header header;
  int header_line = 0;
  while (next_line(line)) {
    if (trim(line).empty()) continue;
    if (line[0] != '#') {
      header_line = line_no;
      break;
    }
    const std::string_view body(std::string_view(line).substr(1));
    const std::size_t eq = body.find('=');
    if (eq == std::string_view::npos) line_error(line_no, "expected '# key = value'");
    header.add(line_no, trim(body.substr(0, eq)), trim(body.substr(eq + 1)));
  }
  if (header_line == 0) {
    line_error(line_no + 1, "the file ends before the table header");
  }
  const std::vector<std::string_view> names = split(line);
  for (int c = 0; c < kColumns; ++c) {
    if (c >= static_cast<int>(names.size())) {
      line_error(header_line, "the table header has " + std::to_string(names.size()) +
                                  " columns, expected " + std::to_string(kColumns));
    }
    if (trim(names[c]) != kExperimentCsvColumns[c]) {
      cell_error(header_line, c + 1, "the header names " + in_quotes(names[c]) + " here");
    }
  }
  if (static_cast<int>(names.size()) != kColumns) {
    line_error(header_line, "the table header has " + std::to_string(names.size()) +
                                " columns, expected " + std::to_string(kColumns));
  }

  const int h = header_line;
  RecordedExperiment e;
  e.vehicle_id = header.text("vehicle_id", h);
  e.experiment_id = static_cast<std::uint32_t>(header.count("experiment_id", h, 0xffffffffu));
  e.phase = header.text("phase", h);
  if (!phase_from_name(e.phase)) {
    line_error(header.line_of("phase"), "phase: " + in_quotes(e.phase) +
                                            " is not an IdentificationPhase (PHASE_IDENTIFIED, "
                                            "PHASE_FAILED, PHASE_ABORTED, ...)");
  }
  e.reason = header.text("reason", h);
  e.actuator = {header.number("rudder_max_rad", h), header.number("rudder_rate_rps", h),
                header.number("compass_delay_s", h)};
  e.propeller_n2 = header.number("propeller_n2", h);
  e.relay_rudder_rad = header.number("relay_rudder_rad", h);
  e.relay_hysteresis_rad = header.number("relay_hysteresis_rad", h);
  e.reference_rad = header.number("reference_rad", h);
  e.start_time_s = header.number("start_time_s", h);
  e.initial_rudder_rad = header.number("initial_rudder_rad", h);
  e.truncated = header.boolean("truncated", h);
  e.measurement_valid = header.boolean("measurement_valid", h);
  e.measurement = {header.number("relay_torque", h),  header.number("hysteresis_measured_rad", h),
                   header.number("amplitude_rad", h), header.number("offset_rad", h),
                   header.number("time_high_s", h),   header.number("time_low_s", h),
                   header.number("mean_rate_sq", h)};
  if (const Problem p = check_scalars(e))
    line_error(header.line_of(p.field), p.field + ": " + p.text);
  const std::uint64_t want_compass = header.count("compass_samples", h, 1u << 24);
  const std::uint64_t want_steps = header.count("steps", h, 1u << 24);
  e.compass.reserve(want_compass);
  e.steps.reserve(want_steps);

  auto number_cell = [&](const std::vector<std::string_view>& f, int column) {
    const std::string_view text = trim(f[column - 1]);
    if (text.empty()) cell_error(line_no, column, "empty: a number is needed");
    const auto v = parse_double(text);
    if (!v) cell_error(line_no, column, in_quotes(text) + " is not a number");
    if (!std::isfinite(*v))
      cell_error(line_no, column, in_quotes(text) + " is not a finite number");
    return *v;
  };
  auto column_of = [](const std::string& name) {
    for (int c = 0; c < kColumns; ++c) {
      if (name == kExperimentCsvColumns[c]) return c + 1;
    }
    return 1;
  };
  while (next_line(line)) {
    if (trim(line).empty()) continue;
    if (line[0] == '#') line_error(line_no, "'#' lines belong before the table header");
    const std::vector<std::string_view> f = split(line);
    if (static_cast<int>(f.size()) != kColumns) {
      line_error(line_no, std::to_string(f.size()) + " fields, expected " +
                              std::to_string(kColumns) + " (" + line.substr(0, 80) + ")");
    }
    const std::string_view kind = trim(f[0]);
    const bool compass = kind == "compass";
    if (!compass && kind != "step") {
      cell_error(line_no, 1, in_quotes(kind) + " is neither 'compass' nor 'step'");
    }
    // The cells of the other kind stay empty.
    for (int c = 3; c <= kColumns; ++c) {
      const bool used = compass ? c == 3 : c != 3;
      if (!used && !trim(f[c - 1]).empty()) {
        cell_error(line_no, c,
                   std::string("must be empty on a ") + (compass ? "compass" : "step") +
                       " row, got " + in_quotes(f[c - 1]));
      }
    }
    if (compass) {
      if (e.compass.size() >= want_compass) {
        line_error(line_no,
                   "more compass rows than compass_samples = " + std::to_string(want_compass) +
                       " (line " + std::to_string(header.line_of("compass_samples")) + ")");
      }
      const RecordedCompass c{number_cell(f, 2), number_cell(f, 3)};
      if (const Problem p = check(c, e.compass.empty() ? nullptr : &e.compass.back())) {
        cell_error(line_no, column_of(p.field), p.text);
      }
      e.compass.push_back(c);
    } else {
      if (e.steps.size() >= want_steps) {
        line_error(line_no, "more step rows than steps = " + std::to_string(want_steps) +
                                " (line " + std::to_string(header.line_of("steps")) + ")");
      }
      RecordedStep s;
      s.t_s = number_cell(f, 2);
      s.command_rad = number_cell(f, 4);
      s.applied_rad = number_cell(f, 5);
      const std::string_view reported = trim(f[5]);
      if (reported != "true" && reported != "false") {
        cell_error(line_no, 6, in_quotes(reported) + " is neither true nor false");
      }
      s.applied_reported = reported == "true";
      s.propeller_n2 = number_cell(f, 7);
      if (const Problem p = check(s, e.steps.empty() ? nullptr : &e.steps.back())) {
        cell_error(line_no, column_of(p.field), p.text);
      }
      e.steps.push_back(s);
    }
  }
  if (in.bad()) line_error(line_no, "read error");
  if (e.compass.size() != want_compass || e.steps.size() != want_steps) {
    line_error(line_no + 1, "the table ends with " + std::to_string(e.steps.size()) + " of the " +
                                std::to_string(want_steps) + " step rows and " +
                                std::to_string(e.compass.size()) + " of the " +
                                std::to_string(want_compass) +
                                " compass rows the header declares: the file is cut off");
  }
  return e;
}

void write_experiment_csv(const RecordedExperiment& e, const std::filesystem::path& file) {
  if (file.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(file.parent_path(), ec);
  }
  std::ofstream out(file);
  if (!out) throw std::runtime_error(file.string() + ": cannot be written");
  write_experiment_csv(e, out);
  out.flush();
  if (!out) throw std::runtime_error(file.string() + ": writing failed");
}

RecordedExperiment read_experiment_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot be opened");
  try {
    return read_experiment_csv(in);
  } catch (const CsvError& e) {
    throw CsvError(e.line(), e.column(), file.string() + ": " + e.what());
  }
}

// ---------------------------------------------------------------------------------------
// Recordings

bool is_mcap(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  char magic[8] = {};
  in.read(magic, sizeof magic);
  return in.gcount() == 8 && std::string_view(magic, 8) == std::string_view("\x89MCAP0\r\n", 8);
}

RecordedExperiments read_experiments(const std::filesystem::path& mcap_file) {
  mcap::Reader reader;
  reader.open(mcap_file);
  RecordedExperiments out;
  std::set<std::uint16_t> channels;
  for (const auto& [id, channel] : reader.channels()) {
    if (channel_type(channel, reader.schemas()) == transport::MessageType::kExperimentData) {
      channels.insert(id);
    }
  }
  mcap::MessageCursor cursor = reader.messages();
  while (auto m = cursor.next()) {
    if (channels.count(m->channel_id) == 0) continue;
    msg::ExperimentData d;
    if (!transport::from_cdr(m->data.data(), m->data.size(), d)) {
      out.warnings.push_back(undecodable(reader.channels().at(m->channel_id), *m));
      continue;
    }
    try {
      out.experiments.push_back(from_msg(d));
    } catch (const std::exception& e) {
      out.warnings.push_back(std::string(e.what()) + "; that record is skipped");
    }
  }
  for (const mcap::Warning& w : reader.warnings()) out.warnings.push_back(w.text);
  return out;
}

LoadedExperiment load_experiment(const std::filesystem::path& file,
                                 std::optional<std::uint32_t> id) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw std::runtime_error(file.string() + ": no such file");
  }
  LoadedExperiment out;
  if (!is_mcap(file)) {
    out.experiment = read_experiment_csv(file);
    if (id && *id != out.experiment.experiment_id) {
      throw std::runtime_error(file.string() + ": the CSV holds experiment " +
                               std::to_string(out.experiment.experiment_id) + ", not " +
                               std::to_string(*id));
    }
  } else {
    RecordedExperiments all = read_experiments(file);
    out.warnings = all.warnings;
    const RecordedExperiment* chosen = nullptr;
    std::string ids;
    for (const RecordedExperiment& e : all.experiments) {
      if (!id || e.experiment_id == *id) chosen = &e;  // the last of that id
      ids += (ids.empty() ? "" : ", ") + std::to_string(e.experiment_id);
    }
    if (chosen == nullptr) {
      std::string why = file.string() + ": " +
                        (id ? "no experiment " + std::to_string(*id) + " in the file"
                            : std::string("no experiment record (helmtune/experiment_data) in "
                                          "the file"));
      if (!all.experiments.empty()) {
        why += std::string("; it holds the records of experiment") +
               (all.experiments.size() > 1 ? "s " : " ") + ids;
      }
      if (!all.warnings.empty()) {
        why += "; the file is cut off or damaged, and a record written after that is lost:";
        for (const std::string& w : all.warnings) why += " " + w + ";";
        why.pop_back();
      }
      throw std::runtime_error(why);
    }
    if (!id && all.experiments.size() > 1) {
      out.note = "experiment " + std::to_string(chosen->experiment_id) + ", the last of " + ids +
                 " (--experiment N for another)";
    }
    out.experiment = *chosen;
  }
  if (out.experiment.truncated) {
    out.warnings.push_back(
        "the record filled up before the experiment ended (truncated): "
        "only its first part is identified");
  }
  return out;
}

}  // namespace helmtune::log
