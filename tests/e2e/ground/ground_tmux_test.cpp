// helmtune-ground end to end: helmtune-agent (simulated vessel, 20x) and helmtune-ground as
// separate processes on loopback DDS; the ground station runs in a detached tmux session of
// its own (own socket), is driven with send-keys and read with capture-pane. Each test process
// uses its own DDS domain id and vehicle id.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "helmtune/test_support/dds_domain.hpp"
#include "helmtune/test_support/process.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/test_support/shell.hpp"
#include "helmtune/test_support/tmux.hpp"
#include "helmtune/transport/transport.hpp"
#include "screen_text.hpp"

namespace {

namespace fs = std::filesystem;
namespace ts = helmtune::test_support;
namespace tp = helmtune::transport;
using helmtune::ground_e2e::has_line_with;
using helmtune::ground_e2e::lines_of;
using ts::quote;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

int test_domain() { return ts::test_domain(ts::kGroundE2eDomains); }

constexpr double kLinkTimeoutS = 3.0;

// The numbers of the first gains row named `name`: active, then proposed when shown.
std::vector<double> gain_row(const std::string& screen, const std::string& name) {
  const std::string number = R"((-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?))";
  const std::regex row(name + R"(\s+)" + number + R"((?:\s+)" + number + ")?");
  for (const std::string& line : lines_of(screen)) {
    std::smatch m;
    if (!std::regex_search(line, m, row)) continue;
    std::vector<double> values{std::stod(m[1].str())};
    if (m[2].matched) values.push_back(std::stod(m[2].str()));
    return values;
  }
  return {};
}

std::optional<unsigned> pending_proposal(const std::string& screen) {
  std::smatch m;
  if (std::regex_search(screen, m, std::regex(R"(proposal #(\d+) PENDING)"))) {
    return static_cast<unsigned>(std::stoul(m[1].str()));
  }
  return std::nullopt;
}

// The SGR parameters in force at byte `at` of a line captured with escapes (capture-pane -e):
// every parameter since the last reset.
std::vector<int> sgr_at(const std::string& line, std::size_t at) {
  std::vector<int> params;
  const std::regex sgr("\x1b\\[([0-9;]*)m");
  for (auto it = std::sregex_iterator(line.begin(), line.end(), sgr); it != std::sregex_iterator();
       ++it) {
    if (static_cast<std::size_t>(it->position()) >= at) break;
    const std::string list = (*it)[1].str();
    if (list.empty()) params.clear();
    std::istringstream in(list);
    for (std::string p; std::getline(in, p, ';');) {
      const int v = p.empty() ? 0 : std::stoi(p);
      if (v == 0) {
        params.clear();
      } else {
        params.push_back(v);
      }
    }
  }
  return params;
}

bool has(const std::vector<int>& params, int v) {
  return std::find(params.begin(), params.end(), v) != params.end();
}

// A colour among SGR parameters: foreground or background 30-38, 40-48, 90-97, 100-107;
// 39 and 49 are the terminal's default colours.
bool has_colour(const std::vector<int>& params) {
  return std::any_of(params.begin(), params.end(), [](int v) {
    return (v >= 30 && v <= 38) || (v >= 40 && v <= 48) || (v >= 90 && v <= 97) ||
           (v >= 100 && v <= 107);
  });
}

// Any colour set anywhere in a captured line.
bool any_colour(const std::string& line) {
  const std::regex sgr("\x1b\\[([0-9;]*)m");
  for (auto it = std::sregex_iterator(line.begin(), line.end(), sgr); it != std::sregex_iterator();
       ++it) {
    std::vector<int> params;
    std::istringstream in((*it)[1].str());
    for (std::string p; std::getline(in, p, ';');) params.push_back(p.empty() ? 0 : std::stoi(p));
    if (has_colour(params)) return true;
  }
  return false;
}

// The rudder value of the rudder line: "-35 [---|==#--] +35  +10.0 deg".
std::optional<double> rudder_value(const std::string& screen) {
  std::smatch m;
  if (std::regex_search(screen, m, std::regex(R"(\] \+\d+\s+([-+]\d+\.\d) deg)"))) {
    return std::stod(m[1].str());
  }
  return std::nullopt;
}

// The heading line's figures: heading, reference, error [deg].
std::optional<std::array<double, 3>> heading_figures(const std::string& screen) {
  std::smatch m;
  const std::regex figures(R"((\d+\.\d) ref\s+(\d+\.\d) err\s+([-+]\d+\.\d))");
  if (!std::regex_search(screen, m, figures)) return std::nullopt;
  return std::array<double, 3>{std::stod(m[1].str()), std::stod(m[2].str()), std::stod(m[3].str())};
}

// The heading chart's axis labels, top to bottom ("355.0 :").
std::vector<double> heading_labels(const std::string& screen) {
  std::vector<double> out;
  const std::regex label(R"((?:^|[^\d.])(\d{1,3}\.\d) :)");
  for (const std::string& line : lines_of(screen)) {
    std::smatch m;
    if (std::regex_search(line, m, label)) out.push_back(std::stod(m[1].str()));
  }
  return out;
}

double wrap180(double deg) {
  double v = std::fmod(deg + 180.0, 360.0);
  if (v < 0.0) v += 360.0;
  return v - 180.0;
}

// The text inside the overlay box's side frames ("│ text │"), lines joined by one space.
std::string box_text(const std::string& screen) {
  const std::string side = "\xe2\x94\x82";  // U+2502
  std::string out;
  for (const std::string& line : lines_of(screen)) {
    const std::size_t a = line.find(side), b = line.rfind(side);
    if (a == std::string::npos || b == a) continue;
    std::string inner = line.substr(a + side.size(), b - a - side.size());
    const std::size_t first = inner.find_first_not_of(' '), last = inner.find_last_not_of(' ');
    if (first == std::string::npos) continue;
    out += (out.empty() ? "" : " ") + inner.substr(first, last - first + 1);
  }
  return out;
}

class GroundE2e : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(ts::TmuxSession::available()) << "tmux is required";
    tmux_.give_up_on("GROUND EXITED");

