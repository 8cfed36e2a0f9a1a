// The report's shell: reads the recording onto the trial's clock, builds the figures of
// report.hpp from the pure parts (report_math.hpp) and writes them (report_svg.hpp).
#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "fields.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/identification.hpp"
#include "log_core.hpp"
#include "merge.hpp"
#include "report_svg.hpp"

namespace helmtune::log {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kDeg = "\xC2\xB0";
constexpr const char* kBlue = "#1f77b4";
constexpr const char* kRed = "#d62728";
constexpr const char* kGreen = "#2ca02c";
constexpr const char* kPurple = "#9467bd";
constexpr const char* kOrange = "#ff7f0e";
constexpr const char* kGrey = "#555555";

std::string fmt(double v, int precision = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

// Trial seconds with one decimal.
std::string secs(double t_s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f", t_s);
  return buf;
}

std::string estimator_label(msg::Estimator e) { return e == msg::ESTIMATOR_KALMAN ? "KF" : "EB"; }

struct Status {
  double t_s = 0.0;
  msg::IdentificationStatus m;
};

struct Proposal {
  double t_s = 0.0;
  msg::GainsProposal m;
};

// Everything the figures need, on the trial's clock.
struct Trial {
  std::vector<TrialSample> samples;
  std::vector<Status> statuses;
  std::vector<Proposal> proposals;
  std::vector<TrialEvent> other_events;          // gains and approvals
  std::map<std::uint32_t, double> propeller_n2;  // per experiment, from its ExperimentData
};

bool same_gains(const msg::ActiveGains& a, const msg::ActiveGains& b) {
  return a.source_proposal_id() == b.source_proposal_id() && a.gains() == b.gains();
}

Trial read_trial(const std::filesystem::path& path, std::vector<std::string>& warnings) {
  mcap::Reader reader;
  reader.open(path);
  std::vector<double> log_s, loop_s;
  std::vector<msg::Telemetry> telemetry;
  std::vector<std::pair<double, msg::IdentificationStatus>> statuses;
  std::vector<std::pair<double, msg::GainsProposal>> proposals;
  std::vector<std::pair<double, msg::ActiveGains>> gains;
  Trial trial;
  std::optional<std::uint64_t> first_ns;
  // A rotated file's restated state is the state at its start, not news: its approval is
  // no event, its identification status no experiment of this file.
  std::optional<Restated> restated = restated_of(reader.metadata());
  std::set<std::uint32_t> approved_before;
  mcap::MessageCursor cursor = reader.messages();
  while (auto m = cursor.next()) {
    const bool is_restated =
        restated && restated->messages > 0 && m->log_time == restated->log_time_ns;
    if (is_restated) --restated->messages;
    const auto channel = reader.channels().find(m->channel_id);
    if (channel == reader.channels().end()) continue;
    const auto type = channel_type(channel->second, reader.schemas());
    if (!type) continue;
    if (!first_ns) first_ns = m->log_time;
    using transport::MessageType;
    if (*type != MessageType::kTelemetry && *type != MessageType::kIdentificationStatus &&
        *type != MessageType::kGainsProposal && *type != MessageType::kActiveGains &&
        *type != MessageType::kExperimentData) {
      continue;  // not plotted, and not decoded
    }
    const double t_log = static_cast<double>(m->log_time - std::min(m->log_time, *first_ns)) * 1e-9;
    const bool ok = with_type(*type, [&]<typename T>() {
      T message;
      if (!transport::from_cdr(m->data.data(), m->data.size(), message)) return false;
      if constexpr (std::is_same_v<T, msg::Telemetry>) {
        log_s.push_back(t_log);
        loop_s.push_back(message.loop_time_s());
        telemetry.push_back(std::move(message));
      } else if constexpr (std::is_same_v<T, msg::IdentificationStatus>) {
        if (!is_restated) statuses.emplace_back(t_log, std::move(message));
      } else if constexpr (std::is_same_v<T, msg::GainsProposal>) {
        if (is_restated && message.state() == msg::PROPOSAL_APPROVED) {
          approved_before.insert(message.proposal_id());
        }
        proposals.emplace_back(t_log, std::move(message));
      } else if constexpr (std::is_same_v<T, msg::ActiveGains>) {
        gains.emplace_back(t_log, std::move(message));
      } else if constexpr (std::is_same_v<T, msg::ExperimentData>) {
        trial.propeller_n2[message.experiment_id()] = message.propeller_n2();
      }
      return true;
    });
    if (!ok) warnings.push_back(undecodable(channel->second, *m));
  }
  const std::vector<double> trial_s = trial_times(log_s, loop_s);
  const TrialClock clock(log_s, trial_s);
  trial.samples.reserve(telemetry.size());
  for (std::size_t i = 0; i < telemetry.size(); ++i) {
    const msg::Telemetry& m = telemetry[i];
    TrialSample s;
    s.t_s = trial_s[i];
    s.heading_rad = m.heading_rad();
    s.reference_rad = m.reference_rad();
    s.rudder_rad = m.rudder_cmd_rad();
    s.mode = m.mode();
    s.estimator = m.estimator();
    s.relay_state = m.relay_state();
    s.relay_output_rad = m.relay_output_rad();
    s.relay_hysteresis_rad = m.relay_hysteresis_rad();
    // Before the first compass reading the heading is a placeholder (compass_age_s -1).
    s.heading_valid = std::isfinite(m.heading_rad()) && m.compass_age_s() >= 0.0;
    trial.samples.push_back(s);
  }
  for (auto& [t, m] : statuses) trial.statuses.push_back({clock.at(t), std::move(m)});
  std::map<std::uint32_t, bool> approved;
  for (const std::uint32_t id : approved_before) approved[id] = true;
  for (auto& [t, m] : proposals) {
    if (m.state() == msg::PROPOSAL_APPROVED && !approved[m.proposal_id()]) {
      approved[m.proposal_id()] = true;
      trial.other_events.push_back(
          {clock.at(t), EventKind::kApproval, "approved #" + std::to_string(m.proposal_id())});
    }
    trial.proposals.push_back({clock.at(t), std::move(m)});
  }
  // The first ActiveGains is the state at the start, not a change.
  for (std::size_t i = 1; i < gains.size(); ++i) {
    if (same_gains(gains[i].second, gains[i - 1].second)) continue;
    const std::uint32_t id = gains[i].second.source_proposal_id();
    trial.other_events.push_back({clock.at(gains[i].first), EventKind::kGains,
                                  id == 0 ? "gains: config" : "gains #" + std::to_string(id)});
  }
  return trial;
}

std::vector<SvgMarker> markers(const std::vector<TrialEvent>& events, double x0, double x1) {
  std::vector<SvgMarker> out;
  for (const TrialEvent& e : events) {
    if (e.t_s >= x0 && e.t_s <= x1) out.push_back({e.t_s, e.label});
  }
  return out;
}

void write_file(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  out.flush();
  if (!out) throw std::runtime_error("cannot write " + file.string());
}

// The heading unwrapped across north (degrees), the reference unwrapped beside it.
void unwrapped_degrees(const std::vector<TrialSample>& s, std::vector<double>& heading_deg,
                       std::vector<double>& reference_deg) {
  std::vector<double> h(s.size()), r(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    h[i] = s[i].heading_valid ? s[i].heading_rad : kNaN;
    r[i] = s[i].reference_rad;
  }
  const std::vector<double> hu = unwrap_rad(h);
  const std::vector<double> ru = unwrap_near(r, hu);
  heading_deg.resize(s.size());
  reference_deg.resize(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    heading_deg[i] = rad_to_deg(hu[i]);
    reference_deg[i] = rad_to_deg(ru[i]);
  }
}

SvgFigure overview_figure(const Trial& trial, const std::vector<TrialEvent>& events,
                          const std::string& who) {
  SvgSeries heading{"heading", kBlue, {}, {}, SvgSeries::Style::kLine, false};
  SvgSeries reference{"reference", kRed, {}, {}, SvgSeries::Style::kSteps, true};
  SvgSeries rudder{"rudder command", kGreen, {}, {}, SvgSeries::Style::kLine, false};
  std::vector<double> h, r;
  unwrapped_degrees(trial.samples, h, r);
  for (std::size_t i = 0; i < trial.samples.size(); ++i) {
    const double t = trial.samples[i].t_s;
    heading.x.push_back(t);
    heading.y.push_back(h[i]);
    reference.x.push_back(t);
    reference.y.push_back(r[i]);
    rudder.x.push_back(t);
    rudder.y.push_back(rad_to_deg(trial.samples[i].rudder_rad));
  }
  SvgFigure f;
  f.title = "Heading and rudder, " + who;
  f.x_label = "trial time [s]";
  SvgPanel hp;
  hp.y_label = std::string("heading [") + kDeg + ", compass]";
  hp.y_ticks = TickStyle::kCompass;
  hp.height_px = 260.0;
  hp.series = {heading, reference};
  SvgPanel rp;
  rp.y_label = std::string("rudder [") + kDeg + "]";
  rp.height_px = 160.0;
  rp.series = {rudder};
  f.panels = {hp, rp};
  if (!trial.samples.empty()) {
    f.x0 = trial.samples.front().t_s;
    f.x1 = trial.samples.back().t_s;
  }
  f.markers = markers(events, f.x0, f.x1);
  return f;
}

// The self-oscillation stretches of the telemetry: samples [begin, end).
std::vector<std::pair<std::size_t, std::size_t>> relay_runs(const std::vector<TrialSample>& s) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t i = 0; i < s.size();) {
    if (s[i].mode != msg::MODE_SELF_OSCILLATION) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < s.size() && s[j].mode == msg::MODE_SELF_OSCILLATION) ++j;
    out.emplace_back(i, j);
    i = j;
  }
  return out;
}

