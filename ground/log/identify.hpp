// helmtune-log identify: a recorded experiment (MCAP recording or experiment CSV) identified
// again at the desk with identify_experiment() and design_gains(). Part of helmtune_log_core.
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "experiment.hpp"
#include "helmtune/design.hpp"
#include "helmtune/refined_identification.hpp"
#include "identification_table.hpp"

namespace helmtune::log {

// The `design` section of an agent config (omega_rad_s, inertia_margin, drag_margin) with
// the agent's ranges. Throws std::runtime_error naming the file and the key.
DesignOptions read_design_options(const std::filesystem::path& config);

// identify_experiment() on the record. Without a converged window (measurement_valid false)
// the paper's estimate is an error saying so; the corrected DF and the refined fit use the
// record alone.
IdentificationReport identify_recorded(const RecordedExperiment& e,
                                       std::vector<std::string>* warnings = nullptr,
                                       const FitOptions& fit = {});

// The loop as the experiment recorded it (servo, compass delay, n^2, compass rate and control
// period from the stamps; the KF tuning the shipped defaults), for the gains the agent would
// propose; nullopt when the record is too short to tell.
std::optional<LoopSetup> recorded_loop(const RecordedExperiment& e);

struct DeskOptions {
  std::optional<std::uint32_t> experiment;  // unset: the file's last
  std::vector<IdentificationMethod> methods = *parse_methods("all");
  std::filesystem::path config;     // empty: DesignOptions defaults
  std::optional<double> omega_rps;  // overrides design.omega_rad_s
};

struct DeskIdentification {
  RecordedExperiment experiment;
  IdentificationReport report;
  DesignOptions design;
  std::vector<IdentificationMethod> methods;
  std::vector<MethodGains> gains;
  std::optional<LoopSetup> loop;  // the gains were designed for it
  std::vector<std::string> warnings;
  std::string note;         // which experiment, when not asked for
  bool identified() const;  // some selected method gave a model
};

// Throws std::runtime_error for a bad file, config or option (naming it).
DeskIdentification identify_file(const std::filesystem::path& file, const DeskOptions& options);

// "experiment 1 of charlie (PHASE_IDENTIFIED): 482 control steps, ..." and the actuator.
std::string describe(const RecordedExperiment& e);
void print_identification(const DeskIdentification& d, std::ostream& out);

}  // namespace helmtune::log
