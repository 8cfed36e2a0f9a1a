#include "helmtune/ground/view_model.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <utility>

#include "helmtune/angles.hpp"

namespace helmtune::ground {
namespace {

constexpr std::size_t kLossWindow = 100;  // expected samples behind loss_percent
constexpr std::size_t kSentKept = 64;     // unanswered commands remembered
constexpr std::size_t kFieldMaxChars = 16;
constexpr double kHeartbeatPeriodS = 1.0;
constexpr double kNoAnswerAfterS = 2.0;       // the pending line then counts the wait
constexpr double kRudderToleranceDeg = 1e-9;  // typing the limit itself is allowed
// A model choice without an answer blocks deciding on its proposal this long; after that the
// agent's own proposal-id check is what stands between an approval and a superseded id.
constexpr double kChoiceAnswerWaitS = 10.0;

constexpr const char* kReplayDisabled = "replay: commands are disabled";
struct MainKey {
  int key;
  const char* label;
};

// The main keys that send a command.
bool sends_command(int key) {
  switch (key) {
    case 'h':
    case 'e':
    case 'x':
    case 'i':
    case 'm':
    case 'f':
    case 'a':
    case 'r':
    case 'c':
    case 's':
    case 'u':
      return true;
    default:
      return false;
  }
}
constexpr MainKey kMainKeys[] = {
    {'h', "heading"},   {'e', "experiment"}, {'x', "ABORT"},  {'i', "idle"},  {'m', "manual"},
    {'f', "estimator"}, {'a', "approve"},    {'r', "reject"}, {'c', "model"}, {'s', "validate"},
    {'u', "revert"},    {'v', "vehicle"},    {'l', "log"},    {'?', "help"},  {'q', "quit"},
};
constexpr const char* kReplayFooter =
    "REPLAY  space pause  . step  < > 10 s  [ ] 60 s  n p next/previous event  + - speed  "
    "Up/Down log  l filter  v vehicle  ? help  q quit";

std::string fixed(double value, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

// Shortest natural form: 25 -> "25", 0.5 -> "0.5".
std::string general(double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", value);
  return buf;
}

std::string significant(double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", value);
  return buf;
}

// About three significant figures without an exponent: 285.51 -> "286", 1140.4 -> "1140",
// 1.0996 -> "1.10"; `decimals` < 0 picks them from the value.
std::string figure(double value, int decimals = -1) {
  if (!std::isfinite(value)) return "?";
  if (decimals < 0) {
    const double magnitude = std::abs(value);
    if (magnitude == 0.0) return "0";
    if (magnitude < 0.01) return significant(value);
    decimals = std::max(0, 2 - static_cast<int>(std::floor(std::log10(magnitude))));
  }
  return fixed(value, decimals);
}

int decimals_of(double value) {
  const double magnitude = std::abs(value);
  if (!std::isfinite(magnitude) || magnitude == 0.0 || magnitude < 0.01) return 3;
  return std::max(0, 2 - static_cast<int>(std::floor(std::log10(magnitude))));
}

// "286 [281-291]" with the 95 % interval, "345" without; the bounds get the value's decimals
// and ".." between them when the lower one is negative.
std::string estimate_text(const ModelEstimate& e, const ParameterEstimate& p) {
  if (!e.available) return "-";
  if (!e.has_intervals || p.lower95 == p.upper95) return figure(p.value);
  const int decimals = p.value == 0.0
                           ? decimals_of(std::max(std::abs(p.lower95), std::abs(p.upper95)))
                           : decimals_of(p.value);
  const std::string value = p.value == 0.0 ? "0" : figure(p.value, decimals);
  return value + " [" + figure(p.lower95, decimals) + (p.lower95 < 0.0 ? ".." : "-") +
         figure(p.upper95, decimals) + "]";
}

StepView step_view(const char* name, const StepPrediction& p, bool in_use) {
  StepView v;
  v.estimator = name;
  v.in_use = in_use;
  v.stable = p.stable;
  v.nominal = p.nominal;
  v.overshoot = fixed(100.0 * p.overshoot, 2) + "%";
  v.first_max = fixed(p.first_max_s, 1) + "s";
  v.ratio = fixed(p.first_max_ratio, 2);
  v.settling = fixed(p.settling_s, 1) + "s";
  if (p.band_from_intervals) {
    v.band = fixed(100.0 * p.overshoot_low, 2) + "-" + fixed(100.0 * p.overshoot_high, 2) + "%";
  }
  v.warning = p.warning;
  v.severity = in_use && (!p.stable || !p.warning.empty()) ? Severity::kWarning : Severity::kNormal;
  return v;
}

std::optional<Estimator> estimator_in_use(bool have_telemetry, const Telemetry& t) {
  if (!have_telemetry) return std::nullopt;
  return t.estimator;
}

// The screen's view of a proposal's three estimates, the fit and the predicted steps.
// `in_use`: the estimator of the newest telemetry; unknown: both count as in use.
ModelPanel model_panel(const Proposal& p, std::optional<Estimator> in_use) {
  constexpr const char* kLabels[] = {"paper", "corr", "refined"};
  ModelPanel m;
  m.method = to_string(p.method);
  for (std::size_t i = 0; i < kModelMethods; ++i) {
    const ModelEstimate& e = p.estimates[i];
    EstimateView& v = m.estimates[i];
    v.method = static_cast<ModelMethod>(i);
    v.name = to_string(v.method);
    v.label = kLabels[i];
    v.available = e.available;
    v.designable = e.available && e.designable;
    v.current = v.method == p.method;
    v.has_intervals = e.available && e.has_intervals;
    v.inertia = estimate_text(e, e.inertia);
    v.quadratic_drag = estimate_text(e, e.quadratic_drag);
    v.linear_drag = estimate_text(e, e.linear_drag);
    v.bias_torque = estimate_text(e, e.bias_torque);
    v.k_i = v.designable ? significant(e.gains.k_i) : "-";
    v.k_p = v.designable ? significant(e.gains.k_p) : "-";
    v.k_d = v.designable ? significant(e.gains.k_d) : "-";
    if (!e.available) {
      v.reason = e.reason.empty() ? "not available" : e.reason;
    } else if (!e.designable) {
      v.reason = "no gains: " + (e.reason.empty() ? std::string("design failed") : e.reason);
    }
  }
  const ModelEstimate& refined = p.estimate(ModelMethod::kRefined);
  FitView& f = m.fit;
  f.available = refined.available;
  if (f.available) {
    f.nrmse = fixed(p.fit.nrmse, 3);
    f.residuals = p.fit.residuals_white ? "white" : "coloured";
    f.effective = fixed(p.fit.effective_samples, 0) + "/" + std::to_string(p.fit.samples);
    f.linear_drag_included = p.fit.linear_drag_included;
    f.poor = p.fit.poor;
    f.warning = p.fit.warning;
    f.severity = f.poor ? Severity::kWarning : Severity::kGood;
    if (f.poor) {
      m.warnings.push_back("refined fit POOR (NRMSE " + f.nrmse + ", residuals " + f.residuals +
                           ")" + (f.warning.empty() ? "" : ": " + f.warning));
    }
  }
  const bool kf = !in_use || *in_use == Estimator::kKalman;
  const bool eb = !in_use || *in_use == Estimator::kEulerBackward;
  m.steps[0] = step_view("KF", p.predicted_kf, kf);
  m.steps[1] = step_view("EB", p.predicted_eb, eb);
  for (const StepView& step : m.steps) {
    if (step.severity != Severity::kWarning) continue;
    const std::string who = step.estimator + (in_use ? " (in use)" : "");
    if (!step.stable) {
      m.warnings.push_back(who + ": loop predicted UNSTABLE with these gains" +
                           (step.warning.empty() ? "" : ": " + step.warning));
    } else {
      m.warnings.push_back(who + ": " + step.warning);
    }
  }
  m.omega = fixed(p.omega_rps, 3);
  m.design_omega = fixed(p.design_frequency_rps, 3);
  return m;
}

// "I_r 286 [281-291]  k_rr 1140 [1020-1260]  tau* 1.10 [1.05-1.15]"
std::string estimate_line(const EstimateView& e) {
  return "I_r " + e.inertia + "  k_rr " + e.quadratic_drag + "  tau* " + e.bias_torque;
}

// "refined fit: NRMSE 0.061, residuals white, 812/1200 samples effective[, POOR][: warning]"
std::string fit_line(const FitView& f) {
  return "refined fit: NRMSE " + f.nrmse + ", residuals " + f.residuals + ", " + f.effective +
         " samples effective" + (f.poor ? ", POOR" : "") +
         (f.warning.empty() ? "" : ": " + f.warning);
}

// "KF (in use): overshoot 0.75 %, first max 14.7 s (1.00 x G_m), settling 20.1 s"
std::string step_line(const StepView& v) {
  std::string text = v.estimator + (v.in_use ? " (in use)" : "") + ": ";
  if (!v.stable) {
    text += "UNSTABLE";
  } else {
    text += "overshoot " + v.overshoot + ", first max " + v.first_max + " (" + v.ratio +
            " x G_m), settling " + v.settling;
    if (v.nominal) text += "; nominal: G_m's own figures, the loop not simulated";
  }
  if (!v.warning.empty()) text += "; " + v.warning;
  return text;
}

std::optional<double> parse_number(const std::string& text) {
  if (text.empty()) return std::nullopt;
  double value = 0.0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !std::isfinite(value)) return std::nullopt;
  return value;
}

std::optional<int> parse_int(const std::string& text) {
  if (text.empty()) return std::nullopt;
  int value = 0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end) return std::nullopt;
  return value;
}

const char* to_string(RelayState r) {
  switch (r) {
    case RelayState::kOff:
      return "OFF";
    case RelayState::kHigh:
      return "HIGH";
    case RelayState::kLow:
      return "LOW";
  }
  return "?";
}

const char* to_string(Estimator e) { return e == Estimator::kKalman ? "KF" : "EB"; }

const char* to_string(ProposalState s) {
  switch (s) {
    case ProposalState::kPending:
      return "PENDING";
    case ProposalState::kApproved:
      return "APPROVED";
    case ProposalState::kRejected:
      return "REJECTED";
    case ProposalState::kSuperseded:
      return "SUPERSEDED";
    case ProposalState::kApproving:
      return "APPROVING";
  }
  return "?";
}

Severity mode_severity(Mode m) {
  switch (m) {
    case Mode::kFailsafe:
      return Severity::kAlarm;
    case Mode::kSelfOscillation:
      return Severity::kWarning;
    case Mode::kHeadingHold:
      return Severity::kGood;
    case Mode::kIdle:
    case Mode::kManual:
      return Severity::kNormal;
  }
  return Severity::kNormal;
}

Severity phase_severity(Phase p) {
  switch (p) {
    case Phase::kFailed:
    case Phase::kAborted:
      return Severity::kWarning;
    case Phase::kConverged:
    case Phase::kIdentified:
      return Severity::kGood;
    case Phase::kNotStarted:
    case Phase::kCollecting:
      return Severity::kNormal;
  }
  return Severity::kNormal;
}

// Sequence numbers compare modulo 2^32; a step back means the agent restarted.
bool seq_went_back(std::uint32_t previous, std::uint32_t seq) {
  return static_cast<std::uint32_t>(seq - previous) > 0x80000000U;
}

bool gives_up(Phase p) { return p == Phase::kFailed || p == Phase::kAborted; }

void trim_chart(std::deque<ChartPoint>& chart, double oldest_s) {
  while (!chart.empty() && chart.front().t_s < oldest_s) chart.pop_front();
}

std::vector<ChartPoint> window(const std::deque<ChartPoint>& chart, double oldest_s) {
  std::vector<ChartPoint> out;
  for (const ChartPoint& p : chart) {
    if (p.t_s >= oldest_s) out.push_back(p);
  }
  return out;
}

std::vector<std::string> replay_help_lines() {
  return {
      "REPLAY: the recording is shown as it was received; no command is sent.",
      "space  pause / play",
      ".      one step (paused)",
      "< >    back / forward 10 s       [ ]  back / forward 60 s",
      "n p    next / previous event: mode change, experiment start or end, proposal,",
      "       gains in force, command (the screen shows it applied; EVENTS names it)",
      "+ -    faster / slower",
      "Up/Down PgUp/PgDn Home End  move in the event log; Enter shows a line in full",
      "l      event log filter: all, warnings, alarms",
      "v      pick the vehicle (Up/Down, Enter)",
      "?      this help        q  quit",
  };
}

std::vector<std::string> glossary_lines() {
  return {
      "",
      "glossary (the paper's symbols)",
      "X_m    oscillation amplitude of the heading error [deg]",
      "x_a    relay hysteresis [deg]; x_a* the measured one",
      "w      oscillation frequency 2 pi / T [rad/s]; w_d the Bessel design frequency",
      "T      oscillation period [s]; T_H, T_L the high and low half-periods",
      "tau*   bias torque, e.g. a current or an asymmetric hull [V rad]",
      "I_r    yaw inertia [V rad s2/rad]; k_rr quadratic yaw drag [V rad s2/rad2]",
      "K_I K_P K_D  I-PD gains; torque in V rad (n^2 x rudder)",
      "EB KF  yaw-rate estimator: Euler backward difference, Kalman filter",
      "spread relative standard deviation of the last half-periods (the end test)",
  };
}

std::vector<std::string> help_lines() {
  return {
      "h      set the heading to hold [deg] (Enter sends, Esc cancels)",
      "e      start the relay experiment: relay, hysteresis, half-periods, time limit",
      "x      ABORT now: ends the experiment, manual rudder or validation step (holding",
      "       the heading the boat has now; no confirmation)",
      "i      idle: rudder centred (asks first unless already IDLE)",
      "m      manual rudder [deg], within the vehicle's rudder limit",
      "f      switch the yaw-rate estimator (EB <-> KF; asks first in a heading hold",
      "       or an experiment)",
      "a      approve the pending gains proposal (shows the diff; y confirms)",
      "r      reject the pending gains proposal (y confirms)",
      "c      design the pending proposal from another model (paper DF, corrected DF,",
      "       refined): a NEW proposal id follows, and approval applies to that one",
      "u      revert: back to the gains in force before the last approval (y confirms);",
      "       repeated, it walks back through the approvals to the configured gains",
      "s      validation step: the agent steps the heading (30 deg by default) on the",
      "       approved gains and judges the step against their prediction (y confirms)",
      "v      pick the vehicle (Up/Down, Enter)",
      "Up/Down PgUp/PgDn Home End  move in the event log; Enter shows a line in full,",
      "       End or Esc follows the newest again",
      "l      event log filter: all, warnings, alarms",
      "?      this help",
      "q      quit (asks first while an experiment runs or a proposal waits)",
      "Up/Down/Tab  move between fields; Backspace deletes",
      "Enter  send the form / select",
      "Esc    close any dialog, form or list",
  };
}

}  // namespace

