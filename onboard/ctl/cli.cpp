#include "cli.hpp"

#include <string>

namespace helmtune::ctl {

namespace {

// A subcommand that sends `kind`.
CLI::App* command_subcommand(CLI::App& app, Options& options, const std::string& name,
                             const std::string& description, msg::CommandKind kind) {
  CLI::App* sub = app.add_subcommand(name, description);
  sub->callback([&options, kind] {
    options.action = Action::kCommand;
    options.kind = kind;
  });
  return sub;
}

std::string validate_topics(const std::string& list) {
  return parse_topics(list) ? std::string() : "unknown topic in '" + list + "'";
}

}  // namespace

void configure(CLI::App& app, Options& options) {
  app.description(
      "Command-line client of helmtune-agent: sends one command and waits for its "
      "acknowledgment, or shows what the agent publishes.\n"
      "Exit codes: 0 accepted (or watch/status/limits/heartbeat done), 1 rejected, 2 no answer "
      "within the timeout, 3 expired (the agent found the command older than its age limit "
      "and did not execute it), 64 usage error, 70 DDS could not be set up.");
  app.require_subcommand(1);
  app.fallthrough();  // global options may follow the subcommand

  app.add_option("--vehicle", options.vehicle,
                 "Target vehicle_id ('*': every vehicle, watch/status/limits)")
      ->capture_default_str();
  app.add_option("--domain", options.domain, "DDS domain id (default: HELMTUNE_DOMAIN_ID, else 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--timeout", options.timeout_s, "Seconds to wait for the agent")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--sender", options.sender, "Sender name (default: ctl-<hostname>-<pid>)");
  app.add_option("--session", options.session,
                 "Force the session (default: random, drawn at start)")
      ->check(CLI::PositiveNumber);
  app.add_option("--command-id", options.command_id,
                 "Force the command_id (default: 1, the session's first)")
      ->check(CLI::PositiveNumber);
  transport::add_network_options(app, options.network);

  CLI::App* heading = command_subcommand(app, options, "heading", "Hold a heading (SET_HEADING)",
                                         msg::CMD_SET_HEADING);
  heading->add_option("DEG", options.heading_deg, "Heading [deg]")->required();

  CLI::App* experiment =
      command_subcommand(app, options, "experiment",
                         "Start the relay identification experiment (START_EXPERIMENT); "
                         "unset parameters use the agent's configuration",
                         msg::CMD_START_EXPERIMENT);
  experiment->add_option("--relay", options.experiment.relay_deg, "Relay rudder amplitude [deg]")
      ->check(CLI::NonNegativeNumber);
  experiment
      ->add_option("--hysteresis", options.experiment.hysteresis_deg, "Relay hysteresis [deg]")
      ->check(CLI::NonNegativeNumber);
  experiment->add_option("--half-periods", options.experiment.half_periods,
                         "Consistent half-periods required");
  experiment
      ->add_option("--spread", options.experiment.spread, "Spread threshold (fraction, 0.1 = 10 %)")
      ->check(CLI::NonNegativeNumber);
  experiment
      ->add_option("--time-limit", options.experiment.time_limit_s, "Experiment time limit [s]")
      ->check(CLI::NonNegativeNumber);
  experiment
      ->add_option("--safety-band", options.experiment.safety_band_deg,
                   "Abort if the heading leaves this band [deg]")
      ->check(CLI::NonNegativeNumber);

  command_subcommand(app, options, "abort",
                     "End what runs (ABORT): an experiment to heading hold; manual rudder or a "
                     "validation step to holding the heading the boat has now",
                     msg::CMD_ABORT);

  CLI::App* approve =
      command_subcommand(app, options, "approve", "Approve a gains proposal (APPROVE_PROPOSAL)",
                         msg::CMD_APPROVE_PROPOSAL);
  approve->add_option("PROPOSAL_ID", options.proposal_id, "proposal_id")->required();

  CLI::App* reject =
      command_subcommand(app, options, "reject", "Reject a gains proposal (REJECT_PROPOSAL)",
                         msg::CMD_REJECT_PROPOSAL);
  reject->add_option("PROPOSAL_ID", options.proposal_id, "proposal_id")->required();

  CLI::App* choose = command_subcommand(
      app, options, "choose-model",
      "Design the proposal again from another model estimate (CHOOSE_MODEL); the agent answers "
      "with a new proposal id, which is the one to approve",
      msg::CMD_CHOOSE_MODEL);
  choose->add_option("PROPOSAL_ID", options.proposal_id, "proposal_id")->required();
  choose->add_option("METHOD", options.model_method, "paper | corrected | refined")
      ->required()
      ->check(CLI::IsMember({"paper", "corrected", "refined"}, CLI::ignore_case));

  command_subcommand(
      app, options, "revert",
      "Return to the gains in force before the last approval (REVERT_GAINS); "
      "repeated, it walks back through the last 10 approvals to the configured gains",
      msg::CMD_REVERT_GAINS);

  CLI::App* validate = command_subcommand(
      app, options, "validate",
      "Step the heading on the approved gains and judge the step against their prediction "
      "(VALIDATE_STEP); the verdict shows in `status` and in the events",
      msg::CMD_VALIDATE_STEP);
  validate
      ->add_option("--step", options.validate_step_deg,
                   "Signed step [deg]: the agent's validation.step_deg, negative to port; "
                   "0 = that step to starboard")
      ->capture_default_str();

  CLI::App* estimator =
      command_subcommand(app, options, "estimator", "Choose the yaw-rate estimator (SET_ESTIMATOR)",
                         msg::CMD_SET_ESTIMATOR);
  estimator->add_option("EB|KF", options.estimator, "EB: Euler backward, KF: Kalman filter")
      ->required()
      ->check(CLI::IsMember({"EB", "KF"}, CLI::ignore_case));

  CLI::App* manual = command_subcommand(
      app, options, "manual", "Set the rudder directly (MANUAL_RUDDER)", msg::CMD_MANUAL_RUDDER);
  manual->add_option("DEG", options.rudder_deg, "Rudder angle [deg]")->required();

  command_subcommand(app, options, "idle", "Centre the rudder, no control (IDLE)", msg::CMD_IDLE);
  CLI::App* heartbeat = app.add_subcommand(
      "heartbeat", "Send one ground-contact heartbeat (helmtune/heartbeat; not acknowledged)");
  heartbeat->callback([&options] { options.action = Action::kHeartbeat; });

  CLI::App* watch =
      app.add_subcommand("watch",
                         "Print what the agent publishes, one line per sample, until --count, "
                         "--duration or Ctrl-C");
  watch->add_option("--topics", options.topics, "Comma-separated topics")
      ->check(CLI::Validator(validate_topics, "TOPICS"))
      ->capture_default_str();
  watch->add_option("--count", options.count, "Stop after N lines");
  watch->add_option("--duration", options.duration_s, "Stop after S seconds")
      ->check(CLI::NonNegativeNumber);
  watch->add_flag("--json", options.json, "One JSON object per line");
  watch->add_flag("--heartbeat", options.heartbeat,
                  "Send ground-contact heartbeats at 1 Hz meanwhile");
  watch->callback([&options] {
    options.action = Action::kWatch;
    options.topic_list = *parse_topics(options.topics);
  });

  CLI::App* status =
      app.add_subcommand("status", "Print the agent's status, active gains and latest proposal");
  status->add_flag("--json", options.json, "One JSON object per line");
  status->callback([&options] { options.action = Action::kStatus; });

  CLI::App* limits = app.add_subcommand(
      "limits",
      "Print what the agent accepts: experiment defaults and ranges, rudder limit, "
      "link-loss rules");
  limits->add_flag("--json", options.json, "One JSON object per line");
  limits->callback([&options] { options.action = Action::kLimits; });
}

msg::Command command_for(const Options& options, const CommandHeader& header) {
  switch (options.kind) {
    case msg::CMD_SET_HEADING:
      return set_heading_command(header, options.heading_deg);
    case msg::CMD_START_EXPERIMENT:
      return start_experiment_command(header, options.experiment);
    case msg::CMD_APPROVE_PROPOSAL:
      return approve_command(header, options.proposal_id);
    case msg::CMD_REJECT_PROPOSAL:
      return reject_command(header, options.proposal_id);
    case msg::CMD_SET_ESTIMATOR:
      return set_estimator_command(
          header, parse_estimator(options.estimator).value_or(msg::ESTIMATOR_KALMAN));
    case msg::CMD_MANUAL_RUDDER:
      return manual_rudder_command(header, options.rudder_deg);
    case msg::CMD_CHOOSE_MODEL:
      return choose_model_command(
          header, options.proposal_id,
          parse_model_method(options.model_method).value_or(msg::METHOD_REFINED));
    case msg::CMD_VALIDATE_STEP:
      return validate_step_command(header, options.validate_step_deg);
    case msg::CMD_ABORT:
    case msg::CMD_IDLE:
    case msg::CMD_REVERT_GAINS:
      break;
  }
  return make_command(header, options.kind);
}

}  // namespace helmtune::ctl
