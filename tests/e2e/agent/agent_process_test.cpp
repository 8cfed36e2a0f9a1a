// helmtune-agent as a separate process on loopback DDS (own domain id and vehicle id per
// test process), driven by a test client through the same topics a ground station uses.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "helmtune/mcap/mcap.hpp"
#include "helmtune/transport/transport.hpp"
#include "mcap_ts.hpp"

#include "agent_harness.hpp"

namespace {

using namespace helmtune::agent_test;
namespace fs = std::filesystem;
namespace tp = helmtune::transport;
namespace msg = helmtune::msg;
using namespace std::chrono_literals;

TEST_F(AgentFixture, ExperimentProposalApprovalAndRestart) {
  // The shipped vessel as it is: 40 deg/s servo, noisy 2 Hz compass, waves.
  config_["rudder"]["rate_deg_s"] = 40.0;
  config_["simulation"]["wave"]["torque_std_v_rad"] = 0.3;
  start_agent(40.0);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  const auto initial = client.wait_for(
      client.gains_r, [](auto&) { return true; }, 10s);
  ASSERT_TRUE(initial.has_value()) << agent_log();
  EXPECT_EQ(initial->source_proposal_id(), 0u);

  ASSERT_TRUE(accepted(client.heading(90.0))) << agent_log();
  // About 20 s of simulated time to settle, then the experiment.
  client.wait_for(
      client.telemetry_r, [](auto& t) { return t.loop_time_s() > 25.0; }, 10s);
  // Commands land on whatever loop step the wall clock gives, so the noise each run sees
  // differs; ten consistent measurements (instead of five) keep one run's scatter inside
  // the bounds.
  msg::Command start;
  start.kind(msg::CMD_START_EXPERIMENT);
  start.half_periods_required(10);
  ASSERT_TRUE(accepted(client.send(start))) << agent_log();
  const auto running = client.wait_for(
      client.telemetry_r, [](auto& t) { return t.mode() == msg::MODE_SELF_OSCILLATION; }, 5s);
  ASSERT_TRUE(running.has_value());
  EXPECT_NE(running->relay_state(), msg::RELAY_OFF);

  const auto proposal = client.wait_for(
      client.proposal_r, [](auto& p) { return p.state() == msg::PROPOSAL_PENDING; }, 30s);
  ASSERT_TRUE(proposal.has_value()) << agent_log();
  // Designed from the refined fit, against the simulated truth (config/charlie.json
  // simulation); the paper's DF beside it shows its bias on this servo.
  EXPECT_EQ(proposal->method(), msg::METHOD_REFINED) << proposal->fit().warning();
  EXPECT_NEAR(proposal->inertia() / 285.51, 1.0, 0.05);
  EXPECT_NEAR(proposal->quadratic_drag() / 1140.4, 1.0, 0.15);
  EXPECT_NEAR(proposal->bias_torque(), 1.0996, 0.02 * 36.0 * rad(25.0));
  EXPECT_DOUBLE_EQ(proposal->refined().inertia().value(), proposal->inertia());
  EXPECT_LT(proposal->refined().inertia().lower95(), proposal->inertia());
  EXPECT_GT(proposal->refined().inertia().upper95(), proposal->inertia());
  EXPECT_TRUE(proposal->paper_df().available());
  EXPECT_FALSE(proposal->paper_df().has_intervals());
  EXPECT_GT(proposal->paper_df().inertia().value() / 285.51, 1.10);
  EXPECT_TRUE(proposal->corrected_df().available());
  EXPECT_LT(proposal->fit().nrmse(), 0.15);
  EXPECT_DOUBLE_EQ(proposal->refined().gains().k_i(), proposal->gains().k_i());
  EXPECT_NE(agent_log().find(" ms of CPU"), std::string::npos) << agent_log();
  // Predicted by simulating the loop (servo, compass, KF): G_m's 14.7 s within 5 %.
  EXPECT_FALSE(proposal->predicted_kf().nominal());
  EXPECT_TRUE(proposal->predicted_kf().stable()) << proposal->predicted_kf().warning();
  EXPECT_NEAR(proposal->predicted_first_max_s(), 14.7, 0.05 * 14.7);
  EXPECT_LE(proposal->predicted_overshoot(), 0.02);
  const std::uint32_t id = proposal->proposal_id();

  // The experiment ended in heading hold on the old gains.
  const auto hold = client.wait_for(
      client.telemetry_r, [](auto& t) { return t.mode() == msg::MODE_HEADING_HOLD; }, 5s);
  ASSERT_TRUE(hold.has_value());

  const auto wrong = client.decide(msg::CMD_APPROVE_PROPOSAL, id + 1);
  ASSERT_TRUE(wrong.has_value());
  EXPECT_EQ(wrong->result(), msg::RESULT_REJECTED);
  EXPECT_NE(wrong->reason().find("unknown proposal"), std::string::npos) << wrong->reason();

  const auto ok = client.decide(msg::CMD_APPROVE_PROPOSAL, id);
  ASSERT_TRUE(accepted(ok)) << (ok ? ok->reason() : "no ack");
  const auto active = client.wait_for(
      client.gains_r, [&](auto& g) { return g.source_proposal_id() == id; }, 5s);
  ASSERT_TRUE(active.has_value());
  EXPECT_DOUBLE_EQ(active->gains().k_i(), proposal->gains().k_i());
  EXPECT_DOUBLE_EQ(active->gains().k_d(), proposal->gains().k_d());

  const auto again = client.decide(msg::CMD_REJECT_PROPOSAL, id);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->result(), msg::RESULT_REJECTED);
  EXPECT_NE(again->reason().find("already approved"), std::string::npos) << again->reason();

