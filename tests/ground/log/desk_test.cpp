// helmtune-log over several files (a rotation, the boat's and the station's recordings of one
// trial): merged counts and order, info totals, export filters (--topics, --start/--end,
// --degrees, --dedupe), and recover of files cut as a killed recorder leaves them, checked
// with @mcap/core's indexed reader.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "csv.hpp"
#include "helmtune/mcap/salvage.hpp"
#include "helmtune/recording/recorder.hpp"
#include "helmtune/test_support/mcap_core.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/test_support/shell.hpp"
#include "log_core.hpp"

namespace helmtune::log {
namespace {

namespace fs = std::filesystem;
namespace ts = helmtune::test_support;
using test::Csv;
using test::read_csv;
using test::split_csv_line;

constexpr std::uint64_t kT0 = 1'765'000'000'000'000'000;  // 2025-12-06T05:46:40Z
constexpr double kDeg = std::numbers::pi / 180.0;

std::uint64_t at(double t_s) { return kT0 + static_cast<std::uint64_t>(std::llround(t_s * 1e9)); }
std::string vehicle() { return "desk-" + std::to_string(getpid()); }
double heading_at(std::uint32_t i) { return 1.5 + 0.3 * std::sin(0.01 * i); }
double yaw_rate_at(std::uint32_t i) { return 0.02 * std::cos(0.01 * i); }

msg::Telemetry telemetry(std::uint32_t i) {
  msg::Telemetry m;
  m.vehicle_id(vehicle());
  m.stamp_ns(static_cast<std::int64_t>(i) * 125'000'000);
  m.loop_time_s(0.125 * i);
  m.seq(i);
  m.mode(msg::MODE_HEADING_HOLD);
  m.heading_rad(heading_at(i));
  m.reference_rad(1.5);
  m.yaw_rate_rps(yaw_rate_at(i));
  m.rudder_cmd_rad(-0.1 * std::sin(0.05 * i));
  m.rudder_max_rad(35.0 * kDeg);
  return m;
}

recording::RecorderOptions agent_options(const fs::path& dir) {
  recording::RecorderOptions o;
  o.directory = dir;
  o.vehicle_id = vehicle();
  o.role = "agent";
  o.min_free_bytes = 1;
  o.queue_capacity = 100000;
  o.header = {{"vehicle_id", vehicle()}, {"agent_version", "0.1.0-test"}, {"config", "{}"}};
  return o;
}

// One message to record: `write` records it at log time `t`.
struct Event {
  double t;
  std::function<void(recording::Recorder&, std::uint64_t)> write;
};

void record_in_time_order(recording::Recorder& rec, std::vector<Event> events) {
  std::stable_sort(events.begin(), events.end(),
                   [](const Event& a, const Event& b) { return a.t < b.t; });
  for (const Event& e : events) e.write(rec, at(e.t));
  rec.close();
}

// 170 s of a vehicle rotating its file every 60 s: telemetry at 8 Hz (1360), status at 1 Hz
// (170), an event every 20 s (9).
constexpr std::uint32_t kRotationTelemetry = 1360;
std::vector<fs::path> make_rotation(const fs::path& dir) {
  recording::RecorderOptions o = agent_options(dir);
  o.rotate_seconds = 60.0;
  recording::Recorder rec(o);
  std::vector<Event> events;
  for (std::uint32_t i = 0; i < kRotationTelemetry; ++i) {
    events.push_back(
        {0.125 * i, [i](recording::Recorder& r, std::uint64_t t) { r.record(telemetry(i), t); }});
  }
  for (int k = 0; k < 170; ++k) {
    events.push_back({k + 0.5, [k](recording::Recorder& r, std::uint64_t t) {
                        msg::AgentStatus s;
                        s.vehicle_id(vehicle());
                        s.uptime_s(k);
                        r.record(s, t);
                      }});
  }
  for (int k = 0; k < 9; ++k) {
    events.push_back({20.0 * k + 0.3, [k](recording::Recorder& r, std::uint64_t t) {
                        msg::AgentEvent e;
                        e.vehicle_id(vehicle());
                        e.severity(msg::EVENT_INFO);
                        e.text("event " + std::to_string(k));
                        r.record(e, t);
                      }});
  }
  record_in_time_order(rec, std::move(events));
  std::vector<fs::path> files = rec.status().files;
  return files;
}

std::string paths_text(const std::vector<fs::path>& files) {
  std::string out;
  for (const fs::path& f : files) out += " " + ts::quote(f.string());
  return out;
}

ts::RunResult helmtune_log(const std::string& args) {
  return ts::run(std::string(HELMTUNE_LOG) + " " + args + " 2>&1");
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

class RotationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ts::ScratchDir("helmtune-log-desk");
    files_ = new std::vector<fs::path>(make_rotation(dir_->path() / "rec"));
  }
  static void TearDownTestSuite() {
    delete files_;
    delete dir_;
  }
  static ts::ScratchDir* dir_;
  static std::vector<fs::path>* files_;
};
ts::ScratchDir* RotationTest::dir_ = nullptr;
std::vector<fs::path>* RotationTest::files_ = nullptr;

TEST_F(RotationTest, InfoPerFileAndTheTotalIsTheirSum) {
  ASSERT_EQ(files_->size(), 3u);
  std::vector<LogInfo> infos;
  for (const fs::path& f : *files_) infos.push_back(read_info(f));
  // [0, 60), [60, 120), [120, 170): 480 + 60 + 3 twice, then 400 + 50 + 3; files 2 and 3
  // start with the agent status in force, restated by the recorder.
  EXPECT_EQ(infos[0].messages, 543u);
  EXPECT_EQ(infos[1].messages, 544u);
  EXPECT_EQ(infos[2].messages, 454u);
  EXPECT_EQ(infos[1].start_ns, at(60.0));
  EXPECT_EQ(infos[2].end_ns, at(169.875));
  for (const LogInfo& info : infos) {
    EXPECT_EQ(info.profile, "helmtune");
    EXPECT_EQ(info.library.rfind("helmtune ", 0), 0u) << info.library;
    EXPECT_TRUE(info.indexed);
    EXPECT_EQ(info.source, "agent:" + vehicle());
    mcap::Reader reader;
    reader.open(info.path);
    ASSERT_EQ(info.compression.size(), 1u);
    EXPECT_EQ(info.compression[0].name, "none");
    EXPECT_EQ(info.compression[0].chunks, reader.chunks().size());
    EXPECT_EQ(info.chunks, reader.chunks().size());
    EXPECT_EQ(info.compression[0].stored_bytes, info.compression[0].uncompressed_bytes);
    // The header, and in files 2 and 3 the record naming the restated status.
    ASSERT_EQ(info.metadata.size(), &info == &infos[0] ? 1u : 2u);
    EXPECT_EQ(info.metadata[0].metadata.at("agent_version"), "0.1.0-test");
    if (&info != &infos[0]) {
      EXPECT_EQ(info.metadata[1].name, "helmtune.restated");
      EXPECT_EQ(info.metadata[1].metadata.at("messages"), "1");
      EXPECT_EQ(info.metadata[1].metadata.at("log_time_ns"), std::to_string(info.start_ns));
    }
  }
  const TotalInfo total = total_info(infos);
  EXPECT_EQ(total.files, 3u);
  EXPECT_EQ(total.messages, infos[0].messages + infos[1].messages + infos[2].messages);
  EXPECT_EQ(total.messages, 1541u);
  EXPECT_EQ(total.chunks, infos[0].chunks + infos[1].chunks + infos[2].chunks);
  EXPECT_EQ(total.start_ns, kT0);
  EXPECT_EQ(total.end_ns, at(169.875));
  EXPECT_EQ(total.sources, std::vector<std::string>{"agent:" + vehicle()});
  const auto telemetry = std::find_if(total.topics.begin(), total.topics.end(),
                                      [](auto& t) { return t.topic == "helmtune/telemetry"; });
  ASSERT_NE(telemetry, total.topics.end());
  EXPECT_EQ(telemetry->count, kRotationTelemetry);
  EXPECT_NEAR(telemetry->rate_hz, 8.0, 1e-9);

  const ts::RunResult r = helmtune_log("info" + paths_text(*files_));
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("total:         3 files"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("messages:      1541\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  helmtune/telemetry             1360 msgs     8.000 Hz\n"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(count_of(r.out, "profile:       helmtune\n"), 3u) << r.out;
  EXPECT_EQ(count_of(r.out, "  (0)  helmtune/telemetry    "), 3u) << r.out;
  EXPECT_EQ(count_of(r.out, "helmtune::msg::Telemetry [omgidl] cdr\n"), 3u) << r.out;
  EXPECT_EQ(count_of(r.out, "    agent_version: 0.1.0-test\n"), 3u) << r.out;
  EXPECT_NE(r.out.find("start:         2025-12-06T05:47:40.000Z (1765000060.000000000)"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("duplicates:"), std::string::npos) << "one source";
}

TEST_F(RotationTest, ExportMergesTheFilesInLogTimeOrderWhateverTheirOrder) {
  const std::vector<fs::path> shuffled = {(*files_)[2], (*files_)[0], (*files_)[1]};
  const fs::path out = dir_->path() / "merged";
  const ExportResult result = export_csv(shuffled, out);
  std::uint64_t sum = 0;
  for (const fs::path& f : *files_) sum += read_info(f).messages;
  // The status restated at each of the two rotations is left out: the file before has it.
  EXPECT_EQ(result.restated, 2u);
  EXPECT_EQ(result.rows, sum - 2u);
  EXPECT_EQ(result.rows_by_topic.at("helmtune/telemetry"), kRotationTelemetry);
  EXPECT_EQ(result.rows_by_topic.at("helmtune/agent_status"), 170u);
  // Read alone, a later file keeps its restated state: it is all that file has of it.
  const ExportResult second = export_csv({(*files_)[1]}, dir_->path() / "second");
  EXPECT_EQ(second.restated, 0u);
  EXPECT_EQ(second.rows, read_info((*files_)[1]).messages);
  EXPECT_EQ(result.rows_by_topic.at("helmtune/event"), 9u);
  EXPECT_TRUE(result.warnings.empty());

  const Csv csv = read_csv(out / "telemetry.csv");
  ASSERT_EQ(csv.rows.size(), kRotationTelemetry);
  const std::size_t seq = csv.column("seq"), log_time = csv.column("log_time_ns"),
                    t_s = csv.column("t_s"), file = csv.column("file");
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const auto& row = csv.rows[i];
    ASSERT_EQ(std::stoul(row[seq]), i);  // the rotation's files end to end, in order
    const std::uint64_t t = std::stoull(row[log_time]);
    ASSERT_EQ(t, at(0.125 * static_cast<double>(i)));
    ASSERT_EQ(std::stod(row[t_s]), static_cast<double>(t - kT0) / 1e9);
    ASSERT_EQ(row[file], (*files_)[i / 480].string()) << i;
    ASSERT_EQ(row[csv.column("recorded_by")], "agent:" + vehicle());
  }
  // Every topic's CSV in log-time order.
  for (const char* name : {"agent_status.csv", "event.csv"}) {
    const Csv c = read_csv(out / name);
    for (std::size_t i = 1; i < c.rows.size(); ++i) {
      ASSERT_LT(std::stoull(c.rows[i - 1][0]), std::stoull(c.rows[i][0])) << name << " " << i;
    }
  }
}

TEST_F(RotationTest, TopicsAndTimeRangeGiveExactCounts) {
  ExportOptions o;
  o.topics = {"helmtune/telemetry", "helmtune/event"};
  o.start = parse_time_point("10", "--start");
  o.end = parse_time_point("40.3", "--end");
  const fs::path out = dir_->path() / "range";
  const ExportResult r = export_csv(*files_, out, o);
  // 10.000 .. 40.250 s at 8 Hz, the events at 20.3 and 40.3 s (both ends inclusive).
  EXPECT_EQ(r.rows_by_topic.at("helmtune/telemetry"), 243u);
  EXPECT_EQ(r.rows_by_topic.at("helmtune/event"), 2u);
  EXPECT_EQ(r.rows, 245u);
  EXPECT_EQ(r.files.size(), 2u);
  EXPECT_FALSE(fs::exists(out / "agent_status.csv"));
  const Csv csv = read_csv(out / "telemetry.csv");
  ASSERT_EQ(csv.rows.size(), 243u);
  EXPECT_EQ(std::stod(csv.rows.front()[csv.column("t_s")]), 10.0);
  EXPECT_EQ(std::stod(csv.rows.back()[csv.column("t_s")]), 40.25);

  // The same range in UTC, across the first rotation (60 s) as well.
  o.start = parse_time_point("2025-12-06T05:46:50Z", "--start");
  o.end = parse_time_point("2025-12-06T05:47:20.3", "--end");
  EXPECT_EQ(export_csv(*files_, dir_->path() / "range_utc", o).rows, 245u);
  o.topics = {"helmtune/telemetry"};
  o.start = parse_time_point("59.5", "--start");
  o.end = parse_time_point("2025-12-06 05:47:40.5Z", "--end");
  EXPECT_EQ(export_csv(*files_, dir_->path() / "range_rotation", o).rows, 9u);  // 59.5 .. 60.5

  const ts::RunResult run = helmtune_log(
      "export" + paths_text(*files_) + " --csv " + (dir_->path() / "range_cli").string() +
      " --topics helmtune/telemetry,helmtune/event --start 10 --end 40.3");
  ASSERT_EQ(run.status, 0) << run.out;
  EXPECT_NE(run.out.find("telemetry.csv (243 rows)\n"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("event.csv (2 rows)\n"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("245 rows from 3 files\n"), std::string::npos) << run.out;
}

TEST_F(RotationTest, DegreesConvertEveryRadianAndRateColumn) {
  ExportOptions o;
  o.topics = {"helmtune/telemetry"};
  o.degrees = true;
  const fs::path out = dir_->path() / "degrees";
  ASSERT_EQ(export_csv(*files_, out, o).rows, kRotationTelemetry);
  const Csv csv = read_csv(out / "telemetry.csv");
  for (const std::string& name : csv.header) {
    EXPECT_FALSE(name.ends_with("_rad") || name.ends_with("_rps")) << name;
  }
  const std::size_t heading = csv.column("heading_deg"), rate = csv.column("yaw_rate_dps"),
                    rudder_max = csv.column("rudder_max_deg"), seq = csv.column("seq");
  EXPECT_EQ(csv.column("loop_time_s"), 6u);  // not an angle: kept
  ASSERT_EQ(csv.rows.size(), kRotationTelemetry);
  for (const auto& row : csv.rows) {
    const auto i = static_cast<std::uint32_t>(std::stoul(row[seq]));
    ASSERT_EQ(std::stod(row[heading]), heading_at(i) * 180.0 / std::numbers::pi) << i;
    ASSERT_EQ(std::stod(row[rate]), yaw_rate_at(i) * 180.0 / std::numbers::pi) << i;
    ASSERT_EQ(std::stod(row[rudder_max]), 35.0 * kDeg * 180.0 / std::numbers::pi);
  }
  EXPECT_NEAR(std::stod(csv.rows[0][rudder_max]), 35.0, 1e-12);
}

TEST_F(RotationTest, BadInputIsNamedAndNothingIsWritten) {
  const fs::path out = dir_->path() / "bad";
  const std::string files = paths_text(*files_);
  ts::RunResult r = helmtune_log("export" + files + " --csv " + out.string() +
                                 " --topics helmtune/telemetry,helmtune/telemtry");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("helmtune-log export: --topics: no topic 'helmtune/telemtry' in the "
                       "files; the topics are helmtune/active_gains, helmtune/agent_status, "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("helmtune/telemetry"), std::string::npos) << r.out;

  r = helmtune_log("export" + files + " --csv " + out.string() + " --start 30 --end 20");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("--start 30 (2025-12-06T05:47:10.000Z) is after --end 20 "
                       "(2025-12-06T05:47:00.000Z)"),
            std::string::npos)
      << r.out;
  r = helmtune_log("export" + files + " --csv " + out.string() + " --start yesterday");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("--start 'yesterday': neither seconds"), std::string::npos) << r.out;
  r = helmtune_log("export" + files + " --csv " + out.string() +
                   " --end 2025-12-06T05:47:20+01:00");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("only UTC times"), std::string::npos) << r.out;
  r = helmtune_log("export" + files + " --csv " + out.string() + " --end 2025-02-30T00:00:00Z");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("no such UTC time"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));

  const fs::path text = dir_->path() / "notes.mcap";
  std::ofstream(text) << "not a recording\n";
  r = helmtune_log("export " + (*files_)[0].string() + " " + text.string() + " --csv " +
                   out.string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("helmtune-log: " + text.string() + ": not an MCAP file"), std::string::npos)
      << r.out;
  const fs::path missing = dir_->path() / "missing.mcap";
  r = helmtune_log("export " + missing.string() + " --csv " + out.string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("helmtune-log: " + missing.string() + ": cannot open"), std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(out));
  r = helmtune_log("info " + (*files_)[0].string() + " " + missing.string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("messages:      543\n"), std::string::npos) << "the readable one: " << r.out;
  r = helmtune_log("export" + files + " --csv " + out.string() + " --experiment 1");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("--experiment takes one file, not 3"), std::string::npos) << r.out;
  r = helmtune_log("export " + (*files_)[0].string() + " --csv x.csv --experiment 1 --degrees");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("excludes --degrees"), std::string::npos) << r.out;
}

