#include "helmtune/transport/node.hpp"

#include <ifaddrs.h>
#include <netinet/in.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <fastdds/rtps/common/Locator.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>

#include "helmtune/transport/address.hpp"
#include "helmtune/transport/security.hpp"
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

// The IPv4 addresses of this machine's interfaces, by interface name.
std::vector<std::pair<std::string, std::string>> local_ipv4_addresses() {
  std::vector<std::pair<std::string, std::string>> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) fail("cannot list the network interfaces (getifaddrs)");
  for (const ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
    char text[INET_ADDRSTRLEN] = {};
    sockaddr_in address{};
    std::memcpy(&address, i->ifa_addr, sizeof address);
    if (inet_ntop(AF_INET, &address.sin_addr, text, sizeof text) == nullptr) continue;
    out.emplace_back(i->ifa_name, text);
  }
  freeifaddrs(list);
  return out;
}

// The allow-list entries as IPv4 addresses of this machine: an address must be one of them,
// a name must have one. Throws naming the entry and what the machine has.
std::vector<std::string> resolve_interfaces(const std::vector<std::string>& entries) {
  std::vector<std::string> out;
  if (entries.empty()) return out;
  const auto local = local_ipv4_addresses();
  auto have = [&local] {
    std::string text;
    for (const auto& [name, address] : local) {
      text += (text.empty() ? "" : ", ") + name + " " + address;
    }
    return text.empty() ? std::string("none") : text;
  };
  for (const std::string& entry : entries) {
    if (!valid_interface(entry)) fail("interface '" + entry + "' " + kInterfaceRule);
    const bool is_address = parse_ipv4(entry).has_value();
    std::size_t found = 0;
    for (const auto& [name, address] : local) {
      if ((is_address ? address : name) != entry) continue;
      ++found;
      if (std::find(out.begin(), out.end(), address) == out.end()) out.push_back(address);
    }
    if (found == 0) {
      fail(std::string(is_address ? "no network interface has the address '"
                                  : "no network interface '") +
           entry + (is_address ? "'" : "' with an IPv4 address") + " (this machine has: " + have() +
           ")");
    }
  }
  return out;
}

std::vector<PeerAddress> parse_peers(const std::vector<std::string>& peers) {
  std::vector<PeerAddress> out;
  for (const std::string& text : peers) {
    const std::optional<PeerAddress> peer = parse_peer(text);
    if (!peer) fail("peer '" + text + "' " + kPeerRule);
    out.push_back(*peer);
  }
  return out;
}

std::string peer_text(const eprosima::fastrtps::rtps::Locator_t& locator) {
  namespace rtps = eprosima::fastrtps::rtps;
  const std::string address = rtps::IPLocator::toIPv4string(locator);
  return locator.port == 0 ? address : address + ":" + std::to_string(locator.port);
}

// Unicast discovery to `peers` only: the announcements go to them, and a metatraffic unicast
// locator on every allowed interface (address and port left to Fast DDS, the well-known
// port of the participant id) replaces the default multicast ones.
void configure_peers(dds::DomainParticipantQos& qos, const std::vector<PeerAddress>& peers) {
  namespace rtps = eprosima::fastrtps::rtps;
  auto& builtin = qos.wire_protocol().builtin;
  builtin.initialPeersList.clear();
  for (const PeerAddress& peer : peers) {
    rtps::Locator_t locator;
    locator.kind = LOCATOR_KIND_UDPv4;
    rtps::IPLocator::setIPv4(locator, peer.ipv4);
    locator.port = peer.port;
    builtin.initialPeersList.push_back(locator);
  }
  rtps::Locator_t any;
  any.kind = LOCATOR_KIND_UDPv4;
  any.port = 0;
  builtin.metatrafficUnicastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.push_back(any);
  builtin.metatrafficMulticastLocatorList.clear();
}

