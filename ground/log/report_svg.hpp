// SVG figures of the report, written by hand: stacked panels on one time (or frequency) axis,
// every polyline thinned to the pixel (report_math.hpp). Part of helmtune_log_core.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "report_math.hpp"

namespace helmtune::log {

struct SvgSeries {
  enum class Style { kLine, kSteps, kDots };
  std::string name;  // legend; empty: not in the legend
  std::string color;
  std::vector<double> x, y;
  Style style = Style::kLine;
  bool dashed = false;
};

// A horizontal reference line across a panel (the hysteresis band, the relay amplitude).
struct SvgLevel {
  double y = 0.0;
  std::string label;
  std::string color = "#555";
  bool dashed = true;
};

// A vertical line through every panel with a short label on top (events).
struct SvgMarker {
  double x = 0.0;
  std::string label;
};

struct SvgPanel {
  std::string y_label;
  std::vector<SvgSeries> series;
  std::vector<SvgLevel> levels;
  bool log_y = false;
  TickStyle y_ticks = TickStyle::kPlain;
  double height_px = 220.0;
};

struct SvgFigure {
  std::string title;
  std::string x_label;
  // The x range; NaN: the data's.
  double x0 = std::numeric_limits<double>::quiet_NaN();
  double x1 = std::numeric_limits<double>::quiet_NaN();
  std::vector<SvgPanel> panels;
  std::vector<SvgMarker> markers;
};

inline constexpr double kSvgWidthPx = 960.0;
inline constexpr double kSvgPlotWidthPx = 960.0 - 80.0 - 20.0;  // minus the margins

// The whole SVG document. Every series keeps at most 2 points per pixel column of the plot
// width (4 for a staircase), markers at most one per column.
std::string render_svg(const SvgFigure& figure);

// XML text escaping.
std::string xml_escape(const std::string& s);

}  // namespace helmtune::log
