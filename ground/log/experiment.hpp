// A recorded relay experiment at the desk: the ExperimentData message of the agent's black
// box, its CSV form (docs/identification.md) and the ExperimentRecord the identifier takes.
// Part of helmtune_log_core.
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "helmtune/experiment_record.hpp"
#include "helmtune/identification.hpp"
#include "helmtune/transport/topics.hpp"

namespace helmtune::log {

// What the identification needs of one experiment (the fields of msg::ExperimentData).
struct RecordedExperiment {
  std::string vehicle_id;
  std::uint32_t experiment_id = 0;
  std::string phase = "PHASE_IDENTIFIED";  // how it ended: an IDL IdentificationPhase name
  std::string reason;                      // empty unless failed or aborted
  ActuatorModel actuator;
  double propeller_n2 = 0.0;  // n^2 [V] at the start
  double relay_rudder_rad = 0.0;
  double relay_hysteresis_rad = 0.0;
  double reference_rad = 0.0;
  double start_time_s = 0.0;
  double initial_rudder_rad = 0.0;
  bool truncated = false;          // the record filled up before the end
  bool measurement_valid = false;  // the monitor's window converged
  OscillationMeasurement measurement;
  std::vector<RecordedCompass> compass;
  std::vector<RecordedStep> steps;
};

// Throws std::runtime_error naming the experiment and the field or sample that is wrong
// (sequences of different lengths, stamps out of order, non-finite values, a bad actuator).
RecordedExperiment from_msg(const msg::ExperimentData& m);
msg::ExperimentData to_msg(const RecordedExperiment& e, std::int64_t stamp_ns = 0);

// The record for identify_experiment(). A step whose recorded applied angle was not reported
// by the actuator is recomputed by the servo model; where the two differ by more than 1e-9
// rad a line is added to `warnings` (the model's angle is what the identifier uses).
ExperimentRecord to_record(const RecordedExperiment& e,
                           std::vector<std::string>* warnings = nullptr);

// A bad experiment CSV: the message names the line and, for a table cell, the column.
class CsvError : public std::runtime_error {
 public:
  CsvError(int line, int column, const std::string& what);
  int line() const { return line_; }
  int column() const { return column_; }  // 1-based field; 0 for a whole line

 private:
  int line_, column_;
};

// The first line of every experiment CSV.
inline constexpr const char* kExperimentCsvMagic = "# helmtune experiment record, format 1";
// Its table's columns.
inline constexpr const char* kExperimentCsvColumns[] = {
    "kind", "t_s", "heading_rad", "command_rad", "applied_rad", "applied_reported", "propeller_n2"};

// Numbers in the shortest form that reads back to the same double.
void write_experiment_csv(const RecordedExperiment& e, std::ostream& out);
// Throws CsvError.
RecordedExperiment read_experiment_csv(std::istream& in);
// The same on files; errors start with the path. Throws std::runtime_error.
void write_experiment_csv(const RecordedExperiment& e, const std::filesystem::path& file);
RecordedExperiment read_experiment_csv(const std::filesystem::path& file);

struct RecordedExperiments {
  std::vector<RecordedExperiment> experiments;  // in log-time order
  std::vector<std::string> warnings;            // reader problems (a cut-off file ...)
};
// Every ExperimentData in an MCAP recording. Throws mcap::Error for an unreadable file and
// std::runtime_error for a message that does not decode or is inconsistent.
RecordedExperiments read_experiments(const std::filesystem::path& mcap_file);

// True when the file starts with the MCAP magic.
bool is_mcap(const std::filesystem::path& file);

struct LoadedExperiment {
  RecordedExperiment experiment;
  std::vector<std::string> warnings;
  std::string note;  // which experiment was taken, when it was not asked for
};
// Experiment `id` of an MCAP recording or the experiment of a CSV (checked against `id` if
// given); without `id`, the recording's last one. Throws std::runtime_error saying which
// experiments the file holds when `id` is not among them, and that the file is cut off
// when it is.
LoadedExperiment load_experiment(const std::filesystem::path& file,
                                 std::optional<std::uint32_t> id);

}  // namespace helmtune::log
