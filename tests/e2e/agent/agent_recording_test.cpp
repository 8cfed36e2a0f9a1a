// The agent's black box as a process writes it: every rotated file starts with the state in
// force, a kill -9 loses at most max(1 s of trial, 50 ms), the recorder's state in AgentStatus
// and helmtune-ctl status, the total-size cap, and every log line as an AgentEvent.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "agent_harness.hpp"
#include "helmtune/mcap/mcap.hpp"
#include "helmtune/transport/transport.hpp"

namespace {

using namespace helmtune::agent_test;
namespace fs = std::filesystem;
namespace msg = helmtune::msg;
using namespace std::chrono_literals;

// The recordings under `dir`, oldest first (names: vehicle_agent_<UTC start>[_N].mcap).
std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// One file's messages on `topic` with their log and publish times.
template <class T>
struct Stamped {
  T message;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
};
template <class T>
std::vector<Stamped<T>> read_topic(const fs::path& file, const std::string& topic) {
  helmtune::mcap::Reader r;
  r.open(file);
  std::vector<Stamped<T>> out;
  for (const helmtune::mcap::Message& m : r.read_messages()) {
    if (r.channels().at(m.channel_id).topic != topic) continue;
    Stamped<T> s;
    if (!helmtune::transport::from_cdr(m.data.data(), m.data.size(), s.message)) continue;
    s.log_time = m.log_time;
    s.publish_time = m.publish_time;
    out.push_back(std::move(s));
  }
  return out;
}

std::uint64_t first_log_time(const fs::path& file) {
  helmtune::mcap::Reader r;
  r.open(file);
  return r.statistics().message_start_time;
}

// A trial on the shipped vessel (40 deg/s servo, noisy compass, waves): heading hold, an
// experiment, the proposal approved, then heading hold on the new gains, recorded in files of
// 1.8 s (72 s of trial at --speed 40). Every file after the first begins with the gains, the
// proposal and the limits in force; the files after the approval hold the approved K_I, K_P,
// K_D, also when read alone by helmtune-log.
TEST_F(AgentFixture, EveryRotatedFileHoldsTheGainsInForce) {
  config_["rudder"]["rate_deg_s"] = 40.0;
  config_["simulation"]["wave"]["torque_std_v_rad"] = 0.3;
  config_["recording"]["rotate_minutes"] = 0.03;
  start_agent(40.0);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  const auto configured = client.wait_for(
      client.gains_r, [](auto&) { return true; }, 10s);
  ASSERT_TRUE(configured.has_value());
  ASSERT_TRUE(accepted(client.heading(90.0))) << agent_log();
  client.wait_for(
      client.telemetry_r, [](auto& t) { return t.loop_time_s() > 25.0; }, 10s);
  msg::Command start;
  start.kind(msg::CMD_START_EXPERIMENT);
  start.half_periods_required(10);
  ASSERT_TRUE(accepted(client.send(start))) << agent_log();
  const auto proposal = client.wait_for(
      client.proposal_r, [](auto& p) { return p.state() == msg::PROPOSAL_PENDING; }, 30s);
  ASSERT_TRUE(proposal.has_value()) << agent_log();
  ASSERT_TRUE(accepted(client.decide(msg::CMD_APPROVE_PROPOSAL, proposal->proposal_id())));
  const auto approved = client.wait_for(
      client.gains_r, [&](auto& g) { return g.source_proposal_id() == proposal->proposal_id(); },
      5s);
  ASSERT_TRUE(approved.has_value()) << agent_log();
  // Three more files on the new gains.
  const std::size_t files_at_approval = files_in(dir_ / "logs").size();
  const auto end = std::chrono::steady_clock::now() + 20s;
  while (files_in(dir_ / "logs").size() < files_at_approval + 3 &&
         std::chrono::steady_clock::now() < end) {
    client.heartbeat();
    std::this_thread::sleep_for(200ms);
  }
  ASSERT_EQ(stop_agent(SIGTERM), 0) << agent_log();

  const std::vector<fs::path> files = files_in(dir_ / "logs");
  ASSERT_GE(files.size(), files_at_approval + 3);
  ASSERT_GE(files.size(), 4u);
  const double k_i = proposal->gains().k_i(), k_p = proposal->gains().k_p(),
               k_d = proposal->gains().k_d();
  ASSERT_NE(k_i, configured->gains().k_i());
  std::optional<msg::ActiveGains> in_force;  // at the end of the previous file
  std::size_t on_new_gains = 0;
  for (std::size_t f = 0; f < files.size(); ++f) {
    SCOPED_TRACE(files[f].filename().string());
    const auto gains = read_topic<msg::ActiveGains>(files[f], "helmtune/active_gains");
    const auto limits = read_topic<msg::AgentLimits>(files[f], "helmtune/limits");
    ASSERT_FALSE(gains.empty());
    ASSERT_FALSE(limits.empty());
    const std::uint64_t start_ns = first_log_time(files[f]);
    if (f > 0) {
      // Restated first: at the file's start, recorded earlier, the very values in force.
      EXPECT_EQ(gains.front().log_time, start_ns);
      EXPECT_LT(gains.front().publish_time, start_ns);
      EXPECT_EQ(limits.front().log_time, start_ns);
      ASSERT_TRUE(in_force.has_value());
      EXPECT_EQ(gains.front().message, *in_force);
    }
    const msg::ActiveGains& g = gains.front().message;
    if (g.source_proposal_id() == proposal->proposal_id()) {
      ++on_new_gains;
      EXPECT_DOUBLE_EQ(g.gains().k_i(), k_i);
      EXPECT_DOUBLE_EQ(g.gains().k_p(), k_p);
      EXPECT_DOUBLE_EQ(g.gains().k_d(), k_d);
      const auto proposals = read_topic<msg::GainsProposal>(files[f], "helmtune/proposal");
      ASSERT_FALSE(proposals.empty());
      EXPECT_EQ(proposals.front().message.proposal_id(), proposal->proposal_id());
      EXPECT_EQ(proposals.front().message.state(), msg::PROPOSAL_APPROVED);
      EXPECT_DOUBLE_EQ(proposals.front().message.inertia(), proposal->inertia());
    } else {
      EXPECT_EQ(g.source_proposal_id(), 0u);
      EXPECT_DOUBLE_EQ(g.gains().k_i(), configured->gains().k_i());
    }
    in_force = gains.back().message;
  }
  EXPECT_GE(on_new_gains, 3u);
  EXPECT_EQ(in_force->source_proposal_id(), proposal->proposal_id());

  // The last file alone, as the desk reads it: its active_gains CSV starts on the new gains.
  const fs::path csv = dir_ / "csv";
  const std::string command = std::string(HELMTUNE_LOG) + " export '" + files.back().string() +
                              "' --csv '" + csv.string() + "' >/dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream in(csv / "active_gains.csv");
  std::string header, row;
  ASSERT_TRUE(std::getline(in, header));
  ASSERT_TRUE(std::getline(in, row));
  std::vector<std::string> names, values;
  auto split = [](const std::string& line, std::vector<std::string>& out) {
    std::string cell;
    for (char c : line) {
      if (c == ',') {
        out.push_back(cell);
        cell.clear();
      } else if (c != '\r') {
        cell += c;
      }
    }
    out.push_back(cell);
  };
  split(header, names);
  split(row, values);
  ASSERT_EQ(names.size(), values.size());
  std::map<std::string, double> cell;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i].rfind("gains.", 0) == 0) cell[names[i]] = std::stod(values[i]);
  }
  EXPECT_NEAR(cell.at("gains.k_i"), k_i, 1e-9 * std::abs(k_i));
  EXPECT_NEAR(cell.at("gains.k_p"), k_p, 1e-9 * std::abs(k_p));
  EXPECT_NEAR(cell.at("gains.k_d"), k_d, 1e-9 * std::abs(k_d));
}

