// helmtune-log report: the pure parts (unwrap, ticks, thinning, segments, PSD, half-periods,
// trial time) with exact numbers, and whole reports of synthetic recordings: one whose wall
// clock ran 10x faster than the trial, and one of five hours whose SVGs stay under 1 MB.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "helmtune/analysis.hpp"
#include "helmtune/angles.hpp"
#include "helmtune/recording/recorder.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "report.hpp"
#include "report_math.hpp"

namespace helmtune::log {
namespace {

namespace fs = std::filesystem;
namespace ts = helmtune::test_support;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::uint64_t kT0 = 1'765'000'000'000'000'000;

std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> labels(const std::vector<Tick>& ticks) {
  std::vector<std::string> out;
  for (const Tick& t : ticks) out.push_back(t.label);
  return out;
}

TEST(ReportMath, HeadingUnwrapsAcrossNorth) {
  std::vector<double> wrapped;
  for (const double deg : {350.0, 355.0, 0.0, 5.0, 10.0}) {
    wrapped.push_back(std::remainder(deg * kDeg, 2.0 * std::numbers::pi));  // as (-pi, pi]
  }
  const std::vector<double> u = unwrap_rad(wrapped);
  ASSERT_EQ(u.size(), 5u);
  for (std::size_t i = 0; i < u.size(); ++i) {
    EXPECT_NEAR(u[i] / kDeg, 350.0 + 5.0 * static_cast<double>(i), 1e-9) << i;
  }
  // Back across north and a NaN that does not break the chain.
  const std::vector<double> back = unwrap_rad({10 * kDeg, std::nan(""), -10 * kDeg, 350 * kDeg});
  EXPECT_NEAR(back[0] / kDeg, 10.0, 1e-9);
  EXPECT_TRUE(std::isnan(back[1]));
  EXPECT_NEAR(back[2] / kDeg, -10.0, 1e-9);
  EXPECT_NEAR(back[3] / kDeg, -10.0, 1e-9);
  // The reference beside the unwrapped heading: 5 deg next to 358 deg reads 365, and stays
  // there while the heading turns away; its step of -15 deg reads 350.
  const std::vector<double> ref = unwrap_near({std::nan(""), 5 * kDeg, 5 * kDeg, -10 * kDeg},
                                              {357 * kDeg, 358 * kDeg, 182 * kDeg, 182 * kDeg});
  EXPECT_TRUE(std::isnan(ref[0]));
  EXPECT_NEAR(ref[1] / kDeg, 365.0, 1e-9);
  EXPECT_NEAR(ref[2] / kDeg, 365.0, 1e-9);
  EXPECT_NEAR(ref[3] / kDeg, 350.0, 1e-9);
  EXPECT_THROW(unwrap_near({1.0}, {}), std::invalid_argument);
}

TEST(ReportMath, TicksAreRoundNeverMinusZeroAndDoNotOverlap) {
  EXPECT_EQ(tick_label(-0.0, 1.0), "0");
  EXPECT_EQ(tick_label(-1e-13, 0.5), "0.0");
  EXPECT_EQ(tick_label(-0.04, 0.1), "0.0");
  EXPECT_EQ(tick_label(-2.5, 0.5), "-2.5");
  EXPECT_EQ(tick_label(1500.0, 500.0), "1500");

  const std::vector<Tick> t = axis_ticks(0.0, 200.0, 860.0, false);
  EXPECT_EQ(labels(t), (std::vector<std::string>{"0", "50", "100", "150", "200"}));
  // Symmetric about zero: the middle tick is "0", not "-0".
  const std::vector<Tick> y = axis_ticks(-3.0 - 1e-12, 3.0, 220.0, true);
  EXPECT_EQ(labels(y), (std::vector<std::string>{"-3", "-2", "-1", "0", "1", "2", "3"}));
  for (double lo = -7.3; lo < 0.0; lo += 0.37) {
    for (const Tick& k : axis_ticks(lo, -lo * 0.6, 300.0, true)) {
      EXPECT_FALSE(std::regex_match(k.label, std::regex("-0(\\.0*)?"))) << lo << " " << k.label;
    }
  }
  // Five hours in seconds on 860 px: labels of five digits need wider steps.
  const std::vector<Tick> long_axis = axis_ticks(0.0, 18000.0, 860.0, false);
  EXPECT_EQ(labels(long_axis),
            (std::vector<std::string>{"0", "2000", "4000", "6000", "8000", "10000", "12000",
                                      "14000", "16000", "18000"}));
  for (std::size_t i = 1; i < long_axis.size(); ++i) {
    const double spacing_px = (long_axis[i].value - long_axis[i - 1].value) / 18000.0 * 860.0;
    const double half_widths =
        0.5 * (text_width_px(long_axis[i].label) + text_width_px(long_axis[i - 1].label));
    EXPECT_GE(spacing_px, half_widths + 10.0) << i;
  }
  // The same span on a narrow axis thins to fewer labels.
  EXPECT_EQ(labels(axis_ticks(0.0, 18000.0, 300.0, false)),
            (std::vector<std::string>{"0", "5000", "10000", "15000"}));
  // Compass labels of unwrapped degrees.
  const std::vector<Tick> c = axis_ticks(335.0, 385.0, 260.0, true, TickStyle::kCompass);
  EXPECT_EQ(labels(c), (std::vector<std::string>{"340", "350", "0", "10", "20"}));
  EXPECT_DOUBLE_EQ(c[2].value, 360.0);
  EXPECT_TRUE(axis_ticks(1.0, 1.0, 100.0, false).empty());
  EXPECT_TRUE(axis_ticks(0.0, std::nan(""), 100.0, false).empty());
}

TEST(ReportMath, ThinningKeepsMinAndMaxPerPixelColumn) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> x(100000), y(100000);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = static_cast<double>(i);
    y[i] = noise(rng);
  }
  y[54321] = 100.0;  // a spike
  y[777] = std::nan("");
  const std::vector<std::size_t> keep = thin_to_pixels(x, y, 0.0, 100000.0, 800);
  EXPECT_EQ(keep.size(), 1600u);  // 125 samples per column, min and max of each
  EXPECT_NE(std::find(keep.begin(), keep.end(), 54321u), keep.end());
  EXPECT_EQ(std::find(keep.begin(), keep.end(), 777u), keep.end());
  EXPECT_TRUE(std::is_sorted(keep.begin(), keep.end()));
  // The smallest sample is the minimum of its column.
  const auto lo = std::min_element(y.begin(), y.end(),
                                   [](double a, double b) { return a < b || std::isnan(b); }) -
                  y.begin();
  EXPECT_NE(std::find(keep.begin(), keep.end(), static_cast<std::size_t>(lo)), keep.end());
  // Fewer points than columns: all kept.
  EXPECT_EQ(thin_to_pixels({0, 1, 2}, {5, 6, 7}, 0, 2, 800).size(), 3u);
  EXPECT_THROW(thin_to_pixels({0}, {1}, 0, 1, 0), std::invalid_argument);
  EXPECT_THROW(thin_to_pixels({0, 1}, {1}, 0, 1, 10), std::invalid_argument);
}

