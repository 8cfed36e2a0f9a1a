// Type-erased DataWriter / DataReader wrappers behind Writer<T> and Reader<T>, so that the
// public headers do not pull in Fast DDS. Not part of the API.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <iterator>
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

class ReaderCore {
 public:
  // Called on a DDS thread for each valid sample; `sample` points to the message type of
  // `type` and may be moved from.
  using Sink = std::function<void(void* sample)>;

  ReaderCore(std::shared_ptr<NodeImpl> node, MessageType type, std::string topic, Qos qos,
             Sink sink);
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

  void push(T&& sample) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (samples_.size() >= capacity_) {
        samples_.pop_front();
        ++dropped_;
      }
      samples_.push_back(std::move(sample));
      ++received_;
    }
    available_.notify_all();
  }

  std::optional<T> pop() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (samples_.empty()) return std::nullopt;
    std::optional<T> sample(std::move(samples_.front()));
    samples_.pop_front();
    return sample;
  }

  std::vector<T> pop_all() {
    std::deque<T> taken;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      taken.swap(samples_);
    }
    return std::vector<T>(std::make_move_iterator(taken.begin()),
                          std::make_move_iterator(taken.end()));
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
  std::deque<T> samples_;
  std::uint64_t dropped_ = 0;
  std::uint64_t received_ = 0;
};

}  // namespace helmtune::transport::detail
