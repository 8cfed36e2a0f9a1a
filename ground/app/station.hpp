// The live station: every frame, drain the DDS readers into the view-model, feed it the
// pending keys, send its commands (resending unacknowledged ones) and heartbeats, and draw
// its screen. With a recorder, everything received and sent is recorded.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "helmtune.h"  // generated from idl/helmtune.idl
#include "helmtune/ground/command_resender.hpp"
#include "helmtune/ground/view_model.hpp"
#include "helmtune/recording/recorder.hpp"
#include "helmtune/transport/transport.hpp"

namespace helmtune::ground {

class Terminal;

struct StationOptions {
  int domain_id = 0;
  transport::NodeOptions network;  // transport, peers, interfaces, profiles (not the domain)
  std::string vehicle;             // shown first; empty: the first seen
  bool bell = true;                // beep (or flash) on each new alarm
};

class Station {
 public:
  // `recorder` may be null (no recording). Throws when the DDS participant cannot be created.
  Station(const StationOptions& options, ViewModelConfig config,
          std::unique_ptr<recording::Recorder> recorder);

  // Runs the terminal loop until quit or SIGINT/SIGTERM (stop_on_signals()); closes the
  // recorder. Returns the exit code.
  int run();

 private:
  template <typename T>
  void record(const T& m);  // sent by this station: now
  template <typename T>
  void record(const T& m, const transport::detail::Received<T>& r);
  void write(const msg::Command& command);
  void check_recorder(double now);
  void check_refusals(double now);
  bool admit(const std::string& vehicle);
  void drain(double now);
  void read_keys(const Terminal& terminal, double now);
  void send(const CommandOut& c, double now);
  void resend(double now);

  std::string sender_;
  std::uint64_t session_;
  std::string preselect_;
  bool preselect_seen_ = false;
  double window_s_;
  bool bell_;
  transport::Node node_;
  transport::Reader<msg::Telemetry> telemetry_;
  transport::Reader<msg::IdentificationStatus> identification_;
  transport::Reader<msg::GainsProposal> proposals_;
  transport::Reader<msg::ActiveGains> gains_;
  transport::Reader<msg::CommandAck> acks_;
  transport::Reader<msg::AgentStatus> status_;
  transport::Reader<msg::AgentEvent> events_r_;
  transport::Reader<msg::AgentLimits> limits_;
  // None for a viewer (read-only identity): its permissions allow no writer.
  std::optional<transport::Writer<msg::Command>> commands_;
  std::optional<transport::Writer<msg::Heartbeat>> heartbeats_;
  std::unique_ptr<recording::Recorder> recorder_;
  std::string recorder_warning_;
  ViewModel vm_;
  bool recording_ = false;  // the recorder's own state, shown as REC
  CommandResender<msg::Command> resender_;
  static constexpr double kRefusalEventPeriod_s = 10.0;
  std::uint64_t refusals_reported_ = 0;
  double next_refusal_event_s_ = 0.0;
};

}  // namespace helmtune::ground