    std::ifstream in(std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json");
    nlohmann::json config = nlohmann::json::parse(in);
    config["rudder"]["rate_deg_s"] = 1000.0;
    config["simulation"]["wave"]["torque_std_v_rad"] = 0.0;
    config["state_dir"] = (dir_ / "state").string();
    config["recording"]["directory"] = (dir_ / "logs").string();
    config_path_ = (dir_ / "agent.json").string();
    std::ofstream(config_path_) << config.dump(2);
  }

  void TearDown() override {
    tmux_.kill();
    agent_.stop();
    if (HasFailure()) {
      std::cerr << "---- last screen\n"
                << tmux_.last_screen() << "---- ground stderr\n"
                << ts::read_file(dir_ / "ground.err") << "---- agent log (tail)\n";
      const std::string log = ts::read_file(dir_ / "agent.log");
      std::cerr << log.substr(log.size() > 3000 ? log.size() - 3000 : 0) << "\n";
    }
  }

  // config/charlie.json as shipped (40 deg/s servo, noisy 2 Hz compass, waves); only the
  // state and recording directories moved into the scratch directory.
  void use_shipped_plant() {
    std::ifstream in(std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json");
    nlohmann::json config = nlohmann::json::parse(in);
    config["state_dir"] = (dir_ / "state").string();
    config["recording"]["directory"] = (dir_ / "logs").string();
    std::ofstream(config_path_) << config.dump(2);
  }

  void start_agent(const std::string& speed = "20") {
    agent_ = ts::ChildProcess({HELMTUNE_AGENT, "--config", config_path_, "--speed", speed,
                               "--domain", std::to_string(test_domain()), "--vehicle", vehicle_},
                              dir_ / "agent.log");
    ASSERT_TRUE(agent_.started());
  }

  // The ground station in a detached 120x40 tmux session; the pane stays after it exits.
  void start_ground(const std::string& env = {}, int columns = 120, int rows = 40) {
    const std::string command =
        env + " " + quote(HELMTUNE_GROUND) + " --domain " + std::to_string(test_domain()) +
        " --vehicle " + quote(vehicle_) + " --sender " + quote("e2e-" + vehicle_) +
        " --link-timeout " + std::to_string(kLinkTimeoutS) + " 2>" +
        quote((dir_ / "ground.err").string()) + "; echo GROUND EXITED $?; sleep 600";
    ASSERT_TRUE(tmux_.start(command, columns, rows)) << "tmux new-session failed";
  }

  // Opens the detail view (Up, Enter) and steps it with `step` ("Up": older, "Down": newer)
  // until an event holding `text` shows, waiting up to 2 s a step; nullopt after `steps`.
  std::optional<std::string> event_detail_with(const std::string& text, const std::string& step,
                                               int steps) {
    tmux_.keys("Up");
    tmux_.keys("Enter");
    std::optional<std::string> detail;
    for (int i = 0; i < steps && !detail; ++i) {
      detail = tmux_.wait_for(
          [&](const std::string& x) {
            return x.find("EVENT") != std::string::npos &&
                   box_text(x).find(text) != std::string::npos;
          },
          2s);
      if (!detail) tmux_.keys(step);
    }
    return detail;
  }

  // Agent and station up, the link shown OK, heading hold on 90 deg.
  void bring_up(const std::string& speed = "20", int columns = 120, int rows = 40) {
    start_agent(speed);
    start_ground({}, columns, rows);
    ASSERT_TRUE(tmux_.wait_for_text("LINK OK", 60s)) << "no telemetry on the screen";
    // Once in a while a key sent right after the first screen never reaches the station
    // (seen in 1 of 3 runs under load): press again until the form is there.
    bool form = false;
    for (int press = 0; press < 3 && !form; ++press) {
      tmux_.keys("h");
      form = tmux_.wait_for_text("SET HEADING", 4s).has_value();
    }
    ASSERT_TRUE(form) << "no heading form";
    tmux_.type("90");
    tmux_.keys("Enter");
    ASSERT_TRUE(tmux_.wait_for_text("HEADING_HOLD", 30s));
    // The agent refuses an experiment until the heading has come close to the reference.
    const std::regex err_field(R"(err\s+([-+]?[0-9]+\.[0-9]))");
    ASSERT_TRUE(tmux_.wait_for(
        [&](const std::string& s) {
          std::smatch m;
          return std::regex_search(s, m, err_field) && std::abs(std::stod(m[1].str())) < 5.0;
        },
        60s))
        << "the heading did not settle on 90 deg";
  }

  // Starts an experiment with the form's defaults; returns the pending proposal's id.
  unsigned run_experiment() {
    tmux_.keys("e");
    EXPECT_TRUE(tmux_.wait_for_text("START EXPERIMENT", 10s)) << "no experiment form";
    tmux_.keys("Enter");
    const auto s =
        tmux_.wait_for([](const std::string& x) { return pending_proposal(x).has_value(); }, 90s);
    if (!s) {
      ADD_FAILURE() << "no pending proposal on the screen";
      return 0;
    }
    return *pending_proposal(*s);
  }

  void choose_the_corrected_model(int columns, int rows);

  // The agent's configuration as written in SetUp, changed by `edit`.
  void edit_config(const std::function<void(nlohmann::json&)>& edit) {
    std::ifstream in(config_path_);
    nlohmann::json config = nlohmann::json::parse(in);
    edit(config);
    std::ofstream(config_path_) << config.dump(2);
  }

  // The pane with its colours and attributes as SGR escapes.
  std::string escaped_screen() {
    return ts::run("tmux -L " + quote(socket_) + " -f /dev/null capture-pane -e -p -t gs " +
                   "2>/dev/null")
        .out;
  }

  ts::ScratchDir scratch_{"helmtune-ground-e2e"};
  const fs::path dir_ = scratch_.path();
  const std::string vehicle_ = "gse2e" + std::to_string(getpid());
  const std::string socket_ = "helmtune-ground-e2e-" + std::to_string(getpid());
  ts::TmuxSession tmux_{socket_};
  std::string config_path_;
  ts::ChildProcess agent_;
};

TEST_F(GroundE2e, ApprovalSwitchesToTheProposedGains) {
  ASSERT_NO_FATAL_FAILURE(bring_up());
  const unsigned id = run_experiment();
  ASSERT_GT(id, 0u);
  const std::vector<double> k_i = gain_row(tmux_.screen(), "K_I");
  ASSERT_EQ(k_i.size(), 2u) << "K_I row without a proposed value";
  const double proposed = k_i[1];

  tmux_.keys("a");
  const std::string confirm = "approve proposal " + std::to_string(id);
  ASSERT_TRUE(tmux_.wait_for(
      [&](const std::string& s) { return has_line_with(s, {confirm.c_str()}); }, 10s))
      << "the confirmation does not show the proposal id";
  tmux_.keys("y");
  EXPECT_TRUE(tmux_.wait_for(
      [](const std::string& s) {
        return has_line_with(s, {"approve", "accept"});
      },
      30s))
      << "no acknowledgement of the approval";
  EXPECT_TRUE(tmux_.wait_for(
      [&](const std::string& s) {
        const std::vector<double> row = gain_row(s, "K_I");
        return !row.empty() && std::fabs(row[0] - proposed) <= 1e-3 * std::fabs(proposed);
      },
      30s))
      << "active K_I did not become " << proposed;
  EXPECT_TRUE(tmux_.wait_for_text("proposal #" + std::to_string(id) + " APPROVED", 10s));
}

// The shipped boat as it is, at 40x: the station shows the refined estimate with its 95 %
// interval; the operator designs the proposal from the corrected DF model from the keyboard;
// the new proposal id shows with CORRECTED, and only it can be approved. `columns` x `rows`:
// the two-column layout from 120 columns, the stacked one at 80x24.
void GroundE2e::choose_the_corrected_model(int columns, int rows) {
  ts::TmuxSession& tmux = tmux_;
  use_shipped_plant();
  ASSERT_NO_FATAL_FAILURE(bring_up("40", columns, rows));
  const unsigned first = run_experiment();
  ASSERT_GT(first, 0u);

  // I_r: paper, corrected, then the refined value with its interval.
  const std::regex inertia(R"(I_r\s+(\d+)\s+(\d+)\s+(\d+) \[(\d+)-(\d+)\])");
  std::smatch m;
  const auto table =
      tmux.wait_for([&](const std::string& x) { return std::regex_search(x, m, inertia); }, 10s);
  ASSERT_TRUE(table) << "no refined I_r with its interval on the screen";
  std::regex_search(*table, m, inertia);
  const double refined = std::stod(m[3].str()), lower = std::stod(m[4].str()),
               upper = std::stod(m[5].str());
  EXPECT_LE(lower, refined);
  EXPECT_GE(upper, refined);
  EXPECT_NEAR(refined / 285.51, 1.0, 0.10) << "refined I_r against the simulated truth";
  EXPECT_TRUE(has_line_with(*table, {"from REFINED"})) << "not designed from the refined fit";

  tmux.keys("c");
  ASSERT_TRUE(tmux.wait_for_all({"DESIGN FROM WHICH MODEL?", "CORRECTED DF", "under a NEW"}, 10s))
      << "no model choice overlay";
  tmux.keys("2");
  const unsigned second = first + 1;
  const std::string pending = "proposal #" + std::to_string(second) + " PENDING";
  const auto chosen = tmux.wait_for_all(
      {pending + "  replaces #" + std::to_string(first), "from CORRECTED DF"}, 30s);
  ASSERT_TRUE(chosen) << "the new proposal from the corrected DF model is not shown";
  EXPECT_TRUE(tmux.wait_for(
      [](const std::string& x) { return has_line_with(x, {"accepted CHOOSE_MODEL"}); }, 10s))
      << "no acknowledgement of the model choice";

  // 'a' now confirms the new proposal only.
  tmux.keys("a");
  const std::regex confirm(R"(approve proposal (\d+) \(experiment)");
  const auto dialog =
      tmux.wait_for([&](const std::string& x) { return std::regex_search(x, m, confirm); }, 10s);
  ASSERT_TRUE(dialog) << "no approval confirmation";
  std::regex_search(*dialog, m, confirm);
  EXPECT_EQ(std::stoul(m[1].str()), second);
  EXPECT_TRUE(has_line_with(*dialog, {"gains from the CORRECTED DF model"}));
  tmux.keys("y");
  const std::string id = "#" + std::to_string(second);
  EXPECT_TRUE(tmux.wait_for_all(
      {"proposal " + id + " APPROVED", (columns >= 120 ? "active from " : "act ") + id}, 30s))
      << "the corrected DF proposal was not approved";
}

TEST_F(GroundE2e, OperatorChoosesTheCorrectedModelOnTheShippedPlantAt120x40) {
  choose_the_corrected_model(120, 40);
}

TEST_F(GroundE2e, OperatorChoosesTheCorrectedModelOnTheShippedPlantAt80x24) {
  choose_the_corrected_model(80, 24);
}

TEST_F(GroundE2e, RejectionKeepsTheActiveGains) {
  ASSERT_NO_FATAL_FAILURE(bring_up());
  const unsigned id = run_experiment();
  ASSERT_GT(id, 0u);
  const std::vector<double> before = gain_row(tmux_.screen(), "K_I");
  ASSERT_FALSE(before.empty());

  tmux_.keys("r");
  const std::string confirm = "reject proposal " + std::to_string(id);
  ASSERT_TRUE(tmux_.wait_for(
      [&](const std::string& s) { return has_line_with(s, {confirm.c_str()}); }, 10s))
      << "the confirmation does not show the proposal id";
  tmux_.keys("y");
  EXPECT_TRUE(tmux_.wait_for(
      [](const std::string& s) {
        return has_line_with(s, {"reject", "accept"});
      },
      30s))
      << "no acknowledgement of the rejection";
  const auto s = tmux_.wait_for_text("proposal #" + std::to_string(id) + " REJECTED", 30s);
  ASSERT_TRUE(s);
  const std::vector<double> after = gain_row(*s, "K_I");
  ASSERT_FALSE(after.empty());
  EXPECT_DOUBLE_EQ(after[0], before[0]);
  EXPECT_NE(s->find("active from config"), std::string::npos);
}

// Also the monochrome path: NO_COLOR set on a colour terminal. No colour code reaches the
// screen; the alarm reads from its "!!" marker and reverse video.
TEST_F(GroundE2e, KilledAgentShowsTheLinkLost) {
  start_agent();
  start_ground("TERM=xterm-256color NO_COLOR=1");
  ASSERT_TRUE(tmux_.wait_for_text("LINK OK", 60s)) << "no telemetry on the screen";
  agent_.stop(SIGKILL);
  const auto killed = Clock::now();
  const auto s = tmux_.wait_for_text(
      "!! LINK LOST", std::chrono::milliseconds(static_cast<int>((kLinkTimeoutS + 2.0) * 1000)));
  ASSERT_TRUE(s) << "the link is not shown LOST within " << kLinkTimeoutS + 2.0 << " s";
  EXPECT_GE(std::chrono::duration<double>(Clock::now() - killed).count(), kLinkTimeoutS - 0.5);
  const std::string escaped = escaped_screen();
  const std::string header = lines_of(escaped).at(0);
  const std::size_t at = header.find("!! LINK LOST");
  ASSERT_NE(at, std::string::npos) << "the alarm is not in the header";
  EXPECT_TRUE(has(sgr_at(header, at), 7)) << "the alarm is not in reverse video";
  for (const std::string& line : lines_of(escaped)) {
    EXPECT_FALSE(any_colour(line)) << "a colour with NO_COLOR: " << line;
  }
}

// With colour: the alarm in red, reverse; the values, now old, dimmed and said to be old.
TEST_F(GroundE2e, AlarmIsInColourAndOldValuesDimmed) {
  start_agent();
  start_ground("TERM=xterm-256color");
  ASSERT_TRUE(tmux_.wait_for_text("LINK OK", 60s)) << "no telemetry on the screen";
  agent_.stop(SIGKILL);
  ASSERT_TRUE(tmux_.wait_for_all({"!! LINK LOST", "s old (LINK LOST)"}, 10s))
      << "no LINK LOST alarm, or the values are not said to be old";
  std::optional<std::string> header, numbers;
  std::size_t alarm_at = 0, numbers_at = 0;
  ASSERT_TRUE(tmux_.wait_for(
      [&](const std::string&) {
        for (const std::string& line : lines_of(escaped_screen())) {
          if (!header && (alarm_at = line.find("LINK LOST")) != std::string::npos) header = line;
          if (!numbers && (numbers_at = line.find(" ref ")) != std::string::npos) numbers = line;
        }
        return header && numbers;
      },
      5s));
  const std::vector<int> alarm = sgr_at(*header, alarm_at);
  EXPECT_TRUE(has(alarm, 31) || has(alarm, 91)) << "the alarm is not red: " << *header;
  EXPECT_TRUE(has(alarm, 7)) << "the alarm is not in reverse video";
  const std::vector<int> old = sgr_at(*numbers, numbers_at);
  EXPECT_TRUE(has(old, 2)) << "old heading values not dimmed: " << *numbers;
  EXPECT_FALSE(has(old, 1)) << "old heading values still bold: " << *numbers;
}

// The heading chart over north: from 350 to 10 deg the axis reads in order, one step apart
// modulo 360, within 30 deg of each other; the time axis below it ends with "now".
TEST_F(GroundE2e, HeadingChartReadsInOrderAcrossNorth) {
  edit_config([](nlohmann::json& c) {
    c["simulation"]["initial_heading_deg"] = 350.0;
    c["simulation"]["truth"]["bias_torque_v_rad"] = 0.0;  // no drift while idle
  });
  start_agent();
  start_ground();
  ASSERT_TRUE(tmux_.wait_for_text("LINK OK", 60s)) << "no telemetry on the screen";
  tmux_.keys("h");
  ASSERT_TRUE(tmux_.wait_for_text("SET HEADING", 10s)) << "no heading form";
  tmux_.type("10");
  tmux_.keys("Enter");
  const auto s = tmux_.wait_for(
      [](const std::string& x) {
        const auto f = heading_figures(x);
        return f && (*f)[1] == 10.0 && std::abs((*f)[2]) < 1.0;
      },
      20s);
  ASSERT_TRUE(s) << "the boat did not come to 10 deg";
  const std::vector<double> labels = heading_labels(*s);
  ASSERT_GE(labels.size(), 3u) << "too few heading labels";
  const double step = wrap180(labels[1] - labels[0]);
  EXPECT_LT(step, 0.0) << "labels do not fall from top to bottom";
  bool west = false, east = false;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (i > 0) {
      EXPECT_NEAR(wrap180(labels[i] - labels[i - 1]), step, 1e-9) << "label " << i;
    }
    EXPECT_LE(std::abs(wrap180(labels[i] - labels[0])), 30.0) << "label " << labels[i];
    west = west || labels[i] > 300.0;
    east = east || labels[i] < 60.0;
  }
  EXPECT_TRUE(west && east) << "the axis does not span north";
  EXPECT_TRUE(has_line_with(*s, {"-180 s", "-90 s", "now"})) << "no time axis";
}