// kill -9 at --speed 40, three times: the file cut by the kill ends at most max(1 s of
// trial, 50 ms of wall time) = 2 s of trial before the last telemetry published (every step's
// goes out on loopback; what is still on its way is read after the kill). Printed beside it:
// how far the file ends before the loop time at the kill (the newest sample received carried
// forward at the speed factor; stamps and this process's clock are both CLOCK_MONOTONIC).
TEST_F(AgentFixture, AKillLosesAtMostOneSecondOfTrialOrFiftyMilliseconds) {
  constexpr double kSpeed = 40.0;
  const double bound_s = std::max(1.0, 0.050 * kSpeed);
  double worst_s = 0.0;
  for (int run = 0; run < 3; ++run) {
    SCOPED_TRACE("run " + std::to_string(run));
    fs::remove_all(dir_ / "logs");
    // No shared memory: the client reads on across the kill (kLoopbackUdp).
    start_agent(kSpeed, {}, kLoopbackUdp);
    Client client(vehicle_, "test-ground", {}, tp::Transport::Udp);
    ASSERT_TRUE(client.wait_matched()) << agent_log();
    ASSERT_TRUE(accepted(client.heading(45.0 + 90.0 * run))) << agent_log();
    // 1.5 to 3 s of wall time: the kill lands anywhere in a chunk.
    const double run_for_s = 60.0 + 23.0 * run;
    std::optional<msg::Telemetry> last;
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < until) {
      client.telemetry_r.wait_for_data(5ms);
      for (const msg::Telemetry& t : client.telemetry_r.take_all()) {
        if (t.vehicle_id() == vehicle_) last = t;
      }
      if (last && last->loop_time_s() >= run_for_s) break;
    }
    ASSERT_TRUE(last.has_value());
    for (const msg::Telemetry& t : client.telemetry_r.take_all()) {
      if (t.vehicle_id() == vehicle_) last = t;
    }
    const std::int64_t kill_ns = mono_ns();
    ASSERT_EQ(kill(pid_, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(waitpid(pid_, &status, 0), pid_);
    pid_ = -1;
    ASSERT_TRUE(WIFSIGNALED(status));
    // What was published before the kill and is still on its way.
    double published_s = last->loop_time_s();
    const auto drain_until = std::chrono::steady_clock::now() + 300ms;
    while (std::chrono::steady_clock::now() < drain_until) {
      client.telemetry_r.wait_for_data(20ms);
      for (const msg::Telemetry& t : client.telemetry_r.take_all()) {
        if (t.vehicle_id() == vehicle_) published_s = std::max(published_s, t.loop_time_s());
      }
    }
    // The loop time at the kill, carried forward from the newest sample received before it.
    const double kill_loop_s =
        last->loop_time_s() + static_cast<double>(kill_ns - last->stamp_ns()) * 1e-9 * kSpeed;

    const std::vector<fs::path> files = files_in(dir_ / "logs");
    ASSERT_EQ(files.size(), 1u);
    helmtune::mcap::Reader r;
    r.open(files[0]);
    EXPECT_FALSE(r.used_summary());  // cut: no summary, no footer
    const auto recorded_tm = read_topic<msg::Telemetry>(files[0], "helmtune/telemetry");
    ASSERT_FALSE(recorded_tm.empty());
    // Nothing lost before the cut.
    for (std::size_t i = 0; i < recorded_tm.size(); ++i) {
      ASSERT_EQ(recorded_tm[i].message.seq(), i);
    }
    const double last_recorded_s = recorded_tm.back().message.loop_time_s();
    const double lost_s = published_s - last_recorded_s;
    std::printf(
        "kill -9: last published %.3f s of trial, last recorded %.3f s: lost %.3f s of trial "
        "(%.1f ms wall); %.3f s before the loop time at the kill (%.3f s)\n",
        published_s, last_recorded_s, lost_s, lost_s / kSpeed * 1e3, kill_loop_s - last_recorded_s,
        kill_loop_s);
    std::fflush(stdout);  // before the next fork
    EXPECT_LE(lost_s, bound_s);
    EXPECT_GE(lost_s, -0.125);  // a step's telemetry is recorded just before it is sent
    worst_s = std::max(worst_s, lost_s);
  }
  RecordProperty("worst_loss_trial_s", std::to_string(worst_s));
  std::printf("worst: %.3f s of trial, %.1f ms wall; bound %.3f s of trial\n", worst_s,
              worst_s / kSpeed * 1e3, bound_s);
}

// Runs helmtune-ctl with `args`; returns its exit status and its standard output.
std::pair<int, std::string> ctl(const std::string& args) {
  const std::string command = std::string(HELMTUNE_CTL) + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return {-1, ""};
  std::string out;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) out += buffer;
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

// AgentStatus says what the black box does: recording, its file, messages written (growing by
// every step's telemetry, 320 a second at --speed 40), none dropped, the bytes; helmtune-ctl
// status prints it. With --no-record: not recording, and why.
TEST_F(AgentFixture, AgentStatusCarriesTheRecorderState) {
  start_agent(40.0);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  ASSERT_TRUE(accepted(client.heading(30.0))) << agent_log();
  const auto s1 = client.wait_for(
      client.status_r, [](auto& s) { return s.recorder().messages() > 0; }, 10s);
  ASSERT_TRUE(s1.has_value()) << agent_log();
  const auto s2 = client.wait_for(
      client.status_r, [&](auto& s) { return s.uptime_s() > s1->uptime_s() + 0.5; }, 10s);
  ASSERT_TRUE(s2.has_value());
  const msg::RecorderHealth& r1 = s1->recorder();
  const msg::RecorderHealth& r2 = s2->recorder();
  EXPECT_TRUE(r2.recording());
  EXPECT_EQ(r2.files(), 1u);
  EXPECT_EQ(r2.dropped(), 0u);
  EXPECT_EQ(r2.files_deleted(), 0u);
  EXPECT_EQ(r2.warning(), "");
  const double wall_s = s2->uptime_s() - s1->uptime_s();
  const double per_s = static_cast<double>(r2.messages() - r1.messages()) / wall_s;
  std::printf("recorder: %.0f messages/s written at --speed 40, %llu bytes after %.1f s\n", per_s,
              static_cast<unsigned long long>(r2.bytes()), s2->uptime_s());
  std::fflush(stdout);  // before the next fork

  EXPECT_GT(per_s, 0.8 * 8.0 * 40.0);  // every step's telemetry, and the rest
  EXPECT_LT(per_s, 2.0 * 8.0 * 40.0);
  EXPECT_GT(r2.bytes(), r1.bytes());
  const std::vector<fs::path> files = files_in(dir_ / "logs");
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(r2.file(), files[0].filename().string());

  const std::string where =
      "--domain " + std::to_string(test_domain()) + " --vehicle " + vehicle_ + " ";
  const auto [rc, line] = ctl(where + "status");
  ASSERT_EQ(rc, 0) << line;
  EXPECT_NE(line.find(" rec=on rec_file=\"" + r2.file() + "\" rec_files=1 rec_msgs="),
            std::string::npos)
      << line;
  EXPECT_NE(line.find(" rec_dropped=0 "), std::string::npos) << line;
  const auto [jrc, json_text] = ctl(where + "status --json");
  ASSERT_EQ(jrc, 0) << json_text;
  const nlohmann::json j = nlohmann::json::parse(json_text.substr(0, json_text.find('\n')));
  EXPECT_EQ(j["recorder"]["file"], r2.file());
  EXPECT_GE(j["recorder"]["messages"].get<std::uint64_t>(), r2.messages());
  EXPECT_EQ(j["recorder"]["dropped"], 0);

  ASSERT_EQ(stop_agent(SIGTERM), 0) << agent_log();
  helmtune::mcap::Reader reader;
  reader.open(files[0]);
  EXPECT_TRUE(reader.used_summary());
  EXPECT_GT(reader.statistics().message_count, r2.messages());
  EXPECT_GT(fs::file_size(files[0]), r2.bytes());

  fs::remove_all(dir_ / "logs");
  start_agent(40.0, {}, {"--no-record"});
  Client again(vehicle_, "test-ground-2");
  const auto off = again.wait_for(
      again.status_r, [](auto& s) { return !s.recorder().warning().empty(); }, 10s);
  ASSERT_TRUE(off.has_value()) << agent_log();
  EXPECT_FALSE(off->recorder().recording());
  EXPECT_EQ(off->recorder().file(), "");
  EXPECT_EQ(off->recorder().messages(), 0u);
  EXPECT_EQ(off->recorder().warning(), "off: recording.enabled is false or --no-record");
  ASSERT_EQ(stop_agent(SIGTERM), 0) << agent_log();
  EXPECT_FALSE(fs::exists(dir_ / "logs"));
}

// recording.max_total_mb 2 with files of 1.2 s (48 s of trial): the oldest recordings of this
// vehicle go, each deletion an event naming the file; another role's file and the current
// file stay; what is left fits the cap but for the last file's summary.
TEST_F(AgentFixture, TheTotalSizeCapDeletesTheOldestRecordings) {
  const fs::path logs = dir_ / "logs";
  fs::create_directories(logs);
  const std::string oldest = vehicle_ + "_agent_20250101T000000Z.mcap";
  const std::string older = vehicle_ + "_agent_20250102T000000Z.mcap";
  const std::string station = vehicle_ + "_ground_20250101T000000Z.mcap";
  std::ofstream(logs / oldest) << std::string(1'500'000, 'x');
  std::ofstream(logs / older) << std::string(400'000, 'x');
  std::ofstream(logs / station) << std::string(3'000'000, 'x');
  config_["recording"]["rotate_minutes"] = 0.02;
  config_["recording"]["rotate_mb"] = 1;
  config_["recording"]["max_total_mb"] = 2;
  constexpr std::uint64_t kCap = 2 * 1048576;
  start_agent(40.0);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  ASSERT_TRUE(accepted(client.heading(200.0))) << agent_log();
  std::vector<std::string> heard;  // deletions the link told of (the first ones may precede it)
  std::optional<msg::AgentStatus> status;
  const std::string prefix = "recording: deleted ";
  auto name_in = [&](const std::string& text) {
    const std::size_t at = text.find(prefix) + prefix.size();
    return text.substr(at, text.find(' ', at) - at);
  };
  const auto end = std::chrono::steady_clock::now() + 8s;
  while (std::chrono::steady_clock::now() < end) {
    client.heartbeat();
    client.event_r.wait_for_data(50ms);
    for (const msg::AgentEvent& e : client.event_r.take_all()) {
      if (e.vehicle_id() != vehicle_ || e.text().rfind(prefix, 0) != 0) continue;
      EXPECT_EQ(e.source(), "recording");
      EXPECT_EQ(e.severity(), msg::EVENT_INFO);
      EXPECT_NE(e.text().find(" over the cap of 2.0 MiB"), std::string::npos) << e.text();
      heard.push_back(name_in(e.text()));
    }
    for (const msg::AgentStatus& s : client.status_r.take_all()) status = s;
  }
  ASSERT_EQ(stop_agent(SIGTERM), 0) << agent_log();
  // Every deletion, in order, from the log.
  std::vector<std::string> deleted;
  std::istringstream log(agent_log());
  for (std::string line; std::getline(log, line);) {
    if (line.find("] " + prefix) != std::string::npos) deleted.push_back(name_in(line));
  }
  ASSERT_GE(deleted.size(), 3u) << agent_log();
  EXPECT_EQ(deleted[0], oldest);  // at the start: 1.9 MB and the new file are over 2 MiB
  EXPECT_EQ(deleted[1], older);
  EXPECT_NE(agent_log().find("recording: deleted " + oldest + " (1.4 MiB)"), std::string::npos)
      << agent_log();
  ASSERT_FALSE(heard.empty());
  for (const std::string& h : heard) {
    EXPECT_NE(std::find(deleted.begin(), deleted.end(), h), deleted.end()) << h;
  }
  ASSERT_TRUE(status.has_value());
  EXPECT_GE(status->recorder().files_deleted(), 2u);
  EXPECT_LE(status->recorder().files_deleted(), deleted.size());
  EXPECT_EQ(status->recorder().dropped(), 0u);

  EXPECT_TRUE(fs::exists(logs / station));
  std::vector<fs::path> left;
  for (const fs::path& f : files_in(logs)) {
    if (f.filename().string().rfind(vehicle_ + "_agent_", 0) == 0) left.push_back(f);
  }
  ASSERT_GE(left.size(), 2u);
  std::uint64_t total = 0;
  for (const fs::path& f : left) {
    total += fs::file_size(f);
    for (const std::string& d : deleted) EXPECT_LT(d, f.filename().string());  // oldest went
  }
  // The last file's summary (its schemas again, the chunk index) came after the last check.
  helmtune::mcap::Reader last;
  last.open(left.back());
  EXPECT_TRUE(last.used_summary());
  std::uint64_t schemas = 0;
  for (const auto& [id, schema] : last.schemas()) schemas += schema.data.size();
  std::printf("cap 2 MiB: %zu files deleted, %zu left, %llu bytes (summary %llu)\n", deleted.size(),
              left.size(), static_cast<unsigned long long>(total),
              static_cast<unsigned long long>(schemas));
  EXPECT_LE(total, kCap + schemas + 64 * 1024);
  EXPECT_GT(total + fs::file_size(left.front()), kCap);  // one more would not have fitted
}

// Every line the agent logs reaches helmtune/event and the black box (like ROS's rosout):
// the start, DDS, the gains store's recovery, a malformed command, the identification's CPU,
// the stop. Only the command answers are left out: they are on helmtune/command_ack.
TEST_F(AgentFixture, EveryLogLineIsAnEventInTheRecording) {
  fs::create_directories(dir_ / "state");
  std::ofstream(dir_ / "state" / "approved_gains.json.tmp") << "{\"half\": ";
  start_agent(40.0);
  Client client(vehicle_);
  ASSERT_TRUE(client.wait_matched()) << agent_log();
  ASSERT_TRUE(accepted(client.heading(60.0))) << agent_log();
  msg::Command bad;
  bad.kind(static_cast<msg::CommandKind>(99));
  const auto refused = client.send(bad);
  ASSERT_TRUE(refused.has_value());
  EXPECT_EQ(refused->result(), msg::RESULT_REJECTED);
  client.wait_for(
      client.telemetry_r, [](auto& t) { return t.loop_time_s() > 25.0; }, 10s);
  ASSERT_TRUE(accepted(client.send(msg::CMD_START_EXPERIMENT))) << agent_log();
  ASSERT_TRUE(
      client
          .wait_for(
              client.proposal_r, [](auto& p) { return p.state() == msg::PROPOSAL_PENDING; }, 30s)
          .has_value())
      << agent_log();
  ASSERT_EQ(stop_agent(SIGTERM), 0) << agent_log();

  const auto events = recorded<msg::AgentEvent>(dir_ / "logs", "helmtune/event");
  const auto acks = recorded<msg::CommandAck>(dir_ / "logs", "helmtune/command_ack");
  auto is_event = [&](const std::string& text) {
    return std::any_of(events.begin(), events.end(),
                       [&](const msg::AgentEvent& e) { return e.text() == text; });
  };
  auto is_ack = [&](const std::string& text) {
    return std::any_of(acks.begin(), acks.end(), [&](const msg::CommandAck& a) {
      return text.find(" from " + a.sender() + ": ") != std::string::npos &&
             (a.reason().empty() || text.find(a.reason()) != std::string::npos);
    });
  };
  std::istringstream log(agent_log());
  std::string line;
  int lines = 0, answers = 0, early = 0;
  while (std::getline(log, line)) {
    std::string text;
    if (line.rfind("[", 0) == 0 && line.find("] ") != std::string::npos) {
      text = line.substr(line.find("] ") + 2);
      if (text.rfind("warning: ", 0) == 0) text = text.substr(9);
    } else if (line.rfind("helmtune-agent: warning: ", 0) == 0) {
      text = line.substr(25);
      ++early;
    } else {
      continue;
    }
    ++lines;
    if (is_event(text)) continue;
    if (is_ack(text)) {
      ++answers;
      continue;
    }
    ADD_FAILURE() << "logged, not an event: " << line;
  }
  EXPECT_GE(lines, 8);
  EXPECT_EQ(early, 1);
  EXPECT_GE(answers, 2);  // the heading and the experiment (the malformed one: an event)
  for (const char* part : {"helmtune-agent ", "dds: ", "left by an interrupted save",
                           "rejected: unknown command kind 99", " ms of CPU",
                           "stopped by signal Terminated: rudder centred"}) {
    EXPECT_TRUE(std::any_of(events.begin(), events.end(), [&](const msg::AgentEvent& e) {
      return e.text().find(part) != std::string::npos;
    })) << part;
  }
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().text(), "stopped by signal Terminated: rudder centred");
  EXPECT_EQ(events.back().source(), "agent");
}

}  // namespace