Severity link_severity(LinkState l) {
  switch (l) {
    case LinkState::kNoData:
      return Severity::kNormal;
    case LinkState::kOk:
      return Severity::kGood;
    case LinkState::kStale:
      return Severity::kWarning;
    case LinkState::kLost:
      return Severity::kAlarm;
  }
  return Severity::kNormal;
}

const char* to_string(Phase p) {
  switch (p) {
    case Phase::kNotStarted:
      return "NOT_STARTED";
    case Phase::kCollecting:
      return "COLLECTING";
    case Phase::kConverged:
      return "CONVERGED";
    case Phase::kIdentified:
      return "IDENTIFIED";
    case Phase::kFailed:
      return "FAILED";
    case Phase::kAborted:
      return "ABORTED";
  }
  return "?";
}

const char* to_string(Mode m) {
  switch (m) {
    case Mode::kIdle:
      return "IDLE";
    case Mode::kManual:
      return "MANUAL";
    case Mode::kHeadingHold:
      return "HEADING_HOLD";
    case Mode::kSelfOscillation:
      return "SELF_OSCILLATION";
    case Mode::kFailsafe:
      return "FAILSAFE";
  }
  return "?";
}

const char* to_string(CommandKind k) {
  switch (k) {
    case CommandKind::kSetHeading:
      return "SET_HEADING";
    case CommandKind::kStartExperiment:
      return "START_EXPERIMENT";
    case CommandKind::kAbort:
      return "ABORT";
    case CommandKind::kApprove:
      return "APPROVE_PROPOSAL";
    case CommandKind::kReject:
      return "REJECT_PROPOSAL";
    case CommandKind::kSetEstimator:
      return "SET_ESTIMATOR";
    case CommandKind::kManualRudder:
      return "MANUAL_RUDDER";
    case CommandKind::kIdle:
      return "IDLE";
    case CommandKind::kChooseModel:
      return "CHOOSE_MODEL";
    case CommandKind::kRevert:
      return "REVERT_GAINS";
    case CommandKind::kValidateStep:
      return "VALIDATE_STEP";
  }
  return "?";
}

const char* to_string(EventFilter f) {
  switch (f) {
    case EventFilter::kAll:
      return "all";
    case EventFilter::kWarnings:
      return "warnings";
    case EventFilter::kAlarms:
      return "alarms";
  }
  return "?";
}

const char* to_string(ModelMethod m) {
  switch (m) {
    case ModelMethod::kPaperDf:
      return "PAPER DF";
    case ModelMethod::kCorrectedDf:
      return "CORRECTED DF";
    case ModelMethod::kRefined:
      return "REFINED";
  }
  return "?";
}

ViewModel::ViewModel(ViewModelConfig config)
    : config_(std::move(config)), next_command_id_(config_.first_command_id) {
  if (next_command_id_ == 0) next_command_id_ = 1;
}

// ---- Inputs ------------------------------------------------------------------------------

ViewModel::VehicleState& ViewModel::vehicle_state(const std::string& vehicle, double now_s) {
  auto [it, inserted] = vehicles_.try_emplace(vehicle);
  if (inserted) {
    if (current_.empty()) current_ = vehicle;
    add_event(now_s, Severity::kNormal, "vehicle " + vehicle + " seen");
  }
  return it->second;
}

const ViewModel::VehicleState* ViewModel::current_state() const {
  auto it = vehicles_.find(current_);
  return it == vehicles_.end() ? nullptr : &it->second;
}

LinkState ViewModel::link_state(const VehicleState& v, double now_s) const {
  if (!v.have_telemetry) return LinkState::kNoData;
  const double age = now_s - v.telemetry_s;
  if (age > config_.lost_after_s) return LinkState::kLost;
  if (age > config_.stale_after_s) return LinkState::kStale;
  return LinkState::kOk;
}

// Loss is reported where time passes for the station: heartbeats(), called every frame.
// Recovery is reported by the telemetry that ends it.
void ViewModel::check_links(double now_s) {
  for (auto& [id, v] : vehicles_) {
    // An agent that stopped has been reported as such: no link-lost event after it.
    if (v.agent_gone || v.link_lost_reported || link_state(v, now_s) != LinkState::kLost) {
      continue;
    }
    v.link_lost_reported = true;
    add_event(now_s, Severity::kAlarm,
              prefix(id) + "link lost: no telemetry for " + fixed(now_s - v.telemetry_s, 1) + " s");
  }
}

void ViewModel::count_seq(VehicleState& v, std::uint32_t seq) {
  auto received = [&v] { v.seq_lost.push_back(false); };
  if (!v.have_telemetry) {
    received();
  } else {
    if (seq == v.telemetry.seq) return;  // duplicate
    if (seq_went_back(v.telemetry.seq, seq)) {
      v.seq_lost.clear();
      v.lost_count = 0;
      received();
    } else {
      // seq counts the agent's control steps; the link carries every stride-th (its limits'
      // telemetry rate), so a gap of one stride loses nothing.
      std::uint32_t stride = 1;
      if (v.limits && v.limits->telemetry_rate_hz > 0.0 && v.limits->control_rate_hz > 0.0 &&
          !config_.replay) {
        stride = static_cast<std::uint32_t>(
            std::max(1L, std::lround(v.limits->control_rate_hz / v.limits->telemetry_rate_hz)));
      }
      const std::size_t missed = std::min<std::size_t>(
          (static_cast<std::uint32_t>(seq - v.telemetry.seq) - 1U) / stride, kLossWindow);
      for (std::size_t i = 0; i < missed; ++i) {
        v.seq_lost.push_back(true);
        ++v.lost_count;
      }
      received();
    }
  }
  while (v.seq_lost.size() > kLossWindow) {
    if (v.seq_lost.front()) --v.lost_count;
    v.seq_lost.pop_front();
  }
}

void ViewModel::on_telemetry(const std::string& vehicle, const Telemetry& t, double now_s) {
  VehicleState& v = vehicle_state(vehicle, now_s);
  if (v.link_lost_reported) {
    v.link_lost_reported = false;
    add_event(now_s, Severity::kGood,
              prefix(vehicle) + "link recovered after " + fixed(now_s - v.telemetry_s, 1) +
                  " s without telemetry");
  }
  if (v.have_telemetry && t.mode != v.telemetry.mode) {
    add_event(now_s, mode_severity(t.mode),
              prefix(vehicle) + to_string(v.telemetry.mode) + " -> " + to_string(t.mode));
  }
  if (v.have_telemetry && seq_went_back(v.telemetry.seq, t.seq)) {
    add_event(now_s, Severity::kWarning,
              prefix(vehicle) + "telemetry sequence went back (" + std::to_string(v.telemetry.seq) +
                  " -> " + std::to_string(t.seq) + "): agent restarted?");
  }
  count_seq(v, t.seq);

  // The chart's heading is continuous: each sample moves it by the wrapped change, so a
  // 0/360 crossing is a small step; the reference is drawn at its wrapped error from it.
  if (v.heading_chart.empty()) {
    v.unwrapped_heading_deg = rad_to_deg(wrap_2pi(t.heading_rad));
  } else {
    v.unwrapped_heading_deg += rad_to_deg(heading_error(t.heading_rad, v.telemetry.heading_rad));
  }
  const double band_deg =
      t.mode == Mode::kSelfOscillation ? rad_to_deg(std::abs(t.relay_hysteresis_rad)) : 0.0;
  v.heading_chart.push_back(
      {now_s, v.unwrapped_heading_deg,
       v.unwrapped_heading_deg + rad_to_deg(heading_error(t.reference_rad, t.heading_rad)),
       band_deg});
  v.rudder_chart.push_back({now_s, rad_to_deg(t.rudder_cmd_rad), 0.0, 0.0});
  trim_chart(v.heading_chart, now_s - config_.chart_window_s);
  trim_chart(v.rudder_chart, now_s - config_.chart_window_s);

  v.telemetry = t;
  v.telemetry_s = now_s;
  v.have_telemetry = true;
  v.agent_gone = false;
}

