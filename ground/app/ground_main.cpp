// helmtune-ground: the ncurses ground station. The command line and the dispatch: the live
// station (station.hpp) on DDS, optionally recording to MCAP files (--record), or the
// replayer (replayer.hpp) showing a recording on the same screen (--replay FILE).
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <exception>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <utility>

#include <CLI/CLI.hpp>

#include "front_end.hpp"
#include "helmtune/ground/view_model.hpp"
#include "helmtune/recording/recorder.hpp"
#include "helmtune/transport/network_options.hpp"
#include "helmtune/transport/transport.hpp"
#include "helmtune/version.hpp"
#include "replayer.hpp"
#include "station.hpp"

namespace helmtune::ground {
namespace {

constexpr int kExitUsage = 2;

std::uint64_t random_session() {
  std::random_device device;
  std::uniform_int_distribution<std::uint64_t> any(1, std::numeric_limits<std::uint64_t>::max());
  return any(device);
}

std::string default_sender() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  return "ground-" + std::string(host[0] != '\0' ? host : "host") + "-" + std::to_string(getpid());
}

struct Options {
  int domain = -1;
  std::string vehicle;
  std::string sender;
  double link_timeout_s = 3.0;
  bool bell = true;
  transport::NetworkCli network;
  bool record = false;
  std::string record_dir = "logs";
  double record_max_mb = 0.0;  // 0: no cap
  std::string replay_file;
};

int run(int argc, char** argv) {
  Options options;
  CLI::App app{"helmtune-ground: terminal ground station of helmtune-agent"};
  app.set_version_flag("--version", helmtune::version_text("helmtune-ground"));
  app.add_option("--domain", options.domain, "DDS domain id (default: HELMTUNE_DOMAIN_ID, else 0)")
      ->check(CLI::Range(0, transport::kMaxDomainId));
  app.add_option("--vehicle", options.vehicle, "vehicle to show first (default: the first seen)");
  app.add_option("--sender", options.sender,
                 "the station's name in commands (default: ground-<hostname>-<pid>)");
  app.add_flag("--bell,!--no-bell", options.bell,
               "beep (or flash) on each new alarm: LINK LOST, FAILSAFE, ... (default: on)");
  app.add_option("--link-timeout", options.link_timeout_s,
                 "telemetry older than this shows the link as LOST [s]")
      ->check(CLI::PositiveNumber);
  transport::add_network_options(app, options.network);
  CLI::Option* record =
      app.add_option("--record", options.record_dir,
                     "record everything received and sent to MCAP files in DIR (default: logs)")
          ->expected(0, 1);
  app.add_option("--record-max-mb", options.record_max_mb,
                 "keep this station's recordings in DIR under this many MiB in all, deleting the "
                 "oldest (default: no cap)")
      ->check(CLI::PositiveNumber)
      ->needs(record);
  app.add_option("--replay", options.replay_file,
                 "show a recording (MCAP file of the agent or of a station) instead of DDS")
      ->check(CLI::ExistingFile)
      ->excludes(record);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  options.record = record->count() > 0;
  if (options.record_dir.empty()) options.record_dir = "logs";

  ViewModelConfig config;
  config.sender = options.sender.empty() ? default_sender() : options.sender;
  // With DDS Security the station is its certificate's name: commands from any other name
  // would be refused by the agent.
  if (!options.network.security_dir.empty() && options.replay_file.empty()) {
    try {
      const transport::SecurityIdentity identity =
          transport::load_security_identity(options.network.security_dir);
      if (identity.role == transport::SecurityRole::Viewer) {
        config.read_only = "view only: identity '" + identity.name + "' is a viewer";
      } else {
        transport::require_role(identity, transport::SecurityRole::Station, options.sender,
                                "helmtune-ground (or a viewer identity, to watch)");
      }
      config.sender = identity.name;
    } catch (const std::exception& e) {
      std::cerr << "helmtune-ground: " << e.what() << "\n";
      return kExitUsage;
    }
  }
  config.lost_after_s = options.link_timeout_s;
  // A new session per run: commands are numbered from 1 in it, and the agent never takes
  // them for repeats of a previous run's with the same sender name.
  config.session = random_session();
  config.stale_after_s = std::min(config.stale_after_s, options.link_timeout_s / 2.0);
  if (!options.replay_file.empty()) {
    config.replay = true;
    stop_on_signals();
    try {
      Replayer replayer(options.replay_file, std::move(config));
      return replayer.run();
    } catch (const std::exception& e) {
      std::cerr << "helmtune-ground: " << e.what() << "\n";
      return 1;
    }
  }
  if (options.domain < 0) {
    try {
      options.domain = transport::default_domain_id();
    } catch (const std::exception& e) {
      std::cerr << "helmtune-ground: " << e.what() << "\n";
      return kExitUsage;
    }
  }

  stop_on_signals();
  std::unique_ptr<recording::Recorder> recorder;
  if (options.record) {
    recording::RecorderOptions ro;
    ro.directory = options.record_dir;
    ro.vehicle_id = options.vehicle.empty() ? "all" : options.vehicle;
    ro.role = "ground";
    ro.compression = mcap::Compression::kZstd;
    ro.max_total_bytes = static_cast<std::uint64_t>(options.record_max_mb * 1048576.0);
    ro.header = {{"vehicle_id", ro.vehicle_id},
                 {"sender", config.sender},
                 {"station_version", version_id()}};
    try {
      recorder = std::make_unique<recording::Recorder>(ro);
    } catch (const std::exception& e) {
      std::cerr << "helmtune-ground: cannot record: " << e.what() << "\n";
      return 1;
    }
  }
  try {
    StationOptions station_options;
    station_options.domain_id = options.domain;
    station_options.vehicle = options.vehicle;
    station_options.bell = options.bell;
    station_options.network = transport::to_node_options(options.network);
    Station station(station_options, std::move(config), std::move(recorder));
    return station.run();
  } catch (const std::exception& e) {
    std::cerr << "helmtune-ground: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace
}  // namespace helmtune::ground

int main(int argc, char** argv) { return helmtune::ground::run(argc, argv); }
