// `helmtune-log report`: the trial as the paper shows it. The overview (heading unwrapped,
// rudder, events), one zoom per relay experiment (Fig. 5), heading error and rudder per
// steady heading-hold segment on EB and on KF (Figs. 6-7) and the rudder PSD of both
// estimators over comparable segments (Fig. 8), as SVGs and an index.html. All on the trial's
// clock (loop_time_s). Part of helmtune_log_core; write_report() in log_core.hpp wraps it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "report_math.hpp"

namespace helmtune::log {

struct ReportOptions {
  double psd_settle_s = 10.0;         // Fig. 8 leaves this much out after every event
  double psd_min_length_s = 32.0;     // and takes segments at least this long
  int welch_samples = 128;            // Welch window (16 s at 8 Hz)
  double hold_min_length_s = 10.0;    // shortest heading-hold segment given a figure
  int hold_max_figures = 50;          // per estimator; the longest are kept
  double experiment_margin_s = 10.0;  // shown before and after an experiment
};

struct ReportFigure {
  std::filesystem::path file;
  std::string section;  // "Overview", "Experiments", "Heading hold", "Rudder PSD"
  std::string caption;
};

struct ExperimentWindow {
  std::uint32_t experiment_id = 0;
  double start_s = 0.0;  // the relay in the loop (trial time)
  double end_s = 0.0;
  double hysteresis_rad = 0.0;  // x_a, of the telemetry
  double relay_rad = 0.0;       // relay amplitude
  std::size_t statuses = 0;     // IdentificationStatus messages in it
  std::vector<HalfPeriod> half_periods;
};

struct TrialReport {
  double start_s = 0.0;  // trial time of the first and last telemetry sample
  double end_s = 0.0;
  std::vector<TrialEvent> events;
  std::vector<ExperimentWindow> experiments;
  std::vector<Segment> hold;      // with a figure each
  std::vector<EstimatorPsd> psd;  // EB first
  std::vector<ReportFigure> figures;
  std::filesystem::path html;
  std::vector<std::string> warnings;
};

// Reads the recording and writes the figures and index.html in `dir` (created if missing).
// Throws mcap::Error for a file that is not MCAP, std::invalid_argument for bad options and
// std::runtime_error when a file cannot be written.
TrialReport write_trial_report(const std::filesystem::path& path, const std::filesystem::path& dir,
                               const ReportOptions& options = {});

}  // namespace helmtune::log
