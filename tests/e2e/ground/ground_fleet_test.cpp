// One helmtune-ground in front of three helmtune-agent processes (charlie.json on the simulated
// vessel at 20x, vehicles usv-a, usv-b, usv-c, each with its own state and recording
// directories): the station lists all three, and its heartbeat keeps the ground link of a
// vehicle it does not show, so an experiment on usv-a runs on while usv-b is on screen for
// longer than usv-a's safety.ground_link_timeout_s. The agent judges the link on its wall
// clock, not on the 20x loop time, so the wait is longer than the shipped 10 s of wall time;
// the shipped interval end rule would end the experiment within about 5 s of wall time, so the
// agents end it by consistency over 50 half-periods instead (about 15 s of wall time).
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "helmtune/test_support/dds_domain.hpp"
#include "helmtune/test_support/process.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/test_support/shell.hpp"
#include "helmtune/test_support/tmux.hpp"
#include "screen_text.hpp"

namespace {

namespace fs = std::filesystem;
namespace ts = helmtune::test_support;
using helmtune::ground_e2e::has_line_with;
using helmtune::ground_e2e::lines_of;
using ts::quote;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

const std::vector<std::string> kVehicles = {"usv-a", "usv-b", "usv-c"};

// What supervisor.cpp logs when the ground-link watchdog ends an experiment.
constexpr const char* kLinkAbort = "experiment aborted, holding the heading";

// The vehicle picker's rows: "* usv-a   LINK OK   0.1s SELF_OSCILLATION", by vehicle id.
struct PickerRow {
  bool current = false;
  std::string link;
  double age_s = 0.0;
  std::string mode;
};

std::map<std::string, PickerRow> picker_rows(const std::string& screen) {
  std::map<std::string, PickerRow> rows;
  const std::regex row(
      R"((\*| ) (usv-[a-z])\s+(LINK OK|LINK STALE|LINK LOST|NO DATA)\s+(\d+\.\d)s ([A-Z_]+))");
  for (const std::string& line : lines_of(screen)) {
    std::smatch m;
    if (!std::regex_search(line, m, row)) continue;
    rows[m[2].str()] = {m[1].str() == "*", m[3].str(), std::stod(m[4].str()), m[5].str()};
  }
  return rows;
}

// The vehicle named in the header (first line of the screen), among kVehicles.
std::string header_vehicle(const std::string& screen) {
  const std::vector<std::string> lines = lines_of(screen);
  if (lines.empty()) return {};
  for (const std::string& v : kVehicles) {
    if (lines[0].find(v) != std::string::npos) return v;
  }
  return {};
}

class GroundFleet : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(ts::TmuxSession::available()) << "tmux is required";
    tmux_.give_up_on("GROUND EXITED");
  }

  void TearDown() override {
    tmux_.kill();
    for (ts::ChildProcess& agent : agents_) agent.stop();
    if (HasFailure()) {
      std::cerr << "---- last screen\n"
                << tmux_.last_screen() << "---- ground stderr\n"
                << ts::read_file(dir_ / "ground.err");
      for (const std::string& v : kVehicles) {
        const std::string log = agent_log(v);
        std::cerr << "---- " << v << " log (tail)\n"
                  << log.substr(log.size() > 2000 ? log.size() - 2000 : 0) << "\n";
      }
    }
  }

  std::string agent_log(const std::string& vehicle) const {
    return ts::read_file(dir_ / (vehicle + ".log"));
  }

  // config/charlie.json as shipped but for the end rule; the state and recordings of each
  // vehicle in its own directory under the scratch directory.
  void start_agents() {
    std::ifstream in(std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json");
    nlohmann::json shipped = nlohmann::json::parse(in);
    shipped["experiment"]["end_rule"] = "consistency";
    const std::string config = (dir_ / "agent.json").string();
    std::ofstream(config) << shipped.dump(2);
    for (const std::string& v : kVehicles) {
      agents_.emplace_back(std::vector<std::string>{HELMTUNE_AGENT, "--config", config, "--speed",
                                                    "20", "--domain", domain_, "--vehicle", v,
                                                    "--state-dir", (dir_ / v / "state").string(),
                                                    "--record-dir", (dir_ / v / "logs").string()},
                           dir_ / (v + ".log"));
      ASSERT_TRUE(agents_.back().started()) << v;
    }
  }

  void start_ground() {
    const std::string command = quote(HELMTUNE_GROUND) + " --domain " + domain_ +
                                " --vehicle usv-a --sender " + quote(sender_) + " 2>" +
                                quote((dir_ / "ground.err").string()) +
                                "; echo GROUND EXITED $?; sleep 600";
    ASSERT_TRUE(tmux_.start(command, 120, 40)) << "tmux new-session failed";
  }

  ts::ProgramResult ctl(const std::string& vehicle, const std::vector<std::string>& args) {
    std::vector<std::string> argv = {HELMTUNE_CTL, "--domain",  domain_, "--vehicle",
                                     vehicle,      "--timeout", "5"};
    argv.insert(argv.end(), args.begin(), args.end());
    return ts::run_program(argv);
  }

  // The first JSON line of `topic` that `helmtune-ctl ... watch --json` or `status --json`
  // printed for `vehicle`.
  std::optional<nlohmann::json> json_line(const std::string& out, const std::string& topic) {
    std::istringstream in(out);
    for (std::string line; std::getline(in, line);) {
      const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
      if (!j.is_discarded() && j.value("topic", "") == topic) return j;
    }
    return std::nullopt;
  }

  std::optional<nlohmann::json> status_of(const std::string& vehicle) {
    const ts::ProgramResult r = ctl(vehicle, {"status", "--json"});
    EXPECT_EQ(r.status, 0) << r.err;
    return json_line(r.out, "status");
  }

  // The mode of the vehicle's next telemetry sample, from helmtune-ctl watch.
  std::string mode_of(const std::string& vehicle) {
    const ts::ProgramResult r =
        ctl(vehicle, {"watch", "--topics", "telemetry", "--count", "1", "--json"});
    const std::optional<nlohmann::json> t = json_line(r.out, "telemetry");
    return t ? t->value("mode", "") : "no telemetry: " + r.err;
  }

  ts::ScratchDir scratch_{"helmtune-ground-fleet"};
  const fs::path dir_ = scratch_.path();
  const std::string domain_ = std::to_string(ts::test_domain(ts::kGroundE2eDomains));
  const std::string sender_ = "e2e-fleet-" + std::to_string(getpid());
  ts::TmuxSession tmux_{"helmtune-ground-fleet-" + std::to_string(getpid())};
  std::vector<ts::ChildProcess> agents_;
};

