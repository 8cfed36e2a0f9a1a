// helmtune-log on a synthetic recording: info figures, CSV export, the report's PSD, errors
// on bad and truncated files, and replay onto a live DDS reader.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <unistd.h>
#include <algorithm>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "csv.hpp"
#include "fields.hpp"
#include "helmtune/recording/recorder.hpp"
#include "helmtune/test_support/dds_domain.hpp"
#include "helmtune/test_support/mcap_core.hpp"
#include "helmtune/test_support/process.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/test_support/shell.hpp"
#include "helmtune/transport/transport.hpp"
#include "log_core.hpp"

namespace helmtune::log {
namespace {

namespace fs = std::filesystem;
namespace ts = helmtune::test_support;
using test::read_csv;
using test::split_csv_line;

constexpr std::uint64_t kT0 = 1'765'000'000'000'000'000;  // Dec 2025, ns since the epoch
constexpr std::uint64_t kStepNs = 125'000'000;            // 8 Hz
constexpr std::uint32_t kTelemetryCount = 1600;           // 200 s
constexpr double kDeg = std::numbers::pi / 180.0;

std::uint64_t at(double t_s) { return kT0 + static_cast<std::uint64_t>(std::llround(t_s * 1e9)); }

std::string vehicle() { return "logtest-" + std::to_string(getpid()); }

double heading_at(std::uint32_t i) { return 1.5 + 0.1 * std::sin(0.01 * i); }

// 0-80 s heading hold on EB with a noisy rudder, 80-110 s the relay experiment, 110-200 s
// heading hold on KF with a smooth rudder; experiment 1 identified, proposal 7 approved.
fs::path make_recording(const fs::path& dir) {
  recording::RecorderOptions o;
  o.directory = dir;
  o.vehicle_id = vehicle();
  o.min_free_bytes = 1;
  o.queue_capacity = 100000;
  o.header = {{"vehicle_id", vehicle()}, {"agent_version", "0.1.0-test"}, {"config", "{}"}};
  recording::Recorder rec(o);

  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 2.0 * kDeg);
  for (std::uint32_t i = 0; i < kTelemetryCount; ++i) {
    const double t = 0.125 * i;
    msg::Telemetry m;
    m.vehicle_id(vehicle());
    m.stamp_ns(static_cast<std::int64_t>(i) * 125'000'000);
    m.loop_time_s(t);
    m.seq(i);
    m.heading_rad(heading_at(i));
    m.reference_rad(1.5);
    m.rudder_max_rad(35.0 * kDeg);
    if (t < 80.0) {
      m.mode(msg::MODE_HEADING_HOLD);
      m.estimator(msg::ESTIMATOR_EULER_BACKWARD);
      m.rudder_cmd_rad(noise(rng));
    } else if (t < 110.0) {
      m.mode(msg::MODE_SELF_OSCILLATION);
      m.estimator(msg::ESTIMATOR_EULER_BACKWARD);
      const bool high = static_cast<int>((t - 80.0) / 5.0) % 2 == 0;
      m.relay_state(high ? msg::RELAY_HIGH : msg::RELAY_LOW);
      m.rudder_cmd_rad((high ? 20.0 : -20.0) * kDeg);
      m.relay_output_rad(20.0 * kDeg);
      m.relay_hysteresis_rad(5.0 * kDeg);
    } else {
      m.mode(msg::MODE_HEADING_HOLD);
      m.estimator(msg::ESTIMATOR_KALMAN);
      m.rudder_cmd_rad(3.0 * kDeg * std::sin(2.0 * std::numbers::pi * 0.05 * t));
    }
    rec.record(m, at(t));
  }
  for (int k = 0; k < 200; ++k) {
    msg::AgentStatus s;
    s.vehicle_id(vehicle());
    s.version("0.1.0-test");
    s.uptime_s(k);
    rec.record(s, at(k + 0.5));
  }
  for (std::uint32_t k = 0; k <= 5; ++k) {
    msg::IdentificationStatus s;
    s.vehicle_id(vehicle());
    s.experiment_id(1);
    s.half_periods_collected(k);
    s.half_periods_required(4);
    s.phase(k < 4 ? msg::PHASE_COLLECTING : k == 4 ? msg::PHASE_CONVERGED : msg::PHASE_IDENTIFIED);
    rec.record(s, at(80.0 + 5.0 * k + 0.01));
  }
  msg::GainsProposal p;
  p.vehicle_id(vehicle());
  p.proposal_id(7);
  p.experiment_id(1);
  p.inertia(12.5);
  p.quadratic_drag(3.25);
  p.bias_torque(0.75);
  p.gains().k_i(0.125);
  p.state(msg::PROPOSAL_PENDING);
  rec.record(p, at(105.5));
  p.state(msg::PROPOSAL_APPROVED);
  rec.record(p, at(150.02));
  msg::ActiveGains g;
  g.vehicle_id(vehicle());
  rec.record(g, at(0.001));
  g.source_proposal_id(7);
  g.gains().k_i(0.125);
  rec.record(g, at(150.03));
  const std::pair<double, msg::CommandKind> commands[] = {{1.0, msg::CMD_SET_HEADING},
                                                          {80.0, msg::CMD_START_EXPERIMENT},
                                                          {150.0, msg::CMD_APPROVE_PROPOSAL}};
  std::uint64_t id = 1;
  for (const auto& [t, kind] : commands) {
    msg::Command c;
    c.vehicle_id(vehicle());
    c.command_id(id);
    c.sender("desk, \"A\"");
    c.kind(kind);
    c.proposal_id(kind == msg::CMD_APPROVE_PROPOSAL ? 7 : 0);
    rec.record(c, at(t));
    msg::CommandAck a;
    a.vehicle_id(vehicle());
    a.command_id(id++);
    a.sender(c.sender());
    a.kind(kind);
    a.result(msg::RESULT_ACCEPTED);
    rec.record(a, at(t + 0.005));
  }
  msg::Heartbeat h;
  h.vehicle_id(vehicle());
  h.sender("desk, \"A\"");
  h.session(12);
  rec.record(h, at(0.5));
  msg::AgentEvent e;
  e.vehicle_id(vehicle());
  e.severity(msg::EVENT_WARNING);
  e.source("commands");
  e.text("3 commands dropped");
  rec.record(e, at(2.0));
  msg::AgentLimits l;
  l.vehicle_id(vehicle());
  l.rudder_max_rad(35.0 * kDeg);
  l.hysteresis_min_rad(1.5 * kDeg);
  l.half_periods_max(50);
  l.time_limit_min_s(30.0);
  l.manual_link_loss("heading_hold");
  rec.record(l, at(0.002));
  rec.close();
  return rec.status().files.at(0);
}

// helmtune-log with `args`, stderr with stdout.
ts::RunResult run(const std::string& args) {
  return ts::run(std::string(HELMTUNE_LOG) + " " + args + " 2>&1");
}

std::vector<std::string> read_lines(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

class LogTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ts::ScratchDir("helmtune-log");
    file_ = new fs::path(make_recording(dir_->path() / "rec"));
  }
  static void TearDownTestSuite() {
    delete file_;
    delete dir_;
  }
  static const TopicInfo& topic(const LogInfo& info, const std::string& name) {
    for (const TopicInfo& t : info.topics) {
      if (t.topic == name) return t;
    }
    static const TopicInfo none;
    ADD_FAILURE() << "no topic " << name;
    return none;
  }