  // The validation step on the approved gains: running, then judged against the band the
  // proposal carried. (Whether this one run lands inside is the wave draw's: the supervisor
  // tests assert the verdicts on fixed seeds, helmtune-study --validation the rates.)
  EXPECT_TRUE(proposal->predicted_kf().band_available()) << proposal->predicted_kf().band_warning();
  EXPECT_TRUE(proposal->predicted_kf().band_from_intervals());
  EXPECT_LE(proposal->predicted_kf().first_max_ratio_low(),
            proposal->predicted_kf().first_max_ratio());
  EXPECT_GE(proposal->predicted_kf().first_max_ratio_high(),
            proposal->predicted_kf().first_max_ratio());
  msg::Command validate;
  validate.kind(msg::CMD_VALIDATE_STEP);
  // From a settled hold on the new gains (the agent refuses before: validation.settle_s).
  const double now_s = hold->loop_time_s();
  client.wait_for(
      client.telemetry_r, [&](auto& t) { return t.loop_time_s() > now_s + 40.0; }, 10s);
  ASSERT_TRUE(accepted(client.send(validate))) << agent_log();
  const auto running_v = client.wait_for(
      client.gains_r, [](auto& g) { return g.validation().state() == msg::VALIDATION_RUNNING; },
      5s);
  ASSERT_TRUE(running_v.has_value()) << agent_log();
  EXPECT_EQ(running_v->source_proposal_id(), id);
  EXPECT_NEAR(running_v->validation().step_rad(), rad(30.0), 1e-9);
  EXPECT_EQ(running_v->since_ns(), active->since_ns());  // the gains did not change
  const auto judged = client.wait_for(
      client.gains_r,
      [](auto& g) {
        return g.validation().state() == msg::VALIDATION_INSIDE ||
               g.validation().state() == msg::VALIDATION_OUTSIDE;
      },
      20s);
  ASSERT_TRUE(judged.has_value()) << agent_log();
  const msg::StepValidation& v = judged->validation();
  EXPECT_GT(v.first_max_ratio().measured(), 0.6) << v.summary();  // reported, not judged
  EXPECT_LT(v.first_max_ratio().measured(), 2.5) << v.summary();
  EXPECT_NEAR(v.rise_ratio().measured(), proposal->predicted_kf().rise_ratio(), 0.3) << v.summary();
  EXPECT_LT(v.overshoot().measured(), 0.10) << v.summary();
  EXPECT_NE(v.summary().find("the band"), std::string::npos) << v.summary();
  EXPECT_EQ(v.state() == msg::VALIDATION_INSIDE, v.overshoot().inside() && v.rise_ratio().inside());

  // SIGTERM: rudder centred, clean exit; the restart comes back on the approved gains.
  EXPECT_EQ(stop_agent(SIGTERM), 0) << agent_log();
  EXPECT_NE(agent_log().find("stopped by signal Terminated: rudder centred"), std::string::npos)
      << agent_log();

