// Replay: every recorded vehicle message back on its topic, with the type's own QoS, on the
// recorded timing scaled by the rate, under a replay vehicle id; never a command.
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <type_traits>
#include <utility>

#include "fields.hpp"
#include "helmtune/transport/transport.hpp"
#include "log_core.hpp"

namespace helmtune::log {
namespace {

// How long a replay under the recorded vehicle id listens for that vehicle first.
constexpr std::chrono::milliseconds kLiveProbe{3000};

// The station topics: a replay never sends them, so that nothing it republishes can command a
// live agent (helmtune/transport/roles.hpp).
bool station_topic(transport::MessageType type) {
  return type == transport::MessageType::kCommand || type == transport::MessageType::kHeartbeat;
}

// One vehicle of the recording, republished: its own node (the partition of its vehicle id)
// and one Writer<T> per message type, created on first use.
class VehicleOut {
 public:
  VehicleOut(const transport::NodeOptions& options, std::string vehicle_id)
      : vehicle_id_(std::move(vehicle_id)), node_(options) {}

  // False when the bytes do not decode or DDS refused the sample.
  bool write(transport::MessageType type, const mcap::Message& m) {
    return with_type(type, [&]<typename T>() {
      if constexpr (std::is_same_v<T, msg::ExperimentData> || std::is_same_v<T, msg::Command> ||
                    std::is_same_v<T, msg::Heartbeat>) {
        return false;  // never replayed (see replay())
      } else {
        T sample;
        if (!transport::from_cdr(m.data.data(), m.data.size(), sample)) return false;
        sample.vehicle_id(vehicle_id_);
        auto& writer = slot<T>();
        if (!writer) writer = std::make_unique<transport::Writer<T>>(node_);
        return writer->write(sample);
      }
    });
  }

  template <typename T>
  std::unique_ptr<transport::Writer<T>>& slot() {
    return std::get<std::unique_ptr<transport::Writer<T>>>(writers_);
  }
  const transport::Node& node() const { return node_; }

