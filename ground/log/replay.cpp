// Replay: every recorded message back on its topic, with the type's own QoS, on the
// recorded timing scaled by the rate.
#include <chrono>
#include <map>
#include <memory>
#include <ostream>
#include <thread>
#include <tuple>
#include <type_traits>

#include "fields.hpp"
#include "helmtune/transport/transport.hpp"
#include "log_core.hpp"

namespace helmtune::log {
namespace {

// One Writer<T> per message type, created on first use.
class Writers {
 public:
  explicit Writers(const transport::Node& node) : node_(node) {}

  // False when the bytes do not decode or DDS refused the sample.
  bool write(transport::MessageType type, const mcap::Message& m) {
    return with_type(type, [&]<typename T>() {
      if constexpr (std::is_same_v<T, msg::ExperimentData>) {
        return false;  // recorded only: never replayed (see replay())
      } else {
        T sample;
        if (!transport::from_cdr(m.data.data(), m.data.size(), sample)) return false;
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

 private:
  const transport::Node& node_;
  std::tuple<std::unique_ptr<transport::Writer<msg::Telemetry>>,
             std::unique_ptr<transport::Writer<msg::IdentificationStatus>>,
             std::unique_ptr<transport::Writer<msg::GainsProposal>>,
             std::unique_ptr<transport::Writer<msg::ActiveGains>>,
             std::unique_ptr<transport::Writer<msg::Command>>,
             std::unique_ptr<transport::Writer<msg::CommandAck>>,
             std::unique_ptr<transport::Writer<msg::AgentStatus>>,
             std::unique_ptr<transport::Writer<msg::Heartbeat>>,
             std::unique_ptr<transport::Writer<msg::AgentEvent>>,
             std::unique_ptr<transport::Writer<msg::AgentLimits>>>
      writers_;
};

bool stopped(const std::atomic<bool>* stop) { return stop != nullptr && stop->load(); }

}  // namespace

std::uint64_t replay(const std::filesystem::path& path, const ReplayOptions& options,
                     const std::atomic<bool>* stop, std::ostream& log) {
  if (!(options.rate > 0.0)) throw std::invalid_argument("--rate must be positive");
  mcap::Reader reader;
  reader.open(path);
  for (const mcap::Warning& w : reader.warnings()) log << "warning: " << w.text << "\n";
  std::map<std::uint16_t, transport::MessageType> types;
  for (const auto& [id, channel] : reader.channels()) {
    const auto type = channel_type(channel, reader.schemas());
    if (type == transport::MessageType::kExperimentData) {
      continue;  // the agent records it and does not publish it (idl/helmtune.idl)
    } else if (type) {
      types[id] = *type;
    } else {
      log << "warning: channel " << id << " (topic " << channel.topic
          << "): not a helmtune topic, not replayed\n";
    }
  }

  transport::NodeOptions node_options = options.network;
  node_options.domain_id = options.domain_id;
  node_options.name = "helmtune-log-replay";
  const transport::Node node(node_options);
  Writers writers(node);
  if (options.wait_readers_s > 0.0) {
    writers.slot<msg::Telemetry>() = std::make_unique<transport::Writer<msg::Telemetry>>(node);
    writers.slot<msg::Telemetry>()->wait_for_matched(
        1, std::chrono::milliseconds(static_cast<std::int64_t>(options.wait_readers_s * 1000)));
  }

  std::uint64_t written = 0;
  bool warned = false;
  do {
    using Clock = std::chrono::steady_clock;
    const Clock::time_point wall0 = Clock::now();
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
      const double offset_s =
          static_cast<double>(m->log_time - std::min(m->log_time, log0)) * 1e-9 / options.rate;
      const Clock::time_point due = wall0 + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(offset_s));
      while (Clock::now() < due) {
        if (stopped(stop)) return written;
        std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(100)));
      }
      if (writers.write(type->second, *m)) {
        ++written;
      } else if (!warned) {
        log << "warning: " << undecodable(reader.channels().at(m->channel_id), *m)
            << " (further failures not reported)\n";
        warned = true;
      }
    }
  } while (options.loop && !stopped(stop));
  return written;
}

}  // namespace helmtune::log
