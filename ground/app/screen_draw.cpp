#include "screen_draw.hpp"

#include <curses.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace helmtune::ground {
namespace {

// ---- ncurses macros -----------------------------------------------------------------------
// COLOR_PAIR and the ACS_* line characters are macros that cast; they are used only here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
attr_t pair_attr(short pair) { return static_cast<attr_t>(COLOR_PAIR(pair)); }
// attr_set() takes the pair apart from the attributes: keep the pair bits of `attr`.
void set_attr(attr_t attr) {
  attr_set(attr & ~A_COLOR, static_cast<short>(PAIR_NUMBER(attr)), nullptr);
}
chtype hline_char() { return ACS_HLINE; }
chtype vline_char() { return ACS_VLINE; }
chtype corner_ul() { return ACS_ULCORNER; }
chtype corner_ur() { return ACS_URCORNER; }
chtype corner_ll() { return ACS_LLCORNER; }
chtype corner_lr() { return ACS_LRCORNER; }
#pragma GCC diagnostic pop

enum Pair : short { kPairGood = 1, kPairWarning, kPairAlarm, kPairHeading, kPairReference };

bool g_color = false;
// Set while panels of old values are drawn: everything dimmed, nothing bold.
bool g_dim = false;

class DimScope {
 public:
  explicit DimScope(bool dim) : saved_(g_dim) { g_dim = dim; }
  ~DimScope() { g_dim = saved_; }
  DimScope(const DimScope&) = delete;
  DimScope& operator=(const DimScope&) = delete;

 private:
  bool saved_;
};

attr_t severity_attr(Severity s) {
  if (g_color) {
    switch (s) {
      case Severity::kNormal:
        return A_NORMAL;
      case Severity::kGood:
        return pair_attr(kPairGood);
      case Severity::kWarning:
        return pair_attr(kPairWarning) | A_BOLD;
      case Severity::kAlarm:
        return pair_attr(kPairAlarm) | A_BOLD;
    }
    return A_NORMAL;
  }
  switch (s) {
    case Severity::kNormal:
      return A_NORMAL;
    case Severity::kGood:
      return A_BOLD;
    case Severity::kWarning:
      return A_BOLD | A_UNDERLINE;
    case Severity::kAlarm:
      return A_BOLD | A_STANDOUT;
  }
  return A_NORMAL;
}

// Two-character marker so that severity reads without colour.
const char* severity_marker(Severity s) {
  switch (s) {
    case Severity::kWarning:
      return "! ";
    case Severity::kAlarm:
      return "!!";
    case Severity::kNormal:
    case Severity::kGood:
      break;
  }
  return "  ";
}

// "! " in front only of a warning, so that the rest stays aligned and short.
std::string marked(Severity s, const std::string& text) {
  return s == Severity::kWarning || s == Severity::kAlarm ? severity_marker(s) + text : text;
}

attr_t series_attr(short pair) { return g_color ? pair_attr(pair) : A_NORMAL; }

// ---- text -----------------------------------------------------------------------------------

std::string fmt(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* format, ...) {
  char buffer[256];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof buffer, format, args);
  va_end(args);
  return buffer;
}

std::string number(double v) { return fmt("%.5g", v); }

std::string percent(double fraction) { return fmt("%.1f%%", fraction * 100.0); }

double rad_to_deg(double rad) { return rad * 180.0 / 3.14159265358979323846; }

double wrap360(double deg) {
  double v = std::fmod(deg, 360.0);
  if (v < 0.0) v += 360.0;
  return v >= 359.95 || v == 0.0 ? 0.0 : v;  // never "-0.0"
}

int rows() { return getmaxy(stdscr); }
int cols() { return getmaxx(stdscr); }

struct Rect {
  int y = 0, x = 0, h = 0, w = 0;
};

// Text at (y, x), clipped to `width` columns and the screen; returns the column after it.
int put(int y, int x, int width, std::string_view text, attr_t attr = A_NORMAL) {
  if (y < 0 || y >= rows() || x < 0 || x >= cols()) return x;
  const int n = std::min({width, cols() - x, static_cast<int>(text.size())});
  if (n <= 0) return x;
  if (g_dim) attr = (attr & ~(A_BOLD | A_STANDOUT | A_UNDERLINE)) | A_DIM;
  set_attr(attr);
  mvaddnstr(y, x, text.data(), n);
  set_attr(A_NORMAL);
  return x + n;
}

// Appends to a line being written left to right inside `r` (one row).
class Line {
 public:
  Line(int y, int x, int right) : y_(y), x_(x), right_(right) {}
  Line& add(std::string_view text, attr_t attr = A_NORMAL) {
    x_ = put(y_, x_, right_ - x_, text, attr);
    return *this;
  }
  Line& gap(int n = 1) {
    x_ = std::min(right_, x_ + n);
    return *this;
  }
  int x() const { return x_; }

 private:
  int y_, x_, right_;
};

void fill(Rect r, char c = ' ') {
  const std::string blank(static_cast<std::size_t>(std::max(0, r.w)), c);
  for (int y = r.y; y < r.y + r.h; ++y) put(y, r.x, r.w, blank);
}

// A frame with `title` on its top edge; returns the inside.
Rect frame(Rect r, std::string_view title, attr_t title_attr = A_BOLD) {
  if (r.h < 2 || r.w < 4) return {r.y, r.x, 0, 0};
  const int bottom = r.y + r.h - 1, right = r.x + r.w - 1;
  if (bottom >= rows() || right >= cols()) return {r.y, r.x, 0, 0};
  mvhline(r.y, r.x + 1, hline_char(), r.w - 2);
  mvhline(bottom, r.x + 1, hline_char(), r.w - 2);
  mvvline(r.y + 1, r.x, vline_char(), r.h - 2);
  mvvline(r.y + 1, right, vline_char(), r.h - 2);
  mvaddch(r.y, r.x, corner_ul());
  mvaddch(r.y, right, corner_ur());
  mvaddch(bottom, r.x, corner_ll());
  mvaddch(bottom, right, corner_lr());
  if (!title.empty()) {
    put(r.y, r.x + 2, r.w - 4, " ", A_NORMAL);
    const int end = put(r.y, r.x + 3, r.w - 6, title, title_attr);
    put(r.y, end, 1, " ");
  }
  return {r.y + 1, r.x + 1, r.h - 2, r.w - 2};
}

// One column of padding left and right.
Rect inset(Rect r) { return {r.y, r.x + 1, r.h, std::max(0, r.w - 2)}; }

// ---- bars and charts --------------------------------------------------------------------------

int cell(double v, double lo, double hi, int n) {
  if (n <= 1 || hi <= lo) return 0;
  const double f = (v - lo) / (hi - lo);
  return std::clamp(static_cast<int>(std::lround(f * (n - 1))), 0, n - 1);
}

// "[-----|==#---]": the commanded rudder from -max to +max.
std::string rudder_bar(double value, double max, int n) {
  if (n < 3) return {};
  std::string bar(static_cast<std::size_t>(n), '-');
  const int zero = cell(0.0, -max, max, n), at = cell(value, -max, max, n);
  for (int i = std::min(zero, at); i <= std::max(zero, at); ++i)
    bar[static_cast<std::size_t>(i)] = '=';
  bar[static_cast<std::size_t>(zero)] = '|';
  bar[static_cast<std::size_t>(at)] = '#';
  return "[" + bar + "]";
}

// "[---(---|-o-)---]": the relay input against the band +-x_a; '<'/'>' when off the scale.
std::string relay_bar(double input, double band, int n) {
  if (n < 5) return {};
  const double range = std::max({2.0 * band, 1.0});
  std::string bar(static_cast<std::size_t>(n), '-');
  bar[static_cast<std::size_t>(cell(0.0, -range, range, n))] = '|';
  if (band > 0.0) {
    bar[static_cast<std::size_t>(cell(-band, -range, range, n))] = '(';
    bar[static_cast<std::size_t>(cell(band, -range, range, n))] = ')';
  }
  char marker = 'o';
  if (input < -range) marker = '<';
  if (input > range) marker = '>';
  bar[static_cast<std::size_t>(cell(input, -range, range, n))] = marker;
  return "[" + bar + "]";
}

// "[#####.....]" of a fraction 0..1.
std::string progress_bar(double fraction, int n) {
  if (n < 1) return {};
  const int done = std::clamp(static_cast<int>(std::lround(fraction * n)), 0, n);
  return "[" + std::string(static_cast<std::size_t>(done), '#') +
         std::string(static_cast<std::size_t>(n - done), '.') + "]";
}

struct Series {
  std::vector<std::pair<double, double>> points;  // (t, value)
  char glyph = '*';
  attr_t attr = A_NORMAL;
};

// A horizontal line across the chart: a limit, zero.
struct Level {
  double value = 0.0;
  char glyph = '.';
  attr_t attr = A_DIM;
};

