// Topic names and the message types that travel on them.
#pragma once

#include <concepts>
#include <string_view>

#include "helmtune.h"  // generated from idl/helmtune.idl (namespace helmtune::msg)
#include "helmtune/transport/qos.hpp"

namespace helmtune::transport {

namespace topic {
inline constexpr std::string_view kTelemetry = "helmtune/telemetry";
inline constexpr std::string_view kIdentification = "helmtune/identification";
inline constexpr std::string_view kProposal = "helmtune/proposal";
inline constexpr std::string_view kActiveGains = "helmtune/active_gains";
inline constexpr std::string_view kCommand = "helmtune/command";
inline constexpr std::string_view kCommandAck = "helmtune/command_ack";
inline constexpr std::string_view kAgentStatus = "helmtune/agent_status";
inline constexpr std::string_view kHeartbeat = "helmtune/heartbeat";
inline constexpr std::string_view kEvent = "helmtune/event";
inline constexpr std::string_view kExperimentData = "helmtune/experiment_data";
inline constexpr std::string_view kAgentLimits = "helmtune/limits";
}  // namespace topic

// The message types the transport knows how to register with DDS.
enum class MessageType {
  kTelemetry,
  kIdentificationStatus,
  kGainsProposal,
  kActiveGains,
  kCommand,
  kCommandAck,
  kAgentStatus,
  kHeartbeat,
  kAgentEvent,
  kExperimentData,
  kAgentLimits,
};

// MessageTraits<T>: the type's id, its topic and its QoS preset (the defaults of Writer<T>
// and Reader<T>).
template <typename T>
struct MessageTraits;

template <>
struct MessageTraits<msg::Telemetry> {
  static constexpr MessageType kType = MessageType::kTelemetry;
  static constexpr std::string_view kTopic = topic::kTelemetry;
  static constexpr Qos kQos = Qos::Telemetry;
};

template <>
struct MessageTraits<msg::IdentificationStatus> {
  static constexpr MessageType kType = MessageType::kIdentificationStatus;
  static constexpr std::string_view kTopic = topic::kIdentification;
  static constexpr Qos kQos = Qos::Identification;
};

template <>
struct MessageTraits<msg::GainsProposal> {
  static constexpr MessageType kType = MessageType::kGainsProposal;
  static constexpr std::string_view kTopic = topic::kProposal;
  static constexpr Qos kQos = Qos::Latched;
};

template <>
struct MessageTraits<msg::ActiveGains> {
  static constexpr MessageType kType = MessageType::kActiveGains;
  static constexpr std::string_view kTopic = topic::kActiveGains;
  static constexpr Qos kQos = Qos::Latched;
};

template <>
struct MessageTraits<msg::Command> {
  static constexpr MessageType kType = MessageType::kCommand;
  static constexpr std::string_view kTopic = topic::kCommand;
  static constexpr Qos kQos = Qos::Command;
};

template <>
struct MessageTraits<msg::CommandAck> {
  static constexpr MessageType kType = MessageType::kCommandAck;
  static constexpr std::string_view kTopic = topic::kCommandAck;
  static constexpr Qos kQos = Qos::Command;
};

template <>
struct MessageTraits<msg::AgentStatus> {
  static constexpr MessageType kType = MessageType::kAgentStatus;
  static constexpr std::string_view kTopic = topic::kAgentStatus;
  static constexpr Qos kQos = Qos::Status;
};

template <>
struct MessageTraits<msg::Heartbeat> {
  static constexpr MessageType kType = MessageType::kHeartbeat;
  static constexpr std::string_view kTopic = topic::kHeartbeat;
  static constexpr Qos kQos = Qos::Heartbeat;
};

template <>
struct MessageTraits<msg::AgentEvent> {
  static constexpr MessageType kType = MessageType::kAgentEvent;
  static constexpr std::string_view kTopic = topic::kEvent;
  static constexpr Qos kQos = Qos::Event;
};

template <>
struct MessageTraits<msg::ExperimentData> {
  static constexpr MessageType kType = MessageType::kExperimentData;
  static constexpr std::string_view kTopic = topic::kExperimentData;
  static constexpr Qos kQos = Qos::Bulk;
};

template <>
struct MessageTraits<msg::AgentLimits> {
  static constexpr MessageType kType = MessageType::kAgentLimits;
  static constexpr std::string_view kTopic = topic::kAgentLimits;
  static constexpr Qos kQos = Qos::Latched;
};

template <typename T>
concept Message = requires {
  { MessageTraits<T>::kType } -> std::convertible_to<MessageType>;
};

// DDS type name, e.g. "helmtune::msg::Telemetry".
std::string_view type_name(MessageType type);

}  // namespace helmtune::transport