// A refusal longer than the event panel: cut with ">" on the main screen, the title offers the
// full text, which the detail view (Up, Enter) shows whole, wrapped.
TEST_F(GroundE2e, LongRefusalIsReadInTheDetailView) {
  start_agent();
  start_ground({}, 80, 24);
  ASSERT_TRUE(tmux_.wait_for_text("LINK OK", 60s)) << "no telemetry on the screen";
  tmux_.keys("e");
  ASSERT_TRUE(tmux_.wait_for_text("START EXPERIMENT", 10s)) << "no experiment form";
  // Over the rudder limit the form itself refuses, from the agent's published limits.
  tmux_.keys("BSpace BSpace");
  tmux_.type("50");
  tmux_.keys("Enter");
  ASSERT_TRUE(tmux_.wait_for_text("50 is outside (0, 35.0]", 10s)) << "the form sent 50 deg";
  tmux_.keys("BSpace BSpace");
  tmux_.type("25");
  // A hysteresis the limits allow, but the expected oscillation would leave the safety band:
  // the agent's own, long refusal.
  tmux_.keys("Down BSpace BSpace");
  tmux_.type("59");
  tmux_.keys("Enter");
  const std::string reason = "is at or above the safety band of 60.0 deg";
  const auto cut = tmux_.wait_for(
      [](const std::string& x) {
        for (const std::string& line : lines_of(x)) {
          const std::size_t end = line.find_last_not_of(' ');
          if (line.find("rejected") != std::string::npos &&
              line.find("expected oscillation") != std::string::npos && end != std::string::npos &&
              line[end] == '>') {
            return true;
          }
        }
        return false;
      },
      15s);
  ASSERT_TRUE(cut) << "no refusal cut with '>' on the main screen";
  EXPECT_NE(cut->find("Enter: full text"), std::string::npos);
  EXPECT_EQ(cut->find(reason), std::string::npos) << "the line was not cut";
  // Newer events may have come after the refusal: older ones are Up in the detail view.
  const auto detail = event_detail_with(reason, "Up", 6);
  ASSERT_TRUE(detail) << "the full refusal is not in the detail view";
}