// The boat's black box and the station's recording of the same 100 s: the station hears the
// telemetry 40 ms late and misses every tenth, the boat hears the commands 20 ms late, the
// station alone records its heartbeats, both record the same ActiveGains every 2 s, and the
// station gets the latched limits twice.
struct Trial {
  fs::path boat;
  fs::path station;
};

Trial make_trial(const fs::path& dir) {
  recording::RecorderOptions boat_o = agent_options(dir / "boat");
  recording::RecorderOptions station_o = agent_options(dir / "station");
  station_o.role = "ground";
  station_o.header = {{"vehicle_id", vehicle()}, {"sender", "desk-1"}, {"station_version", "t"}};
  recording::Recorder boat(boat_o);
  recording::Recorder station(station_o);
  std::vector<Event> on_boat, at_station;
  for (std::uint32_t i = 0; i < 800; ++i) {
    const auto write = [i](recording::Recorder& r, std::uint64_t t) { r.record(telemetry(i), t); };
    on_boat.push_back({0.125 * i, write});
    if (i % 10 != 9) at_station.push_back({0.125 * i + 0.04, write});
  }
  for (std::uint64_t k = 1; k <= 5; ++k) {
    const auto write = [k](recording::Recorder& r, std::uint64_t t) {
      msg::Command c;
      c.vehicle_id(vehicle());
      c.sender("desk-1");
      c.command_id(k);
      c.kind(msg::CMD_SET_HEADING);
      c.heading_rad(0.1 * static_cast<double>(k));
      r.record(c, t);
    };
    at_station.push_back({15.0 * static_cast<double>(k), write});
    on_boat.push_back({15.0 * static_cast<double>(k) + 0.02, write});
  }
  for (int k = 0; k < 100; ++k) {
    at_station.push_back({k + 0.7, [k](recording::Recorder& r, std::uint64_t t) {
                            msg::Heartbeat h;
                            h.vehicle_id(vehicle());
                            h.sender("desk-1");
                            h.stamp_ns(k);
                            r.record(h, t);
                          }});
  }
  for (int k = 0; k < 50; ++k) {
    const auto write = [](recording::Recorder& r, std::uint64_t t) {
      msg::ActiveGains g;
      g.vehicle_id(vehicle());
      g.gains().k_i(0.125);
      r.record(g, t);
    };
    on_boat.push_back({2.0 * k + 0.2, write});
    at_station.push_back({2.0 * k + 0.24, write});
  }
  // The limits, latched: published once, delivered to the station again when it reconnects.
  const auto limits = [](recording::Recorder& r, std::uint64_t t) {
    msg::AgentLimits l;
    l.vehicle_id(vehicle());
    l.rudder_max_rad(35.0 * kDeg);
    r.record(l, t);
  };
  on_boat.push_back({30.0, limits});
  at_station.push_back({30.04, limits});
  at_station.push_back({32.5, limits});
  record_in_time_order(boat, on_boat);
  record_in_time_order(station, at_station);
  return {boat.status().files.at(0), station.status().files.at(0)};
}