// A value axis label, on the row of its value.
struct Tick {
  double value = 0.0;
  std::string label;
};

struct Chart {
  double t0 = 0.0, t1 = 0.0, lo = 0.0, hi = 1.0;
  std::vector<Series> series;  // in drawing order: the last on top
  std::vector<Level> levels;
  std::vector<Tick> ticks;
  bool time_axis = false;  // a row "-180 s ... -90 s ... now" under the plot
};

constexpr int kLabelWidth = 7;

// Time labels under the plot columns [px, px + pw): the window's start, halves (quarters
// when wide) and "now" at the right edge.
void time_axis(int y, int px, int pw, double window_s) {
  if (pw < 16) return;
  const int parts = pw >= 60 ? 4 : 2;
  for (int i = 0; i <= parts; ++i) {
    const double f = static_cast<double>(i) / parts;
    const std::string label = i == parts ? "now" : fmt("%.0f s", -window_s * (1.0 - f));
    const int at = px + static_cast<int>(std::lround(f * (pw - 1)));
    const int n = static_cast<int>(label.size());
    const int x = i == 0 ? at : (i == parts ? at - n + 1 : at - n / 2);
    put(y, x, n, label);
  }
}

// A strip chart over [t0, t1] and [lo, hi]: a label column on the left, then per column the
// range of each series in that column (the envelope when samples are denser than columns).
void strip_chart(Rect r, const Chart& c) {
  const int axis = c.time_axis ? 1 : 0;
  const int h = r.h - axis;
  if (h < 2 || r.w < kLabelWidth + 8) return;
  const int px = r.x + kLabelWidth, pw = r.w - kLabelWidth;
  auto row_of = [&](double v) { return r.y + (h - 1) - cell(v, c.lo, c.hi, h); };
  for (int y = r.y; y < r.y + h; ++y) put(y, px - 1, 1, ":");
  std::vector<bool> labelled(static_cast<std::size_t>(h), false);
  for (const Tick& t : c.ticks) {
    if (t.value < c.lo || t.value > c.hi) continue;
    const int y = row_of(t.value);
    const auto i = static_cast<std::size_t>(y - r.y);
    if (labelled[i]) continue;
    labelled[i] = true;
    put(y, r.x, kLabelWidth - 1, fmt("%*s ", kLabelWidth - 2, t.label.c_str()));
  }
  for (const Level& l : c.levels) {
    if (l.value < c.lo || l.value > c.hi) continue;
    put(row_of(l.value), px, pw, std::string(static_cast<std::size_t>(pw), l.glyph), l.attr);
  }
  for (const Series& s : c.series) {
    std::vector<double> low(static_cast<std::size_t>(pw), HUGE_VAL);
    std::vector<double> high(static_cast<std::size_t>(pw), -HUGE_VAL);
    for (const auto& [t, v] : s.points) {
      if (t < c.t0 || t > c.t1 || !std::isfinite(v)) continue;
      const auto i = static_cast<std::size_t>(cell(t, c.t0, c.t1, pw));
      low[i] = std::min(low[i], v);
      high[i] = std::max(high[i], v);
    }
    const char glyph[2] = {s.glyph, '\0'};
    for (int col = 0; col < pw; ++col) {
      const auto i = static_cast<std::size_t>(col);
      if (low[i] > high[i]) continue;
      for (int y = row_of(high[i]); y <= row_of(low[i]); ++y) put(y, px + col, 1, glyph, s.attr);
    }
  }
  if (axis > 0) time_axis(r.y + h, px, pw, c.t1 - c.t0);
}

std::string heading_label(double v) { return fmt("%5.1f", wrap360(v)); }
std::string rudder_label(double v) { return fmt("%+4.0f", v); }

struct HeadingAxis {
  double lo = 0.0, hi = 0.0, step = 0.0;
};

// The heading axis for values in [lo, hi] (continuous degrees): at least 10 deg with a
// margin, ticks on the smallest round step (1, 2, 5, 10, 20, 45, 90 deg) of which at most one
// per three rows falls inside, two at least.
HeadingAxis heading_axis(double lo, double hi, int rows) {
  constexpr double kMinSpanDeg = 10.0;
  if (hi - lo < kMinSpanDeg) {
    const double mid = (lo + hi) / 2.0;
    lo = mid - kMinSpanDeg / 2.0;
    hi = mid + kMinSpanDeg / 2.0;
  }
  const double margin = std::max(0.5, 0.05 * (hi - lo));
  lo -= margin;
  hi += margin;
  const double max_ticks = std::max(2, rows / 3);
  constexpr double kStepsDeg[] = {1.0, 2.0, 5.0, 10.0, 20.0, 45.0, 90.0, 180.0};
  double step = 360.0;
  for (double candidate : kStepsDeg) {
    if (std::floor(hi / candidate) - std::ceil(lo / candidate) + 1.0 <= max_ticks) {
      step = candidate;
      break;
    }
  }
  return {lo, hi, step};
}

void heading_chart(Rect r, const Screen& s, const DrawContext& ctx) {
  if (s.heading_chart.empty() || r.h < 2) return;
  Chart c;
  c.t0 = ctx.now_s - ctx.chart_window_s;
  c.t1 = ctx.now_s;
  c.time_axis = r.h >= 4;
  Series band_high{{}, '.', series_attr(kPairReference) | A_DIM};
  Series band_low = band_high;
  Series reference{{}, '-', series_attr(kPairReference)};
  Series heading{{}, '*', series_attr(kPairHeading) | A_BOLD};
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (const ChartPoint& p : s.heading_chart) {
    if (!std::isfinite(p.a) || !std::isfinite(p.b)) continue;
    const double band = std::isfinite(p.band) ? std::max(0.0, p.band) : 0.0;
    heading.points.emplace_back(p.t_s, p.a);
    reference.points.emplace_back(p.t_s, p.b);
    if (band > 0.0) {
      band_high.points.emplace_back(p.t_s, p.b + band);
      band_low.points.emplace_back(p.t_s, p.b - band);
    }
    if (p.t_s < c.t0 || p.t_s > c.t1) continue;
    lo = std::min({lo, p.a, p.b - band});
    hi = std::max({hi, p.a, p.b + band});
  }
  if (lo > hi) return;
  const HeadingAxis axis = heading_axis(lo, hi, r.h - (c.time_axis ? 1 : 0));
  c.lo = axis.lo;
  c.hi = axis.hi;
  for (double v = std::ceil(axis.lo / axis.step) * axis.step; v <= axis.hi; v += axis.step) {
    c.ticks.push_back({v, heading_label(v)});
  }
  c.series = {band_high, band_low, reference, heading};
  strip_chart(r, c);
}

double rudder_scale(const Screen& s) { return s.rudder_max_deg > 0.0 ? s.rudder_max_deg : 35.0; }

// The commanded rudder between its limits (lines at +-max), a zero line, the time axis when
// there is room.
void rudder_chart(Rect r, const Screen& s, const DrawContext& ctx) {
  const double max = rudder_scale(s);
  Chart c;
  c.t0 = ctx.now_s - ctx.chart_window_s;
  c.t1 = ctx.now_s;
  c.time_axis = r.h >= 5;
  const double room = r.h - (c.time_axis ? 1 : 0) >= 5 ? 1.15 : 1.0;
  c.lo = -max * room;
  c.hi = max * room;
  c.levels = {{max, '=', A_DIM}, {-max, '=', A_DIM}, {0.0, '.', A_DIM}};
  c.ticks = {{max, rudder_label(max)}, {0.0, rudder_label(0.0)}, {-max, rudder_label(-max)}};
  Series rudder{{}, '#', series_attr(kPairHeading)};
  for (const ChartPoint& p : s.rudder_chart) rudder.points.emplace_back(p.t_s, p.a);
  c.series = {rudder};
  strip_chart(r, c);
}

// ---- panels -----------------------------------------------------------------------------------

const char* link_text(LinkState l) {
  switch (l) {
    case LinkState::kNoData:
      return "NO DATA";
    case LinkState::kOk:
      return "LINK OK";
    case LinkState::kStale:
      return "LINK STALE";
    case LinkState::kLost:
      return "LINK LOST";
  }
  return "LINK ?";
}

std::string agent_clock(const Screen& s) {
  if (!s.show_agent_time) return {};
  return fmt("t %.1f s x%g", s.agent_time_s, s.speed_factor);
}

struct HeaderItem {
  std::string text;
  attr_t attr = A_NORMAL;
  int priority = 0;    // the highest go first when the row is short; 0 stays
  bool right = false;  // in the right-aligned group
};

int items_width(const std::vector<HeaderItem>& items) {
  int w = 0;
  for (const HeaderItem& i : items) w += static_cast<int>(i.text.size()) + 2;
  return w;
}

