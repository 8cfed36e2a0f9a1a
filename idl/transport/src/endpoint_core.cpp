#include "helmtune/transport/detail/endpoint_core.hpp"

#include <chrono>
#include <cstdint>
#include <cstring>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include "node_impl.hpp"

namespace helmtune::transport::detail {

namespace dds = eprosima::fastdds::dds;

namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::runtime_error("helmtune::transport: " + what);
}

// Reliability, durability, history and resource limits of a preset; the same for writers and
// readers so that every pair of one preset is compatible. Resource limits are not part of
// compatibility: per-sender writers have none (they unregister instances themselves).
template <typename EndpointQos>
void apply_profile(EndpointQos& qos, Qos preset, bool writer) {
  const QosProfile profile = qos_profile(preset);
  qos.reliability().kind =
      profile.reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind =
      profile.transient_local ? dds::TRANSIENT_LOCAL_DURABILITY_QOS : dds::VOLATILE_DURABILITY_QOS;
  qos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = profile.depth;
  const int instances = !profile.per_sender ? kMaxInstances : writer ? 0 : kMaxSenderInstances;
  qos.resource_limits().max_instances = instances;  // 0: unlimited
  qos.resource_limits().max_samples_per_instance = profile.depth;
  qos.resource_limits().max_samples = profile.depth * instances;
  qos.resource_limits().allocated_samples = profile.depth;
}

template <typename Count>
bool wait_until(std::chrono::milliseconds timeout, Count count, int wanted) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (count() < wanted) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// How long a sample from a writer not yet reported by discovery waits for it.
constexpr int kUnknownWriterWaitMs = 200;

std::string describe(const std::string& topic, Qos qos) {
  return "topic '" + topic + "' (QoS " + std::string(to_string(qos)) + ")";
}

}  // namespace

// ---------------------------------------------------------------------------------------
// WriterCore

struct WriterCore::Impl {
  std::shared_ptr<NodeImpl> node;
  std::string topic_name;
  Qos qos = Qos::Telemetry;
  dds::DataWriter* writer = nullptr;

  // Per-sender presets: the registered instances, least recently written first.
  std::mutex mutex;
  dds::TypeSupport type;
  void* key_holder = nullptr;
  std::list<dds::InstanceHandle_t> written;
  std::map<dds::InstanceHandle_t, std::list<dds::InstanceHandle_t>::iterator> where;

  bool write_recycling(void* sample);
};

// Writes and moves the instance to the back; beyond kMaxSenderInstances, unregisters the
// least recently written, whose samples went out long ago.
bool WriterCore::Impl::write_recycling(void* sample) {
  std::lock_guard<std::mutex> lock(mutex);
  const dds::InstanceHandle_t handle = writer->register_instance(sample);
  if (handle == dds::HANDLE_NIL) return writer->write(sample);
  if (writer->write(sample, handle) != ReturnCode_t::RETCODE_OK) return false;
  if (auto it = where.find(handle); it != where.end()) {
    written.splice(written.end(), written, it->second);
    return true;
  }
  where.emplace(handle, written.insert(written.end(), handle));
  while (written.size() > static_cast<std::size_t>(kMaxSenderInstances)) {
    dds::InstanceHandle_t oldest = written.front();
    if (writer->get_key_value(key_holder, oldest) == ReturnCode_t::RETCODE_OK) {
      writer->unregister_instance(key_holder, oldest);
    }
    where.erase(oldest);
    written.pop_front();
  }
  return true;
}

WriterCore::WriterCore(std::shared_ptr<NodeImpl> node, MessageType type, std::string topic, Qos qos)
    : impl_(std::make_unique<Impl>()) {
  impl_->node = std::move(node);
  impl_->topic_name = std::move(topic);
  impl_->qos = qos;
  dds::Topic* dds_topic = impl_->node->acquire_topic(impl_->topic_name, type);

  dds::DataWriterQos writer_qos = dds::DATAWRITER_QOS_DEFAULT;
  apply_profile(writer_qos, qos, true);
  if (qos_profile(qos).reliable) {
    // Fast DDS's default 3 s would make a lost command (or the acknowledgment a closing
    // client waits for) take seconds; heartbeats go out only while samples are unacknowledged.
    writer_qos.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(
        0, static_cast<std::uint32_t>(kHeartbeatPeriodMs) * 1000000U);
  }
  impl_->writer = impl_->node->publisher()->create_datawriter(dds_topic, writer_qos);
  if (impl_->writer == nullptr) {
    impl_->node->release_topic(impl_->topic_name);
    fail("cannot create DataWriter on " + describe(impl_->topic_name, qos));
  }
  impl_->node->add_writer(guid_of(impl_->writer->guid()), impl_->node->publish_partition());
  if (qos_profile(qos).per_sender) {
    impl_->type = impl_->node->type_support(type);
    impl_->key_holder = impl_->type.create_data();
  }
}

WriterCore::~WriterCore() {
  impl_->node->remove_writer(guid_of(impl_->writer->guid()));
  impl_->node->publisher()->delete_datawriter(impl_->writer);
  if (impl_->key_holder != nullptr) impl_->type.delete_data(impl_->key_holder);
  impl_->node->release_topic(impl_->topic_name);
}

bool WriterCore::write(const void* sample) {
  // DataWriter::write takes a non-const pointer but only serializes the sample.
  if (impl_->key_holder != nullptr) return impl_->write_recycling(const_cast<void*>(sample));
  return impl_->writer->write(const_cast<void*>(sample));
}