std::size_t first_at_or_after(const std::vector<TrialSample>& s, double t_s) {
  return static_cast<std::size_t>(
      std::lower_bound(s.begin(), s.end(), t_s,
                       [](const TrialSample& a, double t) { return a.t_s < t; }) -
      s.begin());
}

struct ExperimentFigure {
  ExperimentWindow window;
  SvgFigure figure;
};

// Fig. 5: the relay input e = reference - heading against the hysteresis band +-x_a, the
// relay output (rudder command) against +-its amplitude, then what the monitor measured
// (Fig. 3): half-periods, X_m and x_a*, the spreads against their threshold, tau* (eq. 4) and,
// when the record gives n^2, I_r and k_rr of eqs. (2)-(3) as they converged.
std::optional<ExperimentFigure> experiment_figure(const Trial& trial, std::uint32_t id,
                                                  const std::vector<TrialEvent>& events,
                                                  const ReportOptions& options,
                                                  const std::string& who) {
  std::vector<const Status*> st;
  for (const Status& s : trial.statuses) {
    if (s.m.experiment_id() == id) st.push_back(&s);
  }
  if (st.empty()) return std::nullopt;
  ExperimentWindow w;
  w.experiment_id = id;
  w.statuses = st.size();
  w.start_s = st.front()->t_s;
  w.end_s = st.back()->t_s;
  const auto& s = trial.samples;
  std::size_t run_begin = s.size(), run_end = 0;
  for (const auto& [b, e] : relay_runs(s)) {
    if (s[e - 1].t_s < w.start_s - 2.0 || s[b].t_s > w.end_s + 2.0) continue;
    run_begin = std::min(run_begin, b);
    run_end = std::max(run_end, e);
  }
  if (run_begin < run_end) {
    w.start_s = std::min(w.start_s, s[run_begin].t_s);
    w.end_s = std::max(w.end_s, s[run_end - 1].t_s);
    for (std::size_t i = run_begin; i < run_end; ++i) {
      if (s[i].relay_hysteresis_rad > 0.0 && w.hysteresis_rad == 0.0) {
        w.hysteresis_rad = s[i].relay_hysteresis_rad;
      }
      if (s[i].relay_output_rad > 0.0 && w.relay_rad == 0.0) w.relay_rad = s[i].relay_output_rad;
    }
    w.half_periods = half_periods(s, run_begin, run_end);
  }
  const double x0 = w.start_s - options.experiment_margin_s;
  const double x1 = w.end_s + options.experiment_margin_s;
  const std::size_t b = first_at_or_after(s, x0), e = first_at_or_after(s, x1 + 1e-9);

  SvgSeries err{"e = reference - heading", kBlue, {}, {}, SvgSeries::Style::kLine, false};
  SvgSeries out{"rudder command", kGreen, {}, {}, SvgSeries::Style::kSteps, false};
  for (std::size_t i = b; i < e; ++i) {
    err.x.push_back(s[i].t_s);
    err.y.push_back(s[i].heading_valid
                        ? rad_to_deg(heading_error(s[i].reference_rad, s[i].heading_rad))
                        : kNaN);
    out.x.push_back(s[i].t_s);
    out.y.push_back(rad_to_deg(s[i].rudder_rad));
  }
  const Status& last = *st.back();
  SvgPanel pe;
  pe.y_label = std::string("relay input [") + kDeg + "]";
  pe.series = {err};
  const double xa = rad_to_deg(w.hysteresis_rad);
  if (xa > 0.0) {
    pe.levels.push_back({xa, "+x_a " + fmt(xa, 3) + kDeg, kGrey, true});
    pe.levels.push_back({-xa, "-x_a", kGrey, true});
  }
  const double xa_star = rad_to_deg(last.m.hysteresis_measured_rad());
  if (xa_star > 0.0) {
    pe.levels.push_back({xa_star, "+x_a* " + fmt(xa_star, 3) + kDeg, kOrange, true});
    pe.levels.push_back({-xa_star, "", kOrange, true});
  }
  SvgPanel po;
  po.y_label = std::string("relay output [") + kDeg + "]";
  po.height_px = 160.0;
  po.series = {out};
  const double relay = rad_to_deg(w.relay_rad);
  if (relay > 0.0) {
    po.levels.push_back({relay, "+" + fmt(relay, 3) + kDeg, kGrey, true});
    po.levels.push_back({-relay, "-" + fmt(relay, 3) + kDeg, kGrey, true});
  }

  SvgSeries hp_high{"half-period, relay high", kRed, {}, {}, SvgSeries::Style::kDots, false};
  SvgSeries hp_low{"half-period, relay low", kBlue, {}, {}, SvgSeries::Style::kDots, false};
  for (const HalfPeriod& h : w.half_periods) {
    SvgSeries& d = h.high ? hp_high : hp_low;
    d.x.push_back(h.end_s);
    d.y.push_back(h.duration_s);
  }
  SvgSeries half_t{"T/2 of the monitor", kGrey, {}, {}, SvgSeries::Style::kSteps, true};
  SvgSeries xm{"X_m", kBlue, {}, {}, SvgSeries::Style::kSteps, false};
  SvgSeries xs{"x_a*", kOrange, {}, {}, SvgSeries::Style::kSteps, false};
  SvgSeries x0s{"offset X_0", kPurple, {}, {}, SvgSeries::Style::kSteps, false};
  SvgSeries sa{"spread X_m", kBlue, {}, {}, SvgSeries::Style::kSteps, false};
  SvgSeries sp{"spread T", kRed, {}, {}, SvgSeries::Style::kSteps, false};
  SvgSeries sh{"spread x_a*", kOrange, {}, {}, SvgSeries::Style::kSteps, false};
  SvgSeries sth{"threshold", kGrey, {}, {}, SvgSeries::Style::kSteps, true};
  SvgSeries tau{"tau* (eq. 4)", kPurple, {}, {}, SvgSeries::Style::kSteps, false};
  SvgSeries ir{"I_r (eq. 2)", kBlue, {}, {}, SvgSeries::Style::kDots, false};
  SvgSeries krr{"k_rr (eq. 3)", kRed, {}, {}, SvgSeries::Style::kDots, false};
  const auto n2 = trial.propeller_n2.find(id);
  for (const Status* p : st) {
    const msg::IdentificationStatus& m = p->m;
    if (m.half_periods_collected() == 0) continue;
    const double t = p->t_s;
    const auto put = [t](SvgSeries& ser, double v) {
      ser.x.push_back(t);
      ser.y.push_back(v);
    };
    put(half_t, m.period_s() > 0.0 ? 0.5 * m.period_s() : kNaN);
    put(xm, m.amplitude_rad() > 0.0 ? rad_to_deg(m.amplitude_rad()) : kNaN);
    put(xs, m.hysteresis_measured_rad() > 0.0 ? rad_to_deg(m.hysteresis_measured_rad()) : kNaN);
    put(x0s, rad_to_deg(m.offset_rad()));
    put(sa, 100.0 * m.spread_amplitude());
    put(sp, 100.0 * m.spread_period());
    put(sh, 100.0 * m.spread_hysteresis());
    put(sth, 100.0 * m.spread_threshold());
    put(tau, m.bias_torque());
    if (n2 != trial.propeller_n2.end() && w.relay_rad > 0.0) {
      OscillationMeasurement om;
      om.relay_torque = n2->second * w.relay_rad;
      om.hysteresis_rad = m.hysteresis_measured_rad();
      om.amplitude_rad = m.amplitude_rad();
      om.offset_rad = m.offset_rad();
      om.time_high_s = m.time_high_s();
      om.time_low_s = m.time_low_s();
      const Result<IdentifiedParameters> r = identify(om);
      put(ir, r ? r->inertia : kNaN);
      put(krr, r ? r->quadratic_drag : kNaN);
    }
  }
  SvgPanel ph;
  ph.y_label = "half-period [s]";
  ph.height_px = 150.0;
  ph.series = {hp_high, hp_low, half_t};
  SvgPanel px;
  px.y_label = std::string("[") + kDeg + "]";
  px.height_px = 150.0;
  px.series = {xm, xs, x0s};
  SvgPanel ps;
  ps.y_label = "spread [%]";
  ps.height_px = 130.0;
  ps.series = {sa, sp, sh, sth};
  SvgPanel pt;
  pt.y_label = "tau* [V rad]";
  pt.height_px = 130.0;
  pt.series = {tau};

  std::string title =
      "Experiment " + std::to_string(id) + " (Fig. 5), " + who + ": " + enum_name(last.m.phase());
  const Proposal* proposal = nullptr;
  for (const Proposal& p : trial.proposals) {
    if (p.m.experiment_id() == id) proposal = &p;
  }
  SvgPanel pm;
  pm.y_label = "[V rad s^2]";
  pm.height_px = 150.0;
  if (proposal) {
    const msg::GainsProposal& m = proposal->m;
    title += "; proposal " + std::to_string(m.proposal_id()) + ": I_r " + fmt(m.inertia()) +
             ", k_rr " + fmt(m.quadratic_drag()) + ", tau* " + fmt(m.bias_torque());
    pt.levels.push_back({m.bias_torque(), "proposed " + fmt(m.bias_torque()), kPurple, true});
    pm.levels.push_back({m.inertia(), "proposed I_r " + fmt(m.inertia()), kBlue, true});
    pm.levels.push_back(
        {m.quadratic_drag(), "proposed k_rr " + fmt(m.quadratic_drag()), kRed, true});
  }
  SvgFigure f;
  f.title = title;
  f.x_label = "trial time [s]";
  f.x0 = x0;
  f.x1 = x1;
  f.panels = {pe, po, ph, px, ps, pt};
  if (!ir.x.empty()) {
    pm.series = {ir, krr};
    f.panels.push_back(pm);
  } else if (proposal) {
    // Without the record's n^2 the estimates over time are not known: the proposal's only.
    f.panels.push_back(pm);
  }
  f.markers = markers(events, x0, x1);
  return ExperimentFigure{w, f};
}

