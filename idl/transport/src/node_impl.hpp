// NodeImpl: the DomainParticipant, its Publisher and Subscriber, and the registered types and
// topics shared by the node's writers and readers. Private to helmtune_transport.
#pragma once

#include <array>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "helmtune/transport/node.hpp"
#include "helmtune/transport/topics.hpp"

namespace helmtune::transport::detail {

class NodeImpl {
 public:
  explicit NodeImpl(const NodeOptions& options);
  ~NodeImpl();
  NodeImpl(const NodeImpl&) = delete;
  NodeImpl& operator=(const NodeImpl&) = delete;

  int domain_id() const { return domain_id_; }
  const std::string& name() const { return name_; }
  const ParticipantSummary& summary() const { return summary_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  const std::string& publish_partition() const { return publish_partition_; }

  // The partition a writer publishes in, by its GUID (16 bytes, as in SampleInfo's
  // publication_handle): the node's own writers, and remote ones as discovery reports them.
  // A sample can arrive just before its writer's discovery is reported: an unknown writer is
  // waited for up to `wait_ms`. nullopt if it stays unknown.
  using Guid = std::array<std::uint8_t, 16>;
  std::optional<std::string> writer_partition(const Guid& writer, int wait_ms);
  void add_writer(const Guid& writer, std::string partition);
  void remove_writer(const Guid& writer);

  // The topic `name` carrying `type`, created (and the type registered) on first use.
  // Each acquire_topic must be paired with a release_topic. Throws std::runtime_error if the
  // topic exists with another type or cannot be created.
  eprosima::fastdds::dds::Topic* acquire_topic(const std::string& name, MessageType type);
  void release_topic(const std::string& name);

  // The registered type support of `type` (acquire_topic registers it).
  eprosima::fastdds::dds::TypeSupport type_support(MessageType type);

 private:
  struct TopicEntry {
    eprosima::fastdds::dds::Topic* topic = nullptr;
    MessageType type = MessageType::kTelemetry;
    int users = 0;
  };

  eprosima::fastdds::dds::TypeSupport register_type_locked(MessageType type);

  class DiscoveryListener;

  int domain_id_ = 0;
  std::string name_;
  std::string publish_partition_;
  std::unique_ptr<DiscoveryListener> listener_;
  std::mutex writers_mutex_;
  std::condition_variable writers_changed_;
  std::map<Guid, std::string> writer_partitions_;
  ParticipantSummary summary_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;

  std::mutex mutex_;
  std::map<MessageType, eprosima::fastdds::dds::TypeSupport> types_;
  std::map<std::string, TopicEntry> topics_;
};

// The 16 bytes of a GUID: prefix, then entity id (the layout of an InstanceHandle_t).
NodeImpl::Guid guid_of(const eprosima::fastrtps::rtps::GUID_t& guid);

}  // namespace helmtune::transport::detail