// Telemetry that names the station's vehicle but comes from another vehicle's writer (its
// partition; with DDS Security, its certificate) is not shown, and an alarm says so, naming
// the topic and the writer's partition (in the detail view: the line is longer than the panel).
TEST_F(GroundE2e, TelemetryFromAnotherVehiclesWriterIsRefusedAndSaid) {
  start_agent();
  start_ground({}, 80, 24);  // the detail view as wide as the screen (box_text)
  ASSERT_TRUE(tmux_.wait_for_text("LINK OK", 60s)) << "no telemetry on the screen";
  const tp::Node node(tp::vehicle_options(test_domain(), "impostor"));
  tp::Writer<helmtune::msg::Telemetry> impostor(node);
  constexpr double kForgedHeadingDeg = 271.7;
  std::atomic<bool> stop{false};
  std::thread forge([&] {
    helmtune::msg::Telemetry t;
    t.vehicle_id(vehicle_);
    t.heading_rad(kForgedHeadingDeg * M_PI / 180.0);
    for (std::uint32_t seq = 0; !stop; ++seq) {
      t.seq(seq);
      impostor.write(t);
      std::this_thread::sleep_for(20ms);
    }
  });
  const auto alarm = tmux_.wait_for_text("!! refused", std::chrono::seconds(20));
  ASSERT_TRUE(alarm) << "no alarm of the refused telemetry";
  const auto figures = heading_figures(*alarm);
  ASSERT_TRUE(figures);
  EXPECT_GT(std::abs((*figures)[0] - kForgedHeadingDeg), 1.0) << "the forged heading is shown";
  const std::string reason =
      "samples not from their vehicle's own writers (last: "
      "helmtune/telemetry: '" +
      vehicle_ + "' published in partition 'vehicle/impostor')";
  // The first alarm may give the other reason (a sample before its writer's discovery); the
  // next, 10 s later, is newer (Down) in the detail view.
  const auto detail = event_detail_with(reason, "Down", 10);
  stop = true;
  forge.join();
  ASSERT_TRUE(detail) << "the refusal's reason is not in the detail view";
}