void ViewModel::on_identification(const std::string& vehicle, const Identification& s,
                                  double now_s) {
  VehicleState& v = vehicle_state(vehicle, now_s);
  const bool same_experiment =
      v.have_identification && v.identification.experiment_id == s.experiment_id;
  if (!same_experiment || v.identification.phase != s.phase) {
    const std::string experiment = "experiment " + std::to_string(s.experiment_id);
    std::string text;
    if (gives_up(s.phase)) {
      text = experiment + " " + to_string(s.phase) + (s.reason.empty() ? "" : ": " + s.reason);
    } else if (same_experiment) {
      text = experiment + ": " + to_string(v.identification.phase) + " -> " + to_string(s.phase);
    } else {
      text = experiment + ": " + to_string(s.phase);
    }
    add_event(now_s, phase_severity(s.phase), prefix(vehicle) + text);
  }
  v.identification = s;
  v.have_identification = true;
}

void ViewModel::on_proposal(const std::string& vehicle, const Proposal& p, double now_s) {
  VehicleState& v = vehicle_state(vehicle, now_s);
  const std::string name = "proposal " + std::to_string(p.proposal_id);
  const bool new_id = !v.proposal || v.proposal->proposal_id != p.proposal_id;
  // A replaced proposal's last word arriving after its successor: logged, the successor stays.
  if (new_id && v.proposal && p.state == ProposalState::kSuperseded &&
      p.proposal_id < v.proposal->proposal_id && v.proposal->state == ProposalState::kPending) {
    add_event(now_s, Severity::kNormal, prefix(vehicle) + name + " SUPERSEDED");
    return;
  }
  if (new_id) {
    if (p.state == ProposalState::kPending) {
      add_event(now_s, Severity::kGood,
                prefix(vehicle) + "new gains " + name + " from experiment " +
                    std::to_string(p.experiment_id) + " (" + to_string(p.method) +
                    " model): 'a' approve, 'r' reject, 'c' other model");
    } else {
      add_event(now_s, Severity::kNormal, prefix(vehicle) + name + " (" + to_string(p.state) + ")");
    }
    const bool old_replaced = v.proposal && (v.proposal->state == ProposalState::kSuperseded ||
                                             v.proposal->state == ProposalState::kPending ||
                                             v.superseded == v.proposal->proposal_id);
    v.replaced.reset();
    if (old_replaced && p.state == ProposalState::kPending) v.replaced = v.proposal->proposal_id;
    v.choice_for.reset();
    v.superseded.reset();
  } else if (v.proposal->state != p.state) {
    add_event(now_s, p.state == ProposalState::kApproved ? Severity::kGood : Severity::kNormal,
              prefix(vehicle) + name + " " + to_string(p.state));
    if (p.state != ProposalState::kPending) v.choice_for.reset();
  }
  v.proposal = p;

  const bool confirming = overlay_ == Overlay::kConfirmApprove ||
                          overlay_ == Overlay::kConfirmReject || overlay_ == Overlay::kChooseModel;
  if (confirming && vehicle == confirm_vehicle_ &&
      (p.proposal_id != confirm_proposal_id_ || p.state != ProposalState::kPending)) {
    const std::string captured = "proposal " + std::to_string(confirm_proposal_id_);
    const std::string why = p.proposal_id != confirm_proposal_id_
                                ? name + " arrived"
                                : captured + " is now " + to_string(p.state);
    const char* doing =
        overlay_ == Overlay::kChooseModel ? " while choosing a model for " : " while confirming ";
    close_overlay();
    add_event(now_s, Severity::kWarning,
              prefix(vehicle) + why + doing + captured + ": dialog closed, nothing sent");
  }
}

void ViewModel::on_active_gains(const std::string& vehicle, const ActiveGains& g, double now_s) {
  VehicleState& v = vehicle_state(vehicle, now_s);
  if (!v.have_active_gains || v.active_gains.source_proposal_id != g.source_proposal_id) {
    if (g.source_proposal_id == 0) {
      add_event(now_s, Severity::kNormal,
                prefix(vehicle) + "active gains: from the agent's configuration");
    } else {
      add_event(now_s, Severity::kGood,
                prefix(vehicle) + "active gains: proposal " + std::to_string(g.source_proposal_id));
    }
  }
  const Validation& was = v.active_gains.validation;
  const Validation& now = g.validation;
  if (now.state != ValidationState::kNone &&
      (now.validation_id != was.validation_id || now.state != was.state)) {
    const std::string head = prefix(vehicle) + "validation " + std::to_string(now.validation_id) +
                             " of proposal " + std::to_string(g.source_proposal_id) + "'s gains: ";
    switch (now.state) {
      case ValidationState::kNone:
        break;
      case ValidationState::kRunning:
        add_event(now_s, Severity::kWarning,
                  head + fixed(rad_to_deg(now.step_rad), 1) + " deg step, " +
                      fixed(now.duration_s, 0) + " s");
        break;
      case ValidationState::kInside:
        add_event(now_s, Severity::kGood, head + now.summary);
        break;
      case ValidationState::kOutside:
        add_event(now_s, Severity::kAlarm, head + now.summary + "; u reverts");
        break;
      case ValidationState::kAborted:
      case ValidationState::kUnmeasured:
        add_event(now_s, Severity::kWarning,
                  head + (now.state == ValidationState::kAborted ? "aborted: " : "not measured: ") +
                      now.reason);
        break;
    }
  }
  v.active_gains = g;
  v.have_active_gains = true;
}

void ViewModel::on_recorded_command(const std::string& vehicle, const std::string& sender,
                                    const CommandOut& c, double now_s) {
  // A recording holds every resend of a command: it is shown once.
  if (!replay_seen_.insert({"c", sender, c.command_id})) return;
  std::string detail;
  switch (c.kind) {
    case CommandKind::kSetHeading:
      detail = " " + fixed(rad_to_deg(c.heading_rad), 1) + " deg";
      break;
    case CommandKind::kManualRudder:
      detail = " " + fixed(rad_to_deg(c.rudder_rad), 1) + " deg";
      break;
    case CommandKind::kApprove:
    case CommandKind::kReject:
    case CommandKind::kChooseModel:
      detail = " " + std::to_string(c.proposal_id);
      break;
    case CommandKind::kSetEstimator:
      detail = std::string(" ") + to_string(c.estimator);
      break;
    default:
      break;
  }
  add_event(now_s, Severity::kNormal,
            prefix(vehicle) + sender + " sent " + to_string(c.kind) + detail + " (#" +
                std::to_string(c.command_id) + ")");
}

void ViewModel::on_ack(const std::string& vehicle, const Ack& a, double now_s) {
  if (config_.replay) {
    // Every station's answers, once each (a resent command is answered again): the
    // recording is read after the fact.
    if (!replay_seen_.insert({"a", a.sender, a.command_id})) return;
    const bool accepted = a.result == AckResult::kAccepted;
    std::string text = prefix(vehicle) + "agent " +
                       (accepted                          ? "accepted "
                        : a.result == AckResult::kExpired ? "refused as expired "
                                                          : "rejected ") +
                       to_string(a.kind) + " of " + a.sender + " (#" +
                       std::to_string(a.command_id) + ")";
    if (!a.reason.empty()) text += ": " + a.reason;
    add_event(now_s,
              accepted                        ? Severity::kGood
              : a.kind == CommandKind::kAbort ? Severity::kAlarm
                                              : Severity::kWarning,
              std::move(text));
    return;
  }
  if (a.sender != config_.sender || a.session != config_.session) return;
  auto it = sent_.find(a.command_id);
  if (it == sent_.end()) return;  // an answer already shown
  const SentCommand sent = it->second;
  sent_.erase(it);
  if (pending_id_ == a.command_id) pending_id_.reset();

  const bool accepted = a.result == AckResult::kAccepted;
  if (sent.kind == CommandKind::kChooseModel) {
    auto vit = vehicles_.find(sent.vehicle);
    if (vit != vehicles_.end()) {
      VehicleState& vs = vit->second;
      if (vs.choice_for == sent.proposal_id) vs.choice_for.reset();
      // Accepted: the agent superseded it, whether or not its SUPERSEDED has arrived yet.
      if (accepted && vs.proposal && vs.proposal->proposal_id == sent.proposal_id &&
          vs.proposal->state == ProposalState::kPending) {
        vs.superseded = sent.proposal_id;
        const bool deciding = overlay_ == Overlay::kConfirmApprove ||
                              overlay_ == Overlay::kConfirmReject ||
                              overlay_ == Overlay::kChooseModel;
        if (deciding && confirm_vehicle_ == sent.vehicle &&
            confirm_proposal_id_ == sent.proposal_id) {
          close_overlay();
          add_event(now_s, Severity::kWarning,
                    prefix(sent.vehicle) + "proposal " + std::to_string(sent.proposal_id) +
                        " superseded by the model choice: dialog closed, nothing sent");
        }
      }
    }
  }
  const char* verdict = accepted                          ? "accepted "
                        : a.result == AckResult::kExpired ? "refused as expired "
                                                          : "rejected ";
  std::string text = prefix(sent.vehicle.empty() ? vehicle : sent.vehicle) + "agent " + verdict +
                     to_string(sent.kind) + (sent.detail.empty() ? "" : " " + sent.detail);
  if (!a.reason.empty()) text += accepted ? " (" + a.reason + ")" : ": " + a.reason;
  Severity severity = Severity::kGood;
  if (!accepted) {
    severity = sent.kind == CommandKind::kAbort ? Severity::kAlarm : Severity::kWarning;
  }
  if (sent.kind == CommandKind::kStartExperiment) {
    experiment_refusal_ = accepted ? "" : (a.reason.empty() ? "no reason given" : a.reason);
    keep_experiment_form_ = !accepted;
    if (!accepted) text += "; e opens the form with the values typed";
  }
  add_event(now_s, severity, std::move(text));
}

void ViewModel::on_agent_event(const std::string& vehicle, const AgentEvent& e, double now_s) {
  VehicleState& v = vehicle_state(vehicle, now_s);
  v.agent_events.push_back(e);
  while (v.agent_events.size() > std::max<std::size_t>(config_.agent_events_kept, 1)) {
    v.agent_events.pop_front();
  }
  Severity severity = Severity::kNormal;
  if (e.level != EventLevel::kInfo) {
    v.alert = e;
    severity = e.level == EventLevel::kError ? Severity::kAlarm : Severity::kWarning;
  }
  add_event(now_s, severity, prefix(vehicle) + "agent: " + e.text);
}

void ViewModel::on_status(const std::string& vehicle, const AgentStatus& s, double now_s) {
  VehicleState& v = vehicle_state(vehicle, now_s);
  const bool was_healthy = !v.status || v.status->compass_healthy;
  if (was_healthy && !s.compass_healthy) {
    add_event(now_s, Severity::kAlarm, prefix(vehicle) + "compass unhealthy");
  } else if (v.status && !was_healthy && s.compass_healthy) {
    add_event(now_s, Severity::kGood, prefix(vehicle) + "compass healthy again");
  }
  if (v.status && s.overruns > v.status->overruns) {
    add_event(now_s, Severity::kWarning,
              prefix(vehicle) + "control loop overruns: " + std::to_string(s.overruns),
              prefix(vehicle) + "control loop overruns");
  }
  v.status = s;
  v.status_s = now_s;
}