  // The black box holds the trial: every command this client sent, an ack for each, the
  // proposal in both states, telemetry without gaps, and the config in the header.
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir_ / "logs")) files.push_back(e.path());
  ASSERT_EQ(files.size(), 1u);
  helmtune::mcap::Reader log;
  log.open(files[0]);
  EXPECT_TRUE(log.used_summary());
  EXPECT_TRUE(log.warnings().empty());
  std::map<std::string, std::uint16_t> channel;
  for (const auto& [cid, ch] : log.channels()) channel[ch.topic] = cid;
  ASSERT_EQ(log.metadata().size(), 1u);
  EXPECT_EQ(log.metadata()[0].metadata.at("vehicle_id"), vehicle_);
  EXPECT_NE(log.metadata()[0].metadata.at("config").find("\"recording\""), std::string::npos);
  std::set<std::uint64_t> commands, acks;
  std::vector<msg::ProposalState> proposal_states;
  std::uint32_t last_seq = 0;
  std::uint64_t telemetry = 0, gaps = 0;
  for (const helmtune::mcap::Message& m : log.read_messages()) {
    if (m.channel_id == channel["helmtune/command"]) {
      msg::Command c;
      ASSERT_TRUE(tp::from_cdr(m.data.data(), m.data.size(), c));
      if (c.sender() == "test-ground") commands.insert(c.command_id());
    } else if (m.channel_id == channel["helmtune/command_ack"]) {
      msg::CommandAck a;
      ASSERT_TRUE(tp::from_cdr(m.data.data(), m.data.size(), a));
      if (a.sender() == "test-ground") acks.insert(a.command_id());
    } else if (m.channel_id == channel["helmtune/proposal"]) {
      msg::GainsProposal p;
      ASSERT_TRUE(tp::from_cdr(m.data.data(), m.data.size(), p));
      proposal_states.push_back(p.state());
    } else if (m.channel_id == channel["helmtune/telemetry"]) {
      msg::Telemetry t;
      ASSERT_TRUE(tp::from_cdr(m.data.data(), m.data.size(), t));
      if (telemetry++ > 0 && t.seq() != last_seq + 1) ++gaps;
      last_seq = t.seq();
    }
  }
  EXPECT_EQ(commands.size(), 6u);  // heading, start, wrong approve, approve, reject, validate
  EXPECT_EQ(acks, commands);
  // Pending, then pending while the approved gains are saved, then approved.
  EXPECT_EQ(proposal_states,
            (std::vector<msg::ProposalState>{msg::PROPOSAL_PENDING, msg::PROPOSAL_PENDING,
                                             msg::PROPOSAL_APPROVED}));
  EXPECT_GT(telemetry, 400u);
  EXPECT_EQ(gaps, 0u);

  // The independent reader, the official @mcap/core, sees the same file.
  ASSERT_EQ(helmtune::mcap_ts::ensure_mcap_core(HELMTUNE_MCAP_TS_DIR), "");
  const auto [status, out] = helmtune::mcap_ts::run(
      "node " + helmtune::mcap_ts::quote(std::string(HELMTUNE_MCAP_TS_DIR) + "/read_mcap.mjs") +
      " " + helmtune::mcap_ts::quote(files[0].string()));
  ASSERT_EQ(status, 0) << out;
  const nlohmann::json official = nlohmann::json::parse(out).at("indexed");
  EXPECT_EQ(official.at("used_summary"), true);
  ASSERT_EQ(official.at("channels").size(), 11u);
  for (const auto& c : official.at("channels")) {
    EXPECT_EQ(c.at("message_encoding"), "cdr");
    EXPECT_EQ(c.at("schema_name").get<std::string>().rfind("helmtune::msg::", 0), 0u);
  }
  for (const auto& sc : official.at("schemas")) EXPECT_EQ(sc.at("encoding"), "omgidl");
  // A channel without messages has no count in the statistics (nor in the official reader's).
  const auto& counts = log.statistics().channel_message_counts;
  for (const auto& [topic, cid] : channel) {
    const long long ours = counts.count(cid) ? static_cast<long long>(counts.at(cid)) : 0;
    EXPECT_EQ(official.at("message_counts").value(topic, 0LL), ours) << topic;
    EXPECT_GT(ours, 0) << topic << " has no message";
  }
  start_agent(40.0);
  Client late(vehicle_, "late-ground");
  const auto restored = late.wait_for(
      late.gains_r, [](auto&) { return true; }, 10s);
  ASSERT_TRUE(restored.has_value()) << agent_log();
  EXPECT_EQ(restored->source_proposal_id(), id);
  EXPECT_DOUBLE_EQ(restored->gains().k_i(), proposal->gains().k_i());

  // REVERT after the first approval: the configured gains, acked once on disk, and still in
  // force after another restart.
  ASSERT_TRUE(late.wait_matched()) << agent_log();
  msg::Command revert;
  revert.kind(msg::CMD_REVERT_GAINS);
  const auto reverted = late.send(revert);
  ASSERT_TRUE(accepted(reverted)) << (reverted ? reverted->reason() : "no ack") << agent_log();
  EXPECT_EQ(reverted->reason(), "configured gains in force");
  const auto configured = late.wait_for(
      late.gains_r, [](auto& g) { return g.source_proposal_id() == 0; }, 5s);
  ASSERT_TRUE(configured.has_value()) << agent_log();
  EXPECT_DOUBLE_EQ(configured->gains().k_i(), 18.225);  // config/charlie.json initial_gains
  const auto nothing = late.send(revert);
  ASSERT_TRUE(nothing.has_value());
  EXPECT_EQ(nothing->result(), msg::RESULT_REJECTED);
  EXPECT_EQ(nothing->reason(), "the configured gains are in force: nothing to revert");
  EXPECT_EQ(stop_agent(SIGTERM), 0) << agent_log();
  start_agent(40.0);
  Client after(vehicle_, "after-ground");
  const auto kept = after.wait_for(
      after.gains_r, [](auto&) { return true; }, 10s);
  ASSERT_TRUE(kept.has_value()) << agent_log();
  EXPECT_EQ(kept->source_proposal_id(), 0u);
  EXPECT_DOUBLE_EQ(kept->gains().k_i(), 18.225);
}

