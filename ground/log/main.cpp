// helmtune-log: info, export, recover, report, replay and identify of recorded trials (MCAP
// black-box files, experiment CSVs).
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <filesystem>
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

// Every error, a bad option as much as a bad file: the reason on stderr and this status.
constexpr int kExitError = 1;

// The reader's messages already start with the path; it is said once.
int fail(const std::string& file, std::string reason) {
  if (reason.rfind(file + ": ", 0) == 0) reason.erase(0, file.size() + 2);
  std::cerr << "helmtune-log: " << file << ": " << reason << "\n";
  return kExitError;
}

int usage(const std::string& command, const std::string& reason) {
  std::cerr << "helmtune-log " << command << ": " << reason << "\n";
  return kExitError;
}

// "a.mcap, b.mcap"
std::string joined(const std::vector<std::string>& files) {
  std::string out;
  for (const std::string& f : files) out += (out.empty() ? "" : ", ") + f;
  return out;
}

// An error about one of several files: the reason names the file when it can.
int fail_any(const std::vector<std::string>& files, const std::string& reason) {
  for (const std::string& f : files) {
    if (reason.rfind(f + ": ", 0) == 0 || files.size() == 1) return fail(f, reason);
  }
  std::cerr << "helmtune-log: " << reason << "\n";
  return kExitError;
}