  static ts::ScratchDir* dir_;
  static fs::path* file_;
};

ts::ScratchDir* LogTest::dir_ = nullptr;
fs::path* LogTest::file_ = nullptr;

// The columns come from the one description of the messages: every field of every struct,
// nested ones dotted, the devices up to the IDL's bound, angles renamed by their unit.
TEST(ExportColumns, EveryFieldOfTheDescriptionWithDevicesRecorderAndDegreesByUnit) {
  using transport::MessageType;
  const auto has = [](const std::vector<std::string>& header, const std::string& name) {
    return std::find(header.begin(), header.end(), name) != header.end();
  };
  const std::vector<std::string> status = csv_header(MessageType::kAgentStatus);
  EXPECT_EQ(status.size(), 4u + 28u + 8u * 7u + 8u);  // leading, scalars, devices, recorder
  EXPECT_TRUE(has(status, "devices[0].name"));
  EXPECT_TRUE(has(status, "devices[7].last_error"));
  EXPECT_FALSE(has(status, "devices[8].name"));
  EXPECT_TRUE(has(status, "recorder.dropped"));
  EXPECT_TRUE(has(status, "recorder.files_deleted"));

  const std::vector<std::string> gains = csv_header(MessageType::kActiveGains, true);
  EXPECT_TRUE(has(gains, "gains.yaw_rate_limit_dps"));
  EXPECT_TRUE(has(gains, "validation.step_deg"));
  EXPECT_TRUE(has(gains, "validation.overshoot.measured"));  // a fraction: not renamed
  EXPECT_FALSE(has(gains, "validation.step_rad"));
  EXPECT_TRUE(has(gains, "gains.k_d"));  // a gain: not an angle

  const std::vector<std::string> experiment = csv_header(MessageType::kExperimentData);
  EXPECT_TRUE(has(experiment, "step_time_s.size"));
  EXPECT_TRUE(has(experiment, "compass_heading_rad.size"));
}

