#include "report_svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <utility>

namespace helmtune::log {
namespace {

constexpr double kLeftPx = 80.0;
constexpr double kRightPx = 20.0;
constexpr double kTitlePx = 34.0;
constexpr double kMarkerRowPx = 14.0;
constexpr int kMarkerRows = 3;
constexpr double kLegendRowPx = 16.0;
constexpr double kPanelGapPx = 12.0;
constexpr double kBottomPx = 48.0;

// Pixel coordinates with one decimal: enough on screen, short in the file.
std::string px(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(hi >= lo); }
};

struct LegendItem {
  double x = 0.0, row = 0.0;
  const SvgSeries* series = nullptr;
};

// Legend entries flowed left to right, wrapping at the plot width.
std::vector<LegendItem> legend_layout(const SvgPanel& panel, int& rows) {
  std::vector<LegendItem> out;
  double x = 0.0;
  rows = 0;
  for (const SvgSeries& s : panel.series) {
    if (s.name.empty()) continue;
    const double w = 26.0 + text_width_px(s.name) + 16.0;
    if (rows == 0) rows = 1;
    if (x > 0.0 && x + w > kSvgPlotWidthPx) {
      x = 0.0;
      ++rows;
    }
    out.push_back({x, static_cast<double>(rows - 1), &s});
    x += w;
  }
  return out;
}

// The points drawn for one run of finite samples, staircase expanded, thinned.
std::vector<std::pair<double, double>> run_points(const SvgSeries& s, std::size_t begin,
                                                  std::size_t end, double x0, double x1) {
  std::vector<double> x, y;
  for (std::size_t i = begin; i < end; ++i) {
    if (s.style == SvgSeries::Style::kSteps && i > begin) {
      x.push_back(s.x[i]);
      y.push_back(s.y[i - 1]);
    }
    x.push_back(s.x[i]);
    y.push_back(s.y[i]);
  }
  const auto keep = thin_to_pixels(x, y, x0, x1, static_cast<int>(kSvgPlotWidthPx));
  std::vector<std::pair<double, double>> out;
  out.reserve(keep.size());
  for (const std::size_t k : keep) out.emplace_back(x[k], y[k]);
  return out;
}

}  // namespace