// A recorded trial with a heading hold on each estimator: helmtune-log report finds both
// segments and the KF rudder is quieter over the upper half-band (Fig. 8).
// A slow radio: telemetry_rate_hz 2 of the 8 Hz loop. The link carries every 4th step (and
// each step with an answer or an event), the black box every step, seq counting steps.
TEST_F(AgentFixture, ThinnedTelemetryOnTheLinkAndEveryStepInTheRecording) {
  config_["telemetry_rate_hz"] = 2.0;
  start_agent(10.0);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  ASSERT_TRUE(accepted(client.heading(90.0)));
  std::vector<msg::Telemetry> seen;
  const auto end = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < end &&
         (seen.empty() || seen.back().loop_time_s() < 40.0)) {
    for (const msg::Telemetry& t : client.telemetry_r.take_all()) seen.push_back(t);
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_GE(seen.size(), 20u) << agent_log();
  const double span_s = seen.back().loop_time_s() - seen.front().loop_time_s();
  ASSERT_GT(span_s, 20.0);
  const double rate_hz = static_cast<double>(seen.size() - 1) / span_s;
  EXPECT_GT(rate_hz, 1.8);
  EXPECT_LT(rate_hz, 2.6);  // 2 Hz, plus the few steps with an answer or an event
  std::size_t off_stride = 0;
  for (std::size_t i = 1; i < seen.size(); ++i) {
    const std::uint32_t step = seen[i].seq() - seen[i - 1].seq();
    EXPECT_GE(step, 1u);
    EXPECT_LE(step, 8u);  // on loopback nothing is lost: at most a stride after an extra one
    if (step != 4u) ++off_stride;
  }
  EXPECT_LE(off_stride, 8u);
  std::printf(
      "telemetry on the link at telemetry_rate_hz 2: %.2f Hz over %.0f s, %zu of %zu "
      "steps off the stride of 4\n",
      rate_hz, span_s, off_stride, seen.size() - 1);
  ASSERT_EQ(stop_agent(SIGTERM), 0) << agent_log();

  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir_ / "logs")) files.push_back(e.path());
  ASSERT_EQ(files.size(), 1u);
  helmtune::mcap::Reader log;
  log.open(files[0]);
  std::uint16_t telemetry_channel = 0;
  for (const auto& [cid, ch] : log.channels()) {
    if (ch.topic == "helmtune/telemetry") telemetry_channel = cid;
  }
  std::uint32_t last_seq = 0;
  std::uint64_t recorded = 0, gaps = 0;
  for (const helmtune::mcap::Message& m : log.read_messages()) {
    if (m.channel_id != telemetry_channel) continue;
    msg::Telemetry t;
    ASSERT_TRUE(tp::from_cdr(m.data.data(), m.data.size(), t));
    if (recorded > 0 && t.seq() != last_seq + 1) ++gaps;
    last_seq = t.seq();
    ++recorded;
  }
  EXPECT_EQ(gaps, 0u);  // every step recorded
  EXPECT_GT(recorded, 8u * 40u);
  std::printf("recorded: %llu telemetry samples, no gap\n",
              static_cast<unsigned long long>(recorded));
}