TEST(ReportMath, TrialTimeFollowsTheLoopNotTheWallClock) {
  std::vector<double> log_s, loop_s;
  for (int i = 0; i <= 800; ++i) {
    log_s.push_back(0.0125 * i);  // the wall clock of a run at --speed 10
    loop_s.push_back(0.125 * i);
  }
  const std::vector<double> t = trial_times(log_s, loop_s);
  EXPECT_DOUBLE_EQ(t.back(), 100.0);
  const TrialClock clock(log_s, t);
  EXPECT_NEAR(clock.at(5.0), 50.0, 1e-9);
  EXPECT_NEAR(clock.at(5.00625), 50.0625, 1e-9);
  EXPECT_NEAR(clock.at(11.0), 110.0, 1e-9);  // beyond the end at the mean rate
  EXPECT_NEAR(clock.at(-1.0), -10.0, 1e-9);
  // An agent restart: the loop time starts again at 0; the axis goes on.
  const std::vector<double> r = trial_times({0, 1, 2, 3, 4}, {100, 101, 0, 1, 2});
  EXPECT_EQ(r, (std::vector<double>{100, 101, 102, 103, 104}));
  EXPECT_THROW(trial_times({0, 1}, {0}), std::invalid_argument);
  EXPECT_THROW(TrialClock({1, 0}, {0, 1}), std::invalid_argument);
}

