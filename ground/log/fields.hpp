// Field-by-field views of the helmtune messages (CSV columns) and decoding of recorded
// messages by type. Internal to helmtune_log_core.
#pragma once

#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "helmtune/transport/cdr.hpp"
#include "log_core.hpp"

namespace helmtune::log {

// Collects the (name, text) pairs of one message in IDL field order.
class Row {
 public:
  // With `degrees`, add(name, double) turns a *_rad field into *_deg (v * 180 / pi) and a
  // *_rps field into *_dps.
  explicit Row(bool degrees = false) : degrees_(degrees) {}
  void add(std::string name, double v);
  void add(std::string name, std::int64_t v) { put(std::move(name), std::to_string(v)); }
  void add(std::string name, std::uint64_t v) { put(std::move(name), std::to_string(v)); }
  void add(std::string name, std::uint32_t v) { put(std::move(name), std::to_string(v)); }
  void add(std::string name, bool v) { put(std::move(name), v ? "true" : "false"); }
  void add(std::string name, const std::string& v) { put(std::move(name), csv_quote(v)); }
  template <typename E>
  requires std::is_enum_v<E>
  void add(std::string name, E v) { put(std::move(name), enum_name(v)); }

  const std::vector<std::string>& names() const { return names_; }
  const std::vector<std::string>& values() const { return values_; }

 private:
  void put(std::string name, std::string value) {
    names_.push_back(std::move(name));
    values_.push_back(std::move(value));
  }
  bool degrees_;
  std::vector<std::string> names_;
  std::vector<std::string> values_;
};

void fields(const msg::Telemetry& m, Row& r);
void fields(const msg::IdentificationStatus& m, Row& r);
void fields(const msg::GainsProposal& m, Row& r);
void fields(const msg::ActiveGains& m, Row& r);
void fields(const msg::Command& m, Row& r);
void fields(const msg::CommandAck& m, Row& r);
void fields(const msg::AgentStatus& m, Row& r);
void fields(const msg::Heartbeat& m, Row& r);
void fields(const msg::AgentEvent& m, Row& r);
// The scalars and the number of compass samples and control steps; the samples themselves
// are exported per experiment (experiment.hpp).
void fields(const msg::ExperimentData& m, Row& r);
void fields(const msg::AgentLimits& m, Row& r);

// Calls f.template operator()<T>() with the message class of `type`.
template <typename F>
decltype(auto) with_type(transport::MessageType type, F&& f) {
  switch (type) {
    case transport::MessageType::kTelemetry:
      return f.template operator()<msg::Telemetry>();
    case transport::MessageType::kIdentificationStatus:
      return f.template operator()<msg::IdentificationStatus>();
    case transport::MessageType::kGainsProposal:
      return f.template operator()<msg::GainsProposal>();
    case transport::MessageType::kActiveGains:
      return f.template operator()<msg::ActiveGains>();
    case transport::MessageType::kCommand:
      return f.template operator()<msg::Command>();
    case transport::MessageType::kCommandAck:
      return f.template operator()<msg::CommandAck>();
    case transport::MessageType::kAgentStatus:
      return f.template operator()<msg::AgentStatus>();
    case transport::MessageType::kHeartbeat:
      return f.template operator()<msg::Heartbeat>();
    case transport::MessageType::kExperimentData:
      return f.template operator()<msg::ExperimentData>();
    case transport::MessageType::kAgentLimits:
      return f.template operator()<msg::AgentLimits>();
    case transport::MessageType::kAgentEvent:
      break;
  }
  return f.template operator()<msg::AgentEvent>();
}

// Every message type, in the order of transport::MessageType.
inline constexpr transport::MessageType kAllTypes[] = {
    transport::MessageType::kTelemetry,     transport::MessageType::kIdentificationStatus,
    transport::MessageType::kGainsProposal, transport::MessageType::kActiveGains,
    transport::MessageType::kCommand,       transport::MessageType::kCommandAck,
    transport::MessageType::kAgentStatus,   transport::MessageType::kHeartbeat,
    transport::MessageType::kAgentEvent,    transport::MessageType::kExperimentData,
    transport::MessageType::kAgentLimits,
};

std::string_view topic_of(transport::MessageType type);

// The columns export writes before the message's fields (csv_header()).
void export_columns(Row& row, std::uint64_t log_time_ns, double t_s, const std::string& source,
                    const std::string& file);

// "warning: helmtune/telemetry message 12 at log time ... ns: cannot decode as ..., skipped"
std::string undecodable(const mcap::Channel& channel, const mcap::Message& message);

}  // namespace helmtune::log
