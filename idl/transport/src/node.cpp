#include "helmtune/transport/node.hpp"

#include <charconv>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "helmtunePubSubTypes.h"
#include "helmtuneTypeObject.h"
#include "node_impl.hpp"

#if defined(__SANITIZE_ADDRESS__)
// Debian's libfastrtps 2.9.1 frees a reader's statistics member (a 64-byte
// StatisticsReaderImpl) with the size of a 56-byte type whenever a participant is deleted,
// which AddressSanitizer reports as new-delete-type-mismatch and aborts on. That one check is
// off by default in every program that links the transport; all other ASan checks stay on,
// and ASAN_OPTIONS=new_delete_type_mismatch=1 turns it back on.
extern "C" [[gnu::used]] const char* __asan_default_options() {
  return "new_delete_type_mismatch=0";
}
#endif

namespace helmtune::transport {

namespace dds = eprosima::fastdds::dds;

namespace {

constexpr std::string_view kDefaultName = "helmtune";

[[noreturn]] void fail(const std::string& what) {
  throw std::runtime_error("helmtune::transport: " + what);
}

// Shared memory plus UDPv4 restricted to the loopback interface. Discovery keeps the default
// multicast locators: shared memory carries them between the processes of this machine
// (UDP multicast only ever leaves on 127.0.0.1), so any number of participants find each
// other and nothing is sent on another interface.
void configure_local_transport(dds::DomainParticipantQos& qos) {
  namespace rtps = eprosima::fastdds::rtps;
  auto& transport = qos.transport();
  transport.use_builtin_transports = false;
  transport.user_transports.clear();
  transport.user_transports.push_back(std::make_shared<rtps::SharedMemTransportDescriptor>());
  auto udp = std::make_shared<rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList = {"127.0.0.1"};
  transport.user_transports.push_back(udp);
}

}  // namespace

int default_domain_id() {
  const char* value = std::getenv("HELMTUNE_DOMAIN_ID");
  if (value == nullptr || *value == '\0') return 0;
  const std::string_view text(value);
  int id = -1;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), id);
  if (error != std::errc() || end != text.data() + text.size() || id < 0 || id > kMaxDomainId) {
    fail("HELMTUNE_DOMAIN_ID='" + std::string(text) + "' is not a domain id in [0, " +
         std::to_string(kMaxDomainId) + "]");
  }
  return id;
}

std::string_view type_name(MessageType type) {
  switch (type) {
    case MessageType::kTelemetry:
      return "helmtune::msg::Telemetry";
    case MessageType::kIdentificationStatus:
      return "helmtune::msg::IdentificationStatus";
    case MessageType::kGainsProposal:
      return "helmtune::msg::GainsProposal";
    case MessageType::kActiveGains:
      return "helmtune::msg::ActiveGains";
    case MessageType::kCommand:
      return "helmtune::msg::Command";
    case MessageType::kCommandAck:
      return "helmtune::msg::CommandAck";
    case MessageType::kAgentStatus:
      return "helmtune::msg::AgentStatus";
    case MessageType::kHeartbeat:
      return "helmtune::msg::Heartbeat";
    case MessageType::kAgentEvent:
      return "helmtune::msg::AgentEvent";
    case MessageType::kExperimentData:
      return "helmtune::msg::ExperimentData";
    case MessageType::kAgentLimits:
      return "helmtune::msg::AgentLimits";
  }
  return "?";
}

Node::Node(NodeOptions options) : impl_(std::make_shared<detail::NodeImpl>(options)) {}

namespace {
NodeOptions options_for(int domain_id, std::string name) {
  NodeOptions options;
  options.domain_id = domain_id;
  options.name = std::move(name);
  return options;
}
}  // namespace

Node::Node(int domain_id, std::string name) : Node(options_for(domain_id, std::move(name))) {}

Node::~Node() = default;
Node::Node(Node&&) noexcept = default;
Node& Node::operator=(Node&&) noexcept = default;

int Node::domain_id() const { return impl_->domain_id(); }
const std::string& Node::name() const { return impl_->name(); }

