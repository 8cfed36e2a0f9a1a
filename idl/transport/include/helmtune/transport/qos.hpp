// QoS presets of the helmtune topics. The table and the reasons are in idl/helmtune.idl.
#pragma once

#include <string_view>

namespace helmtune::transport {

// Named presets; writer and reader of a topic must use the same one.
enum class Qos {
  Telemetry,       // best-effort, volatile, keep-last 4
  Identification,  // reliable, volatile, keep-last 10
  Latched,         // reliable, transient-local, keep-last 1 (late joiners get the last value)
  Command,         // reliable, volatile, keep-last 32 per sender (commands and acks)
  Status,          // best-effort, volatile, keep-last 1
  Heartbeat,       // best-effort, volatile, keep-last 1 per sender
  Event,           // reliable, volatile, keep-last 32
  Bulk,            // reliable, volatile, keep-last 1 (once-per-experiment data, recorded only)
};

struct QosProfile {
  bool reliable = false;
  bool transient_local = false;
  int depth = 1;  // keep-last history depth, per instance
  // Keyed on (vehicle_id, sender): instances come and go with senders (see below).
  bool per_sender = false;
};

// Distinct keyed instances (vehicle_ids) one writer or reader keeps at a time.
inline constexpr int kMaxInstances = 64;
// Per-sender topics. A reader keeps at most this many instances in DDS; beyond it DDS
// replaces an empty one (Reader and FairReader empty DDS's queue as samples arrive). A writer
// has no DDS limit (Fast DDS never frees a writer's instance by itself and would refuse new
// senders once full); it unregisters its least recently written instance beyond this many.
inline constexpr int kMaxSenderInstances = 256;

// Heartbeat period of reliable writers: how soon a lost sample is repaired and a writer
// learns that its samples were acknowledged (Fast DDS default: 3 s).
inline constexpr int kHeartbeatPeriodMs = 200;

constexpr QosProfile qos_profile(Qos qos) {
  switch (qos) {
    case Qos::Telemetry:
      return {.reliable = false, .transient_local = false, .depth = 4, .per_sender = false};
    case Qos::Identification:
      return {.reliable = true, .transient_local = false, .depth = 10, .per_sender = false};
    case Qos::Latched:
      return {.reliable = true, .transient_local = true, .depth = 1, .per_sender = false};
    case Qos::Command:
      return {.reliable = true, .transient_local = false, .depth = 32, .per_sender = true};
    case Qos::Status:
      return {.reliable = false, .transient_local = false, .depth = 1, .per_sender = false};
    case Qos::Heartbeat:
      return {.reliable = false, .transient_local = false, .depth = 1, .per_sender = true};
    case Qos::Event:
      return {.reliable = true, .transient_local = false, .depth = 32, .per_sender = false};
    case Qos::Bulk:
      return {.reliable = true, .transient_local = false, .depth = 1, .per_sender = false};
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
    case Qos::Heartbeat:
      return "Heartbeat";
    case Qos::Event:
      return "Event";
    case Qos::Bulk:
      return "Bulk";
  }
  return "?";
}

}  // namespace helmtune::transport