TEST_F(AgentFixture, RecordedTrialReportShowsTheKalmanRudderQuieter) {
  start_agent(40.0);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  ASSERT_TRUE(accepted(client.heading(90.0)));
  double t = 0.0;
  auto hold_until = [&](double loop_time_s) {
    const auto reached = client.wait_for(
        client.telemetry_r, [&](auto& m) { return m.loop_time_s() > loop_time_s; }, 20s);
    ASSERT_TRUE(reached.has_value()) << agent_log();
    t = reached->loop_time_s();
  };
  hold_until(40.0);
  for (const msg::Estimator e : {msg::ESTIMATOR_EULER_BACKWARD, msg::ESTIMATOR_KALMAN}) {
    msg::Command c;
    c.kind(msg::CMD_SET_ESTIMATOR);
    c.estimator(e);
    ASSERT_TRUE(accepted(client.send(c)));
    hold_until(t + 100.0);
  }
  ASSERT_EQ(stop_agent(SIGTERM), 0) << agent_log();
  std::vector<fs::path> files;
  for (const auto& f : fs::directory_iterator(dir_ / "logs")) files.push_back(f.path());
  ASSERT_EQ(files.size(), 1u);

  const fs::path out = dir_ / "report";
  const auto [status, text] = helmtune::mcap_ts::run(
      std::string(HELMTUNE_LOG) + " report " + helmtune::mcap_ts::quote(files[0].string()) +
      " --out " + helmtune::mcap_ts::quote(out.string()) + " 2>&1");
  ASSERT_EQ(status, 0) << text;
  std::smatch eb, kf;
  ASSERT_TRUE(std::regex_search(text, eb, std::regex(R"(EB ([0-9.eE+-]+) deg\^2/Hz)"))) << text;
  ASSERT_TRUE(std::regex_search(text, kf, std::regex(R"(KF ([0-9.eE+-]+) deg\^2/Hz)"))) << text;
  EXPECT_LT(std::stod(kf[1].str()), 0.5 * std::stod(eb[1].str())) << text;
  // The heading with its rudder panel, each estimator's hold (Figs. 6-7), their PSD (Fig. 8).
  for (const char* f :
       {"index.html", "heading.svg", "hold_EB_01.svg", "hold_KF_01.svg", "rudder_psd.svg"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f << "\n" << text;
  }
}

TEST_F(AgentFixture, RejectionAndStaleApprovalAreRefusedWithReasons) {
  start_agent(40.0);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  ASSERT_TRUE(accepted(client.heading(10.0)));
  const auto r = client.decide(msg::CMD_APPROVE_PROPOSAL, 5);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->result(), msg::RESULT_REJECTED);
  EXPECT_NE(r->reason().find("no proposal has been made"), std::string::npos) << r->reason();

  ASSERT_TRUE(accepted(client.send(msg::CMD_START_EXPERIMENT)));
  const auto p1 = client.wait_for(
      client.proposal_r, [](auto& p) { return p.state() == msg::PROPOSAL_PENDING; }, 30s);
  ASSERT_TRUE(p1.has_value()) << agent_log();
  ASSERT_TRUE(accepted(client.decide(msg::CMD_REJECT_PROPOSAL, p1->proposal_id())));
  const auto rejected = client.wait_for(
      client.proposal_r, [](auto& p) { return p.state() == msg::PROPOSAL_REJECTED; }, 5s);
  ASSERT_TRUE(rejected.has_value());
  const auto stale = client.decide(msg::CMD_APPROVE_PROPOSAL, p1->proposal_id());
  ASSERT_TRUE(stale.has_value());
  EXPECT_EQ(stale->result(), msg::RESULT_REJECTED);
  EXPECT_NE(stale->reason().find("already rejected"), std::string::npos) << stale->reason();

  msg::Command bad;
  bad.kind(msg::CMD_SET_HEADING);
  bad.heading_rad(rad(400.0));
  const auto out_of_range = client.send(bad);
  ASSERT_TRUE(out_of_range.has_value());
  EXPECT_EQ(out_of_range->result(), msg::RESULT_REJECTED);
  EXPECT_NE(out_of_range->reason().find("value out of range"), std::string::npos);
}

