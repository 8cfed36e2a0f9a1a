// Known answers from the paper: Table 1 and the Bessel model of Section 4 (docs/paper-notes.md).
#include <gtest/gtest.h>

#include <cmath>

#include "helmtune/angles.hpp"
#include "helmtune/design.hpp"
#include "helmtune/identification.hpp"

namespace helmtune {
namespace {

struct Table1Row {
  double c_deg_v, xa_star_deg, xm_deg, period_s, bias_percent;
  double inertia, linear_drag, quadratic_drag;
};

// C in the paper's units (rudder degrees x n^2 volts), x_a*, X_m in degrees, T in seconds.
constexpr Table1Row kTable1[] = {
    {720.0, 5.70, 10.18, 11.83, 19.24, 264.24, 95.032, 1186.329},
    {720.0, 10.94, 14.65, 15.83, 20.38, 264.0, 117.69, 1365.77},
    {900.0, 6.58, 11.56, 11.55, 13.85, 275.44, 103.59, 1111.54},
    {900.0, 11.32, 16.3, 14.93, 6.87, 285.51, 115.93, 1140.4},
};

// SI at the edge: torque [V rad] = C [V deg] in radians; angles in radians. I_r, k_r and k_rr
// then have the same numbers as the table (docs/paper-notes.md: k_rr uses X_m in radians).
OscillationMeasurement from_table(const Table1Row& row, double time_high_fraction = 0.5) {
  OscillationMeasurement m;
  m.relay_torque = deg_to_rad(row.c_deg_v);
  m.hysteresis_rad = deg_to_rad(row.xa_star_deg);
  m.amplitude_rad = deg_to_rad(row.xm_deg);
  m.time_high_s = time_high_fraction * row.period_s;
  m.time_low_s = (1.0 - time_high_fraction) * row.period_s;
  return m;
}

TEST(IdentificationTable1, ReproducesInertiaAndDragsWithinHalfAPercent) {
  for (const Table1Row& row : kTable1) {
    SCOPED_TRACE(row.xm_deg);
    const Result<IdentifiedParameters> id = identify(from_table(row));
    ASSERT_TRUE(id.ok()) << id.error();
    EXPECT_NEAR(id->inertia / row.inertia, 1.0, 0.005);
    EXPECT_NEAR(id->linear_drag / row.linear_drag, 1.0, 0.005);
    EXPECT_NEAR(id->quadratic_drag / row.quadratic_drag, 1.0, 0.005);
    EXPECT_NEAR(id->omega_rps, 2.0 * kPi / row.period_s, 1e-12);
  }
}

TEST(IdentificationTable1, Row4MatchesTheHandCheckedValues) {
  const Result<IdentifiedParameters> id = identify(from_table(kTable1[3]));
  ASSERT_TRUE(id.ok());
  EXPECT_NEAR(id->inertia, 285.6, 0.1);
  EXPECT_NEAR(id->linear_drag, 116.0, 0.1);
  EXPECT_NEAR(id->quadratic_drag, 1141.6, 0.2);
}

TEST(IdentificationTable1, NominalHysteresisMissesTheTable) {
  // docs/paper-notes.md: x_a* matters; the nominal x_a = 10 deg misses row 4 by several percent.
  OscillationMeasurement m = from_table(kTable1[3]);
  m.hysteresis_rad = deg_to_rad(10.0);
  const Result<IdentifiedParameters> id = identify(m);
  ASSERT_TRUE(id.ok());
  EXPECT_GT(std::abs(id->quadratic_drag / kTable1[3].quadratic_drag - 1.0), 0.05);
}

TEST(IdentificationBias, EquationFourGivesTheTableColumnBackFromTheHalfPeriods) {
  // Table 1 gives tau*/C but not T_H, T_L; the half-periods that eq. (4) turns into that
  // column (with the relay at -C the longer one, as for a negative disturbance here) give
  // the column back.
  for (const Table1Row& row : kTable1) {
    const double ratio = row.bias_percent / 100.0;
    const Result<IdentifiedParameters> id = identify(from_table(row, 0.5 * (1.0 + ratio)));
    ASSERT_TRUE(id.ok());
    EXPECT_NEAR(-id->bias_torque_eq4 / deg_to_rad(row.c_deg_v), ratio, 1e-12);
    EXPECT_DOUBLE_EQ(id->bias_torque, id->bias_torque_eq4);  // <r|r|> = 0 given
  }
}

TEST(IdentificationBias, DragBalanceAddsKrrTimesMeanRateSquared) {
  OscillationMeasurement m = from_table(kTable1[3]);
  m.mean_rate_sq = 1e-4;
  const Result<IdentifiedParameters> id = identify(m);
  ASSERT_TRUE(id.ok());
  EXPECT_NEAR(id->bias_torque - id->bias_torque_eq4, id->quadratic_drag * 1e-4, 1e-12);
}

TEST(IdentificationOffset, OffsetAveragesTheSquareRootTerm) {
  OscillationMeasurement m = from_table(kTable1[3]);
  const double xa = m.hysteresis_rad, xm = m.amplitude_rad, x0 = deg_to_rad(2.0);
  m.offset_rad = x0;
  const Result<IdentifiedParameters> id = identify(m);
  ASSERT_TRUE(id.ok());
  const double root = 0.5 * (std::sqrt(1 - std::pow((xa + x0) / xm, 2)) +
                             std::sqrt(1 - std::pow((xa - x0) / xm, 2)));
  const double w = 2.0 * kPi / kTable1[3].period_s;
  EXPECT_NEAR(id->inertia, 4.0 * m.relay_torque / (kPi * xm) * root / (w * w), 1e-9);
  // Q (so k_rr) does not depend on the offset.
  const Result<IdentifiedParameters> symmetric = identify(from_table(kTable1[3]));
  EXPECT_NEAR(id->quadratic_drag, symmetric->quadratic_drag, 1e-9);
  EXPECT_LT(id->inertia, symmetric->inertia);
}

TEST(IdentificationErrors, HysteresisAtOrAboveAmplitudeIsAClearError) {
  OscillationMeasurement m = from_table(kTable1[3]);
  m.hysteresis_rad = m.amplitude_rad;
  Result<IdentifiedParameters> id = identify(m);
  ASSERT_FALSE(id.ok());
  EXPECT_NE(id.error().find("x_a*"), std::string::npos) << id.error();
  m.hysteresis_rad = 1.2 * m.amplitude_rad;
  EXPECT_FALSE(identify(m).ok());
  m = from_table(kTable1[3]);
  m.offset_rad = deg_to_rad(5.0);  // 11.32 + 5 > 16.3
  EXPECT_FALSE(identify(m).ok());
}

TEST(IdentificationErrors, InconsistentDataNeverYieldNaN) {
  const OscillationMeasurement good = from_table(kTable1[3]);
  auto broken = [&](auto mutate) {
    OscillationMeasurement m = good;
    mutate(m);
    return identify(m);
  };
  EXPECT_FALSE(broken([](auto& m) { m.amplitude_rad = NAN; }).ok());
  EXPECT_FALSE(broken([](auto& m) { m.amplitude_rad = 0.0; }).ok());
  EXPECT_FALSE(broken([](auto& m) { m.hysteresis_rad = -0.1; }).ok());
  EXPECT_FALSE(broken([](auto& m) { m.relay_torque = 0.0; }).ok());
  EXPECT_FALSE(broken([](auto& m) { m.time_high_s = 0.0; }).ok());
  EXPECT_FALSE(broken([](auto& m) { m.time_low_s = INFINITY; }).ok());
  const Result<IdentifiedParameters> bad = broken([](auto& m) { m.time_high_s = -1.0; });
  EXPECT_NE(bad.error().find("T_H"), std::string::npos);
}

// predict_oscillation() solves the same harmonic balance for X_m and omega: with no delay it
// gives back the oscillation that identify() turned into the model.
TEST(PredictOscillation, InvertsIdentifyOnTable1) {
  for (const Table1Row& row : kTable1) {
    SCOPED_TRACE(row.xm_deg);
    const OscillationMeasurement m = from_table(row);
    const Result<IdentifiedParameters> id = identify(m);
    ASSERT_TRUE(id.ok());
    const Result<PredictedOscillation> quadratic =
        predict_oscillation(id->model(), m.relay_torque, m.hysteresis_rad);
    ASSERT_TRUE(quadratic.ok()) << quadratic.error();
    EXPECT_NEAR(quadratic->amplitude_rad, m.amplitude_rad, 1e-9);
    EXPECT_NEAR(quadratic->period_s, row.period_s, 1e-8);
    EXPECT_NEAR(quadratic->half_period_s, 0.5 * row.period_s, 1e-8);
    // The linear model of eq. (14) at the same point.
    const YawModel linear{id->inertia, 0.0, id->linear_drag, 0.0};
    const Result<PredictedOscillation> lin =
        predict_oscillation(linear, m.relay_torque, m.hysteresis_rad);
    ASSERT_TRUE(lin.ok()) << lin.error();
    EXPECT_NEAR(lin->amplitude_rad, m.amplitude_rad, 1e-9);
    EXPECT_NEAR(lin->period_s, row.period_s, 1e-8);
  }
}

TEST(PredictOscillation, QuadraticDragAmplitudeDependsOnInertiaOverDragOnly) {
  // Without delay and linear drag the phase balance alone fixes X_m:
  // (x_a / X_m)^2 3 pi I_r / (8 k_rr x_a) = sqrt(1 - (x_a / X_m)^2); C only sets omega.
  const double xa = deg_to_rad(10.0);
  const Result<PredictedOscillation> a = predict_oscillation({200.0, 800.0, 0.0, 0.0}, 15.7, xa);
  const Result<PredictedOscillation> b = predict_oscillation({400.0, 1600.0, 0.0, 0.0}, 3.0, xa);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NEAR(a->amplitude_rad, b->amplitude_rad, 1e-9);
  const double u = xa / a->amplitude_rad;
  EXPECT_NEAR(u * u * 3.0 * kPi * 200.0 / (8.0 * 800.0 * xa), std::sqrt(1.0 - u * u), 1e-9);
  EXPECT_NEAR(rad_to_deg(a->amplitude_rad), 15.03, 0.01);
  // omega^2 = P / I_r, P proportional to C.
  EXPECT_NEAR(a->omega_rps / b->omega_rps, std::sqrt(15.7 / 3.0 * 400.0 / 200.0), 1e-9);
}

TEST(PredictOscillation, DelayWidensAndSlowsTheOscillation) {
  const YawModel charlie{285.51, 1140.4, 0.0, 0.0};
  const double c = 36.0 * deg_to_rad(25.0), xa = deg_to_rad(10.0);
  const Result<PredictedOscillation> none = predict_oscillation(charlie, c, xa, 0.0);
  const Result<PredictedOscillation> lag = predict_oscillation(charlie, c, xa, 0.875);
  ASSERT_TRUE(none.ok() && lag.ok());
  EXPECT_NEAR(rad_to_deg(none->amplitude_rad), 15.04, 0.01);
  EXPECT_NEAR(none->period_s, 14.07, 0.01);
  EXPECT_NEAR(rad_to_deg(lag->amplitude_rad), 19.54, 0.01);
  EXPECT_NEAR(lag->period_s, 17.14, 0.01);
  // The phase balance holds with the delay: asin(x_a / X) + omega delay = atan(D / (I omega)).
  const double w = lag->omega_rps, x = lag->amplitude_rad;
  const double d = 8.0 * 1140.4 * x * w / (3.0 * kPi);
  EXPECT_NEAR(std::asin(xa / x) + w * 0.875, std::atan(d / (285.51 * w)), 1e-9);
  EXPECT_NEAR(4.0 * c / (kPi * x), w * std::hypot(285.51 * w, d), 1e-9);
}

TEST(PredictOscillation, BadInputAndNoOscillationAreClearErrors) {
  const YawModel m{200.0, 800.0, 0.0, 0.0};
  Result<PredictedOscillation> p = predict_oscillation(m, 0.0, 0.17);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().find("relay torque must be finite and > 0, got 0"), std::string::npos)
      << p.error();
  EXPECT_NE(predict_oscillation(m, 15.7, NAN).error().find("hysteresis"), std::string::npos);
  EXPECT_NE(predict_oscillation(m, 15.7, 0.17, -1.0).error().find("delay"), std::string::npos);
  EXPECT_NE(predict_oscillation({-1.0, 800.0, 0.0, 0.0}, 15.7, 0.17).error().find("inertia"),
            std::string::npos);
  // No drag: the relay and a double integrator have no steady oscillation.
  p = predict_oscillation({200.0, 0.0, 0.0, 0.0}, 15.7, 0.17);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().find("no steady oscillation"), std::string::npos) << p.error();
}

