// helmtune-ctl: commands built from command lines, the formatted lines and JSON, and the
// program itself against an in-test fake agent.
//
// Each test process uses its own DDS domain (HELMTUNE_CTL_TEST_DOMAIN_ID, else one of 1-19
// by pid: the ctl block of helmtune/test_support/dds_domain.hpp).
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <mutex>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "ctl.hpp"
#include "helmtune/test_support/dds_domain.hpp"
#include "helmtune/test_support/process.hpp"
#include "helmtune/transport/transport.hpp"

namespace helmtune::ctl {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------
// Command lines -> Command

struct Parsed {
  Options options;
  msg::Command command;
};

Parsed parse(const std::string& command_line) {
  Parsed parsed;
  CLI::App app{"", "helmtune-ctl"};
  configure(app, parsed.options);
  app.parse(command_line, false);
  CommandHeader header;
  header.vehicle_id = parsed.options.vehicle;
  header.sender = "unit";
  header.session = 3;
  header.command_id = 99;
  header.stamp_ns = 5;
  parsed.command = command_for(parsed.options, header);
  return parsed;
}

bool is_usage_error(const std::string& command_line) {
  try {
    parse(command_line);
  } catch (const CLI::ParseError&) {
    return true;
  }
  return false;
}

void expect_parameters_zero(const msg::Command& c, msg::CommandKind kind) {
  EXPECT_EQ(c.kind(), kind);
  if (kind != msg::CMD_SET_HEADING) {
    EXPECT_EQ(c.heading_rad(), 0.0);
  }
  if (kind != msg::CMD_MANUAL_RUDDER) {
    EXPECT_EQ(c.rudder_rad(), 0.0);
  }
  if (kind != msg::CMD_APPROVE_PROPOSAL && kind != msg::CMD_REJECT_PROPOSAL &&
      kind != msg::CMD_CHOOSE_MODEL) {
    EXPECT_EQ(c.proposal_id(), 0U);
  }
  if (kind != msg::CMD_START_EXPERIMENT) {
    EXPECT_EQ(c.relay_rudder_rad(), 0.0);
    EXPECT_EQ(c.hysteresis_rad(), 0.0);
    EXPECT_EQ(c.half_periods_required(), 0U);
    EXPECT_EQ(c.spread_threshold(), 0.0);
    EXPECT_EQ(c.time_limit_s(), 0.0);
    EXPECT_EQ(c.safety_band_rad(), 0.0);
  }
}

TEST(CtlCommandLine, DefaultsOfTheGlobalOptions) {
  const Parsed p = parse("idle");
  EXPECT_EQ(p.options.vehicle, "charlie");
  EXPECT_EQ(p.options.domain, -1);
  EXPECT_EQ(p.options.timeout_s, 5.0);
  EXPECT_TRUE(p.options.sender.empty());
  EXPECT_FALSE(p.options.command_id.has_value());
  EXPECT_FALSE(p.options.session.has_value());
  EXPECT_EQ(p.command.vehicle_id(), "charlie");
  EXPECT_EQ(p.command.sender(), "unit");
  EXPECT_EQ(p.command.session(), 3U);
  EXPECT_EQ(p.command.command_id(), 99U);
  EXPECT_EQ(p.command.stamp_ns(), 5);
}

TEST(CtlCommandLine, GlobalOptionsBeforeOrAfterTheSubcommand) {
  for (const char* line : {"--vehicle testboat --domain 7 --timeout 2.5 --sender me "
                           "--command-id 1234 --session 8 heading 45",
                           "heading 45 --domain 7 --vehicle testboat --timeout 2.5 --sender me "
                           "--command-id 1234 --session 8"}) {
    const Parsed p = parse(line);
    EXPECT_EQ(p.options.vehicle, "testboat") << line;
    EXPECT_EQ(p.options.domain, 7) << line;
    EXPECT_EQ(p.options.timeout_s, 2.5) << line;
    EXPECT_EQ(p.options.sender, "me") << line;
    EXPECT_EQ(p.options.command_id, 1234U) << line;
    EXPECT_EQ(p.options.session, 8U) << line;
    EXPECT_EQ(p.command.vehicle_id(), "testboat") << line;
  }
}

TEST(CtlCommandLine, HeadingIsSentInRadians) {
  const Parsed p = parse("heading 45");
  EXPECT_EQ(p.options.action, Action::kCommand);
  expect_parameters_zero(p.command, msg::CMD_SET_HEADING);
  EXPECT_NEAR(p.command.heading_rad(), 45.0 * kPi / 180.0, 1e-15);
  EXPECT_NEAR(parse("heading -90").command.heading_rad(), -kPi / 2.0, 1e-15);
  EXPECT_NEAR(parse("heading 359.5").command.heading_rad(), 359.5 * kPi / 180.0, 1e-15);
  // Not wrapped: the agent decides what is in range.
  EXPECT_NEAR(parse("heading 400").command.heading_rad(), 400.0 * kPi / 180.0, 1e-15);
}

TEST(CtlCommandLine, ExperimentParametersDefaultToZero) {
  const Parsed p = parse("experiment");
  expect_parameters_zero(p.command, msg::CMD_START_EXPERIMENT);
  EXPECT_EQ(p.command.relay_rudder_rad(), 0.0);
  EXPECT_EQ(p.command.hysteresis_rad(), 0.0);
  EXPECT_EQ(p.command.half_periods_required(), 0U);
  EXPECT_EQ(p.command.spread_threshold(), 0.0);
  EXPECT_EQ(p.command.time_limit_s(), 0.0);
  EXPECT_EQ(p.command.safety_band_rad(), 0.0);

  const Parsed only_relay = parse("experiment --relay 25");
  EXPECT_NEAR(only_relay.command.relay_rudder_rad(), 25.0 * kPi / 180.0, 1e-15);
  EXPECT_EQ(only_relay.command.hysteresis_rad(), 0.0);
  EXPECT_EQ(only_relay.command.time_limit_s(), 0.0);
}

TEST(CtlCommandLine, ExperimentParametersInSiUnits) {
  const Parsed p = parse(
      "experiment --relay 25 --hysteresis 10 --half-periods 8 --spread 0.1 --time-limit 300 "
      "--safety-band 60");
  EXPECT_EQ(p.command.kind(), msg::CMD_START_EXPERIMENT);
  EXPECT_NEAR(p.command.relay_rudder_rad(), 25.0 * kPi / 180.0, 1e-15);
  EXPECT_NEAR(p.command.hysteresis_rad(), 10.0 * kPi / 180.0, 1e-15);
  EXPECT_EQ(p.command.half_periods_required(), 8U);
  EXPECT_EQ(p.command.spread_threshold(), 0.1);
  EXPECT_EQ(p.command.time_limit_s(), 300.0);
  EXPECT_NEAR(p.command.safety_band_rad(), 60.0 * kPi / 180.0, 1e-15);
  EXPECT_EQ(p.command.heading_rad(), 0.0);
}

TEST(CtlCommandLine, CommandsWithoutParameters) {
  expect_parameters_zero(parse("abort").command, msg::CMD_ABORT);
  expect_parameters_zero(parse("idle").command, msg::CMD_IDLE);
  EXPECT_EQ(parse("heartbeat").options.action, Action::kHeartbeat);
}

TEST(CtlCommandLine, ApproveAndRejectCarryTheProposalId) {
  const Parsed approve = parse("approve 17");
  expect_parameters_zero(approve.command, msg::CMD_APPROVE_PROPOSAL);
  EXPECT_EQ(approve.command.proposal_id(), 17U);
  const Parsed reject = parse("reject 18");
  expect_parameters_zero(reject.command, msg::CMD_REJECT_PROPOSAL);
  EXPECT_EQ(reject.command.proposal_id(), 18U);
}

TEST(CtlCommandLine, ChooseModelNamesTheProposalAndTheMethod) {
  const Parsed c = parse("choose-model 4 corrected");
  expect_parameters_zero(c.command, msg::CMD_CHOOSE_MODEL);
  EXPECT_EQ(c.command.proposal_id(), 4U);
  EXPECT_EQ(c.command.model_method(), msg::METHOD_CORRECTED_DF);
  EXPECT_EQ(parse("choose-model 5 PAPER").command.model_method(), msg::METHOD_PAPER_DF);
  EXPECT_EQ(parse("choose-model 5 refined").command.model_method(), msg::METHOD_REFINED);
  EXPECT_TRUE(is_usage_error("choose-model 5 best"));
  EXPECT_TRUE(is_usage_error("choose-model refined"));
  EXPECT_FALSE(parse_model_method("df").has_value());
}

TEST(CtlCommandLine, ValidateSendsTheSignedStepOrZeroForTheConfiguredOne) {
  const Parsed plain = parse("validate");
  expect_parameters_zero(plain.command, msg::CMD_VALIDATE_STEP);
  const Parsed port = parse("validate --step -30");
  EXPECT_EQ(port.command.kind(), msg::CMD_VALIDATE_STEP);
  EXPECT_NEAR(port.command.heading_rad(), -30.0 * 3.14159265358979 / 180.0, 1e-9);
  EXPECT_TRUE(is_usage_error("validate --step abc"));
}

TEST(CtlFormat, ActiveGainsLineAndJsonCarryTheValidation) {
  msg::ActiveGains g;
  g.vehicle_id("charlie");
  g.source_proposal_id(3);
  EXPECT_EQ(format_line(g).find("validation"), std::string::npos);  // none yet
  g.validation().validation_id(2);
  g.validation().state(msg::VALIDATION_OUTSIDE);
  g.validation().step_rad(0.5235987755982988);
  g.validation().summary("overshoot 9.1 %: OUTSIDE the band (overshoot)");
  g.validation().overshoot().measured(0.091);
  g.validation().overshoot().high(0.044);
  const std::string line = format_line(g);
  EXPECT_NE(line.find("validation=2"), std::string::npos) << line;
  EXPECT_NE(line.find("validation_state=OUTSIDE"), std::string::npos) << line;
  EXPECT_NE(line.find("step_deg=30.0"), std::string::npos) << line;
  const nlohmann::json j = nlohmann::json::parse(format_json(g));
  EXPECT_EQ(j["validation"]["state"], "OUTSIDE");
  EXPECT_DOUBLE_EQ(j["validation"]["overshoot"]["measured"].get<double>(), 0.091);
  EXPECT_DOUBLE_EQ(j["validation"]["overshoot"]["high"].get<double>(), 0.044);
}

TEST(CtlFormat, ProposalTableShowsTheThreeEstimatesWithIntervalsAndPredictions) {
  msg::GainsProposal p;
  p.vehicle_id("charlie");
  p.proposal_id(7);
  p.experiment_id(3);
  p.method(msg::METHOD_REFINED);
  p.state(msg::PROPOSAL_PENDING);
  auto estimate = [](double inertia, double drag, double half) {
    msg::ModelEstimate e;
    e.available(true);
    e.has_intervals(half > 0.0);
    e.designable(true);
    e.inertia().value(inertia);
    e.inertia().lower95(inertia - half);
    e.inertia().upper95(inertia + half);
    e.quadratic_drag().value(drag);
    e.quadratic_drag().lower95(drag);
    e.quadratic_drag().upper95(drag);
    e.gains().k_i(inertia / 10.0);
    return e;
  };
  p.paper_df(estimate(345.5, 792.0, 0.0));
  p.corrected_df(estimate(271.2, 1120.0, 0.0));
  p.refined(estimate(286.0, 1130.0, 4.5));
  p.corrected_df().designable(false);
  p.corrected_df().reason("k_rr must be > 0");
  p.fit().nrmse(0.031);
  p.fit().residuals_white(false);
  p.fit().samples(109);
  p.fit().effective_samples(41.0);
  p.predicted_kf().stable(true);
  p.predicted_kf().overshoot(0.012);
  p.predicted_kf().first_max_s(15.1);
  p.predicted_kf().first_max_ratio(1.03);
  p.predicted_eb().stable(false);
  p.predicted_eb().warning("EB loop limit-cycles");
  const std::string t = format_table(p);
  for (const char* part :
       {"proposal 7 (vehicle charlie, experiment 3, PENDING): gains from the REFINED model",
        "REFINED * [95 %]", "345.5", "271.2", "286 [281.5, 290.5]", "K_I", "34.55",
        "CORRECTED_DF: k_rr must be > 0", "NRMSE 0.031, residuals coloured, 41 effective of 109",
        "KF: overshoot 1.20 %, first max 15.1 s (1.03 x G_m)",
        "EB: UNSTABLE; EB loop limit-cycles"}) {
    EXPECT_NE(t.find(part), std::string::npos) << part << " in\n" << t;
  }
  // The corrected DF has no gains: its K_I cell is a dash, not a number.
  EXPECT_EQ(t.find("27.12"), std::string::npos) << t;
  EXPECT_NE(format_line(p).find(" method=REFINED "), std::string::npos) << format_line(p);
  EXPECT_NE(format_line(p).find(" I_r_95=[281.5,290.5] "), std::string::npos) << format_line(p);
  const nlohmann::json j = nlohmann::json::parse(format_json(p));
  EXPECT_EQ(j["method"], "REFINED");
  EXPECT_EQ(j["refined"]["inertia"]["upper95"], 290.5);
  EXPECT_EQ(j["predicted_eb"]["stable"], false);
}

TEST(CtlCommandLine, EstimatorByShortNameInAnyCase) {
  EXPECT_EQ(parse("estimator EB").command.estimator(), msg::ESTIMATOR_EULER_BACKWARD);
  EXPECT_EQ(parse("estimator kf").command.estimator(), msg::ESTIMATOR_KALMAN);
  expect_parameters_zero(parse("estimator KF").command, msg::CMD_SET_ESTIMATOR);
  EXPECT_EQ(parse_estimator("Kf"), msg::ESTIMATOR_KALMAN);
  EXPECT_FALSE(parse_estimator("PID").has_value());
}

TEST(CtlCommandLine, ManualRudderInRadians) {
  const Parsed p = parse("manual -12.5");
  expect_parameters_zero(p.command, msg::CMD_MANUAL_RUDDER);
  EXPECT_NEAR(p.command.rudder_rad(), -12.5 * kPi / 180.0, 1e-15);
}

TEST(CtlCommandLine, WatchAndStatusOptions) {
  const Parsed all = parse("watch");
  EXPECT_EQ(all.options.action, Action::kWatch);
  EXPECT_EQ(all.options.topic_list.size(), 7U);
  EXPECT_EQ(all.options.topic_list.back(), Topic::kEvents);
  EXPECT_FALSE(all.options.count.has_value());
  EXPECT_FALSE(all.options.duration_s.has_value());
  EXPECT_FALSE(all.options.json);
  EXPECT_FALSE(all.options.heartbeat);

  const Parsed some = parse(
      "watch --topics telemetry,acks --count 3 --duration 2.5 --json --heartbeat --vehicle *");
  EXPECT_EQ(some.options.topic_list, (std::vector<Topic>{Topic::kTelemetry, Topic::kAcks}));
  EXPECT_EQ(some.options.count, 3U);
  EXPECT_EQ(some.options.duration_s, 2.5);
  EXPECT_TRUE(some.options.json);
  EXPECT_TRUE(some.options.heartbeat);
  EXPECT_EQ(some.options.vehicle, "*");

  const Parsed status = parse("status --json");
  EXPECT_EQ(status.options.action, Action::kStatus);
  EXPECT_TRUE(status.options.json);

  const Parsed limits = parse("limits");
  EXPECT_EQ(limits.options.action, Action::kLimits);
  EXPECT_FALSE(limits.options.json);
  EXPECT_TRUE(parse("limits --json").options.json);
}

TEST(CtlCommandLine, UsageErrors) {
  EXPECT_TRUE(is_usage_error(""));
  EXPECT_TRUE(is_usage_error("steer 10"));
  EXPECT_TRUE(is_usage_error("heading"));
  EXPECT_TRUE(is_usage_error("heading north"));
  EXPECT_TRUE(is_usage_error("heading 10 20"));
  EXPECT_TRUE(is_usage_error("approve"));
  EXPECT_TRUE(is_usage_error("approve -3"));
  EXPECT_TRUE(is_usage_error("estimator PID"));
  EXPECT_TRUE(is_usage_error("experiment --relay -5"));
  EXPECT_TRUE(is_usage_error("watch --topics telemetry,wind"));
  EXPECT_TRUE(is_usage_error("idle --domain 500"));
  EXPECT_TRUE(is_usage_error("idle --timeout 0"));
  EXPECT_TRUE(is_usage_error("idle --bogus"));
  EXPECT_FALSE(is_usage_error("idle"));
}

TEST(CtlTopics, ParseTopicLists) {
  EXPECT_EQ(parse_topics("gains"), std::vector<Topic>{Topic::kGains});
  EXPECT_EQ(parse_topics("status,proposal,status"),
            (std::vector<Topic>{Topic::kStatus, Topic::kProposal}));
  EXPECT_FALSE(parse_topics("").has_value());
  EXPECT_FALSE(parse_topics("telemetry,").has_value());
  EXPECT_FALSE(parse_topics("Telemetry").has_value());
  EXPECT_TRUE(vehicle_matches("*", "alpha"));
  EXPECT_TRUE(vehicle_matches("alpha", "alpha"));
  EXPECT_FALSE(vehicle_matches("alpha", "bravo"));
}

TEST(CtlDefaults, SenderAndSession) {
  const std::string sender = default_sender();
  EXPECT_EQ(sender.rfind("ctl-", 0), 0U);
  EXPECT_NE(sender.find("-" + std::to_string(getpid())), std::string::npos);
  const std::uint64_t a = random_session(), b = random_session();
  EXPECT_NE(a, 0U);
  EXPECT_NE(b, 0U);
  EXPECT_NE(a, b);  // 2^-64 odds of a false failure
}

// ---------------------------------------------------------------------------------------
// Acks and formatting

msg::CommandAck make_ack(msg::CommandResult result, std::string reason) {
  msg::CommandAck ack;
  ack.vehicle_id("charlie");
  ack.sender("me");
  ack.session(3);
  ack.command_id(42);
  ack.kind(msg::CMD_SET_HEADING);
  ack.result(result);
  ack.reason(std::move(reason));
  return ack;
}

TEST(CtlAck, VerdictLineAndExitCode) {
  const msg::CommandAck accepted = make_ack(msg::RESULT_ACCEPTED, "");
  EXPECT_EQ(ack_verdict(accepted), "ACCEPTED SET_HEADING id=42");
  EXPECT_EQ(ack_exit_code(accepted), 0);
  const msg::CommandAck rejected = make_ack(msg::RESULT_REJECTED, "value out of range");
  EXPECT_EQ(ack_verdict(rejected), "REJECTED SET_HEADING id=42: value out of range");
  EXPECT_EQ(ack_exit_code(rejected), 1);
  const msg::CommandAck expired = make_ack(msg::RESULT_EXPIRED, "command is 10 s old");
  EXPECT_EQ(ack_verdict(expired), "EXPIRED SET_HEADING id=42: command is 10 s old");
  EXPECT_EQ(ack_exit_code(expired), kExitExpired);
  EXPECT_EQ(kExitExpired, 3);
}

TEST(CtlAck, OnlyTheSameSenderSessionAndIdAnswer) {
  CommandHeader header;
  header.vehicle_id = "charlie";
  header.sender = "me";
  header.session = 3;
  header.command_id = 42;
  const msg::Command command = set_heading_command(header, 10.0);
  msg::CommandAck ack = make_ack(msg::RESULT_ACCEPTED, "");
  EXPECT_TRUE(answers(ack, command));
  ack.sender("someone-else");
  EXPECT_FALSE(answers(ack, command));
  ack.sender("me");
  ack.session(4);  // a previous run of the same sender name
  EXPECT_FALSE(answers(ack, command));
  ack.session(3);
  ack.command_id(43);
  EXPECT_FALSE(answers(ack, command));
}

TEST(CtlAck, HeartbeatCarriesTheSession) {
  CommandHeader header;
  header.vehicle_id = "charlie";
  header.sender = "me";
  header.session = 3;
  header.stamp_ns = 77;
  const msg::Heartbeat beat = heartbeat_message(header);
  EXPECT_EQ(beat.vehicle_id(), "charlie");
  EXPECT_EQ(beat.sender(), "me");
  EXPECT_EQ(beat.session(), 3U);
  EXPECT_EQ(beat.stamp_ns(), 77);
}

msg::Telemetry make_telemetry() {
  msg::Telemetry t;
  t.vehicle_id("charlie");
  t.stamp_ns(98'765'000'000);
  t.loop_time_s(12.375);
  t.mode(msg::MODE_HEADING_HOLD);
  t.heading_rad(90.12 * kPi / 180.0);
  t.reference_rad(kPi / 2.0);
  t.heading_error_rad(-0.12 * kPi / 180.0);
  t.yaw_rate_rps(0.01 * kPi / 180.0);
  t.rudder_cmd_rad(-1.2 * kPi / 180.0);
  t.rudder_max_rad(35.0 * kPi / 180.0);
  t.relay_state(msg::RELAY_OFF);
  t.estimator(msg::ESTIMATOR_KALMAN);
  t.compass_age_s(0.12);
  t.seq(77);
  return t;
}

TEST(CtlFormat, TelemetryLine) {
  msg::Telemetry t = make_telemetry();
  EXPECT_EQ(format_line(t),
            "telemetry vehicle=charlie t=12.375 mode=HEADING_HOLD hdg=90.12 ref=90.00 err=-0.12 "
            "r=0.01 rudder=-1.20 relay=OFF est=KF compass_age=0.12 seq=77");

  t.heading_rad(-kPi / 2.0);  // wire headings are in [-pi, pi); shown as a compass does
  t.mode(msg::MODE_SELF_OSCILLATION);
  t.relay_state(msg::RELAY_HIGH);
  t.relay_input_rad(3.5 * kPi / 180.0);
  t.relay_output_rad(25.0 * kPi / 180.0);
  t.relay_hysteresis_rad(10.0 * kPi / 180.0);
  t.estimator(msg::ESTIMATOR_EULER_BACKWARD);
  const std::string line = format_line(t);
  EXPECT_NE(line.find(" hdg=270.00 "), std::string::npos) << line;
  EXPECT_NE(line.find(" mode=SELF_OSCILLATION "), std::string::npos) << line;
  EXPECT_NE(line.find(" relay=HIGH relay_in=3.50 relay_out=25.00 hyst=10.00 "), std::string::npos)
      << line;
  EXPECT_NE(line.find(" est=EB "), std::string::npos) << line;
}

TEST(CtlFormat, TelemetryJsonKeepsSiUnits) {
  const nlohmann::json j = nlohmann::json::parse(format_json(make_telemetry()));
  EXPECT_EQ(j["topic"], "telemetry");
  EXPECT_EQ(j["vehicle_id"], "charlie");
  EXPECT_EQ(j["stamp_ns"], 98'765'000'000);
  EXPECT_DOUBLE_EQ(j["loop_time_s"].get<double>(), 12.375);
  EXPECT_EQ(j["mode"], "HEADING_HOLD");
  EXPECT_DOUBLE_EQ(j["heading_rad"].get<double>(), 90.12 * kPi / 180.0);
  EXPECT_DOUBLE_EQ(j["rudder_max_rad"].get<double>(), 35.0 * kPi / 180.0);
  EXPECT_EQ(j["relay_state"], "OFF");
  EXPECT_EQ(j["estimator"], "KALMAN");
  EXPECT_EQ(j["seq"], 77);
  EXPECT_EQ(format_json(make_telemetry()).find('\n'), std::string::npos);
}

msg::IdentificationStatus make_identification() {
  msg::IdentificationStatus s;
  s.vehicle_id("charlie");
  s.stamp_ns(1'000'000'000);
  s.experiment_id(3);
  s.phase(msg::PHASE_FAILED);
  s.half_periods_collected(4);
  s.half_periods_required(10);
  s.spread_amplitude(0.052);
  s.spread_threshold(0.1);
  s.amplitude_rad(12.34 * kPi / 180.0);
  s.period_s(15.2);
  s.hysteresis_measured_rad(10.5 * kPi / 180.0);
  s.time_limit_s(300.0);
  s.reason("safety band \"60 deg\" left");
  return s;
}

TEST(CtlFormat, IdentificationLineAndJson) {
  const std::string line = format_line(make_identification());
  EXPECT_EQ(line.rfind("identification vehicle=charlie t=1.000 exp=3 phase=FAILED ", 0), 0U)
      << line;
  for (const char* part : {" half_periods=4/10 ", " spread_amp=5.2% ", " threshold=10.0% ",
                           " amp=12.34 ", " period=15.20 ", " hyst_meas=10.50 ", " limit=300.0",
                           " reason=\"safety band \\\"60 deg\\\" left\""}) {
    EXPECT_NE(line.find(part), std::string::npos) << part << " in " << line;
  }
  const nlohmann::json j = nlohmann::json::parse(format_json(make_identification()));
  EXPECT_EQ(j["phase"], "FAILED");
  EXPECT_EQ(j["half_periods_required"], 10);
  EXPECT_EQ(j["reason"], "safety band \"60 deg\" left");
}

TEST(CtlFormat, ProposalGainsStatusAndAckLines) {
  msg::GainsProposal p;
  p.vehicle_id("charlie");
  p.proposal_id(7);
  p.experiment_id(3);
  p.inertia(285.51);
  p.quadratic_drag(1140.4);
  p.gains().k_p(1.25);
  p.gains().yaw_rate_limit_rps(10.0 * kPi / 180.0);
  p.predicted_overshoot(0.0075);
  p.predicted_first_max_s(14.7);
  p.state(msg::PROPOSAL_PENDING);
  const std::string proposal = format_line(p);
  for (const char* part :
       {"proposal vehicle=charlie id=7 exp=3 state=PENDING ", " I_r=285.51 ", " k_rr=1140.4 ",
        " k_p=1.25 ", " r_limit=10.00 ", " overshoot=0.75% ", " first_max=14.70 "}) {
    EXPECT_NE(proposal.find(part), std::string::npos) << part << " in " << proposal;
  }
  EXPECT_EQ(nlohmann::json::parse(format_json(p))["gains"]["k_p"], 1.25);

  msg::ActiveGains g;
  g.vehicle_id("charlie");
  g.source_proposal_id(7);
  g.gains().k_i(0.5);
  const std::string gains = format_line(g);
  EXPECT_EQ(gains.rfind("gains vehicle=charlie source=7 k_i=0.5 ", 0), 0U) << gains;
  EXPECT_EQ(nlohmann::json::parse(format_json(g))["source_proposal_id"], 7);

  msg::AgentStatus s;
  s.vehicle_id("charlie");
  s.version("0.1.0");
  s.loop_period_mean_s(0.125);
  s.compass_healthy(true);
  s.simulated(true);
  s.ground_stations_seen(2);
  s.commands_received(12);
  s.commands_dropped(4984);
  s.senders_tracked(3);
  s.warning("recording stopped");
  s.recorder().recording(true);
  s.recorder().file("charlie_agent_20261221T101500Z_2.mcap");
  s.recorder().files(3);
  s.recorder().messages(123456);
  s.recorder().dropped(7);
  s.recorder().bytes(5u * 1048576u + 524288u);
  s.recorder().files_deleted(2);
  const std::string status = format_line(s);
  for (const char* part :
       {"status vehicle=charlie ", " version=\"0.1.0\" ", " loop_ms=125.00 ", " compass=OK ",
        " simulated=yes ", " ground_stations=2 ", " cmds=12 ", " dropped=4984 ", " senders=3 ",
        " rec=on rec_file=\"charlie_agent_20261221T101500Z_2.mcap\" rec_files=3 rec_msgs=123456 "
        "rec_dropped=7 rec_mib=5.50 rec_deleted=2 ",
        " warning=\"recording stopped\""}) {
    EXPECT_NE(status.find(part), std::string::npos) << part << " in " << status;
  }
  EXPECT_EQ(status.find("rec_warning"), std::string::npos) << status;
  const nlohmann::json sj = nlohmann::json::parse(format_json(s));
  EXPECT_EQ(sj["compass_healthy"], true);
  EXPECT_EQ(sj["commands_dropped"], 4984);
  EXPECT_EQ(sj["senders_tracked"], 3);
  EXPECT_EQ(sj["warning"], "recording stopped");
  EXPECT_EQ(sj["recorder"]["recording"], true);
  EXPECT_EQ(sj["recorder"]["file"], "charlie_agent_20261221T101500Z_2.mcap");
  EXPECT_EQ(sj["recorder"]["messages"], 123456);
  EXPECT_EQ(sj["recorder"]["dropped"], 7);
  EXPECT_EQ(sj["recorder"]["bytes"], 5 * 1048576 + 524288);
  EXPECT_EQ(sj["recorder"]["files_deleted"], 2);
  // Not recording: off, no file, and why.
  s.recorder(msg::RecorderHealth{});
  s.recorder().warning("recording stopped: 400 MiB free on /data, below the floor of 512 MiB");
  const std::string off = format_line(s);
  EXPECT_NE(off.find(" rec=off rec_files=0 rec_msgs=0 rec_dropped=0 rec_mib=0.00 rec_deleted=0 "
                     "rec_warning=\"recording stopped: 400 MiB free on /data, below the floor of "
                     "512 MiB\""),
            std::string::npos)
      << off;
  EXPECT_EQ(nlohmann::json::parse(format_json(s))["recorder"]["file"], "");

  const msg::CommandAck ack = make_ack(msg::RESULT_REJECTED, "value out of range");
  EXPECT_EQ(format_line(ack),
            "ack vehicle=charlie id=42 sender=\"me\" session=3 kind=SET_HEADING "
            "result=REJECTED reason=\"value out of range\"");
  const nlohmann::json aj = nlohmann::json::parse(format_json(ack));
  EXPECT_EQ(aj["result"], "REJECTED");
  EXPECT_EQ(aj["session"], 3);
}

TEST(CtlFormat, AgentEventLineAndJson) {
  msg::AgentEvent e;
  e.vehicle_id("charlie");
  e.loop_time_s(12.5);
  e.severity(msg::EVENT_WARNING);
  e.source("link");
  e.text("no ground station heard for 10 s");
  EXPECT_EQ(format_line(e),
            "event vehicle=charlie t=12.500 severity=WARNING source=link "
            "text=\"no ground station heard for 10 s\"");
  const nlohmann::json j = nlohmann::json::parse(format_json(e));
  EXPECT_EQ(j["topic"], "events");
  EXPECT_EQ(j["severity"], "WARNING");
  EXPECT_EQ(j["source"], "link");
  EXPECT_EQ(j["loop_time_s"], 12.5);
}

// ---------------------------------------------------------------------------------------
// The program against a fake agent

namespace ts = helmtune::test_support;

int test_domain() { return ts::test_domain(ts::kCtlDomains); }

using RunResult = ts::ProgramResult;

// Runs helmtune-ctl with `args` and waits for it to exit.
RunResult run_ctl(const std::vector<std::string>& args) {
  std::vector<std::string> all{HELMTUNE_CTL};
  all.insert(all.end(), args.begin(), args.end());
  return ts::run_program(all);
}

// Charlie's limits (config/charlie.json) as the agent publishes them.
msg::AgentLimits make_limits(const std::string& vehicle) {
  const double rad = kPi / 180.0;
  msg::AgentLimits l;
  l.vehicle_id(vehicle);
  l.stamp_ns(2'500'000'000);
  l.rudder_max_rad(35.0 * rad);
  l.safety_band_rad(60.0 * rad);
  l.relay_default_rad(25.0 * rad);
  l.relay_min_rad(0.0);
  l.relay_max_rad(35.0 * rad);
  l.hysteresis_default_rad(10.0 * rad);
  l.hysteresis_min_rad(1.5 * rad);
  l.hysteresis_max_rad(60.0 * rad);
  l.half_periods_default(5);
  l.half_periods_min(2);
  l.half_periods_max(50);
  l.time_limit_default_s(300.0);
  l.time_limit_min_s(30.0);
  l.time_limit_max_s(3600.0);
  l.validation_step_rad(30.0 * rad);
  l.ground_link_timeout_s(10.0);
  l.manual_link_loss("heading_hold");
  l.heading_hold_link_loss("continue");
  l.control_rate_hz(8.0);
  l.compass_stale_s(2.0);
  l.command_max_age_s(3.0);
  l.telemetry_rate_hz(8.0);
  return l;
}

TEST(CtlFormat, LimitsLineAndJson) {
  const msg::AgentLimits l = make_limits("charlie");
  EXPECT_EQ(format_line(l),
            "limits vehicle=charlie t=2.500 rudder_max_deg=35.00 safety_band_deg=60.00 "
            "relay_deg=25.00 relay_range_deg=(0.00,35.00] hysteresis_deg=10.00 "
            "hysteresis_range_deg=[1.50,60.00) half_periods=5 half_periods_range=[2,50] "
            "time_limit_s=300.0 time_limit_range_s=[30.0,3600.0] validation_step_deg=30.00 "
            "link_timeout_s=10.0 manual_link_loss=\"heading_hold\" "
            "heading_hold_link_loss=\"continue\" rate_hz=8 compass_stale_s=2.00 "
            "command_max_age_s=3.0 telemetry_rate_hz=8");
  const nlohmann::json j = nlohmann::json::parse(format_json(l));
  EXPECT_EQ(j["topic"], "limits");
  EXPECT_EQ(j["vehicle_id"], "charlie");
  EXPECT_EQ(j["stamp_ns"], 2'500'000'000);
  EXPECT_DOUBLE_EQ(j["rudder_max_rad"].get<double>(), 35.0 * kPi / 180.0);
  EXPECT_DOUBLE_EQ(j["hysteresis_min_rad"].get<double>(), 1.5 * kPi / 180.0);
  EXPECT_DOUBLE_EQ(j["hysteresis_max_rad"].get<double>(), 60.0 * kPi / 180.0);
  EXPECT_EQ(j["half_periods_default"], 5);
  EXPECT_EQ(j["half_periods_min"], 2);
  EXPECT_EQ(j["half_periods_max"], 50);
  EXPECT_DOUBLE_EQ(j["time_limit_default_s"].get<double>(), 300.0);
  EXPECT_DOUBLE_EQ(j["time_limit_min_s"].get<double>(), 30.0);
  EXPECT_DOUBLE_EQ(j["time_limit_max_s"].get<double>(), 3600.0);
  EXPECT_DOUBLE_EQ(j["ground_link_timeout_s"].get<double>(), 10.0);
  EXPECT_EQ(j["manual_link_loss"], "heading_hold");
  EXPECT_EQ(j["heading_hold_link_loss"], "continue");
  EXPECT_DOUBLE_EQ(j["control_rate_hz"].get<double>(), 8.0);
  EXPECT_DOUBLE_EQ(j["compass_stale_s"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j["command_max_age_s"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(j["telemetry_rate_hz"].get<double>(), 8.0);
  EXPECT_EQ(j.size(), 25U);  // the topic and every IDL field
}

// Answers commands for `vehicle` as helmtune-agent would: SET_HEADING is accepted below
// 360 deg and rejected from 360 deg on; every other command is accepted. Also publishes
// telemetry and AgentStatus for `vehicle` and for "other" at 20 Hz, and latched ActiveGains
// and AgentLimits for `vehicle`.
class FakeAgent {
 public:
  explicit FakeAgent(std::string vehicle)
      : vehicle_(std::move(vehicle)),
        node_(transport::vehicle_options(test_domain(), vehicle_)),
        commands_(node_),
        heartbeats_(node_),
        acks_(node_),
        telemetry_(node_),
        status_(node_),
        gains_(node_),
        limits_(node_),
        thread_([this] { loop(); }) {}
  ~FakeAgent() {
    stop_ = true;
    thread_.join();
  }
  FakeAgent(const FakeAgent&) = delete;
  FakeAgent& operator=(const FakeAgent&) = delete;

  std::vector<msg::Command> received() {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }
  std::optional<msg::Command> received(std::uint64_t command_id) {
    for (const msg::Command& command : received()) {
      if (command.command_id() == command_id) return command;
    }
    return std::nullopt;
  }
  std::vector<msg::Heartbeat> heartbeats() {
    std::lock_guard<std::mutex> lock(mutex_);
    return heartbeats_received_;
  }

 private:
  void loop() {
    auto next_telemetry = std::chrono::steady_clock::now();
    std::uint32_t seq = 0;
    msg::ActiveGains gains;
    gains.vehicle_id(vehicle_);
    gains.source_proposal_id(7);
    gains.gains().k_p(1.25);
    gains_.write(gains);
    limits_.write(make_limits(vehicle_));
    while (!stop_) {
      if (std::chrono::steady_clock::now() >= next_telemetry) {
        for (const char* vehicle : {vehicle_.c_str(), "other"}) {
          msg::Telemetry t = make_telemetry();
          t.vehicle_id(vehicle);
          t.seq(seq);
          telemetry_.write(t);
          msg::AgentStatus status;
          status.vehicle_id(vehicle);
          status.version("fake");
          status.compass_healthy(true);
          status_.write(status);
        }
        ++seq;
        next_telemetry += milliseconds(50);
      }
      for (const msg::Heartbeat& beat : heartbeats_.take_all()) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (beat.vehicle_id() == vehicle_) heartbeats_received_.push_back(beat);
      }
      commands_.wait_for_data(milliseconds(10));
      for (const msg::Command& command : commands_.take_all()) {
        if (command.vehicle_id() != vehicle_) continue;
        {
          std::lock_guard<std::mutex> lock(mutex_);
          received_.push_back(command);
        }
        msg::CommandAck ack;
        ack.vehicle_id(command.vehicle_id());
        ack.sender(command.sender());
        ack.session(command.session());
        ack.command_id(command.command_id());
        ack.kind(command.kind());
        ack.result(msg::RESULT_ACCEPTED);
        if (command.kind() == msg::CMD_SET_HEADING && command.heading_rad() >= 2.0 * kPi) {
          ack.result(msg::RESULT_REJECTED);
          ack.reason("value out of range");
        } else if (command.kind() == msg::CMD_SET_HEADING &&
                   std::abs(command.heading_rad() - 123.0 * kPi / 180.0) < 1e-9) {
          ack.result(msg::RESULT_EXPIRED);
          ack.reason("command is 10 s old");
        }
        // Decoys first: acks of another sender's command, and of another session of the
        // same sender, with the same id.
        msg::CommandAck decoy = ack;
        decoy.sender(command.sender() + "-other");
        decoy.result(msg::RESULT_REJECTED);
        decoy.reason("decoy");
        acks_.write(decoy);
        decoy.sender(command.sender());
        decoy.session(command.session() + 1);
        acks_.write(decoy);
        acks_.write(ack);
      }
    }
  }

  const std::string vehicle_;
  transport::Node node_;
  transport::Reader<msg::Command> commands_;
  transport::Reader<msg::Heartbeat> heartbeats_;
  transport::Writer<msg::CommandAck> acks_;
  transport::Writer<msg::Telemetry> telemetry_;
  transport::Writer<msg::AgentStatus> status_;
  transport::Writer<msg::ActiveGains> gains_;
  transport::Writer<msg::AgentLimits> limits_;
  std::mutex mutex_;
  std::vector<msg::Command> received_;
  std::vector<msg::Heartbeat> heartbeats_received_;
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: starts after everything it uses
};

// The id in "ACCEPTED SET_HEADING id=123\n".
std::uint64_t printed_id(const std::string& out) {
  const std::size_t at = out.find(" id=");
  return at == std::string::npos ? 0 : std::strtoull(out.c_str() + at + 4, nullptr, 10);
}

std::vector<std::string> heading_args(const std::string& degrees) {
  return {"heading",   degrees,    "--domain",  std::to_string(test_domain()),
          "--vehicle", "testboat", "--timeout", "5"};
}

TEST(CtlProcess, HeadingAccepted) {
  FakeAgent agent("testboat");
  const RunResult run = run_ctl(heading_args("45"));
  EXPECT_EQ(run.status, 0) << run.err;
  const std::uint64_t id = printed_id(run.out);
  EXPECT_EQ(id, 1U);  // the first of the run's session
  EXPECT_EQ(run.out, "ACCEPTED SET_HEADING id=" + std::to_string(id) + "\n") << run.err;
  const std::optional<msg::Command> command = agent.received(id);
  ASSERT_TRUE(command.has_value()) << run.out << run.err;
  EXPECT_NE(command->session(), 0U);
  EXPECT_GT(command->stamp_ns(), 0);
  EXPECT_EQ(command->kind(), msg::CMD_SET_HEADING);
  EXPECT_NEAR(command->heading_rad(), 45.0 * kPi / 180.0, 1e-12);
  EXPECT_EQ(command->vehicle_id(), "testboat");
  EXPECT_FALSE(command->sender().empty());
}

TEST(CtlProcess, HeadingRejected) {
  FakeAgent agent("testboat");
  const RunResult run = run_ctl(heading_args("400"));
  EXPECT_EQ(run.status, 1) << run.err;
  const std::uint64_t id = printed_id(run.out);
  EXPECT_EQ(run.out, "REJECTED SET_HEADING id=" + std::to_string(id) + ": value out of range\n")
      << run.err;
  const std::optional<msg::Command> command = agent.received(id);
  ASSERT_TRUE(command.has_value());
  EXPECT_NEAR(command->heading_rad(), 400.0 * kPi / 180.0, 1e-12);
}

TEST(CtlProcess, ExpiredExits3) {
  FakeAgent agent("testboat");
  const RunResult run = run_ctl(heading_args("123"));
  EXPECT_EQ(run.status, 3) << run.err;
  EXPECT_EQ(run.out, "EXPIRED SET_HEADING id=1: command is 10 s old\n") << run.err;
}

TEST(CtlProcess, HeartbeatSubcommandSendsOneHeartbeat) {
  FakeAgent agent("testboat");
  const RunResult run = run_ctl({"heartbeat", "--domain", std::to_string(test_domain()),
                                 "--vehicle", "testboat", "--sender", "beater", "--session", "9"});
  EXPECT_EQ(run.status, 0) << run.err;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (agent.heartbeats().empty() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(20));
  }
  const std::vector<msg::Heartbeat> beats = agent.heartbeats();
  ASSERT_EQ(beats.size(), 1U);
  EXPECT_EQ(beats[0].sender(), "beater");
  EXPECT_EQ(beats[0].session(), 9U);
  EXPECT_TRUE(agent.received().empty());  // not a command
}

TEST(CtlProcess, ForcedCommandIdSessionAndSender) {
  FakeAgent agent("testboat");
  std::vector<std::string> args = heading_args("10");
  args.insert(args.end(), {"--command-id", "777", "--sender", "scripted", "--session", "55"});
  for (int attempt = 0; attempt < 2; ++attempt) {
    const RunResult run = run_ctl(args);
    EXPECT_EQ(run.status, 0) << run.err;
    EXPECT_EQ(run.out, "ACCEPTED SET_HEADING id=777\n") << run.err;
  }
  const std::optional<msg::Command> command = agent.received(777);
  ASSERT_TRUE(command.has_value());
  EXPECT_EQ(command->sender(), "scripted");
  EXPECT_EQ(command->session(), 55U);
}

TEST(CtlProcess, TimeoutWithoutAgent) {
  const std::string vehicle = "nobody" + std::to_string(getpid());
  const RunResult run = run_ctl(
      {"abort", "--domain", std::to_string(test_domain()), "--vehicle", vehicle, "--timeout", "2"});
  EXPECT_EQ(run.status, 2) << run.out << run.err;
  EXPECT_LT(run.seconds, 2.0 + 2.0);
  EXPECT_TRUE(run.out.empty()) << run.out;
  EXPECT_NE(run.err.find("'" + vehicle + "'"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("domain " + std::to_string(test_domain())), std::string::npos) << run.err;
}

TEST(CtlProcess, UsageErrorExits64) {
  EXPECT_EQ(run_ctl({"estimator", "PID"}).status, 64);
  EXPECT_EQ(run_ctl({}).status, 64);
  EXPECT_EQ(run_ctl({"heading", "10", "--vehicle", "*"}).status, 64);
  const RunResult help = run_ctl({"--help"});
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("heading"), std::string::npos);
}

TEST(CtlProcess, WatchFiltersByVehicleAndSendsHeartbeats) {
  FakeAgent agent("testboat");
  // 50 samples at 20 Hz: 2.5 s, three heartbeats at 1 Hz. The first may go out before the
  // agent's reader has matched the writer (best effort: it is then lost); the later ones not.
  const RunResult run =
      run_ctl({"watch", "--topics", "telemetry", "--count", "50", "--duration", "10", "--json",
               "--heartbeat", "--domain", std::to_string(test_domain()), "--vehicle", "testboat"});
  EXPECT_EQ(run.status, 0) << run.err;
  int lines = 0;
  std::size_t begin = 0;
  for (std::size_t end = run.out.find('\n'); end != std::string::npos;
       begin = end + 1, end = run.out.find('\n', begin)) {
    const nlohmann::json j = nlohmann::json::parse(run.out.substr(begin, end - begin));
    EXPECT_EQ(j["topic"], "telemetry");
    EXPECT_EQ(j["vehicle_id"], "testboat");
    ++lines;
  }
  EXPECT_EQ(lines, 50) << run.out;
  const std::vector<msg::Heartbeat> beats = agent.heartbeats();
  ASSERT_FALSE(beats.empty());
  EXPECT_NE(beats.front().session(), 0U);
  EXPECT_TRUE(agent.received().empty());  // heartbeats are not commands
}

// Key == partition: telemetry that names testboat but comes from another boat's writer (its
// partition; with DDS Security, its certificate) is not shown, nor is an ack it forges.
TEST(CtlProcess, WatchTakesAVehiclesMessagesOnlyFromItsOwnWriters) {
  FakeAgent agent("testboat");
  const transport::Node impostor_node(transport::vehicle_options(test_domain(), "otherboat"));
  transport::Writer<msg::Telemetry> impostor(impostor_node);
  std::atomic<bool> stop{false};
  std::thread forge([&] {
    for (std::uint32_t seq = 100000; !stop; ++seq) {
      msg::Telemetry t = make_telemetry();
      t.vehicle_id("testboat");
      t.seq(seq);
      impostor.write(t);
      std::this_thread::sleep_for(milliseconds(10));
    }
  });
  const RunResult run =
      run_ctl({"watch", "--topics", "telemetry", "--count", "40", "--duration", "10", "--json",
               "--domain", std::to_string(test_domain()), "--vehicle", "testboat"});
  stop = true;
  forge.join();
  EXPECT_EQ(run.status, 0) << run.err;
  int lines = 0, forged = 0;
  std::size_t begin = 0;
  for (std::size_t end = run.out.find('\n'); end != std::string::npos;
       begin = end + 1, end = run.out.find('\n', begin)) {
    const nlohmann::json j = nlohmann::json::parse(run.out.substr(begin, end - begin));
    ++lines;
    if (j["seq"].get<std::uint32_t>() >= 100000) ++forged;
  }
  EXPECT_EQ(lines, 40) << run.out;
  EXPECT_EQ(forged, 0) << run.out;
  // Counted on stderr with the last reason: the impostor's, or the fake agent's samples that
  // name vehicle "other" from testboat's writer.
  const bool from_impostor = run.err.find(
                                 "helmtune/telemetry: 'testboat' published in partition "
                                 "'vehicle/otherboat')") != std::string::npos;
  const bool other = run.err.find(
                         "helmtune/telemetry: 'other' published in partition "
                         "'vehicle/testboat')") != std::string::npos;
  EXPECT_TRUE(from_impostor || other) << run.err;
  EXPECT_NE(run.err.find(" samples refused: not from their vehicle's own writers (last: "),
            std::string::npos)
      << run.err;
}

TEST(CtlProcess, StatusShowsStatusAndLatchedGains) {
  FakeAgent agent("testboat");
  const RunResult run = run_ctl({"status", "--domain", std::to_string(test_domain()), "--vehicle",
                                 "testboat", "--timeout", "5"});
  EXPECT_EQ(run.status, 0) << run.err;
  EXPECT_NE(run.out.find("status vehicle=testboat "), std::string::npos) << run.out;
  EXPECT_NE(run.out.find(" version=\"fake\" "), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("gains vehicle=testboat source=7 "), std::string::npos) << run.out;
  EXPECT_NE(run.out.find(" k_p=1.25 "), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find("other"), std::string::npos) << run.out;
  EXPECT_NE(run.err.find("no GainsProposal"), std::string::npos) << run.err;
  EXPECT_LT(run.seconds, 4.0);
}

TEST(CtlProcess, LimitsPrintsTheLatchedLimitsOfTheVehicle) {
  FakeAgent agent("testboat");
  const std::vector<std::string> where = {
      "--domain", std::to_string(test_domain()), "--vehicle", "testboat", "--timeout", "5"};
  std::vector<std::string> args = {"limits"};
  args.insert(args.end(), where.begin(), where.end());
  const RunResult line = run_ctl(args);
  EXPECT_EQ(line.status, 0) << line.err;
  EXPECT_EQ(line.out, format_line(make_limits("testboat")) + "\n") << line.err;

  args.push_back("--json");
  const RunResult json_run = run_ctl(args);
  EXPECT_EQ(json_run.status, 0) << json_run.err;
  const nlohmann::json j = nlohmann::json::parse(json_run.out);
  EXPECT_EQ(j["vehicle_id"], "testboat");
  EXPECT_DOUBLE_EQ(j["time_limit_min_s"].get<double>(), 30.0);
  EXPECT_LT(json_run.seconds, 4.0);
}

TEST(CtlProcess, LimitsOfAnUnknownVehicleTimeOut) {
  FakeAgent agent("testboat");
  const RunResult run = run_ctl({"limits", "--domain", std::to_string(test_domain()), "--vehicle",
                                 "nobody", "--timeout", "1"});
  EXPECT_EQ(run.status, 2) << run.out << run.err;
  EXPECT_EQ(run.out, "");
  EXPECT_NE(run.err.find("timeout: no AgentLimits from "), std::string::npos) << run.err;
}

}  // namespace
}  // namespace helmtune::ctl
