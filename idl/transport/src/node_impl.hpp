// NodeImpl: the DomainParticipant, its Publisher and Subscriber, and the registered types and
// topics shared by the node's writers and readers. Private to helmtune_transport.
#pragma once

#include <map>
#include <mutex>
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

  int domain_id_ = 0;
  std::string name_;
  ParticipantSummary summary_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;

  std::mutex mutex_;
  std::map<MessageType, eprosima::fastdds::dds::TypeSupport> types_;
  std::map<std::string, TopicEntry> topics_;
};

}  // namespace helmtune::transport::detail
