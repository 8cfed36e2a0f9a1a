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

#include "helmtune/describe/describe.hpp"
#include "helmtune/transport/cdr.hpp"
#include "log_core.hpp"

namespace helmtune::log {

// Collects the (name, text) pairs of one message in IDL field order: a visitor of
// helmtune/describe/describe.hpp. Nested structs are flattened with dots
// ("gains.k_p"), sequences of structs up to their IDL bound ("devices[0].name"), and a
// sequence of numbers is one column with its length ("step_time_s.size"; the samples of an
// experiment are exported by export --experiment).
class Row {
 public:
  // With `degrees`, radians become degrees (*_rad to *_deg) and rad/s degrees per second
  // (*_rps to *_dps).
  explicit Row(bool degrees = false) : degrees_(degrees) {}

  void field(std::string_view name, double v, describe::Unit unit);
  void field(std::string_view name, std::int64_t v, describe::Unit) {
    put(name, std::to_string(v));
  }
  void field(std::string_view name, std::uint64_t v, describe::Unit) {
    put(name, std::to_string(v));
  }
  void field(std::string_view name, std::uint32_t v, describe::Unit) {
    put(name, std::to_string(v));
  }
  void field(std::string_view name, bool v, describe::Unit) { put(name, v ? "true" : "false"); }
  void field(std::string_view name, const std::string& v, describe::Unit) {
    put(name, csv_quote(v));
  }
  template <describe::IdlEnum E>
  void field(std::string_view name, E v, describe::Unit) {
    put(name, describe::name_or_number(v));
  }
  template <typename S>
  void object(std::string_view name, const S& value) {
    const std::size_t size = prefix_.size();
    prefix_.append(name).append(".");
    describe::fields(value, *this);
    prefix_.resize(size);
  }
  template <typename T>
  void sequence(std::string_view name, const std::vector<T>& values, describe::Unit,
                std::size_t bound) {
    if constexpr (std::is_class_v<T>) {
      for (std::size_t i = 0; i < bound; ++i) {
        // Absent entries keep their columns, empty, so every row has the header's width.
        const std::size_t first = names_.size();
        object(std::string(name) + "[" + std::to_string(i) + "]",
               i < values.size() ? values[i] : T{});
        if (i >= values.size()) {
          for (std::size_t k = first; k < values_.size(); ++k) values_[k].clear();
        }
      }
    } else {
      put(std::string(name) + ".size", std::to_string(values.size()));
    }
  }

  // A column of its own (export's leading columns).
  void add(std::string_view name, std::uint64_t v) { put(name, std::to_string(v)); }
  void add(std::string_view name, double v) { field(name, v, describe::Unit::kNone); }
  void add(std::string_view name, const std::string& v) { put(name, csv_quote(v)); }

  const std::vector<std::string>& names() const { return names_; }
  const std::vector<std::string>& values() const { return values_; }

 private:
  void put(std::string_view name, std::string value) {
    names_.push_back(prefix_ + std::string(name));
    values_.push_back(std::move(value));
  }
  bool degrees_;
  std::string prefix_;
  std::vector<std::string> names_;
  std::vector<std::string> values_;
};

template <typename T>
void fields(const T& m, Row& r) {
  describe::fields(m, r);
}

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