void ViewModel::on_limits(const std::string& vehicle, const AgentLimits& l, double now_s) {
  vehicle_state(vehicle, now_s).limits = l;
}

// ---- Events ------------------------------------------------------------------------------

void ViewModel::add_event(double now_s, Severity severity, std::string text, std::string fold_key) {
  if (fold_key.empty()) fold_key = text;
  std::optional<double> agent_t;
  if (const VehicleState* v = current_state()) agent_t = agent_time(*v, now_s);
  if (!events_.empty() && events_.back().fold_key == fold_key &&
      events_.back().severity == severity) {
    Event& last = events_.back();
    ++last.repeats;
    last.t_s = now_s;
    last.text = std::move(text);
    last.agent_t_s = agent_t;
    return;
  }
  Event e;
  e.t_s = now_s;
  e.severity = severity;
  e.text = std::move(text);
  e.agent_t_s = agent_t;
  e.fold_key = std::move(fold_key);
  events_.push_back(std::move(e));
  while (events_.size() > std::max<std::size_t>(config_.max_events, 1)) {
    events_.pop_front();
    ++events_dropped_;
  }
  if (selected_event_ && *selected_event_ < events_dropped_) selected_event_ = events_dropped_;
}

bool ViewModel::SeenIds::insert(std::tuple<std::string, std::string, std::uint64_t> key) {
  constexpr std::size_t kKept = 1024;
  if (!keys.insert(key).second) return false;
  order.push_back(std::move(key));
  if (order.size() > kKept) {
    keys.erase(order.front());
    order.pop_front();
  }
  return true;
}

void ViewModel::on_not_delivered(std::uint64_t command_id, double now_s) {
  auto it = sent_.find(command_id);
  if (it == sent_.end()) return;
  const SentCommand sent = it->second;
  sent_.erase(it);
  if (pending_id_ == command_id) pending_id_.reset();
  add_event(now_s, sent.kind == CommandKind::kAbort ? Severity::kAlarm : Severity::kWarning,
            prefix(sent.vehicle) + to_string(sent.kind) +
                (sent.detail.empty() ? "" : " " + sent.detail) +
                " not delivered: no answer from the agent, no longer resent (the agent refuses "
                "it as expired if it arrives now)");
}

void ViewModel::on_telemetry_writers(int count, double now_s) {
  if (count == 0 && telemetry_writers_ > 0) {
    for (auto& [id, v] : vehicles_) {
      if (!v.have_telemetry || v.agent_gone) continue;
      // A writer that leaves while its telemetry is fresh said goodbye: the agent stopped.
      // One that leaves long after the last telemetry timed out (the participant lease
      // after a link cut): that is the link, shown as LOST.
      if (link_state(v, now_s) == LinkState::kLost) continue;
      v.agent_gone = true;
      add_event(now_s, Severity::kAlarm, prefix(id) + "agent stopped: its telemetry writer left");
    }
  }
  telemetry_writers_ = count;
}

void ViewModel::on_local_event(double now_s, Severity severity, std::string text) {
  add_event(now_s, severity, std::move(text));
}

// The agent's loop time at local time now_s: the last telemetry's, run on at the agent's
// speed factor; none before telemetry.
std::optional<double> ViewModel::agent_time(const VehicleState& v, double now_s) const {
  // Not run on past a stopped agent or a lost link: its clock is not known then.
  if (!v.have_telemetry || v.agent_gone || link_state(v, now_s) == LinkState::kLost) {
    return std::nullopt;
  }
  const double speed = v.status ? v.status->speed_factor : 1.0;
  return v.telemetry.loop_time_s + std::max(0.0, now_s - v.telemetry_s) * speed;
}

namespace {
bool passes(EventFilter f, Severity s) {
  switch (f) {
    case EventFilter::kAll:
      return true;
    case EventFilter::kWarnings:
      return s == Severity::kWarning || s == Severity::kAlarm;
    case EventFilter::kAlarms:
      return s == Severity::kAlarm;
  }
  return true;
}
}  // namespace

std::vector<std::size_t> ViewModel::shown_events() const {
  std::vector<std::size_t> shown;
  for (std::size_t i = 0; i < events_.size(); ++i) {
    if (passes(filter_, events_[i].severity)) shown.push_back(i);
  }
  return shown;
}

// Up/Down select an older/newer line (Down past the newest follows the newest again),
// PgUp/PgDn move ten, Home the oldest, End follows, Enter opens the detail view, 'l' cycles
// the filter. Returns false for any other key.
bool ViewModel::log_key(int key) {
  constexpr std::size_t kPage = 10;
  if (key == 'l') {
    filter_ = filter_ == EventFilter::kAll        ? EventFilter::kWarnings
              : filter_ == EventFilter::kWarnings ? EventFilter::kAlarms
                                                  : EventFilter::kAll;
    selected_event_.reset();
    return true;
  }
  if (key != kKeyUp && key != kKeyDown && key != kKeyPageUp && key != kKeyPageDown &&
      key != kKeyHome && key != kKeyEnd && key != kKeyEnter && key != kKeyEscape) {
    return false;
  }
  const std::vector<std::size_t> shown = shown_events();
  if (key == kKeyEnd || key == kKeyEscape || shown.empty()) {
    selected_event_.reset();
    return key != kKeyEnter || !shown.empty();
  }
  // Position of the selection among the shown lines; none selected: just past the newest.
  std::size_t pos = shown.size();
  if (selected_event_) {
    for (std::size_t i = 0; i < shown.size(); ++i) {
      if (events_dropped_ + shown[i] <= *selected_event_) pos = i;
    }
  }
  auto select = [&](std::size_t p) {
    if (p >= shown.size()) {
      selected_event_.reset();
    } else {
      selected_event_ = events_dropped_ + shown[p];
    }
  };
  switch (key) {
    case kKeyUp:
      select(pos == 0 ? 0 : pos - 1);
      break;
    case kKeyPageUp:
      select(pos > kPage ? pos - kPage : 0);
      break;
    case kKeyDown:
      select(pos + 1);
      break;
    case kKeyPageDown:
      select(pos + kPage);
      break;
    case kKeyHome:
      select(0);
      break;
    case kKeyEnter:
      if (!selected_event_) select(shown.size() - 1);
      open_event_detail();
      break;
    default:
      break;
  }
  return true;
}

void ViewModel::open_event_detail() {
  if (!selected_event_ || *selected_event_ < events_dropped_) return;
  const std::size_t index = static_cast<std::size_t>(*selected_event_ - events_dropped_);
  if (index >= events_.size()) return;
  const Event& e = events_[index];
  overlay_ = Overlay::kEventDetail;
  const char* level = e.severity == Severity::kAlarm     ? "alarm"
                      : e.severity == Severity::kWarning ? "warning"
                      : e.severity == Severity::kGood    ? "good"
                                                         : "info";
  title_ = prompt_ = std::string("event, ") + level +
                     (e.repeats > 1 ? ", repeated " + std::to_string(e.repeats) + " times" : "") +
                     " (Up/Down older/newer, Esc closes)";
  overlay_lines_ = {e.text};
  overlay_severities_ = {e.severity};
  if (e.agent_t_s) overlay_lines_.push_back("agent time " + fixed(*e.agent_t_s, 1) + " s");
}

void ViewModel::event_detail_key(int key) {
  if (key == kKeyUp || key == kKeyDown) {
    const std::vector<std::size_t> shown = shown_events();
    std::size_t pos = 0;
    for (std::size_t i = 0; i < shown.size(); ++i) {
      if (selected_event_ && events_dropped_ + shown[i] <= *selected_event_) pos = i;
    }
    if (key == kKeyUp && pos > 0) --pos;
    if (key == kKeyDown && pos + 1 < shown.size()) ++pos;
    if (pos < shown.size()) selected_event_ = events_dropped_ + shown[pos];
    open_event_detail();
    return;
  }
  if (key == kKeyEscape || key == kKeyEnter || key == 'q') close_overlay();
}

// Names the vehicle once the station knows more than one.
std::string ViewModel::prefix(const std::string& vehicle) const {
  if (vehicles_.size() < 2 || vehicle.empty()) return "";
  return vehicle + ": ";
}

bool ViewModel::experiment_running() const {
  return std::any_of(vehicles_.begin(), vehicles_.end(), [](const auto& entry) {
    return entry.second.have_telemetry && entry.second.telemetry.mode == Mode::kSelfOscillation;
  });
}

// ---- Keys --------------------------------------------------------------------------------

std::vector<CommandOut> ViewModel::on_key(int key, double now_s) {
  switch (overlay_) {
    case Overlay::kNone:
      return main_key(key, now_s);
    case Overlay::kHelp:
      help_key(key);
      return {};
    case Overlay::kConfirmApprove:
    case Overlay::kConfirmReject:
    case Overlay::kConfirmQuit:
      return confirm_key(key, now_s);
    case Overlay::kConfirmRevert:
      return revert_key(key, now_s);
    case Overlay::kConfirmValidate:
      return validate_key(key, now_s);
    case Overlay::kHeadingForm:
    case Overlay::kManualForm:
    case Overlay::kExperimentForm:
      return form_key(key, now_s);
    case Overlay::kVehiclePicker:
      picker_key(key, now_s);
      return {};
    case Overlay::kChooseModel:
      return choose_key(key, now_s);
    case Overlay::kEventDetail:
      event_detail_key(key);
      return {};
    case Overlay::kConfirmCommand:
      return confirm_command_key(key, now_s);
  }
  return {};
}

bool ViewModel::commands_allowed(double now_s) {
  if (config_.replay) {
    add_event(now_s, Severity::kWarning, kReplayDisabled);
    return false;
  }
  if (!config_.read_only.empty()) {
    add_event(now_s, Severity::kWarning, config_.read_only + ": nothing sent");
    return false;
  }
  if (current_.empty()) {
    add_event(now_s, Severity::kWarning, "no vehicle seen yet: nothing sent");
    return false;
  }
  return true;
}

