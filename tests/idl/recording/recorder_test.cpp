// The black-box recorder: schemas, channels and CDR bytes as the MCAP reader sees them,
// rotation, and the disk-space floor.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>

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