// Figs. 6-7: heading error and rudder of one heading-hold segment.
SvgFigure hold_figure(const Trial& trial, const Segment& seg, const std::vector<TrialEvent>& events,
                      const std::string& who) {
  SvgSeries err{"reference - heading", kBlue, {}, {}, SvgSeries::Style::kLine, false};
  SvgSeries rud{"rudder command", kGreen, {}, {}, SvgSeries::Style::kLine, false};
  for (std::size_t i = seg.begin; i < seg.end; ++i) {
    const TrialSample& s = trial.samples[i];
    err.x.push_back(s.t_s);
    err.y.push_back(s.heading_valid ? rad_to_deg(heading_error(s.reference_rad, s.heading_rad))
                                    : kNaN);
    rud.x.push_back(s.t_s);
    rud.y.push_back(rad_to_deg(s.rudder_rad));
  }
  const std::string est = estimator_label(seg.estimator);
  SvgFigure f;
  f.title = "Heading hold on " + est + (est == "EB" ? " (Fig. 6)" : " (Fig. 7)") + ", " + who +
            ", " + secs(seg.start_s) + "-" + secs(seg.end_s) + " s, reference " +
            tick_label(rad_to_deg(wrap_2pi(seg.reference_rad)), 0.1) + kDeg;
  f.x_label = "trial time [s]";
  f.x0 = seg.start_s;
  f.x1 = seg.end_s;
  SvgPanel pe;
  pe.y_label = std::string("heading error [") + kDeg + "]";
  pe.series = {err};
  pe.levels.push_back({0.0, "", kGrey, false});
  SvgPanel pr;
  pr.y_label = std::string("rudder [") + kDeg + "]";
  pr.series = {rud};
  f.panels = {pe, pr};
  f.markers = markers(events, f.x0, f.x1);
  return f;
}