// Drops the least important items (the last of them first) until `items` fit in `width`;
// false when only the must-stay items are left and they still do not fit.
bool fit_items(std::vector<HeaderItem>& items, int width) {
  while (items_width(items) > width) {
    auto drop = items.end();
    for (auto it = items.begin(); it != items.end(); ++it) {
      if (it->priority > 0 && (drop == items.end() || it->priority >= drop->priority)) drop = it;
    }
    if (drop == items.end()) return false;
    items.erase(drop);
  }
  return true;
}

void draw_items(int y, int x, int right, const std::vector<HeaderItem>& items) {
  Line line(y, x, right);
  for (const HeaderItem& i : items) line.add(i.text, i.attr).gap(2);
}

// The standing alarms in their one style, then the waiting proposal as a warning.
std::vector<HeaderItem> alarm_items(const Screen& s) {
  std::vector<HeaderItem> out;
  for (const Alarm& a : s.alarms) {
    const Severity sev = a.severity == Severity::kWarning ? Severity::kWarning : Severity::kAlarm;
    std::string text = std::string(" ") + (sev == Severity::kAlarm ? "!! " : "! ") + a.name;
    if (!a.detail.empty()) text += " " + a.detail;
    out.push_back({text + " ", severity_attr(sev) | A_REVERSE | A_BOLD});
  }
  if (!s.proposal_flag.empty()) {
    out.push_back({"! " + s.proposal_flag, severity_attr(Severity::kWarning) | A_BOLD});
  }
  return out;
}

// Row 0: vehicle, mode, the alarms, the link; the agent's clock, REPLAY, REC and the clock at
// the right. When the alarms do not fit beside the rest they get row 1. Returns the rows used.
int header(const Screen& s, const DrawContext& ctx) {
  const int w = cols();
  std::vector<HeaderItem> left;
  left.push_back({"helmtune", A_BOLD, 5});
  left.push_back({s.vehicle_id.empty() ? "(no vehicle)" : s.vehicle_id, A_BOLD, 3});
  const Severity ms = s.mode_severity;
  std::string mode = " " + s.mode + " ";
  if (ms == Severity::kAlarm) mode = "!!" + mode + "!!";
  if (ms == Severity::kWarning) mode = "!" + mode + "!";
  left.push_back({mode, severity_attr(ms) | A_REVERSE | A_BOLD, 0});
  const std::vector<HeaderItem> alarms = alarm_items(s);
  const std::size_t alarms_at = left.size();
  left.insert(left.end(), alarms.begin(), alarms.end());
  // LINK LOST is an alarm above; the other states show here.
  bool lost_alarm = false;
  for (const Alarm& a : s.alarms) lost_alarm = lost_alarm || a.name == link_text(LinkState::kLost);
  if (!lost_alarm) {
    const Severity ls = s.link_severity;
    left.push_back({marked(ls, link_text(s.link)), severity_attr(ls), 1});
  }
  if (s.link != LinkState::kNoData) {
    left.push_back({fmt("%.1fs loss %.0f%%", s.link_age_s, s.loss_percent),
                    s.loss_percent >= 10.0 ? severity_attr(Severity::kWarning) : A_NORMAL, 4});
  }
  std::vector<HeaderItem> right;
  if (s.show_agent_time) right.push_back({agent_clock(s), A_BOLD, 2, true});
  if (s.replay) right.push_back({"REPLAY", A_REVERSE | A_BOLD, 0, true});
  if (s.read_only) right.push_back({"VIEW ONLY", A_REVERSE | A_BOLD, 0, true});
  if (s.recording) right.push_back({"REC", severity_attr(Severity::kAlarm), 1, true});
  right.push_back({ctx.clock, A_NORMAL, 2, true});

  std::vector<HeaderItem> row0 = left;
  row0.insert(row0.end(), right.begin(), right.end());
  std::vector<HeaderItem> row1;
  if (!fit_items(row0, w + 2)) {
    // Two rows: the alarms below, everything else stays on row 0.
    row0 = left;
    row0.erase(row0.begin() + static_cast<std::ptrdiff_t>(alarms_at),
               row0.begin() + static_cast<std::ptrdiff_t>(alarms_at + alarms.size()));
    row0.insert(row0.end(), right.begin(), right.end());
    fit_items(row0, w + 2);
    row1 = alarms;
  }
  // Split row 0 back into its left and right parts.
  std::vector<HeaderItem> row0_left, row0_right;
  for (const HeaderItem& i : row0) (i.right ? row0_right : row0_left).push_back(i);
  draw_items(0, 0, w, row0_left);
  const int right_w = std::max(0, items_width(row0_right) - 2);
  draw_items(0, std::max(0, w - right_w), w, row0_right);
  if (row1.empty()) return 1;
  draw_items(1, 0, w, row1);
  return 2;
}

// With more than one vehicle, a row under the header: every vehicle's mode and link, an
// experiment and a waiting proposal, in its worst severity; the one shown is bracketed.
int fleet_strip(const Screen& s, int y) {
  if (s.vehicles.size() < 2) return y;
  std::vector<HeaderItem> items;
  for (const VehicleRow& v : s.vehicles) {
    std::string text = v.vehicle_id + " " + (v.mode == "HEADING_HOLD" ? "HOLD" : v.mode);
    if (v.mode == "SELF_OSCILLATION") text = v.vehicle_id + " EXPERIMENT";
    text += std::string(" ") + link_text(v.link);
    if (v.proposal_waiting != 0) text += fmt(" #%u waiting", v.proposal_waiting);
    if (v.current) text = "[" + text + "]";
    items.push_back({marked(v.severity, text),
                     severity_attr(v.severity) | (v.current ? A_BOLD : A_NORMAL),
                     v.current ? 0 : 1});
  }
  fit_items(items, cols() + 2);
  draw_items(y, 0, cols(), items);
  return y + 1;
}

std::string heading_numbers(const Screen& s) {
  return fmt("%5.1f ref %5.1f err %+5.1f r %+5.1f deg/s", wrap360(s.heading_deg),
             wrap360(s.reference_deg), s.error_deg, s.yaw_rate_dps);
}

// Compass age is a warning when at least two compass periods old.
Severity compass_severity(const Screen& s) {
  return s.compass_age_s >= 2.0 ? Severity::kAlarm
                                : (s.compass_age_s >= 1.0 ? Severity::kWarning : Severity::kNormal);
}

void compass_text(Line& line, const Screen& s) {
  const Severity cs = compass_severity(s);
  line.add(marked(cs, fmt("cmp %.1f s", s.compass_age_s)), severity_attr(cs));
}

// "values 12 s old (LINK LOST)": never dimmed, it says why the rest is.
void stale_text(Line& line, const Screen& s) {
  if (!s.stale) return;
  const DimScope live(false);
  std::string text = fmt("values %.0f s old", s.values_age_s);
  if (!s.stale_reason.empty()) text += " (" + s.stale_reason + ")";
  line.add("!! " + text, severity_attr(Severity::kAlarm));
}

void heading_panel(Rect r, const Screen& s, const DrawContext& ctx) {
  if (r.h <= 0) return;
  if (!s.have_telemetry) {
    put(r.y, r.x, r.w, "waiting for telemetry", severity_attr(Severity::kWarning));
    return;
  }
  Line(r.y, r.x, r.x + r.w).add("hdg ").add(heading_numbers(s), A_BOLD);
  if (r.h < 2) return;
  Line second(r.y + 1, r.x, r.x + r.w);
  second.add("est ").add(s.estimator, A_BOLD).gap(2);
  compass_text(second, s);
  second.gap(2);
  stale_text(second, s);
  heading_chart({r.y + 2, r.x, r.h - 2, r.w}, s, ctx);
}

void rudder_line(int y, int x, int w, const Screen& s) {
  const double max = rudder_scale(s);
  const std::string value = fmt(" %+6.1f deg", s.rudder_deg);
  const std::string lo = fmt("%+.0f ", -max), hi = fmt(" %+.0f", max);
  const int bar = w - static_cast<int>(value.size() + lo.size() + hi.size()) - 2;
  Line line(y, x, x + w);
  line.add(lo).add(rudder_bar(s.rudder_deg, max, bar)).add(hi).add(value, A_BOLD);
}

void rudder_panel(Rect r, const Screen& s, const DrawContext& ctx) {
  if (r.h <= 0 || !s.have_telemetry) return;
  rudder_line(r.y, r.x, r.w, s);
  if (r.h >= 3) rudder_chart({r.y + 1, r.x, r.h - 1, r.w}, s, ctx);
}

// The rudder the relay commands, signed: HIGH +, LOW -; "-" while it is off.
std::string relay_output(const Screen& s) {
  const double amplitude = std::fabs(s.relay_output_deg);
  if (s.relay_state == "HIGH") return fmt("out %+5.1f", amplitude);
  if (s.relay_state == "LOW") return fmt("out %+5.1f", -amplitude);
  return "out     -";
}