// A status with two devices: their columns filled, the six absent ones empty.
TEST(ExportColumns, AbsentDevicesLeaveEmptyColumns) {
  msg::AgentStatus status;
  status.devices().resize(2);
  status.devices()[1].name("rudder");
  status.devices()[1].bad_checksum(7);
  Row row;
  fields(status, row);
  const auto at = [&](const std::string& name) {
    const auto& names = row.names();
    const auto it = std::find(names.begin(), names.end(), name);
    return it == names.end() ? std::string("<missing>") : row.values()[it - names.begin()];
  };
  EXPECT_EQ(at("devices[1].name"), "\"rudder\"");
  EXPECT_EQ(at("devices[1].bad_checksum"), "7");
  EXPECT_EQ(at("devices[0].bad_checksum"), "0");
  EXPECT_EQ(at("devices[2].bad_checksum"), "");
  EXPECT_EQ(at("devices[7].connected"), "");
  EXPECT_EQ(row.names().size(), row.values().size());
}

TEST_F(LogTest, InfoCountsTopicsRatesAndTheExperiment) {
  const LogInfo info = read_info(*file_);
  EXPECT_EQ(info.vehicle_id, vehicle());
  EXPECT_EQ(info.agent_version, "0.1.0-test");
  EXPECT_EQ(info.start_ns, kT0);
  EXPECT_NEAR(info.duration_s, 199.875, 1e-6);
  EXPECT_EQ(info.file_bytes, fs::file_size(*file_));
  EXPECT_EQ(info.messages, 1600u + 200u + 6u + 2u + 2u + 3u + 3u + 1u + 1u + 1u);
  EXPECT_EQ(info.topics.size(), 11u);
  EXPECT_EQ(topic(info, "helmtune/telemetry").count, kTelemetryCount);
  EXPECT_NEAR(topic(info, "helmtune/telemetry").rate_hz, 8.0, 0.08);
  EXPECT_EQ(topic(info, "helmtune/agent_status").count, 200u);
  EXPECT_NEAR(topic(info, "helmtune/agent_status").rate_hz, 1.0, 0.01);
  EXPECT_EQ(topic(info, "helmtune/identification").count, 6u);
  EXPECT_EQ(topic(info, "helmtune/proposal").count, 2u);
  EXPECT_EQ(topic(info, "helmtune/active_gains").count, 2u);
  EXPECT_EQ(topic(info, "helmtune/command").count, 3u);
  EXPECT_EQ(topic(info, "helmtune/command_ack").count, 3u);
  EXPECT_EQ(topic(info, "helmtune/heartbeat").count, 1u);
  EXPECT_EQ(topic(info, "helmtune/event").count, 1u);
  EXPECT_EQ(topic(info, "helmtune/limits").count, 1u);
  EXPECT_EQ(topic(info, "helmtune/limits").schema, "helmtune::msg::AgentLimits");
  ASSERT_EQ(info.experiments.size(), 1u);
  const ExperimentInfo& e = info.experiments[0];
  EXPECT_EQ(e.experiment_id, 1u);
  EXPECT_EQ(e.phase, "PHASE_IDENTIFIED");
  ASSERT_TRUE(e.proposal.has_value());
  EXPECT_EQ(e.proposal->proposal_id, 7u);
  EXPECT_DOUBLE_EQ(e.proposal->inertia, 12.5);
  EXPECT_DOUBLE_EQ(e.proposal->quadratic_drag, 3.25);
  EXPECT_DOUBLE_EQ(e.proposal->bias_torque, 0.75);
  EXPECT_EQ(e.proposal->state, "PROPOSAL_APPROVED");
  EXPECT_TRUE(info.warnings.empty());

  std::ostringstream out;
  print_info(info, out);
  EXPECT_NE(out.str().find("experiment 1: PHASE_IDENTIFIED, I_r 12.5 k_rr 3.25 tau* 0.75, "
                           "proposal 7 PROPOSAL_APPROVED"),
            std::string::npos)
      << out.str();
  EXPECT_NE(out.str().find("2025-12-06T05:46:40.000Z"), std::string::npos) << out.str();
}