TEST(BoatAndStation, BothCopiesWithTheirSourceOrDedupedToTheFirst) {
  ts::ScratchDir dir("helmtune-log-trial");
  const Trial trial = make_trial(dir.path());
  const std::vector<fs::path> files = {trial.station, trial.boat};
  const ExportResult both = export_csv(files, dir.path() / "both");
  EXPECT_EQ(both.rows_by_topic.at("helmtune/telemetry"), 800u + 720u);
  EXPECT_EQ(both.rows_by_topic.at("helmtune/command"), 10u);
  EXPECT_EQ(both.rows_by_topic.at("helmtune/active_gains"), 100u);
  EXPECT_EQ(both.rows_by_topic.at("helmtune/limits"), 3u);
  EXPECT_EQ(both.rows, read_info(trial.boat).messages + read_info(trial.station).messages);
  const Csv csv = read_csv(dir.path() / "both" / "telemetry.csv");
  std::map<std::string, std::size_t> by_source;
  for (const auto& row : csv.rows) ++by_source[row[csv.column("recorded_by")]];
  EXPECT_EQ(by_source["agent:" + vehicle()], 800u);
  EXPECT_EQ(by_source["ground:desk-1"], 720u);

  ExportOptions o;
  o.dedupe = true;
  const ExportResult once = export_csv(files, dir.path() / "once", o);
  // The earlier copy stays: the boat's telemetry and gains, the station's commands.
  EXPECT_EQ(once.rows_by_topic.at("helmtune/telemetry"), 800u);
  EXPECT_EQ(once.rows_by_topic.at("helmtune/command"), 5u);
  EXPECT_EQ(once.rows_by_topic.at("helmtune/heartbeat"), 100u);
  EXPECT_EQ(once.rows_by_topic.at("helmtune/active_gains"), 50u);  // the boat's own repeats
  EXPECT_EQ(once.rows_by_topic.at("helmtune/limits"), 1u);  // both station copies are the boat's
  EXPECT_EQ(once.duplicates, 720u + 5u + 50u + 2u);
  EXPECT_EQ(once.rows + once.duplicates, both.rows);
  const Csv dedup = read_csv(dir.path() / "once" / "telemetry.csv");
  for (std::size_t i = 0; i < dedup.rows.size(); ++i) {
    ASSERT_EQ(std::stoul(dedup.rows[i][dedup.column("seq")]), i);
    ASSERT_EQ(dedup.rows[i][dedup.column("recorded_by")], "agent:" + vehicle());
  }
  const Csv commands = read_csv(dir.path() / "once" / "command.csv");
  for (const auto& row : commands.rows)
    EXPECT_EQ(row[commands.column("recorded_by")], "ground:desk-1");
  // A window shorter than the link's 40 ms: only the commands (20 ms) are still paired.
  o.dedupe_window_s = 0.03;
  EXPECT_EQ(export_csv(files, dir.path() / "narrow", o).duplicates, 5u);

  EXPECT_EQ(count_duplicates(files, 5.0), 777u);
  EXPECT_EQ(count_duplicates(files, 2.0), 776u);  // the second station copy 2.5 s after
  const ts::RunResult r = helmtune_log("info" + paths_text(files));
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("sources:       ground:desk-1, agent:" + vehicle() + "\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("duplicates:    777 messages recorded by more than one source within 5 s"),
            std::string::npos)
      << r.out;
  const ts::RunResult e = helmtune_log("export" + paths_text(files) + " --csv " +
                                       (dir.path() / "cli").string() + " --dedupe");
  ASSERT_EQ(e.status, 0) << e.out;
  EXPECT_NE(e.out.find(", 777 duplicates left out\n"), std::string::npos) << e.out;
}

