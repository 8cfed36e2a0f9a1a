// Reader<T>: receives one helmtune message type from one topic.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "helmtune/transport/detail/endpoint_core.hpp"
#include "helmtune/transport/node.hpp"
#include "helmtune/transport/qos.hpp"
#include "helmtune/transport/topics.hpp"

namespace helmtune::transport {

// Samples are moved by a DDS thread into a bounded FIFO as they arrive (all instances, in
// arrival order); take() and take_all() only pop from it, so they never block on DDS and
// are safe to call from a control loop. When the FIFO holds `queue_capacity` samples the
// oldest is dropped and counted in dropped().
//
// Thread-safe. Movable; a moved-from Reader must not be used. Throws std::runtime_error if
// the topic or the DataReader cannot be created.
// Who may have sent a sample: called on the DDS thread with the sample and the partition its
// writer publishes in (nullopt: a writer discovery has not reported). Returns why the sample
// is refused, or an empty string to accept it. E.g. the agent's: a command's sender must be
// the station whose partition ("station/<name>", roles.hpp) it came from, which DDS
// Security's permissions grant to that station's certificate alone.
template <typename T>
using SenderCheck =
    std::function<std::string(const T& sample, const std::optional<std::string>& writer_partition)>;

// Samples a SenderCheck refused.
struct SenderRefusals {
  std::uint64_t count = 0;
  std::string last;  // the last reason
};

template <Message T>
class Reader {
 public:
  static constexpr std::size_t kDefaultQueueCapacity = 256;

  // On the type's own topic and QoS preset (MessageTraits<T>).
  explicit Reader(const Node& node)
      : Reader(node, std::string(MessageTraits<T>::kTopic), MessageTraits<T>::kQos) {}
  Reader(const Node& node, std::string topic, Qos qos,
         std::size_t queue_capacity = kDefaultQueueCapacity)
      : Reader(node, std::move(topic), qos, queue_capacity, SenderCheck<T>{}) {}
  // With a check of each sample's sender (SenderCheck, below); refused samples are not
  // queued and are counted in refusals().
  Reader(const Node& node, SenderCheck<T> check)
      : Reader(node, std::string(MessageTraits<T>::kTopic), MessageTraits<T>::kQos,
               kDefaultQueueCapacity, std::move(check)) {}
  Reader(const Node& node, std::string topic, Qos qos, std::size_t queue_capacity,
         SenderCheck<T> check)
      : queue_(std::make_shared<detail::SampleQueue<T>>(queue_capacity)),
        refusals_(std::make_shared<Refusals>()) {
    auto queue = queue_;  // the sink keeps the queue alive while DDS may still call it
    auto refusals = refusals_;
    const bool checked = static_cast<bool>(check);
    core_ = std::make_unique<detail::ReaderCore>(
        node.impl(), MessageTraits<T>::kType, std::move(topic), qos,
        [queue, refusals, check = std::move(check)](void* sample, const detail::SampleMeta& meta) {
          if (!meta.valid) return;
          if (check) {
            std::string why = check(*static_cast<const T*>(sample), meta.writer_partition);
            if (!why.empty()) {
              std::lock_guard<std::mutex> lock(refusals->mutex);
              ++refusals->counts.count;
              refusals->counts.last = std::move(why);
              return;
            }
          }
          queue->push(std::move(*static_cast<T*>(sample)), meta.sent_ns, meta.received_ns);
        },
        checked);
  }

  // Oldest unread sample, or nullopt. Never blocks.
  std::optional<T> take() { return queue_->pop(); }
  // Every unread sample, oldest first. Never blocks.
  std::vector<T> take_all() { return queue_->pop_all(); }
  // The same, each with when its writer wrote it and when it arrived here (Unix ns), for a
  // recording: the station logs a message at its arrival, not when it drained the queue.
  std::vector<detail::Received<T>> take_all_received() { return queue_->pop_all_received(); }
  // Waits until a sample is unread; false on timeout (for tests and command-line tools).
  bool wait_for_data(std::chrono::milliseconds timeout) { return queue_->wait(timeout); }

  std::size_t pending() const { return queue_->size(); }
  std::uint64_t received() const { return queue_->received(); }
  std::uint64_t dropped() const { return queue_->dropped(); }

  // Writers currently matched.
  int matched_writers() const { return core_->matched(); }
  // Waits until at least `writers` writers are matched; false on timeout.
  bool wait_for_matched(int writers, std::chrono::milliseconds timeout) const {
    return core_->wait_for_matched(writers, timeout);
  }

  const std::string& topic() const { return core_->topic(); }
  Qos qos() const { return core_->qos(); }
  SenderRefusals refusals() const {
    std::lock_guard<std::mutex> lock(refusals_->mutex);
    return refusals_->counts;
  }