std::string xml_escape(const std::string& s) {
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

std::string render_svg(const SvgFigure& figure) {
  const double plot_w = kSvgPlotWidthPx;
  Range xr;
  if (std::isfinite(figure.x0) && std::isfinite(figure.x1) && figure.x1 > figure.x0) {
    xr.add(figure.x0);
    xr.add(figure.x1);
  } else {
    for (const SvgPanel& p : figure.panels) {
      for (const SvgSeries& s : p.series) {
        for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
          if (std::isfinite(s.y[i])) xr.add(s.x[i]);
        }
      }
    }
  }
  if (xr.empty()) xr = {0.0, 1.0};
  if (xr.hi <= xr.lo) xr.hi = xr.lo + 1.0;
  const double x0 = xr.lo, x1 = xr.hi;
  const auto to_px = [&](double x) { return kLeftPx + (x - x0) / (x1 - x0) * plot_w; };

  // Vertical layout.
  const double markers_px = figure.markers.empty() ? 0.0 : kMarkerRows * kMarkerRowPx + 4.0;
  std::vector<int> legend_rows(figure.panels.size());
  std::vector<double> top(figure.panels.size());
  double y = kTitlePx + markers_px;
  for (std::size_t i = 0; i < figure.panels.size(); ++i) {
    legend_layout(figure.panels[i], legend_rows[i]);
    y += legend_rows[i] * kLegendRowPx + (i > 0 ? kPanelGapPx : 0.0);
    top[i] = y;
    y += figure.panels[i].height_px;
  }
  const double plots_bottom = y;
  const double height = plots_bottom + kBottomPx;
  const double first_top = top.empty() ? plots_bottom : top.front();

  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kSvgWidthPx << "\" height=\""
    << px(height) << "\" viewBox=\"0 0 " << kSvgWidthPx << " " << px(height)
    << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<text x=\"" << kSvgWidthPx / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">"
    << xml_escape(figure.title) << "</text>\n";

  const std::vector<Tick> xticks = axis_ticks(x0, x1, plot_w, false);
  for (std::size_t pi = 0; pi < figure.panels.size(); ++pi) {
    const SvgPanel& p = figure.panels[pi];
    const double t = top[pi], h = p.height_px;
    Range yr;
    for (const SvgSeries& s : p.series) {
      for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (s.x[i] < x0 || s.x[i] > x1) continue;
        if (p.log_y && !(s.y[i] > 0.0)) continue;
        yr.add(p.log_y ? std::log10(s.y[i]) : s.y[i]);
      }
    }
    for (const SvgLevel& l : p.levels) yr.add(p.log_y ? std::log10(l.y) : l.y);
    if (yr.empty()) yr = {0.0, 1.0};
    if (p.log_y) {
      yr.lo = std::floor(yr.lo);
      yr.hi = std::max(std::ceil(yr.hi), yr.lo + 1.0);
    } else {
      const double pad = yr.hi > yr.lo ? 0.06 * (yr.hi - yr.lo) : 1.0;
      yr.lo -= pad;
      yr.hi += pad;
    }
    const auto to_py = [&](double v) {
      const double w = p.log_y ? std::log10(v) : v;
      return t + (yr.hi - w) / (yr.hi - yr.lo) * h;
    };
    const std::string clip = "c" + std::to_string(pi);
    o << "<clipPath id=\"" << clip << "\"><rect x=\"" << kLeftPx << "\" y=\"" << px(t)
      << "\" width=\"" << plot_w << "\" height=\"" << px(h) << "\"/></clipPath>\n";
    o << "<rect x=\"" << kLeftPx << "\" y=\"" << px(t) << "\" width=\"" << plot_w << "\" height=\""
      << px(h) << "\" fill=\"none\" stroke=\"black\"/>\n";
    for (const Tick& k : xticks) {
      o << "<line x1=\"" << px(to_px(k.value)) << "\" y1=\"" << px(t) << "\" x2=\""
        << px(to_px(k.value)) << "\" y2=\"" << px(t + h) << "\" stroke=\"#e4e4e4\"/>\n";
    }
    std::vector<Tick> yticks;
    if (p.log_y) {
      const double decades = yr.hi - yr.lo;
      const double every = std::max(1.0, std::ceil(decades * 18.0 / h));
      for (double d = yr.lo; d <= yr.hi + 1e-9; d += every) {
        yticks.push_back({std::pow(10.0, d), "1e" + tick_label(d, 1.0)});
      }
    } else {
      yticks = axis_ticks(yr.lo, yr.hi, h, true, p.y_ticks);
    }
    for (const Tick& k : yticks) {
      const double yy = to_py(k.value);
      o << "<line x1=\"" << kLeftPx << "\" y1=\"" << px(yy) << "\" x2=\"" << kLeftPx + plot_w
        << "\" y2=\"" << px(yy) << "\" stroke=\"#e4e4e4\"/><text x=\"" << kLeftPx - 6 << "\" y=\""
        << px(yy + 4) << "\" text-anchor=\"end\">" << xml_escape(k.label) << "</text>\n";
    }
    o << "<text transform=\"translate(18," << px(t + h / 2)
      << ") rotate(-90)\" text-anchor=\"middle\">" << xml_escape(p.y_label) << "</text>\n";
    o << "<g clip-path=\"url(#" << clip << ")\">\n";
    struct Placed {
      double y, left, right;
    };
    std::vector<Placed> placed;  // level labels, kept apart
    for (const SvgLevel& l : p.levels) {
      const double yy = to_py(l.y);
      o << "<line x1=\"" << kLeftPx << "\" y1=\"" << px(yy) << "\" x2=\"" << kLeftPx + plot_w
        << "\" y2=\"" << px(yy) << "\" stroke=\"" << l.color << "\""
        << (l.dashed ? " stroke-dasharray=\"6,4\"" : "") << "/>\n";
      if (!l.label.empty()) {
        const double w = text_width_px(l.label);
        double right = kLeftPx + plot_w - 4;
        for (bool moved = true; moved;) {
          moved = false;
          for (const Placed& q : placed) {
            if (std::fabs(q.y - yy) < 13.0 && right > q.left - 8.0 && right - w < q.right + 8.0) {
              right = q.left - 8.0;
              moved = true;
            }
          }
        }
        placed.push_back({yy, right - w, right});
        o << "<text x=\"" << px(right) << "\" y=\"" << px(yy - 3)
          << "\" text-anchor=\"end\" fill=\"" << l.color << "\">" << xml_escape(l.label)
          << "</text>\n";
      }
    }
    for (const SvgSeries& s : p.series) {
      const std::size_t n = std::min(s.x.size(), s.y.size());
      std::size_t i = 0;
      while (i < n) {
        const auto drawable = [&](std::size_t k) {
          return std::isfinite(s.y[k]) && (!p.log_y || s.y[k] > 0.0) && s.x[k] >= x0 &&
                 s.x[k] <= x1;
        };
        while (i < n && !drawable(i)) ++i;
        std::size_t j = i;
        while (j < n && drawable(j)) ++j;
        if (j > i) {
          const auto points = run_points(s, i, j, x0, x1);
          if (s.style == SvgSeries::Style::kDots) {
            for (const auto& [xv, yv] : points) {
              o << "<circle cx=\"" << px(to_px(xv)) << "\" cy=\"" << px(to_py(yv))
                << "\" r=\"2.5\" fill=\"" << s.color << "\"/>\n";
            }
          } else {
            o << "<polyline fill=\"none\" stroke=\"" << s.color << "\" stroke-width=\"1.2\""
              << (s.dashed ? " stroke-dasharray=\"5,3\"" : "") << " points=\"";
            for (const auto& [xv, yv] : points) o << px(to_px(xv)) << "," << px(to_py(yv)) << " ";
            o << "\"/>\n";
          }
        }
        i = j;
      }
    }
    o << "</g>\n";
    int rows = 0;
    for (const LegendItem& item : legend_layout(p, rows)) {
      const double ly = t - (rows - item.row) * kLegendRowPx + 12.0;
      const double lx = kLeftPx + item.x;
      o << "<line x1=\"" << px(lx) << "\" y1=\"" << px(ly - 4) << "\" x2=\"" << px(lx + 20)
        << "\" y2=\"" << px(ly - 4) << "\" stroke=\"" << item.series->color
        << "\" stroke-width=\"2\"" << (item.series->dashed ? " stroke-dasharray=\"5,3\"" : "")
        << "/><text x=\"" << px(lx + 26) << "\" y=\"" << px(ly) << "\">"
        << xml_escape(item.series->name) << "</text>\n";
    }
  }
  for (const Tick& k : xticks) {
    o << "<text x=\"" << px(to_px(k.value)) << "\" y=\"" << px(plots_bottom + 16)
      << "\" text-anchor=\"middle\">" << xml_escape(k.label) << "</text>\n";
  }
  o << "<text x=\"" << kLeftPx + plot_w / 2 << "\" y=\"" << px(plots_bottom + 38)
    << "\" text-anchor=\"middle\">" << xml_escape(figure.x_label) << "</text>\n";

  // Markers: one line per pixel column at most, the labels of one column joined; a label
  // where a row has room for it.
  std::vector<SvgMarker> columns;
  for (const SvgMarker& m : figure.markers) {
    if (!std::isfinite(m.x) || m.x < x0 || m.x > x1) continue;
    if (!columns.empty() && std::floor(to_px(columns.back().x)) == std::floor(to_px(m.x))) {
      if (!m.label.empty() && columns.back().label.find(m.label) == std::string::npos) {
        columns.back().label += (columns.back().label.empty() ? "" : ", ") + m.label;
      }
      continue;
    }
    columns.push_back(m);
  }
  std::vector<double> row_end(kMarkerRows, -1e9);
  for (const SvgMarker& m : columns) {
    const double mx = to_px(m.x);
    o << "<line x1=\"" << px(mx) << "\" y1=\"" << px(first_top) << "\" x2=\"" << px(mx)
      << "\" y2=\"" << px(plots_bottom) << "\" stroke=\"#999\" stroke-dasharray=\"3,3\"/>\n";
    const double w = 0.9 * text_width_px(m.label);
    for (int r = 0; r < kMarkerRows && !m.label.empty(); ++r) {
      double& end = row_end[static_cast<std::size_t>(r)];
      if (end + 4.0 > mx + 2.0 || mx + 2.0 + w > kSvgWidthPx) continue;
      end = mx + 2.0 + w;
      o << "<text x=\"" << px(mx + 2) << "\" y=\"" << px(kTitlePx + 12 + r * kMarkerRowPx)
        << "\" font-size=\"11\" fill=\"#333\">" << xml_escape(m.label) << "</text>\n";
      break;
    }
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace helmtune::log
