// helmtune-log identify and export --experiment: the golden experiment recorded from the
// simulated shipped vessel (config/charlie.json: 40 deg/s servo, 2 Hz compass with 0.5 deg
// noise, waves; tests/ground/log/data/charlie_experiment.csv) identified again with the numbers of
// commit time, the same through an MCAP regenerated from it, errors that name the line and
// column of a bad CSV, and an agent process whose recorded experiment helmtune-log reads.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "experiment.hpp"
#include "helmtune/recording/recorder.hpp"
#include "helmtune/test_support/dds_domain.hpp"
#include "helmtune/test_support/process.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/test_support/shell.hpp"
#include "helmtune/transport/transport.hpp"
#include "identify.hpp"

namespace helmtune::log {
namespace {

namespace fs = std::filesystem;
namespace ts = helmtune::test_support;
using namespace std::chrono_literals;

const fs::path kGolden =
    fs::path(HELMTUNE_SOURCE_DIR) / "tests/ground/log/data/charlie_experiment.csv";
const fs::path kGoldenTrial = fs::path(HELMTUNE_SOURCE_DIR) / "tests/data/charlie_trial.mcap";
const fs::path kShippedConfig = fs::path(HELMTUNE_SOURCE_DIR) / "config/charlie.json";

// The simulation's truth (config/charlie.json, simulation.truth).
constexpr double kTrueInertia = 285.51;
constexpr double kTrueDrag = 1140.4;
constexpr double kTrueBias = 1.0996;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

// What the golden experiment gave when it was committed (identify_recorded, GCC 12 -O2).
constexpr double kPaperInertia = 338.22112278159034;
constexpr double kPaperDrag = 834.60556495841558;
constexpr double kPaperBias = 0.8812452814291547;
constexpr double kCorrectedInertia = 266.23590505915229;
constexpr double kCorrectedDrag = 1102.0390243450076;
constexpr double kRefinedInertia = 282.98408608008418;
constexpr double kRefinedInertiaLow = 272.48144252628873, kRefinedInertiaHigh = 293.48672963387963;
constexpr double kRefinedDrag = 1127.2465835156254;
constexpr double kRefinedDragLow = 1092.8446350062038, kRefinedDragHigh = 1161.648532025047;
constexpr double kRefinedBias = 1.0554996366873901;
constexpr double kRefinedKi = 25.786924844047675;  // designed at omega 0.45 rad/s
// The fit's own iterations: a different compiler or -ffast-math may move the last digits.
constexpr double kFitTolerance = 1e-7;

ts::ProgramResult helmtune_log(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {HELMTUNE_LOG};
  argv.insert(argv.end(), args.begin(), args.end());
  return ts::run_program(argv);
}

std::vector<std::string> lines_of(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const std::string& l : lines) s += l + "\n";
  return s;
}

// One parameter row of the printed table: the three methods, then the refined interval.
struct PrintedRow {
  double paper = 0, corrected = 0, refined = 0, low = 0, high = 0;
};
std::optional<PrintedRow> printed_row(const std::string& out, const std::string& name) {
  std::smatch m;
  const std::regex re(std::regex_replace(name, std::regex(R"([\[\]\^\*])"), R"(\$&)") +
                      R"( +(\S+) +(\S+) +(\S+) +\[(\S+), (\S+)\])");
  if (!std::regex_search(out, m, re)) return std::nullopt;
  return PrintedRow{std::stod(m[1]), std::stod(m[2]), std::stod(m[3]), std::stod(m[4]),
                    std::stod(m[5])};
}

void expect_relative(double actual, double expected, double tolerance, const char* what) {
  EXPECT_NEAR(actual / expected, 1.0, tolerance) << what << ": " << actual << " vs " << expected;
}

class IdentifyTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = std::make_unique<ts::ScratchDir>("helmtune-log-identify"); }
  fs::path file(const std::string& name) const { return dir_->file(name); }

  // The golden experiment as an MCAP recording of its own (written by the recorder), after
  // `telemetry` telemetry samples; more experiments (copies with other ids) if given.
  fs::path regenerate(const std::string& name, int telemetry = 0,
                      const std::vector<std::uint32_t>& extra_ids = {}) const {
    recording::RecorderOptions o;
    o.directory = file(name);
    o.vehicle_id = "charlie";
    o.min_free_bytes = 1;
    o.queue_capacity = 100000;
    o.header = {{"vehicle_id", "charlie"}, {"agent_version", "test"}, {"config", "{}"}};
    recording::Recorder rec(o);
    constexpr std::uint64_t kT0 = 1'765'000'000'000'000'000;
    for (int i = 0; i < telemetry; ++i) {
      msg::Telemetry t;
      t.vehicle_id("charlie");
      t.seq(static_cast<std::uint32_t>(i));
      t.loop_time_s(0.125 * i);
      rec.record(t, kT0 + static_cast<std::uint64_t>(i) * 125'000'000);
    }
    RecordedExperiment e = read_experiment_csv(kGolden);
    const std::uint64_t end = kT0 + static_cast<std::uint64_t>(telemetry + 1) * 125'000'000;
    rec.record(to_msg(e, 7), end);
    for (const std::uint32_t id : extra_ids) {
      e.experiment_id = id;
      rec.record(to_msg(e, 8), end + id);
    }
    rec.close();
    return rec.status().files.at(0);
  }

  std::unique_ptr<ts::ScratchDir> dir_;
};

