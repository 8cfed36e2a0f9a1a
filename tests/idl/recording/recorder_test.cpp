// The black-box recorder: schemas, channels and CDR bytes as the MCAP reader sees them,
// rotation, and the disk-space floor.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <thread>

#include "helmtune/recording/recorder.hpp"

namespace helmtune::recording {
namespace {

namespace fs = std::filesystem;

class RecorderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("helmtune-recorder-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  RecorderOptions options() const {
    RecorderOptions o;
    o.directory = dir_;
    o.vehicle_id = "charlie";
    o.min_free_bytes = 1;
    o.header = {{"vehicle_id", "charlie"}, {"agent_version", "0.1.0"}, {"config", "{}"}};
    return o;
  }

  static msg::Telemetry telemetry(std::uint32_t seq) {
    msg::Telemetry t;
    t.vehicle_id("charlie");
    t.seq(seq);
    t.loop_time_s(0.125 * seq);
    t.heading_rad(0.01 * seq);
    return t;
  }

  // Step i of a heading-hold trial at 8 Hz: a slow turn and wave-driven rudder, the rest as
  // the agent sends it.
  static msg::Telemetry trial_telemetry(std::uint32_t i) {
    msg::Telemetry t = telemetry(i);
    const double s = 0.125 * i;
    t.stamp_ns(1'765'000'000'000'000'000 + static_cast<std::int64_t>(i) * 125'000'000);
    t.mode(msg::MODE_HEADING_HOLD);
    t.estimator(msg::ESTIMATOR_KALMAN);
    t.reference_rad(0.5);
    t.heading_rad(0.5 + 0.02 * std::sin(0.01 * s) + 0.01 * std::sin(0.9 * s));
    t.heading_error_rad(t.reference_rad() - t.heading_rad());
    t.yaw_rate_rps(0.0002 * std::cos(0.01 * s) + 0.009 * std::cos(0.9 * s));
    t.rudder_cmd_rad(0.05 * std::sin(0.9 * s + 0.3));
    t.rudder_max_rad(0.6109);
    t.compass_age_s(0.05);
    t.speed_over_ground_mps(-1.0);
    t.course_over_ground_rad(-1.0);
    return t;
  }

