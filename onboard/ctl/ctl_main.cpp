// helmtune-ctl: the scriptable command-line client of helmtune-agent.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <exception>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "cli.hpp"
#include "ctl.hpp"
#include "helmtune/transport/transport.hpp"
#include "helmtune/transport/vehicle_check.hpp"
#include "helmtune/version.hpp"

namespace helmtune::ctl {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr milliseconds kPollPeriod{10};
// An ack can be lost if the agent answers before its ack writer has discovered our reader;
// the agent answers a resend (same session, command_id and stamp) with its first reply
// without executing it again, so resend.
constexpr milliseconds kFirstResend{500};
constexpr milliseconds kResendPeriod{1000};
constexpr milliseconds kHeartbeatPeriod{1000};
// status: how long to wait for a proposal once status and gains are in (latched values
// arrive right after discovery, so by then a proposal that exists has usually arrived too).
constexpr milliseconds kProposalGrace{500};

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_signal(int /*signal*/) { g_stop.store(true); }

void install_signal_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGPIPE, SIG_IGN);  // a closed stdout ends watch through the stream state
}

milliseconds remaining(Clock::time_point deadline) {
  return std::max(milliseconds(0),
                  std::chrono::duration_cast<milliseconds>(deadline - Clock::now()));
}

Clock::time_point deadline_after(double seconds) {
  return Clock::now() +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

std::string seconds_text(double seconds) {
  std::string text = std::to_string(seconds);
  text.erase(text.find_last_not_of('0') + 1);
  if (text.back() == '.') text.pop_back();
  return text + " s";
}

// Sends: a station named as the commands' sender; only watches: a viewer.
transport::NodeOptions node_options(const Options& options, int domain) {
  transport::NodeOptions node = transport::to_node_options(options.network);
  node.domain_id = domain;
  node.name = "helmtune-ctl";
  const bool sends = options.action == Action::kCommand || options.action == Action::kHeartbeat ||
                     options.heartbeat;
  if (sends) {
    transport::set_station_role(node, options.sender.empty() ? default_sender() : options.sender);
  } else {
    transport::set_viewer_role(node);
  }
  return node;
}

std::string where(const Options& options, int domain) {
  return "vehicle '" + options.vehicle + "' on DDS domain " + std::to_string(domain);
}

void print(const std::string& line) { std::cout << line << '\n' << std::flush; }

// This run's identity: one session, commands numbered from 1 (or as forced).
CommandHeader make_header(const Options& options) {
  CommandHeader header;
  header.vehicle_id = options.vehicle;
  header.sender = options.sender.empty() ? default_sender() : options.sender;
  header.session = options.session.value_or(random_session());
  header.command_id = options.command_id.value_or(1);
  header.stamp_ns = now_ns();
  return header;
}

// Samples that named the vehicle but came from another vehicle's writer, said on stderr.
void report_refusals(const transport::SenderRefusals& refused) {
  if (refused.count == 0) return;
  std::cerr << "helmtune-ctl: " << refused.count << (refused.count == 1 ? " sample" : " samples")
            << " refused: not from their vehicle's own writers (last: " << refused.last << ")\n";
}

int run_heartbeat(const Options& options, int domain) {
  transport::Node node(node_options(options, domain));
  transport::Writer<msg::Heartbeat> heartbeats(node);
  if (!heartbeats.wait_for_matched(1, std::chrono::duration_cast<milliseconds>(
                                          std::chrono::duration<double>(options.timeout_s)))) {
    std::cerr << "helmtune-ctl: timeout: no agent for " << where(options, domain)
              << " (nothing matched " << transport::topic::kHeartbeat << " within "
              << seconds_text(options.timeout_s) << ")\n";
    return kExitTimeout;
  }
  // Best effort, one sample: give the agent's side of the discovery a moment to match this
  // writer, and the sample a moment to leave before the participant goes.
  std::this_thread::sleep_for(milliseconds(300));
  if (!heartbeats.write(heartbeat_message(make_header(options)))) {
    std::cerr << "helmtune-ctl: DDS refused to send the heartbeat\n";
    return kExitSoftware;
  }
  std::this_thread::sleep_for(milliseconds(200));
  print("HEARTBEAT sent");
  return kExitAccepted;
}

int run_command(const Options& options, int domain) {
  transport::Node node(node_options(options, domain));
  transport::Reader<msg::CommandAck> acks(node, transport::from_its_vehicle<msg::CommandAck>());
  transport::Writer<msg::Command> commands(node);

  const Clock::time_point deadline = deadline_after(options.timeout_s);
  if (!commands.wait_for_matched(1, remaining(deadline)) ||
      !acks.wait_for_matched(1, remaining(deadline))) {
    std::cerr << "helmtune-ctl: timeout: no agent for " << where(options, domain)
              << " (nothing matched " << transport::topic::kCommand << " / "
              << transport::topic::kCommandAck << " within " << seconds_text(options.timeout_s)
              << ")\n";
    return kExitTimeout;
  }

  const CommandHeader header = make_header(options);
  const msg::Command command = command_for(options, header);

  Clock::time_point next_send = Clock::now();
  milliseconds resend_after = kFirstResend;
  while (true) {
    if (Clock::now() >= next_send) {
      if (!commands.write(command)) {
        std::cerr << "helmtune-ctl: DDS refused to send the command\n";
        return kExitSoftware;
      }
      next_send = Clock::now() + resend_after;
      resend_after = kResendPeriod;
    }
    for (const msg::CommandAck& ack : acks.take_all()) {
      if (!answers(ack, command)) continue;
      print(ack_verdict(ack));
      return ack_exit_code(ack);
    }
    const milliseconds wait = std::min(remaining(deadline), remaining(next_send));
    if (remaining(deadline) == milliseconds(0)) break;
    acks.wait_for_data(std::max(wait, milliseconds(1)));
  }
  std::cerr << "helmtune-ctl: timeout: no acknowledgment of " << to_string(command.kind())
            << " id=" << command.command_id() << " from " << where(options, domain) << " within "
            << seconds_text(options.timeout_s)
            << " (an agent is on the domain, but none answered for this vehicle)\n";
  transport::SenderRefusals refused;
  transport::add_refusals(refused, acks);
  report_refusals(refused);
  return kExitTimeout;
}

// The readers `watch` and `status` use; a reader exists only for a requested topic.
struct Readers {
  std::optional<transport::Reader<msg::Telemetry>> telemetry;
  std::optional<transport::Reader<msg::IdentificationStatus>> identification;
  std::optional<transport::Reader<msg::GainsProposal>> proposal;
  std::optional<transport::Reader<msg::ActiveGains>> gains;
  std::optional<transport::Reader<msg::AgentStatus>> status;
  std::optional<transport::Reader<msg::CommandAck>> acks;
  std::optional<transport::Reader<msg::AgentEvent>> events;

  Readers(const transport::Node& node, const std::vector<Topic>& topics) {
    for (const Topic topic : topics) {
      switch (topic) {
        case Topic::kTelemetry:
          telemetry.emplace(node, transport::from_its_vehicle<msg::Telemetry>());
          break;
        case Topic::kIdentification:
          identification.emplace(node, transport::from_its_vehicle<msg::IdentificationStatus>());
          break;
        case Topic::kProposal:
          proposal.emplace(node, transport::from_its_vehicle<msg::GainsProposal>());
          break;
        case Topic::kGains:
          gains.emplace(node, transport::from_its_vehicle<msg::ActiveGains>());
          break;
        case Topic::kStatus:
          status.emplace(node, transport::from_its_vehicle<msg::AgentStatus>());
          break;
        case Topic::kAcks:
          acks.emplace(node, transport::from_its_vehicle<msg::CommandAck>());
          break;
        case Topic::kEvents:
          events.emplace(node, transport::from_its_vehicle<msg::AgentEvent>());
          break;
      }
    }
  }

  // Calls visit(sample) for every unread sample; returns whether there was any.
  template <typename Visit>
  bool drain(Visit&& visit) {
    bool any = false;
    auto drain_one = [&](auto& reader) {
      if (!reader) return;
      for (const auto& sample : reader->take_all()) {
        any = true;
        visit(sample);
      }
    };
    drain_one(telemetry);
    drain_one(identification);
    drain_one(proposal);
    drain_one(gains);
    drain_one(status);
    drain_one(acks);
    drain_one(events);
    return any;
  }

  transport::SenderRefusals refusals() const {
    transport::SenderRefusals total;
    auto add = [&](const auto& reader) {
      if (reader) transport::add_refusals(total, *reader);
    };
    add(telemetry);
    add(identification);
    add(proposal);
    add(gains);
    add(status);
    add(acks);
    add(events);
    return total;
  }
};

int run_watch(const Options& options, int domain) {
  transport::Node node(node_options(options, domain));
  Readers readers(node, options.topic_list);
  std::optional<transport::Writer<msg::Heartbeat>> heartbeats;
  if (options.heartbeat) heartbeats.emplace(node);
  CommandHeader header = make_header(options);

  const std::optional<Clock::time_point> end =
      options.duration_s ? std::optional(deadline_after(*options.duration_s)) : std::nullopt;
  std::uint64_t lines = 0;
  auto done = [&] {
    return g_stop.load() || (options.count && lines >= *options.count) ||
           (end && Clock::now() >= *end) || !std::cout;
  };
  Clock::time_point next_heartbeat = Clock::now();

  while (!done()) {
    // The first heartbeat goes out as soon as the agent's heartbeat reader is matched.
    if (heartbeats && Clock::now() >= next_heartbeat && heartbeats->matched_readers() > 0) {
      header.stamp_ns = now_ns();
      heartbeats->write(heartbeat_message(header));
      next_heartbeat = Clock::now() + kHeartbeatPeriod;
    }
    const bool any = readers.drain([&](const auto& sample) {
      if (done() || !vehicle_matches(options.vehicle, sample.vehicle_id())) return;
      print(options.json ? format_json(sample) : format_line(sample));
      ++lines;
    });
    if (!any) std::this_thread::sleep_for(kPollPeriod);
  }
  report_refusals(readers.refusals());
  return 0;
}

int run_status(const Options& options, int domain) {
  transport::Node node(node_options(options, domain));
  Readers readers(node, {Topic::kStatus, Topic::kGains, Topic::kProposal});
  std::map<std::string, msg::AgentStatus> statuses;
  std::map<std::string, msg::ActiveGains> gains;
  std::map<std::string, msg::GainsProposal> proposals;

  struct Keep {
    decltype(statuses)& s;
    decltype(gains)& g;
    decltype(proposals)& p;
    void operator()(const msg::AgentStatus& m) const { s[m.vehicle_id()] = m; }
    void operator()(const msg::ActiveGains& m) const { g[m.vehicle_id()] = m; }
    void operator()(const msg::GainsProposal& m) const { p[m.vehicle_id()] = m; }
    void operator()(const msg::Telemetry& /*m*/) const {}
    void operator()(const msg::IdentificationStatus& /*m*/) const {}
    void operator()(const msg::CommandAck& /*m*/) const {}
    void operator()(const msg::AgentEvent& /*m*/) const {}
  };
  const Keep keep{statuses, gains, proposals};
  const bool every_vehicle = options.vehicle == "*";

  const Clock::time_point deadline = deadline_after(options.timeout_s);
  std::optional<Clock::time_point> grace_end;
  while (!g_stop.load() && Clock::now() < deadline) {
    const bool any = readers.drain([&](const auto& sample) {
      if (vehicle_matches(options.vehicle, sample.vehicle_id())) keep(sample);
    });
    if (!statuses.empty() && !gains.empty()) {
      if (!every_vehicle && !proposals.empty()) break;
      if (!grace_end) grace_end = Clock::now() + kProposalGrace;
      if (Clock::now() >= *grace_end) break;
    }
    if (!any) std::this_thread::sleep_for(kPollPeriod);
  }
  report_refusals(readers.refusals());

  if (statuses.empty() && gains.empty() && proposals.empty()) {
    std::cerr << "helmtune-ctl: timeout: nothing from " << where(options, domain) << " within "
              << seconds_text(options.timeout_s) << "\n";
    return kExitTimeout;
  }
  auto show = [&](const auto& samples, const char* what) {
    if (samples.empty())
      std::cerr << "helmtune-ctl: no " << what << " from " << where(options, domain) << "\n";
    for (const auto& [vehicle, sample] : samples) {
      print(options.json ? format_json(sample) : format_line(sample));
    }
  };
  show(statuses, "AgentStatus");
  show(gains, "ActiveGains");
  show(proposals, "GainsProposal");
  if (!options.json) {
    for (const auto& [vehicle, p] : proposals) std::cout << format_table(p);
  }
  return 0;
}

// The latched limits of the vehicle (or of every vehicle heard within the timeout for '*').
int run_limits(const Options& options, int domain) {
  transport::Node node(node_options(options, domain));
  transport::Reader<msg::AgentLimits> reader(node, transport::from_its_vehicle<msg::AgentLimits>());
  std::map<std::string, msg::AgentLimits> limits;
  const bool every_vehicle = options.vehicle == "*";
  const Clock::time_point deadline = deadline_after(options.timeout_s);
  std::optional<Clock::time_point> grace_end;
  while (!g_stop.load() && Clock::now() < deadline) {
    bool any = false;
    for (const msg::AgentLimits& m : reader.take_all()) {
      any = true;
      if (vehicle_matches(options.vehicle, m.vehicle_id())) limits[m.vehicle_id()] = m;
    }
    if (!limits.empty()) {
      if (!every_vehicle) break;
      if (!grace_end) grace_end = Clock::now() + kProposalGrace;
      if (Clock::now() >= *grace_end) break;
    }
    if (!any) std::this_thread::sleep_for(kPollPeriod);
  }
  transport::SenderRefusals refused;
  transport::add_refusals(refused, reader);
  report_refusals(refused);
  if (limits.empty()) {
    std::cerr << "helmtune-ctl: timeout: no AgentLimits from " << where(options, domain)
              << " within " << seconds_text(options.timeout_s) << "\n";
    return kExitTimeout;
  }
  for (const auto& [vehicle, m] : limits) print(options.json ? format_json(m) : format_line(m));
  return 0;
}

int run(Options options) {
  int domain = options.domain;
  if (domain < 0) {
    try {
      domain = transport::default_domain_id();
    } catch (const std::exception& error) {
      std::cerr << "helmtune-ctl: " << error.what() << "\n";
      return kExitUsage;
    }
  }
  const bool sends = options.action == Action::kCommand || options.action == Action::kHeartbeat ||
                     options.heartbeat;
  if (sends && options.vehicle == "*") {
    std::cerr << "helmtune-ctl: --vehicle '*' only selects what watch and status show; a "
                 "command needs one vehicle\n";
    return kExitUsage;
  }
  // With DDS Security a command's sender is the station's certificate name; watching needs
  // any identity of the fleet.
  if (!options.network.security_dir.empty()) {
    try {
      const transport::SecurityIdentity identity =
          transport::load_security_identity(options.network.security_dir);
      if (sends) {
        transport::require_role(identity, transport::SecurityRole::Station, options.sender,
                                "helmtune-ctl, to send,");
        options.sender = identity.name;
      }
    } catch (const std::exception& error) {
      std::cerr << "helmtune-ctl: " << error.what() << "\n";
      return kExitUsage;
    }
  }
  try {
    switch (options.action) {
      case Action::kCommand:
        return run_command(options, domain);
      case Action::kHeartbeat:
        return run_heartbeat(options, domain);
      case Action::kWatch:
        install_signal_handlers();
        return run_watch(options, domain);
      case Action::kStatus:
        install_signal_handlers();
        return run_status(options, domain);
      case Action::kLimits:
        install_signal_handlers();
        return run_limits(options, domain);
    }
  } catch (const std::exception& error) {
    std::cerr << "helmtune-ctl: " << error.what() << "\n";
  }
  return kExitSoftware;
}

}  // namespace
}  // namespace helmtune::ctl

int main(int argc, char** argv) {
  helmtune::ctl::Options options;
  CLI::App app{"", "helmtune-ctl"};
  app.set_version_flag("--version", helmtune::version_text("helmtune-ctl"));
  helmtune::ctl::configure(app, options);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error) == 0 ? 0 : helmtune::ctl::kExitUsage;
  }
  return helmtune::ctl::run(options);
}
