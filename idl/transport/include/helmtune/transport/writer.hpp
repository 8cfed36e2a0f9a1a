// Writer<T>: publishes one helmtune message type on one topic.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "helmtune/transport/detail/endpoint_core.hpp"
#include "helmtune/transport/node.hpp"
#include "helmtune/transport/qos.hpp"
#include "helmtune/transport/topics.hpp"

namespace helmtune::transport {

// Thread-safe. Movable; a moved-from Writer must not be used. Throws std::runtime_error if
// the topic or the DataWriter cannot be created.
template <Message T>
class Writer {
 public:
  // On the type's own topic and QoS preset (MessageTraits<T>).
  explicit Writer(const Node& node)
      : Writer(node, std::string(MessageTraits<T>::kTopic), MessageTraits<T>::kQos) {}
  Writer(const Node& node, std::string topic, Qos qos)
      : core_(std::make_unique<detail::WriterCore>(node.impl(), MessageTraits<T>::kType,
                                                   std::move(topic), qos)) {}

  // Publishes `sample` (its instance is sample.vehicle_id()). Returns false if DDS refused
  // it. Does not wait for readers; a best-effort sample with no matched reader is dropped.
  bool write(const T& sample) { return core_->write(&sample); }

  // Readers currently matched.
  int matched_readers() const { return core_->matched(); }
  // Waits until at least `readers` readers are matched; false on timeout.
  bool wait_for_matched(int readers, std::chrono::milliseconds timeout) const {
    return core_->wait_for_matched(readers, timeout);
  }
  // Reliable presets: waits until every matched reader acknowledged every sample written;
  // false on timeout. Use before exiting a program that just sent a command.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) {
    return core_->wait_for_acknowledgments(timeout);
  }

  const std::string& topic() const { return core_->topic(); }
  Qos qos() const { return core_->qos(); }

 private:
  std::unique_ptr<detail::WriterCore> core_;
};

}  // namespace helmtune::transport