void configure_field_timing(dds::DomainParticipantQos& qos) {
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.leaseDuration =
      eprosima::fastrtps::Duration_t(static_cast<long double>(kFieldLeaseDuration_s));
  discovery.leaseDuration_announcementperiod =
      eprosima::fastrtps::Duration_t(static_cast<long double>(kFieldAnnouncementPeriod_s));
}

// DDS Security's builtin plugins on the identity's files (security.hpp).
void configure_security(dds::DomainParticipantQos& qos, const SecurityIdentity& identity) {
  auto file = [&identity](const char* name) {
    return "file://" + (std::filesystem::path(identity.directory) / name).string();
  };
  auto& properties = qos.properties().properties();
  auto set = [&properties](std::string name, std::string value) {
    properties.emplace_back(std::move(name), std::move(value));
  };
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  set("dds.sec.auth.plugin", "builtin.PKI-DH");
  set(auth + "identity_ca", file("ca.cert.pem"));
  set(auth + "identity_certificate", file("cert.pem"));
  set(auth + "private_key", file("key.pem"));
  if (identity.has_crl) set(auth + "identity_crl", file("crl.pem"));
  set("dds.sec.access.plugin", "builtin.Access-Permissions");
  set(access + "permissions_ca", file("ca.cert.pem"));
  set(access + "governance", file("governance.p7s"));
  set(access + "permissions", file("permissions.p7s"));
  set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

double seconds_of(const eprosima::fastrtps::Duration_t& duration) {
  return static_cast<double>(duration.seconds) + static_cast<double>(duration.nanosec) * 1e-9;
}

// The participant QoS of `options` (the profile loaded when there is one), and its summary.
dds::DomainParticipantQos participant_qos(const NodeOptions& options, ParticipantSummary& summary) {
  namespace rtps = eprosima::fastdds::rtps;
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos = dds::PARTICIPANT_QOS_DEFAULT;
  const std::vector<PeerAddress> peers = parse_peers(options.peers);
  const std::vector<std::string> interfaces = resolve_interfaces(options.interfaces);
  auto& transport = qos.transport();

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
    summary.transport = "profile " + options.profile + " in " + options.profiles_file;
    if (!interfaces.empty()) {
      // The profile's descriptors are shared with the loaded profile: replaced by copies.
      bool any_udp = false;
      for (auto& descriptor : transport.user_transports) {
        const auto* udp = dynamic_cast<const rtps::UDPv4TransportDescriptor*>(descriptor.get());
        if (udp == nullptr) continue;
        auto copy = std::make_shared<rtps::UDPv4TransportDescriptor>(*udp);
        copy->interfaceWhiteList = interfaces;
        descriptor = copy;
        any_udp = true;
      }
      if (transport.use_builtin_transports || !any_udp) {
        fail("interface '" + options.interfaces.front() + "': participant profile '" +
             options.profile + "' in '" + options.profiles_file +
             "' has no UDPv4 transport descriptor of its own to restrict");
      }
    }
  } else {
    summary.transport = to_string(options.transport);
    switch (options.transport) {
      case Transport::Local:
        if (!options.peers.empty()) {
          fail("peer '" + options.peers.front() + "' needs transport network or udp, not local");
        }
        if (!options.interfaces.empty()) {
          fail("interface '" + options.interfaces.front() +
               "' needs transport network or udp, not local");
        }
        configure_local_transport(qos);
        break;
      case Transport::Network:
        configure_field_timing(qos);
        if (!interfaces.empty()) {
          transport.use_builtin_transports = false;
          transport.user_transports.clear();
          transport.user_transports.push_back(
              std::make_shared<rtps::SharedMemTransportDescriptor>());
          auto udp = std::make_shared<rtps::UDPv4TransportDescriptor>();
          udp->interfaceWhiteList = interfaces;
          transport.user_transports.push_back(udp);
        }
        break;
      case Transport::Udp: {
        configure_field_timing(qos);
        transport.use_builtin_transports = false;
        transport.user_transports.clear();
        auto udp = std::make_shared<rtps::UDPv4TransportDescriptor>();
        udp->interfaceWhiteList = interfaces;
        transport.user_transports.push_back(udp);
        break;
      }
    }
  }
  if (!peers.empty()) configure_peers(qos, peers);
  summary.security = "off";
  if (!options.security_dir.empty()) {
    const SecurityIdentity identity = load_security_identity(options.security_dir);
    configure_security(qos, identity);
    summary.security = std::string("identity ") + identity.name + " (" + to_string(identity.role) +
                       ") of fleet " + identity.fleet;
  }

  // The summary, read back from the QoS as the participant will get it.
  summary.shared_memory = transport.use_builtin_transports;
  summary.interfaces.clear();
  for (const auto& descriptor : transport.user_transports) {
    if (dynamic_cast<const rtps::SharedMemTransportDescriptor*>(descriptor.get()) != nullptr) {
      summary.shared_memory = true;
    }
    if (const auto* udp = dynamic_cast<const rtps::UDPv4TransportDescriptor*>(descriptor.get())) {
      for (const std::string& address : udp->interfaceWhiteList) {
        if (std::find(summary.interfaces.begin(), summary.interfaces.end(), address) ==
            summary.interfaces.end()) {
          summary.interfaces.push_back(address);
        }
      }
    }
  }
  const auto& builtin = qos.wire_protocol().builtin;
  summary.peers.clear();
  for (const auto& locator : builtin.initialPeersList) summary.peers.push_back(peer_text(locator));
  summary.multicast_discovery = !builtin.metatrafficMulticastLocatorList.empty() ||
                                builtin.metatrafficUnicastLocatorList.empty();
  summary.lease_duration_s = seconds_of(builtin.discovery_config.leaseDuration);
  summary.announcement_period_s =
      seconds_of(builtin.discovery_config.leaseDuration_announcementperiod);
  return qos;
}