void print_warnings(const std::vector<std::string>& warnings) {
  for (const std::string& w : warnings) std::cout << "warning: " << w << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "helmtune-log: inspect, export, recover, plot, replay and identify recorded helmtune "
      "trials (MCAP)"};
  app.set_version_flag("--version", helmtune::version_text("helmtune-log"));
  app.require_subcommand(1);
  app.footer(
      "helmtune-log SUBCOMMAND --help for each. Exit status 0, or 1 with the reason on "
      "stderr for any error: a file that cannot be read, a bad option.");

  std::vector<std::string> info_files;
  helmtune::log::PrintOptions info_print;
  double info_window = 5.0;
  CLI::App* info =
      app.add_subcommand("info",
                         "library, profile, chunks and compression, times, channels, metadata and "
                         "experiments of each file, and the total of several");
  info->add_option("FILE", info_files, "MCAP recording(s)")->required();
  info->add_flag("--full-metadata", info_print.full_metadata,
                 "print metadata values whole (the agent's config), not cut at 60 bytes");
  info->add_option("--dedupe-window", info_window,
                   "seconds within which equal messages of two sources count as duplicates")
      ->check(CLI::Range(0.0, 3600.0));
  info->footer(
      "Per file as `mcap info` shows it: the Header's library and profile, start, end and "
      "duration of the messages' log times, the chunks by compression (stored and "
      "uncompressed bytes), per channel its topic, count, frequency, schema name, schema "
      "encoding and message encoding, the metadata records (the \"helmtune\" header: vehicle, "
      "versions, config) and the experiments. A file that was not closed is read up to its "
      "last complete chunk and said to be not indexed (see recover). With several files "
      "(a rotation, or the boat's and the station's recordings of a trial) a total follows: "
      "summed counts, the time span of all, and the messages recorded by more than one source "
      "(equal topic and bytes within --dedupe-window s), which export --dedupe leaves out.\n"
      "Exit status 1 if a file cannot be read (the others are still shown).");

  std::vector<std::string> export_files;
  std::string export_dir;
  std::optional<std::uint32_t> export_experiment;
  std::vector<std::string> export_topics;
  std::string export_start, export_end;
  helmtune::log::ExportOptions export_options;
  CLI::App* exp = app.add_subcommand(
      "export",
      "one CSV per topic, the files merged in log time; or with --experiment N that "
      "experiment's record as one CSV");
  exp->add_option("FILE", export_files, "MCAP recording(s)")->required();
  exp->add_option("--csv", export_dir,
                  "output directory (created if missing); with --experiment, the CSV file")
      ->required();
  CLI::Option* exp_experiment =
      exp->add_option("--experiment", export_experiment, "experiment id (see info)")
          ->check(CLI::Range(1u, 0xffffffffu));
  CLI::Option* exp_topics =
      exp->add_option("--topics", export_topics,
                      "only these topics, comma-separated, as the channels name them "
                      "(helmtune/telemetry,helmtune/event)")
          ->delimiter(',');
  CLI::Option* exp_start = exp->add_option(
      "--start", export_start,
      "from this log time: seconds since the first message of the first file, or UTC "
      "(2025-12-06T05:46:40Z)");
  CLI::Option* exp_end =
      exp->add_option("--end", export_end, "up to this log time (inclusive), as --start");
  CLI::Option* exp_degrees = exp->add_flag(
      "--degrees", export_options.degrees,
      "every *_rad column in degrees as *_deg, every *_rps (rad/s) column as *_dps (deg/s)");
  CLI::Option* exp_dedupe = exp->add_flag(
      "--dedupe", export_options.dedupe,
      "leave out a message whose topic and bytes equal one already exported from another "
      "source within --dedupe-window s");
  CLI::Option* exp_window =
      exp->add_option("--dedupe-window", export_options.dedupe_window_s,
                      "seconds of log time between two sources' copies (default 5)")
          ->check(CLI::Range(0.0, 3600.0));
  exp_window->needs(exp_dedupe);
  for (CLI::Option* o : {exp_topics, exp_start, exp_end, exp_degrees, exp_dedupe, exp_window}) {
    exp_experiment->excludes(o);
  }
  exp->footer(
      "Each CSV (telemetry.csv, event.csv, ...) has the columns log_time_ns, t_s (seconds "
      "since the first message of the first file), recorded_by (agent:<vehicle>, "
      "ground:<station>, else the file name), file (as given), then every IDL field (nested "
      "as gains.k_i); rows in log-time order over all files (ties: the files' order). "
      "Messages recorded by both the boat and the station appear twice, once per source, "
      "unless --dedupe. --start and --end are inclusive.\n"
      "Exit status 1 for an unreadable file, an unknown topic (the topics present are listed), "
      "a bad time or --start after --end; nothing is written then.");

  std::string recover_in, recover_out, recover_compression;
  helmtune::log::RecoverOptions recover_options;
  CLI::App* rec = app.add_subcommand(
      "recover", "rewrite a file that was not closed (killed, power cut) as an indexed MCAP file");
  rec->add_option("IN", recover_in, "MCAP file to read (never written)")->required();
  rec->add_option("OUT", recover_out, "MCAP file to write (not IN)")->required();
  rec->add_flag("--force", recover_options.force, "replace OUT if it exists");
  rec->add_option("--compression", recover_compression,
                  "of OUT's chunks: none, zstd or lz4 (default: as IN's first chunk)")
      ->check(CLI::IsMember({"none", "zstd", "lz4"}));
  rec->footer(
      "Scans IN's records from the start and writes every message it can use, with the "
      "schemas, channels and metadata, to OUT with a Summary (chunk indexes, statistics) and "
      "a Footer: the complete chunks, and the complete records at the start of an "
      "uncompressed chunk cut by the end of the file. A cut compressed chunk cannot be read "
      "in part: its time span and an estimate of the messages lost are printed. OUT gets a "
      "metadata record \"recovery\" naming IN. OUT is written to a temporary file beside it, "
      "read back, fsynced and renamed, so it is never half-written.\n"
      "Exit status 1 if IN cannot be read or is not MCAP, OUT is IN, or OUT exists without "
      "--force.");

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

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kExitError;  // --help, --version: 0
  }

  if (info->parsed()) {
    int rc = 0;
    std::vector<helmtune::log::LogInfo> infos;
    std::vector<std::filesystem::path> read;
    for (std::size_t i = 0; i < info_files.size(); ++i) {
      try {
        if (i > 0) std::cout << "\n";
        infos.push_back(helmtune::log::read_info(info_files[i]));
        read.push_back(info_files[i]);
        helmtune::log::print_info(infos.back(), std::cout, info_print);
      } catch (const std::exception& e) {
        rc = fail(info_files[i], e.what());
      }
    }
    if (info_files.size() > 1 && !infos.empty()) {
      helmtune::log::TotalInfo total = helmtune::log::total_info(infos);
      try {
        if (total.sources.size() > 1) {
          total.duplicates = helmtune::log::count_duplicates(read, info_window);
          total.dedupe_window_s = info_window;
        }
      } catch (const std::exception& e) {
        rc = fail_any(info_files, e.what());
      }
      std::cout << "\n";
      helmtune::log::print_total(total, std::cout);
    }
    return rc;
  }
  if (exp->parsed() && export_experiment) {
    if (export_files.size() != 1) {
      return usage("export", "--experiment takes one file, not " +
                                 std::to_string(export_files.size()) + " (" + joined(export_files) +
                                 ")");
    }
    const std::string& export_file = export_files[0];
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
    std::vector<std::filesystem::path> paths(export_files.begin(), export_files.end());
    try {
      export_options.topics = export_topics;
      if (!export_start.empty()) {
        export_options.start = helmtune::log::parse_time_point(export_start, "--start");
      }
      if (!export_end.empty()) {
        export_options.end = helmtune::log::parse_time_point(export_end, "--end");
      }
      const auto result = helmtune::log::export_csv(paths, export_dir, export_options);
      for (const auto& f : result.files) {
        std::string topic = f.stem().string();
        std::uint64_t rows = 0;
        for (const auto& [name, n] : result.rows_by_topic) {
          if (name.substr(name.find('/') + 1) == topic) rows = n;
        }
        std::cout << "wrote " << f.string() << " (" << rows << " rows)\n";
      }
      std::cout << result.rows << " rows";
      if (paths.size() > 1) std::cout << " from " << paths.size() << " files";
      if (export_options.dedupe) std::cout << ", " << result.duplicates << " duplicates left out";
      if (result.restated > 0) {
        std::cout << ", " << result.restated
                  << " restated copies of the state left out (the file before has them)";
      }
      std::cout << "\n";
      print_warnings(result.warnings);
    } catch (const helmtune::log::UsageError& e) {
      return usage("export", e.what());
    } catch (const std::exception& e) {
      return fail_any(export_files, e.what());
    }
    return 0;
  }
  if (rec->parsed()) {
    try {
      if (!recover_compression.empty()) {
        recover_options.compression = helmtune::mcap::parse_compression(recover_compression);
      }
      const auto result = helmtune::log::recover(recover_in, recover_out, recover_options);
      helmtune::log::print_recovery(result, std::cout);
    } catch (const helmtune::log::UsageError& e) {
      return usage("recover", e.what());
    } catch (const std::exception& e) {
      return fail(recover_in, e.what());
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