// 8 Hz: 0-100 s hold EB at 10 deg, step to 20 deg, estimator to KF at 200, gains change at
// 250, relay 300-340, hold KF 340-400. EB rudder white noise, KF a slow sine.
std::vector<TrialSample> synthetic_trial() {
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 2.0 * kDeg);
  std::vector<TrialSample> s;
  for (int i = 0; i < 3200; ++i) {
    TrialSample x;
    x.t_s = 0.125 * i;
    x.reference_rad = (x.t_s < 100.0 ? 10.0 : 20.0) * kDeg;
    x.heading_rad = x.reference_rad;
    x.mode = x.t_s >= 300.0 && x.t_s < 340.0 ? msg::MODE_SELF_OSCILLATION : msg::MODE_HEADING_HOLD;
    x.estimator = x.t_s < 200.0 ? msg::ESTIMATOR_EULER_BACKWARD : msg::ESTIMATOR_KALMAN;
    x.rudder_rad = x.estimator == msg::ESTIMATOR_KALMAN
                       ? 3.0 * kDeg * std::sin(2.0 * std::numbers::pi * 0.05 * x.t_s)
                       : noise(rng);
    s.push_back(x);
  }
  return s;
}

TEST(ReportMath, SegmentsAreCutAtEveryEventAndNeverSpanOne) {
  const std::vector<TrialSample> s = synthetic_trial();
  const std::vector<TrialEvent> events = trial_events(s, {{250.0, EventKind::kGains, "gains #3"}});
  ASSERT_EQ(events.size(), 5u);
  EXPECT_DOUBLE_EQ(events[0].t_s, 100.0);
  EXPECT_EQ(events[0].kind, EventKind::kStep);
  EXPECT_EQ(events[0].label, "step 20\xC2\xB0");
  EXPECT_EQ(events[1].kind, EventKind::kEstimator);
  EXPECT_EQ(events[1].label, "KF");
  EXPECT_EQ(events[2].kind, EventKind::kGains);
  EXPECT_EQ(events[3].label, "relay");
  EXPECT_DOUBLE_EQ(events[4].t_s, 340.0);
  EXPECT_EQ(events[4].label, "hold");

  const std::vector<Segment> seg = hold_segments(s, events, {10.0, 32.0, 1.0});
  ASSERT_EQ(seg.size(), 5u);
  const double bounds[5][2] = {
      {10.0, 99.875}, {110.0, 199.875}, {210.0, 249.875}, {260.0, 299.875}, {350.0, 399.875}};
  const int gains[5] = {0, 0, 0, 1, 1};
  for (std::size_t i = 0; i < seg.size(); ++i) {
    EXPECT_DOUBLE_EQ(seg[i].start_s, bounds[i][0]) << i;
    EXPECT_DOUBLE_EQ(seg[i].end_s, bounds[i][1]) << i;
    EXPECT_EQ(seg[i].gains_version, gains[i]) << i;
    EXPECT_DOUBLE_EQ(s[seg[i].begin].t_s, seg[i].start_s);
    EXPECT_DOUBLE_EQ(s[seg[i].end - 1].t_s, seg[i].end_s);
    for (const TrialEvent& e : events) {
      EXPECT_FALSE(e.t_s > seg[i].start_s && e.t_s <= seg[i].end_s) << i << " " << e.label;
    }
  }
  EXPECT_EQ(seg[2].estimator, msg::ESTIMATOR_KALMAN);
  EXPECT_DOUBLE_EQ(seg[0].reference_rad, 10.0 * kDeg);
  // Without settling, a segment starts at its event.
  const std::vector<Segment> raw = hold_segments(s, events, {0.0, 40.0, 1.0});
  ASSERT_EQ(raw.size(), 5u);
  EXPECT_DOUBLE_EQ(raw[0].start_s, 0.0);
  EXPECT_DOUBLE_EQ(raw[1].start_s, 100.0);
  EXPECT_DOUBLE_EQ(raw[2].start_s, 200.0);
  EXPECT_DOUBLE_EQ(raw[3].start_s, 250.0);
  EXPECT_DOUBLE_EQ(raw[4].start_s, 340.0);
  EXPECT_EQ(hold_segments(s, events, {0.0, 50.0, 1.0}).size(), 3u);
  EXPECT_THROW(hold_segments(s, events, {-1.0, 0.0, 1.0}), std::invalid_argument);

  // Fig. 8 compares the gains and reference both estimators flew: EB 110-200, KF 210-250.
  const std::vector<Segment> cmp = comparable_segments(seg);
  ASSERT_EQ(cmp.size(), 2u);
  EXPECT_DOUBLE_EQ(cmp[0].start_s, 110.0);
  EXPECT_EQ(cmp[0].estimator, msg::ESTIMATOR_EULER_BACKWARD);
  EXPECT_DOUBLE_EQ(cmp[1].start_s, 210.0);
  EXPECT_EQ(cmp[1].estimator, msg::ESTIMATOR_KALMAN);
}