TEST_F(IdentifyTest, GoldenExperimentIsTheShippedPlant) {
  const RecordedExperiment e = read_experiment_csv(kGolden);
  EXPECT_EQ(e.experiment_id, 1u);
  EXPECT_EQ(e.phase, "PHASE_IDENTIFIED");
  EXPECT_TRUE(e.measurement_valid);
  EXPECT_FALSE(e.truncated);
  EXPECT_DOUBLE_EQ(e.actuator.rudder_rate_rps, 40.0 * kDeg);
  EXPECT_DOUBLE_EQ(e.actuator.rudder_max_rad, 35.0 * kDeg);
  EXPECT_DOUBLE_EQ(e.relay_rudder_rad, 25.0 * kDeg);
  EXPECT_DOUBLE_EQ(e.propeller_n2, 36.0);
  ASSERT_EQ(e.steps.size(), 430u);
  ASSERT_EQ(e.compass.size(), 108u);
  // 2 Hz compass, 8 Hz control, and the servo at its 40 deg/s limit after each switch.
  for (std::size_t i = 1; i < e.compass.size(); ++i) {
    EXPECT_NEAR(e.compass[i].stamp_s - e.compass[i - 1].stamp_s, 0.5, 1e-6) << i;
  }
  double fastest = 0.0;
  for (std::size_t i = 1; i < e.steps.size(); ++i) {
    const double dt = e.steps[i].t_s - e.steps[i - 1].t_s;
    EXPECT_NEAR(dt, 0.125, 1e-6) << i;
    fastest = std::max(fastest, std::abs(e.steps[i].applied_rad - e.steps[i - 1].applied_rad) / dt);
  }
  EXPECT_NEAR(fastest, 40.0 * kDeg, 1e-6);
}