std::string seconds_text(double seconds) {
  std::ostringstream text;
  text << seconds << " s";
  return text.str();
}

}  // namespace

const char* to_string(Transport transport) {
  switch (transport) {
    case Transport::Local:
      return "local";
    case Transport::Network:
      return "network";
    case Transport::Udp:
      return "udp";
  }
  return "?";
}

ParticipantSummary summarize(const NodeOptions& options) {
  ParticipantSummary summary;
  participant_qos(options, summary);
  return summary;
}

std::string to_string(const ParticipantSummary& summary) {
  auto list = [](const std::vector<std::string>& items) {
    std::string text;
    for (const std::string& item : items) text += (text.empty() ? "" : " ") + item;
    return text;
  };
  std::string text = summary.transport;
  text += summary.shared_memory ? ", shared memory" : ", no shared memory";
  if (!summary.peers.empty()) text += ", peers " + list(summary.peers);
  text +=
      summary.interfaces.empty() ? ", every interface" : ", interfaces " + list(summary.interfaces);
  text += summary.multicast_discovery ? ", multicast discovery" : ", no multicast";
  text += ", lease " + seconds_text(summary.lease_duration_s) + ", announcements every " +
          seconds_text(summary.announcement_period_s);
  text += summary.security == "off" ? ", security off" : ", security: " + summary.security;
  return text;
}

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
const ParticipantSummary& Node::summary() const { return impl_->summary(); }
const std::string& Node::publish_partition() const { return impl_->publish_partition(); }

namespace detail {

NodeImpl::Guid guid_of(const eprosima::fastrtps::rtps::GUID_t& guid) {
  NodeImpl::Guid out{};
  std::memcpy(out.data(), guid.guidPrefix.value, 12);
  std::memcpy(out.data() + 12, guid.entityId.value, 4);
  return out;
}

// Keeps the partitions of the remote writers as discovery reports them.
class NodeImpl::DiscoveryListener final : public dds::DomainParticipantListener {
 public:
  explicit DiscoveryListener(NodeImpl& node) : node_(node) {}