TEST(ReportMath, RudderPsdAveragesWelchWindowsOverSegments) {
  const std::vector<TrialSample> s = synthetic_trial();
  const std::vector<TrialEvent> events = trial_events(s, {{250.0, EventKind::kGains, "g"}});
  const std::vector<Segment> seg = hold_segments(s, events, {10.0, 32.0, 1.0});
  const std::vector<EstimatorPsd> psd = rudder_psd(s, comparable_segments(seg), 8.0, 128);
  ASSERT_EQ(psd.size(), 2u);
  EXPECT_EQ(psd[0].estimator, msg::ESTIMATOR_EULER_BACKWARD);
  // 720 samples less 16 of transient: (704 - 128) / 64 + 1 windows; KF 320 - 16: 3.
  EXPECT_EQ(psd[0].windows, 10u);
  EXPECT_EQ(psd[1].windows, 3u);
  ASSERT_EQ(psd[0].psd.frequency_hz.size(), 65u);
  EXPECT_DOUBLE_EQ(psd[0].psd.frequency_hz[1], 0.0625);
  EXPECT_GT(psd[0].upper_band_mean, 0.3);  // 2 deg white noise: 4 deg^2 over 4 Hz, high-passed
  EXPECT_LT(psd[0].upper_band_mean, 1.5);
  EXPECT_LT(psd[1].upper_band_mean, 1e-3 * psd[0].upper_band_mean);

  // One segment: the density is Welch's on the mean-free, high-passed rudder.
  const Segment& eb = seg[1];
  std::vector<double> x;
  double mean = 0.0;
  for (std::size_t k = eb.begin; k < eb.end; ++k) x.push_back(rad_to_deg(s[k].rudder_rad));
  for (const double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  for (double& v : x) v -= mean;
  std::vector<double> y = filter(butterworth_highpass(8, 0.75 * std::numbers::pi), x);
  y.erase(y.begin(), y.begin() + 16);
  const Psd direct = welch_psd(y, 8.0, 128);
  const std::vector<EstimatorPsd> one = rudder_psd(s, {eb}, 8.0, 128);
  ASSERT_EQ(one.size(), 1u);
  for (std::size_t k = 0; k < direct.density.size(); ++k) {
    EXPECT_NEAR(one[0].psd.density[k], direct.density[k], 1e-12 * direct.density[k]) << k;
  }
  // Two EB segments: weighted by their windows (10 each).
  const std::vector<EstimatorPsd> a = rudder_psd(s, {seg[0]}, 8.0, 128);
  const std::vector<EstimatorPsd> both = rudder_psd(s, {seg[0], seg[1]}, 8.0, 128);
  ASSERT_EQ(a[0].windows, 10u);
  ASSERT_EQ(both[0].windows, 20u);
  for (std::size_t k = 0; k < direct.density.size(); ++k) {
    const double expected = (10.0 * a[0].psd.density[k] + 10.0 * one[0].psd.density[k]) / 20.0;
    EXPECT_NEAR(both[0].psd.density[k], expected, 1e-12 * expected) << k;
  }
  EXPECT_THROW(rudder_psd(s, seg, 0.0, 128), std::invalid_argument);
  EXPECT_THROW(rudder_psd(s, seg, 8.0, 4), std::invalid_argument);
}

TEST(ReportMath, HalfPeriodsBetweenRelaySwitches) {
  std::vector<TrialSample> s;
  for (int i = 0; i < 240; ++i) {
    TrialSample x;
    x.t_s = 0.125 * i;
    x.mode = msg::MODE_SELF_OSCILLATION;
    // Off for 2 s, then high 5 s, low 4 s, high 5 s, low ...
    const double t = x.t_s - 2.0;
    const double phase = std::fmod(t, 9.0);
    x.relay_state = t < 0.0 ? msg::RELAY_OFF : phase < 5.0 ? msg::RELAY_HIGH : msg::RELAY_LOW;
    x.heading_rad = 0.2 * std::sin(2.0 * std::numbers::pi * t / 9.0);
    s.push_back(x);
  }
  const std::vector<HalfPeriod> h = half_periods(s, 0, s.size());
  // Switches at 7, 11, 16, 20, 25, 29: the first opens, each later one closes a half-period.
  ASSERT_EQ(h.size(), 5u);
  EXPECT_DOUBLE_EQ(h[0].end_s, 11.0);
  EXPECT_DOUBLE_EQ(h[0].duration_s, 4.0);
  EXPECT_FALSE(h[0].high);
  EXPECT_DOUBLE_EQ(h[1].duration_s, 5.0);
  EXPECT_TRUE(h[1].high);
  EXPECT_DOUBLE_EQ(h[4].end_s, 29.0);
  EXPECT_NEAR(h[1].peak_rad, 0.2, 1e-3);
  EXPECT_DOUBLE_EQ(median_rate_hz(s), 8.0);
}

std::string vehicle() { return "reporttest-" + std::to_string(getpid()); }

recording::RecorderOptions recorder_options(const fs::path& dir) {
  recording::RecorderOptions o;
  o.directory = dir;
  o.vehicle_id = vehicle();
  o.min_free_bytes = 1;
  o.queue_capacity = 400000;
  o.rotate_bytes = std::uint64_t{1} << 34;
  o.rotate_seconds = 1e9;
  o.header = {{"vehicle_id", vehicle()}, {"agent_version", "0.1.0-test"}, {"config", "{}"}};
  return o;
}

// `trial_s` seconds of trial at 8 Hz, logged with `wall_per_trial` wall seconds per trial
// second. Heading crosses north back and forth; experiment 1 at 100-160 s with x_a 10 deg and a
// 20 deg relay; EB until half the trial, KF after; gains change at 200 s; a heading step every
// `step_every_s`.
fs::path make_recording(const fs::path& dir, double trial_s, double wall_per_trial,
                        double step_every_s) {
  recording::Recorder rec(recorder_options(dir));
  const auto at = [&](double t) {
    return kT0 + static_cast<std::uint64_t>(std::llround(t * wall_per_trial * 1e9));
  };
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1.5 * kDeg);
  const auto n = static_cast<std::uint32_t>(trial_s * 8.0);
  for (std::uint32_t i = 0; i < n; ++i) {
    const double t = 0.125 * i;
    msg::Telemetry m;
    m.vehicle_id(vehicle());
    m.loop_time_s(t);
    m.seq(i);
    m.compass_age_s(i == 0 ? -1.0 : 0.1);  // no compass reading in the first sample
    const double ref_deg = 355.0 + 10.0 * std::floor(t / step_every_s);
    m.reference_rad(std::remainder(ref_deg * kDeg, 2.0 * std::numbers::pi));
    const bool relay = t >= 100.0 && t < 160.0;
    const double e_deg = relay ? 12.0 * std::sin(2.0 * std::numbers::pi * (t - 100.0) / 15.0)
                               : 3.0 * std::sin(0.3 * t);
    m.heading_rad(i == 0 ? 0.0 : std::remainder((ref_deg - e_deg) * kDeg, 2.0 * std::numbers::pi));
    m.estimator(t < trial_s / 2 ? msg::ESTIMATOR_EULER_BACKWARD : msg::ESTIMATOR_KALMAN);
    if (relay) {
      m.mode(msg::MODE_SELF_OSCILLATION);
      const bool high = std::fmod(t - 100.0, 15.0) < 7.5;
      m.relay_state(high ? msg::RELAY_HIGH : msg::RELAY_LOW);
      m.rudder_cmd_rad((high ? 20.0 : -20.0) * kDeg);
      m.relay_output_rad(20.0 * kDeg);
      m.relay_hysteresis_rad(10.0 * kDeg);
    } else {
      m.mode(msg::MODE_HEADING_HOLD);
      m.rudder_cmd_rad(m.estimator() == msg::ESTIMATOR_KALMAN ? 0.2 * noise(rng) : noise(rng));
    }
    rec.record(m, at(t));
  }
  for (std::uint32_t k = 0; k <= 8; ++k) {
    msg::IdentificationStatus s;
    s.vehicle_id(vehicle());
    s.experiment_id(1);
    s.half_periods_collected(k);
    s.half_periods_required(6);
    s.amplitude_rad((12.0 + 0.1 * k) * kDeg);
    s.hysteresis_measured_rad(10.9 * kDeg);
    s.period_s(15.0);
    s.spread_amplitude(0.2 / (k + 1));
    s.spread_threshold(0.1);
    s.bias_torque(0.1 * k);
    s.phase(k < 7 ? msg::PHASE_COLLECTING : k == 7 ? msg::PHASE_CONVERGED : msg::PHASE_IDENTIFIED);
    rec.record(s, at(100.0 + 7.5 * k + 0.01));
  }
  msg::GainsProposal p;
  p.vehicle_id(vehicle());
  p.proposal_id(4);
  p.experiment_id(1);
  p.inertia(285.5);
  p.quadratic_drag(1140.4);
  p.bias_torque(0.25);
  p.state(msg::PROPOSAL_PENDING);
  rec.record(p, at(160.5));
  p.state(msg::PROPOSAL_APPROVED);
  rec.record(p, at(199.9));
  msg::ActiveGains g;
  g.vehicle_id(vehicle());
  rec.record(g, at(0.001));
  g.source_proposal_id(4);
  g.gains().k_i(0.5);
  rec.record(g, at(200.0));
  rec.close();
  return rec.status().files.at(0);
}

