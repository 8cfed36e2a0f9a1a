// Type-erased DataWriter / DataReader wrappers behind Writer<T> and Reader<T>, so that the
// public headers do not pull in Fast DDS. Not part of the API.
#pragma once

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <iterator>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "helmtune/transport/qos.hpp"
#include "helmtune/transport/topics.hpp"

namespace helmtune::transport::detail {

class NodeImpl;

class WriterCore {
 public:
  WriterCore(std::shared_ptr<NodeImpl> node, MessageType type, std::string topic, Qos qos);
  ~WriterCore();
  WriterCore(const WriterCore&) = delete;
  WriterCore& operator=(const WriterCore&) = delete;

  bool write(const void* sample);
  int matched() const;
  bool wait_for_matched(int count, std::chrono::milliseconds timeout) const;
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout);
  const std::string& topic() const;
  Qos qos() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A DDS instance: the hash of the sample's @key fields.
using InstanceKey = std::array<std::uint8_t, 16>;

struct SampleMeta {
  InstanceKey instance{};
  bool valid = true;          // false: no data, only the instance's state changed
  bool writers_gone = false;  // the instance has no live writer (or was disposed)
  // The partition its writer publishes in, when the reader asked for it; nullopt if the
  // writer is unknown (not discovered).
  std::optional<std::string> writer_partition;
  // Nanoseconds since the Unix epoch: the writer's clock when it wrote the sample (the RTPS
  // source timestamp) and this machine's when the sample arrived.
  std::uint64_t sent_ns = 0;
  std::uint64_t received_ns = 0;
};

// A sample with the times of its SampleMeta.
template <typename T>
struct Received {
  T sample;
  std::uint64_t sent_ns = 0;
  std::uint64_t received_ns = 0;
};

class ReaderCore {
 public:
  // Called on a DDS thread for each sample; when meta.valid, `sample` points to the message
  // type of `type` and may be moved from.
  using Sink = std::function<void(void* sample, const SampleMeta& meta)>;

  ReaderCore(std::shared_ptr<NodeImpl> node, MessageType type, std::string topic, Qos qos,
             Sink sink, bool with_writer_partition = false);
  ~ReaderCore();
  ReaderCore(const ReaderCore&) = delete;
  ReaderCore& operator=(const ReaderCore&) = delete;

  int matched() const;
  bool wait_for_matched(int count, std::chrono::milliseconds timeout) const;
  const std::string& topic() const;
  Qos qos() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Bounded FIFO between the DDS listener thread and the reader's owner. Critical sections are
// a push or a swap, so take() never waits on DDS.
template <typename T>
class SampleQueue {
 public:
  explicit SampleQueue(std::size_t capacity) : capacity_(capacity == 0 ? 1 : capacity) {}

  void push(T&& sample, std::uint64_t sent_ns = 0, std::uint64_t received_ns = 0) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (samples_.size() >= capacity_) {
        samples_.pop_front();
        ++dropped_;
      }
      samples_.push_back({std::move(sample), sent_ns, received_ns});
      ++received_;
    }
    available_.notify_all();
  }

  std::optional<T> pop() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (samples_.empty()) return std::nullopt;
    std::optional<T> sample(std::move(samples_.front().sample));
    samples_.pop_front();
    return sample;
  }

  std::vector<Received<T>> pop_all_received() {
    std::deque<Received<T>> taken;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      taken.swap(samples_);
    }
    return std::vector<Received<T>>(std::make_move_iterator(taken.begin()),
                                    std::make_move_iterator(taken.end()));
  }

  std::vector<T> pop_all() {
    std::vector<T> out;
    for (Received<T>& r : pop_all_received()) out.push_back(std::move(r.sample));
    return out;
  }

  bool wait(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return available_.wait_for(lock, timeout, [this] { return !samples_.empty(); });
  }

  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_.size();
  }
  std::uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }
  std::uint64_t received() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }

 private:
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable available_;
  std::deque<Received<T>> samples_;
  std::uint64_t dropped_ = 0;
  std::uint64_t received_ = 0;
};