std::string spans(const std::vector<Segment>& segments, std::size_t max_listed) {
  std::string out;
  for (std::size_t i = 0; i < segments.size() && i < max_listed; ++i) {
    out += (i ? ", " : "") + secs(segments[i].start_s) + "-" + secs(segments[i].end_s) + " s";
  }
  if (segments.size() > max_listed) {
    out += " and " + std::to_string(segments.size() - max_listed) + " more";
  }
  return out;
}

void check(const ReportOptions& o) {
  const auto bad = [](const std::string& what) { throw std::invalid_argument("report: " + what); };
  if (!(o.psd_settle_s >= 0.0)) bad("psd_settle_s must be >= 0, got " + fmt(o.psd_settle_s));
  if (!(o.psd_min_length_s > 0.0)) {
    bad("psd_min_length_s must be > 0, got " + fmt(o.psd_min_length_s));
  }
  if (o.welch_samples < 8)
    bad("welch_samples must be >= 8, got " + std::to_string(o.welch_samples));
  if (!(o.hold_min_length_s >= 0.0)) {
    bad("hold_min_length_s must be >= 0, got " + fmt(o.hold_min_length_s));
  }
  if (o.hold_max_figures < 0) {
    bad("hold_max_figures must be >= 0, got " + std::to_string(o.hold_max_figures));
  }
  if (!(o.experiment_margin_s >= 0.0)) {
    bad("experiment_margin_s must be >= 0, got " + fmt(o.experiment_margin_s));
  }
}

}  // namespace

