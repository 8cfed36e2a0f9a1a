#include "helmtune/transport/cdr.hpp"

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "helmtunePubSubTypes.h"

namespace helmtune::transport {
namespace {

template <class T>
struct PubSubOf;
template <>
struct PubSubOf<msg::Telemetry> {
  using Type = msg::TelemetryPubSubType;
};
template <>
struct PubSubOf<msg::IdentificationStatus> {
  using Type = msg::IdentificationStatusPubSubType;
};
template <>
struct PubSubOf<msg::GainsProposal> {
  using Type = msg::GainsProposalPubSubType;
};
template <>
struct PubSubOf<msg::ActiveGains> {
  using Type = msg::ActiveGainsPubSubType;
};
template <>
struct PubSubOf<msg::Command> {
  using Type = msg::CommandPubSubType;
};
template <>
struct PubSubOf<msg::CommandAck> {
  using Type = msg::CommandAckPubSubType;
};
template <>
struct PubSubOf<msg::AgentStatus> {
  using Type = msg::AgentStatusPubSubType;
};

template <>
struct PubSubOf<msg::Heartbeat> {
  using Type = msg::HeartbeatPubSubType;
};
template <>
struct PubSubOf<msg::AgentEvent> {
  using Type = msg::AgentEventPubSubType;
};
template <>
struct PubSubOf<msg::ExperimentData> {
  using Type = msg::ExperimentDataPubSubType;
};
template <>
struct PubSubOf<msg::AgentLimits> {
  using Type = msg::AgentLimitsPubSubType;
};

}  // namespace

template <Message T>
std::vector<std::uint8_t> to_cdr(const T& message) {
  typename PubSubOf<T>::Type type;
  // The generated API takes non-const pointers but does not modify the message.
  T& m = const_cast<T&>(message);
  const std::uint32_t size = type.getSerializedSizeProvider(&m)();
  eprosima::fastrtps::rtps::SerializedPayload_t payload(size);
  if (!type.serialize(&m, &payload)) {
    throw std::runtime_error("cannot serialize a " + std::string(type.getName()));
  }
  return {payload.data, payload.data + payload.length};
}

template <Message T>
bool from_cdr(const std::uint8_t* data, std::size_t size, T& out) {
  if (data == nullptr || size < 4 || size > std::numeric_limits<std::uint32_t>::max()) {
    return false;
  }
  typename PubSubOf<T>::Type type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  try {
    return type.deserialize(&payload, &out);
  } catch (const std::exception&) {
    return false;  // Fast CDR throws on a buffer that ends too early
  }
}

#define HELMTUNE_CDR_INSTANTIATE(T)                       \
  template std::vector<std::uint8_t> to_cdr<T>(const T&); \
  template bool from_cdr<T>(const std::uint8_t*, std::size_t, T&);
HELMTUNE_CDR_INSTANTIATE(msg::Telemetry)
HELMTUNE_CDR_INSTANTIATE(msg::IdentificationStatus)
HELMTUNE_CDR_INSTANTIATE(msg::GainsProposal)
HELMTUNE_CDR_INSTANTIATE(msg::ActiveGains)
HELMTUNE_CDR_INSTANTIATE(msg::Command)
HELMTUNE_CDR_INSTANTIATE(msg::CommandAck)
HELMTUNE_CDR_INSTANTIATE(msg::AgentStatus)
HELMTUNE_CDR_INSTANTIATE(msg::Heartbeat)
HELMTUNE_CDR_INSTANTIATE(msg::AgentEvent)
HELMTUNE_CDR_INSTANTIATE(msg::ExperimentData)
HELMTUNE_CDR_INSTANTIATE(msg::AgentLimits)
#undef HELMTUNE_CDR_INSTANTIATE

}  // namespace helmtune::transport