TEST_F(AgentFixture, KilledGroundStationMakesTheExperimentAbort) {
  start_agent(4.0);  // the link is judged on the wall clock: 2 s without a ground station
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  ASSERT_TRUE(accepted(client.heading(10.0)));
  ASSERT_TRUE(accepted(client.send(msg::CMD_START_EXPERIMENT)));
  const auto t0 = std::chrono::steady_clock::now();
  // The ground station goes silent (as if killed): no more heartbeats.
  const auto aborted = client.wait_for(
      client.ident_r, [](auto& s) { return s.phase() == msg::PHASE_ABORTED; }, 10s, false);
  ASSERT_TRUE(aborted.has_value()) << agent_log();
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GT(waited, 1.5);
  EXPECT_LT(waited, 5.0);
  EXPECT_NE(aborted->reason().find("no ground station heard"), std::string::npos)
      << aborted->reason();
  const auto hold = client.wait_for(
      client.telemetry_r, [](auto& t) { return t.mode() == msg::MODE_HEADING_HOLD; }, 5s, false);
  EXPECT_TRUE(hold.has_value());
}

TEST_F(AgentFixture, BadConfigStopsTheAgentBeforeItStartsNamingTheKey) {
  nlohmann::json bad = config_;
  bad["compass"]["rate_hz"] = 0;
  start_agent(1.0, write_config(bad, "bad.json"));
  int status = 0;
  ASSERT_EQ(waitpid(pid_, &status, 0), pid_);
  pid_ = -1;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(agent_log().find("compass.rate_hz"), std::string::npos) << agent_log();
}

// Runs helmtune-ctl with `args`; returns its exit status and its standard output.
std::pair<int, std::string> run_ctl(const std::string& args) {
  const std::string command = std::string(HELMTUNE_CTL) + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return {-1, ""};
  std::string out;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) out += buffer;
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

// One participant floods the command topic at thousands of commands per second while an
// operator sends 6: each of the 6 is answered, and the agent counts what it dropped.
TEST_F(AgentFixture, FloodFromAnotherSenderDoesNotLoseTheOperatorsCommands) {
  start_agent(1.0);  // the loop reads commands at 8 Hz of wall time
  Client op(vehicle_, "operator");
  ASSERT_TRUE(op.wait_matched()) << agent_log();
  op.heartbeat();

  const tp::Node flood_node(tp::station_options(test_domain(), "flooder"));
  tp::Writer<msg::Command> flood_w(flood_node);
  ASSERT_TRUE(flood_w.wait_for_matched(1, 10s));
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> flooded{0};
  std::thread flooding([&] {
    msg::Command c;
    c.vehicle_id(vehicle_);
    c.sender("flooder");
    c.session(99);
    c.kind(msg::CMD_SET_HEADING);
    c.heading_rad(rad(10.0));
    for (std::uint64_t id = 1; !stop; ++id) {
      c.command_id(id);
      c.stamp_ns(mono_ns());
      flood_w.write(c);
      flooded = id;
      if (id % 50 == 0) std::this_thread::sleep_for(10ms);  // about 5000 per second
    }
  });
  std::this_thread::sleep_for(500ms);
  const auto t0 = std::chrono::steady_clock::now();
  int answered = 0;
  for (int i = 0; i < 6; ++i) {
    const auto ack = op.heading(20.0 + 10.0 * i);
    if (accepted(ack)) ++answered;
    op.heartbeat();
  }
  const double op_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stop = true;
  flooding.join();
  const double rate = static_cast<double>(flooded.load()) / (op_s + 0.5);
  EXPECT_EQ(answered, 6) << agent_log();
  EXPECT_GT(rate, 1000.0);

  const auto status = op.wait_for(
      op.status_r, [](auto& st) { return st.commands_dropped() > 0; }, 5s);
  ASSERT_TRUE(status.has_value()) << agent_log();
  const auto event = op.wait_for(
      op.event_r,
      [](auto& e) { return e.source() == "commands" && e.severity() == msg::EVENT_WARNING; }, 5s);
  ASSERT_TRUE(event.has_value()) << agent_log();
  EXPECT_NE(event->text().find("flooder"), std::string::npos) << event->text();
  std::printf(
      "flood: %llu commands at %.0f/s; operator 6 of 6 answered; the agent received "
      "%llu, dropped %llu\n",
      static_cast<unsigned long long>(flooded.load()), rate,
      static_cast<unsigned long long>(status->commands_received()),
      static_cast<unsigned long long>(status->commands_dropped()));
}