TEST_F(GroundFleet, HeartbeatKeepsAnExperimentRunningWhileAnotherVehicleIsShown) {
  ASSERT_NO_FATAL_FAILURE(start_agents());
  ASSERT_NO_FATAL_FAILURE(start_ground());
  ASSERT_TRUE(tmux_.wait_for_text("LINK OK", 30s)) << "no telemetry on the screen";

  // The picker lists the three vehicles, usv-a (shown first) marked current.
  tmux_.keys("v");
  const auto listed = tmux_.wait_for(
      [](const std::string& s) {
        const auto rows = picker_rows(s);
        if (rows.size() != 3) return false;
        for (const auto& [id, row] : rows) {
          if (row.link != "LINK OK") return false;
        }
        return true;
      },
      20s);
  ASSERT_TRUE(listed) << "the picker does not list three vehicles with their link OK";
  const auto rows = picker_rows(*listed);
  EXPECT_EQ(rows.size(), 3u);
  for (const std::string& v : kVehicles) {
    ASSERT_EQ(rows.count(v), 1u) << v << " not in the picker";
    EXPECT_EQ(rows.at(v).current, v == "usv-a") << v;
    EXPECT_LT(rows.at(v).age_s, 1.0) << v;
  }
  tmux_.keys("Escape");

  // The experiment on usv-a from helmtune-ctl, once the heading has settled on 10 deg. Many
  // half-periods, so that it is still collecting when the wait below ends.
  const ts::ProgramResult heading = ctl("usv-a", {"heading", "10"});
  ASSERT_EQ(heading.status, 0) << heading.out << heading.err;
  ts::ProgramResult start;
  for (int i = 0; i < 30; ++i) {
    start = ctl("usv-a", {"experiment", "--half-periods", "50", "--time-limit", "3600"});
    if (start.status == 0) break;
    std::this_thread::sleep_for(300ms);
  }
  ASSERT_EQ(start.status, 0) << "experiment refused: " << start.out << start.err;
  ASSERT_TRUE(tmux_.wait_for(
      [](const std::string& s) {
        return header_vehicle(s) == "usv-a" && has_line_with(s, {"SELF_OSCILLATION"});
      },
      10s))
      << "usv-a's experiment is not on the screen";

  // usv-b on screen: the picker opens on usv-a, Down to usv-b, Enter.
  tmux_.keys("v");
  ASSERT_TRUE(tmux_.wait_for_text("VEHICLES", 5s));
  tmux_.keys("Down");
  tmux_.keys("Enter");
  ASSERT_TRUE(tmux_.wait_for(
      [](const std::string& s) {
        return header_vehicle(s) == "usv-b" && s.find("VEHICLES") == std::string::npos;
      },
      5s))
      << "the station does not show usv-b";
  const std::optional<nlohmann::json> before = status_of("usv-a");
  ASSERT_TRUE(before) << "no status of usv-a";
  const auto shown_b = Clock::now();

  // Longer than usv-a's ground-link timeout, read from its published limits.
  const ts::ProgramResult limits = ctl("usv-a", {"limits", "--json"});
  const std::optional<nlohmann::json> l = json_line(limits.out, "limits");
  ASSERT_TRUE(l) << limits.out << limits.err;
  const double timeout_s = l->value("ground_link_timeout_s", 0.0);
  EXPECT_DOUBLE_EQ(timeout_s, 10.0) << "the shipped charlie.json";
  const auto wait = std::chrono::duration<double>(timeout_s + 2.0);
  while (Clock::now() - shown_b < wait) {
    std::this_thread::sleep_for(500ms);
    ASSERT_EQ(header_vehicle(tmux_.screen()), "usv-b") << "the station left usv-b";
  }

  // usv-a heard the station all the while: heartbeats at 1 Hz, the last one recent.
  const std::optional<nlohmann::json> after = status_of("usv-a");
  ASSERT_TRUE(after) << "no status of usv-a";
  const double waited_s = std::chrono::duration<double>(Clock::now() - shown_b).count();
  const auto beats = after->value("heartbeats_received", std::uint64_t{0}) -
                     before->value("heartbeats_received", std::uint64_t{0});
  EXPECT_GE(static_cast<double>(beats), waited_s - 3.0) << "over " << waited_s << " s";
  EXPECT_LE(static_cast<double>(beats), waited_s + 3.0) << "over " << waited_s << " s";
  EXPECT_LT(after->value("last_ground_contact_s", 1e9), 2.5);

  // Still running, or ended by itself with a proposal; never by the link watchdog.
  const std::string log = agent_log("usv-a");
  EXPECT_EQ(log.find(kLinkAbort), std::string::npos) << "usv-a's experiment hit the link abort";
  const std::string mode = mode_of("usv-a");
  RecordProperty("usv_a_mode", mode);
  if (mode != "SELF_OSCILLATION") {
    EXPECT_EQ(mode, "HEADING_HOLD");
    const ts::ProgramResult s = ctl("usv-a", {"status", "--json"});
    EXPECT_TRUE(json_line(s.out, "proposal")) << "usv-a left SELF_OSCILLATION without a proposal";
  }

  // The station's own view of usv-a from usv-b's screen: link OK, the experiment's mode or
  // heading hold after it.
  tmux_.keys("v");
  const auto picker =
      tmux_.wait_for([](const std::string& s) { return picker_rows(s).size() == 3; }, 5s);
  ASSERT_TRUE(picker);
  const auto now_rows = picker_rows(*picker);
  EXPECT_TRUE(now_rows.at("usv-b").current);
  EXPECT_EQ(now_rows.at("usv-a").link, "LINK OK");
  const std::set<std::string> running_or_done = {"SELF_OSCILLATION", "HEADING_HOLD"};
  EXPECT_EQ(running_or_done.count(now_rows.at("usv-a").mode), 1u) << now_rows.at("usv-a").mode;
}

}  // namespace
