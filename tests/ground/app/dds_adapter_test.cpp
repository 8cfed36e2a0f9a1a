// The ground station's DDS adapter: a proposal's estimates, fit and predictions reach the
// view-model field by field, and a model choice goes out with its method.
#include "dds_adapter.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "helmtune/describe/describe.hpp"

namespace helmtune::ground {
namespace {

msg::ParameterEstimate estimate(double value, double std_error, double lower, double upper) {
  msg::ParameterEstimate e;
  e.value(value);
  e.std_error(std_error);
  e.lower95(lower);
  e.upper95(upper);
  return e;
}

TEST(GroundAdapter, ProposalCarriesTheThreeEstimatesFitAndPredictions) {
  msg::GainsProposal m;
  m.proposal_id(4);
  m.experiment_id(2);
  m.method(msg::METHOD_CORRECTED_DF);
  m.state(msg::PROPOSAL_PENDING);
  msg::ModelEstimate paper;
  paper.available(true);
  paper.inertia(estimate(345.4, 0.0, 345.4, 345.4));
  paper.designable(false);
  paper.reason("k_rr below the margin");
  m.paper_df(paper);
  msg::ModelEstimate corrected;
  corrected.available(true);
  corrected.quadratic_drag(estimate(1120.7, 0.0, 1120.7, 1120.7));
  corrected.designable(true);
  msg::GainsSet g;
  g.k_i(17.4);
  g.k_p(95.2);
  g.k_d(205.1);
  corrected.gains(g);
  m.corrected_df(corrected);
  msg::ModelEstimate refined;
  refined.available(true);
  refined.has_intervals(true);
  refined.inertia(estimate(285.51, 2.4, 281.2, 290.7));
  refined.linear_drag(estimate(3.1, 1.2, 0.7, 5.5));
  refined.bias_torque(estimate(1.0996, 0.025, 1.049, 1.151));
  m.refined(refined);
  msg::FitQuality fit;
  fit.samples(1200);
  fit.nrmse(0.0612);
  fit.residuals_white(true);
  fit.effective_samples(812.4);
  fit.linear_drag_included(true);
  fit.poor(true);
  fit.iterations(9);
  fit.warning("coloured");
  m.fit(fit);
  msg::StepPrediction kf;
  kf.stable(true);
  kf.nominal(true);
  kf.overshoot(0.0075);
  kf.first_max_s(14.7);
  kf.settling_s(20.1);
  kf.first_max_ratio(1.0);
  m.predicted_kf(kf);
  msg::StepPrediction eb;
  eb.stable(false);
  eb.warning("diverges");
  m.predicted_eb(eb);

  const Proposal p = from_msg(m);
  EXPECT_EQ(p.proposal_id, 4U);
  EXPECT_EQ(p.method, ModelMethod::kCorrectedDf);
  const ModelEstimate& a = p.estimate(ModelMethod::kPaperDf);
  EXPECT_TRUE(a.available);
  EXPECT_FALSE(a.designable);
  EXPECT_EQ(a.reason, "k_rr below the margin");
  EXPECT_DOUBLE_EQ(a.inertia.value, 345.4);
  const ModelEstimate& c = p.estimate(ModelMethod::kCorrectedDf);
  EXPECT_TRUE(c.designable);
  EXPECT_DOUBLE_EQ(c.quadratic_drag.value, 1120.7);
  EXPECT_DOUBLE_EQ(c.gains.k_i, 17.4);
  EXPECT_DOUBLE_EQ(c.gains.k_p, 95.2);
  EXPECT_DOUBLE_EQ(c.gains.k_d, 205.1);
  const ModelEstimate& r = p.estimate(ModelMethod::kRefined);
  EXPECT_TRUE(r.has_intervals);
  EXPECT_DOUBLE_EQ(r.inertia.value, 285.51);
  EXPECT_DOUBLE_EQ(r.inertia.std_error, 2.4);
  EXPECT_DOUBLE_EQ(r.inertia.lower95, 281.2);
  EXPECT_DOUBLE_EQ(r.inertia.upper95, 290.7);
  EXPECT_DOUBLE_EQ(r.linear_drag.upper95, 5.5);
  EXPECT_DOUBLE_EQ(r.bias_torque.lower95, 1.049);
  EXPECT_EQ(p.fit.samples, 1200U);
  EXPECT_DOUBLE_EQ(p.fit.nrmse, 0.0612);
  EXPECT_TRUE(p.fit.residuals_white);
  EXPECT_DOUBLE_EQ(p.fit.effective_samples, 812.4);
  EXPECT_TRUE(p.fit.linear_drag_included);
  EXPECT_TRUE(p.fit.poor);
  EXPECT_EQ(p.fit.iterations, 9U);
  EXPECT_EQ(p.fit.warning, "coloured");
  EXPECT_TRUE(p.predicted_kf.stable);
  EXPECT_TRUE(p.predicted_kf.nominal);
  EXPECT_DOUBLE_EQ(p.predicted_kf.overshoot, 0.0075);
  EXPECT_DOUBLE_EQ(p.predicted_kf.first_max_s, 14.7);
  EXPECT_DOUBLE_EQ(p.predicted_kf.settling_s, 20.1);
  EXPECT_DOUBLE_EQ(p.predicted_kf.first_max_ratio, 1.0);
  EXPECT_FALSE(p.predicted_eb.stable);
  EXPECT_EQ(p.predicted_eb.warning, "diverges");
}

// Every IDL enumerator, by its number, reaches the station's value of the same meaning; one
// past the last reaches the documented fallback.
template <typename E, typename Core>
void expect_maps(const std::vector<Core>& in_idl_order, Core unknown) {
  ASSERT_EQ(in_idl_order.size(), describe::enumerator_count<E>()) << describe::EnumNames<E>::kType;
  for (std::uint32_t i = 0; i < in_idl_order.size(); ++i) {
    EXPECT_EQ(from_msg(static_cast<E>(i)), in_idl_order[i]) << describe::name(static_cast<E>(i));
  }
  EXPECT_EQ(from_msg(static_cast<E>(in_idl_order.size())), unknown)
      << describe::EnumNames<E>::kType << " unknown";
}

TEST(GroundAdapter, EveryEnumeratorMapsToTheStationsValueAndUnknownOnesToTheSafeOne) {
  expect_maps<msg::Mode>(
      {Mode::kIdle, Mode::kManual, Mode::kHeadingHold, Mode::kSelfOscillation, Mode::kFailsafe},
      Mode::kFailsafe);
  expect_maps<msg::RelayState>({RelayState::kOff, RelayState::kHigh, RelayState::kLow},
                               RelayState::kOff);
  expect_maps<msg::Estimator>({Estimator::kEulerBackward, Estimator::kKalman}, Estimator::kKalman);
  expect_maps<msg::IdentificationPhase>({Phase::kNotStarted, Phase::kCollecting, Phase::kConverged,
                                         Phase::kIdentified, Phase::kFailed, Phase::kAborted},
                                        Phase::kFailed);
  expect_maps<msg::ProposalState>(
      {ProposalState::kPending, ProposalState::kApproved, ProposalState::kRejected,
       ProposalState::kSuperseded, ProposalState::kApproving},
      ProposalState::kSuperseded);
  expect_maps<msg::CommandResult>({AckResult::kAccepted, AckResult::kRejected, AckResult::kExpired},
                                  AckResult::kRejected);
  expect_maps<msg::EventSeverity>({EventLevel::kInfo, EventLevel::kWarning, EventLevel::kError},
                                  EventLevel::kError);
  expect_maps<msg::CommandKind>(
      {CommandKind::kSetHeading, CommandKind::kStartExperiment, CommandKind::kAbort,
       CommandKind::kApprove, CommandKind::kReject, CommandKind::kSetEstimator,
       CommandKind::kManualRudder, CommandKind::kIdle, CommandKind::kChooseModel,
       CommandKind::kRevert, CommandKind::kValidateStep},
      CommandKind::kIdle);
  // The station's own names of modes and commands are the IDL's labels.
  for (std::uint32_t i = 0; i < describe::enumerator_count<msg::Mode>(); ++i) {
    EXPECT_EQ(std::string(to_string(from_msg(static_cast<msg::Mode>(i)))),
              describe::label(static_cast<msg::Mode>(i)));
  }
  for (std::uint32_t i = 0; i < describe::enumerator_count<msg::CommandKind>(); ++i) {
    const auto kind = static_cast<msg::CommandKind>(i);
    EXPECT_EQ(std::string(to_string(from_msg(kind))), describe::label(kind));
    EXPECT_EQ(to_msg(from_msg(kind)), kind);
  }
  EXPECT_EQ(to_msg(Estimator::kKalman), msg::ESTIMATOR_KALMAN);
}

TEST(GroundAdapter, ModelMethodsMapBothWays) {
  for (ModelMethod m : {ModelMethod::kPaperDf, ModelMethod::kCorrectedDf, ModelMethod::kRefined}) {
    EXPECT_EQ(from_msg(to_msg(m)), m);
  }
  EXPECT_EQ(to_msg(ModelMethod::kCorrectedDf), msg::METHOD_CORRECTED_DF);
  EXPECT_EQ(from_msg(static_cast<msg::ModelMethod>(17)), ModelMethod::kPaperDf);
}

TEST(GroundAdapter, ChooseModelCommandCarriesTheMethodAndProposal) {
  CommandOut c;
  c.vehicle_id = "usv1";
  c.command_id = 5;
  c.kind = CommandKind::kChooseModel;
  c.proposal_id = 3;
  c.model_method = ModelMethod::kCorrectedDf;
  const msg::Command m = to_msg(c, "station", 99, 123);
  EXPECT_EQ(m.kind(), msg::CMD_CHOOSE_MODEL);
  EXPECT_EQ(m.proposal_id(), 3U);
  EXPECT_EQ(m.model_method(), msg::METHOD_CORRECTED_DF);
  EXPECT_EQ(m.command_id(), 5U);
  EXPECT_EQ(m.sender(), "station");
  EXPECT_EQ(m.session(), 99U);
}

TEST(GroundAdapter, LimitsCarryEveryField) {
  msg::AgentLimits m;
  m.vehicle_id("charlie");
  m.rudder_max_rad(0.61);
  m.safety_band_rad(1.05);
  m.relay_default_rad(0.44);
  m.relay_min_rad(0.0);
  m.relay_max_rad(0.61);
  m.hysteresis_default_rad(0.17);
  m.hysteresis_min_rad(0.026);
  m.hysteresis_max_rad(1.05);
  m.half_periods_default(5);
  m.half_periods_min(2);
  m.half_periods_max(50);
  m.time_limit_default_s(300.0);
  m.time_limit_min_s(30.0);
  m.time_limit_max_s(3600.0);
  m.validation_step_rad(0.52);
  m.ground_link_timeout_s(10.0);
  m.manual_link_loss("heading_hold");
  m.heading_hold_link_loss("continue");
  m.control_rate_hz(8.0);
  m.compass_stale_s(2.0);
  m.command_max_age_s(3.0);
  m.telemetry_rate_hz(2.0);
  const AgentLimits l = from_msg(m);
  EXPECT_EQ(l.rudder_max_rad, 0.61);
  EXPECT_EQ(l.safety_band_rad, 1.05);
  EXPECT_EQ(l.relay_default_rad, 0.44);
  EXPECT_EQ(l.relay_min_rad, 0.0);
  EXPECT_EQ(l.relay_max_rad, 0.61);
  EXPECT_EQ(l.hysteresis_default_rad, 0.17);
  EXPECT_EQ(l.hysteresis_min_rad, 0.026);
  EXPECT_EQ(l.hysteresis_max_rad, 1.05);
  EXPECT_EQ(l.half_periods_default, 5U);
  EXPECT_EQ(l.half_periods_min, 2U);
  EXPECT_EQ(l.half_periods_max, 50U);
  EXPECT_EQ(l.time_limit_default_s, 300.0);
  EXPECT_EQ(l.time_limit_min_s, 30.0);
  EXPECT_EQ(l.time_limit_max_s, 3600.0);
  EXPECT_EQ(l.validation_step_rad, 0.52);
  EXPECT_EQ(l.ground_link_timeout_s, 10.0);
  EXPECT_EQ(l.manual_link_loss, "heading_hold");
  EXPECT_EQ(l.heading_hold_link_loss, "continue");
  EXPECT_EQ(l.control_rate_hz, 8.0);
  EXPECT_EQ(l.compass_stale_s, 2.0);
  EXPECT_EQ(l.command_max_age_s, 3.0);
  EXPECT_EQ(l.telemetry_rate_hz, 2.0);
}

}  // namespace
}  // namespace helmtune::ground