// The second file of a rotation starts with the state restated: an approved proposal and
// the identification that led to it are the state at its start, not an approval or an
// experiment of that file.
TEST(Report, RestatedStateIsNoEventOfTheRotatedFile) {
  const ts::ScratchDir dir("helmtune-report");
  recording::RecorderOptions o = recorder_options(dir.path() / "rec");
  o.rotate_seconds = 60.0;
  std::vector<fs::path> files;
  {
    recording::Recorder rec(o);
    const auto at = [](double t) {
      return kT0 + static_cast<std::uint64_t>(std::llround(t * 1e9));
    };
    for (std::uint32_t i = 0; i < 800; ++i) {  // 100 s at 8 Hz
      const double t = 0.125 * i;
      msg::Telemetry m;
      m.vehicle_id(vehicle());
      m.loop_time_s(t);
      m.seq(i);
      m.compass_age_s(0.1);
      m.mode(msg::MODE_HEADING_HOLD);
      m.heading_rad(1.0 + 0.01 * std::sin(t));
      m.reference_rad(1.0);
      rec.record(m, at(t));
      if (i == 200) {  // 25 s: the experiment ends, its proposal is approved
        msg::IdentificationStatus st;
        st.vehicle_id(vehicle());
        st.experiment_id(1);
        st.phase(msg::PHASE_IDENTIFIED);
        rec.record(st, at(t));
        msg::GainsProposal p;
        p.vehicle_id(vehicle());
        p.proposal_id(3);
        p.experiment_id(1);
        p.state(msg::PROPOSAL_APPROVED);
        rec.record(p, at(t));
      }
    }
    rec.close();
    files = rec.status().files;
  }
  ASSERT_EQ(files.size(), 2u);
  const auto approvals = [](const TrialReport& r) {
    return std::count_if(r.events.begin(), r.events.end(),
                         [](const TrialEvent& e) { return e.kind == EventKind::kApproval; });
  };
  const TrialReport first = write_trial_report(files[0], dir.path() / "first");
  EXPECT_EQ(approvals(first), 1);
  const TrialReport second = write_trial_report(files[1], dir.path() / "second");
  EXPECT_EQ(approvals(second), 0);
  EXPECT_TRUE(second.experiments.empty());
  for (const ReportFigure& f : second.figures) EXPECT_NE(f.section, "Experiments") << f.file;
}