TrialReport write_trial_report(const std::filesystem::path& path, const std::filesystem::path& dir,
                               const ReportOptions& options) {
  check(options);
  const LogInfo info = read_info(path);
  TrialReport report;
  report.warnings = info.warnings;
  std::vector<std::string> decode_warnings;
  const Trial trial = read_trial(path, decode_warnings);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  const std::string who = info.vehicle_id.empty() ? path.filename().string() : info.vehicle_id;
  if (trial.samples.empty()) report.warnings.push_back("no telemetry: no figures of the trial");
  if (!trial.samples.empty()) {
    report.start_s = trial.samples.front().t_s;
    report.end_s = trial.samples.back().t_s;
  }
  report.events = trial_events(trial.samples, trial.other_events);
  const auto add = [&](const std::string& name, const std::string& section,
                       const std::string& caption, const SvgFigure& f) {
    write_file(dir / name, render_svg(f));
    report.figures.push_back({dir / name, section, caption});
  };

  if (!trial.samples.empty()) {
    add("heading.svg", "Overview",
        "Heading unwrapped across north (ticks in compass degrees), reference and rudder; "
        "dashed lines mark mode, estimator, heading, gain changes and approvals.",
        overview_figure(trial, report.events, who));
  }

  for (const ExperimentInfo& e : info.experiments) {
    const auto ef = experiment_figure(trial, e.experiment_id, report.events, options, who);
    if (!ef) continue;
    const std::string name = "experiment_" + std::to_string(e.experiment_id) + ".svg";
    add(name, "Experiments",
        "Experiment " + std::to_string(e.experiment_id) + ", " + secs(ef->window.start_s) + "-" +
            secs(ef->window.end_s) +
            " s: relay input against the hysteresis band, relay "
            "output, and what the monitor measured as it converged (Fig. 5).",
        ef->figure);
    report.experiments.push_back(ef->window);
  }

  std::vector<Segment> hold =
      hold_segments(trial.samples, report.events, {0.0, options.hold_min_length_s, 1.0});
  for (const msg::Estimator est : {msg::ESTIMATOR_EULER_BACKWARD, msg::ESTIMATOR_KALMAN}) {
    std::vector<Segment> mine;
    for (const Segment& s : hold) {
      if (s.estimator == est) mine.push_back(s);
    }
    if (mine.size() > static_cast<std::size_t>(options.hold_max_figures)) {
      report.warnings.push_back(std::to_string(mine.size()) + " heading-hold segments on " +
                                estimator_label(est) + ": figures of the " +
                                std::to_string(options.hold_max_figures) + " longest");
      std::stable_sort(mine.begin(), mine.end(), [](const Segment& a, const Segment& b) {
        return a.length_s() > b.length_s();
      });
      mine.resize(static_cast<std::size_t>(options.hold_max_figures));
      std::stable_sort(mine.begin(), mine.end(),
                       [](const Segment& a, const Segment& b) { return a.start_s < b.start_s; });
    }
    for (std::size_t k = 0; k < mine.size(); ++k) {
      char name[64];
      std::snprintf(name, sizeof name, "hold_%s_%02zu.svg", estimator_label(est).c_str(), k + 1);
      add(name, "Heading hold",
          "Heading hold on " + estimator_label(est) + ", " + secs(mine[k].start_s) + "-" +
              secs(mine[k].end_s) + " s (" +
              std::string(est == msg::ESTIMATOR_KALMAN ? "Fig. 7" : "Fig. 6") +
              "): heading error and rudder.",
          hold_figure(trial, mine[k], report.events, who));
      report.hold.push_back(mine[k]);
    }
  }

  const double rate_hz = median_rate_hz(trial.samples);
  if (rate_hz > 0.0) {
    const std::vector<Segment> steady = hold_segments(
        trial.samples, report.events, {options.psd_settle_s, options.psd_min_length_s, 1.0});
    report.psd =
        rudder_psd(trial.samples, comparable_segments(steady), rate_hz, options.welch_samples);
  }
  if (!report.psd.empty()) {
    SvgPanel p;
    p.y_label = "PSD [deg^2/Hz]";
    p.log_y = true;
    p.height_px = 300.0;
    for (const EstimatorPsd& e : report.psd) {
      const std::string est = estimator_label(e.estimator);
      p.series.push_back({est + " (" + spans(e.segments, 4) + "), " + std::to_string(e.windows) +
                              " windows, upper band " + fmt(e.upper_band_mean, 3) + " deg^2/Hz",
                          est == "EB" ? kRed : kBlue, e.psd.frequency_hz, e.psd.density,
                          SvgSeries::Style::kLine, false});
    }
    SvgFigure f;
    f.title = "High-passed rudder PSD per estimator (Fig. 8), " + who;
    f.x_label = "frequency [Hz]";
    f.panels = {p};
    add("rudder_psd.svg", "Rudder PSD",
        "Rudder through the 8th-order Butterworth high-pass (3/4 pi rad/sample), Welch "
        "averaged over steady heading-hold segments on the same gains and reference, " +
            fmt(options.psd_settle_s) + " s after each event left out, segments of at least " +
            fmt(options.psd_min_length_s) + " s (Fig. 8).",
        f);
  } else {
    report.warnings.push_back("rudder PSD: no steady heading-hold segment of at least " +
                              fmt(options.psd_min_length_s) + " s");
  }
  report.warnings.insert(report.warnings.end(), decode_warnings.begin(), decode_warnings.end());

  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>helmtune report: "
       << xml_escape(who) << "</title></head>\n<body style=\"font-family:sans-serif\">\n<h1>"
       << xml_escape(path.filename().string()) << "</h1>\n<p>vehicle "
       << xml_escape(info.vehicle_id) << ", agent " << xml_escape(info.agent_version) << ", "
       << utc_time(info.start_ns) << " to " << utc_time(info.end_ns) << "; trial time "
       << secs(report.start_s) << "-" << secs(report.end_s) << " s</p>\n";
  std::string section;
  for (const ReportFigure& f : report.figures) {
    if (f.section != section) {
      section = f.section;
      html << "<h2>" << xml_escape(section) << "</h2>\n";
    }
    html << "<figure><img src=\"" << xml_escape(f.file.filename().string()) << "\" alt=\""
         << xml_escape(f.file.stem().string()) << "\"><figcaption>" << xml_escape(f.caption)
         << "</figcaption></figure>\n";
  }
  if (!report.psd.empty()) {
    html << "<table border=\"1\" cellpadding=\"4\"><tr><th>estimator</th><th>segments (trial "
            "time)</th><th>Welch windows</th><th>upper-band mean [deg^2/Hz]</th></tr>\n";
    for (const EstimatorPsd& e : report.psd) {
      html << "<tr><td>" << estimator_label(e.estimator) << "</td><td>"
           << xml_escape(spans(e.segments, e.segments.size())) << "</td><td>" << e.windows
           << "</td><td>" << fmt(e.upper_band_mean, 3) << "</td></tr>\n";
    }
    html << "</table>\n";
  }
  for (const std::string& w : report.warnings) html << "<p>warning: " << xml_escape(w) << "</p>\n";
  html << "</body></html>\n";
  report.html = dir / "index.html";
  write_file(report.html, html.str());
  return report;
}