namespace detail {

NodeImpl::NodeImpl(const NodeOptions& options)
    : domain_id_(options.domain_id < 0 ? default_domain_id() : options.domain_id),
      name_(options.name.empty() ? std::string(kDefaultName) : options.name) {
  if (domain_id_ > kMaxDomainId) {
    fail("domain id " + std::to_string(domain_id_) + " is out of range [0, " +
         std::to_string(kMaxDomainId) + "]");
  }
  auto* factory = dds::DomainParticipantFactory::get_instance();

  dds::DomainParticipantQos qos = dds::PARTICIPANT_QOS_DEFAULT;
  if (!options.profiles_file.empty()) {
    std::error_code error;
    if (!std::filesystem::is_regular_file(options.profiles_file, error)) {
      fail("Fast DDS profiles file '" + options.profiles_file + "' not found");
    }
    if (factory->load_XML_profiles_file(options.profiles_file) != ReturnCode_t::RETCODE_OK) {
      fail("cannot load Fast DDS profiles file '" + options.profiles_file + "'");
    }
    if (factory->get_participant_qos_from_profile(options.profile, qos) !=
        ReturnCode_t::RETCODE_OK) {
      fail("no participant profile '" + options.profile + "' in '" + options.profiles_file + "'");
    }
  } else if (options.transport == Transport::Local) {
    configure_local_transport(qos);
  }
  qos.name(name_);

  // Register the type objects before any participant exists: the generated types do it
  // lazily otherwise, racing Fast DDS's discovery threads that read the registry.
  registerhelmtuneTypes();
  participant_ = factory->create_participant(static_cast<dds::DomainId_t>(domain_id_), qos);
  if (participant_ == nullptr) {
    fail("cannot create DomainParticipant '" + name_ + "' on domain " + std::to_string(domain_id_));
  }
  publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    fail(std::string("cannot create ") + (publisher_ == nullptr ? "Publisher" : "Subscriber") +
         " of participant '" + name_ + "'");
  }
}

NodeImpl::~NodeImpl() {
  // Writers and readers hold this NodeImpl, so by now only the topics of any failed
  // constructions and the publisher/subscriber remain.
  participant_->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

dds::TypeSupport NodeImpl::register_type_locked(MessageType type) {
  if (auto it = types_.find(type); it != types_.end()) return it->second;
  dds::TypeSupport support;
  switch (type) {
    case MessageType::kTelemetry:
      support.reset(new msg::TelemetryPubSubType());
      break;
    case MessageType::kIdentificationStatus:
      support.reset(new msg::IdentificationStatusPubSubType());
      break;
    case MessageType::kGainsProposal:
      support.reset(new msg::GainsProposalPubSubType());
      break;
    case MessageType::kActiveGains:
      support.reset(new msg::ActiveGainsPubSubType());
      break;
    case MessageType::kCommand:
      support.reset(new msg::CommandPubSubType());
      break;
    case MessageType::kCommandAck:
      support.reset(new msg::CommandAckPubSubType());
      break;
    case MessageType::kAgentStatus:
      support.reset(new msg::AgentStatusPubSubType());
      break;
    case MessageType::kHeartbeat:
      support.reset(new msg::HeartbeatPubSubType());
      break;
    case MessageType::kAgentEvent:
      support.reset(new msg::AgentEventPubSubType());
      break;
    case MessageType::kExperimentData:
      support.reset(new msg::ExperimentDataPubSubType());
      break;
    case MessageType::kAgentLimits:
      support.reset(new msg::AgentLimitsPubSubType());
      break;
  }
  if (!support || support.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
    fail("cannot register type " + std::string(type_name(type)));
  }
  types_.emplace(type, support);
  return support;
}

dds::TypeSupport NodeImpl::type_support(MessageType type) {
  std::lock_guard<std::mutex> lock(mutex_);
  return register_type_locked(type);
}

dds::Topic* NodeImpl::acquire_topic(const std::string& name, MessageType type) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = topics_.find(name); it != topics_.end()) {
    if (it->second.type != type) {
      fail("topic '" + name + "' carries " + std::string(type_name(it->second.type)) + ", not " +
           std::string(type_name(type)));
    }
    ++it->second.users;
    return it->second.topic;
  }
  const dds::TypeSupport support = register_type_locked(type);
  dds::Topic* topic =
      participant_->create_topic(name, support.get_type_name(), dds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) {
    fail("cannot create topic '" + name + "' of type " + std::string(type_name(type)));
  }
  topics_.emplace(name, TopicEntry{.topic = topic, .type = type, .users = 1});
  return topic;
}

void NodeImpl::release_topic(const std::string& name) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = topics_.find(name);
  if (it == topics_.end()) return;
  if (--it->second.users == 0) {
    participant_->delete_topic(it->second.topic);
    topics_.erase(it);
  }
}

}  // namespace detail
}  // namespace helmtune::transport