std::vector<CommandOut> ViewModel::main_key(int key, double now_s) {
  if (log_key(key)) return {};
  switch (key) {
    case '?': {
      overlay_ = Overlay::kHelp;
      title_ = prompt_ = config_.replay ? "replay keys" : "keys";
      overlay_lines_ = config_.replay ? replay_help_lines() : help_lines();
      for (const std::string& line : glossary_lines()) overlay_lines_.push_back(line);
      overlay_severities_.assign(overlay_lines_.size(), Severity::kNormal);
      return {};
    }
    case 'q': {
      // Every vehicle's running experiment and waiting proposal, not only the one on screen.
      std::string experiments, proposals;
      for (const auto& [id, vs] : vehicles_) {
        if (vs.have_telemetry && vs.telemetry.mode == Mode::kSelfOscillation) {
          experiments += (experiments.empty() ? "" : ", ") + id;
        }
        if (vs.proposal && vs.proposal->state == ProposalState::kPending &&
            vs.superseded != vs.proposal->proposal_id) {
          proposals += (proposals.empty() ? "" : ", ") + id + " #" +
                       std::to_string(vs.proposal->proposal_id);
        }
      }
      if (config_.replay || (experiments.empty() && proposals.empty())) {
        quit_ = true;
      } else {
        overlay_ = Overlay::kConfirmQuit;
        std::string why;
        if (!experiments.empty()) {
          why = "an experiment is running on " + experiments +
                ": without this station's heartbeat the agent aborts it";
        }
        if (!proposals.empty()) {
          why += (why.empty() ? "" : "; ") + std::string("a proposal waits for a decision (") +
                 proposals + "): quitting leaves it undecided (and a demo stops its agent)";
        }
        title_ = prompt_ = why + ". Quit? (y: quit, any other key: stay)";
      }
      return {};
    }
    case 'v':
      overlay_ = Overlay::kVehiclePicker;
      title_ = prompt_ = vehicles_.empty() ? "no vehicle seen yet" : "pick the vehicle";
      picker_index_ = 0;
      for (const auto& entry : vehicles_) {
        if (entry.first == current_) break;
        ++picker_index_;
      }
      if (picker_index_ >= vehicles_.size()) picker_index_ = 0;
      return {};
    case 'h':
    case 'e':
    case 'x':
    case 'i':
    case 'm':
    case 'f':
    case 'a':
    case 'r':
    case 'c':
    case 'u':
    case 's':
      break;
    default:
      return {};
  }
  if (!commands_allowed(now_s)) return {};
  if (const std::string why = unavailable(key); !why.empty()) {
    add_event(now_s, Severity::kWarning, why + ": nothing sent");
    return {};
  }
  if (const VehicleState* lost = current_state();
      lost != nullptr && link_state(*lost, now_s) == LinkState::kLost) {
    add_event(now_s, Severity::kWarning,
              "the link to " + current_ + " is LOST (" + fixed(now_s - lost->telemetry_s, 0) +
                  " s): a command may not arrive, or arrive too late and be refused as expired");
  }

  const VehicleState* v = current_state();
  CommandOut c;
  c.vehicle_id = current_;
  switch (key) {
    case 'h':
      open_form(Overlay::kHeadingForm,
                current_ + ": new heading [deg] in [0, 360)" +
                    (v != nullptr && v->have_telemetry
                         ? ", now " + fixed(rad_to_deg(wrap_2pi(v->telemetry.heading_rad)), 1)
                         : std::string()) +
                    " (Enter sends, Esc cancels)",
                {{"heading [deg]", "", true}});
      return {};
    case 'e':
      open_experiment_form();
      return {};
    case 'm':
      if (v == nullptr || !v->have_telemetry) {
        add_event(now_s, Severity::kWarning,
                  "manual rudder: no telemetry yet, the rudder limit is unknown");
        return {};
      }
      open_form(
          Overlay::kManualForm,
          current_ + ": manual rudder [deg], within +/-" +
              fixed(rad_to_deg(v->limits ? v->limits->rudder_max_rad : v->telemetry.rudder_max_rad),
                    1) +
              " (Enter sends, Esc cancels)",
          {{"rudder [deg]", "", true}});
      return {};
    case 'x':
      c.kind = CommandKind::kAbort;
      return send(c, "abort", "", now_s);
    case 'i':
      c.kind = CommandKind::kIdle;
      if (v == nullptr || !v->have_telemetry || v->telemetry.mode == Mode::kIdle) {
        return send(c, "idle", "", now_s);
      }
      ask_before(c, "idle", "",
                 current_ + ": leave " + to_string(v->telemetry.mode) +
                     " for IDLE: the rudder centres and nothing holds the heading. "
                     "Send? (y: send, any other key: cancel)");
      return {};
    case 'f':
      if (v == nullptr || !v->have_telemetry) {
        add_event(now_s, Severity::kWarning, "estimator: no telemetry yet, nothing sent");
        return {};
      }
      c.kind = CommandKind::kSetEstimator;
      c.estimator = v->telemetry.estimator == Estimator::kKalman ? Estimator::kEulerBackward
                                                                 : Estimator::kKalman;
      if (v->telemetry.mode == Mode::kHeadingHold || v->telemetry.mode == Mode::kSelfOscillation) {
        ask_before(
            c, std::string("estimator switch to ") + to_string(c.estimator), to_string(c.estimator),
            current_ + ": switch the yaw-rate estimator " + to_string(v->telemetry.estimator) +
                " -> " + to_string(c.estimator) + " in " + to_string(v->telemetry.mode) +
                (v->telemetry.mode == Mode::kSelfOscillation
                     ? " (the relay goes on; heading hold after it uses the new one)"
                     : ": the loop's yaw rate changes now") +
                ". Send? (y: send, any other key: cancel)");
        return {};
      }
      return send(c, std::string("estimator switch to ") + to_string(c.estimator),
                  to_string(c.estimator), now_s);
    case 'a':
      open_confirm(Overlay::kConfirmApprove, now_s);
      return {};
    case 'r':
      open_confirm(Overlay::kConfirmReject, now_s);
      return {};
    case 'c':
      open_choose(now_s);
      return {};
    case 'u':
      open_revert(now_s);
      return {};
    case 's':
      open_validate(now_s);
      return {};
    default:
      return {};
  }
}

void ViewModel::ask_before(CommandOut command, std::string what, std::string detail,
                           std::string question) {
  overlay_ = Overlay::kConfirmCommand;
  title_ = prompt_ = std::move(question);
  overlay_lines_.clear();
  confirm_vehicle_ = command.vehicle_id;
  asked_ = AskedCommand{std::move(command), std::move(what), std::move(detail)};
}

std::vector<CommandOut> ViewModel::confirm_command_key(int key, double now_s) {
  std::optional<AskedCommand> asked = std::move(asked_);
  close_overlay();
  if (!asked) return {};
  if (key != 'y') {
    add_event(now_s, Severity::kNormal,
              prefix(asked->command.vehicle_id) + asked->what + " cancelled");
    return {};
  }
  return send(std::move(asked->command), std::move(asked->what), std::move(asked->detail), now_s);
}

// What the agent refuses in its current mode (supervisor.cpp, autopilot.cpp), so that the
// station says so at once instead of sending and showing the refusal.
std::string ViewModel::unavailable(int key) const {
  if (!config_.read_only.empty() && sends_command(key)) return config_.read_only;
  const VehicleState* v = current_state();
  if (v == nullptr || !v->have_telemetry) return {};
  const Mode mode = v->telemetry.mode;
  const bool validating = v->active_gains.validation.state == ValidationState::kRunning;
  switch (key) {
    case 'e':
      if (mode == Mode::kSelfOscillation) return "experiment: one is already running";
      if (mode == Mode::kFailsafe) return "experiment: in FAILSAFE, hold a heading first";
      if (v->status && !v->status->compass_healthy) {
        return "experiment: no fresh compass heading";
      }
      break;
    case 'x':
      if (mode != Mode::kSelfOscillation && mode != Mode::kManual && !validating) {
        std::string others;
        for (const auto& [id, vs] : vehicles_) {
          if (id != current_ && vs.have_telemetry && vs.telemetry.mode == Mode::kSelfOscillation) {
            others += (others.empty() ? "" : ", ") + id;
          }
        }
        return std::string("abort: nothing to abort in ") + to_string(mode) +
               (others.empty()
                    ? ""
                    : " on " + current_ + "; an experiment runs on " + others + " (v picks it)");
      }
      break;
    case 'a':
      if (mode == Mode::kSelfOscillation) return "approve: not while an experiment runs";
      break;
    case 's':
      if (mode != Mode::kHeadingHold) {
        return std::string("validation: needs HEADING_HOLD, the vehicle is in ") + to_string(mode);
      }
      if (validating) return "validation: one is already running";
      break;
    default:
      break;
  }
  return {};
}

// The validation step asks first: the boat turns by the agent's configured step.
void ViewModel::open_validate(double now_s) {
  const VehicleState* v = current_state();
  if (v == nullptr || !v->have_active_gains || !v->have_telemetry) {
    add_event(now_s, Severity::kWarning, "validation: no telemetry or gains yet: nothing sent");
    return;
  }
  if (v->active_gains.source_proposal_id == 0) {
    add_event(now_s, Severity::kWarning,
              "validation: the configured gains are in force; approve a proposal first");
    return;
  }
  if (v->telemetry.mode != Mode::kHeadingHold) {
    add_event(now_s, Severity::kWarning,
              std::string("validation: starts from HEADING_HOLD, the mode is ") +
                  to_string(v->telemetry.mode) + ": nothing sent");
    return;
  }
  confirm_vehicle_ = current_;
  confirm_proposal_id_ = v->active_gains.source_proposal_id;
  overlay_ = Overlay::kConfirmValidate;
  title_ = prompt_ = "validate the gains of proposal " + std::to_string(confirm_proposal_id_) +
                     ": step the heading to starboard? (y: step, any other key: cancel)";
  overlay_lines_ = {
      "the agent steps the reference by its validation step (30 deg by default) from " +
          fixed(rad_to_deg(v->telemetry.reference_rad), 1) + " deg and holds the new heading",
      "it compares the measured overshoot, first maximum and rise with the prediction;",
      "outside the band, u reverts. Any new heading, mode or gains aborts the step."};
}

std::vector<CommandOut> ViewModel::validate_key(int key, double now_s) {
  return answer_about_gains(key, now_s, CommandKind::kValidateStep, "validation step of");
}

// REVERT asks first, naming the gains in force; the agent answers which gains it restored.
void ViewModel::open_revert(double now_s) {
  const VehicleState* v = current_state();
  if (v == nullptr || !v->have_active_gains) {
    add_event(now_s, Severity::kWarning,
              "revert: the gains in force are not known yet: nothing sent");
    return;
  }
  if (v->active_gains.source_proposal_id == 0) {
    add_event(now_s, Severity::kWarning,
              "revert: the configured gains are in force: nothing to revert");
    return;
  }
  confirm_vehicle_ = current_;
  confirm_proposal_id_ = v->active_gains.source_proposal_id;
  overlay_ = Overlay::kConfirmRevert;
  title_ = prompt_ = "revert the gains of proposal " + std::to_string(confirm_proposal_id_) +
                     " to the ones in force before it? (y: revert, any other key: cancel)";
  overlay_lines_ = {"the agent switches at once, bumplessly, and says which gains it restored",
                    "(an earlier approval, or the configured gains after the first one)"};
}

// The answer to a question about the gains in force (revert, validation step): 'y' sends
// `kind` to the vehicle asked about, unless its gains changed while the question was open.
std::vector<CommandOut> ViewModel::answer_about_gains(int key, double now_s, CommandKind kind,
                                                      const std::string& what_of) {
  const std::string vehicle = confirm_vehicle_;
  const std::uint32_t id = confirm_proposal_id_;
  close_overlay();
  const std::string what = what_of + " the gains of proposal " + std::to_string(id);
  if (key != 'y') {
    add_event(now_s, Severity::kNormal, prefix(vehicle) + what + " cancelled");
    return {};
  }
  auto it = vehicles_.find(vehicle);
  if (it == vehicles_.end() || !it->second.have_active_gains ||
      it->second.active_gains.source_proposal_id != id) {
    add_event(now_s, Severity::kWarning,
              prefix(vehicle) + "the gains in force changed meanwhile: nothing sent");
    return {};
  }
  CommandOut c;
  c.vehicle_id = vehicle;
  c.kind = kind;  // VALIDATE_STEP: heading_rad 0, the agent's configured step
  return send(c, what, std::to_string(id), now_s);
}

std::vector<CommandOut> ViewModel::revert_key(int key, double now_s) {
  return answer_about_gains(key, now_s, CommandKind::kRevert, "revert of");
}