void relay_line(int y, int x, int w, const Screen& s, bool labels) {
  Line line(y, x, x + w);
  const bool on = s.relay_state != "OFF" && !s.relay_state.empty();
  if (labels) line.add("RELAY ", A_BOLD);
  line.add(s.relay_state.empty() ? "-" : s.relay_state,
           on ? severity_attr(Severity::kWarning) : A_NORMAL)
      .gap();
  line.add(relay_output(s) + fmt(" in %+5.1f", s.relay_input_deg)).gap();
  const std::string band = fmt(" x_a %.1f", s.relay_hysteresis_deg);
  const int bar = x + w - line.x() - static_cast<int>(band.size()) - 2;
  line.add(relay_bar(s.relay_input_deg, s.relay_hysteresis_deg, std::min(bar, 41))).add(band);
}

Severity spread_severity(double spread, double threshold) {
  if (threshold < 0.0 || spread < 0.0) return Severity::kNormal;
  return spread <= threshold ? Severity::kGood : Severity::kWarning;
}

// "-" until the first half-period is measured or while the spread is not known yet.
void spreads_line(Line& line, const Screen& s) {
  const Identification& id = s.identification;
  const bool measured = id.collected > 0;
  auto one = [&](const char* name, double v) {
    const bool known = measured && v >= 0.0;
    line.add(name)
        .add(known ? percent(v) : "-",
             known ? severity_attr(spread_severity(v, id.spread_threshold)) : A_NORMAL)
        .gap();
  };
  line.add("spread ");
  one("X ", id.spread_amplitude);
  one("T ", id.spread_period);
  one("x_a ", id.spread_hysteresis);
  line.add(id.spread_threshold >= 0.0 ? "<= " + percent(id.spread_threshold) : "threshold -");
}

void ident_lines(Rect r, const Screen& s, bool labels) {
  if (r.h <= 0) return;
  if (!s.have_identification) {
    Line(r.y, r.x, r.x + r.w).add(labels ? "IDENT " : "", A_BOLD).add("no experiment yet");
    return;
  }
  const Identification& id = s.identification;
  const bool measured = id.collected > 0;
  int y = r.y;
  {
    Line line(y++, r.x, r.x + r.w);
    if (labels) line.add("IDENT ", A_BOLD);
    line.add(fmt("exp %u ", id.experiment_id))
        .add(s.phase, severity_attr(s.phase_severity) | A_BOLD)
        .gap();
    const std::string tail =
        fmt(" %u/%u  t %.0f/%.0f s", id.collected, id.required, id.elapsed_s, id.time_limit_s);
    const int bar = std::min(20, r.x + r.w - line.x() - static_cast<int>(tail.size()) - 2);
    line.add(progress_bar(s.progress, bar)).add(tail);
  }
  if (y < r.y + r.h) {
    Line line(y++, r.x, r.x + r.w);
    if (labels) line.gap(6);
    spreads_line(line, s);
  }
  if (y < r.y + r.h) {
    Line line(y++, r.x, r.x + r.w);
    if (labels) line.gap(6);
    // The bias goes on the next line when there is one.
    const bool bias_here = r.h < 5;
    if (measured) {
      line.add(fmt("X_m %.2f deg  T %.2f s  x_a* %.2f deg  off %+.2f deg",
                   rad_to_deg(id.amplitude_rad), id.period_s,
                   rad_to_deg(id.hysteresis_measured_rad), rad_to_deg(id.offset_rad)));
      if (bias_here) line.add(fmt("  bias %.4g", id.bias_torque));
    } else {
      line.add(std::string("X_m -  T -  x_a* -  off -") + (bias_here ? "  bias -" : ""));
    }
  }
  if (y < r.y + r.h && r.h >= 5) {
    put(y++, r.x + (labels ? 6 : 0), r.w,
        measured ? fmt("t_high %.2f s  t_low %.2f s  bias %.4g V rad", id.time_high_s,
                       id.time_low_s, id.bias_torque)
                 : "t_high -  t_low -  bias -  (no half-period measured yet)");
  }
  if (y < r.y + r.h && !id.reason.empty()) {
    const Severity sev = id.phase == Phase::kFailed || id.phase == Phase::kAborted
                             ? Severity::kAlarm
                             : Severity::kNormal;
    Line line(y++, r.x, r.x + r.w);
    if (labels) line.gap(6);
    line.add(std::string(severity_marker(sev)) + "reason: " + id.reason, severity_attr(sev));
  }
}

std::string active_source(const Screen& s) {
  return s.active_source_proposal_id == 0 ? "config" : fmt("#%u", s.active_source_proposal_id);
}

void proposal_summary(Line& line, const Screen& s) {
  if (!s.proposal) {
    line.add("no proposal");
    return;
  }
  line.add(fmt("proposal #%u ", s.proposal->proposal_id), A_BOLD)
      .add(s.proposal_status, severity_attr(s.proposal_severity) | A_BOLD);
}

// The gain in force, "-" before the agent has said which gains it uses.
std::string active_text(const Screen& s, const GainRow& row) {
  return s.have_active_gains ? number(row.active) : "-";
}

// `text` with the row's unit appended when it fits in `width`.
std::string with_unit(std::string text, const GainRow& row, int width) {
  if (!row.unit.empty() && static_cast<int>(text.size() + 1 + row.unit.size()) <= width) {
    text += " " + row.unit;
  }
  return text;
}

std::string change_text(const GainRow& row) {
  return row.change_percent ? fmt("%+.1f%%", *row.change_percent) : "";
}

// A compact gains row: " K_I     18.225 >   26.041 +42.9%".
std::string compact_row(const Screen& s, const GainRow& row) {
  std::string text = fmt(" %-9s %9s", row.name.c_str(), active_text(s, row).c_str());
  if (row.proposed)
    text += fmt(" >%9s %s", number(*row.proposed).c_str(), change_text(row).c_str());
  return text;
}

// The units go into a compact column only when every row's fits in `width`: all or none.
bool compact_units_fit(const Screen& s, int width) {
  return std::all_of(s.gains.begin(), s.gains.end(), [&](const GainRow& row) {
    return static_cast<int>(compact_row(s, row).size() + 1 + row.unit.size()) <= width;
  });
}

// ---- the proposal's models ------------------------------------------------------------------
// Lines carry a priority: when the panel is short, the least important go first (0 stays).

struct Segment {
  std::string text;
  attr_t attr = A_NORMAL;
};

struct PanelLine {
  int priority = 0;
  std::vector<Segment> segments;
};

// Title, method and warnings; gains and the step with the estimator in use; the estimates
// and the fit; tau*, the other estimator and the column titles; k_r and reasons.
enum Priority : int { kMust = 0, kHigh = 1, kMid = 2, kLow = 3, kDetail = 4 };

void draw_lines(Rect r, std::vector<PanelLine> lines) {
  while (!lines.empty() && static_cast<int>(lines.size()) > r.h) {
    auto drop = lines.begin();
    for (auto it = lines.begin(); it != lines.end(); ++it) {
      if (it->priority >= drop->priority) drop = it;  // the last of the least important
    }
    lines.erase(drop);
  }
  for (std::size_t i = 0; i < lines.size(); ++i) {
    Line line(r.y + static_cast<int>(i), r.x, r.x + r.w);
    for (const Segment& seg : lines[i].segments) line.add(seg.text, seg.attr);
  }
}

std::string first_fitting(std::initializer_list<std::string> variants, int width) {
  for (const std::string& v : variants) {
    if (static_cast<int>(v.size()) <= width) return v;
  }
  return *(variants.end() - 1);
}

// Broken at spaces into lines of at most `width` (hard when a word is longer).
std::vector<std::string> wrap_text(std::string rest, std::size_t width) {
  std::vector<std::string> out;
  width = std::max<std::size_t>(width, 1);
  while (rest.size() > width) {
    std::size_t cut = rest.rfind(' ', width);
    if (cut == std::string::npos || cut == 0) cut = width;
    out.push_back(rest.substr(0, cut));
    rest = rest.substr(cut);
    if (!rest.empty() && rest.front() == ' ') rest.erase(0, 1);
  }
  out.push_back(rest);
  return out;
}

// The prominent warnings, "! " first, at most `max_lines` lines each.
void warning_lines(std::vector<PanelLine>& out, const ModelPanel& m, int width,
                   std::size_t max_lines) {
  const attr_t attr = severity_attr(Severity::kWarning);
  for (const std::string& w : m.warnings) {
    const std::vector<std::string> parts =
        wrap_text(w, static_cast<std::size_t>(std::max(8, width - 2)));
    for (std::size_t i = 0; i < parts.size() && i < max_lines; ++i) {
      out.push_back(
          {kMust,
           {{std::string(i == 0 ? severity_marker(Severity::kWarning) : "  ") + parts[i], attr}}});
    }
  }
}

