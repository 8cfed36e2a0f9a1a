#include "ctl.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

namespace helmtune::ctl {

namespace {

using nlohmann::json;
using nlohmann::ordered_json;

std::string fixed(double value, int decimals) {
  std::array<char, 64> buffer{};
  std::snprintf(buffer.data(), buffer.size(), "%.*f", decimals, value);
  return buffer.data();
}

std::string general(double value) {
  std::array<char, 64> buffer{};
  std::snprintf(buffer.data(), buffer.size(), "%.6g", value);
  return buffer.data();
}

std::string deg(double rad, int decimals = 2) { return fixed(rad_to_deg(rad), decimals); }

// A heading in [0, 360) degrees, as a compass shows it.
std::string heading_deg(double rad) {
  double value = std::fmod(rad_to_deg(rad), 360.0);
  if (value < 0.0) value += 360.0;
  std::string text = fixed(value, 2);
  return text == "360.00" ? "0.00" : text;
}

std::string seconds(std::int64_t ns) { return fixed(static_cast<double>(ns) * 1e-9, 3); }

std::string percent(double fraction) { return fixed(fraction * 100.0, 1) + "%"; }

// Strings are quoted (with \" and \\ escaped) so that a reason with spaces stays one value.
std::string quote_value(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  out += '"';
  return out;
}

class Line {
 public:
  explicit Line(std::string_view topic) : text_(topic) {}
  Line& add(std::string_view key, std::string_view value) {
    text_ += ' ';
    text_ += key;
    text_ += '=';
    text_ += value;
    return *this;
  }
  const std::string& str() const { return text_; }

