// The report: SVG plots written by hand (no libraries) and an index.html that shows them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <system_error>

#include "fields.hpp"
#include "helmtune/analysis.hpp"
#include "log_core.hpp"

namespace helmtune::log {
namespace {

constexpr double kTelemetryHz = 8.0;
constexpr double kMinSegmentS = 64.0;
constexpr double kMaxGapS = 1.0;  // a longer telemetry gap ends a heading-hold segment
constexpr int kFilterOrder = 8;
constexpr double kCutoffRadPerSample = 0.75 * std::numbers::pi;
constexpr int kWelchSegment = 128;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

struct Series {
  std::string name;
  std::string color;
  std::vector<double> x;
  std::vector<double> y;
  bool steps = false;  // drawn as a staircase (discrete states)
};

struct Note {
  double x = 0.0;
  std::string text;
};

struct Plot {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<Series> series;
  std::vector<Note> notes;  // vertical markers with a label
  bool log_y = false;
};

std::string fmt(double v, int precision = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

std::string xml(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Up to ~6 round tick values covering [lo, hi].
std::vector<double> ticks(double lo, double hi) {
  const double span = hi - lo;
  const double raw = span / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  const double step = (norm < 1.5 ? 1.0 : norm < 3.5 ? 2.0 : norm < 7.5 ? 5.0 : 10.0) * mag;
  std::vector<double> out;
  for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9 * span; t += step) out.push_back(t);
  return out;
}

std::string svg(const Plot& plot) {
  constexpr double kW = 900, kH = 360, kL = 70, kR = 20, kT = 40, kB = 50;
  const double pw = kW - kL - kR, ph = kH - kT - kB;
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  const auto ty = [&](double y) { return plot.log_y ? std::log10(y) : y; };
  for (const Series& s : plot.series) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.y[i]) || (plot.log_y && s.y[i] <= 0.0)) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, ty(s.y[i]));
      y1 = std::max(y1, ty(s.y[i]));
    }
  }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (x1 <= x0) x1 = x0 + 1;
  if (plot.log_y) {
    y0 = std::floor(y0);
    y1 = std::max(std::ceil(y1), y0 + 1);
  } else {
    const double pad = y1 > y0 ? 0.05 * (y1 - y0) : 1.0;
    y0 -= pad;
    y1 += pad;
  }
  const auto px = [&](double x) { return kL + (x - x0) / (x1 - x0) * pw; };
  const auto py = [&](double y) { return kT + (y1 - y) / (y1 - y0) * ph; };

  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kW << "\" height=\"" << kH
    << "\" viewBox=\"0 0 " << kW << " " << kH
    << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  o << "<text x=\"" << kW / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">"
    << xml(plot.title) << "</text>\n";
  o << "<rect x=\"" << kL << "\" y=\"" << kT << "\" width=\"" << pw << "\" height=\"" << ph
    << "\" fill=\"none\" stroke=\"black\"/>\n";
  for (const double t : ticks(x0, x1)) {
    o << "<line x1=\"" << px(t) << "\" y1=\"" << kT << "\" x2=\"" << px(t) << "\" y2=\"" << kT + ph
      << "\" stroke=\"#ddd\"/><text x=\"" << px(t) << "\" y=\"" << kT + ph + 16
      << "\" text-anchor=\"middle\">" << fmt(t) << "</text>\n";
  }
  std::vector<double> yt;
  if (plot.log_y) {
    for (double d = y0; d <= y1 + 1e-9; d += 1.0) yt.push_back(d);
  } else {
    yt = ticks(y0, y1);
  }
  for (const double t : yt) {
    o << "<line x1=\"" << kL << "\" y1=\"" << py(t) << "\" x2=\"" << kL + pw << "\" y2=\"" << py(t)
      << "\" stroke=\"#ddd\"/><text x=\"" << kL - 6 << "\" y=\"" << py(t) + 4
      << "\" text-anchor=\"end\">" << (plot.log_y ? "1e" + fmt(t) : fmt(t)) << "</text>\n";
  }
  o << "<text x=\"" << kL + pw / 2 << "\" y=\"" << kH - 10 << "\" text-anchor=\"middle\">"
    << xml(plot.x_label) << "</text>\n";
  o << "<text transform=\"translate(16," << kT + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
    << xml(plot.y_label) << "</text>\n";
  for (const Series& s : plot.series) {
    o << "<polyline fill=\"none\" stroke=\"" << s.color << "\" stroke-width=\"1.2\" points=\"";
    bool has_prev = false;
    double prev_y = 0.0;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.y[i]) || (plot.log_y && s.y[i] <= 0.0)) continue;
      const double y = py(ty(s.y[i]));
      if (s.steps && has_prev) o << fmt(px(s.x[i]), 6) << "," << fmt(prev_y, 6) << " ";
      o << fmt(px(s.x[i]), 6) << "," << fmt(y, 6) << " ";
      has_prev = true;
      prev_y = y;
    }
    o << "\"/>\n";
  }
  for (std::size_t i = 0; i < plot.notes.size(); ++i) {
    const Note& n = plot.notes[i];
    const double x = px(n.x);
    const double y = kT + 14.0 + 14.0 * static_cast<double>(i % 4);
    o << "<line x1=\"" << x << "\" y1=\"" << kT << "\" x2=\"" << x << "\" y2=\"" << kT + ph
      << "\" stroke=\"#888\" stroke-dasharray=\"4,3\"/>\n";
    o << "<text x=\"" << x - 4 << "\" y=\"" << y << "\" text-anchor=\"end\" fill=\"#333\">"
      << xml(n.text) << "</text>\n";
  }
  for (std::size_t i = 0; i < plot.series.size(); ++i) {
    const double y = kT + 16.0 + 16.0 * static_cast<double>(i);
    const double x = kL + pw - 330.0;
    o << "<line x1=\"" << x << "\" y1=\"" << y - 4 << "\" x2=\"" << x + 20 << "\" y2=\"" << y - 4
      << "\" stroke=\"" << plot.series[i].color << "\" stroke-width=\"2\"/><text x=\"" << x + 26
      << "\" y=\"" << y << "\">" << xml(plot.series[i].name) << "</text>\n";
  }
  o << "</svg>\n";
  return o.str();
}