// ABORT in MANUAL: the agent holds the heading the boat has now and the rudder comes back.
TEST_F(GroundE2e, AbortInManualHoldsTheHeading) {
  start_agent();
  start_ground();
  ASSERT_TRUE(tmux_.wait_for_text("LINK OK", 60s)) << "no telemetry on the screen";
  tmux_.keys("m");
  ASSERT_TRUE(tmux_.wait_for_text("MANUAL RUDDER", 10s)) << "no manual rudder form";
  tmux_.type("10");
  tmux_.keys("Enter");
  ASSERT_TRUE(tmux_.wait_for(
      [](const std::string& x) {
        const auto r = rudder_value(x);
        return x.find(" MANUAL ") != std::string::npos && r && *r == 10.0;
      },
      15s))
      << "the rudder did not go to +10 deg in MANUAL";
  tmux_.keys("x");
  const auto held = tmux_.wait_for(
      [](const std::string& x) {
        const auto r = rudder_value(x);
        const auto f = heading_figures(x);
        return x.find(" HEADING_HOLD ") != std::string::npos && r && std::abs(*r) <= 4.0 && f &&
               std::abs((*f)[2]) < 5.0;
      },
      20s);
  ASSERT_TRUE(held) << "no HEADING_HOLD with the rudder back near 0 after ABORT";
  EXPECT_TRUE(has_line_with(*held, {"accepted ABORT"}));
}

}  // namespace