// The committed golden trial (tests/data/charlie_trial.mcap: the agent on the shipped plant,
// an experiment, its approval and a validation step per estimator): info counts every topic
// as the official MCAP library (@mcap/core, indexed and stream readers) does, and the
// experiment, its proposal and its approval are found.
TEST(GoldenTrial, InfoCountsAsTheOfficialReaderAndFindsTheApprovedExperiment) {
  const fs::path golden = fs::path(HELMTUNE_SOURCE_DIR) / "tests/data/charlie_trial.mcap";
  const LogInfo info = read_info(golden);
  EXPECT_TRUE(info.warnings.empty()) << info.warnings.front();
  EXPECT_EQ(info.vehicle_id, "charlie");
  ASSERT_EQ(info.experiments.size(), 1u);
  EXPECT_EQ(info.experiments[0].phase, "PHASE_IDENTIFIED");
  ASSERT_TRUE(info.experiments[0].proposal.has_value());
  EXPECT_EQ(info.experiments[0].proposal->state, "PROPOSAL_APPROVED");
  // 8 Hz telemetry over the trial, recorded at 10x real time: log time is the wall clock.
  const TopicInfo* telemetry = nullptr;
  for (const TopicInfo& t : info.topics) {
    if (t.topic == "helmtune/telemetry") telemetry = &t;
  }
  ASSERT_NE(telemetry, nullptr);
  EXPECT_GT(telemetry->count, 2000u);
  EXPECT_NEAR(telemetry->rate_hz, 80.0, 0.5);
  // The trial's own time says 10x, and per trial second the telemetry is the loop's 8 Hz.
  ASSERT_GT(info.trial_log_s, 0.0);
  const double speed = info.trial_s / info.trial_log_s;
  EXPECT_NEAR(speed, 10.0, 0.2);
  EXPECT_NEAR(telemetry->rate_hz / speed, 8.0, 0.1);
  std::ostringstream printed;
  print_info(info, printed);
  EXPECT_NE(printed.str().find(" the log time (rates per trial second below too)\n"),
            std::string::npos)
      << printed.str();
  EXPECT_TRUE(std::regex_search(printed.str(),
                                std::regex(R"(telemetry .* Hz \(8\.0\d\d Hz in trial time\))")))
      << printed.str();

  const fs::path ts_dir = HELMTUNE_MCAP_TS_DIR;
  const std::string ready = ts::ensure_mcap_core(ts_dir);
  if (!ready.empty()) GTEST_SKIP() << ready;
  const ts::RunResult r = ts::run("node " + ts::quote((ts_dir / "read_mcap.mjs").string()) + " " +
                                  ts::quote(golden.string()));
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json result = nlohmann::json::parse(r.out);
  std::uint64_t total = 0;
  for (const TopicInfo& t : info.topics) {
    for (const char* view : {"indexed", "stream"}) {
      EXPECT_EQ(result.at(view).at("message_counts").value(t.topic, std::uint64_t{0}), t.count)
          << view << " " << t.topic;
    }
    total += t.count;
  }
  EXPECT_EQ(total, info.messages);
  EXPECT_EQ(result.at("indexed").at("message_total"), info.messages);
  EXPECT_EQ(result.at("stream").at("message_total"), info.messages);
}