 private:
  struct Refusals {
    std::mutex mutex;
    SenderRefusals counts;
  };

  std::shared_ptr<detail::SampleQueue<T>> queue_;
  std::shared_ptr<Refusals> refusals_;
  std::unique_ptr<detail::ReaderCore> core_;  // destroyed first: stops the sink
};

// Limits of a FairReader's queue.
struct FairQueueLimits {
  std::size_t per_instance = 16;   // samples held per instance (per key)
  std::size_t max_instances = 64;  // instances tracked at a time
};

// FairReader<T>: like Reader<T>, but the samples wait in one bounded FIFO per DDS instance
// (per key: for commands, per vehicle and sender), and take() serves the instances in turn,
// so that one flooding sender cannot push out another's samples. A full instance drops its
// own oldest sample; a sample of a new instance when every tracked instance holds samples is
// dropped too. Both are counted in dropped(); drops() names the instances that lost samples.
// An instance is forgotten once empty and its writers are gone, or when a new one needs its
// place. Thread-safe; movable.
template <Message T>
class FairReader {
 public:
  using Drops = typename detail::FairSampleQueue<T>::Drops;

  explicit FairReader(const Node& node, FairQueueLimits limits = {})
      : FairReader(node, std::string(MessageTraits<T>::kTopic), MessageTraits<T>::kQos, limits) {}
  FairReader(const Node& node, std::string topic, Qos qos, FairQueueLimits limits = {})
      : FairReader(node, std::move(topic), qos, limits, SenderCheck<T>{}) {}
  // With a check of each sample's sender (SenderCheck); refused samples are not queued and
  // are counted in refusals().
  FairReader(const Node& node, FairQueueLimits limits, SenderCheck<T> check)
      : FairReader(node, std::string(MessageTraits<T>::kTopic), MessageTraits<T>::kQos, limits,
                   std::move(check)) {}
  FairReader(const Node& node, std::string topic, Qos qos, FairQueueLimits limits,
             SenderCheck<T> check)
      : queue_(std::make_shared<detail::FairSampleQueue<T>>(limits.per_instance,
                                                            limits.max_instances)),
        refusals_(std::make_shared<Refusals>()) {
    auto queue = queue_;
    auto refusals = refusals_;
    const bool checked = static_cast<bool>(check);
    core_ = std::make_unique<detail::ReaderCore>(
        node.impl(), MessageTraits<T>::kType, std::move(topic), qos,
        [queue, refusals, check = std::move(check)](void* sample, const detail::SampleMeta& meta) {
          if (meta.valid && check) {
            std::string why = check(*static_cast<const T*>(sample), meta.writer_partition);
            if (!why.empty()) {
              std::lock_guard<std::mutex> lock(refusals->mutex);
              ++refusals->counts.count;
              refusals->counts.last = std::move(why);
              return;
            }
          }
          queue->push(meta.valid ? std::move(*static_cast<T*>(sample)) : T{}, meta);
        },
        checked);
  }

  // The next sample in turn, or nullopt. Never blocks.
  std::optional<T> take() { return queue_->pop(); }
  // Every unread sample, the instances in turn. Never blocks.
  std::vector<T> take_all() { return queue_->pop_all(); }
  // The same, each with when its writer wrote it and when it arrived here (Unix ns), for a
  // recording: the station logs a message at its arrival, not when it drained the queue.
  std::vector<detail::Received<T>> take_all_received() { return queue_->pop_all_received(); }
  bool wait_for_data(std::chrono::milliseconds timeout) { return queue_->wait(timeout); }

  std::size_t pending() const { return queue_->size(); }
  std::uint64_t received() const { return queue_->received(); }
  std::uint64_t dropped() const { return queue_->dropped(); }
  std::size_t instances() const { return queue_->instances(); }
  std::vector<Drops> drops() const { return queue_->drops(); }
  SenderRefusals refusals() const {
    std::lock_guard<std::mutex> lock(refusals_->mutex);
    return refusals_->counts;
  }

  int matched_writers() const { return core_->matched(); }
  bool wait_for_matched(int writers, std::chrono::milliseconds timeout) const {
    return core_->wait_for_matched(writers, timeout);
  }
  const std::string& topic() const { return core_->topic(); }
  Qos qos() const { return core_->qos(); }

 private:
  struct Refusals {
    std::mutex mutex;
    SenderRefusals counts;
  };

  std::shared_ptr<detail::FairSampleQueue<T>> queue_;
  std::shared_ptr<Refusals> refusals_;
  std::unique_ptr<detail::ReaderCore> core_;  // destroyed first: stops the sink
};

}  // namespace helmtune::transport
