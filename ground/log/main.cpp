// helmtune-log: info, export, report, replay and identify of recorded trials (MCAP black-box
// files, experiment CSVs).
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <iostream>
#include <optional>

#include "experiment.hpp"
#include "helmtune/transport/network_options.hpp"
#include "helmtune/version.hpp"
#include "identify.hpp"
#include "log_core.hpp"

namespace {

std::atomic<bool> g_stop{false};

void on_signal(int) { g_stop = true; }

// The reader's messages already start with the path; it is said once.
int fail(const std::string& file, std::string reason) {
  if (reason.rfind(file + ": ", 0) == 0) reason.erase(0, file.size() + 2);
  std::cerr << "helmtune-log: " << file << ": " << reason << "\n";
  return 1;
}

void print_warnings(const std::vector<std::string>& warnings) {
  for (const std::string& w : warnings) std::cout << "warning: " << w << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "helmtune-log: inspect, export, plot, replay and identify recorded helmtune "
      "trials (MCAP)"};
  app.set_version_flag("--version", helmtune::version_text("helmtune-log"));
  app.require_subcommand(1);

  std::vector<std::string> info_files;
  CLI::App* info = app.add_subcommand("info", "vehicle, times, topics, experiments of each file");
  info->add_option("FILE", info_files, "MCAP recording(s)")->required();

  std::string export_file, export_dir;
  std::optional<std::uint32_t> export_experiment;
  CLI::App* exp = app.add_subcommand(
      "export", "one CSV per topic, or with --experiment N that experiment's record as one CSV");
  exp->add_option("FILE", export_file, "MCAP recording")->required();
  exp->add_option("--csv", export_dir,
                  "output directory (created if missing); with --experiment, the CSV file")
      ->required();
  exp->add_option("--experiment", export_experiment, "experiment id (see info)")
      ->check(CLI::Range(1u, 0xffffffffu));

  std::string identify_file, identify_method = "all", identify_config;
  helmtune::log::DeskOptions identify_options;
  std::optional<double> identify_omega;
  CLI::App* idf = app.add_subcommand(
      "identify", "identify a recorded experiment again: DF, corrected DF, refined fit, gains");
  idf->add_option("FILE", identify_file, "MCAP recording or experiment CSV")->required();
  idf->add_option("--experiment", identify_options.experiment,
                  "experiment id (default: the file's last)")
      ->check(CLI::Range(1u, 0xffffffffu));
  idf->add_option("--method", identify_method, "df, corrected, refined or all")
      ->check(CLI::IsMember({"df", "corrected", "refined", "all"}));
  idf->add_option("--config", identify_config,
                  "agent config whose design section the gains use (default: omega 0.45 rad/s, "
                  "margins 0.1 and 0.2)");
  idf->add_option("--omega", identify_omega,
                  "Bessel model frequency [rad/s], overrides design.omega_rad_s")
      ->check(CLI::Range(0.0, 10.0));

  std::string report_file, report_dir;
  CLI::App* rep = app.add_subcommand("report", "SVG plots, rudder PSD per estimator, index.html");
  rep->add_option("FILE", report_file, "MCAP recording")->required();
  rep->add_option("--out", report_dir, "output directory (created if missing)")->required();

  std::string replay_file;
  helmtune::log::ReplayOptions replay_options;
  CLI::App* rpl = app.add_subcommand(
      "replay",
      "republish the vehicles' messages on their topics (DDS) as replay-<vehicle>; never "
      "commands or heartbeats");
  rpl->add_option("FILE", replay_file, "MCAP recording")->required();
  rpl->add_option("--rate", replay_options.rate, "times the recorded timing")
      ->check(CLI::PositiveNumber);
  rpl->add_option("--domain", replay_options.domain_id,
                  "DDS domain (default HELMTUNE_DOMAIN_ID or 0)")
      ->check(CLI::Range(0, 232));
  rpl->add_flag("--loop", replay_options.loop, "start again at the end");
  rpl->add_flag("--as-recorded", replay_options.as_recorded,
                "republish under the recorded vehicle ids (refused for a vehicle that is live "
                "on the domain)");
  rpl->add_option("--wait-readers", replay_options.wait_readers_s,
                  "wait up to this many seconds for a telemetry reader before starting");
  helmtune::transport::NetworkCli replay_network;
  helmtune::transport::add_network_options(*rpl, replay_network);

  CLI11_PARSE(app, argc, argv);

  if (info->parsed()) {
    int rc = 0;
    for (std::size_t i = 0; i < info_files.size(); ++i) {
      try {
        if (i > 0) std::cout << "\n";
        helmtune::log::print_info(helmtune::log::read_info(info_files[i]), std::cout);
      } catch (const std::exception& e) {
        rc = fail(info_files[i], e.what());
      }
    }
    return rc;
  }
  if (exp->parsed() && export_experiment) {
    try {
      const helmtune::log::LoadedExperiment e =
          helmtune::log::load_experiment(export_file, export_experiment);
      helmtune::log::write_experiment_csv(e.experiment, export_dir);
      std::cout << "wrote " << export_dir << ": experiment " << e.experiment.experiment_id << ", "
                << e.experiment.steps.size() << " control steps, " << e.experiment.compass.size()
                << " compass samples\n";
      print_warnings(e.warnings);
    } catch (const std::exception& e) {
      return fail(export_file, e.what());
    }
    return 0;
  }
  if (idf->parsed()) {
    try {
      identify_options.methods = *helmtune::parse_methods(identify_method);
      identify_options.config = identify_config;
      identify_options.omega_rps = identify_omega;
      const helmtune::log::DeskIdentification d =
          helmtune::log::identify_file(identify_file, identify_options);
      helmtune::log::print_identification(d, std::cout);
      if (!d.identified()) {
        return fail(identify_file, "no model: every chosen method failed (see above)");
      }
    } catch (const std::exception& e) {
      return fail(identify_file, e.what());
    }
    return 0;
  }
  if (exp->parsed()) {
    try {
      const auto result = helmtune::log::export_csv(export_file, export_dir);
      for (const auto& f : result.files) std::cout << "wrote " << f.string() << "\n";
      std::cout << result.rows << " rows\n";
      print_warnings(result.warnings);
    } catch (const std::exception& e) {
      return fail(export_file, e.what());
    }
    return 0;
  }
  if (rep->parsed()) {
    try {
      const auto result = helmtune::log::write_report(report_file, report_dir);
      for (const auto& f : result.files) std::cout << "wrote " << f.string() << "\n";
      std::cout << helmtune::log::psd_summary(result) << "\n";
      print_warnings(result.warnings);
    } catch (const std::exception& e) {
      return fail(report_file, e.what());
    }
    return 0;
  }
  if (rpl->parsed()) {
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    replay_options.network = helmtune::transport::to_node_options(replay_network);
    try {
      const std::uint64_t n =
          helmtune::log::replay(replay_file, replay_options, &g_stop, std::cout);
      std::cout << n << " messages replayed\n";
    } catch (const std::exception& e) {
      return fail(replay_file, e.what());
    }
    return 0;
  }
  return 0;
}