ReportResult write_report(const std::filesystem::path& path, const std::filesystem::path& dir) {
  const TrialReport r = write_trial_report(path, dir);
  ReportResult out;
  for (const ReportFigure& f : r.figures) out.files.push_back(f.file);
  out.files.push_back(r.html);
  for (const EstimatorPsd& e : r.psd) {
    PsdCurve c;
    c.estimator = estimator_label(e.estimator);
    c.segment_start_s = e.segments.front().start_s;
    for (const Segment& s : e.segments) c.segment_length_s += s.length_s();
    c.frequency_hz = e.psd.frequency_hz;
    c.density = e.psd.density;
    c.upper_band_mean = e.upper_band_mean;
    out.psd.push_back(std::move(c));
  }
  out.warnings = r.warnings;
  return out;
}

std::string psd_summary(const ReportResult& report) {
  if (report.psd.empty()) {
    return "psd: no steady heading-hold segment of at least " +
           fmt(ReportOptions{}.psd_min_length_s) + " s";
  }
  std::string out = "psd upper-band";
  for (std::size_t i = 0; i < report.psd.size(); ++i) {
    out += (i ? ", " : " ") + report.psd[i].estimator + " " +
           fmt(report.psd[i].upper_band_mean, 2) + " deg^2/Hz";
  }
  return out;
}

}  // namespace helmtune::log