// --- recover ---------------------------------------------------------------------------

// Where each message of a closed file lies: per message its channel, sequence and the file
// offset its record ends at (uncompressed Chunks), per Chunk its end and message count (from
// its Message Index records).
struct Layout {
  struct Message {
    std::uint16_t channel;
    std::uint32_t sequence;
    std::uint64_t end;  // of its record; 0 inside a compressed Chunk
    std::size_t chunk;
  };
  struct Chunk {
    std::uint64_t offset;
    std::uint64_t end;
    std::uint64_t messages = 0;
    bool compressed;
  };
  std::vector<Message> messages;
  std::vector<Chunk> chunks;

  // What a scan can use of the file cut at `cut`: every message of a Chunk complete before
  // it, and of an uncompressed Chunk the messages whose records are.
  std::uint64_t usable(std::uint64_t cut) const {
    std::uint64_t n = 0;
    for (const Chunk& c : chunks) n += c.end <= cut ? c.messages : 0;
    for (const Message& m : messages) {
      if (m.end > 0 && m.end <= cut && chunks[m.chunk].end > cut) ++n;
    }
    return n;
  }
  std::uint64_t in_complete_chunks(std::uint64_t cut) const {
    std::uint64_t n = 0;
    for (const Chunk& c : chunks) n += c.end <= cut ? c.messages : 0;
    return n;
  }
};