TEST_F(IdentifyTest, GoldenCsvGivesTheNumbersOfCommitTime) {
  std::vector<std::string> warnings;
  const IdentificationReport r = identify_recorded(read_experiment_csv(kGolden), &warnings);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  ASSERT_TRUE(r.paper.ok()) << r.paper.error();
  ASSERT_TRUE(r.corrected.ok()) << r.corrected.error();
  ASSERT_TRUE(r.refined.ok()) << r.refined.error();

  // The paper's DF is closed-form: the same to rounding.
  expect_relative(r.paper->inertia, kPaperInertia, 1e-12, "paper I_r");
  expect_relative(r.paper->quadratic_drag, kPaperDrag, 1e-12, "paper k_rr");
  expect_relative(r.paper->bias_torque, kPaperBias, 1e-12, "paper tau*");
  // ... and shows its known bias on the real servo: I_r about 20 % high, k_rr about 30 % low.
  EXPECT_GT(r.paper->inertia / kTrueInertia - 1.0, 0.15);
  EXPECT_LT(r.paper->inertia / kTrueInertia - 1.0, 0.25);
  EXPECT_GT(r.paper->quadratic_drag / kTrueDrag - 1.0, -0.35);
  EXPECT_LT(r.paper->quadratic_drag / kTrueDrag - 1.0, -0.20);

  expect_relative(r.corrected->parameters.inertia, kCorrectedInertia, 1e-9, "corrected I_r");
  expect_relative(r.corrected->parameters.quadratic_drag, kCorrectedDrag, 1e-9, "corrected k_rr");

  const RefinedFit& f = *r.refined;
  EXPECT_TRUE(f.converged);
  EXPECT_FALSE(f.poor) << f.warning;
  EXPECT_FALSE(f.linear_drag_included);
  EXPECT_EQ(f.quality.samples, 107);
  // The 0.5 deg compass noise, quantisation and waves left in the residual.
  EXPECT_NEAR(f.quality.rms_residual_rad / kDeg, 0.602, 0.001);
  expect_relative(f.inertia.value, kRefinedInertia, kFitTolerance, "refined I_r");
  expect_relative(f.inertia.lower95, kRefinedInertiaLow, kFitTolerance, "refined I_r low");
  expect_relative(f.inertia.upper95, kRefinedInertiaHigh, kFitTolerance, "refined I_r high");
  expect_relative(f.quadratic_drag.value, kRefinedDrag, kFitTolerance, "refined k_rr");
  expect_relative(f.quadratic_drag.lower95, kRefinedDragLow, kFitTolerance, "refined k_rr low");
  expect_relative(f.quadratic_drag.upper95, kRefinedDragHigh, kFitTolerance, "refined k_rr high");
  expect_relative(f.bias_torque.value, kRefinedBias, kFitTolerance, "refined tau*");
  // The truth inside the refined 95 % intervals (tau*'s covers it in this record; over
  // seeds under waves only about half do, docs/identification.md).
  EXPECT_TRUE(f.inertia.covers(kTrueInertia));
  EXPECT_TRUE(f.quadratic_drag.covers(kTrueDrag));
  EXPECT_TRUE(f.bias_torque.covers(kTrueBias));

  const std::vector<MethodGains> gains = design_from(r, *parse_methods("all"), DesignOptions{});
  ASSERT_EQ(gains.size(), 3u);
  ASSERT_TRUE(gains[2].gains.ok()) << gains[2].gains.error();
  expect_relative(gains[2].gains->k_i, kRefinedKi, kFitTolerance, "refined K_I");
  // Eq. (8): K_I = I_r omega^3, so each method's K_I follows its I_r.
  ASSERT_TRUE(gains[0].gains.ok());
  expect_relative(gains[0].gains->k_i / gains[2].gains->k_i, kPaperInertia / kRefinedInertia, 1e-6,
                  "K_I ratio");
}