TEST(Report, TrialTimeAxisForARunAtTenTimesSpeed) {
  const ts::ScratchDir dir("helmtune-report");
  const fs::path file = make_recording(dir.path() / "rec", 400.0, 0.1, 300.0);
  const TrialReport r = write_trial_report(file, dir.path() / "out");
  EXPECT_DOUBLE_EQ(r.start_s, 0.0);
  EXPECT_DOUBLE_EQ(r.end_s, 399.875);
  // The gain change, logged at 20.0 wall seconds, sits at 200 s of the trial.
  bool gains = false, approved = false;
  for (const TrialEvent& e : r.events) {
    if (e.kind == EventKind::kGains) {
      gains = true;
      EXPECT_NEAR(e.t_s, 200.0, 1e-6);
      EXPECT_EQ(e.label, "gains #4");
    }
    if (e.kind == EventKind::kApproval) {
      approved = true;
      EXPECT_NEAR(e.t_s, 199.9, 1e-6);
    }
  }
  EXPECT_TRUE(gains);
  EXPECT_TRUE(approved);
  ASSERT_EQ(r.experiments.size(), 1u);
  const ExperimentWindow& w = r.experiments[0];
  EXPECT_EQ(w.experiment_id, 1u);
  EXPECT_NEAR(w.start_s, 100.0, 1e-9);
  EXPECT_NEAR(w.end_s, 160.01, 1e-6);  // the last status, past the last relay sample 159.875
  EXPECT_DOUBLE_EQ(w.hysteresis_rad, 10.0 * kDeg);
  EXPECT_DOUBLE_EQ(w.relay_rad, 20.0 * kDeg);
  EXPECT_EQ(w.statuses, 9u);
  ASSERT_EQ(w.half_periods.size(), 6u);  // switches every 7.5 s from 107.5 to 152.5
  EXPECT_DOUBLE_EQ(w.half_periods[0].end_s, 115.0);
  EXPECT_DOUBLE_EQ(w.half_periods[0].duration_s, 7.5);

  // Ticks in trial seconds: 0..350 by 50; the wall clock's 40 s would have read 0..40.
  const std::string heading = slurp(dir.path() / "out" / "heading.svg");
  for (const char* tick : {">0</text>", ">50</text>", ">350</text>"}) {
    EXPECT_NE(heading.find(tick), std::string::npos) << tick;
  }
  EXPECT_EQ(heading.find(">-0</text>"), std::string::npos);
  EXPECT_EQ(heading.find(">-0.0</text>"), std::string::npos);
  // The heading crosses north (unwrapped 343..368 deg): compass labels, 365 reads 5.
  EXPECT_NE(heading.find(">355</text>"), std::string::npos);
  EXPECT_NE(heading.find(">5</text>"), std::string::npos);
  EXPECT_EQ(heading.find(">365</text>"), std::string::npos);

  // Fig. 5: the band at +-x_a and the relay amplitude, dashed; the proposal in the title.
  const std::string exp = slurp(dir.path() / "out" / "experiment_1.svg");
  EXPECT_NE(exp.find("+x_a 10\xC2\xB0"), std::string::npos);
  EXPECT_NE(exp.find(">-x_a<"), std::string::npos);
  EXPECT_NE(exp.find("+x_a* 10.9\xC2\xB0"), std::string::npos);
  EXPECT_NE(exp.find(">+20\xC2\xB0<"), std::string::npos);
  EXPECT_NE(exp.find("proposal 4: I_r 285.5, k_rr 1140, tau* 0.25"), std::string::npos);
  const std::regex band("stroke=\"#555555\" stroke-dasharray=\"6,4\"");
  EXPECT_EQ(
      std::distance(std::sregex_iterator(exp.begin(), exp.end(), band), std::sregex_iterator()), 4);
  // +-x_a in the first panel, +-relay in the second, below it.
  const std::regex level(
      "<line x1=\"80\" y1=\"([0-9.]+)\" x2=\"940\" y2=\"[0-9.]+\" "
      "stroke=\"#555555\" stroke-dasharray=\"6,4\"/>");
  std::vector<double> ys;
  for (auto it = std::sregex_iterator(exp.begin(), exp.end(), level); it != std::sregex_iterator();
       ++it) {
    ys.push_back(std::stod((*it)[1]));
  }
  ASSERT_EQ(ys.size(), 4u);
  EXPECT_GT(ys[1], ys[0]);  // -x_a below +x_a
  EXPECT_GT(ys[2], ys[1]);
  EXPECT_GT(ys[3], ys[2]);

  // Every figure is in the HTML, and every figure is one of its sections.
  const std::string html = slurp(r.html);
  ASSERT_GE(r.figures.size(), 4u);
  for (const ReportFigure& f : r.figures) {
    EXPECT_TRUE(fs::exists(f.file)) << f.file;
    EXPECT_NE(html.find("<img src=\"" + f.file.filename().string() + "\""), std::string::npos)
        << f.file;
  }
  std::size_t imgs = 0;
  for (std::size_t p = html.find("<img "); p != std::string::npos; p = html.find("<img ", p + 1)) {
    ++imgs;
  }
  EXPECT_EQ(imgs, r.figures.size());
  EXPECT_NE(html.find("<h2>Experiments</h2>"), std::string::npos);
  EXPECT_NE(html.find("<h2>Heading hold</h2>"), std::string::npos);
  EXPECT_NE(html.find("<h2>Rudder PSD</h2>"), std::string::npos);
  // Holds: EB from the first compass reading to 100 s, 160-200 (the approval at 199.9 and
  // the gains at 200 cut it); KF 200-300 and, after the step, 300-400.
  ASSERT_EQ(r.hold.size(), 4u);
  EXPECT_DOUBLE_EQ(r.hold[0].start_s, 0.125);
  EXPECT_DOUBLE_EQ(r.hold[0].end_s, 99.875);
  EXPECT_DOUBLE_EQ(r.hold[1].start_s, 160.0);
  EXPECT_DOUBLE_EQ(r.hold[1].end_s, 199.875);
  EXPECT_DOUBLE_EQ(r.hold[2].start_s, 200.0);
  EXPECT_EQ(r.hold[2].estimator, msg::ESTIMATOR_KALMAN);
  EXPECT_DOUBLE_EQ(r.hold[3].start_s, 300.0);
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "hold_EB_02.svg"));
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "hold_KF_01.svg"));
}