TEST_F(LogTest, InfoThroughTheExecutable) {
  const ts::RunResult r = run("info " + file_->string());
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("vehicle:       " + vehicle()), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("helmtune/telemetry"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1600 msgs     8.000 Hz"), std::string::npos) << r.out;
}

TEST_F(LogTest, NotMcapIsAnErrorNamingTheFile) {
  const fs::path bad = dir_->path() / "not-mcap.txt";
  std::ofstream(bad) << "this is not an MCAP file\n";
  EXPECT_THROW(read_info(bad), mcap::Error);
  const ts::RunResult r = run("info " + bad.string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_EQ(r.out.rfind("helmtune-log: " + bad.string() + ": ", 0), 0u) << r.out;
}

TEST_F(LogTest, TruncatedRecordingStillGivesInfoWithAWarning) {
  const fs::path cut = dir_->path() / "cut.mcap";
  fs::copy_file(*file_, cut, fs::copy_options::overwrite_existing);
  fs::resize_file(cut, fs::file_size(cut) * 6 / 10);
  const LogInfo info = read_info(cut);
  EXPECT_FALSE(info.warnings.empty());
  EXPECT_GT(topic(info, "helmtune/telemetry").count, 100u);
  EXPECT_LT(topic(info, "helmtune/telemetry").count, kTelemetryCount);
  const ts::RunResult r = run("info " + cut.string());
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("\nwarning: "), std::string::npos) << r.out;
}

TEST_F(LogTest, ExportWritesOneCsvPerTopicWithIdlFieldNames) {
  const fs::path out = dir_->path() / "csv" / "nested";
  const ExportResult result = export_csv(*file_, out);
  EXPECT_EQ(result.files.size(), 11u);
  EXPECT_EQ(result.rows, 1819u);
  EXPECT_TRUE(result.warnings.empty());
  for (const char* name : {"telemetry.csv", "identification.csv", "proposal.csv",
                           "active_gains.csv", "command.csv", "command_ack.csv", "agent_status.csv",
                           "heartbeat.csv", "event.csv", "experiment_data.csv", "limits.csv"}) {
    EXPECT_TRUE(fs::exists(out / name)) << name;
  }
  const std::vector<std::string> lines = read_lines(out / "telemetry.csv");
  ASSERT_EQ(lines.size(), kTelemetryCount + 1);
  const std::vector<std::string> expected = {"log_time_ns",
                                             "t_s",
                                             "recorded_by",
                                             "file",
                                             "vehicle_id",
                                             "stamp_ns",
                                             "loop_time_s",
                                             "mode",
                                             "heading_rad",
                                             "reference_rad",
                                             "heading_error_rad",
                                             "yaw_rate_rps",
                                             "rudder_cmd_rad",
                                             "rudder_max_rad",
                                             "relay_state",
                                             "relay_input_rad",
                                             "relay_output_rad",
                                             "relay_hysteresis_rad",
                                             "estimator",
                                             "compass_age_s",
                                             "seq",
                                             "speed_over_ground_mps",
                                             "course_over_ground_rad",
                                             "rudder_measured",
                                             "rudder_measured_rad"};
  EXPECT_EQ(split_csv_line(lines[0]), expected);
  const std::vector<std::string> row = split_csv_line(lines[11]);
  ASSERT_EQ(row.size(), expected.size());
  EXPECT_EQ(std::stoull(row[0]), kT0 + 10 * kStepNs);
  EXPECT_EQ(std::stod(row[1]), 1.25);  // t_s
  EXPECT_EQ(row[2], "agent:" + vehicle());
  EXPECT_EQ(row[3], file_->string());
  EXPECT_EQ(row[4], vehicle());
  EXPECT_EQ(std::stod(row[8]), heading_at(10));
  EXPECT_DOUBLE_EQ(std::stod(row[6]), 1.25);
  EXPECT_EQ(row[7], "MODE_HEADING_HOLD");
  EXPECT_EQ(row[18], "ESTIMATOR_EULER_BACKWARD");
  EXPECT_EQ(std::stoul(row[20]), 10u);
  EXPECT_EQ(split_csv_line(read_lines(out / "telemetry.csv")[761])[14], "RELAY_LOW");

  const std::vector<std::string> proposal = read_lines(out / "proposal.csv");
  ASSERT_EQ(proposal.size(), 3u);
  const std::vector<std::string> header = split_csv_line(proposal[0]);
  EXPECT_EQ(header[7], "method");  // IDL order
  EXPECT_EQ(header[13], "gains.k_i");
  EXPECT_EQ(header[18], "gains.bias_torque");
  EXPECT_DOUBLE_EQ(std::stod(split_csv_line(proposal[1])[13]), 0.125);
  const auto state = std::find(header.begin(), header.end(), "state");
  ASSERT_NE(state, header.end());
  EXPECT_EQ(split_csv_line(proposal[2])[static_cast<std::size_t>(state - header.begin())],
            "PROPOSAL_APPROVED");
  EXPECT_NE(std::find(header.begin(), header.end(), "refined.inertia.lower95"), header.end());

  const std::vector<std::string> command = read_lines(out / "command.csv");
  ASSERT_EQ(command.size(), 4u);
  EXPECT_NE(command[1].find(",\"desk, \"\"A\"\"\","), std::string::npos) << command[1];
  EXPECT_EQ(split_csv_line(command[1])[5], "desk, \"A\"");
  EXPECT_EQ(split_csv_line(command[0])[6], "session");
  EXPECT_EQ(split_csv_line(command[3])[8], "CMD_APPROVE_PROPOSAL");

  const std::vector<std::string> event = read_lines(out / "event.csv");
  ASSERT_EQ(event.size(), 2u);
  EXPECT_EQ(
      event[0].rfind(
          "log_time_ns,t_s,recorded_by,file,vehicle_id,stamp_ns,loop_time_s,severity,source,text",
          0),
      0u)
      << event[0];
  EXPECT_EQ(split_csv_line(event[1])[7], "EVENT_WARNING");
  EXPECT_EQ(split_csv_line(event[1])[9], "3 commands dropped");

  const std::vector<std::string> limits = read_lines(out / "limits.csv");
  ASSERT_EQ(limits.size(), 2u);
  const std::vector<std::string> limits_expected = {
      "log_time_ns",          "t_s",
      "recorded_by",          "file",
      "vehicle_id",           "stamp_ns",
      "rudder_max_rad",       "safety_band_rad",
      "relay_default_rad",    "relay_min_rad",
      "relay_max_rad",        "hysteresis_default_rad",
      "hysteresis_min_rad",   "hysteresis_max_rad",
      "half_periods_default", "half_periods_min",
      "half_periods_max",     "time_limit_default_s",
      "time_limit_min_s",     "time_limit_max_s",
      "validation_step_rad",  "ground_link_timeout_s",
      "manual_link_loss",     "heading_hold_link_loss",
      "control_rate_hz",      "compass_stale_s",
      "command_max_age_s",    "telemetry_rate_hz"};
  EXPECT_EQ(split_csv_line(limits[0]), limits_expected);
  const std::vector<std::string> l = split_csv_line(limits[1]);
  ASSERT_EQ(l.size(), limits_expected.size());
  EXPECT_EQ(std::stoull(l[0]), kT0 + 2'000'000);
  EXPECT_EQ(l[4], vehicle());
  EXPECT_DOUBLE_EQ(std::stod(l[6]), 35.0 * kDeg);
  EXPECT_DOUBLE_EQ(std::stod(l[12]), 1.5 * kDeg);
  EXPECT_EQ(l[16], "50");
  EXPECT_DOUBLE_EQ(std::stod(l[18]), 30.0);
  EXPECT_EQ(l[22], "heading_hold");
}

TEST_F(LogTest, ReportPlotsAndTheKfRudderPsdIsBelowEb) {
  const fs::path out = dir_->path() / "report";
  const ReportResult result = write_report(*file_, out);
  for (const char* name : {"heading.svg", "experiment_1.svg", "hold_EB_01.svg", "hold_KF_01.svg",
                           "rudder_psd.svg", "index.html"}) {
    ASSERT_TRUE(fs::exists(out / name)) << name;
    EXPECT_GT(fs::file_size(out / name), 500u) << name;
  }
  ASSERT_EQ(result.psd.size(), 2u);
  const PsdCurve& eb = result.psd[0];
  const PsdCurve& kf = result.psd[1];
  EXPECT_EQ(eb.estimator, "EB");
  EXPECT_EQ(kf.estimator, "KF");
  // 10 s after each event left out: EB 10-79.875 s; KF 120-150 is under 32 s, so KF takes
  // 160.125-199.875 s, after the approval (150.02 s) and the gain change (150.03 s).
  EXPECT_DOUBLE_EQ(eb.segment_start_s, 10.0);
  EXPECT_DOUBLE_EQ(eb.segment_length_s, 69.875);
  EXPECT_DOUBLE_EQ(kf.segment_start_s, 160.125);
  EXPECT_DOUBLE_EQ(kf.segment_length_s, 39.75);
  EXPECT_EQ(eb.frequency_hz.size(), 65u);
  // White noise of 2 deg at 8 Hz: 4 deg^2 / 4 Hz; the filter passes most of 2..4 Hz.
  EXPECT_GT(eb.upper_band_mean, 0.3);
  EXPECT_LT(eb.upper_band_mean, 1.5);
  EXPECT_LT(kf.upper_band_mean, 1e-3 * eb.upper_band_mean);
  EXPECT_EQ(psd_summary(result).rfind("psd upper-band EB ", 0), 0u) << psd_summary(result);

  std::ifstream html_in(out / "index.html");
  const std::string html((std::istreambuf_iterator<char>(html_in)),
                         std::istreambuf_iterator<char>());
  for (const auto& f : result.files) {
    if (f.extension() != ".svg") continue;
    EXPECT_NE(html.find("src=\"" + f.filename().string() + "\""), std::string::npos) << f;
  }
  EXPECT_EQ(html.find("http://"), std::string::npos);
  std::ifstream exp_in(out / "experiment_1.svg");
  const std::string exp((std::istreambuf_iterator<char>(exp_in)), std::istreambuf_iterator<char>());
  EXPECT_NE(exp.find("Experiment 1 (Fig. 5), " + vehicle() +
                     ": PHASE_IDENTIFIED; proposal 7: I_r 12.5, k_rr 3.25, tau* 0.75"),
            std::string::npos);

  const ts::RunResult r =
      run("report " + file_->string() + " --out " + (dir_->path() / "report2").string());
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("psd upper-band EB "), std::string::npos) << r.out;
}

