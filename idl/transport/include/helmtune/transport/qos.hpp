// QoS presets of the helmtune topics. The table and the reasons are in idl/helmtune.idl.
#pragma once

#include <string_view>

namespace helmtune::transport {

// Named presets; writer and reader of a topic must use the same one.
enum class Qos {
  Telemetry,       // best-effort, volatile, keep-last 4
  Identification,  // reliable, volatile, keep-last 10
  Latched,         // reliable, transient-local, keep-last 1 (late joiners get the last value)
  Command,         // reliable, volatile, keep-last 32 (commands and acks)
  Status,          // best-effort, volatile, keep-last 1
};

struct QosProfile {
  bool reliable = false;
  bool transient_local = false;
  int depth = 1;  // keep-last history depth, per instance (per vehicle_id)
};

// Distinct keyed instances (vehicle_ids) one writer or reader keeps at a time.
inline constexpr int kMaxInstances = 64;

// Heartbeat period of reliable writers: how soon a lost sample is repaired and a writer
// learns that its samples were acknowledged (Fast DDS default: 3 s).
inline constexpr int kHeartbeatPeriodMs = 200;

constexpr QosProfile qos_profile(Qos qos) {
  switch (qos) {
    case Qos::Telemetry:
      return {.reliable = false, .transient_local = false, .depth = 4};
    case Qos::Identification:
      return {.reliable = true, .transient_local = false, .depth = 10};
    case Qos::Latched:
      return {.reliable = true, .transient_local = true, .depth = 1};
    case Qos::Command:
      return {.reliable = true, .transient_local = false, .depth = 32};
    case Qos::Status:
      return {.reliable = false, .transient_local = false, .depth = 1};
  }
  return {};
}

constexpr std::string_view to_string(Qos qos) {
  switch (qos) {
    case Qos::Telemetry:
      return "Telemetry";
    case Qos::Identification:
      return "Identification";
    case Qos::Latched:
      return "Latched";
    case Qos::Command:
      return "Command";
    case Qos::Status:
      return "Status";
  }
  return "?";
}

}  // namespace helmtune::transport