std::uint64_t le(const std::string& b, std::uint64_t at, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= std::uint64_t{static_cast<unsigned char>(b[at + i])} << (8 * i);
  return v;
}

Layout layout(const std::string& b) {
  Layout l;
  std::uint64_t at = 8;
  while (at + 9 <= b.size()) {
    const auto op = static_cast<std::uint8_t>(b[at]);
    const std::uint64_t len = le(b, at + 1, 8);
    const std::uint64_t body = at + 9;
    if (op == 0x0F) break;  // Data End
    if (op == 0x06) {
      const std::uint64_t compression_len = le(b, body + 28, 4);
      const bool compressed = compression_len > 0;
      l.chunks.push_back({at, body + len, 0, compressed});
      if (!compressed) {
        const std::uint64_t records = body + 32 + compression_len + 8;
        for (std::uint64_t r = records; r < body + len;) {
          const std::uint64_t rlen = le(b, r + 1, 8);
          if (b[r] == 0x05) {
            l.messages.push_back({static_cast<std::uint16_t>(le(b, r + 9, 2)),
                                  static_cast<std::uint32_t>(le(b, r + 11, 4)), r + 9 + rlen,
                                  l.chunks.size() - 1});
          }
          r += 9 + rlen;
        }
      }
    }
    if (op == 0x07) l.chunks.back().messages += le(b, body + 2, 4) / 16;
    at = body + len;
  }
  return l;
}