void ViewModel::help_key(int key) {
  const std::size_t last = overlay_lines_.empty() ? 0 : overlay_lines_.size() - 1;
  if (key == kKeyUp && overlay_scroll_ > 0) --overlay_scroll_;
  if (key == kKeyDown && overlay_scroll_ < last) ++overlay_scroll_;
  if (key == kKeyPageUp) overlay_scroll_ = overlay_scroll_ > 10 ? overlay_scroll_ - 10 : 0;
  if (key == kKeyPageDown) overlay_scroll_ = std::min(last, overlay_scroll_ + 10);
  if (key == kKeyEscape || key == '?' || key == kKeyEnter || key == 'q') close_overlay();
}

// Why 'a', 'r' or 'c' cannot act on the shown proposal; empty when they can. A proposal the
// agent superseded (by its message or by accepting a model choice), or one whose model choice
// is still unanswered, is never approved from here.
std::string ViewModel::not_decidable(const VehicleState& v, double now_s) const {
  if (!v.proposal) return "no pending proposal";
  const Proposal& p = *v.proposal;
  const std::string name = "proposal " + std::to_string(p.proposal_id);
  if (p.state == ProposalState::kSuperseded) {
    return "no pending proposal: " + name + " was superseded, the new one follows";
  }
  if (p.state != ProposalState::kPending) {
    return "no pending proposal (" + name + " " + to_string(p.state) + ")";
  }
  if (v.superseded == p.proposal_id) {
    return "no pending proposal: " + name +
           " was superseded by the model choice, the new one follows";
  }
  if (v.choice_for == p.proposal_id && now_s - v.choice_sent_s < kChoiceAnswerWaitS) {
    return name + ": the model choice waits for the agent; decide on the new proposal";
  }
  return {};
}

void ViewModel::add_overlay_line(std::string text, Severity severity) {
  overlay_severities_.resize(overlay_lines_.size(), Severity::kNormal);
  overlay_lines_.push_back(std::move(text));
  overlay_severities_.push_back(severity);
}

void ViewModel::open_confirm(Overlay overlay, double now_s) {
  const VehicleState* v = current_state();
  const std::string why = v == nullptr ? "no pending proposal" : not_decidable(*v, now_s);
  if (!why.empty()) {
    add_event(now_s, Severity::kWarning, why);
    return;
  }
  const Proposal& p = *v->proposal;
  overlay_ = overlay;
  confirm_vehicle_ = current_;
  confirm_proposal_id_ = p.proposal_id;
  const bool approve = overlay == Overlay::kConfirmApprove;
  title_ = prompt_ = std::string(approve ? "approve" : "reject") + " proposal " +
                     std::to_string(p.proposal_id) + " (experiment " +
                     std::to_string(p.experiment_id) + ") for " + current_ +
                     "? (y: " + (approve ? "approve" : "reject") + ", any other key: cancel)";
  overlay_lines_.clear();
  overlay_severities_.clear();
  const ModelPanel m = model_panel(p, estimator_in_use(v->have_telemetry, v->telemetry));
  add_overlay_line("gains from the " + m.method +
                   " model: " + estimate_line(m.estimates[static_cast<std::size_t>(p.method)]));
  for (const std::string& w : m.warnings) add_overlay_line(w, Severity::kWarning);
  if (m.fit.available && !m.fit.poor) add_overlay_line(fit_line(m.fit));
  add_overlay_line("");
  char buf[160];
  std::snprintf(buf, sizeof buf, "%-10s %12s    %12s  %9s", "gain", "active", "proposed", "change");
  add_overlay_line(buf);
  for (const GainRow& row : gain_rows(v)) {
    const std::string change = row.change_percent ? (row.change_percent.value() >= 0.0 ? "+" : "") +
                                                        fixed(row.change_percent.value(), 1) + " %"
                                                  : "n/a";
    const char* unit = row.name == "|r| limit" ? "  deg/s" : "";
    std::snprintf(buf, sizeof buf, "%-10s %12s -> %12s  %9s%s", row.name.c_str(),
                  significant(row.active).c_str(), significant(row.proposed.value_or(0.0)).c_str(),
                  change.c_str(), unit);
    add_overlay_line(buf);
  }
  for (const StepView& step : m.steps) {
    add_overlay_line("predicted 30 deg step, " + step_line(step), step.severity);
  }
}

void ViewModel::open_choose(double now_s) {
  const VehicleState* v = current_state();
  const std::string why = v == nullptr ? "no pending proposal" : not_decidable(*v, now_s);
  if (!why.empty()) {
    add_event(now_s, Severity::kWarning, "model choice: " + why);
    return;
  }
  const Proposal& p = *v->proposal;
  const std::string id = std::to_string(p.proposal_id);
  const std::string experiment = std::to_string(p.experiment_id);
  overlay_ = Overlay::kChooseModel;
  confirm_vehicle_ = current_;
  confirm_proposal_id_ = p.proposal_id;
  model_cursor_ = static_cast<std::size_t>(p.method);
  title_ = prompt_ = "design proposal " + id + " (experiment " + experiment + ") for " + current_ +
                     " from which model? (1-3 or Up/Down, Enter: choose; Esc: cancel)";
  overlay_lines_.clear();
  overlay_severities_.clear();
  add_overlay_line("* the proposed gains come from it   - cannot be chosen");
  const ModelPanel m = model_panel(p, estimator_in_use(v->have_telemetry, v->telemetry));
  if (m.fit.available) {
    add_overlay_line(fit_line(m.fit), m.fit.poor ? Severity::kWarning : Severity::kNormal);
  }
  add_overlay_line("Choosing sends CHOOSE_MODEL for proposal " + id +
                   ": the agent designs experiment " + experiment +
                   " again from that model under a NEW proposal id. Proposal " + id +
                   " is then superseded; approval ('a') applies to the new proposal only.");
}

std::vector<CommandOut> ViewModel::choose_key(int key, double now_s) {
  if (key == kKeyEscape) {
    const std::string vehicle = confirm_vehicle_;
    const std::uint32_t id = confirm_proposal_id_;
    close_overlay();
    add_event(now_s, Severity::kNormal,
              prefix(vehicle) + "model choice for proposal " + std::to_string(id) + " cancelled");
  } else if (key == kKeyUp) {
    if (model_cursor_ > 0) --model_cursor_;
    prompt_ = title_;
  } else if (key == kKeyDown) {
    if (model_cursor_ + 1 < kModelMethods) ++model_cursor_;
    prompt_ = title_;
  } else if (key >= '1' && key < '1' + static_cast<int>(kModelMethods)) {
    model_cursor_ = static_cast<std::size_t>(key - '1');
    return choose(model_cursor_, now_s);
  } else if (key == kKeyEnter) {
    return choose(model_cursor_, now_s);
  }
  return {};
}

// Sends CHOOSE_MODEL for the proposal captured when the overlay opened, or says on screen
// why that model cannot be chosen (the overlay stays open).
std::vector<CommandOut> ViewModel::choose(std::size_t index, double now_s) {
  const std::string vehicle = confirm_vehicle_;
  const std::uint32_t id = confirm_proposal_id_;
  const std::string name = "proposal " + std::to_string(id);
  auto it = vehicles_.find(vehicle);
  std::string why;
  if (it == vehicles_.end() || !it->second.proposal || it->second.proposal->proposal_id != id) {
    why = name + " is no longer shown";
  } else {
    why = not_decidable(it->second, now_s);
  }
  if (!why.empty()) {
    close_overlay();
    add_event(now_s, Severity::kWarning, prefix(vehicle) + why + ": nothing sent");
    return {};
  }
  VehicleState& v = it->second;
  const Proposal& p = *v.proposal;
  const auto method = static_cast<ModelMethod>(index);
  const ModelEstimate& e = p.estimate(method);
  const std::string model = to_string(method);
  if (method == p.method) {
    prompt_ =
        name + " is already designed from the " + model + " model: choose another, Esc cancels";
    return {};
  }
  if (!e.available || !e.designable) {
    const std::string reason = !e.available
                                   ? (e.reason.empty() ? "not available" : e.reason)
                                   : "no gains could be designed from it" +
                                         (e.reason.empty() ? std::string() : ": " + e.reason);
    prompt_ = model + " cannot be chosen: " + reason;
    add_event(now_s, Severity::kWarning,
              prefix(vehicle) + "model choice for " + name + ": " + prompt_);
    return {};
  }
  close_overlay();
  v.choice_for = id;
  v.choice_sent_s = now_s;
  CommandOut c;
  c.vehicle_id = vehicle;
  c.kind = CommandKind::kChooseModel;
  c.proposal_id = id;
  c.model_method = method;
  return send(c, "choice of the " + model + " model for " + name, std::to_string(id) + " " + model,
              now_s);
}

std::vector<CommandOut> ViewModel::confirm_key(int key, double now_s) {
  const Overlay overlay = overlay_;
  const std::string vehicle = confirm_vehicle_;
  const std::uint32_t id = confirm_proposal_id_;
  close_overlay();
  if (overlay == Overlay::kConfirmQuit) {
    if (key == 'y') quit_ = true;
    return {};
  }
  const bool approve = overlay == Overlay::kConfirmApprove;
  const std::string what =
      std::string(approve ? "approval" : "rejection") + " of proposal " + std::to_string(id);
  if (key != 'y') {
    add_event(now_s, Severity::kNormal, prefix(vehicle) + what + " cancelled");
    return {};
  }
  // on_proposal closes the dialog when the proposal changes; checked again for safety.
  auto it = vehicles_.find(vehicle);
  if (it == vehicles_.end() || !it->second.proposal || it->second.proposal->proposal_id != id ||
      it->second.proposal->state != ProposalState::kPending) {
    add_event(
        now_s, Severity::kWarning,
        prefix(vehicle) + "proposal " + std::to_string(id) + " is no longer pending: nothing sent");
    return {};
  }
  CommandOut c;
  c.vehicle_id = vehicle;
  c.kind = approve ? CommandKind::kApprove : CommandKind::kReject;
  c.proposal_id = id;
  return send(c, what, std::to_string(id), now_s);
}

void ViewModel::picker_key(int key, double now_s) {
  if (key == kKeyEscape) {
    close_overlay();
  } else if (key == kKeyUp) {
    if (picker_index_ > 0) --picker_index_;
  } else if (key == kKeyDown) {
    if (picker_index_ + 1 < vehicles_.size()) ++picker_index_;
  } else if (key == kKeyEnter) {
    if (picker_index_ < vehicles_.size()) {
      auto it = std::next(vehicles_.begin(), static_cast<std::ptrdiff_t>(picker_index_));
      if (it->first != current_) {
        current_ = it->first;
        add_event(now_s, Severity::kNormal, "now showing " + current_);
      }
    }
    close_overlay();
  }
}

void ViewModel::open_form(Overlay overlay, std::string title, std::vector<FormField> fields) {
  overlay_ = overlay;
  title_ = prompt_ = std::move(title);
  overlay_lines_.clear();
  form_ = std::move(fields);
  form_index_ = 0;
}

void ViewModel::close_overlay() {
  overlay_ = Overlay::kNone;
  title_.clear();
  prompt_.clear();
  overlay_lines_.clear();
  overlay_severities_.clear();
  form_.clear();
  form_index_ = 0;
  model_cursor_ = 0;
  overlay_scroll_ = 0;
  confirm_vehicle_.clear();
  confirm_proposal_id_ = 0;
  asked_.reset();
}