// The same (sender, session, command_id) with other content is refused; a true repeat gets
// the first reply again. Through helmtune-ctl, whose exit code says what the agent did.
TEST_F(AgentFixture, ReusedCommandIdWithDifferentContentIsRejectedAndCtlExits1) {
  start_agent(40.0);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  const std::string common = "--domain " + std::to_string(test_domain()) + " --vehicle " +
                             vehicle_ + " --sender scripted --session 77 --command-id 1 ";
  const auto first = run_ctl(common + "heading 10");
  EXPECT_EQ(first.first, 0) << first.second << agent_log();
  EXPECT_EQ(first.second, "ACCEPTED SET_HEADING id=1\n");
  const auto again = run_ctl(common + "heading 10");
  EXPECT_EQ(again.first, 0) << again.second;
  const auto reused = run_ctl(common + "heading 20");
  EXPECT_EQ(reused.first, 1) << reused.second;
  EXPECT_NE(reused.second.find("REJECTED SET_HEADING id=1: command_id 1 reused with different "
                               "content"),
            std::string::npos)
      << reused.second;
  const auto held = client.wait_for(
      client.telemetry_r, [](auto& t) { return t.mode() == msg::MODE_HEADING_HOLD; }, 5s);
  ASSERT_TRUE(held.has_value());
  EXPECT_NEAR(held->reference_rad(), rad(10.0), 1e-9);  // executed once, never the 20 deg
  const auto status = client.wait_for(
      client.status_r,
      [](auto& st) { return st.commands_duplicate() >= 1 && st.commands_rejected() >= 1; }, 5s);
  EXPECT_TRUE(status.has_value());
}

// A command that arrives 10 s after it was sent (say, after a link outage) is not executed.
TEST_F(AgentFixture, CommandOlderThanTheAgeLimitIsExpired) {
  start_agent(40.0);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  ASSERT_TRUE(accepted(client.heading(10.0)));  // fresh: sets the clock offset
  msg::Command stale;
  stale.kind(msg::CMD_SET_HEADING);
  stale.heading_rad(rad(200.0));
  stale.command_id(client.last_id() + 1);
  stale.stamp_ns(mono_ns() - 10'000'000'000);
  const auto ack = client.send_as_is(stale);
  ASSERT_TRUE(ack.has_value()) << agent_log();
  EXPECT_EQ(ack->result(), msg::RESULT_EXPIRED) << ack->reason();
  EXPECT_NE(ack->reason().find("beyond the limit of 3 s"), std::string::npos) << ack->reason();
  // Telemetry well after the refusal still holds the first heading.
  const double after = client
                           .wait_for(
                               client.telemetry_r, [](auto&) { return true; }, 5s)
                           .value_or(msg::Telemetry{})
                           .loop_time_s();
  const auto t = client.wait_for(
      client.telemetry_r, [&](auto& m) { return m.loop_time_s() > after + 2.0; }, 5s);
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->mode(), msg::MODE_HEADING_HOLD);
  EXPECT_NEAR(t->reference_rad(), rad(10.0), 1e-9);  // not executed
  const auto status = client.wait_for(
      client.status_r, [](auto& st) { return st.commands_expired() >= 1; }, 5s);
  ASSERT_TRUE(status.has_value()) << agent_log();
  EXPECT_GE(status->heartbeats_received(), 1u);
  EXPECT_GE(status->senders_tracked(), 1u);
}

}  // namespace

