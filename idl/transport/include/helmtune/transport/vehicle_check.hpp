// The check every reader of a vehicle topic outside the agent uses (the station, helmtune-ctl):
// a sample is taken only from its own vehicle's writers, so another boat (with DDS Security:
// another boat's certificate) cannot speak for it.
#pragma once

#include <optional>
#include <string>

#include "helmtune/transport/reader.hpp"
#include "helmtune/transport/roles.hpp"

namespace helmtune::transport {

template <Message T>
SenderCheck<T> from_its_vehicle() {
  return [](const T& m, const std::optional<std::string>& writer_partition) {
    return vehicle_refusal(m.vehicle_id(), writer_partition);
  };
}

}  // namespace helmtune::transport