std::string padded(std::string text, std::size_t width) {
  if (text.size() < width) text.resize(width, ' ');
  return text;
}

// The three estimates side by side: a title row, then I_r, k_rr (k_r), tau*. '*' marks the
// one the gains came from; the refined column carries its 95 % intervals.
void model_table(std::vector<PanelLine>& out, const ModelPanel& m, int width, bool with_k_r) {
  using Cell = std::string EstimateView::*;
  const std::pair<const char*, Cell> rows[] = {{"I_r", &EstimateView::inertia},
                                               {"k_rr", &EstimateView::quadratic_drag},
                                               {"k_r", &EstimateView::linear_drag},
                                               {"tau*", &EstimateView::bias_torque}};
  std::array<std::string, kModelMethods> head;
  std::array<std::size_t, kModelMethods> col{};
  for (std::size_t i = 0; i < kModelMethods; ++i) {
    const EstimateView& e = m.estimates[i];
    head[i] = std::string(e.current ? "*" : "") + e.label + (e.has_intervals ? " [95%]" : "");
    col[i] = head[i].size();
    for (const auto& row : rows) col[i] = std::max(col[i], (e.*row.second).size());
  }
  const std::size_t first = 5;
  const bool wide = first + col[0] + col[1] + col[2] + 4 <= static_cast<std::size_t>(width);
  auto line = [&](int priority, const std::string& name, auto cell) {
    PanelLine l{priority, {{padded(name, first), A_BOLD}}};
    for (std::size_t i = 0; i < kModelMethods; ++i) {
      std::string text = cell(i);
      if (!wide && m.estimates[i].has_intervals) text = text.substr(0, text.find(" ["));
      const bool last = i + 1 == kModelMethods;
      l.segments.push_back(
          {last ? text : padded(text, (wide ? col[i] : std::min<std::size_t>(col[i], 8)) + 2),
           m.estimates[i].current ? A_BOLD : A_NORMAL});
    }
    out.push_back(std::move(l));
  };
  line(kMid, "", [&](std::size_t i) {
    const EstimateView& e = m.estimates[i];
    return std::string(e.current ? "*" : "") + e.label + (e.has_intervals && wide ? " [95%]" : "");
  });
  for (const auto& [name, cell] : rows) {
    if (!with_k_r && cell == &EstimateView::linear_drag) continue;
    const int priority = cell == &EstimateView::linear_drag   ? kDetail
                         : cell == &EstimateView::bias_torque ? kLow
                                                              : kMid;
    line(priority, name, [&, c = cell](std::size_t i) { return m.estimates[i].*c; });
  }
}

std::string fit_text(const FitView& f, int width) {
  if (!f.available) return "fit: no refined estimate";
  const std::string verdict = f.poor ? "fit POOR" : "fit";
  return first_fitting(
      {verdict + " NRMSE " + f.nrmse + "  residuals " + f.residuals + "  " + f.effective +
           " effective  k_r " + (f.linear_drag_included ? "kept" : "dropped"),
       verdict + " NRMSE " + f.nrmse + "  residuals " + f.residuals + "  " + f.effective + " eff",
       verdict + " NRMSE " + f.nrmse + " " + f.residuals, verdict + " " + f.nrmse},
      width);
}

// "KF (in use): Mp 0.75%  tmax 14.7s (1.00 x G_m)  ts 20.1s  nominal", shortened to fit.
std::string step_text(const StepView& v, int width) {
  // Labels of one width, so that both estimators get the same variant and line up.
  const std::string who = padded(v.estimator + (v.in_use ? " (in use):" : ":"), 12);
  const std::string tag = std::string(v.in_use ? "use " : "    ") + v.estimator;
  const std::string warn = v.warning.empty() ? "" : "  " + v.warning;
  if (!v.stable) return first_fitting({who + " UNSTABLE" + warn, tag + " UNSTABLE" + warn}, width);
  const std::string nom = v.nominal ? "  nominal" : "";
  const std::string band = v.band.empty() ? "" : " [" + v.band + "]";
  return first_fitting(
      {who + " Mp " + v.overshoot + band + "  tmax " + v.first_max + " (" + v.ratio +
           " x G_m)  ts " + v.settling + nom + warn,
       who + " Mp " + v.overshoot + "  tmax " + v.first_max + " (" + v.ratio + " x G_m)  ts " +
           v.settling + nom + warn,
       who + " Mp " + v.overshoot + "  tmax " + v.first_max + " " + v.ratio + "xG_m" + nom,
       tag + " Mp " + v.overshoot + " tmax " + v.first_max + " " + v.ratio + "xG_m" +
           (v.nominal ? " nom" : ""),
       tag + " " + v.overshoot + " " + v.first_max + " " + v.ratio + "xG_m" +
           (v.nominal ? " nom" : "")},
      width);
}

void fit_and_steps(std::vector<PanelLine>& out, const ModelPanel& m, int width, bool fit_warning) {
  const int mark = m.fit.severity == Severity::kWarning ? 2 : 0;
  out.push_back(
      {kMid,
       {{marked(m.fit.severity, fit_text(m.fit, width - mark)), severity_attr(m.fit.severity)}}});
  if (fit_warning && m.fit.available && !m.fit.poor && !m.fit.warning.empty()) {
    for (const std::string& part :
         wrap_text(m.fit.warning, static_cast<std::size_t>(std::max(8, width - 2)))) {
      out.push_back({kDetail, {{"  " + part}}});
    }
  }
  for (const StepView& step : m.steps) {
    const int step_mark = step.severity == Severity::kWarning ? 2 : 0;
    out.push_back({step.in_use ? kHigh : kLow,
                   {{marked(step.severity, step_text(step, width - step_mark)),
                     severity_attr(step.severity)}}});
  }
}

std::vector<PanelLine> gains_lines(const Screen& s, int width) {
  std::vector<PanelLine> lines;
  {
    PanelLine title{
        kMust, {{"active from "}, {s.have_active_gains ? active_source(s) : "-", A_BOLD}, {"   "}}};
    if (!s.proposal) {
      title.segments.push_back({"no proposal"});
    } else {
      title.segments.push_back({fmt("proposal #%u ", s.proposal->proposal_id), A_BOLD});
      title.segments.push_back({s.proposal_status, severity_attr(s.proposal_severity) | A_BOLD});
      const std::string exp = fmt(" (exp %u)", s.proposal->experiment_id);
      std::size_t used = exp.size();
      for (const Segment& seg : title.segments) used += seg.text.size();
      if (used <= static_cast<std::size_t>(width)) title.segments.push_back({exp});
    }
    lines.push_back(std::move(title));
  }
  // Live keys only: not in replay, not while the agent would refuse a decision.
  if (s.proposal && s.proposal_decidable && !s.replay) {
    lines.push_back({kMid, {{"'a' approve  'r' reject  'c' other model", A_DIM}}});
  }
  if (!s.validation.empty()) {
    const int mark =
        s.validation_severity == Severity::kWarning || s.validation_severity == Severity::kAlarm
            ? 2
            : 0;
    lines.push_back({kMust,
                     {{marked(s.validation_severity, s.validation),
                       severity_attr(s.validation_severity) | A_BOLD}}});
    if (!s.validation_detail.empty()) {
      for (const std::string& part : wrap_text(
               s.validation_detail, static_cast<std::size_t>(std::max(8, width - 2 - mark)))) {
        lines.push_back({kMid, {{"  " + part}}});
      }
    }
  }
  if (s.model) {
    const ModelPanel& m = *s.model;
    lines.push_back({kMust,
                     {{"gains from "},
                      {m.method, A_BOLD},
                      {"  w " + m.omega + " rad/s  w_d " + m.design_omega + " rad/s"}}});
    warning_lines(lines, m, width, 3);
  }
  lines.push_back(
      {kLow,
       {{fmt("%-10s %10s %10s %8s %s", "gain", "active", "proposed", "change", "unit"), A_BOLD}}});
  for (const GainRow& row : s.gains) {
    const bool changed = row.change_percent && std::fabs(*row.change_percent) >= 0.05;
    const std::string head = fmt("%-10s %10s ", row.name.c_str(), active_text(s, row).c_str());
    const std::string proposed = fmt("%10s %8s", row.proposed ? number(*row.proposed).c_str() : "-",
                                     change_text(row).c_str());
    const std::string unit =
        with_unit("", row, width - static_cast<int>(head.size() + proposed.size()));
    lines.push_back({kHigh, {{head}, {proposed, changed ? A_BOLD : A_NORMAL}, {unit, A_DIM}}});
  }
  if (s.model) {
    const ModelPanel& m = *s.model;
    model_table(lines, m, width, true);
    for (const EstimateView& e : m.estimates) {
      if (!e.reason.empty()) lines.push_back({kDetail, {{"- " + e.label + ": " + e.reason}}});
    }
    fit_and_steps(lines, m, width, true);
  }
  return lines;
}