TEST(Report, FiveHourRecordingGivesSvgsUnderOneMegabyte) {
  const ts::ScratchDir dir("helmtune-report-long");
  const fs::path file = make_recording(dir.path() / "rec", 5.0 * 3600.0, 1.0, 600.0);
  const TrialReport r = write_trial_report(file, dir.path() / "out");
  EXPECT_DOUBLE_EQ(r.end_s, 5.0 * 3600.0 - 0.125);
  ASSERT_GE(r.figures.size(), 4u);
  for (const ReportFigure& f : r.figures) {
    EXPECT_LT(fs::file_size(f.file), 1'000'000u) << f.file;
  }
  const std::string heading = slurp(dir.path() / "out" / "heading.svg");
  // 144000 samples per series; each polyline run keeps at most 2 points per pixel column.
  // Found by hand: std::regex recurses once per character and overflows the stack on a
  // polyline this long.
  std::size_t polylines = 0;
  for (std::size_t at = heading.find("points=\""); at != std::string::npos;
       at = heading.find("points=\"", at)) {
    at += 8;
    const std::size_t end = heading.find('"', at);
    ASSERT_NE(end, std::string::npos);
    EXPECT_LE(std::count(heading.begin() + static_cast<std::ptrdiff_t>(at),
                         heading.begin() + static_cast<std::ptrdiff_t>(end), ','),
              2 * 860 + 2);
    ++polylines;
    at = end;
  }
  EXPECT_GE(polylines, 2u);
  // Steps every 600 s and the estimator change: 30 EB and KF segments, PSD on both.
  ASSERT_EQ(r.psd.size(), 2u);
  for (const EstimatorPsd& e : r.psd) {
    for (const Segment& s : e.segments) {
      for (const TrialEvent& ev : r.events) {
        EXPECT_FALSE(ev.t_s > s.start_s - 10.0 && ev.t_s <= s.end_s)
            << "segment " << s.start_s << "-" << s.end_s << " next to " << ev.label;
      }
    }
  }
  EXPECT_LT(r.psd[1].upper_band_mean, 0.1 * r.psd[0].upper_band_mean);
}

TEST(Report, NotMcapIsAnErrorAndBadOptionsAreNamed) {
  const ts::ScratchDir dir("helmtune-report-bad");
  const fs::path bad = dir.path() / "bad.mcap";
  std::ofstream(bad) << "not an mcap file";
  EXPECT_THROW(write_trial_report(bad, dir.path() / "out"), mcap::Error);
  ReportOptions o;
  o.welch_samples = 4;
  try {
    write_trial_report(bad, dir.path() / "out", o);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "report: welch_samples must be >= 8, got 4");
  }
}

}  // namespace
}  // namespace helmtune::log