// The limits are latched: a station that joins after the agent published them (at start,
// before its first telemetry) still receives them. The agent refuses a time limit below
// their minimum naming it, helmtune-ctl limits prints them, and the black box holds them.
TEST_F(AgentFixture, LimitsReachALateStationAndAreRecorded) {
  start_agent(40.0);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  ASSERT_TRUE(client
                  .wait_for(
                      client.telemetry_r, [](auto&) { return true; }, 10s)
                  .has_value());

  const tp::Node late(tp::station_options(test_domain(), "late-station"));
  tp::Reader<msg::AgentLimits> limits_r(late);
  const auto limits = client.wait_for(
      limits_r, [](auto&) { return true; }, 10s);
  ASSERT_TRUE(limits.has_value()) << agent_log();
  EXPECT_NEAR(limits->rudder_max_rad(), rad(35.0), 1e-12);
  EXPECT_NEAR(limits->safety_band_rad(), rad(60.0), 1e-12);
  EXPECT_NEAR(limits->relay_default_rad(), rad(25.0), 1e-12);
  EXPECT_NEAR(limits->hysteresis_min_rad(), rad(1.5), 1e-12);
  EXPECT_EQ(limits->half_periods_default(), 5u);
  EXPECT_DOUBLE_EQ(limits->time_limit_min_s(), 30.0);
  EXPECT_DOUBLE_EQ(limits->time_limit_max_s(), 3600.0);
  EXPECT_DOUBLE_EQ(limits->ground_link_timeout_s(), 2.0);  // the fixture's
  EXPECT_EQ(limits->manual_link_loss(), "heading_hold");
  EXPECT_EQ(limits->heading_hold_link_loss(), "continue");

  ASSERT_TRUE(accepted(client.heading(0.0)));
  msg::Command start;
  start.kind(msg::CMD_START_EXPERIMENT);
  start.time_limit_s(0.001);
  const auto refused = client.send(start);
  ASSERT_TRUE(refused.has_value());
  EXPECT_EQ(refused->result(), msg::RESULT_REJECTED);
  EXPECT_EQ(refused->reason(),
            "value out of range: time_limit_s must be in [30, 3600] s, got 0.001");

  const std::string where =
      "--domain " + std::to_string(test_domain()) + " --vehicle " + vehicle_ + " ";
  const auto [json_status, json_text] = run_ctl(where + "limits --json");
  ASSERT_EQ(json_status, 0) << json_text;
  const nlohmann::json j = nlohmann::json::parse(json_text);
  EXPECT_EQ(j["topic"], "limits");
  EXPECT_EQ(j["vehicle_id"], vehicle_);
  EXPECT_DOUBLE_EQ(j["time_limit_min_s"].get<double>(), 30.0);
  EXPECT_NEAR(j["hysteresis_min_rad"].get<double>(), rad(1.5), 1e-12);
  const auto [line_status, line] = run_ctl(where + "limits");
  ASSERT_EQ(line_status, 0) << line;
  EXPECT_NE(line.find(" relay_deg=25.00 relay_range_deg=(0.00,35.00] hysteresis_deg=10.00 "
                      "hysteresis_range_deg=[1.50,60.00) half_periods=5 half_periods_range=[2,50] "
                      "time_limit_s=300.0 time_limit_range_s=[30.0,3600.0] "),
            std::string::npos)
      << line;

  ASSERT_EQ(stop_agent(SIGTERM), 0) << agent_log();
  const auto recorded_limits = recorded<msg::AgentLimits>(dir_ / "logs", "helmtune/limits");
  ASSERT_EQ(recorded_limits.size(), 1u);
  EXPECT_EQ(recorded_limits[0].vehicle_id(), vehicle_);
  EXPECT_DOUBLE_EQ(recorded_limits[0].time_limit_min_s(), 30.0);
  EXPECT_NEAR(recorded_limits[0].hysteresis_min_rad(), rad(1.5), 1e-12);
  // Before the first telemetry in the black box too.
  const auto telemetry = recorded<msg::Telemetry>(dir_ / "logs", "helmtune/telemetry");
  ASSERT_FALSE(telemetry.empty());
  EXPECT_LE(recorded_limits[0].stamp_ns(), telemetry.front().stamp_ns());
}