void gains_panel(Rect r, const Screen& s) {
  if (r.h > 0) draw_lines(r, gains_lines(s, r.w));
}

// Number of lines gains_compact draws.
int gains_compact_lines(const Screen& s, int w) {
  const int validation = s.validation.empty() ? 0 : 1;
  if (!s.model) return 2 + validation + static_cast<int>((s.gains.size() + 1) / 2);
  std::vector<PanelLine> warnings;
  warning_lines(warnings, *s.model, w, 2);
  return 1 + validation + static_cast<int>(warnings.size()) + 1 + static_cast<int>(s.gains.size());
}

// Compact gains: a title line; without a proposal two gains per line and the model; with one,
// its warnings, then the gains down the left half and the three models, the fit and the
// predicted steps down the right half.
int gains_compact(int y, int bottom, const Screen& s) {
  const int w = cols();
  if (y >= bottom) return y;
  {
    Line line(y++, 0, w);
    line.add("GAINS ", A_BOLD).add("act ").add(s.have_active_gains ? active_source(s) : "-").gap(2);
    proposal_summary(line, s);
    if (s.model) line.add("  from ").add(s.model->method, A_BOLD);
  }
  if (!s.validation.empty() && y < bottom) {
    Line line(y++, 0, w);
    line.add(marked(s.validation_severity, s.validation),
             severity_attr(s.validation_severity) | A_BOLD);
  }
  const int half = w / 2;
  const bool units = compact_units_fit(s, half - 1);
  if (!s.model) {
    for (std::size_t i = 0; i < s.gains.size() && y < bottom; i += 2) {
      for (std::size_t j = i; j < std::min(i + 2, s.gains.size()); ++j) {
        const GainRow& row = s.gains[j];
        const int x = (j == i) ? 0 : half;
        const std::string text = compact_row(s, row);
        put(y, x, half - 1, units ? with_unit(text, row, half - 1) : text,
            row.proposed ? A_BOLD : A_NORMAL);
      }
      ++y;
    }
    return y;
  }
  std::vector<PanelLine> warnings;
  warning_lines(warnings, *s.model, w, 2);
  for (const PanelLine& l : warnings) {
    if (y >= bottom) return y;
    draw_lines({y++, 0, 1, w}, {l});
  }
  std::vector<PanelLine> left{
      {kLow, {{fmt(" %-9s %9s  %9s %s", "gain", "active", "proposed", "chg"), A_BOLD}}}};
  for (const GainRow& row : s.gains) {
    const std::string text = compact_row(s, row);
    left.push_back(
        {kHigh,
         {{units ? with_unit(text, row, half - 1) : text, row.proposed ? A_BOLD : A_NORMAL}}});
  }
  const int right_w = w - half;
  std::vector<PanelLine> right;
  model_table(right, *s.model, right_w, false);
  fit_and_steps(right, *s.model, right_w, false);
  const int h = std::min(static_cast<int>(std::max(left.size(), right.size())), bottom - y);
  draw_lines({y, 0, h, half - 1}, left);
  draw_lines({y, half, h, right_w}, right);
  return y + h;
}

std::string event_time(double t_s, const DrawContext& ctx) {
  const auto wall = static_cast<std::time_t>(std::floor(t_s + ctx.wall_minus_mono_s));
  std::tm tm{};
  localtime_r(&wall, &tm);
  char buffer[16];
  std::strftime(buffer, sizeof buffer, "%H:%M:%S", &tm);
  return buffer;
}

// The proposal's key hint in its event, dropped where those keys would do nothing.
std::string event_text(const Screen& s, const Event& e) {
  std::string text = e.text;
  if (s.replay || !s.proposal_decidable) {
    const std::size_t hint = text.find(": 'a' approve");
    if (hint != std::string::npos) text.erase(hint);
  }
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text;
}

// One line of the log: "12:34:56 t 123.4 !! text x 12"; the text shortened with ">" when
// the line is longer than `width`.
struct EventLine {
  std::string time, body, tail;
  bool cut = false;
};

EventLine event_line(const Screen& s, const Event& e, const DrawContext& ctx, int width) {
  EventLine l;
  l.time = event_time(e.t_s, ctx);
  if (s.show_agent_time && e.agent_t_s) l.time += fmt(" t %.1f", *e.agent_t_s);
  l.body = std::string(severity_marker(e.severity)) + " " + event_text(s, e);
  if (e.repeats > 1) l.tail = fmt(" x %u", e.repeats);
  const int room = width - static_cast<int>(l.time.size() + 1 + l.tail.size());
  if (static_cast<int>(l.body.size()) > room) {
    l.body.resize(static_cast<std::size_t>(std::max(0, room - 1)));
    l.cut = true;
  }
  return l;
}

// The events shown in `rows` lines: the newest, or a window holding the selected one (at its
// top once the selection has left the newest page).
std::pair<std::size_t, std::size_t> event_window(const Screen& s, std::size_t rows) {
  const std::size_t n = s.events.size(), count = std::min(n, rows);
  std::size_t first = n - count;
  if (s.event_selected && *s.event_selected < first) first = *s.event_selected;
  return {first, count};
}

bool events_cut(const Screen& s, const DrawContext& ctx, int rows, int width) {
  if (rows <= 0) return false;
  const auto [first, count] = event_window(s, static_cast<std::size_t>(rows));
  for (std::size_t i = first; i < first + count; ++i) {
    if (event_line(s, s.events[i], ctx, width).cut) return true;
  }
  return false;
}

// "EVENTS [warnings; 14 hidden] (scrolled)  Enter: full text".
std::string events_title(const Screen& s, bool cut) {
  std::string title = "EVENTS";
  if (s.event_filter != EventFilter::kAll) {
    title += fmt(" [%s; %zu hidden]", to_string(s.event_filter), s.events_hidden);
  }
  if (s.event_selected) title += " (scrolled)";
  if (cut) title += "  Enter: full text";
  return title;
}

void events_panel(Rect r, const Screen& s, const DrawContext& ctx) {
  if (r.h <= 0 || r.w <= 0) return;
  if (s.events.empty()) {
    put(r.y, r.x, r.w,
        s.event_filter == EventFilter::kAll ? "no events yet" : "no events pass the filter", A_DIM);
    return;
  }
  const auto [first, count] = event_window(s, static_cast<std::size_t>(r.h));
  int y = r.y;
  for (std::size_t i = first; i < first + count; ++i) {
    const Event& e = s.events[i];
    const EventLine l = event_line(s, e, ctx, r.w);
    const bool selected = s.event_selected == i;
    const attr_t extra = selected ? A_REVERSE : A_NORMAL;
    if (selected) put(y, r.x, r.w, std::string(static_cast<std::size_t>(r.w), ' '), A_REVERSE);
    Line line(y++, r.x, r.x + r.w);
    line.add(l.time, (selected ? A_NORMAL : A_DIM) | extra).add(" ", extra);
    line.add(l.body, severity_attr(e.severity) | extra);
    if (l.cut) line.add(">", A_BOLD | extra);
    line.add(l.tail, A_BOLD | extra);
  }
}

// The key legend ("h heading  e experiment  ...") made to fit: single spaces between the
// items, then each description shortened to the same length ('?' shows them in full).
std::string fit_footer(const std::string& legend, int width) {
  if (static_cast<int>(legend.size()) <= width) return legend;
  std::vector<std::string> items;
  for (std::size_t at = 0; at < legend.size();) {
    const std::size_t next = legend.find("  ", at);
    const std::string item = legend.substr(at, next == std::string::npos ? next : next - at);
    if (!item.empty() && item != " ") items.push_back(item.substr(item.find_first_not_of(' ')));
    if (next == std::string::npos) break;
    at = next + 2;
  }
  for (std::size_t keep = 12; keep > 0; --keep) {
    std::string out;
    for (const std::string& item : items) {
      const std::size_t space = item.find(' ');
      const std::string key = item.substr(0, space);
      const std::string text = space == std::string::npos ? "" : item.substr(space + 1, keep);
      out += (out.empty() ? "" : " ") + key + (text.empty() ? "" : " " + text);
    }
    if (static_cast<int>(out.size()) <= width) return out;
  }
  return legend;
}