void write_file(const std::filesystem::path& file, const std::string& text,
                std::vector<std::filesystem::path>& files) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  out.flush();
  if (!out) throw std::runtime_error("cannot write " + file.string());
  files.push_back(file);
}

struct Sample {
  double t = 0.0;  // s since the first message
  msg::Telemetry m;
};

double relay_level(msg::RelayState s) {
  return s == msg::RELAY_HIGH ? 1.0 : s == msg::RELAY_LOW ? -1.0 : 0.0;
}

std::string estimator_label(msg::Estimator e) { return e == msg::ESTIMATOR_KALMAN ? "KF" : "EB"; }

}  // namespace

ReportResult write_report(const std::filesystem::path& path, const std::filesystem::path& dir) {
  const LogInfo info = read_info(path);
  mcap::Reader reader;
  reader.open(path);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  ReportResult result;
  result.warnings = info.warnings;

  std::vector<Sample> telemetry;
  mcap::MessageCursor cursor = reader.messages();
  while (auto m = cursor.next()) {
    const auto channel = reader.channels().find(m->channel_id);
    if (channel == reader.channels().end() ||
        channel_type(channel->second, reader.schemas()) != transport::MessageType::kTelemetry) {
      continue;
    }
    Sample s;
    s.t = static_cast<double>(m->log_time - std::min(m->log_time, info.start_ns)) * 1e-9;
    if (!transport::from_cdr(m->data.data(), m->data.size(), s.m)) {
      result.warnings.push_back(undecodable(channel->second, *m));
      continue;
    }
    telemetry.push_back(std::move(s));
  }
  const std::string who = info.vehicle_id.empty() ? path.filename().string() : info.vehicle_id;

  Plot heading{"Heading and reference, " + who, "time [s]", "[deg]", {}, {}, false};
  Series h{"heading", "#1f77b4", {}, {}, false}, ref{"reference", "#d62728", {}, {}, true};
  Series rudder{"rudder command", "#2ca02c", {}, {}, false};
  Series relay{"relay state (+1 high, -1 low, 0 off)", "#9467bd", {}, {}, true};
  for (const Sample& s : telemetry) {
    h.x.push_back(s.t);
    h.y.push_back(s.m.heading_rad() * kRadToDeg);
    ref.x.push_back(s.t);
    ref.y.push_back(s.m.reference_rad() * kRadToDeg);
    rudder.x.push_back(s.t);
    rudder.y.push_back(s.m.rudder_cmd_rad() * kRadToDeg);
    relay.x.push_back(s.t);
    relay.y.push_back(relay_level(s.m.relay_state()));
  }
  heading.series = {h, ref};
  Plot rudder_plot{"Rudder, " + who, "time [s]", "[deg]", {rudder}, {}, false};
  Plot relay_plot{
      "Relay state and identified parameters, " + who, "time [s]", "state", {relay}, {}, false};
  for (const ExperimentInfo& e : info.experiments) {
    Note n;
    n.x = static_cast<double>(e.end_ns - std::min(e.end_ns, info.start_ns)) * 1e-9;
    n.text = "experiment " + std::to_string(e.experiment_id) + ": " + e.phase;
    if (e.proposal) {
      n.text += ", I_r " + fmt(e.proposal->inertia) + ", k_rr " + fmt(e.proposal->quadratic_drag) +
                ", tau* " + fmt(e.proposal->bias_torque);
    }
    relay_plot.notes.push_back(n);
  }
  write_file(dir / "heading.svg", svg(heading), result.files);
  write_file(dir / "rudder.svg", svg(rudder_plot), result.files);
  write_file(dir / "relay.svg", svg(relay_plot), result.files);

  // Heading-hold segments: same estimator, no gap; the longest per estimator.
  struct Segment {
    std::size_t begin = 0, end = 0;
  };
  std::map<std::string, Segment> longest;
  for (std::size_t i = 0; i < telemetry.size();) {
    const msg::Telemetry& first = telemetry[i].m;
    if (first.mode() != msg::MODE_HEADING_HOLD) {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    while (j < telemetry.size() && telemetry[j].m.mode() == msg::MODE_HEADING_HOLD &&
           telemetry[j].m.estimator() == first.estimator() &&
           telemetry[j].t - telemetry[j - 1].t <= kMaxGapS) {
      ++j;
    }
    const std::string label = estimator_label(first.estimator());
    const Segment seg{i, j};
    const auto it = longest.find(label);
    if (static_cast<double>(j - i) >= kMinSegmentS * kTelemetryHz &&
        (it == longest.end() || j - i > it->second.end - it->second.begin)) {
      longest[label] = seg;
    }
    i = j;
  }
  const auto sections = butterworth_highpass(kFilterOrder, kCutoffRadPerSample);
  Plot psd_plot{"High-passed rudder PSD in heading hold, " + who,
                "frequency [Hz]",
                "PSD [deg^2/Hz]",
                {},
                {},
                true};
  for (const auto& [label, seg] : longest) {
    std::vector<double> x;
    for (std::size_t k = seg.begin; k < seg.end; ++k) {
      x.push_back(telemetry[k].m.rudder_cmd_rad() * kRadToDeg);
    }
    const Psd psd = welch_psd(filter(sections, x), kTelemetryHz, kWelchSegment);
    PsdCurve c;
    c.estimator = label;
    c.segment_start_s = telemetry[seg.begin].t;
    c.segment_length_s = static_cast<double>(seg.end - seg.begin) / kTelemetryHz;
    c.frequency_hz = psd.frequency_hz;
    c.density = psd.density;
    c.upper_band_mean = band_mean(psd, kTelemetryHz / 4.0, kTelemetryHz / 2.0);
    psd_plot.series.push_back(
        {label + " (" + fmt(c.segment_length_s) + " s from " + fmt(c.segment_start_s) +
             " s), upper-band mean " + fmt(c.upper_band_mean, 3) + " deg^2/Hz",
         label == "EB" ? "#d62728" : "#1f77b4", c.frequency_hz, c.density, false});
    result.psd.push_back(std::move(c));
  }
  if (!result.psd.empty()) write_file(dir / "rudder_psd.svg", svg(psd_plot), result.files);

  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>helmtune report: "
       << xml(who) << "</title></head>\n<body style=\"font-family:sans-serif\">\n<h1>"
       << xml(path.filename().string()) << "</h1>\n<p>vehicle " << xml(info.vehicle_id)
       << ", agent " << xml(info.agent_version) << ", " << utc_time(info.start_ns) << " to "
       << utc_time(info.end_ns) << " (" << fmt(info.duration_s, 6) << " s)</p>\n";
  for (const auto& f : result.files) {
    html << "<p><img src=\"" << xml(f.filename().string()) << "\" alt=\"" << xml(f.stem().string())
         << "\"></p>\n";
  }
  html << "<p>" << xml(psd_summary(result)) << "</p>\n";
  for (const std::string& w : result.warnings) html << "<p>warning: " << xml(w) << "</p>\n";
  html << "</body></html>\n";
  write_file(dir / "index.html", html.str(), result.files);
  return result;
}

std::string psd_summary(const ReportResult& report) {
  if (report.psd.empty()) {
    return "psd: no heading-hold segment of at least " + fmt(kMinSegmentS) + " s";
  }
  std::string out = "psd upper-band";
  for (std::size_t i = 0; i < report.psd.size(); ++i) {
    out += (i ? ", " : " ") + report.psd[i].estimator + " " +
           fmt(report.psd[i].upper_band_mean, 2) + " deg^2/Hz";
  }
  return out;
}

}  // namespace helmtune::log