// Per-instance bounded FIFOs between the DDS listener thread and the reader's owner, so that
// one instance (one sender) flooding the topic cannot push out another's samples. Each
// instance holds at most `per_instance` samples (a full one drops its oldest, counted for that
// instance); pops serve the instances with samples in turn. At most `max_instances` are
// tracked: a new instance replaces the least recently heard empty one, or, when all hold
// samples, its sample is dropped. An empty instance whose writers are gone is forgotten.
template <typename T>
class FairSampleQueue {
 public:
  struct Drops {
    T newest;                   // the last sample dropped (its key fields name the instance)
    std::uint64_t dropped = 0;  // samples of this instance dropped so far
  };

  FairSampleQueue(std::size_t per_instance, std::size_t max_instances)
      : per_instance_(per_instance == 0 ? 1 : per_instance),
        max_instances_(max_instances == 0 ? 1 : max_instances) {}

  void push(T&& sample, const SampleMeta& meta) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = instances_.find(meta.instance);
      if (!meta.valid) {
        if (meta.writers_gone && it != instances_.end() && it->second.samples.empty()) {
          forget(it);
        }
        return;
      }
      ++received_;
      if (it == instances_.end()) {
        if (instances_.size() >= max_instances_ && !evict_one_empty()) {
          ++dropped_;
          ++refused_;
          return;
        }
        it = instances_.emplace(meta.instance, Instance{}).first;
        it->second.heard = heard_.insert(heard_.end(), meta.instance);
      } else {
        heard_.splice(heard_.end(), heard_, it->second.heard);
      }
      Instance& instance = it->second;
      const bool was_empty = instance.samples.empty();  // else it is in ready_ already
      if (instance.samples.size() >= per_instance_) {
        if (!instance.drops) instance.drops.emplace();
        instance.drops->newest = std::move(instance.samples.front());
        ++instance.drops->dropped;
        instance.samples.pop_front();
        --pending_;
        ++dropped_;
      }
      if (was_empty) ready_.push_back(meta.instance);
      instance.samples.push_back(std::move(sample));
      ++pending_;
    }
    available_.notify_all();
  }

  std::optional<T> pop() {
    std::lock_guard<std::mutex> lock(mutex_);
    return pop_locked();
  }

  // Every unread sample, the instances in turn.
  std::vector<T> pop_all() {
    std::vector<T> taken;
    std::lock_guard<std::mutex> lock(mutex_);
    taken.reserve(pending_);
    while (std::optional<T> sample = pop_locked()) taken.push_back(std::move(*sample));
    return taken;
  }

  bool wait(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return available_.wait_for(lock, timeout, [this] { return pending_ > 0; });
  }

  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return pending_;
  }
  std::uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }
  std::uint64_t received() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }
  // Samples of instances that could not be tracked (every tracked instance held samples).
  std::uint64_t refused() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return refused_;
  }
  std::size_t instances() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return instances_.size();
  }
  // The tracked instances that dropped samples.
  std::vector<Drops> drops() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<Drops> out;
    for (const auto& [key, instance] : instances_) {
      if (instance.drops) out.push_back(*instance.drops);
    }
    return out;
  }

 private:
  struct Instance {
    std::deque<T> samples;
    std::optional<Drops> drops;
    std::list<InstanceKey>::iterator heard;  // position in heard_
  };
  using Map = std::map<InstanceKey, Instance>;

  std::optional<T> pop_locked() {
    if (ready_.empty()) return std::nullopt;
    const InstanceKey key = ready_.front();
    ready_.pop_front();
    Instance& instance = instances_.at(key);
    std::optional<T> sample(std::move(instance.samples.front()));
    instance.samples.pop_front();
    --pending_;
    if (!instance.samples.empty()) ready_.push_back(key);
    return sample;
  }

  bool evict_one_empty() {
    for (auto key = heard_.begin(); key != heard_.end(); ++key) {
      auto it = instances_.find(*key);
      if (it->second.samples.empty()) {
        forget(it);
        return true;
      }
    }
    return false;
  }

  void forget(typename Map::iterator it) {
    heard_.erase(it->second.heard);
    instances_.erase(it);
  }

  const std::size_t per_instance_;
  const std::size_t max_instances_;
  mutable std::mutex mutex_;
  std::condition_variable available_;
  Map instances_;
  std::list<InstanceKey> heard_;   // least recently heard first
  std::deque<InstanceKey> ready_;  // instances holding samples, in serving order
  std::size_t pending_ = 0;
  std::uint64_t dropped_ = 0;
  std::uint64_t received_ = 0;
  std::uint64_t refused_ = 0;
};

}  // namespace helmtune::transport::detail
