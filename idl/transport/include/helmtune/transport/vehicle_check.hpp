// The check every reader of a vehicle topic outside the agent uses (the station, helmtune-ctl):
// a sample is taken only from its own vehicle's writers, so another boat (with DDS Security:
// another boat's certificate) cannot speak for it.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "helmtune/transport/reader.hpp"
#include "helmtune/transport/roles.hpp"

namespace helmtune::transport {

template <Message T>
SenderCheck<T> from_its_vehicle() {
  return [](const T& m, const std::optional<std::string>& writer_partition) {
    return vehicle_refusal(m.vehicle_id(), writer_partition);
  };
}

// Adds what `reader` refused to `total`: the count, and (if it refused any) its topic and last
// reason as `total.last`, e.g. "helmtune/telemetry: 'boat1' published in partition
// 'vehicle/boat2'".
template <Message T>
void add_refusals(SenderRefusals& total, const Reader<T>& reader) {
  const SenderRefusals refused = reader.refusals();
  if (refused.count == 0) return;
  total.count += refused.count;
  total.last = std::string(MessageTraits<T>::kTopic) + ": " + refused.last;
}

}  // namespace helmtune::transport