std::string read_bytes(const fs::path& p) { return ts::read_file(p); }

void write_prefix(const std::string& bytes, std::uint64_t n, const fs::path& to) {
  std::ofstream out(to, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(n));
}

// 60 s of telemetry at 8 Hz and status at 1 Hz in 2 KiB chunks.
fs::path make_chunked(const fs::path& dir, mcap::Compression compression) {
  recording::RecorderOptions o = agent_options(dir);
  o.chunk_bytes = 2048;
  o.compression = compression;
  recording::Recorder rec(o);
  std::vector<Event> events;
  for (std::uint32_t i = 0; i < 480; ++i) {
    events.push_back(
        {0.125 * i, [i](recording::Recorder& r, std::uint64_t t) { r.record(telemetry(i), t); }});
  }
  for (int k = 0; k < 60; ++k) {
    events.push_back({k + 0.5, [k](recording::Recorder& r, std::uint64_t t) {
                        msg::AgentStatus s;
                        s.vehicle_id(vehicle());
                        s.uptime_s(k);
                        r.record(s, t);
                      }});
  }
  record_in_time_order(rec, std::move(events));
  return rec.status().files.at(0);
}

std::string ts_dir() { return HELMTUNE_MCAP_TS_DIR; }

// @mcap/core's McapIndexedReader on `file` (tests/idl/mcap/ts/check_indexed.mjs).
nlohmann::json check_indexed(const fs::path& file) {
  EXPECT_EQ(ts::ensure_mcap_core(ts_dir()), "");
  const ts::RunResult r = ts::run("node " + ts::quote(ts_dir() + "/check_indexed.mjs") + " " +
                                  ts::quote(file.string()) + " 2>&1");
  EXPECT_EQ(r.status, 0) << r.out;
  if (r.status != 0) return nlohmann::json::object();
  return nlohmann::json::parse(r.out);
}

std::string hex(const std::vector<std::uint8_t>& data) {
  static const char* const kDigits = "0123456789abcdef";
  std::string out;
  for (const std::uint8_t b : data) {
    out += kDigits[b >> 4];
    out += kDigits[b & 0xF];
  }
  return out;
}

// (channel, sequence) -> data of every message of a closed file.
std::map<std::pair<std::uint16_t, std::uint32_t>, std::vector<std::uint8_t>> all_messages(
    const fs::path& file) {
  mcap::Reader reader;
  reader.open(file);
  std::map<std::pair<std::uint16_t, std::uint32_t>, std::vector<std::uint8_t>> out;
  for (const mcap::Message& m : reader.read_messages()) out[{m.channel_id, m.sequence}] = m.data;
  return out;
}

// Recovers `full` cut at `cut` and checks the messages against the layout of the whole.
void check_recovery(const fs::path& full, const std::string& bytes, const Layout& l,
                    std::uint64_t cut, bool with_mcap_core) {
  SCOPED_TRACE("cut at " + std::to_string(cut) + " of " + std::to_string(bytes.size()));
  const fs::path in = full.parent_path() / "cut.mcap";
  const fs::path out = full.parent_path() / "recovered.mcap";
  write_prefix(bytes, cut, in);
  RecoverOptions options;
  options.force = true;
  const RecoverResult r = recover(in, out, options);
  EXPECT_EQ(read_bytes(in), bytes.substr(0, cut)) << "IN is never written";
  EXPECT_FALSE(r.scan.closed);
  const std::uint64_t expected = l.usable(cut);
  EXPECT_EQ(r.messages, expected);
  EXPECT_EQ(r.scan.chunk_messages, l.in_complete_chunks(cut));
  EXPECT_EQ(r.scan.chunk_messages + (r.scan.cut ? r.scan.cut->salvaged_messages : 0), expected);

  mcap::Reader reader;
  reader.open(out);
  EXPECT_TRUE(reader.used_summary());
  EXPECT_EQ(reader.header().profile, "helmtune");
  EXPECT_EQ(reader.header().library, mcap::default_library());
  EXPECT_TRUE(reader.warnings().empty()) << reader.warnings()[0].text;
  const std::vector<mcap::Message> got = reader.read_messages();
  ASSERT_EQ(got.size(), expected);
  const auto whole = all_messages(full);
  std::set<std::pair<std::uint16_t, std::uint32_t>> seen;
  for (const mcap::Message& m : got) {
    const auto it = whole.find({m.channel_id, m.sequence});
    ASSERT_NE(it, whole.end());
    EXPECT_EQ(m.data, it->second);
    seen.insert({m.channel_id, m.sequence});
  }
  EXPECT_EQ(seen.size(), expected);
  for (const Layout::Message& m : l.messages) {  // exactly those whose bytes are in the file
    const bool in_file = m.end <= cut;
    EXPECT_EQ(seen.count({m.channel, m.sequence}) == 1, in_file) << m.channel << "/" << m.sequence;
  }
  if (!with_mcap_core) return;
  const nlohmann::json j = check_indexed(out);
  ASSERT_TRUE(j.contains("messages"));
  ASSERT_EQ(j["messages"].size(), got.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(j["messages"][i]["sequence"].get<std::uint32_t>(), got[i].sequence) << i;
    ASSERT_EQ(j["messages"][i]["log_time"].get<std::string>(), std::to_string(got[i].log_time));
    ASSERT_EQ(j["messages"][i]["data_hex"].get<std::string>(), hex(got[i].data)) << i;
  }
  EXPECT_EQ(j["chunk_indexes"].get<std::uint64_t>(), r.chunks);
  EXPECT_EQ(j["profile"], "helmtune");
}

