// The validation step after an approval: a heading step on the new gains, measured from the
// compass as the boat sails it, judged against the proposal's predicted step (prediction.hpp)
// and its band over the model's 95 % intervals. The band says where the noise-free loop
// lands if the plant is anywhere in the intervals; a single step in waves scatters beyond
// it, so each figure is given a tolerance measured on the shipped plant
// (docs/identification.md). Pure: the caller feeds the samples and says when time is up.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "helmtune/analysis.hpp"
#include "helmtune/compass.hpp"
#include "helmtune/tuning.hpp"

namespace helmtune {

struct ValidationTolerance {
  double overshoot = 0.04;        // added above the band [fraction of the step]
  double first_max_ratio = 0.35;  // added to both sides of the band [ratio to G_m's]
  double rise_ratio = 0.15;       // added to both sides of the band [ratio to G_m's]
  double smoothing_s = 2.0;       // centred moving average of the compass headings

  void validate() const;  // throws std::invalid_argument naming the field
};

struct ValidationFigure {
  double measured = 0.0;
  double predicted = 0.0;
  double lo = 0.0, hi = 0.0;  // the band with its tolerance
  bool inside = false;
};

struct StepValidationResult {
  bool measured = false;  // false: too few samples or no step seen; see `error`
  std::string error;
  StepMetrics metrics;         // of the smoothed compass heading, from the step command
  ValidationFigure overshoot;  // fraction of the step
  ValidationFigure first_max_ratio, rise_ratio;  // to G_m's
  bool inside = false;  // overshoot and rise inside (the first maximum is reported)
  std::string summary;  // one line for the operator
};

struct ValidationSetup {
  double start_s = 0.0;          // loop time the reference stepped
  double from_rad = 0.0;         // the reference before the step
  double step_rad = 0.0;         // signed
  double duration_s = 60.0;      // measured after the step
  double compass_delay_s = 0.0;  // a sample stamped t measured the heading at t - delay
  double compass_rate_hz = 2.0;
  double gm_first_maximum_s = 0.0, gm_rise_time_s = 0.0;  // G_m's
  PredictedStep predicted;                                // with the estimator in use
  ValidationTolerance tolerance;

  void validate() const;  // throws std::invalid_argument naming the field
};

// Collects the compass samples of one validation step and judges them.
class ValidationStep {
 public:
  explicit ValidationStep(const ValidationSetup& setup);  // validates it

  // A sample as delivered; repeats (same seq) and samples from before the smoothing window
  // are ignored. No allocation within the capacity reserved for the step's duration.
  void add(const CompassSample& sample);
  bool due(double now_s) const { return now_s >= setup_.start_s + setup_.duration_s; }
  double elapsed_s(double now_s) const { return now_s - setup_.start_s; }
  const ValidationSetup& setup() const { return setup_; }
  std::size_t samples() const { return t_s_.size(); }
  StepValidationResult judge() const;

 private:
  ValidationSetup setup_;
  std::vector<double> t_s_, y_rad_;  // measurement time from the step; heading from `from`
  std::uint64_t last_seq_ = 0;
};

}  // namespace helmtune
