// helmtune-ctl's command line: options and subcommands (CLI11), and the Command a parsed
// command line asks for. No DDS here.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "ctl.hpp"
#include "helmtune/transport/network_options.hpp"

namespace helmtune::ctl {

enum class Action { kCommand, kHeartbeat, kWatch, kStatus, kLimits };

struct Options {
  // Global.
  std::string vehicle = "charlie";
  int domain = -1;  // < 0: transport::default_domain_id()
  double timeout_s = 5.0;
  std::string sender;                       // empty: default_sender()
  std::optional<std::uint64_t> session;     // unset: random_session()
  std::optional<std::uint64_t> command_id;  // unset: 1, the session's first
  transport::NetworkCli network;  // --network, --udp, --peer, --interface, --profiles, --profile

  // The subcommand.
  Action action = Action::kCommand;
  msg::CommandKind kind = msg::CMD_IDLE;
  double heading_deg = 0.0;
  double rudder_deg = 0.0;
  double validate_step_deg = 0.0;
  std::uint32_t proposal_id = 0;
  std::string estimator;
  std::string model_method;
  ExperimentParams experiment;

  // watch / status / limits.
  std::string topics = "telemetry,identification,proposal,gains,status,acks,events";
  std::vector<Topic> topic_list;  // parsed from `topics`
  std::optional<std::uint64_t> count;
  std::optional<double> duration_s;
  bool json = false;
  bool heartbeat = false;
};

// Adds every option and subcommand to `app`, storing into `options` (which must outlive
// `app`). app.parse() then throws CLI::ParseError on a usage error.
void configure(CLI::App& app, Options& options);

// The Command a parsed command line sends (for Action::kCommand).
msg::Command command_for(const Options& options, const CommandHeader& header);

}  // namespace helmtune::ctl