TEST(Recover, CutUncompressedFileKeepsTheCompleteChunksAndTheWholeRecordsOfTheCutOne) {
  ts::ScratchDir dir("helmtune-log-recover");
  const fs::path full = make_chunked(dir.path() / "rec", mcap::Compression::kNone);
  const std::string bytes = read_bytes(full);
  const Layout l = layout(bytes);
  ASSERT_GT(l.chunks.size(), 20u);
  ASSERT_EQ(l.messages.size(), 540u);
  std::uint64_t sum = 0;
  for (const auto& c : l.chunks) sum += c.messages;
  ASSERT_EQ(sum, 540u);
  // In the middle of a chunk, at its first record, just past its end (inside its Message
  // Index records), exactly at its end; in the schemas; after the last chunk.
  std::vector<std::uint64_t> cuts = {100, l.chunks[0].offset + 9 + 40 + 5};
  for (std::size_t c : {std::size_t{3}, l.chunks.size() / 2, l.chunks.size() - 1}) {
    const Layout::Chunk& k = l.chunks[c];
    cuts.push_back((k.offset + k.end) / 2);
    cuts.push_back(k.end - 1);
    cuts.push_back(k.end);
    cuts.push_back(k.end + 7);
  }
  std::size_t salvaged = 0;
  for (std::size_t i = 0; i < cuts.size(); ++i) {
    check_recovery(full, bytes, l, cuts[i], i == 3 || i == 5);
    salvaged += l.usable(cuts[i]) - l.in_complete_chunks(cuts[i]);
  }
  EXPECT_GT(salvaged, 10u) << "the cuts inside chunks salvage records";

  // Through the executable: what was kept and what was lost.
  const std::uint64_t cut = (l.chunks[5].offset + l.chunks[5].end) / 2;
  const fs::path in = dir.path() / "killed.mcap";
  write_prefix(bytes, cut, in);
  const fs::path out = dir.path() / "fixed.mcap";
  const ts::RunResult r = helmtune_log("recover " + in.string() + " " + out.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const std::uint64_t salvage = l.usable(cut) - l.in_complete_chunks(cut);
  EXPECT_NE(r.out.find("chunks:   5 complete, none 5: " +
                       std::to_string(l.in_complete_chunks(cut)) + " messages\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("cut:      the chunk at offset " + std::to_string(l.chunks[5].offset)),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("): " + std::to_string(salvage) + " messages salvaged from the first "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("output:   " + std::to_string(l.usable(cut)) + " messages in "),
            std::string::npos)
      << r.out;
  const LogInfo info = read_info(out);
  EXPECT_TRUE(info.indexed);
  EXPECT_EQ(info.messages, l.usable(cut));
  ASSERT_EQ(info.metadata.size(), 2u);
  EXPECT_EQ(info.metadata[0].metadata.at("agent_version"), "0.1.0-test");
  EXPECT_EQ(info.metadata[1].name, "recovery");
  EXPECT_EQ(info.metadata[1].metadata.at("from"), "killed.mcap");
  EXPECT_EQ(info.topics.size(), 11u);
}

TEST(Recover, CutCompressedChunkIsLostAndSaidSo) {
  ts::ScratchDir dir("helmtune-log-recover-zstd");
  const fs::path full = make_chunked(dir.path() / "rec", mcap::Compression::kZstd);
  const std::string bytes = read_bytes(full);
  const Layout l = layout(bytes);
  ASSERT_GT(l.chunks.size(), 10u);
  const Layout::Chunk& k = l.chunks[l.chunks.size() / 2];
  const std::uint64_t cut = (k.offset + k.end) / 2;
  check_recovery(full, bytes, l, cut, true);
  const fs::path in = dir.path() / "rec" / "cut.mcap";
  const RecoverResult r = recover(in, dir.path() / "again.mcap");
  ASSERT_TRUE(r.scan.cut.has_value());
  EXPECT_EQ(r.scan.cut->compression, "zstd");
  EXPECT_EQ(r.scan.cut->salvaged_messages, 0u);
  EXPECT_EQ(r.messages, l.in_complete_chunks(cut));
  EXPECT_EQ(r.compression, "zstd");
  ASSERT_TRUE(r.lost_estimate.has_value());
  // The estimate from the uncompressed size: within a third of the truth.
  EXPECT_NEAR(static_cast<double>(*r.lost_estimate), static_cast<double>(k.messages),
              static_cast<double>(k.messages) / 3.0);
  std::ostringstream text;
  print_recovery(r, text);
  EXPECT_NE(text.str().find("zstd, log time "), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("a compressed chunk cannot be read in part; its messages are lost "
                            "(about " +
                            std::to_string(*r.lost_estimate)),
            std::string::npos)
      << text.str();

  RecoverOptions none;
  none.compression = mcap::Compression::kNone;
  const RecoverResult plain = recover(in, dir.path() / "plain.mcap", none);
  EXPECT_EQ(plain.compression, "none");
  EXPECT_EQ(read_info(dir.path() / "plain.mcap").compression.at(0).name, "none");
}

// A recorder killed with SIGKILL while writing: no summary, no footer.
TEST(Recover, KilledRecorderFileReadsBackWhole) {
  ts::ScratchDir dir("helmtune-log-kill");
  const fs::path rec_dir = dir.path() / "rec";
  fs::create_directories(rec_dir);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {  // records until killed; never returns into the test
    try {
      recording::RecorderOptions o = agent_options(rec_dir);
      o.chunk_bytes = 4096;
      recording::Recorder rec(o);
      for (std::uint32_t i = 0;; ++i) {
        rec.record(telemetry(i), at(0.01 * i));
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    } catch (...) {
    }
    _exit(3);
  }
  // Killed once it has written a few hundred messages (after the schemas' 300 kB).
  fs::path file;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(rec_dir, ec)) file = e.path();
    try {
      mcap::Reader growing;
      if (!file.empty()) growing.open(file, mcap::ReadMode::kRecover);
      if (!file.empty() && growing.statistics().message_count >= 500) break;
    } catch (const mcap::Error&) {
      // not yet past the magic
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_FALSE(file.empty());
  const std::string bytes = read_bytes(file);

  mcap::Reader scan;
  scan.open(file);
  ASSERT_FALSE(scan.used_summary());
  const std::uint64_t readable = scan.statistics().message_count;
  ASSERT_GE(readable, 500u);
  const fs::path out = dir.path() / "recovered.mcap";
  const RecoverResult r = recover(file, out);
  EXPECT_EQ(read_bytes(file), bytes);
  EXPECT_EQ(r.scan.chunk_messages, readable);
  EXPECT_EQ(r.messages, readable + (r.scan.cut ? r.scan.cut->salvaged_messages : 0));
  mcap::Reader reader;
  reader.open(out);
  ASSERT_TRUE(reader.used_summary());
  const std::vector<mcap::Message> got = reader.read_messages();
  ASSERT_EQ(got.size(), r.messages);
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].sequence, i);  // every message up to the kill, none missing
    msg::Telemetry t;
    ASSERT_TRUE(transport::from_cdr(got[i].data.data(), got[i].data.size(), t));
    ASSERT_EQ(t.heading_rad(), heading_at(static_cast<std::uint32_t>(i)));
  }
  const nlohmann::json j = check_indexed(out);
  ASSERT_TRUE(j.contains("statistics"));
  EXPECT_EQ(j["statistics"]["message_count"].get<std::uint64_t>(), r.messages);
  EXPECT_EQ(j["message_counts"]["helmtune/telemetry"].get<std::uint64_t>(), r.messages);
  EXPECT_EQ(j["messages"].back()["sequence"].get<std::uint64_t>(), r.messages - 1);
}