// The main screen's keys in the footer bar; the ones the agent would refuse now are dimmed
// and out of the bar. To fit: single gaps, then the refused keys without their labels, then
// the other labels shortened alike.
// The key legend: full labels where they fit; on a narrow terminal the labels go, least used
// first, the key letters stay, and ABORT, help and quit keep theirs.
void key_footer(int y, int w, const std::vector<KeyHint>& keys) {
  static constexpr std::string_view kDropOrder = "lvuscrafmieh";
  std::vector<bool> labelled(keys.size(), true);
  std::size_t gap = 2;
  auto width = [&] {
    std::size_t n = 0;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      n += keys[i].key.size() + (labelled[i] ? 1 + keys[i].label.size() : 0) + gap;
    }
    return static_cast<int>(n) - static_cast<int>(gap);
  };
  for (char drop : kDropOrder) {
    if (width() <= w) break;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i].key.size() == 1 && keys[i].key[0] == drop) labelled[i] = false;
    }
  }
  if (width() > w) gap = 1;
  put(y, 0, w, std::string(static_cast<std::size_t>(std::max(w, 0)), ' '), A_REVERSE);
  Line line(y, 0, w);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const KeyHint& k = keys[i];
    const attr_t attr = k.available ? A_REVERSE : A_DIM;
    if (i > 0) line.add(std::string(gap, ' '), A_REVERSE);
    line.add(k.key, attr | (k.available ? A_BOLD : A_NORMAL));
    if (labelled[i]) line.add(" " + k.label, attr);
  }
}

void status_and_footer(const Screen& s) {
  const int w = cols(), h = rows();
  if (!s.pending.empty()) {
    put(h - 2, 0, w, "> " + s.pending, A_BOLD);
  } else if (!s.agent_alert.empty()) {
    // The agent's newest warning or error stays in view until a command is pending.
    put(h - 2, 0, w,
        std::string(severity_marker(s.agent_alert_severity)) + " agent: " + s.agent_alert,
        severity_attr(s.agent_alert_severity));
  } else if (!s.devices.empty()) {
    put(h - 2, 0, w, "devices: " + s.devices);
  }
  if (s.overlay == Overlay::kNone && !s.replay && !s.keys.empty()) {
    key_footer(h - 1, w, s.keys);
    return;
  }
  std::string footer = fit_footer(s.footer, w);
  footer.resize(static_cast<std::size_t>(std::max(w, 0)), ' ');
  put(h - 1, 0, w, footer, A_REVERSE);
}

// ---- layouts ----------------------------------------------------------------------------------

bool relay_band_shown(const Screen& s) {
  return std::any_of(s.heading_chart.begin(), s.heading_chart.end(),
                     [](const ChartPoint& p) { return p.band > 0.0; });
}

// Below the header (`top` rows).
void wide_layout(const Screen& s, const DrawContext& ctx, int top) {
  const int w = cols(), body = rows() - top - 2;  // status and footer below
  const int left_w = w / 2, right_w = w - left_w;
  // Left: heading (the rest), rudder, relay. Right: identification, gains, events (the rest).
  const int relay_h = 3, rudder_h = std::clamp(body / 4, 3, 8);
  const int heading_h = body - relay_h - rudder_h;
  const std::string heading_title = std::string("HEADING  * heading  - reference") +
                                    (relay_band_shown(s) ? "  . relay band" : "");
  int y = top;
  const Rect heading = inset(frame({y, 0, heading_h, left_w}, heading_title));
  y += heading_h;
  const Rect rudder = inset(frame({y, 0, rudder_h, left_w}, "RUDDER"));
  y += rudder_h;
  const Rect relay = frame({y, 0, relay_h, left_w}, "RELAY");
  // Gains as tall as their lines (frame included), leaving the events at least 3.
  const int ident_h = 8;
  const int gains_wanted = static_cast<int>(gains_lines(s, right_w - 4).size()) + 2;
  const int gains_h = std::max(0, std::min(gains_wanted, body - ident_h - 3));
  const Rect ident = inset(frame({top, left_w, ident_h, right_w}, "IDENTIFICATION"));
  const Rect gains = inset(frame({top + ident_h, left_w, gains_h, right_w}, "GAINS"));
  const int events_h = body - ident_h - gains_h;
  const bool cut = events_cut(s, ctx, events_h - 2, right_w - 4);
  events_panel(
      inset(frame({top + ident_h + gains_h, left_w, events_h, right_w}, events_title(s, cut))), s,
      ctx);
  const DimScope old(s.stale);
  heading_panel(heading, s, ctx);
  rudder_panel(rudder, s, ctx);
  if (s.have_telemetry && relay.h > 0) relay_line(relay.y, relay.x + 1, relay.w - 2, s, false);
  ident_lines(ident, s, false);
  gains_panel(gains, s);
}

void compact_layout(const Screen& s, const DrawContext& ctx, int top) {
  const int w = cols(), bottom = rows() - 2;  // status and footer below
  int y = top;
  // Fixed lines: heading 1 (2 with old values), rudder 1, relay 1, identification 3, gains up
  // to 5; the chart and the events (with their title) share what is left.
  const int stale_lines = s.stale && s.have_telemetry ? 1 : 0;
  const int fixed = 1 + stale_lines + 1 + 1 + 3 + gains_compact_lines(s, w);
  const int spare = std::max(0, bottom - y - fixed);
  const int chart_h = spare >= 6 ? spare / 2 : 0;
  {
    const DimScope old(s.stale);
    if (!s.have_telemetry) {
      put(y++, 0, w, "HDG   waiting for telemetry", severity_attr(Severity::kWarning));
    } else {
      Line line(y++, 0, w);
      line.add("HDG   ", A_BOLD).add(heading_numbers(s), A_BOLD).gap().add(s.estimator).gap();
      compass_text(line, s);
    }
    if (stale_lines > 0) {
      Line line(y++, 0, w);
      line.gap(6);
      stale_text(line, s);
    }
    if (chart_h > 0) {
      heading_chart({y, 0, chart_h, w}, s, ctx);
      y += chart_h;
    }
    if (y < bottom && s.have_telemetry) {
      put(y, 0, 6, "RUD   ", A_BOLD);
      rudder_line(y, 6, w - 6, s);
    }
    ++y;
    if (y < bottom && s.have_telemetry) relay_line(y, 0, w, s, true);
    ++y;
    ident_lines({y, 0, std::min(3, bottom - y), w}, s, true);
    y += 3;
    y = gains_compact(y, bottom, s);
  }
  if (y < bottom) {
    const bool cut = events_cut(s, ctx, bottom - y - 1, w);
    put(y, 0, w, std::string(static_cast<std::size_t>(w), '-'));
    put(y, 2, w - 4, " " + events_title(s, cut) + " ", A_BOLD);
    ++y;
  }
  events_panel({y, 0, bottom - y, w}, s, ctx);
}

// ---- overlays ---------------------------------------------------------------------------------

struct BoxLine {
  std::string text;
  attr_t attr = A_NORMAL;
};

// The model choice: one row per estimate with its key, '>' the cursor, '*' where the gains
// came from, '-' one that cannot be chosen (its reason below it); gains when wide enough.
std::vector<BoxLine> model_choice_rows(const ModelPanel& m, std::size_t cursor, int width) {
  std::size_t name_w = 5, ir = 3, krr = 4, tau = 4;
  for (const EstimateView& e : m.estimates) {
    name_w = std::max(name_w, e.name.size());
    ir = std::max(ir, e.inertia.size());
    krr = std::max(krr, e.quadratic_drag.size());
    tau = std::max(tau, e.bias_torque.size());
  }
  auto row = [&](const std::string& a, const std::string& b, const std::string& c,
                 const std::string& d, const std::string& gains) {
    std::string text =
        padded(a, name_w + 2) + padded(b, ir + 2) + padded(c, krr + 2) + padded(d, tau + 2);
    if (static_cast<int>(text.size() + gains.size()) + 7 <= width) text += gains;
    return text;
  };
  std::vector<BoxLine> out;
  out.push_back(
      {"       " + row("model", "I_r", "k_rr", "tau*", fmt("%-9s %-9s %s", "K_I", "K_P", "K_D")),
       A_BOLD});
  for (std::size_t i = 0; i < m.estimates.size(); ++i) {
    const EstimateView& e = m.estimates[i];
    const bool choosable = e.designable && !e.current;
    const std::string lead = fmt("%s %zu %s ", i == cursor ? ">" : " ", i + 1,
                                 e.current ? "*" : (e.designable ? " " : "-"));
    const std::string gains = fmt("%-9s %-9s %s", e.k_i.c_str(), e.k_p.c_str(), e.k_d.c_str());
    attr_t attr = i == cursor ? A_REVERSE : (choosable || e.current ? A_NORMAL : A_DIM);
    if (e.current) attr |= A_BOLD;
    out.push_back(
        {lead + " " + row(e.name, e.inertia, e.quadratic_drag, e.bias_torque, gains), attr});
    if (!e.reason.empty()) out.push_back({"         " + e.reason, A_DIM});
  }
  return out;
}

struct BoxContent {
  std::vector<BoxLine> head;  // the prompt: always shown
  std::vector<BoxLine> body;  // help: from overlay_scroll on
};