TEST(DesignBessel, ModelFor045HasThePapersStepFigures) {
  const DesiredModel m = DesiredModel::bessel3(0.45);
  EXPECT_NEAR(m.a3, 1.0 / std::pow(0.45, 3), 1e-12);
  EXPECT_NEAR(m.a2, 2.4329 / std::pow(0.45, 2), 1e-12);
  EXPECT_NEAR(m.a1, 2.4662 / 0.45, 1e-12);
  const ModelStepResponse r = model_step_response(m, 80.0, 0.005);
  EXPECT_NEAR(r.metrics.first_maximum_s, 14.7, 0.3);
  EXPECT_NEAR(r.metrics.overshoot, 0.0075, 0.001);
  EXPECT_NEAR(r.y.back(), 1.0, 1e-3);
}

TEST(DesignBessel, DelayNormalisedBesselIsNotThePapers) {
  // docs/paper-notes.md: a1 = 1/w would peak at about 6 s.
  const double w = 0.45;
  const DesiredModel m{1.0 / w, 0.4 / (w * w), 1.0 / 15.0 / (w * w * w)};
  EXPECT_LT(model_step_response(m).metrics.first_maximum_s, 8.0);
}

TEST(DesignGains, EquationsEightToTenFromRow4) {
  IdentifiedParameters id;
  id.inertia = 285.51;
  id.quadratic_drag = 1140.4;
  id.bias_torque = 0.5;
  const Result<HeadingGains> g = design_gains(id, DesignOptions{});
  ASSERT_TRUE(g.ok()) << g.error();
  const DesiredModel m = DesiredModel::bessel3(0.45);
  EXPECT_NEAR(g->k_i, id.inertia / m.a3, 1e-9);  // 26.02
  EXPECT_NEAR(g->k_i, 26.017, 1e-3);
  EXPECT_NEAR(g->k_p, m.a1 / m.a3 * id.inertia, 1e-9);  // 142.6
  EXPECT_NEAR(g->k_d, m.a2 / m.a3 * id.inertia, 1e-9);  // 312.6
  EXPECT_DOUBLE_EQ(g->drag_compensation, 1140.4);
  EXPECT_DOUBLE_EQ(g->bias_torque, 0.5);
  // Eq. (12), simplified form of the paper.
  const double paper = 2.0 / 3.0 * (id.inertia / id.quadratic_drag) *
                       (9.0 * m.a1 * m.a2 - 10.0 * m.a3) / (m.a1 * m.a3);
  EXPECT_NEAR(g->yaw_rate_limit_rps, paper, 1e-9);
}

TEST(DesignGains, ExactLimitOfEquationTwelve) {
  const DesiredModel m = DesiredModel::bessel3(0.45);
  // Identified drag not above the true one: no limit needed.
  EXPECT_TRUE(std::isinf(derivative_limit_exact(m, 285.0, 1000.0, 285.0, 1100.0)));
  const double lim = derivative_limit_exact(m, 285.0, 1200.0, 300.0, 1000.0);
  EXPECT_NEAR(lim, (m.a2 / m.a3 * 285.0 - 300.0 / m.a1) / 200.0, 1e-12);
}

TEST(DesignGains, BadInputsAreRefusedWithTheValue) {
  IdentifiedParameters id;
  id.inertia = -3.0;
  id.quadratic_drag = 1000.0;
  const Result<HeadingGains> g = design_gains(id, DesignOptions{});
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().find("-3"), std::string::npos) << g.error();
  id.inertia = 280.0;
  DesignOptions o;
  o.omega_rps = 0.0;
  EXPECT_FALSE(design_gains(id, o).ok());
  EXPECT_THROW(DesiredModel::bessel3(-1.0), std::invalid_argument);
}

}  // namespace
}  // namespace helmtune