  fs::path dir_;
};

constexpr std::uint64_t kT0 = 1'765'000'000'000'000'000;  // Dec 2025, ns since the epoch

std::uint64_t unix_now_s() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::seconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

TEST_F(RecorderTest, MessagesComeBackAsTheCdrOfWhatWasRecorded) {
  Recorder rec(options());
  for (std::uint32_t i = 0; i < 100; ++i) rec.record(telemetry(i), kT0 + i * 125'000'000ull);
  msg::Command c;
  c.vehicle_id("charlie");
  c.sender("ground-1");
  c.command_id(5);
  c.kind(msg::CMD_START_EXPERIMENT);
  rec.record(c, kT0 + 1'000'000'000);
  msg::AgentLimits limits;
  limits.vehicle_id("charlie");
  limits.hysteresis_min_rad(0.0261799);
  limits.time_limit_min_s(30.0);
  limits.manual_link_loss("heading_hold");
  rec.record(limits, kT0 + 1'500'000'000);
  rec.close();
  const RecorderStatus st = rec.status();
  ASSERT_EQ(st.files.size(), 1u);
  EXPECT_EQ(st.messages, 102u);
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_TRUE(std::regex_match(st.files[0].filename().string(),
                               std::regex(R"(charlie_agent_\d{8}T\d{6}Z\.mcap)")))
      << st.files[0];

  mcap::Reader reader;
  reader.open(st.files[0]);
  EXPECT_TRUE(reader.used_summary());
  EXPECT_TRUE(reader.warnings().empty());
  std::map<std::string, std::uint16_t> channel_of;
  for (const auto& [id, ch] : reader.channels()) {
    channel_of[ch.topic] = id;
    EXPECT_EQ(ch.message_encoding, "cdr");
    const mcap::Schema& schema = reader.schemas().at(ch.schema_id);
    EXPECT_EQ(schema.encoding, "omgidl");
    EXPECT_EQ(schema.data, idl_text());
  }
  ASSERT_EQ(channel_of.size(), 11u);
  EXPECT_EQ(
      reader.schemas().at(reader.channels().at(channel_of["helmtune/telemetry"]).schema_id).name,
      "helmtune::msg::Telemetry");
  const std::uint16_t limits_channel = channel_of["helmtune/limits"];
  EXPECT_EQ(reader.schemas().at(reader.channels().at(limits_channel).schema_id).name,
            "helmtune::msg::AgentLimits");
  ASSERT_EQ(reader.metadata().size(), 1u);
  EXPECT_EQ(reader.metadata()[0].name, "helmtune");
  EXPECT_EQ(reader.metadata()[0].metadata.at("agent_version"), "0.1.0");
  EXPECT_EQ(reader.statistics().message_count, 102u);
  EXPECT_EQ(reader.statistics().channel_message_counts.at(channel_of["helmtune/telemetry"]), 100u);
  EXPECT_EQ(reader.statistics().message_start_time, kT0);

  std::uint32_t expected_seq = 0;
  int commands = 0, limits_read = 0;
  for (const mcap::Message& m : reader.read_messages()) {
    if (m.channel_id == channel_of["helmtune/telemetry"]) {
      msg::Telemetry t;
      ASSERT_TRUE(transport::from_cdr(m.data.data(), m.data.size(), t));
      EXPECT_EQ(t, telemetry(expected_seq));
      EXPECT_EQ(m.log_time, kT0 + expected_seq * 125'000'000ull);
      EXPECT_EQ(m.sequence, expected_seq);
      ++expected_seq;
    } else if (m.channel_id == channel_of["helmtune/limits"]) {
      msg::AgentLimits back;
      ASSERT_TRUE(transport::from_cdr(m.data.data(), m.data.size(), back));
      EXPECT_EQ(back, limits);
      EXPECT_DOUBLE_EQ(back.time_limit_min_s(), 30.0);
      EXPECT_EQ(back.manual_link_loss(), "heading_hold");
      EXPECT_EQ(m.log_time, kT0 + 1'500'000'000);
      ++limits_read;
    } else {
      msg::Command back;
      ASSERT_EQ(m.channel_id, channel_of["helmtune/command"]);
      ASSERT_TRUE(transport::from_cdr(m.data.data(), m.data.size(), back));
      EXPECT_EQ(back, c);
      ++commands;
    }
  }
  EXPECT_EQ(expected_seq, 100u);
  EXPECT_EQ(commands, 1);
  EXPECT_EQ(limits_read, 1);
}

// The largest experiment record the IDL allows (16,384 steps, 8,192 compass samples, about
// 0.7 MB of CDR) in one message: written in one chunk and read back unchanged.
// A received message keeps its sender's time as publish time; one sent here has its log time.
TEST_F(RecorderTest, PublishTimeIsTheSendersAndDefaultsToTheLogTime) {
  Recorder rec(options());
  rec.record(telemetry(0), kT0 + 2'000'000, kT0 + 1'250'000);  // received 0.75 ms after
  rec.record(telemetry(1), kT0 + 3'000'000);
  rec.close();
  mcap::Reader reader;
  reader.open(rec.status().files.at(0));
  const std::vector<mcap::Message> messages = reader.read_messages();
  ASSERT_EQ(messages.size(), 2u);
  EXPECT_EQ(messages[0].log_time, kT0 + 2'000'000);
  EXPECT_EQ(messages[0].publish_time, kT0 + 1'250'000);
  EXPECT_EQ(messages[1].log_time, kT0 + 3'000'000);
  EXPECT_EQ(messages[1].publish_time, kT0 + 3'000'000);
}

TEST_F(RecorderTest, AFullExperimentRecordComesBackWhole) {
  msg::ExperimentData d;
  d.vehicle_id("charlie");
  d.experiment_id(3);
  d.phase(msg::PHASE_IDENTIFIED);
  for (int i = 0; i < 8192; ++i) {
    d.compass_stamp_s().push_back(0.5 * i);
    d.compass_heading_rad().push_back(1e-4 * i);
  }
  for (int i = 0; i < 16384; ++i) {
    d.step_time_s().push_back(0.125 * i);
    d.step_command_rad().push_back(i % 2 ? 0.4 : -0.4);
    d.step_applied_rad().push_back(1e-5 * i);
    d.step_applied_reported().push_back(i % 3 == 0);
    d.step_propeller_n2().push_back(36.0);
  }
  const std::size_t bytes = transport::to_cdr(d).size();
  EXPECT_GT(bytes, 8192u * 16 + 16384u * 33);
  EXPECT_LT(bytes, 8192u * 16 + 16384u * 33 + 1024);
  Recorder rec(options());
  rec.record(telemetry(0), kT0);
  rec.record(d, kT0 + 1);
  rec.close();
  EXPECT_EQ(rec.status().dropped, 0u);
  mcap::Reader reader;
  reader.open(rec.status().files.at(0));
  EXPECT_TRUE(reader.warnings().empty());
  int found = 0;
  for (const mcap::Message& m : reader.read_messages()) {
    if (reader.channels().at(m.channel_id).topic != "helmtune/experiment_data") continue;
    EXPECT_EQ(reader.channels().at(m.channel_id).metadata.at("qos"), "Bulk");
    msg::ExperimentData back;
    ASSERT_TRUE(transport::from_cdr(m.data.data(), m.data.size(), back));
    EXPECT_EQ(back, d);
    EXPECT_EQ(m.data.size(), bytes);
    ++found;
  }
  EXPECT_EQ(found, 1);
}

TEST_F(RecorderTest, RotatesBySizeAndDurationEveryFileComplete) {
  RecorderOptions o = options();
  // A file holds the IDL once per channel: measure that overhead with an empty file first.
  std::uint64_t empty_size = 0;
  {
    Recorder empty(o);
    empty.close();
    empty_size = fs::file_size(empty.status().files.at(0));
    fs::remove_all(dir_);
  }
  // A new file starts with about half of that (the summary repeats the schemas and channels),
  // so it rotates after about 16 KiB of messages whatever the size of the IDL.
  o.rotate_bytes = empty_size / 2 + 16 * 1024;
  o.chunk_bytes = 4 * 1024;
  Recorder rec(o);
  // 2000 samples over 250 s; a new file every 16 KiB.
  for (std::uint32_t i = 0; i < 2000; ++i) {
    rec.record(telemetry(i), kT0 + 1'000'000'000ull + i * 125'000'000ull);
    if (i % 200 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  rec.close();
  const RecorderStatus st = rec.status();
  ASSERT_GE(st.files.size(), 3u);
  std::uint64_t total = 0;
  for (const fs::path& f : st.files) {
    mcap::Reader r;
    r.open(f);
    EXPECT_TRUE(r.used_summary()) << f;
    EXPECT_EQ(r.channels().size(), 11u);
    // Rotation happens at the first message past the size: at most one chunk beyond it, plus
    // the summary (which repeats the schemas).
    EXPECT_LT(fs::file_size(f), o.rotate_bytes + o.chunk_bytes + empty_size) << f;
    total += r.statistics().message_count;
  }
  EXPECT_EQ(total + st.dropped, 2000u);
  EXPECT_EQ(st.dropped, 0u);

  o.rotate_bytes = 1ull << 30;
  o.rotate_seconds = 60.0;
  fs::remove_all(dir_);
  Recorder by_time(o);
  for (std::uint32_t i = 0; i < 1000; ++i) by_time.record(telemetry(i), kT0 + i * 125'000'000ull);
  by_time.close();
  EXPECT_EQ(by_time.status().files.size(), 3u);  // 125 s: 0-60, 60-120, 120-125
}

// Two hours of a trial (telemetry at 2 Hz) rotated every 30 min: the configured gains, an
// experiment, a proposal approved 40 min in, a second experiment, another vehicle's gains on
// the same recorder (a ground station's). Every file a rotation starts holds the state in
// force at its start, first, stamped with the file's start and the time it was first recorded.
TEST_F(RecorderTest, EveryRotatedFileStartsWithTheStateInForce) {
  RecorderOptions o = options();
  o.rotate_seconds = 1800.0;
  o.flush_interval = std::chrono::seconds(60);  // fewer fsyncs: 2 h of log time in seconds
  o.queue_capacity = 1 << 16;
  Recorder rec(o);
  auto gains = [](std::uint32_t source, double k_i, double k_p, double k_d) {
    msg::ActiveGains g;
    g.vehicle_id("charlie");
    g.source_proposal_id(source);
    g.gains().k_i(k_i);
    g.gains().k_p(k_p);
    g.gains().k_d(k_d);
    g.gains().drag_comp(1140.4);
    g.gains().bias_torque(1.0996);
    return g;
  };
  const msg::ActiveGains configured = gains(0, 2.0, 10.0, 20.0);
  const msg::ActiveGains approved = gains(1, 5.9167, 26.6247, 84.9433);
  msg::ActiveGains other = gains(4, 1.5, 7.5, 12.5);
  other.vehicle_id("delta");
  msg::AgentLimits limits;
  limits.vehicle_id("charlie");
  limits.rudder_max_rad(0.6109);
  limits.time_limit_max_s(3600.0);
  msg::GainsProposal proposal;
  proposal.vehicle_id("charlie");
  proposal.proposal_id(1);
  proposal.experiment_id(1);
  proposal.inertia(285.51);
  proposal.gains(approved.gains());
  proposal.state(msg::PROPOSAL_PENDING);
  msg::IdentificationStatus ident;
  ident.vehicle_id("charlie");
  ident.experiment_id(1);
  ident.phase(msg::PHASE_IDENTIFIED);
  ident.half_periods_collected(10);
  ident.period_s(16.25);

  constexpr std::uint64_t kStep = 500'000'000;  // 2 Hz
  const std::uint64_t approve_ns = kT0 + 2400ull * 1'000'000'000;
  std::uint64_t sent_configured = 0, sent_approved = 0;
  msg::IdentificationStatus ident2 = ident;
  for (std::uint32_t i = 0; i < 2 * 7200; ++i) {
    const std::uint64_t t = kT0 + i * kStep;
    if (i == 0) {
      rec.record(limits, t);
      rec.record(configured, t);
      rec.record(other, t);
      sent_configured = t;
    }
    if (t == kT0 + 1200ull * 1'000'000'000) {
      rec.record(ident, t);
      rec.record(proposal, t);
    }
    if (t == approve_ns) {
      proposal.state(msg::PROPOSAL_APPROVED);
      rec.record(proposal, t);
      rec.record(approved, t);
      sent_approved = t;
    }
    if (t == kT0 + 5000ull * 1'000'000'000) {  // a second experiment, aborted
      ident2.experiment_id(2);
      ident2.phase(msg::PHASE_ABORTED);
      ident2.reason("aborted by ground-1");
      rec.record(ident2, t);
    }
    rec.record(trial_telemetry(i), t);
  }
  rec.close();
  const RecorderStatus st = rec.status();
  ASSERT_EQ(st.dropped, 0u);
  ASSERT_EQ(st.files.size(), 4u);  // 0-30, 30-60, 60-90, 90-120 min
  // Restated per file after the first: limits, two vehicles' gains, from the second on the
  // proposal and the identification too.
  EXPECT_EQ(st.restated, 5u + 5u + 5u);
  EXPECT_EQ(st.messages, 2u * 7200u + 3u + 2u + 2u + 1u);

  for (std::size_t f = 0; f < st.files.size(); ++f) {
    SCOPED_TRACE(st.files[f].filename().string());
    mcap::Reader r;
    r.open(st.files[f]);
    ASSERT_TRUE(r.warnings().empty());
    const std::uint64_t start = kT0 + f * 1800ull * 1'000'000'000;
    EXPECT_EQ(r.statistics().message_start_time, start);
    std::map<std::string, msg::ActiveGains> gains_of;  // the first per vehicle
    std::optional<msg::AgentLimits> limits_read;
    std::optional<msg::GainsProposal> proposal_read;
    std::optional<msg::IdentificationStatus> ident_read;
    std::uint64_t gains_publish_time = 0;
    std::size_t before_telemetry = 0;
    bool telemetry_seen = false;
    for (const mcap::Message& m : r.read_messages()) {
      const std::string& topic = r.channels().at(m.channel_id).topic;
      if (topic == "helmtune/telemetry") {
        telemetry_seen = true;
        continue;
      }
      if (!telemetry_seen) {
        ++before_telemetry;
        EXPECT_EQ(m.log_time, start) << topic;
        if (f > 0) {
          EXPECT_LT(m.publish_time, m.log_time) << topic;
        }
      }
      if (topic == "helmtune/active_gains") {
        msg::ActiveGains g;
        ASSERT_TRUE(transport::from_cdr(m.data.data(), m.data.size(), g));
        if (!gains_of.count(g.vehicle_id())) {
          gains_of[g.vehicle_id()] = g;
          if (g.vehicle_id() == "charlie") gains_publish_time = m.publish_time;
        }
      } else if (topic == "helmtune/limits" && !limits_read) {
        limits_read.emplace();
        ASSERT_TRUE(transport::from_cdr(m.data.data(), m.data.size(), *limits_read));
      } else if (topic == "helmtune/proposal" && !proposal_read) {
        proposal_read.emplace();
        ASSERT_TRUE(transport::from_cdr(m.data.data(), m.data.size(), *proposal_read));
      } else if (topic == "helmtune/identification" && !ident_read) {
        ident_read.emplace();
        ASSERT_TRUE(transport::from_cdr(m.data.data(), m.data.size(), *ident_read));
      }
    }
    // Every file holds the limits and both vehicles' gains in force at its start.
    ASSERT_TRUE(limits_read.has_value());
    EXPECT_DOUBLE_EQ(limits_read->rudder_max_rad(), 0.6109);
    ASSERT_EQ(gains_of.count("charlie"), 1u);
    ASSERT_EQ(gains_of.count("delta"), 1u);
    EXPECT_DOUBLE_EQ(gains_of["delta"].gains().k_i(), 1.5);
    const msg::ActiveGains& g = gains_of["charlie"];
    const msg::ActiveGains& expected = f < 2 ? configured : approved;  // approved at 40 min
    EXPECT_EQ(g, expected);
    EXPECT_DOUBLE_EQ(g.gains().k_i(), f < 2 ? 2.0 : 5.9167);
    EXPECT_DOUBLE_EQ(g.gains().k_p(), f < 2 ? 10.0 : 26.6247);
    EXPECT_DOUBLE_EQ(g.gains().k_d(), f < 2 ? 20.0 : 84.9433);
    EXPECT_EQ(gains_publish_time, f < 2 ? sent_configured : sent_approved);
    // The restated messages are named: how many, at which log time.
    const auto restated =
        std::find_if(r.metadata().begin(), r.metadata().end(),
                     [](const mcap::Metadata& m) { return m.name == kRestatedMetadata; });
    if (f == 0) {
      EXPECT_EQ(before_telemetry, 3u);  // as recorded, nothing restated
      EXPECT_EQ(restated, r.metadata().end());
      continue;
    }
    EXPECT_EQ(before_telemetry, 5u);
    ASSERT_NE(restated, r.metadata().end());
    EXPECT_EQ(restated->metadata.at("messages"), "5");
    EXPECT_EQ(restated->metadata.at("log_time_ns"), std::to_string(start));
    ASSERT_TRUE(proposal_read.has_value());
    EXPECT_EQ(proposal_read->state(), f == 1 ? msg::PROPOSAL_PENDING : msg::PROPOSAL_APPROVED);
    EXPECT_DOUBLE_EQ(proposal_read->inertia(), 285.51);
    ASSERT_TRUE(ident_read.has_value());
    EXPECT_EQ(ident_read->experiment_id(), f < 3 ? 1u : 2u);
    EXPECT_EQ(ident_read->reason(), f < 3 ? "" : "aborted by ground-1");
    EXPECT_EQ(limits_read.value(), limits);
  }
}

// A file started within the second of another is numbered, not overwritten.
TEST_F(RecorderTest, FilesStartedWithinOneSecondAreNumbered) {
  RecorderOptions o = options();
  o.rotate_seconds = 0.25;
  Recorder rec(o);
  const std::uint64_t t0 = (unix_now_s() + 10) * 1'000'000'000ull;  // after the first file's
  for (std::uint32_t i = 0; i < 8; ++i) rec.record(telemetry(i), t0 + i * 125'000'000ull);
  rec.close();
  const RecorderStatus st = rec.status();
  ASSERT_EQ(st.files.size(), 4u);  // 0-0.25, 0.25-0.5, 0.5-0.75, 0.75-0.875 s
  const std::string stamp = file_name("charlie", "agent", t0).substr(14, 16);
  EXPECT_EQ(st.files[1].filename(), "charlie_agent_" + stamp + ".mcap");
  EXPECT_EQ(st.files[2].filename(), "charlie_agent_" + stamp + "_2.mcap");
  EXPECT_EQ(st.files[3].filename(), "charlie_agent_" + stamp + "_3.mcap");
  std::uint64_t total = 0;
  for (const fs::path& f : st.files) {
    mcap::Reader r;
    r.open(f);
    total += r.statistics().message_count;
  }
  EXPECT_EQ(total, 8u);
  EXPECT_EQ(recordings(dir_, "charlie", "agent"), st.files);  // oldest first, _2 after the plain
}

// A chunk is in the file flush_interval after its first message, even when no message
// follows: what a kill -9 loses.
TEST_F(RecorderTest, AnOpenChunkReachesTheFileWithinTheFlushInterval) {
  RecorderOptions o = options();
  o.flush_interval = std::chrono::milliseconds(50);
  Recorder rec(o);
  const fs::path file = rec.status().file;
  for (std::uint32_t i = 0; i < 5; ++i) rec.record(telemetry(i), kT0 + i * 1'000'000ull);
  auto on_disk = [&] {
    mcap::Reader r;
    r.open(file);  // the summary is not there yet: the data section is scanned
    return r.read_messages().size();
  };
  EXPECT_EQ(on_disk(), 0u);  // 4 ms of log time: the chunk is open
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t seen = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(2)) {
    seen = on_disk();
    if (seen == 5) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const double waited_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(seen, 5u);
  EXPECT_GE(waited_ms, 30.0);   // not before the interval...
  EXPECT_LT(waited_ms, 250.0);  // ...and soon after it
  rec.close();
}

// Recordings of this vehicle and role over the cap: the oldest go, one by one and named, never
// the current file nor another vehicle's or role's.
TEST_F(RecorderTest, TheTotalSizeCapDeletesTheOldestFiles) {
  fs::create_directories(dir_);
  // Earlier runs: five files of 400 kB, a ground station's and another boat's, stray files.
  const std::vector<std::string> earlier = {
      "charlie_agent_20251201T080000Z.mcap", "charlie_agent_20251201T090000Z.mcap",
      "charlie_agent_20251201T090000Z_2.mcap", "charlie_agent_20251202T070000Z.mcap",
      "charlie_agent_20251203T070000Z.mcap"};
  const std::vector<std::string> kept = {"charlie_ground_20251130T080000Z.mcap",
                                         "delta_agent_20251130T080000Z.mcap",
                                         "charlie_agent_notes.mcap", "charlie_agent_old.txt"};
  constexpr std::uint64_t kEarlier = 400'000;
  for (const auto& n : earlier) std::ofstream(dir_ / n) << std::string(kEarlier, 'x');
  for (const auto& n : kept) std::ofstream(dir_ / n) << std::string(kEarlier, 'y');
  ASSERT_EQ(recordings(dir_, "charlie", "agent").size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(recordings(dir_, "charlie", "agent")[i].filename(), earlier[i]);
  }

  RecorderOptions o = options();
  o.max_total_bytes = 2'000'000;
  o.rotate_seconds = 60.0;
  o.queue_capacity = 1 << 16;
  Recorder rec(o);
  // At the start, the oldest go until the rest and the new file (its schemas) fit.
  const RecorderStatus first = rec.status();
  const std::uint64_t new_file = fs::file_size(first.file);
  std::size_t k = 0;
  while ((5 - k) * kEarlier + new_file > o.max_total_bytes) ++k;
  ASSERT_GE(k, 1u);
  ASSERT_EQ(first.deleted.size(), k);
  for (std::size_t i = 0; i < k; ++i) EXPECT_EQ(first.deleted[i].filename(), earlier[i]);
  const std::vector<std::string> notices = rec.take_notices();
  ASSERT_EQ(notices.size(), k);
  EXPECT_NE(notices[0].find("recording: deleted " + earlier[0] +
                            " (0.4 MiB): the recordings "
                            "of charlie/agent were "),
            std::string::npos)
      << notices[0];
  EXPECT_NE(notices[0].find(", over the cap of 1.9 MiB"), std::string::npos) << notices[0];
  EXPECT_TRUE(rec.take_notices().empty());

  // Ten minutes of 8 Hz telemetry in 1-minute files: the earlier files go first, then this
  // run's oldest; the newest stay.
  const std::uint64_t t0 = (unix_now_s() + 10) * 1'000'000'000ull;  // names after this one's
  for (std::uint32_t i = 0; i < 8 * 600; ++i) {
    rec.record(trial_telemetry(i), t0 + i * 125'000'000ull);
    if (i % 512 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  rec.close();
  const RecorderStatus st = rec.status();
  ASSERT_EQ(st.dropped, 0u);
  ASSERT_EQ(st.files.size(), 10u);  // a minute each: the first from the first message on
  ASSERT_GT(st.deleted.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(st.deleted[i].filename(), earlier[i]);
  const std::size_t m = st.deleted.size() - 5;  // this run's files deleted, oldest first
  for (std::size_t i = 0; i < m; ++i) EXPECT_EQ(st.deleted[5 + i], st.files[i]);
  const std::vector<fs::path> left = recordings(dir_, "charlie", "agent");
  ASSERT_EQ(left, std::vector<fs::path>(st.files.begin() + static_cast<std::ptrdiff_t>(m),
                                        st.files.end()));
  ASSERT_GE(left.size(), 3u);  // two closed files beside the current one fit
  std::uint64_t total = 0;
  for (const fs::path& f : left) total += fs::file_size(f);
  // Within the cap but for the last file's summary, written at close after the last check;
  // one more file would not have fitted.
  EXPECT_LE(total, o.max_total_bytes + new_file);
  EXPECT_GT(total + fs::file_size(left.front()), o.max_total_bytes);
  EXPECT_EQ(rec.take_notices().size(), st.deleted.size() - k);
  for (const auto& n : kept) EXPECT_TRUE(fs::exists(dir_ / n)) << n;
  // bytes counts everything written, the deleted files too.
  std::uint64_t written = 0;
  for (const fs::path& f : left) written += fs::file_size(f);
  EXPECT_GT(st.bytes, written + m * new_file);
}

TEST_F(RecorderTest, BelowTheDiskFloorRecordingDoesNotStartOrStops) {
  RecorderOptions o = options();
  o.min_free_bytes = std::numeric_limits<std::uint64_t>::max();
  try {
    Recorder rec(o);
    FAIL() << "recording started below the floor";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("below the floor"), std::string::npos) << e.what();
  }
}

// As if the power went (kill -9, a cut cable) at 60 % of the messages: no summary, no footer,
// half a record. Every chunk before the cut reads, compressed or not.
TEST_F(RecorderTest, AFileCutOffStillReadsUpToTheCut) {
  for (mcap::Compression compression :
       {mcap::Compression::kNone, mcap::Compression::kZstd, mcap::Compression::kLz4}) {
    SCOPED_TRACE(std::string(mcap::to_string(compression)));
    fs::remove_all(dir_);
    RecorderOptions o = options();
    o.chunk_bytes = 2 * 1024;
    o.compression = compression;
    fs::path file;
    {
      Recorder rec(o);
      for (std::uint32_t i = 0; i < 500; ++i) rec.record(telemetry(i), kT0 + i * 125'000'000ull);
      rec.close();
      file = rec.status().files.at(0);
    }
    // The schemas (the IDL text per channel) come before the messages and again in the
    // summary after them: an empty file is both, about half each.
    const auto size = fs::file_size(file);
    const auto empty = [&] {
      RecorderOptions e = o;
      e.directory = o.directory / "empty";
      fs::create_directories(e.directory);
      Recorder rec(e);
      rec.close();
      return fs::file_size(rec.status().files.at(0));
    }();
    ASSERT_GT(size, empty);
    {
      mcap::Reader whole;
      whole.open(file);
      ASSERT_GE(whole.chunks().size(), 10u);
      for (const mcap::ChunkInfo& c : whole.chunks()) {
        EXPECT_EQ(c.compression,
                  compression == mcap::Compression::kNone ? "" : mcap::to_string(compression));
      }
    }
    fs::resize_file(file, empty / 2 + (size - empty) * 6 / 10);
    mcap::Reader r;
    r.open(file);
    EXPECT_FALSE(r.used_summary());
    EXPECT_FALSE(r.warnings().empty());
    const auto messages = r.read_messages();
    EXPECT_GT(messages.size(), 200u);
    EXPECT_LT(messages.size(), 500u);
    for (std::size_t i = 0; i < messages.size(); ++i) {
      msg::Telemetry t;
      ASSERT_TRUE(transport::from_cdr(messages[i].data.data(), messages[i].data.size(), t));
      EXPECT_EQ(t.seq(), i);  // nothing lost before the cut, nothing invented after it
      EXPECT_EQ(t, telemetry(static_cast<std::uint32_t>(i)));
    }
  }
}

TEST_F(RecorderTest, ChunksAreCompressedAsAskedAndNotByDefault) {
  EXPECT_EQ(RecorderOptions{}.compression, mcap::Compression::kNone);
  for (mcap::Compression compression :
       {mcap::Compression::kZstd, mcap::Compression::kLz4, mcap::Compression::kNone}) {
    SCOPED_TRACE(std::string(mcap::to_string(compression)));
    fs::remove_all(dir_);
    RecorderOptions o = options();
    o.compression = compression;
    Recorder rec(o);
    for (std::uint32_t i = 0; i < 200; ++i) rec.record(telemetry(i), kT0 + i * 125'000'000ull);
    rec.close();
    mcap::Reader reader;
    reader.open(rec.status().files.at(0));
    EXPECT_TRUE(reader.used_summary());
    EXPECT_TRUE(reader.warnings().empty());
    // 200 messages at 8 Hz; a chunk closes when it spans 1 s of log time, at its 9th message.
    ASSERT_EQ(reader.chunks().size(), 23u);
    for (const mcap::ChunkInfo& c : reader.chunks()) {
      EXPECT_EQ(c.compression,
                compression == mcap::Compression::kNone ? "" : mcap::to_string(compression));
    }
    const std::vector<mcap::Message> messages = reader.read_messages();
    ASSERT_EQ(messages.size(), 200u);
    for (std::uint32_t i = 0; i < 200; ++i) {
      msg::Telemetry t;
      ASSERT_TRUE(transport::from_cdr(messages[i].data.data(), messages[i].data.size(), t));
      EXPECT_EQ(t, telemetry(i));
    }
  }
}

// A quarter of an hour of the agent's telemetry at 8 Hz, as a heading-hold trial fills it
// (heading, rudder and rates changing every step, the rest steady): what zstd and lz4 save.
TEST_F(RecorderTest, ZstdShrinksTelemetryThreefoldAndLz4Twofold) {
  std::map<mcap::Compression, double> message_bytes;
  for (mcap::Compression compression :
       {mcap::Compression::kNone, mcap::Compression::kZstd, mcap::Compression::kLz4}) {
    fs::remove_all(dir_);
    RecorderOptions o = options();
    o.compression = compression;
    o.queue_capacity = 8 * 900;
    Recorder rec(o);
    for (std::uint32_t i = 0; i < 8 * 900; ++i) {
      rec.record(trial_telemetry(i), kT0 + i * 125'000'000ull);
    }
    rec.close();
    ASSERT_EQ(rec.status().dropped, 0u);
    const fs::path file = rec.status().files.at(0);
    mcap::Reader reader;
    reader.open(file);
    std::uint64_t stored = 0;
    for (const mcap::ChunkInfo& c : reader.chunks()) stored += c.length;
    message_bytes[compression] = static_cast<double>(stored);
    EXPECT_EQ(reader.statistics().message_count, 8u * 900u);
  }
  const double zstd_ratio =
      message_bytes[mcap::Compression::kNone] / message_bytes[mcap::Compression::kZstd];
  const double lz4_ratio =
      message_bytes[mcap::Compression::kNone] / message_bytes[mcap::Compression::kLz4];
  RecordProperty("zstd_ratio", std::to_string(zstd_ratio));
  RecordProperty("lz4_ratio", std::to_string(lz4_ratio));
  std::printf("chunks of 15 min: none %.0f B, zstd %.0f B (%.2fx), lz4 %.0f B (%.2fx)\n",
              message_bytes[mcap::Compression::kNone], message_bytes[mcap::Compression::kZstd],
              zstd_ratio, message_bytes[mcap::Compression::kLz4], lz4_ratio);
  EXPECT_GT(zstd_ratio, 3.0);
  EXPECT_GT(lz4_ratio, 2.0);
  EXPECT_GT(zstd_ratio, lz4_ratio);
}

}  // namespace
}  // namespace helmtune::recording