// The view-model's prompt says what the keys do; the box adds the form fields and the rows.
BoxContent overlay_content(const Screen& s) {
  BoxContent content;
  if (!s.prompt.empty()) {
    content.head.push_back({s.prompt, A_BOLD});
    content.head.push_back({""});
  }
  std::vector<BoxLine>& out = content.body;
  switch (s.overlay) {
    case Overlay::kNone:
    case Overlay::kHelp:
    case Overlay::kEventDetail:
    case Overlay::kConfirmCommand:
    case Overlay::kConfirmApprove:
    case Overlay::kConfirmReject:
    case Overlay::kConfirmQuit:
    case Overlay::kConfirmRevert:
    case Overlay::kConfirmValidate:
      break;
    case Overlay::kHeadingForm:
    case Overlay::kManualForm:
    case Overlay::kExperimentForm: {
      std::size_t label_w = 0;
      for (const FormField& f : s.form) label_w = std::max(label_w, f.label.size());
      for (const FormField& f : s.form) {
        std::string label = f.label;
        label.resize(label_w, ' ');
        std::string value = f.text + (f.selected ? "_" : "");
        value.resize(std::max<std::size_t>(value.size(), 12), ' ');
        out.push_back({(f.selected ? "> " : "  ") + label + "  [" + value + "]",
                       f.selected ? A_REVERSE : A_NORMAL});
      }
      if (!s.overlay_lines.empty()) out.push_back({""});
      break;
    }
    case Overlay::kChooseModel:
      if (s.model) {
        for (BoxLine& l : model_choice_rows(*s.model, s.model_cursor, cols() - 8)) {
          out.push_back(std::move(l));
        }
        out.push_back({""});
      }
      break;
    case Overlay::kVehiclePicker:
      for (const VehicleRow& v : s.vehicles) {
        out.push_back({fmt("%s %-16s %-10s %5.1fs %-16s", v.current ? "*" : " ",
                           v.vehicle_id.c_str(), link_text(v.link), v.age_s, v.mode.c_str()),
                       v.selected ? A_REVERSE : severity_attr(link_severity(v.link))});
      }
      if (s.vehicles.empty()) out.push_back({"no vehicle seen yet"});
      if (!s.overlay_lines.empty()) out.push_back({""});
      break;
  }
  const std::size_t first = s.overlay == Overlay::kHelp ? s.overlay_scroll : 0;
  for (std::size_t i = first; i < s.overlay_lines.size(); ++i) {
    const Severity sev =
        i < s.overlay_severities.size() ? s.overlay_severities[i] : Severity::kNormal;
    out.push_back({marked(sev, s.overlay_lines[i]), severity_attr(sev)});
  }
  while (!out.empty() && out.back().text.empty()) out.pop_back();
  if (out.empty()) {
    while (!content.head.empty() && content.head.back().text.empty()) content.head.pop_back();
  }
  return content;
}

// Lines longer than `width` broken at spaces (or hard when a word is longer).
// Continuation lines keep the line's indent: its leading spaces, or the column of the text
// after a key column ("x      abort ...").
std::size_t hanging_indent(const std::string& text) {
  std::size_t indent = text.find_first_not_of(' ');
  if (indent == std::string::npos) return 0;
  const std::size_t gap = text.find("  ", indent);
  if (gap != std::string::npos && gap - indent <= 8) {
    const std::size_t after = text.find_first_not_of(' ', gap);
    if (after != std::string::npos) indent = after;
  }
  return indent;
}

std::vector<BoxLine> wrap(const std::vector<BoxLine>& lines, std::size_t width) {
  std::vector<BoxLine> out;
  for (const BoxLine& l : lines) {
    if (l.text.size() <= width) {
      out.push_back(l);
      continue;
    }
    std::size_t indent = hanging_indent(l.text);
    if (indent * 2 > width) indent = 0;
    const std::vector<std::string> first = wrap_text(l.text, width);
    out.push_back({first.front(), l.attr});
    std::string rest = l.text.substr(std::min(l.text.size(), first.front().size()));
    rest.erase(0, std::min(rest.size(), rest.find_first_not_of(' ')));
    for (std::string& part : wrap_text(rest, width - indent)) {
      out.push_back({std::string(indent, ' ') + part, l.attr});
    }
  }
  return out;
}

const char* overlay_title(Overlay o) {
  switch (o) {
    case Overlay::kNone:
      return "";
    case Overlay::kHelp:
      return "HELP";
    case Overlay::kConfirmApprove:
      return "CONFIRM APPROVE";
    case Overlay::kConfirmReject:
      return "CONFIRM REJECT";
    case Overlay::kConfirmQuit:
      return "CONFIRM QUIT";
    case Overlay::kConfirmRevert:
      return "CONFIRM REVERT";
    case Overlay::kConfirmValidate:
      return "CONFIRM VALIDATION STEP";
    case Overlay::kConfirmCommand:
      return "CONFIRM";
    case Overlay::kEventDetail:
      return "EVENT";
    case Overlay::kHeadingForm:
      return "SET HEADING";
    case Overlay::kManualForm:
      return "MANUAL RUDDER";
    case Overlay::kExperimentForm:
      return "START EXPERIMENT";
    case Overlay::kVehiclePicker:
      return "VEHICLES";
    case Overlay::kChooseModel:
      return "DESIGN FROM WHICH MODEL?";
  }
  return "";
}

// A centred box: the prompt, then the lines wrapped to the box, never cut at the side. When
// they are more than the screen holds, "more above" / "more below" say so (help scrolls).
void overlay(const Screen& s) {
  if (s.overlay == Overlay::kNone) return;
  const auto wrap_w = static_cast<std::size_t>(std::max(10, cols() - 6));
  const BoxContent parts = overlay_content(s);
  std::vector<BoxLine> content = wrap(parts.head, wrap_w);
  std::vector<BoxLine> body = wrap(parts.body, wrap_w);
  const int inner = std::max(1, rows() - 4);
  const bool above = s.overlay == Overlay::kHelp && s.overlay_scroll > 0;
  if (above) content.push_back({"-- more above (Up) --", A_BOLD});
  const int room = std::max(1, inner - static_cast<int>(content.size()));
  if (static_cast<int>(body.size()) > room) {
    body.resize(static_cast<std::size_t>(std::max(0, room - 1)));
    body.push_back(
        {s.overlay == Overlay::kHelp ? "-- more below (Down) --" : "-- more below --", A_BOLD});
  }
  content.insert(content.end(), body.begin(), body.end());
  int width = 24;
  for (const BoxLine& l : content) width = std::max(width, static_cast<int>(l.text.size()));
  const int w = std::min(width + 4, cols() - 2);
  const int h = std::min(static_cast<int>(content.size()) + 2, rows() - 2);
  const Rect box{(rows() - h) / 2, (cols() - w) / 2, h, w};
  fill(box);
  const Rect inside = frame(box, overlay_title(s.overlay));
  for (int i = 0; i < inside.h && i < static_cast<int>(content.size()); ++i) {
    const BoxLine& l = content[static_cast<std::size_t>(i)];
    put(inside.y + i, inside.x + 1, inside.w - 2, l.text, l.attr);
  }
}

}  // namespace

bool init_colors() {
  const char* no_color = std::getenv("NO_COLOR");
  g_color = has_colors() && (no_color == nullptr || no_color[0] == '\0');
  if (!g_color) return false;
  start_color();
  use_default_colors();
  init_pair(kPairGood, COLOR_GREEN, -1);
  init_pair(kPairWarning, COLOR_YELLOW, -1);
  init_pair(kPairAlarm, COLOR_RED, -1);
  init_pair(kPairHeading, COLOR_CYAN, -1);
  init_pair(kPairReference, COLOR_MAGENTA, -1);
  return true;
}

void ring_new_alarms(const Screen& s, const DrawContext& ctx) {
  static std::uint64_t rung = 0;                       // alarms_raised when the bell last rang
  if (s.alarms_raised < rung) rung = s.alarms_raised;  // a new view-model
  if (s.alarms_raised == rung) return;
  rung = s.alarms_raised;
  if (!ctx.bell) return;
  if (beep() == ERR) flash();
}

void draw_screen(const Screen& s, const DrawContext& ctx) {
  erase();
  if (rows() < 12 || cols() < 40) {
    put(0, 0, cols(), "helmtune-ground: terminal too small", A_BOLD);
    std::string line = s.mode + " " + link_text(s.link);
    for (const Alarm& a : s.alarms) line += "  !! " + a.name;
    put(1, 0, cols(), line, severity_attr(s.alarms.empty() ? Severity::kNormal : Severity::kAlarm));
  } else {
    const int top = fleet_strip(s, header(s, ctx));
    if (cols() >= 120 && rows() >= 30) {
      wide_layout(s, ctx, top);
    } else {
      compact_layout(s, ctx, top);
    }
    status_and_footer(s);
    overlay(s);
  }
  wnoutrefresh(stdscr);
  doupdate();
  ring_new_alarms(s, ctx);
}

}  // namespace helmtune::ground