 private:
  std::string text_;
};

void add_gains(Line& line, const msg::GainsSet& g) {
  line.add("k_i", general(g.k_i()))
      .add("k_p", general(g.k_p()))
      .add("k_d", general(g.k_d()))
      .add("drag_comp", general(g.drag_comp()))
      .add("r_limit", deg(g.yaw_rate_limit_rps()))
      .add("bias", general(g.bias_torque()));
}

}  // namespace

double deg_to_rad(double deg) { return deg * (std::numbers::pi / 180.0); }
double rad_to_deg(double rad) { return rad * (180.0 / std::numbers::pi); }

msg::Command make_command(const CommandHeader& header, msg::CommandKind kind) {
  msg::Command command;
  command.vehicle_id(header.vehicle_id);
  command.sender(header.sender);
  command.session(header.session);
  command.command_id(header.command_id);
  command.kind(kind);
  command.heading_rad(0.0);
  command.rudder_rad(0.0);
  command.proposal_id(0);
  command.estimator(msg::ESTIMATOR_EULER_BACKWARD);
  command.relay_rudder_rad(0.0);
  command.hysteresis_rad(0.0);
  command.half_periods_required(0);
  command.spread_threshold(0.0);
  command.time_limit_s(0.0);
  command.safety_band_rad(0.0);
  command.stamp_ns(header.stamp_ns);
  return command;
}

msg::Command set_heading_command(const CommandHeader& header, double heading_deg) {
  msg::Command command = make_command(header, msg::CMD_SET_HEADING);
  command.heading_rad(deg_to_rad(heading_deg));
  return command;
}

msg::Command validate_step_command(const CommandHeader& header, double step_deg) {
  msg::Command command = make_command(header, msg::CMD_VALIDATE_STEP);
  command.heading_rad(deg_to_rad(step_deg));
  return command;
}

msg::Command start_experiment_command(const CommandHeader& header, const ExperimentParams& params) {
  msg::Command command = make_command(header, msg::CMD_START_EXPERIMENT);
  command.relay_rudder_rad(deg_to_rad(params.relay_deg));
  command.hysteresis_rad(deg_to_rad(params.hysteresis_deg));
  command.half_periods_required(params.half_periods);
  command.spread_threshold(params.spread);
  command.time_limit_s(params.time_limit_s);
  command.safety_band_rad(deg_to_rad(params.safety_band_deg));
  return command;
}

msg::Command abort_command(const CommandHeader& header) {
  return make_command(header, msg::CMD_ABORT);
}

msg::Command approve_command(const CommandHeader& header, std::uint32_t proposal_id) {
  msg::Command command = make_command(header, msg::CMD_APPROVE_PROPOSAL);
  command.proposal_id(proposal_id);
  return command;
}

msg::Command reject_command(const CommandHeader& header, std::uint32_t proposal_id) {
  msg::Command command = make_command(header, msg::CMD_REJECT_PROPOSAL);
  command.proposal_id(proposal_id);
  return command;
}

msg::Command set_estimator_command(const CommandHeader& header, msg::Estimator estimator) {
  msg::Command command = make_command(header, msg::CMD_SET_ESTIMATOR);
  command.estimator(estimator);
  return command;
}

msg::Command manual_rudder_command(const CommandHeader& header, double rudder_deg) {
  msg::Command command = make_command(header, msg::CMD_MANUAL_RUDDER);
  command.rudder_rad(deg_to_rad(rudder_deg));
  return command;
}

msg::Command idle_command(const CommandHeader& header) {
  return make_command(header, msg::CMD_IDLE);
}

msg::Heartbeat heartbeat_message(const CommandHeader& header) {
  msg::Heartbeat beat;
  beat.vehicle_id(header.vehicle_id);
  beat.sender(header.sender);
  beat.session(header.session);
  beat.stamp_ns(header.stamp_ns);
  return beat;
}

msg::Command choose_model_command(const CommandHeader& header, std::uint32_t proposal_id,
                                  msg::ModelMethod method) {
  msg::Command command = make_command(header, msg::CMD_CHOOSE_MODEL);
  command.proposal_id(proposal_id);
  command.model_method(method);
  return command;
}

std::optional<msg::ModelMethod> parse_model_method(std::string_view text) {
  std::string lower(text);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (lower == "paper") return msg::METHOD_PAPER_DF;
  if (lower == "corrected") return msg::METHOD_CORRECTED_DF;
  if (lower == "refined") return msg::METHOD_REFINED;
  return std::nullopt;
}

std::optional<msg::Estimator> parse_estimator(std::string_view text) {
  std::string upper(text);
  std::transform(upper.begin(), upper.end(), upper.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  if (upper == "EB") return msg::ESTIMATOR_EULER_BACKWARD;
  if (upper == "KF") return msg::ESTIMATOR_KALMAN;
  return std::nullopt;
}

std::string_view short_name(msg::Estimator estimator) {
  switch (estimator) {
    case msg::ESTIMATOR_EULER_BACKWARD:
      return "EB";
    case msg::ESTIMATOR_KALMAN:
      return "KF";
  }
  return "UNKNOWN";
}

std::string ack_verdict(const msg::CommandAck& ack) {
  std::string line = std::string(to_string(ack.result())) + " " +
                     std::string(to_string(ack.kind())) + " id=" + std::to_string(ack.command_id());
  if (!ack.reason().empty()) line += ": " + ack.reason();
  return line;
}

int ack_exit_code(const msg::CommandAck& ack) {
  switch (ack.result()) {
    case msg::RESULT_ACCEPTED:
      return kExitAccepted;
    case msg::RESULT_EXPIRED:
      return kExitExpired;
    case msg::RESULT_REJECTED:
      break;
  }
  return kExitRejected;
}

bool answers(const msg::CommandAck& ack, const msg::Command& command) {
  return ack.sender() == command.sender() && ack.session() == command.session() &&
         ack.command_id() == command.command_id();
}

std::string_view to_string(Topic topic) { return kTopicNames[static_cast<int>(topic)]; }

std::optional<std::vector<Topic>> parse_topics(std::string_view list) {
  std::vector<Topic> topics;
  while (true) {
    const std::size_t comma = list.find(',');
    const std::string_view name = list.substr(0, comma);
    const auto* found = std::find(std::begin(kTopicNames), std::end(kTopicNames), name);
    if (found == std::end(kTopicNames)) return std::nullopt;
    const auto topic = static_cast<Topic>(found - std::begin(kTopicNames));
    if (std::find(topics.begin(), topics.end(), topic) == topics.end()) topics.push_back(topic);
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return topics;
}

bool vehicle_matches(std::string_view filter, std::string_view vehicle_id) {
  return filter == "*" || filter == vehicle_id;
}

std::string format_line(const msg::Telemetry& m) {
  Line line("telemetry");
  line.add("vehicle", m.vehicle_id())
      .add("t", fixed(m.loop_time_s(), 3))
      .add("mode", to_string(m.mode()))
      .add("hdg", heading_deg(m.heading_rad()))
      .add("ref", heading_deg(m.reference_rad()))
      .add("err", deg(m.heading_error_rad()))
      .add("r", deg(m.yaw_rate_rps()))
      .add("rudder", deg(m.rudder_cmd_rad()))
      .add("relay", to_string(m.relay_state()));
  if (m.relay_state() != msg::RELAY_OFF) {
    line.add("relay_in", deg(m.relay_input_rad()))
        .add("relay_out", deg(m.relay_output_rad()))
        .add("hyst", deg(m.relay_hysteresis_rad()));
  }
  line.add("est", short_name(m.estimator()))
      .add("compass_age", fixed(m.compass_age_s(), 2))
      .add("seq", std::to_string(m.seq()));
  return line.str();
}

std::string format_line(const msg::IdentificationStatus& m) {
  Line line("identification");
  line.add("vehicle", m.vehicle_id())
      .add("t", seconds(m.stamp_ns()))
      .add("exp", std::to_string(m.experiment_id()))
      .add("phase", to_string(m.phase()))
      .add("half_periods", std::to_string(m.half_periods_collected()) + "/" +
                               std::to_string(m.half_periods_required()))
      .add("spread_amp", percent(m.spread_amplitude()))
      .add("spread_period", percent(m.spread_period()))
      .add("spread_hyst", percent(m.spread_hysteresis()))
      .add("threshold", percent(m.spread_threshold()))
      .add("amp", deg(m.amplitude_rad()))
      .add("offset", deg(m.offset_rad()))
      .add("period", fixed(m.period_s(), 2))
      .add("hyst_meas", deg(m.hysteresis_measured_rad()))
      .add("t_high", fixed(m.time_high_s(), 2))
      .add("t_low", fixed(m.time_low_s(), 2))
      .add("bias", general(m.bias_torque()))
      .add("elapsed", fixed(m.elapsed_s(), 1))
      .add("limit", fixed(m.time_limit_s(), 1));
  if (!m.reason().empty()) line.add("reason", quote_value(m.reason()));
  return line.str();
}

std::string format_line(const msg::GainsProposal& m) {
  Line line("proposal");
  line.add("vehicle", m.vehicle_id())
      .add("id", std::to_string(m.proposal_id()))
      .add("exp", std::to_string(m.experiment_id()))
      .add("state", to_string(m.state()))
      .add("method", to_string(m.method()))
      .add("I_r", general(m.inertia()))
      .add("k_rr", general(m.quadratic_drag()))
      .add("k_r", general(m.linear_drag()))
      .add("tau", general(m.bias_torque()))
      .add("omega", general(m.omega_rps()));
  add_gains(line, m.gains());
  line.add("design_omega", general(m.design_frequency_rps()))
      .add("overshoot", fixed(m.predicted_overshoot() * 100.0, 2) + "%")
      .add("first_max", fixed(m.predicted_first_max_s(), 2))
      .add("settling", fixed(m.predicted_settling_s(), 2));
  if (m.refined().available()) {
    const auto interval = [](const msg::ParameterEstimate& e) {
      return "[" + general(e.lower95()) + "," + general(e.upper95()) + "]";
    };
    line.add("I_r_95", interval(m.refined().inertia()))
        .add("k_rr_95", interval(m.refined().quadratic_drag()))
        .add("nrmse", fixed(m.fit().nrmse(), 3));
    if (m.fit().poor()) line.add("fit", "POOR");
  }
  return line.str();
}

namespace {

// One cell of the table: the value, and for an estimate with intervals its 95 % interval.
std::string cell(const msg::ModelEstimate& e, const msg::ParameterEstimate& p) {
  if (!e.available()) return "-";
  std::string s = general(p.value());
  if (e.has_intervals()) s += " [" + general(p.lower95()) + ", " + general(p.upper95()) + "]";
  return s;
}

std::string padded(std::string s, std::size_t width) {
  if (s.size() < width) s.append(width - s.size(), ' ');
  return s;
}

std::string prediction_text(const char* name, const msg::StepPrediction& p) {
  std::ostringstream s;
  s << "  " << name << ": ";
  if (!p.stable()) {
    s << "UNSTABLE";
  } else {
    s << "overshoot " << fixed(p.overshoot() * 100.0, 2) << " %, first max "
      << fixed(p.first_max_s(), 1) << " s (" << fixed(p.first_max_ratio(), 2)
      << " x G_m), settling " << fixed(p.settling_s(), 1) << " s";
  }
  if (p.nominal()) s << " (G_m's figures, loop not simulated)";
  if (p.stable() && p.band_available() && p.band_from_intervals()) {
    s << "; over the 95 % intervals: overshoot " << fixed(p.overshoot_low() * 100.0, 2) << ".."
      << fixed(p.overshoot_high() * 100.0, 2) << " %, first max "
      << fixed(p.first_max_ratio_low(), 2) << ".." << fixed(p.first_max_ratio_high(), 2)
      << " x G_m";
  }
  if (!p.warning().empty()) s << "; " << p.warning();
  if (!p.band_warning().empty() && p.band_warning() != p.warning()) s << "; " << p.band_warning();
  return s.str() + "\n";
}

}  // namespace

std::string format_table(const msg::GainsProposal& m) {
  std::ostringstream out;
  out << "proposal " << m.proposal_id() << " (vehicle " << m.vehicle_id() << ", experiment "
      << m.experiment_id() << ", " << to_string(m.state()) << "): gains from the "
      << to_string(m.method()) << " model, omega " << general(m.omega_rps())
      << " rad/s, design omega " << general(m.design_frequency_rps()) << " rad/s\n";
  const msg::ModelEstimate* est[] = {&m.paper_df(), &m.corrected_df(), &m.refined()};
  const msg::ModelMethod methods[] = {msg::METHOD_PAPER_DF, msg::METHOD_CORRECTED_DF,
                                      msg::METHOD_REFINED};
  constexpr std::size_t kFirst = 18, kColumn = 26;
  out << padded("", kFirst);
  for (int i = 0; i < 3; ++i) {
    std::string head(to_string(methods[i]));
    if (methods[i] == m.method()) head += " *";
    if (methods[i] == msg::METHOD_REFINED) head += " [95 %]";
    out << padded(head, kColumn);
  }
  out << "\n";
  using Getter = const msg::ParameterEstimate& (msg::ModelEstimate::*)() const;
  const std::pair<const char*, Getter> rows[] = {
      {"I_r [V rad s^2]", &msg::ModelEstimate::inertia},
      {"k_rr [V rad s^2]", &msg::ModelEstimate::quadratic_drag},
      {"k_r [V rad s]", &msg::ModelEstimate::linear_drag},
      {"tau* [V rad]", &msg::ModelEstimate::bias_torque}};
  for (const auto& [name, get] : rows) {
    out << padded(name, kFirst);
    for (const msg::ModelEstimate* e : est) out << padded(cell(*e, ((*e).*get)()), kColumn);
    out << "\n";
  }
  using GainGetter = double (msg::GainsSet::*)() const;
  const std::pair<const char*, GainGetter> gain_rows[] = {{"K_I", &msg::GainsSet::k_i},
                                                          {"K_P", &msg::GainsSet::k_p},
                                                          {"K_D", &msg::GainsSet::k_d},
                                                          {"drag comp", &msg::GainsSet::drag_comp}};
  for (const auto& [name, get] : gain_rows) {
    out << padded(name, kFirst);
    for (const msg::ModelEstimate* e : est) {
      out << padded(e->designable() ? general((e->gains().*get)()) : "-", kColumn);
    }
    out << "\n";
  }
  for (int i = 0; i < 3; ++i) {
    if (!est[i]->reason().empty()) {
      out << "  " << to_string(methods[i]) << ": " << est[i]->reason() << "\n";
    }
  }
  const msg::FitQuality& f = m.fit();
  if (m.refined().available()) {
    out << "refined fit: NRMSE " << fixed(f.nrmse(), 3) << ", residuals "
        << (f.residuals_white() ? "white" : "coloured") << ", " << fixed(f.effective_samples(), 0)
        << " effective of " << f.samples() << " samples, k_r "
        << (f.linear_drag_included() ? "kept" : "not kept") << ", " << f.iterations()
        << " iterations" << (f.poor() ? ", POOR" : "") << "\n";
    if (!f.warning().empty()) out << "  " << f.warning() << "\n";
  }
  out << "predicted 30 deg step with the proposed gains:\n"
      << prediction_text("KF", m.predicted_kf()) << prediction_text("EB", m.predicted_eb());
  return out.str();
}

std::string format_line(const msg::ActiveGains& m) {
  Line line("gains");
  line.add("vehicle", m.vehicle_id()).add("source", std::to_string(m.source_proposal_id()));
  add_gains(line, m.gains());
  line.add("since", seconds(m.since_ns()));
  const msg::StepValidation& v = m.validation();
  if (v.state() != msg::VALIDATION_NONE) {
    line.add("validation", std::to_string(v.validation_id()))
        .add("validation_state", std::string(to_string(v.state())))
        .add("step_deg", fixed(rad_to_deg(v.step_rad()), 1));
    if (!v.summary().empty()) line.add("verdict", quote_value(v.summary()));
    if (!v.reason().empty()) line.add("reason", quote_value(v.reason()));
  }
  return line.str();
}

std::string format_line(const msg::AgentStatus& m) {
  Line line("status");
  line.add("vehicle", m.vehicle_id())
      .add("t", seconds(m.stamp_ns()))
      .add("version", quote_value(m.version()))
      .add("uptime", fixed(m.uptime_s(), 1))
      .add("loop_ms", fixed(m.loop_period_mean_s() * 1e3, 2))
      .add("jitter_ms", fixed(m.loop_period_jitter_s() * 1e3, 3))
      .add("loop_max_ms", fixed(m.loop_period_max_s() * 1e3, 2))
      .add("overruns", std::to_string(m.overruns()))
      .add("cpu_ms", fixed(m.cpu_per_step_mean_s() * 1e3, 3))
      .add("cpu_max_ms", fixed(m.cpu_per_step_max_s() * 1e3, 3))
      .add("compass", m.compass_healthy() ? "OK" : "LOST")
      .add("compass_age", fixed(m.compass_age_s(), 2))
      .add("simulated", m.simulated() ? "yes" : "no")
      .add("speed", general(m.speed_factor()))
      .add("ground_stations", std::to_string(m.ground_stations_seen()))
      .add("last_ground", fixed(m.last_ground_contact_s(), 1))
      .add("cmds", std::to_string(m.commands_received()))
      .add("rejected", std::to_string(m.commands_rejected()))
      .add("expired", std::to_string(m.commands_expired()))
      .add("duplicate", std::to_string(m.commands_duplicate()))
      .add("dropped", std::to_string(m.commands_dropped()))
      .add("heartbeats", std::to_string(m.heartbeats_received()))
      .add("senders", std::to_string(m.senders_tracked()))
      .add("evicted", std::to_string(m.senders_evicted()))
      .add("refused_sender", std::to_string(m.commands_refused_sender()))
      .add("heartbeats_refused", std::to_string(m.heartbeats_refused_sender()))
      .add("security", quote_value(m.security().empty() ? "off" : m.security()));
  for (std::size_t i = 0; i < m.devices().size(); ++i) {
    const msg::DeviceHealth& d = m.devices()[i];
    line.add("device" + std::to_string(i),
             quote_value(d.name() + (d.connected() ? " up" : " DOWN") + " ok " +
                         std::to_string(d.sentences_ok()) + " bad_checksum " +
                         std::to_string(d.bad_checksum()) + " unparsable " +
                         std::to_string(d.unparsable()) + " reconnects " +
                         std::to_string(d.reconnects()) +
                         (d.last_error().empty() ? "" : ": " + d.last_error())));
  }
  // The black box: whether it records, where, what it wrote and lost.
  const msg::RecorderHealth& rec = m.recorder();
  line.add("rec", rec.recording() ? "on" : "off");
  if (!rec.file().empty()) line.add("rec_file", quote_value(rec.file()));
  line.add("rec_files", std::to_string(rec.files()))
      .add("rec_msgs", std::to_string(rec.messages()))
      .add("rec_dropped", std::to_string(rec.dropped()))
      .add("rec_mib", fixed(static_cast<double>(rec.bytes()) / 1048576.0, 2))
      .add("rec_deleted", std::to_string(rec.files_deleted()));
  if (!rec.warning().empty()) line.add("rec_warning", quote_value(rec.warning()));
  if (!m.warning().empty()) line.add("warning", quote_value(m.warning()));
  return line.str();
}

std::string format_line(const msg::AgentLimits& m) {
  auto range = [](const char* open, const std::string& lo, const std::string& hi,
                  const char* close) { return open + lo + "," + hi + close; };
  Line line("limits");
  line.add("vehicle", m.vehicle_id())
      .add("t", seconds(m.stamp_ns()))
      .add("rudder_max_deg", deg(m.rudder_max_rad()))
      .add("safety_band_deg", deg(m.safety_band_rad()))
      .add("relay_deg", deg(m.relay_default_rad()))
      .add("relay_range_deg", range("(", deg(m.relay_min_rad()), deg(m.relay_max_rad()), "]"))
      .add("hysteresis_deg", deg(m.hysteresis_default_rad()))
      .add("hysteresis_range_deg",
           range("[", deg(m.hysteresis_min_rad()), deg(m.hysteresis_max_rad()), ")"))
      .add("half_periods", std::to_string(m.half_periods_default()))
      .add("half_periods_range", range("[", std::to_string(m.half_periods_min()),
                                       std::to_string(m.half_periods_max()), "]"))
      .add("time_limit_s", fixed(m.time_limit_default_s(), 1))
      .add("time_limit_range_s",
           range("[", fixed(m.time_limit_min_s(), 1), fixed(m.time_limit_max_s(), 1), "]"))
      .add("validation_step_deg", deg(m.validation_step_rad()))
      .add("link_timeout_s", fixed(m.ground_link_timeout_s(), 1))
      .add("manual_link_loss", quote_value(m.manual_link_loss()))
      .add("heading_hold_link_loss", quote_value(m.heading_hold_link_loss()))
      .add("rate_hz", general(m.control_rate_hz()))
      .add("compass_stale_s", fixed(m.compass_stale_s(), 2))
      .add("command_max_age_s", fixed(m.command_max_age_s(), 1))
      .add("telemetry_rate_hz", general(m.telemetry_rate_hz()));
  return line.str();
}

std::string format_line(const msg::CommandAck& m) {
  Line line("ack");
  line.add("vehicle", m.vehicle_id())
      .add("id", std::to_string(m.command_id()))
      .add("sender", quote_value(m.sender()))
      .add("session", std::to_string(m.session()))
      .add("kind", to_string(m.kind()))
      .add("result", to_string(m.result()));
  if (!m.reason().empty()) line.add("reason", quote_value(m.reason()));
  return line.str();
}

std::string format_line(const msg::AgentEvent& m) {
  Line line("event");
  line.add("vehicle", m.vehicle_id())
      .add("t", fixed(m.loop_time_s(), 3))
      .add("severity", to_string(m.severity()))
      .add("source", m.source())
      .add("text", quote_value(m.text()));
  return line.str();
}

namespace {

// A message as JSON from its description (helmtune/describe/describe.hpp), fields in IDL
// order, nested structs as objects, sequences as arrays, enumerators by label.
class JsonFields {
 public:
  explicit JsonFields(ordered_json& out) : out_(out) {}
  template <typename T>
  void field(std::string_view name, const T& v, describe::Unit) {
    if constexpr (describe::IdlEnum<T>) {
      out_[std::string(name)] = describe::label(v);
    } else {
      out_[std::string(name)] = v;
    }
  }
  template <typename S>
  void object(std::string_view name, const S& value) {
    out_[std::string(name)] = of(value);
  }
  template <typename T>
  void sequence(std::string_view name, const std::vector<T>& values, describe::Unit, std::size_t) {
    ordered_json items = ordered_json::array();
    for (const auto& v : values) {
      if constexpr (std::is_class_v<T>) {
        items.push_back(of(v));
      } else {
        items.push_back(static_cast<T>(v));
      }
    }
    out_[std::string(name)] = std::move(items);
  }
  template <typename S>
  static ordered_json of(const S& value) {
    ordered_json out = ordered_json::object();
    JsonFields visitor(out);
    describe::fields(value, visitor);
    return out;
  }

 private:
  ordered_json& out_;
};

template <typename T>
std::string json_line(std::string_view topic, const T& m) {
  ordered_json out = {{"topic", topic}};
  out.update(JsonFields::of(m));
  return out.dump();
}

}  // namespace

std::string format_json(const msg::Telemetry& m) { return json_line("telemetry", m); }
std::string format_json(const msg::IdentificationStatus& m) {
  return json_line("identification", m);
}
std::string format_json(const msg::GainsProposal& m) { return json_line("proposal", m); }
std::string format_json(const msg::ActiveGains& m) { return json_line("gains", m); }
std::string format_json(const msg::AgentStatus& m) { return json_line("status", m); }
std::string format_json(const msg::CommandAck& m) { return json_line("acks", m); }
std::string format_json(const msg::AgentEvent& m) { return json_line("events", m); }
std::string format_json(const msg::AgentLimits& m) { return json_line("limits", m); }

std::string default_sender() {
  std::array<char, 256> host{};
  if (gethostname(host.data(), host.size() - 1) != 0 || host[0] == '\0') {
    std::snprintf(host.data(), host.size(), "unknown");
  }
  return "ctl-" + std::string(host.data()) + "-" + std::to_string(getpid());
}

std::uint64_t random_session() {
  std::random_device device;
  std::uniform_int_distribution<std::uint64_t> any(1, std::numeric_limits<std::uint64_t>::max());
  return any(device);
}

}  // namespace helmtune::ctl