std::vector<CommandOut> ViewModel::form_key(int key, double now_s) {
  const std::size_t n = form_.size();
  if (key == kKeyEscape) {
    close_overlay();
  } else if (key == kKeyEnter) {
    return submit_form(now_s);
  } else if (key == kKeyUp) {
    form_index_ = (form_index_ + n - 1) % n;
  } else if (key == kKeyDown || key == kKeyTab) {
    form_index_ = (form_index_ + 1) % n;
  } else if (key == kKeyBackspace || key == '\b') {
    std::string& text = form_[form_index_].text;
    if (!text.empty()) text.pop_back();
    prompt_ = title_;
  } else if ((key >= '0' && key <= '9') || key == '.' || key == '-') {
    std::string& text = form_[form_index_].text;
    if (text.size() < kFieldMaxChars) text.push_back(static_cast<char>(key));
    prompt_ = title_;
  }
  return {};
}

std::vector<CommandOut> ViewModel::submit_form(double now_s) {
  CommandOut c;
  c.vehicle_id = current_;
  auto number_error = [this](const FormField& field, const std::string& rule) {
    prompt_ = field.label + ": " + (field.text.empty() ? "empty" : "'" + field.text + "'") +
              " is not " + rule;
  };

  if (overlay_ == Overlay::kHeadingForm) {
    const std::optional<double> deg = parse_number(form_[0].text);
    if (!deg) {
      number_error(form_[0], "a number");
      return {};
    }
    // Typed as a compass heading: 400 or -5 is a typing error, not 40 or 355.
    if (!(*deg >= 0.0 && *deg < 360.0)) {
      prompt_ = form_[0].label + ": " + form_[0].text + " is outside [0, 360)";
      return {};
    }
    c.kind = CommandKind::kSetHeading;
    c.heading_rad = deg_to_rad(*deg);
    close_overlay();
    return send(c, "heading " + fixed(rad_to_deg(c.heading_rad), 1) + " deg",
                fixed(rad_to_deg(c.heading_rad), 1) + " deg", now_s);
  }

  if (overlay_ == Overlay::kManualForm) {
    const VehicleState* v = current_state();
    const std::optional<double> deg = parse_number(form_[0].text);
    if (!deg) {
      number_error(form_[0], "a number");
      return {};
    }
    if (v == nullptr || !v->have_telemetry) {
      prompt_ = "rudder [deg]: no telemetry, the rudder limit is unknown";
      return {};
    }
    const double max_deg =
        rad_to_deg(v->limits ? v->limits->rudder_max_rad : v->telemetry.rudder_max_rad);
    if (std::abs(*deg) > max_deg + kRudderToleranceDeg) {
      prompt_ = form_[0].label + ": " + form_[0].text + " is outside +/-" + fixed(max_deg, 1);
      return {};
    }
    c.kind = CommandKind::kManualRudder;
    c.rudder_rad = deg_to_rad(*deg);
    close_overlay();
    return send(c, "manual rudder " + fixed(*deg, 1) + " deg", fixed(*deg, 1) + " deg", now_s);
  }

  // Experiment form: relay, hysteresis, half-periods, time limit, checked against the
  // agent's published limits (the same bounds it enforces) once they have arrived.
  const VehicleState* v = current_state();
  const AgentLimits* lim = v != nullptr && v->limits ? &*v->limits : nullptr;
  std::optional<double> values[4];
  for (std::size_t i : {0U, 1U, 3U}) {
    values[i] = parse_number(form_[i].text);
    if (!values[i] || *values[i] <= 0.0) {
      form_index_ = i;
      number_error(form_[i], "a positive number");
      return {};
    }
  }
  const std::optional<int> half_periods = parse_int(form_[2].text);
  const int n_min = lim != nullptr ? static_cast<int>(lim->half_periods_min) : 2;
  const int n_max = lim != nullptr ? static_cast<int>(lim->half_periods_max) : 50;
  if (!half_periods || *half_periods < n_min || *half_periods > n_max) {
    form_index_ = 2;
    number_error(form_[2],
                 "a whole number from " + std::to_string(n_min) + " to " + std::to_string(n_max));
    return {};
  }
  if (lim != nullptr) {
    auto outside = [this](std::size_t i, const std::string& range) {
      form_index_ = i;
      prompt_ = form_[i].label + ": " + form_[i].text + " is outside " + range;
      return std::vector<CommandOut>{};
    };
    const double relay = deg_to_rad(*values[0]);
    if (!(relay > lim->relay_min_rad && relay <= lim->relay_max_rad + kRudderToleranceDeg)) {
      return outside(0, "(" + general(rad_to_deg(lim->relay_min_rad)) + ", " +
                            fixed(rad_to_deg(lim->relay_max_rad), 1) + "] (the rudder limit)");
    }
    const double hyst = deg_to_rad(*values[1]);
    if (!(hyst >= lim->hysteresis_min_rad && hyst < lim->hysteresis_max_rad)) {
      return outside(1, "[" + fixed(rad_to_deg(lim->hysteresis_min_rad), 2) + ", " +
                            fixed(rad_to_deg(lim->hysteresis_max_rad), 1) +
                            ") (3 x the compass noise, the safety band)");
    }
    if (!(*values[3] >= lim->time_limit_min_s && *values[3] <= lim->time_limit_max_s)) {
      return outside(
          3, "[" + general(lim->time_limit_min_s) + ", " + general(lim->time_limit_max_s) + "] s");
    }
  }
  c.kind = CommandKind::kStartExperiment;
  c.relay_rudder_rad = deg_to_rad(*values[0]);
  c.hysteresis_rad = deg_to_rad(*values[1]);
  c.half_periods_required = static_cast<std::uint32_t>(*half_periods);
  c.time_limit_s = *values[3];
  const std::string what = "experiment start (relay " + general(*values[0]) + " deg, hysteresis " +
                           general(*values[1]) + " deg, " + std::to_string(*half_periods) +
                           " half-periods, " + general(*values[3]) + " s)";
  // Kept: if the agent refuses, 'e' opens the form with these values and its reason.
  last_experiment_form_.clear();
  for (const FormField& f : form_) last_experiment_form_.push_back(f.text);
  close_overlay();
  return send(c, what, "", now_s);
}

// The experiment form: prefilled from the agent's defaults (or, after a refusal, with what
// was typed), titled with the vehicle, the heading it oscillates about and the safety band.
void ViewModel::open_experiment_form() {
  const VehicleState* v = current_state();
  const AgentLimits* lim = v != nullptr && v->limits ? &*v->limits : nullptr;
  std::vector<std::string> values = {
      general(lim != nullptr ? rad_to_deg(lim->relay_default_rad) : config_.relay_deg),
      general(lim != nullptr ? rad_to_deg(lim->hysteresis_default_rad) : config_.hysteresis_deg),
      std::to_string(lim != nullptr ? static_cast<int>(lim->half_periods_default)
                                    : config_.half_periods),
      general(lim != nullptr ? lim->time_limit_default_s : config_.time_limit_s)};
  if (keep_experiment_form_ && last_experiment_form_.size() == values.size()) {
    values = last_experiment_form_;
  }
  std::string title = current_ + ": relay experiment";
  if (v != nullptr && v->have_telemetry) {
    const Telemetry& t = v->telemetry;
    const double centre = t.mode == Mode::kHeadingHold ? t.reference_rad : t.heading_rad;
    const double centre_deg = rad_to_deg(wrap_2pi(centre));
    title += " about " + fixed(centre_deg, 1) + " deg";
    if (lim != nullptr) {
      const double band_deg = rad_to_deg(lim->safety_band_rad);
      title += ", safety band +-" + general(band_deg) + " deg (" +
               fixed(rad_to_deg(wrap_2pi(deg_to_rad(centre_deg - band_deg))), 1) + " to " +
               fixed(rad_to_deg(wrap_2pi(deg_to_rad(centre_deg + band_deg))), 1) + ")";
    }
  }
  if (lim == nullptr) title += " (the agent's limits have not arrived: it checks on receipt)";
  title += " (Enter starts, Esc cancels)";
  open_form(Overlay::kExperimentForm, title,
            {{"relay [deg]", values[0], true},
             {"hysteresis [deg]", values[1], false},
             {"half-periods", values[2], false},
             {"time limit [s]", values[3], false}});
  if (!experiment_refusal_.empty()) {
    prompt_ = "the agent refused the last start: " + experiment_refusal_;
    experiment_refusal_.clear();
  }
}

std::vector<CommandOut> ViewModel::send(CommandOut command, std::string what, std::string detail,
                                        double now_s) {
  command.command_id = next_command_id_++;
  add_event(now_s, Severity::kNormal,
            prefix(command.vehicle_id) + "sent " + to_string(command.kind) +
                (detail.empty() ? "" : " " + detail));
  sent_[command.command_id] = {command.vehicle_id, command.kind, std::move(what), std::move(detail),
                               command.proposal_id};
  while (sent_.size() > kSentKept) sent_.erase(sent_.begin());
  pending_id_ = command.command_id;
  pending_since_s_ = now_s;
  return {command};
}

std::vector<HeartbeatOut> ViewModel::heartbeats(double now_s) {
  check_links(now_s);
  std::vector<HeartbeatOut> out;
  if (config_.replay || !config_.read_only.empty() || current_.empty()) return out;
  if (last_heartbeat_s_ && now_s - *last_heartbeat_s_ < kHeartbeatPeriodS) return out;
  last_heartbeat_s_ = now_s;
  out.push_back(HeartbeatOut{current_});
  for (const auto& entry : vehicles_) {
    if (entry.first != current_) out.push_back(HeartbeatOut{entry.first});
  }
  return out;
}

// ---- Screen ------------------------------------------------------------------------------