 private:
  std::string vehicle_id_;
  transport::Node node_;
  std::tuple<std::unique_ptr<transport::Writer<msg::Telemetry>>,
             std::unique_ptr<transport::Writer<msg::IdentificationStatus>>,
             std::unique_ptr<transport::Writer<msg::GainsProposal>>,
             std::unique_ptr<transport::Writer<msg::ActiveGains>>,
             std::unique_ptr<transport::Writer<msg::CommandAck>>,
             std::unique_ptr<transport::Writer<msg::AgentStatus>>,
             std::unique_ptr<transport::Writer<msg::AgentEvent>>,
             std::unique_ptr<transport::Writer<msg::AgentLimits>>>
      writers_;
};

bool stopped(const std::atomic<bool>* stop) { return stop != nullptr && stop->load(); }

// The recorded vehicle id of a message of a vehicle topic; nullopt if it does not decode.
std::optional<std::string> vehicle_of(transport::MessageType type, const mcap::Message& m) {
  std::optional<std::string> id;
  with_type(type, [&]<typename T>() {
    T sample;
    if (transport::from_cdr(m.data.data(), m.data.size(), sample)) id = sample.vehicle_id();
    return true;
  });
  return id;
}

// Throws if `vehicle_id` is heard on the domain (its status or telemetry) within kLiveProbe.
void refuse_if_live(const transport::Node& node, const std::string& vehicle_id) {
  transport::Reader<msg::AgentStatus> status(node);
  transport::Reader<msg::Telemetry> telemetry(node);
  const auto deadline = std::chrono::steady_clock::now() + kLiveProbe;
  auto refuse = [&] {
    throw std::runtime_error("vehicle '" + vehicle_id + "' is live on DDS domain " +
                             std::to_string(node.domain_id()) +
                             ": its recording is not republished under its own id while it "
                             "runs (replay without --as-recorded)");
  };
  while (std::chrono::steady_clock::now() < deadline) {
    for (const auto& m : status.take_all()) {
      if (m.vehicle_id() == vehicle_id) refuse();
    }
    for (const auto& m : telemetry.take_all()) {
      if (m.vehicle_id() == vehicle_id) refuse();
    }
    status.wait_for_data(std::chrono::milliseconds(100));
  }
}

}  // namespace

std::string replay_vehicle_id(const std::string& recorded_id) {
  if (recorded_id.rfind(transport::partition::kReplayIdPrefix, 0) == 0) return recorded_id;
  return std::string(transport::partition::kReplayIdPrefix) + recorded_id;
}

std::uint64_t replay(const std::filesystem::path& path, const ReplayOptions& options,
                     const std::atomic<bool>* stop, std::ostream& log) {
  if (!(options.rate > 0.0)) throw std::invalid_argument("--rate must be positive");
  mcap::Reader reader;
  reader.open(path);
  for (const mcap::Warning& w : reader.warnings()) log << "warning: " << w.text << "\n";
  std::map<std::uint16_t, transport::MessageType> types;
  std::uint64_t station_channels = 0;
  for (const auto& [id, channel] : reader.channels()) {
    const auto type = channel_type(channel, reader.schemas());
    if (type == transport::MessageType::kExperimentData) {
      continue;  // the agent records it and does not publish it (idl/helmtune.idl)
    } else if (type && station_topic(*type)) {
      ++station_channels;
    } else if (type) {
      types[id] = *type;
    } else {
      log << "warning: channel " << id << " (topic " << channel.topic
          << "): not a helmtune topic, not replayed\n";
    }
  }
  if (station_channels > 0) {
    log << "commands and heartbeats are not republished: a replay never commands\n";
  }

  // One node per recorded vehicle, created at its first message.
  std::map<std::string, std::unique_ptr<VehicleOut>> vehicles;
  using Clock = std::chrono::steady_clock;
  Clock::duration waited{};  // the timeline is shifted by the waits for readers
  auto vehicle_out = [&](const std::string& recorded_id) -> VehicleOut& {
    auto it = vehicles.find(recorded_id);
    if (it != vehicles.end()) return *it->second;
    const std::string id = options.as_recorded ? recorded_id : replay_vehicle_id(recorded_id);
    transport::NodeOptions node_options = options.network;
    node_options.domain_id = options.domain_id;
    node_options.name = "helmtune-log-replay/" + id;
    transport::set_replay_role(node_options, id);
    const Clock::time_point t0 = Clock::now();
    auto out = std::make_unique<VehicleOut>(node_options, id);
    if (options.as_recorded) refuse_if_live(out->node(), recorded_id);
    log << "vehicle '" << recorded_id << "' republished as '" << id << "'\n";
    if (options.wait_readers_s > 0.0) {
      out->slot<msg::Telemetry>() =
          std::make_unique<transport::Writer<msg::Telemetry>>(out->node());
      out->slot<msg::Telemetry>()->wait_for_matched(
          1, std::chrono::milliseconds(static_cast<std::int64_t>(options.wait_readers_s * 1000)));
    }
    waited += Clock::now() - t0;
    return *vehicles.emplace(recorded_id, std::move(out)).first->second;
  };

  std::uint64_t written = 0;
  bool warned = false;
  auto warn = [&](const std::string& text) {
    if (warned) return;
    log << "warning: " << text << " (further failures not reported)\n";
    warned = true;
  };
  do {
    const Clock::time_point wall0 = Clock::now();
    waited = {};
    bool first = true;
    std::uint64_t log0 = 0;
    mcap::MessageCursor cursor = reader.messages();
    while (auto m = cursor.next()) {
      if (stopped(stop)) return written;
      const auto type = types.find(m->channel_id);
      if (type == types.end()) continue;
      if (first) {
        log0 = m->log_time;
        first = false;
      }
      const std::optional<std::string> recorded_id = vehicle_of(type->second, *m);
      if (!recorded_id || recorded_id->empty()) {
        warn(undecodable(reader.channels().at(m->channel_id), *m));
        continue;
      }
      VehicleOut& out = vehicle_out(*recorded_id);
      const double offset_s =
          static_cast<double>(m->log_time - std::min(m->log_time, log0)) * 1e-9 / options.rate;
      const Clock::time_point due =
          wall0 + waited +
          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(offset_s));
      while (Clock::now() < due) {
        if (stopped(stop)) return written;
        std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(100)));
      }
      if (out.write(type->second, *m)) {
        ++written;
      } else {
        warn(undecodable(reader.channels().at(m->channel_id), *m));
      }
    }
  } while (options.loop && !stopped(stop));
  return written;
}

}  // namespace helmtune::log