TEST(Recover, NeverWritesInAndRefusesOutIsIn) {
  ts::ScratchDir dir("helmtune-log-recover-refuse");
  const fs::path full = make_chunked(dir.path() / "rec", mcap::Compression::kNone);
  const std::string bytes = read_bytes(full);
  const fs::path in = dir.path() / "in.mcap";
  write_prefix(bytes, bytes.size() / 2, in);
  const std::string before = read_bytes(in);

  ts::RunResult r = helmtune_log("recover " + in.string() + " " + in.string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("helmtune-log recover: OUT " + in.string() + " is IN"), std::string::npos)
      << r.out;
  const fs::path link = dir.path() / "link.mcap";
  fs::create_symlink(in, link);
  r = helmtune_log("recover " + in.string() + " " + link.string() + " --force");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("is IN"), std::string::npos) << r.out;
  r = helmtune_log("recover " + in.string() + " " + (dir.path() / "." / "in.mcap").string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_EQ(read_bytes(in), before);

  const fs::path taken = dir.path() / "taken.mcap";
  std::ofstream(taken) << "keep me";
  r = helmtune_log("recover " + in.string() + " " + taken.string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("exists; --force replaces it"), std::string::npos) << r.out;
  EXPECT_EQ(read_bytes(taken), "keep me");
  r = helmtune_log("recover " + in.string() + " " + taken.string() + " --force");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(read_info(taken).indexed);

  const fs::path text = dir.path() / "notes.txt";
  std::ofstream(text) << "not a recording\n";
  r = helmtune_log("recover " + text.string() + " " + (dir.path() / "x.mcap").string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("helmtune-log: " + text.string() + ": not an MCAP file"), std::string::npos)
      << r.out;
  r = helmtune_log("recover " + (dir.path() / "gone.mcap").string() + " " +
                   (dir.path() / "x.mcap").string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("gone.mcap: cannot open"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir.path() / "x.mcap"));
  for (const auto& e : fs::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().filename().string().find(".recover-"), std::string::npos)
        << "temporary file left: " << e.path();
  }
}

}  // namespace
}  // namespace helmtune::log
