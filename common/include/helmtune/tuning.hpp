// From a converged experiment to what the operator decides on: the three estimates of the
// yaw model (the paper's describing function, eqs. 2-4 and 14; the DF corrected for the
// applied torque and the compass delay; the refined output-error fit with 95 % intervals,
// refined_identification.hpp), and gains designed from each (eqs. 8-10, 12) with their
// predicted step. The refined fit takes milliseconds to a few hundred: run this off the
// control loop. Pure: no clock, no threads.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "helmtune/analysis.hpp"
#include "helmtune/design.hpp"
#include "helmtune/experiment_record.hpp"
#include "helmtune/identification.hpp"
#include "helmtune/prediction.hpp"
#include "helmtune/refined_identification.hpp"

namespace helmtune {

enum class ModelMethod { kPaperDf = 0, kCorrectedDf = 1, kRefined = 2 };
inline constexpr int kModelMethods = 3;
const char* to_string(ModelMethod method);  // "paper DF", "corrected DF", "refined"

// One estimate of the model. Without intervals (the DF estimates) each Estimate's bounds
// equal its value and its standard error is 0.
struct ModelCandidate {
  ModelMethod method = ModelMethod::kPaperDf;
  bool available = false;
  std::string error;  // why not, when unavailable
  Estimate inertia, quadratic_drag, linear_drag, bias_torque;
  bool intervals = false;

  YawModel model() const {
    return {inertia.value, quadratic_drag.value, linear_drag.value, bias_torque.value};
  }
};

// The predicted 30 deg step of the closed loop with one estimator (prediction.hpp), or G_m's
// own figures when no loop was given to simulate (nominal).
// `band`: the figures over the model's 95 % intervals (prediction.hpp), what a validation
// step is judged against.
struct PredictedStep {
  bool stable = false;
  StepMetrics metrics;
  double first_max_ratio = 0.0;  // first-max time / G_m's
  double rise_ratio = 0.0;       // 10-90 % rise time / G_m's
  bool nominal = true;           // G_m's figures, not a simulation of the loop
  std::string warning;
  StepBand band;
};

// Gains designed from one candidate.
struct CandidateDesign {
  bool available = false;
  std::string error;
  HeadingGains gains;
  double design_omega_rps = 0.0;  // the Bessel frequency eqs. (8)-(10) used
  double design_lag_s = 0.0;      // the plant lag designed for (design_for_loop)
  PredictedStep euler_backward, kalman;
  const PredictedStep& predicted(EstimatorKind e) const {
    return e == EstimatorKind::kKalman ? kalman : euler_backward;
  }
};

struct TuningSetup {
  DesignOptions design;
  FitOptions fit;
  bool designs = true;  // false: identify only (e.g. a look at a running experiment)
  // The loop as it runs on the boat. Given: gains by design_for_loop() for `estimator` (the
  // paper's design when that fails, said in the warning) and both estimators' steps
  // predicted by predict_step(). Not given: the paper's design and G_m's figures.
  std::optional<LoopSetup> loop;
  EstimatorKind estimator = EstimatorKind::kKalman;
};

struct ExperimentTuning {
  std::uint32_t experiment_id = 0;
  OscillationMeasurement measurement;
  double omega_rps = 0.0;  // 2 pi / T of the oscillation
  std::array<ModelCandidate, kModelMethods> candidates;
  std::array<CandidateDesign, kModelMethods> designs;
  // The refined fit's quality; meaningful when candidates[kRefined] is available.
  FitQuality quality;
  bool fit_poor = false;
  bool linear_drag_included = false;
  int fit_iterations = 0;
  std::string fit_warning;

  const ModelCandidate& candidate(ModelMethod m) const { return candidates[static_cast<int>(m)]; }
  const CandidateDesign& design(ModelMethod m) const { return designs[static_cast<int>(m)]; }
  // Refined when its fit passes and gains came from it, else the corrected DF, else the
  // paper's; the paper's also when nothing designed (its design then says why).
  ModelMethod default_method() const;
  // Empty when gains can be proposed from `m`, else why not.
  std::string unusable(ModelMethod m) const;
};

// Identifies the experiment three ways and designs gains from each estimate.
ExperimentTuning tune_experiment(std::uint32_t experiment_id,
                                 const OscillationMeasurement& measurement,
                                 const ExperimentRecord& record, const TuningSetup& setup);

}  // namespace helmtune