// The replay republishes the vehicle's telemetry as "replay-<vehicle>" and never the
// recording's commands or heartbeats, which a live agent would take as a station's.
TEST_F(LogTest, ReplayPublishesTheTelemetryUnderAReplayIdAndNoCommands) {
  const int domain = ts::test_domain(ts::kLogDomains);
  const transport::Node node(domain, "log-test");  // every partition
  transport::Reader<msg::Telemetry> reader(node);
  transport::Reader<msg::Command> commands(node);
  transport::Reader<msg::Heartbeat> heartbeats(node);

  ts::ChildProcess replay({HELMTUNE_LOG, "replay", file_->string(), "--rate", "20", "--domain",
                           std::to_string(domain), "--loop", "--wait-readers", "10"});
  ASSERT_TRUE(replay.started());

  int ours = 0;
  int recorded_id = 0;
  int consistent = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (ours < 200 && std::chrono::steady_clock::now() < deadline) {
    reader.wait_for_data(std::chrono::milliseconds(200));
    for (const msg::Telemetry& t : reader.take_all()) {
      if (t.vehicle_id() == vehicle()) ++recorded_id;
      if (t.vehicle_id() != "replay-" + vehicle()) continue;
      ++ours;
      if (t.heading_rad() == heading_at(t.seq()) && t.seq() < kTelemetryCount) ++consistent;
    }
  }
  EXPECT_EQ(replay.stop(SIGTERM, std::chrono::seconds(60)), 0);
  EXPECT_GE(ours, 200);  // 200 of the recording's 1600 telemetry, past its 25 commands
  EXPECT_EQ(consistent, ours);
  EXPECT_EQ(recorded_id, 0);
  EXPECT_EQ(commands.received(), 0U);
  EXPECT_EQ(heartbeats.received(), 0U);
}

// --as-recorded keeps the recorded id, and is refused while that vehicle is live.
TEST_F(LogTest, ReplayAsRecordedIsRefusedWhileTheVehicleIsLive) {
  const int domain = ts::test_domain(ts::kLogDomains);
  const transport::Node live(transport::vehicle_options(domain, vehicle()));
  transport::Writer<msg::AgentStatus> status(live);
  std::atomic<bool> stop{false};
  std::thread beating([&] {
    msg::AgentStatus s;
    s.vehicle_id(vehicle());
    while (!stop) {
      status.write(s);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  });
  const ts::ProgramResult r = ts::run_program({HELMTUNE_LOG, "replay", file_->string(), "--domain",
                                               std::to_string(domain), "--as-recorded"});
  stop = true;
  beating.join();
  EXPECT_NE(r.status, 0);
  EXPECT_NE(
      r.err.find("vehicle '" + vehicle() + "' is live on DDS domain " + std::to_string(domain)),
      std::string::npos)
      << r.out << r.err;
}

}  // namespace
}  // namespace helmtune::log
