#include "helmtune/tuning.hpp"

#include <cmath>
#include <stdexcept>

#include "helmtune/angles.hpp"

namespace helmtune {
namespace {

Estimate exact(double v) { return {v, 0.0, v, v}; }

ModelCandidate from_df(ModelMethod method, const Result<IdentifiedParameters>& id) {
  ModelCandidate c;
  c.method = method;
  if (!id.ok()) {
    c.error = id.error();
    return c;
  }
  c.available = true;
  c.inertia = exact(id->inertia);
  c.quadratic_drag = exact(id->quadratic_drag);
  c.linear_drag = exact(0.0);  // the DF models the drag as quadratic only (eq. 3)
  c.bias_torque = exact(id->bias_torque);
  return c;
}

ModelCandidate from_fit(const Result<RefinedFit>& fit) {
  ModelCandidate c;
  c.method = ModelMethod::kRefined;
  if (!fit.ok()) {
    c.error = fit.error();
    return c;
  }
  c.available = true;
  c.intervals = true;
  c.inertia = fit->inertia;
  c.quadratic_drag = fit->quadratic_drag;
  c.linear_drag = fit->linear_drag_included ? fit->linear_drag : exact(0.0);
  c.bias_torque = fit->bias_torque;
  return c;
}

// G_m's step figures stand for both estimators until the loop is simulated.
PredictedStep nominal(const ModelStepResponse& gm) {
  PredictedStep p;
  p.stable = true;
  p.metrics = gm.metrics;
  p.first_max_ratio = 1.0;
  p.rise_ratio = 1.0;
  p.nominal = true;
  p.band.available = true;
  p.band.overshoot_lo = p.band.overshoot_hi = gm.metrics.overshoot;
  p.band.first_max_ratio_lo = p.band.first_max_ratio_hi = 1.0;
  p.band.rise_ratio_lo = p.band.rise_ratio_hi = 1.0;
  return p;
}

// The simulated step, with its band over the candidate's intervals when it has them.
PredictedStep simulated(const StepPrediction& s, const ModelCandidate& c, const HeadingGains& gains,
                        const TuningSetup& setup) {
  PredictedStep p;
  p.stable = s.stable;
  p.metrics = s.metrics;
  p.first_max_ratio = s.first_max_ratio;
  p.rise_ratio = s.rise_ratio;
  p.nominal = false;
  p.warning = s.warning;
  if (!c.intervals) {
    p.band = band_of(s);
    return p;
  }
  const ModelBounds bounds{c.inertia.lower95, c.inertia.upper95, c.quadratic_drag.lower95,
                           c.quadratic_drag.upper95};
  try {
    p.band = predict_step_band(c.model(), bounds, gains, setup.design, s.estimator, *setup.loop, s);
  } catch (const std::invalid_argument& e) {
    p.band = band_of(s);
    p.band.available = false;
    p.band.warning = std::string("no band: ") + e.what();
  }
  return p;
}

PredictedStep predict(const ModelCandidate& c, const HeadingGains& gains, EstimatorKind estimator,
                      const TuningSetup& setup) {
  try {
    return simulated(predict_step(c.model(), gains, setup.design, estimator, *setup.loop), c, gains,
                     setup);
  } catch (const std::invalid_argument& e) {
    PredictedStep p;
    p.warning = std::string("no prediction: ") + e.what();
    p.band.warning = p.warning;
    return p;
  }
}

CandidateDesign design_from(const ModelCandidate& c, const TuningSetup& setup) {
  CandidateDesign d;
  if (!c.available) {
    d.error = c.error;
    return d;
  }
  const YawModel model = c.model();
  std::string loop_error;
  if (setup.loop) {
    const Result<LoopDesign> loop =
        design_for_loop(model, setup.design, *setup.loop, setup.estimator);
    if (loop.ok()) {
      d.available = true;
      d.gains = loop->gains;
      d.design_omega_rps = loop->design_omega_rps;
      d.design_lag_s = loop->design_lag_s;
      d.euler_backward = simulated(loop->eb, c, d.gains, setup);
      d.kalman = simulated(loop->kf, c, d.gains, setup);
      return d;
    }
    loop_error = loop.error();
  }
  // The paper's design, eqs. (8)-(10), (12): without a loop, or when no gains meet G_m there.
  const Result<HeadingGains> gains = design_gains_for_lag(model, setup.design, 0.0);
  if (!gains.ok()) {
    d.error = gains.error();
    return d;
  }
  d.available = true;
  d.gains = *gains;
  d.design_omega_rps = setup.design.omega_rps;
  if (!setup.loop) {
    const ModelStepResponse gm = model_step_response(DesiredModel::bessel3(setup.design.omega_rps));
    d.euler_backward = nominal(gm);
    d.kalman = nominal(gm);
    return d;
  }
  d.euler_backward = predict(c, d.gains, EstimatorKind::kEulerBackward, setup);
  d.kalman = predict(c, d.gains, EstimatorKind::kKalman, setup);
  PredictedStep& target = setup.estimator == EstimatorKind::kKalman ? d.kalman : d.euler_backward;
  target.warning = "gains by eqs. (8)-(10): " + loop_error +
                   (target.warning.empty() ? "" : "; " + target.warning);
  return d;
}

}  // namespace

const char* to_string(ModelMethod method) {
  switch (method) {
    case ModelMethod::kPaperDf:
      return "paper DF";
    case ModelMethod::kCorrectedDf:
      return "corrected DF";
    case ModelMethod::kRefined:
      return "refined";
  }
  return "?";
}

std::string ExperimentTuning::unusable(ModelMethod m) const {
  const CandidateDesign& d = design(m);
  if (d.available) return {};
  return std::string(to_string(m)) + " model unusable: " + d.error;
}

ModelMethod ExperimentTuning::default_method() const {
  if (unusable(ModelMethod::kRefined).empty() && !fit_poor) return ModelMethod::kRefined;
  if (unusable(ModelMethod::kCorrectedDf).empty()) return ModelMethod::kCorrectedDf;
  return ModelMethod::kPaperDf;
}

ExperimentTuning tune_experiment(std::uint32_t experiment_id,
                                 const OscillationMeasurement& measurement,
                                 const ExperimentRecord& record, const TuningSetup& setup) {
  ExperimentTuning t;
  t.experiment_id = experiment_id;
  t.measurement = measurement;
  const double period = measurement.time_high_s + measurement.time_low_s;
  t.omega_rps = period > 0.0 ? 2.0 * kPi / period : 0.0;
  const IdentificationReport r = identify_experiment(measurement, record, setup.fit);
  t.candidates[0] = from_df(ModelMethod::kPaperDf, r.paper);
  t.candidates[1] =
      from_df(ModelMethod::kCorrectedDf,
              r.corrected.ok() ? Result<IdentifiedParameters>(r.corrected->parameters)
                               : Result<IdentifiedParameters>(Error{r.corrected.error()}));
  t.candidates[2] = from_fit(r.refined);
  if (r.refined.ok()) {
    t.quality = r.refined->quality;
    t.fit_poor = r.refined->poor;
    t.linear_drag_included = r.refined->linear_drag_included;
    t.fit_iterations = r.refined->iterations;
    t.fit_warning = r.refined->warning;
  }
  for (int i = 0; i < kModelMethods; ++i) {
    if (setup.designs) {
      t.designs[i] = design_from(t.candidates[i], setup);
    } else {
      t.designs[i].error = "not designed";
    }
  }
  return t;
}

}  // namespace helmtune