  void on_publisher_discovery(dds::DomainParticipant* /*participant*/,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo;
    const Guid guid = guid_of(info.info.guid());
    if (info.status == Status::REMOVED_WRITER) {
      node_.remove_writer(guid);
      return;
    }
    const auto& names = info.info.m_qos.m_partition.names();
    node_.add_writer(guid, names.empty() ? std::string() : names.front());
  }

 private:
  NodeImpl& node_;
};

NodeImpl::NodeImpl(const NodeOptions& options)
    : domain_id_(options.domain_id < 0 ? default_domain_id() : options.domain_id),
      name_(options.name.empty() ? std::string(kDefaultName) : options.name),
      publish_partition_(options.publish_partition),
      listener_(std::make_unique<DiscoveryListener>(*this)) {
  if (domain_id_ > kMaxDomainId) {
    fail("domain id " + std::to_string(domain_id_) + " is out of range [0, " +
         std::to_string(kMaxDomainId) + "]");
  }
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos = participant_qos(options, summary_);
  qos.name(name_);

  // Register the type objects before any participant exists: the generated types do it
  // lazily otherwise, racing Fast DDS's discovery threads that read the registry.
  registerhelmtuneTypes();
  participant_ = factory->create_participant(static_cast<dds::DomainId_t>(domain_id_), qos,
                                             listener_.get(), dds::StatusMask::none());
  if (participant_ == nullptr) {
    fail("cannot create DomainParticipant '" + name_ + "' on domain " + std::to_string(domain_id_) +
         (options.security_dir.empty()
              ? std::string()
              : " with the security identity in '" + options.security_dir +
                    "': a certificate, governance or permissions file that does not verify "
                    "against its CA, has expired or is not yet valid, or a key that does not "
                    "match the certificate (Fast DDS's log above says which)"));
  }
  dds::PublisherQos publisher_qos = dds::PUBLISHER_QOS_DEFAULT;
  if (!options.publish_partition.empty()) {
    publisher_qos.partition().push_back(options.publish_partition.c_str());
  }
  dds::SubscriberQos subscriber_qos = dds::SUBSCRIBER_QOS_DEFAULT;
  if (options.subscribe_partitions.empty()) {
    // Every partition: "*" matches every named one, "" the default partition (a writer
    // with no partition matches only a reader that lists "" or none).
    subscriber_qos.partition().push_back("");
    subscriber_qos.partition().push_back("*");
  } else {
    for (const std::string& p : options.subscribe_partitions) {
      subscriber_qos.partition().push_back(p.c_str());
    }
  }
  publisher_ = participant_->create_publisher(publisher_qos);
  subscriber_ = participant_->create_subscriber(subscriber_qos);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    fail(std::string("cannot create ") + (publisher_ == nullptr ? "Publisher" : "Subscriber") +
         " of participant '" + name_ + "'");
  }
}

std::optional<std::string> NodeImpl::writer_partition(const Guid& writer, int wait_ms) {
  std::unique_lock<std::mutex> lock(writers_mutex_);
  auto known = [&] { return writer_partitions_.count(writer) != 0; };
  if (!known() && wait_ms > 0) {
    writers_changed_.wait_for(lock, std::chrono::milliseconds(wait_ms), known);
  }
  auto it = writer_partitions_.find(writer);
  if (it == writer_partitions_.end()) return std::nullopt;
  return it->second;
}

void NodeImpl::add_writer(const Guid& writer, std::string partition) {
  {
    std::lock_guard<std::mutex> lock(writers_mutex_);
    writer_partitions_[writer] = std::move(partition);
  }
  writers_changed_.notify_all();
}

void NodeImpl::remove_writer(const Guid& writer) {
  std::lock_guard<std::mutex> lock(writers_mutex_);
  writer_partitions_.erase(writer);
}

NodeImpl::~NodeImpl() {
  // Writers and readers hold this NodeImpl, so by now only the topics of any failed
  // constructions and the publisher/subscriber remain. Deleting them before the participant
  // also keeps a secure participant from crashing at exit (Fast DDS 2.9.1).
  participant_->set_listener(nullptr);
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