TEST_F(IdentifyTest, ExecutablePrintsTheTablesOfTheCsv) {
  const ts::ProgramResult r =
      helmtune_log({"identify", kGolden.string(), "--config", kShippedConfig.string()});
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("experiment 1 of charlie (PHASE_IDENTIFIED): 430 control steps, 108 "
                       "compass samples"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("servo 35 deg at 40 deg/s"), std::string::npos) << r.out;
  const auto inertia = printed_row(r.out, "I_r [V rad s^2]");
  ASSERT_TRUE(inertia.has_value()) << r.out;
  EXPECT_NEAR(inertia->paper, kPaperInertia, 1e-3);
  EXPECT_NEAR(inertia->corrected, kCorrectedInertia, 1e-3);
  EXPECT_NEAR(inertia->refined, kRefinedInertia, 1e-3);
  EXPECT_NEAR(inertia->low, kRefinedInertiaLow, 1e-3);
  EXPECT_NEAR(inertia->high, kRefinedInertiaHigh, 1e-3);
  const auto drag = printed_row(r.out, "k_rr [V rad s^2]");
  ASSERT_TRUE(drag.has_value()) << r.out;
  EXPECT_NEAR(drag->refined, kRefinedDrag, 1e-2);
  EXPECT_NE(r.out.find("k_r left out"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("samples 107, effective samples 47.6, NRMSE 0.0443"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("residuals coloured"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("gains designed at omega 0.45 rad/s"), std::string::npos) << r.out;
  // As the agent proposes them: designed for the loop the experiment recorded.
  EXPECT_NE(r.out.find("for the loop as recorded (KF, servo 40 deg/s, compass 2 Hz delayed 0 s, "
                       "control period 0.125 s)"),
            std::string::npos)
      << r.out;
  DeskOptions o;
  o.config = kShippedConfig;
  const DeskIdentification d = identify_file(kGolden, o);
  ASSERT_TRUE(d.loop.has_value());
  const YawModel refined = method_model(d.report, IdentificationMethod::kRefined).value();
  const LoopDesign expected = design_for_loop(refined, d.design, *d.loop).value();
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex(R"(\nrefined +(\S+) +(\S+) +(\S+))")))
      << r.out;
  EXPECT_NEAR(std::stod(m[1]), expected.gains.k_i, 0.01);
  // Within a few % of eqs. (8)-(10) at the operator's omega on this plant (w_d / w ~ 1).
  EXPECT_NEAR(std::stod(m[1]) / kRefinedKi, 1.0, 0.05);

  // One method; --omega overrides the config: K_I = I_r omega^3 (eq. 8).
  const ts::ProgramResult df =
      helmtune_log({"identify", kGolden.string(), "--method", "df", "--config",
                    kShippedConfig.string(), "--omega", "0.3"});
  ASSERT_EQ(df.status, 0) << df.out << df.err;
  EXPECT_EQ(df.out.find("DF corrected"), std::string::npos) << df.out;
  EXPECT_EQ(df.out.find("refined fit"), std::string::npos) << df.out;
  EXPECT_NE(df.out.find("gains designed at omega 0.3 rad/s"), std::string::npos) << df.out;
  ASSERT_TRUE(std::regex_search(df.out, m, std::regex(R"(\nDF \(paper\) +(\S+))"))) << df.out;
  // K_I = I_r w_d^3 (eq. 8) at the design frequency the loop needs for G_m(0.3).
  DeskOptions slow = o;
  slow.omega_rps = 0.3;
  const DeskIdentification ds = identify_file(kGolden, slow);
  ASSERT_TRUE(ds.gains[0].gains.ok()) << ds.gains[0].gains.error();
  EXPECT_NEAR(std::stod(m[1]), ds.gains[0].gains->k_i, 0.01);
  EXPECT_NEAR(std::stod(m[1]) / (kPaperInertia * 0.3 * 0.3 * 0.3), 1.0, 0.10);
}

TEST_F(IdentifyTest, McapRegeneratedFromTheCsvGivesTheSameNumbers) {
  const fs::path mcap = regenerate("rec", 200);
  DeskOptions o;
  o.experiment = 1;
  const DeskIdentification from_mcap = identify_file(mcap, o);
  const DeskIdentification from_csv = identify_file(kGolden, o);
  ASSERT_TRUE(from_mcap.report.refined.ok());
  EXPECT_EQ(from_mcap.report.refined->inertia.value, from_csv.report.refined->inertia.value);
  EXPECT_EQ(from_mcap.report.refined->quadratic_drag.upper95,
            from_csv.report.refined->quadratic_drag.upper95);
  EXPECT_EQ(from_mcap.report.paper->inertia, from_csv.report.paper->inertia);
  expect_relative(from_mcap.report.refined->inertia.value, kRefinedInertia, kFitTolerance,
                  "refined I_r from the MCAP");
  std::ostringstream a, b;
  print_identification(from_mcap, a);
  print_identification(from_csv, b);
  EXPECT_EQ(a.str(), b.str());

  // info lists it; export --experiment writes the CSV back byte for byte.
  const ts::ProgramResult info = helmtune_log({"info", mcap.string()});
  EXPECT_NE(info.out.find("record of 430 steps and 108 compass samples (identify --experiment 1)"),
            std::string::npos)
      << info.out;
  const fs::path out = file("export") / "experiment.csv";
  const ts::ProgramResult exp =
      helmtune_log({"export", mcap.string(), "--experiment", "1", "--csv", out.string()});
  ASSERT_EQ(exp.status, 0) << exp.out << exp.err;
  EXPECT_EQ(ts::read_file(out), ts::read_file(kGolden));
  const ts::ProgramResult id = helmtune_log({"identify", mcap.string()});
  ASSERT_EQ(id.status, 0) << id.err;
  const auto inertia = printed_row(id.out, "I_r [V rad s^2]");
  ASSERT_TRUE(inertia.has_value()) << id.out;
  EXPECT_NEAR(inertia->refined, kRefinedInertia, 1e-3);
}

TEST_F(IdentifyTest, RecordingErrorsNameTheExperimentAndTheCut) {
  const fs::path mcap = regenerate("two", 0, {2});
  ts::ProgramResult r = helmtune_log({"identify", mcap.string(), "--experiment", "3"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find(": no experiment 3 in the file; it holds the records of experiments 1, 2"),
            std::string::npos)
      << r.err;
  r = helmtune_log({"export", mcap.string(), "--experiment", "3", "--csv", file("x.csv").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("no experiment 3"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(file("x.csv")));
  // Without --experiment: the last, said so.
  r = helmtune_log({"identify", mcap.string(), "--method", "refined"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind("experiment 2, the last of 1, 2 (--experiment N for another)\n", 0), 0u)
      << r.out;

  // The record at the end of a file cut in the middle: lost, and the message says why.
  const fs::path cut = file("cut.mcap");
  fs::copy_file(regenerate("long", 4000), cut);
  fs::resize_file(cut, fs::file_size(cut) / 2);
  r = helmtune_log({"identify", cut.string(), "--experiment", "1"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("no experiment 1 in the file; the file is cut off or damaged"),
            std::string::npos)
      << r.err;
  EXPECT_THROW(load_experiment(cut, std::nullopt), std::runtime_error);

  r = helmtune_log({"identify", file("missing.mcap").string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("missing.mcap: no such file"), std::string::npos) << r.err;
}

TEST_F(IdentifyTest, InconsistentMessageIsNamedNotCrashed) {
  msg::ExperimentData m = to_msg(read_experiment_csv(kGolden));
  m.step_applied_rad().pop_back();
  try {
    from_msg(m);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "experiment 1: step_time_s holds 430 steps but step_applied_rad 429");
  }
  m = to_msg(read_experiment_csv(kGolden));
  m.compass_stamp_s()[5] = m.compass_stamp_s()[4];
  EXPECT_THROW(
      {
        try {
          from_msg(m);
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("compass_stamp_s[5]: "), std::string::npos)
              << e.what();
          throw;
        }
      },
      std::runtime_error);
}

// A CSV error: the line, the column and a phrase of the message.
struct BadCsv {
  const char* what;
  int line;
  std::string replacement;  // the new text of that line ("" removes it)
  int expected_line, expected_column;
  const char* message;
};

TEST_F(IdentifyTest, BadCsvInputsNameTheLineAndColumn) {
  const std::vector<std::string> golden = lines_of(kGolden);
  ASSERT_EQ(golden[25],
            "kind,t_s,heading_rad,command_rad,applied_rad,applied_reported,propeller_n2");
  ASSERT_EQ(golden[29].rfind("compass,", 0), 0u) << golden[29];
  ASSERT_EQ(golden[27].rfind("step,", 0), 0u) << golden[27];
  const std::string step28 = golden[27];  // line 28
  auto with = [&](std::string_view from, std::string_view to) {
    std::string s = step28;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  const std::vector<BadCsv> cases = {
      {"not ours", 1, "kind,t_s", 1, 0, "not a helmtune experiment CSV"},
      {"heading not a number", 30, "compass,60.499999999999,abc,,,,", 30, 3,
       "(heading_rad): 'abc' is not a number"},
      {"heading nan", 30, "compass,60.499999999999,nan,,,,", 30, 3, "is not a finite number"},
      {"kind", 28, with("step,", "stp,"), 28, 1, "(kind): 'stp' is neither"},
      {"fields", 28, step28 + ",1", 28, 0, "8 fields, expected 7"},
      {"step cell on a compass row", 30, "compass,60.499999999999,1.58,0.1,,,", 30, 4,
       "(command_rad): must be empty on a compass row"},
      {"reported", 28, with("false", "yes"), 28, 6, "(applied_reported): 'yes' is neither"},
      {"n^2", 28, step28.substr(0, step28.rfind(',')) + ",0", 28, 7,
       "(propeller_n2): 0 is not a finite n^2 > 0"},
      {"time backwards", 28, with("60.374999999999986", "60.2"), 28, 2,
       "(t_s): 60.2 is not after the previous step's 60.24999999999999"},
      {"header", 26, "kind,t_s,heading,command_rad,applied_rad,applied_reported,propeller_n2", 26,
       3, "(heading_rad): the header names 'heading' here"},
      {"unknown key", 6, "# rudder_max = 0.61", 6, 0, "unknown key 'rudder_max'"},
      {"duplicate key", 6, "# vehicle_id = other", 6, 0, "given twice (first on line 2)"},
      {"missing key", 6, "", 25, 0, "the '# rudder_max_rad = ...' line is missing"},
      {"key not a number", 9, "# propeller_n2 = many", 9, 0, "propeller_n2: 'many' is not a"},
      {"servo rate", 7, "# rudder_rate_rps = -1", 7, 0,
       "rudder_rate_rps: actuator model: rudder_rate_rps must be finite and > 0, got -1"},
      {"bad phase", 4, "# phase = DONE", 4, 0, "'DONE' is not an IdentificationPhase"},
      {"comment in the table", 40, "# note = x", 40, 0, "'#' lines belong before the table"},
  };
  for (const BadCsv& c : cases) {
    std::vector<std::string> lines = golden;
    if (c.replacement.empty()) {
      lines.erase(lines.begin() + (c.line - 1));
    } else {
      lines[c.line - 1] = c.replacement;
    }
    std::istringstream in(joined(lines));
    try {
      read_experiment_csv(in);
      ADD_FAILURE() << c.what << ": no error";
    } catch (const CsvError& e) {
      EXPECT_EQ(e.line(), c.expected_line) << c.what << ": " << e.what();
      EXPECT_EQ(e.column(), c.expected_column) << c.what << ": " << e.what();
      const std::string prefix =
          "line " + std::to_string(c.expected_line) +
          (c.expected_column > 0 ? ", column " + std::to_string(c.expected_column) : "");
      EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << c.what << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos)
          << c.what << ": " << e.what();
    }
  }

  // A file cut off: the declared counts are not reached.
  std::istringstream cut(joined(std::vector<std::string>(golden.begin(), golden.begin() + 100)));
  try {
    read_experiment_csv(cut);
    ADD_FAILURE() << "cut: no error";
  } catch (const CsvError& e) {
    EXPECT_STREQ(e.what(),
                 "line 101: the table ends with 59 of the 430 step rows and 15 of the 108 compass "
                 "rows the header declares: the file is cut off");
  }

  // Through the executable: exit 1, the path, the line and the column.
  std::vector<std::string> lines = golden;
  lines[29] = "compass,60.499999999999,abc,,,,";
  const fs::path bad = file("bad.csv");
  std::ofstream(bad) << joined(lines);
  const ts::ProgramResult r = helmtune_log({"identify", bad.string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "helmtune-log: " + bad.string() +
                       ": line 30, column 3 (heading_rad): 'abc' is not a number\n");
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST_F(IdentifyTest, AnEditedAppliedAngleIsReportedAndTheServoModelUsed) {
  RecordedExperiment e = read_experiment_csv(kGolden);
  ASSERT_FALSE(e.steps[10].applied_reported);
  e.steps[10].applied_rad += 0.01;
  std::vector<std::string> warnings;
  const ExperimentRecord rec = to_record(e, &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].rfind("1 steps (the first is step 10) have an applied_rad up to 0.01", 0),
            0u)
      << warnings[0];
  EXPECT_NEAR(rec.steps()[10].applied_rad, e.steps[10].applied_rad - 0.01, 1e-12);
}

TEST_F(IdentifyTest, BadOptionsAndConfigAreNamed) {
  ts::ProgramResult r = helmtune_log({"identify", kGolden.string(), "--omega", "0"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("--omega must be in (0, 10) rad/s, got 0"), std::string::npos) << r.err;
  r = helmtune_log({"identify", kGolden.string(), "--method", "best"});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("--method"), std::string::npos) << r.err;
  r = helmtune_log({"identify", kGolden.string(), "--experiment", "2"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("the CSV holds experiment 1, not 2"), std::string::npos) << r.err;

  std::ifstream in(kShippedConfig);
  nlohmann::json config = nlohmann::json::parse(in);
  config["design"]["inertia_margin"] = 0.9;
  const fs::path bad = file("bad.json");
  std::ofstream(bad) << config.dump();
  r = helmtune_log({"identify", kGolden.string(), "--config", bad.string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("config " + bad.string() +
                       ": design.inertia_margin must be in [0, 0.8333)"
                       ", got 0.9"),
            std::string::npos)
      << r.err;
  config["design"].erase("inertia_margin");
  std::ofstream(bad) << config.dump();
  r = helmtune_log({"identify", kGolden.string(), "--config", bad.string()});
  EXPECT_NE(r.err.find("missing key design.inertia_margin"), std::string::npos) << r.err;
}

// helmtune-log identify on experiment 1 of a recording of `vehicle` made by the agent on the
// shipped plant: the desk's paper DF is the agent's own proposal, its refined fit the same,
// and both where the shipped plant puts them against the truth.
void expect_desk_identifies_as_the_agent(const fs::path& path, const std::string& vehicle) {
  const ts::ProgramResult r = helmtune_log(
      {"identify", path.string(), "--experiment", "1", "--config", kShippedConfig.string()});
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("experiment 1 of " + vehicle + " (PHASE_IDENTIFIED)"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("servo 35 deg at 40 deg/s"), std::string::npos) << r.out;

  DeskOptions o;
  o.experiment = 1;
  const DeskIdentification d = identify_file(path, o);
  EXPECT_TRUE(d.warnings.empty()) << d.warnings.front();
  // The record: 8 Hz steps from the start to the end of the experiment, 2 Hz compass.
  const RecordedExperiment& e = d.experiment;
  ASSERT_GT(e.steps.size(), 200u);
  EXPECT_NEAR((e.steps.back().t_s - e.steps.front().t_s) / static_cast<double>(e.steps.size() - 1),
              0.125, 1e-6);
  EXPECT_NEAR((e.compass.back().stamp_s - e.compass.front().stamp_s) /
                  static_cast<double>(e.compass.size() - 1),
              0.5, 1e-6);
  EXPECT_DOUBLE_EQ(e.actuator.rudder_rate_rps, 40.0 * kDeg);
  // The desk's paper DF is the agent's: the same measurement through the same equations.
  std::optional<msg::GainsProposal> proposal;
  mcap::Reader reader;
  reader.open(path);
  for (const mcap::Message& m : reader.read_messages()) {
    if (reader.channels().at(m.channel_id).topic != "helmtune/proposal") continue;
    msg::GainsProposal p;
    ASSERT_TRUE(transport::from_cdr(m.data.data(), m.data.size(), p));
    proposal = p;
  }
  ASSERT_TRUE(proposal.has_value());
  ASSERT_TRUE(d.report.paper.ok()) << d.report.paper.error();
  EXPECT_EQ(d.report.paper->inertia, proposal->paper_df().inertia().value());
  EXPECT_EQ(d.report.paper->quadratic_drag, proposal->paper_df().quadratic_drag().value());
  EXPECT_EQ(d.report.paper->bias_torque, proposal->paper_df().bias_torque().value());
  // And its refined fit: the same record through the same fit.
  ASSERT_TRUE(d.report.refined.ok()) << d.report.refined.error();
  EXPECT_NEAR(d.report.refined->inertia.value, proposal->refined().inertia().value(),
              1e-9 * proposal->refined().inertia().value());
  // One run on the shipped plant (the run's noise differs: commands land on any step): the
  // refined I_r near the truth (0.9 % sd over 100 seeds, docs/identification.md), the paper's
  // DF about 20 % high (1.3 % sd). k_rr alone scatters too much for one run (13 % sd).
  ASSERT_TRUE(d.report.refined.ok()) << d.report.refined.error();
  EXPECT_NEAR(d.report.refined->inertia.value / kTrueInertia, 1.0, 0.05);
  EXPECT_GT(d.report.paper->inertia / kTrueInertia, 1.12);
  EXPECT_LT(d.report.paper->inertia / kTrueInertia, 1.30);
  const auto inertia = printed_row(r.out, "I_r [V rad s^2]");
  ASSERT_TRUE(inertia.has_value()) << r.out;
  EXPECT_NEAR(inertia->refined / d.report.refined->inertia.value, 1.0, 1e-5);
}

// The agent on the shipped plant (config/charlie.json as shipped: servo, compass, waves)
// records a relay experiment; helmtune-log identify reads it from the recording, and its
// paper DF is exactly the agent's own proposal.
TEST_F(IdentifyTest, AgentRecordsAnExperimentThatIdentifyReads) {
  const int domain = ts::test_domain(ts::kLogAgentDomains);
  const std::string vehicle = "logid-" + std::to_string(getpid());
  std::ifstream in(kShippedConfig);
  nlohmann::json config = nlohmann::json::parse(in);
  config["state_dir"] = file("state").string();
  config["recording"]["directory"] = file("logs").string();
  config["recording"]["min_free_mb"] = 1;
  const fs::path config_file = file("agent.json");
  std::ofstream(config_file) << config.dump(2);

  transport::Node node(domain, "log-identify-test");
  transport::Reader<msg::Telemetry> telemetry(node);
  transport::Reader<msg::IdentificationStatus> identification(node);
  ts::ChildProcess agent({HELMTUNE_AGENT, "--config", config_file.string(), "--speed", "20",
                          "--domain", std::to_string(domain), "--vehicle", vehicle},
                         file("agent.log"));
  ASSERT_TRUE(agent.started());
  auto ctl = [&](const std::vector<std::string>& args) {
    std::vector<std::string> argv = {
        HELMTUNE_CTL, "--domain", std::to_string(domain), "--vehicle", vehicle, "--timeout", "20"};
    argv.insert(argv.end(), args.begin(), args.end());
    return ts::run_program(argv);
  };
  const ts::ProgramResult heading = ctl({"heading", "90"});
  ASSERT_EQ(heading.status, 0) << heading.out << heading.err << ts::read_file(file("agent.log"));
  // About 30 s of simulated time to settle.
  double loop_time = 0.0;
  for (auto end = std::chrono::steady_clock::now() + 30s;
       loop_time < 30.0 && std::chrono::steady_clock::now() < end;) {
    telemetry.wait_for_data(200ms);
    for (const msg::Telemetry& t : telemetry.take_all()) {
      if (t.vehicle_id() == vehicle) loop_time = std::max(loop_time, t.loop_time_s());
    }
  }
  ASSERT_GE(loop_time, 30.0) << ts::read_file(file("agent.log"));
  const ts::ProgramResult start = ctl({"experiment"});
  ASSERT_EQ(start.status, 0) << start.out << start.err;
  std::optional<msg::IdentificationStatus> ended;
  for (auto end = std::chrono::steady_clock::now() + 60s;
       !ended && std::chrono::steady_clock::now() < end;) {
    identification.wait_for_data(200ms);
    for (const msg::IdentificationStatus& s : identification.take_all()) {
      if (s.vehicle_id() == vehicle && s.phase() != msg::PHASE_COLLECTING) ended = s;
    }
  }
  ASSERT_TRUE(ended.has_value()) << ts::read_file(file("agent.log"));
  EXPECT_EQ(ended->phase(), msg::PHASE_IDENTIFIED) << ended->reason();
  // The proposal follows the identification worker's refined fit.
  for (auto end = std::chrono::steady_clock::now() + 20s;
       ts::read_file(file("agent.log")).find("waits for approval") == std::string::npos &&
       std::chrono::steady_clock::now() < end;) {
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(agent.stop(SIGTERM, 20s), 0) << ts::read_file(file("agent.log"));

  std::vector<fs::path> files;
  for (const auto& f : fs::directory_iterator(file("logs"))) files.push_back(f.path());
  ASSERT_EQ(files.size(), 1u);
  expect_desk_identifies_as_the_agent(files[0], vehicle);
}

// The same on the committed golden trial (tests/data/charlie_trial.mcap, made by
// tests/data/make_golden_trial.sh): no agent to run, the same recording every time.
TEST_F(IdentifyTest, GoldenTrialIdentifiesAsTheAgentDid) {
  expect_desk_identifies_as_the_agent(kGoldenTrial, "charlie");
}

}  // namespace
}  // namespace helmtune::log