int WriterCore::matched() const {
  dds::PublicationMatchedStatus status;
  impl_->writer->get_publication_matched_status(status);
  return status.current_count;
}

bool WriterCore::wait_for_matched(int count, std::chrono::milliseconds timeout) const {
  return wait_until(
      timeout, [this] { return matched(); }, count);
}

bool WriterCore::wait_for_acknowledgments(std::chrono::milliseconds timeout) {
  const auto ms = timeout.count() < 0 ? 0 : timeout.count();
  const eprosima::fastrtps::Duration_t max_wait(static_cast<std::int32_t>(ms / 1000),
                                                static_cast<std::uint32_t>(ms % 1000) * 1000000U);
  return impl_->writer->wait_for_acknowledgments(max_wait) == ReturnCode_t::RETCODE_OK;
}

const std::string& WriterCore::topic() const { return impl_->topic_name; }
Qos WriterCore::qos() const { return impl_->qos; }

// ---------------------------------------------------------------------------------------
// ReaderCore

namespace {

// An RTPS time (seconds and fraction since the Unix epoch) in ns; 0 for an unset one.
std::uint64_t unix_ns(const eprosima::fastrtps::rtps::Time_t& t) {
  const std::int64_t ns = t.to_ns();
  return ns > 0 ? static_cast<std::uint64_t>(ns) : 0;
}

std::uint64_t unix_now_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

// Moves every valid sample out of the DataReader into the sink as it arrives.
class DrainingListener final : public dds::DataReaderListener {
 public:
  DrainingListener(dds::TypeSupport type, ReaderCore::Sink sink, NodeImpl* partitions)
      : type_(std::move(type)),
        sink_(std::move(sink)),
        scratch_(type_.create_data()),
        partitions_(partitions) {}
  ~DrainingListener() override { type_.delete_data(scratch_); }
  DrainingListener(const DrainingListener&) = delete;
  DrainingListener& operator=(const DrainingListener&) = delete;

  void on_data_available(dds::DataReader* reader) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;
    dds::SampleInfo info;
    SampleMeta meta;
    while (reader->take_next_sample(scratch_, &info) == ReturnCode_t::RETCODE_OK) {
      const std::uint8_t* key = info.instance_handle.value;
      std::memcpy(meta.instance.data(), key, meta.instance.size());
      meta.valid = info.valid_data;
      meta.writers_gone = info.instance_state != dds::ALIVE_INSTANCE_STATE;
      meta.sent_ns = unix_ns(info.source_timestamp);
      meta.received_ns = unix_ns(info.reception_timestamp);
      if (meta.received_ns == 0) meta.received_ns = unix_now_ns();
      if (partitions_ != nullptr && info.valid_data) {
        NodeImpl::Guid writer{};
        std::memcpy(writer.data(), info.publication_handle.value, writer.size());
        meta.writer_partition = partitions_->writer_partition(writer, kUnknownWriterWaitMs);
      }
      sink_(scratch_, meta);
    }
  }

  // After close() returns no callback touches the sink.
  void close() {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }

 private:
  dds::TypeSupport type_;
  ReaderCore::Sink sink_;
  void* scratch_;
  NodeImpl* partitions_;  // non-null: look up each sample's writer partition
  std::mutex mutex_;
  bool closed_ = false;
};

}  // namespace

struct ReaderCore::Impl {
  std::shared_ptr<NodeImpl> node;
  std::string topic_name;
  Qos qos = Qos::Telemetry;
  std::unique_ptr<DrainingListener> listener;
  dds::DataReader* reader = nullptr;
};

ReaderCore::ReaderCore(std::shared_ptr<NodeImpl> node, MessageType type, std::string topic, Qos qos,
                       Sink sink, bool with_writer_partition)
    : impl_(std::make_unique<Impl>()) {
  impl_->node = std::move(node);
  impl_->topic_name = std::move(topic);
  impl_->qos = qos;
  impl_->listener =
      std::make_unique<DrainingListener>(impl_->node->type_support(type), std::move(sink),
                                         with_writer_partition ? impl_->node.get() : nullptr);
  dds::Topic* dds_topic = impl_->node->acquire_topic(impl_->topic_name, type);

  dds::DataReaderQos reader_qos = dds::DATAREADER_QOS_DEFAULT;
  apply_profile(reader_qos, qos, false);
  impl_->reader = impl_->node->subscriber()->create_datareader(
      dds_topic, reader_qos, impl_->listener.get(), dds::StatusMask::data_available());
  if (impl_->reader == nullptr) {
    impl_->node->release_topic(impl_->topic_name);
    fail("cannot create DataReader on " + describe(impl_->topic_name, qos));
  }
}

ReaderCore::~ReaderCore() {
  impl_->reader->set_listener(nullptr);
  impl_->listener->close();
  impl_->node->subscriber()->delete_datareader(impl_->reader);
  impl_->node->release_topic(impl_->topic_name);
}

int ReaderCore::matched() const {
  dds::SubscriptionMatchedStatus status;
  impl_->reader->get_subscription_matched_status(status);
  return status.current_count;
}

bool ReaderCore::wait_for_matched(int count, std::chrono::milliseconds timeout) const {
  return wait_until(
      timeout, [this] { return matched(); }, count);
}

const std::string& ReaderCore::topic() const { return impl_->topic_name; }
Qos ReaderCore::qos() const { return impl_->qos; }

}  // namespace helmtune::transport::detail
