// Roles: the partitions a program's node publishes and reads in, as the fleet's DDS Security
// permissions grant them (helmtune-certs, docs/security.md):
//
//   role      publishes                              in partition        reads
//   vehicle   telemetry, status, proposals, gains,   vehicle/<id>        commands, heartbeats
//             acks, events, limits, experiments                          in station/*
//   station   commands, heartbeats                   station/<name>      all, vehicle/* station/*
//   viewer    nothing                                -                   all, vehicle/* station/*
//   replay    the vehicle topics                     vehicle/replay-*    all, vehicle/* station/*
//
// Without security the same partitions are used, so that a program behaves the same either
// way; only the permissions are not enforced then.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "helmtune/transport/node.hpp"

namespace helmtune::transport {

namespace partition {
inline constexpr std::string_view kVehiclePrefix = "vehicle/";
inline constexpr std::string_view kStationPrefix = "station/";
inline constexpr std::string_view kAnyVehicle = "vehicle/*";
inline constexpr std::string_view kAnyStation = "station/*";
// The vehicle ids a replay republishes under start with this.
inline constexpr std::string_view kReplayIdPrefix = "replay-";

inline std::string vehicle(std::string_view vehicle_id) {
  return std::string(kVehiclePrefix) + std::string(vehicle_id);
}
inline std::string station(std::string_view name) {
  return std::string(kStationPrefix) + std::string(name);
}
// The station name of a writer's partition "station/<name>", or nullopt for any other.
inline std::optional<std::string> station_of(std::string_view writer_partition) {
  if (writer_partition.size() <= kStationPrefix.size() ||
      writer_partition.substr(0, kStationPrefix.size()) != kStationPrefix) {
    return std::nullopt;
  }
  return std::string(writer_partition.substr(kStationPrefix.size()));
}
}  // namespace partition

// A station's check of a vehicle topic's sample: its vehicle_id (the key) must be the
// vehicle whose partition ("vehicle/<id>") its writer publishes in, which DDS Security grants
// to that vehicle's certificate alone; so another boat cannot speak for this one. Returns why
// not, or an empty string.
inline std::string vehicle_refusal(const std::string& vehicle_id,
                                   const std::optional<std::string>& writer_partition) {
  if (!writer_partition) return "'" + vehicle_id + "' from a writer discovery has not reported";
  if (*writer_partition == partition::vehicle(vehicle_id)) return {};
  return "'" + vehicle_id + "' published in partition '" + *writer_partition + "'";
}

// An agent's node: publishes as `vehicle_id`, reads the stations.
inline void set_vehicle_role(NodeOptions& options, std::string_view vehicle_id) {
  options.publish_partition = partition::vehicle(vehicle_id);
  options.subscribe_partitions = {std::string(partition::kAnyStation)};
}
// A ground station's or helmtune-ctl's node: publishes as the station `sender`, reads all.
inline void set_station_role(NodeOptions& options, std::string_view sender) {
  options.publish_partition = partition::station(sender);
  options.subscribe_partitions = {std::string(partition::kAnyVehicle),
                                  std::string(partition::kAnyStation)};
}
// A node that only reads (a second screen, the desk).
inline void set_viewer_role(NodeOptions& options) {
  options.publish_partition.clear();
  options.subscribe_partitions = {std::string(partition::kAnyVehicle),
                                  std::string(partition::kAnyStation)};
}
// helmtune-log replay's node: republishes a recording as `replay_vehicle_id`.
inline void set_replay_role(NodeOptions& options, std::string_view replay_vehicle_id) {
  options.publish_partition = partition::vehicle(replay_vehicle_id);
  options.subscribe_partitions = {std::string(partition::kAnyVehicle),
                                  std::string(partition::kAnyStation)};
}

// Local nodes in a role, named after it (tests, benches, tools).
inline NodeOptions station_options(int domain_id, std::string_view sender) {
  NodeOptions options;
  options.domain_id = domain_id;
  options.name = std::string(sender);
  set_station_role(options, sender);
  return options;
}
inline NodeOptions vehicle_options(int domain_id, std::string_view vehicle_id) {
  NodeOptions options;
  options.domain_id = domain_id;
  options.name = std::string(vehicle_id);
  set_vehicle_role(options, vehicle_id);
  return options;
}

}  // namespace helmtune::transport