std::vector<GainRow> ViewModel::gain_rows(const VehicleState* v) const {
  Gains active;
  if (v != nullptr && v->have_active_gains) active = v->active_gains.gains;
  const Gains* proposed = nullptr;
  if (v != nullptr && v->proposal && v->proposal->state == ProposalState::kPending &&
      v->superseded != v->proposal->proposal_id) {
    proposed = &v->proposal->gains;
  }
  struct Spec {
    const char* name;
    const char* unit;
    double Gains::*field;
    double scale;
  };
  // Torque in the paper's units, V rad (n^2 delta); the yaw-rate limit in deg/s.
  const Spec specs[] = {
      {"K_I", "V rad/(rad s)", &Gains::k_i, 1.0},
      {"K_P", "V rad/rad", &Gains::k_p, 1.0},
      {"K_D", "V rad s/rad", &Gains::k_d, 1.0},
      {"k_rr comp", "V rad s2/rad2", &Gains::drag_comp, 1.0},
      {"|r| limit", "deg/s", &Gains::yaw_rate_limit_rps, rad_to_deg(1.0)},
      {"tau*", "V rad", &Gains::bias_torque, 1.0},
  };
  std::vector<GainRow> rows;
  for (const Spec& s : specs) {
    GainRow r;
    r.name = s.name;
    r.unit = s.unit;
    const double a = active.*s.field;
    r.active = a * s.scale;
    if (proposed != nullptr) {
      const double p = proposed->*s.field;
      r.proposed = p * s.scale;
      if (a != 0.0) r.change_percent = 100.0 * (p - a) / std::abs(a);
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

// The standing alarms of the current vehicle, most severe first.
std::vector<Alarm> ViewModel::alarms(const VehicleState* v, double now_s) const {
  std::vector<Alarm> out;
  if (v == nullptr || !v->have_telemetry) return out;
  const LinkState link = link_state(*v, now_s);
  if (v->agent_gone) {
    out.push_back({"AGENT STOPPED", fixed(now_s - v->telemetry_s, 0) + " s", Severity::kAlarm});
  } else if (link == LinkState::kLost) {
    out.push_back({"LINK LOST", fixed(now_s - v->telemetry_s, 0) + " s", Severity::kAlarm});
  }
  const Telemetry& t = v->telemetry;
  if (t.mode == Mode::kFailsafe) out.push_back({"FAILSAFE", "", Severity::kAlarm});
  if (v->status && !v->status->compass_healthy) {
    out.push_back({"COMPASS STALE", fixed(t.compass_age_s, 1) + " s", Severity::kAlarm});
  }
  if (v->active_gains.validation.state == ValidationState::kOutside) {
    out.push_back({"VALIDATION OUTSIDE", "u reverts", Severity::kAlarm});
  }
  return out;
}

Screen ViewModel::screen(double now_s) const {
  Screen s;
  s.vehicle_id = current_;
  s.mode = "NO DATA";
  s.recording = config_.recording;
  s.replay = config_.replay;
  s.read_only = !config_.read_only.empty();

  const VehicleState* v = current_state();
  if (v != nullptr) {
    s.link = link_state(*v, now_s);
    s.link_severity = link_severity(s.link);
    if (v->have_telemetry) {
      const Telemetry& t = v->telemetry;
      s.link_age_s = now_s - v->telemetry_s;
      s.mode = to_string(t.mode);
      s.mode_severity = s.link == LinkState::kLost ? Severity::kAlarm : mode_severity(t.mode);
      if (!v->seq_lost.empty()) {
        s.loss_percent =
            100.0 * static_cast<double>(v->lost_count) / static_cast<double>(v->seq_lost.size());
      }
      s.have_telemetry = true;
      s.heading_deg = rad_to_deg(wrap_2pi(t.heading_rad));
      s.reference_deg = rad_to_deg(wrap_2pi(t.reference_rad));
      s.error_deg = rad_to_deg(heading_error(t.reference_rad, t.heading_rad));
      s.yaw_rate_dps = rad_to_deg(t.yaw_rate_rps);
      s.rudder_deg = rad_to_deg(t.rudder_cmd_rad);
      s.rudder_max_deg = rad_to_deg(t.rudder_max_rad);
      s.estimator = to_string(t.estimator);
      s.compass_age_s = t.compass_age_s;
      s.relay_state = to_string(t.relay);
      s.relay_output_deg = rad_to_deg(t.relay_output_rad);
      s.relay_input_deg = rad_to_deg(t.relay_input_rad);
      s.relay_hysteresis_deg = rad_to_deg(t.relay_hysteresis_rad);
      const double oldest = now_s - config_.chart_window_s;
      s.heading_chart = window(v->heading_chart, oldest);
      s.rudder_chart = window(v->rudder_chart, oldest);
    }
    if (v->have_identification) {
      const Identification& id = v->identification;
      s.have_identification = true;
      s.identification = id;
      s.phase = to_string(id.phase);
      s.progress =
          id.required == 0
              ? 0.0
              : std::clamp(static_cast<double>(id.collected) / static_cast<double>(id.required),
                           0.0, 1.0);
      s.phase_severity = phase_severity(id.phase);
    }
    s.proposal = v->proposal;
    if (v->proposal) {
      const Proposal& p = *v->proposal;
      s.model = model_panel(p, estimator_in_use(v->have_telemetry, v->telemetry));
      s.proposal_decidable = not_decidable(*v, now_s).empty();
      s.proposal_status = to_string(p.state);
      s.proposal_severity = p.state == ProposalState::kPending    ? Severity::kWarning
                            : p.state == ProposalState::kApproved ? Severity::kGood
                                                                  : Severity::kNormal;
      if (p.state == ProposalState::kPending) {
        if (v->superseded == p.proposal_id) {
          s.proposal_status = "SUPERSEDED  new proposal follows";
          s.proposal_severity = Severity::kNormal;
        } else if (v->choice_for == p.proposal_id) {
          s.proposal_status = "PENDING  model choice sent";
        } else if (v->replaced) {
          s.proposal_status += "  replaces #" + std::to_string(*v->replaced);
        }
      }
    }
    s.have_active_gains = v->have_active_gains;
    s.active_source_proposal_id = v->active_gains.source_proposal_id;
    const Validation& val = v->active_gains.validation;
    switch (val.state) {
      case ValidationState::kNone:
        break;
      case ValidationState::kRunning:
        s.validation = "VALIDATING " + fixed(rad_to_deg(val.step_rad), 0) + " deg step, " +
                       fixed(val.duration_s, 0) + " s";
        s.validation_severity = Severity::kWarning;
        break;
      case ValidationState::kInside:
        s.validation = "VALIDATED inside the band";
        s.validation_detail = val.summary;
        s.validation_severity = Severity::kGood;
        break;
      case ValidationState::kOutside:
        s.validation = "VALIDATION OUTSIDE the band: u reverts";
        s.validation_detail = val.summary;
        s.validation_severity = Severity::kAlarm;
        s.offer_revert = true;
        break;
      case ValidationState::kAborted:
      case ValidationState::kUnmeasured:
        s.validation = val.state == ValidationState::kAborted ? "validation aborted"
                                                              : "validation not measured";
        s.validation_detail = val.reason;
        s.validation_severity = Severity::kWarning;
        break;
    }
    s.status = v->status;
    s.limits = v->limits;
    if (v->status) {
      for (const std::string& d : v->status->devices)
        s.devices += (s.devices.empty() ? "" : " | ") + d;
    }
    s.agent_events.assign(v->agent_events.begin(), v->agent_events.end());
    if (v->alert) {
      s.agent_alert = v->alert->text;
      s.agent_alert_severity =
          v->alert->level == EventLevel::kError ? Severity::kAlarm : Severity::kWarning;
    } else if (v->status && !v->status->warning.empty()) {
      s.agent_alert = v->status->warning;
      s.agent_alert_severity = Severity::kWarning;
    }
  }
  s.gains = gain_rows(v);
  const std::vector<std::size_t> shown = shown_events();
  for (std::size_t i : shown) {
    if (selected_event_ && events_dropped_ + i == *selected_event_) {
      s.event_selected = s.events.size();
    }
    s.events.push_back(events_[i]);
  }
  s.event_filter = filter_;
  s.events_hidden = events_.size() - shown.size();

  s.alarms = alarms(v, now_s);
  // A new alarm (by its name, without the running figures) rings once.
  std::vector<std::string> names;
  for (const Alarm& a : s.alarms) names.push_back(a.name);
  for (const std::string& n : names) {
    if (std::find(raised_alarms_.begin(), raised_alarms_.end(), n) == raised_alarms_.end()) {
      ++alarms_raised_;
    }
  }
  raised_alarms_ = std::move(names);
  s.alarms_raised = alarms_raised_;
  if (v != nullptr) {
    if (v->have_telemetry && (v->agent_gone || s.link == LinkState::kLost)) {
      s.stale = true;
      s.values_age_s = now_s - v->telemetry_s;
      s.stale_reason = v->agent_gone ? "AGENT STOPPED" : "LINK LOST";
    }
    if (v->have_telemetry) {
      const double speed = v->status ? v->status->speed_factor : 1.0;
      s.speed_factor = speed;
      s.show_agent_time = std::abs(speed - 1.0) > 1e-6;
      // Stale: the last time the agent told, not run on.
      s.agent_time_s = agent_time(*v, now_s).value_or(v->telemetry.loop_time_s);
    }
    if (v->proposal && v->proposal->state == ProposalState::kPending &&
        v->superseded != v->proposal->proposal_id) {
      s.proposal_flag = "PROPOSAL #" + std::to_string(v->proposal->proposal_id) + " WAITING";
    }
  }

  s.overlay = overlay_;
  s.prompt = prompt_;
  s.overlay_lines = overlay_lines_;
  s.overlay_severities = overlay_severities_;
  s.overlay_severities.resize(s.overlay_lines.size(), Severity::kNormal);
  s.model_cursor = model_cursor_;
  s.overlay_scroll = overlay_scroll_;
  s.form = form_;
  for (std::size_t i = 0; i < s.form.size(); ++i) s.form[i].selected = i == form_index_;
  std::size_t index = 0;
  for (const auto& [id, vs] : vehicles_) {
    VehicleRow row;
    row.vehicle_id = id;
    row.link = link_state(vs, now_s);
    row.age_s = vs.have_telemetry ? now_s - vs.telemetry_s : 0.0;
    row.mode = vs.have_telemetry ? to_string(vs.telemetry.mode) : "NO DATA";
    row.selected = overlay_ == Overlay::kVehiclePicker && index == picker_index_;
    row.current = id == current_;
    row.experiment = vs.have_telemetry && vs.telemetry.mode == Mode::kSelfOscillation;
    if (vs.proposal && vs.proposal->state == ProposalState::kPending &&
        vs.superseded != vs.proposal->proposal_id) {
      row.proposal_waiting = vs.proposal->proposal_id;
    }
    row.severity =
        std::max({link_severity(row.link),
                  vs.have_telemetry ? mode_severity(vs.telemetry.mode) : Severity::kNormal,
                  row.proposal_waiting != 0 ? Severity::kWarning : Severity::kNormal});
    if (vs.agent_gone) row.severity = Severity::kAlarm;
    s.vehicles.push_back(std::move(row));
    ++index;
  }

  if (pending_id_) {
    auto it = sent_.find(*pending_id_);
    if (it != sent_.end()) {
      s.pending = prefix(it->second.vehicle) + it->second.what + " sent, waiting for the agent";
      const double waited = now_s - pending_since_s_;
      if (waited >= kNoAnswerAfterS) s.pending += " (no answer for " + fixed(waited, 0) + " s)";
    }
  }

  switch (overlay_) {
    case Overlay::kNone:
      if (config_.replay) {
        s.footer = kReplayFooter;
        break;
      }
      for (const MainKey& k : kMainKeys) {
        KeyHint hint{std::string(1, static_cast<char>(k.key)), k.label, unavailable(k.key).empty()};
        if (hint.available)
          s.footer += (s.footer.empty() ? "" : "  ") + hint.key + " " + hint.label;
        s.keys.push_back(std::move(hint));
      }
      break;
    case Overlay::kHelp:
      s.footer = "Up/Down PgUp/PgDn scroll  Esc close";
      break;
    case Overlay::kEventDetail:
      s.footer = "Up/Down older/newer  Esc close";
      break;
    case Overlay::kConfirmCommand:
    case Overlay::kConfirmApprove:
    case Overlay::kConfirmReject:
    case Overlay::kConfirmQuit:
    case Overlay::kConfirmRevert:
    case Overlay::kConfirmValidate:
      s.footer = "y confirm  any other key cancels";
      break;
    case Overlay::kHeadingForm:
    case Overlay::kManualForm:
      s.footer = "0-9 . - type  Backspace delete  Enter send  Esc cancel";
      break;
    case Overlay::kExperimentForm:
      s.footer = "Up/Down/Tab field  0-9 . - type  Backspace delete  Enter start  Esc cancel";
      break;
    case Overlay::kVehiclePicker:
      s.footer = "Up/Down move  Enter select  Esc close";
      break;
    case Overlay::kChooseModel:
      s.footer = "1-3 choose  Up/Down move  Enter choose  Esc cancel";
      break;
  }
  return s;
}

}  // namespace helmtune::ground
