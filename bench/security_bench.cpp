// What DDS Security costs in latency: one-way latency of msg::Telemetry at 100 Hz (stamped
// CLOCK_MONOTONIC at the write and again on receipt; one machine, loopback UDP only) in four
// configurations, each in a process and on a domain of its own:
//   1. raw Fast DDS (DDS-layer API, the generated TelemetryPubSubType), no security
//   2. raw Fast DDS with DDS Security on the same identity files as 4
//   3. the helmtune transport (Node, Writer, Reader), no security
//   4. the helmtune transport with security (NodeOptions::security_dir)
// The configurations take turns in rounds, in rotating order, so that machine noise falls on
// all four. Every configuration is UDPv4 only on 127.0.0.1 with unicast discovery
// (Transport::Udp with peer and interface 127.0.0.1), and Fast DDS's intra-process delivery
// is off, so that every sample goes through the sockets and, with security, through the
// crypto, as between two programs. Telemetry has an unbounded key string, so Fast DDS's data
// sharing never applies either.
//
// The raw reader stamps the receipt in its DataReaderListener; the helmtune reader in the
// thread that Reader::wait_for_data wakes, which is how a program uses it.
//
// The keystore (one vehicle, one station) is made with helmtune-certs in a temporary
// directory and removed at the end.
//
//   bench_security [--seconds S] [--rounds R] [--domain N]
//
// S: measured seconds per configuration (default 20), in R rounds (default 10); N: the first
// of the four domain ids N..N+3 (default 200 + 4 (pid % 7)). Google Benchmark's
// --benchmark_* options (./dev bench passes them to every bench_*) are ignored.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/attributes/LibrarySettingsAttributes.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "helmtune/transport/transport.hpp"
#include "helmtunePubSubTypes.h"
#include "helmtuneTypeObject.h"

namespace {

namespace tp = helmtune::transport;
namespace msg = helmtune::msg;
namespace dds = eprosima::fastdds::dds;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr double kRate_hz = 100.0;
constexpr int kConfigurations = 4;
constexpr const char* kLoopback = "127.0.0.1";
// Before the first measured round of a configuration: samples it must have delivered (the
// secure writer's keys reach the reader only after matching).
constexpr std::uint64_t kWarmupSamples = 50;
constexpr auto kMatchTimeout = 30s;
// After a round, time for the samples still on their way before the next configuration.
constexpr auto kDrain = 100ms;

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)));
  return v[i];
}

int usage(const char* why) {
  std::fprintf(
      stderr,
      "bench_security: %s\nusage: bench_security [--seconds S] [--rounds R] "
      "[--domain N]\n  S in (0, 86400] measured seconds per configuration (default 20), R in "
      "[1, 100] rounds (default 10), N in [0, %d]: domains N..N+3\n",
      why, tp::kMaxDomainId - (kConfigurations - 1));
  return 64;
}

// The received samples of one configuration. Those with a seq below the one given to
// measure_from() are the warm-up's.
class Tally {
 public:
  explicit Tally(std::string vehicle) : vehicle_(std::move(vehicle)) {}

  void add(const msg::Telemetry& t, std::int64_t now_ns) {
    if (t.vehicle_id() != vehicle_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (t.seq() < measured_from_) {
      ++warmup_;
      return;
    }
    latency_us_.push_back(1e-3 * static_cast<double>(now_ns - t.stamp_ns()));
  }
  void measure_from(std::uint32_t seq) {
    std::lock_guard<std::mutex> lock(mutex_);
    measured_from_ = seq;
  }
  std::uint64_t warmup() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return warmup_;
  }
  std::vector<double> latency_us() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return latency_us_;
  }

 private:
  const std::string vehicle_;
  mutable std::mutex mutex_;
  std::uint32_t measured_from_ = UINT32_MAX;
  std::uint64_t warmup_ = 0;
  std::vector<double> latency_us_;
};

// One configuration: a telemetry writer (vehicle) and reader (station) on their own domain.
class Link {
 public:
  virtual ~Link() = default;
  virtual bool wait_for_matched(std::chrono::milliseconds timeout) = 0;
  virtual bool write(msg::Telemetry& sample) = 0;
};

struct Identities {
  std::string vehicle;
  std::string station;
  fs::path vehicle_dir;  // empty: security off
  fs::path station_dir;
};

// ------------------------------------------------------------------------------------------
// 1, 2: Fast DDS's DDS-layer API, the QoS the helmtune transport would give, written out.

dds::DomainParticipantQos raw_participant_qos(const std::string& name, const fs::path& keys) {
  namespace rtps = eprosima::fastrtps::rtps;
  dds::DomainParticipantQos qos = dds::PARTICIPANT_QOS_DEFAULT;
  qos.name(name);
  auto& transport = qos.transport();
  transport.use_builtin_transports = false;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList = {kLoopback};
  transport.user_transports.push_back(udp);
  auto& builtin = qos.wire_protocol().builtin;
  rtps::Locator_t peer;
  peer.kind = LOCATOR_KIND_UDPv4;
  rtps::IPLocator::setIPv4(peer, kLoopback);
  peer.port = 0;  // the well-known discovery ports of the host's first participants
  builtin.initialPeersList.push_back(peer);
  rtps::Locator_t any;
  any.kind = LOCATOR_KIND_UDPv4;
  any.port = 0;
  builtin.metatrafficUnicastLocatorList.push_back(any);
  builtin.metatrafficMulticastLocatorList.clear();
  builtin.discovery_config.leaseDuration =
      eprosima::fastrtps::Duration_t(static_cast<long double>(tp::kFieldLeaseDuration_s));
  builtin.discovery_config.leaseDuration_announcementperiod =
      eprosima::fastrtps::Duration_t(static_cast<long double>(tp::kFieldAnnouncementPeriod_s));
  if (keys.empty()) return qos;

  auto file = [&keys](const char* f) { return "file://" + (keys / f).string(); };
  auto& p = qos.properties().properties();
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  p.emplace_back(auth + "identity_ca", file("ca.cert.pem"));
  p.emplace_back(auth + "identity_certificate", file("cert.pem"));
  p.emplace_back(auth + "private_key", file("key.pem"));
  if (fs::is_regular_file(keys / "crl.pem")) p.emplace_back(auth + "identity_crl", file("crl.pem"));
  p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  p.emplace_back(access + "permissions_ca", file("ca.cert.pem"));
  p.emplace_back(access + "governance", file("governance.p7s"));
  p.emplace_back(access + "permissions", file("permissions.p7s"));
  p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  return qos;
}

// The transport's Telemetry preset (best effort, volatile, keep last 4, 64 instances).
template <typename EndpointQos>
void telemetry_qos(EndpointQos& qos) {
  const tp::QosProfile profile = tp::qos_profile(tp::Qos::Telemetry);
  qos.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind = dds::VOLATILE_DURABILITY_QOS;
  qos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = profile.depth;
  qos.resource_limits().max_instances = tp::kMaxInstances;
  qos.resource_limits().max_samples_per_instance = profile.depth;
  qos.resource_limits().max_samples = profile.depth * tp::kMaxInstances;
  qos.resource_limits().allocated_samples = profile.depth;
}

// A participant with the telemetry type and topic; deletes everything it contains.
class RawParticipant {
 public:
  RawParticipant(int domain, const std::string& name, const fs::path& keys) {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    participant_ = factory->create_participant(static_cast<dds::DomainId_t>(domain),
                                               raw_participant_qos(name, keys));
    if (participant_ == nullptr) {
      throw std::runtime_error("cannot create the raw participant '" + name + "' on domain " +
                               std::to_string(domain) +
                               (keys.empty() ? "" : " with the identity in " + keys.string()));
    }
    dds::TypeSupport type(new msg::TelemetryPubSubType());
    if (type.register_type(participant_) == ReturnCode_t::RETCODE_OK) {
      topic_ = participant_->create_topic(std::string(tp::topic::kTelemetry), type.get_type_name(),
                                          dds::TOPIC_QOS_DEFAULT);
    }
    if (topic_ == nullptr) {
      remove();
      throw std::runtime_error("cannot create the telemetry topic on '" + name + "'");
    }
  }
  ~RawParticipant() { remove(); }
  RawParticipant(const RawParticipant&) = delete;
  RawParticipant& operator=(const RawParticipant&) = delete;

  dds::DomainParticipant* get() const { return participant_; }
  dds::Topic* topic() const { return topic_; }

 private:
  void remove() {
    if (participant_ == nullptr) return;
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    participant_ = nullptr;
  }

  dds::DomainParticipant* participant_ = nullptr;
  dds::Topic* topic_ = nullptr;
};

class RawLink final : public Link {
 public:
  RawLink(int domain, const Identities& ids, Tally& tally)
      : listener_(tally),
        vehicle_(domain, ids.vehicle, ids.vehicle_dir),
        station_(domain, ids.station, ids.station_dir) {
    dds::PublisherQos publisher_qos = dds::PUBLISHER_QOS_DEFAULT;
    publisher_qos.partition().push_back(tp::partition::vehicle(ids.vehicle).c_str());
    dds::Publisher* publisher = vehicle_.get()->create_publisher(publisher_qos);
    dds::SubscriberQos subscriber_qos = dds::SUBSCRIBER_QOS_DEFAULT;
    subscriber_qos.partition().push_back(std::string(tp::partition::kAnyVehicle).c_str());
    subscriber_qos.partition().push_back(std::string(tp::partition::kAnyStation).c_str());
    dds::Subscriber* subscriber = station_.get()->create_subscriber(subscriber_qos);
    if (publisher == nullptr || subscriber == nullptr) {
      throw std::runtime_error("cannot create the raw publisher or subscriber on domain " +
                               std::to_string(domain));
    }
    dds::DataWriterQos writer_qos = dds::DATAWRITER_QOS_DEFAULT;
    telemetry_qos(writer_qos);
    writer_ = publisher->create_datawriter(vehicle_.topic(), writer_qos);
    dds::DataReaderQos reader_qos = dds::DATAREADER_QOS_DEFAULT;
    telemetry_qos(reader_qos);
    reader_ = subscriber->create_datareader(station_.topic(), reader_qos, &listener_,
                                            dds::StatusMask::data_available());
    if (writer_ == nullptr || reader_ == nullptr) {
      throw std::runtime_error("cannot create the raw telemetry writer or reader on domain " +
                               std::to_string(domain));
    }
  }
  ~RawLink() override {
    if (reader_ != nullptr) reader_->set_listener(nullptr);
  }

  bool wait_for_matched(std::chrono::milliseconds timeout) override {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      dds::PublicationMatchedStatus written;
      dds::SubscriptionMatchedStatus read;
      writer_->get_publication_matched_status(written);
      reader_->get_subscription_matched_status(read);
      if (written.current_count >= 1 && read.current_count >= 1) return true;
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(5ms);
    }
  }
  bool write(msg::Telemetry& sample) override { return writer_->write(&sample); }

 private:
  class Listener final : public dds::DataReaderListener {
   public:
    explicit Listener(Tally& tally) : tally_(tally) {}
    void on_data_available(dds::DataReader* reader) override {
      dds::SampleInfo info;
      while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) tally_.add(sample_, mono_ns());
      }
    }

   private:
    Tally& tally_;
    msg::Telemetry sample_;
  };

  Listener listener_;  // outlives the reader: declared before the participants
  RawParticipant vehicle_;
  RawParticipant station_;
  dds::DataWriter* writer_ = nullptr;
  dds::DataReader* reader_ = nullptr;
};

// ------------------------------------------------------------------------------------------
// 3, 4: the helmtune transport.

tp::NodeOptions loopback_udp(tp::NodeOptions options, const fs::path& keys) {
  options.transport = tp::Transport::Udp;
  options.peers = {kLoopback};
  options.interfaces = {kLoopback};
  options.security_dir = keys.string();
  return options;
}

class HelmtuneLink final : public Link {
 public:
  HelmtuneLink(int domain, const Identities& ids, Tally& tally)
      : vehicle_(loopback_udp(tp::vehicle_options(domain, ids.vehicle), ids.vehicle_dir)),
        station_(loopback_udp(tp::station_options(domain, ids.station), ids.station_dir)),
        writer_(vehicle_),
        reader_(station_),
        receiver_([this, &tally] {
          while (!done_) {
            if (!reader_.wait_for_data(50ms)) continue;
            const std::int64_t now = mono_ns();
            for (const msg::Telemetry& t : reader_.take_all()) tally.add(t, now);
          }
        }) {}
  ~HelmtuneLink() override {
    done_ = true;
    receiver_.join();
  }

  bool wait_for_matched(std::chrono::milliseconds timeout) override {
    return writer_.wait_for_matched(1, timeout) && reader_.wait_for_matched(1, timeout);
  }
  bool write(msg::Telemetry& sample) override { return writer_.write(sample); }

 private:
  tp::Node vehicle_;
  tp::Node station_;
  tp::Writer<msg::Telemetry> writer_;
  tp::Reader<msg::Telemetry> reader_;
  std::atomic<bool> done_{false};
  std::thread receiver_;  // last: starts once the reader exists
};

// ------------------------------------------------------------------------------------------

// A temporary directory, removed with everything in it.
struct TempDir {
  fs::path path;
  explicit TempDir(fs::path p) : path(std::move(p)) {
    fs::remove_all(path);
    fs::create_directories(path);
    fs::permissions(path, fs::perms::owner_all);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

// helmtune-certs create FLEET DIR, its output discarded unless it fails.
void make_keystore(const fs::path& fleet, const fs::path& dir) {
  const fs::path log = dir.parent_path() / "helmtune-certs.log";
  const pid_t child = fork();
  if (child < 0) throw std::runtime_error("cannot start " HELMTUNE_CERTS);
  if (child == 0) {
    if (!std::freopen(log.c_str(), "w", stdout) || !std::freopen(log.c_str(), "a", stderr)) {
      _exit(126);
    }
    execl(HELMTUNE_CERTS, HELMTUNE_CERTS, "create", fleet.c_str(), dir.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  waitpid(child, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ifstream in(log);
    const std::string output((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
    throw std::runtime_error(std::string(HELMTUNE_CERTS " create failed (status ") +
                             std::to_string(status) + "):\n" + output);
  }
}

struct Result {
  std::string name;
  std::vector<double> latency_us;
  std::uint64_t sent = 0;
  double p50 = NAN, p90 = NAN, p99 = NAN, max = NAN;
};

// A telemetry sample with the agent's usual content; vehicle_id, seq and stamp_ns are set
// per write.
msg::Telemetry telemetry_template(const std::string& vehicle) {
  msg::Telemetry t;
  t.vehicle_id(vehicle);
  t.mode(msg::MODE_HEADING_HOLD);
  t.heading_rad(1.02);
  t.reference_rad(1.05);
  t.heading_error_rad(0.03);
  t.yaw_rate_rps(-0.004);
  t.rudder_cmd_rad(0.06);
  t.rudder_max_rad(0.61);
  t.relay_state(msg::RELAY_OFF);
  t.estimator(msg::ESTIMATOR_KALMAN);
  t.compass_age_s(0.21);
  t.speed_over_ground_mps(2.4);
  t.course_over_ground_rad(1.1);
  return t;
}

// Writes at kRate_hz for `duration`. `sent` counts every write, also one that DDS refused
// (then lost).
void publish(Link& link, msg::Telemetry& t, std::uint32_t& seq, std::uint64_t& sent,
             std::chrono::nanoseconds duration) {
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / kRate_hz));
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  while (next - start < duration) {
    std::this_thread::sleep_until(next);
    t.seq(seq++);
    t.loop_time_s(1e-9 * static_cast<double>(mono_ns()));
    t.stamp_ns(mono_ns());
    link.write(t);
    ++sent;
    next += period;
    // Behind by more than a period (the machine was busy): no burst to catch up.
    if (const auto now = std::chrono::steady_clock::now(); now > next + period) next = now;
  }
}

// Before any participant: no intra-process delivery (the profiles are loaded first, so that
// they cannot set it back), and the type objects registered as Node does.
void prepare_fast_dds() {
  dds::DomainParticipantFactory::get_instance()->load_profiles();
  eprosima::fastrtps::LibrarySettingsAttributes library;
  library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  registerhelmtuneTypes();
}

// Exactly `size` bytes; false at the end of the pipe or on an error.
bool read_all(int fd, void* data, std::size_t size) {
  auto* p = static_cast<char*>(data);
  while (size > 0) {
    const ssize_t n = read(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}
bool write_all(int fd, const void* data, std::size_t size) {
  const auto* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = write(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

const char* const kNames[kConfigurations] = {"1 raw Fast DDS", "2 raw Fast DDS, security",
                                             "3 helmtune transport",
                                             "4 helmtune transport, security"};

// Each configuration runs in a process of its own, as two programs would: Fast DDS numbers
// the participants of a process together, and a peer given without a port (Transport::Udp's
// "127.0.0.1") reaches only the first four numbers of a domain.
//
// Parent to child: an int64, the next round's duration [ns], or 0 to finish.
// Child to parent: once matched and warmed up, a uint32 length and an error text (0: ready);
// a byte after each round; when finishing, uint64 samples sent, uint64 count and the
// latencies [us] as doubles.
int serve(int k, int domain, const Identities& ids, int from_parent, int to_parent) {
  prepare_fast_dds();
  Tally tally(ids.vehicle);
  std::unique_ptr<Link> link;
  if (k < 2) {
    link = std::make_unique<RawLink>(domain, ids, tally);
  } else {
    link = std::make_unique<HelmtuneLink>(domain, ids, tally);
  }
  if (!link->wait_for_matched(kMatchTimeout)) {
    throw std::runtime_error("the writer and reader did not match within 30 s on domain " +
                             std::to_string(domain));
  }
  msg::Telemetry sample = telemetry_template(ids.vehicle);
  std::uint32_t seq = 0;
  std::uint64_t sent = 0;
  const auto give_up = std::chrono::steady_clock::now() + 10s;
  while (tally.warmup() < kWarmupSamples) {
    publish(*link, sample, seq, sent, 100ms);
    if (std::chrono::steady_clock::now() > give_up) {
      throw std::runtime_error(std::to_string(tally.warmup()) + " of " + std::to_string(seq) +
                               " warm-up samples arrived in 10 s on domain " +
                               std::to_string(domain));
    }
  }
  std::this_thread::sleep_for(kDrain);
  tally.measure_from(seq);
  sent = 0;
  const std::uint32_t ready = 0;
  if (!write_all(to_parent, &ready, sizeof ready)) return 1;

  std::int64_t round_ns = 0;
  while (read_all(from_parent, &round_ns, sizeof round_ns) && round_ns > 0) {
    publish(*link, sample, seq, sent, std::chrono::nanoseconds(round_ns));
    std::this_thread::sleep_for(kDrain);
    const std::uint8_t done = 1;
    if (!write_all(to_parent, &done, sizeof done)) return 1;
  }
  if (round_ns != 0) return 1;  // the parent went away
  const std::vector<double> latency_us = tally.latency_us();
  const std::uint64_t count = latency_us.size();
  link.reset();
  return write_all(to_parent, &sent, sizeof sent) && write_all(to_parent, &count, sizeof count) &&
                 write_all(to_parent, latency_us.data(), count * sizeof(double))
             ? 0
             : 1;
}

struct Child {
  pid_t pid = -1;
  int to = -1;    // its commands
  int from = -1;  // its reports
};

// `started`: the children before it, whose pipes it must not hold open.
Child start_child(int k, int domain, const Identities& ids, const std::vector<Child>& started) {
  int down[2], up[2];
  if (pipe(down) != 0 || pipe(up) != 0) throw std::runtime_error("cannot make a pipe");
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("cannot fork");
  if (pid == 0) {
    // The parent stops it by closing the pipe.
    signal(SIGINT, SIG_IGN);
    signal(SIGTERM, SIG_IGN);
    close(down[1]);
    close(up[0]);
    for (const Child& c : started) {
      close(c.to);
      close(c.from);
    }
    int code = 1;
    try {
      code = serve(k, domain, ids, down[0], up[1]);
    } catch (const std::exception& e) {
      const std::string what = e.what();
      const auto size = static_cast<std::uint32_t>(what.size());
      write_all(up[1], &size, sizeof size);
      write_all(up[1], what.data(), size);
    }
    _exit(code);
  }
  close(down[0]);
  close(up[1]);
  return {pid, down[1], up[0]};
}

// Ends the children still running and waits for them.
void stop_children(std::vector<Child>& children, bool kill_them) {
  for (Child& c : children) {
    if (c.pid < 0) continue;
    close(c.to);
    close(c.from);
    if (kill_them) kill(c.pid, SIGKILL);
    waitpid(c.pid, nullptr, 0);
    c.pid = -1;
  }
}

// The four configurations, `rounds` rounds in rotating order; the latencies and the samples
// sent of each. Throws naming the configuration that failed.
std::vector<Result> measure(int domain, const Identities& plain, const Identities& secure,
                            double seconds, int rounds) {
  std::vector<Child> children;
  std::vector<Result> results(kConfigurations);
  auto fail = [&](int k, const std::string& why) {
    stop_children(children, true);
    throw std::runtime_error(std::string("configuration ") + kNames[k] + ": " + why);
  };
  for (int k = 0; k < kConfigurations; ++k) {
    results[static_cast<std::size_t>(k)].name = kNames[k];
    try {
      children.push_back(start_child(k, domain + k, k % 2 == 0 ? plain : secure, children));
    } catch (const std::exception& e) {
      fail(k, e.what());
    }
  }
  for (int k = 0; k < kConfigurations; ++k) {
    std::uint32_t size = 0;
    const int from = children[static_cast<std::size_t>(k)].from;
    if (!read_all(from, &size, sizeof size)) fail(k, "its process ended while starting");
    if (size > 0) {
      std::string why(size, '\0');
      read_all(from, why.data(), size);
      fail(k, why);
    }
  }
  const auto per_round = static_cast<std::int64_t>(1e9 * seconds / static_cast<double>(rounds));
  for (int r = 0; r < rounds && !g_stop; ++r) {
    for (int i = 0; i < kConfigurations && !g_stop; ++i) {
      const int k = (i + r) % kConfigurations;
      const Child& c = children[static_cast<std::size_t>(k)];
      std::uint8_t done = 0;
      if (!write_all(c.to, &per_round, sizeof per_round) || !read_all(c.from, &done, 1)) {
        fail(k, "its process ended during round " + std::to_string(r + 1));
      }
    }
  }
  if (g_stop) {
    stop_children(children, true);
    return {};
  }
  for (int k = 0; k < kConfigurations; ++k) {
    const Child& c = children[static_cast<std::size_t>(k)];
    Result& result = results[static_cast<std::size_t>(k)];
    const std::int64_t finish = 0;
    std::uint64_t count = 0;
    if (!write_all(c.to, &finish, sizeof finish) ||
        !read_all(c.from, &result.sent, sizeof result.sent) ||
        !read_all(c.from, &count, sizeof count)) {
      fail(k, "its process ended before reporting");
    }
    result.latency_us.resize(count);
    if (!read_all(c.from, result.latency_us.data(), count * sizeof(double))) {
      fail(k, "its process ended before reporting");
    }
  }
  stop_children(children, false);
  return results;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 20.0;
  int rounds = 10;
  int domain = 200 + 4 * static_cast<int>(getpid() % 7);
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--benchmark_", 0) == 0) continue;
    if (i + 1 >= argc) return usage(("'" + arg + "' needs a value").c_str());
    const std::string value = argv[++i];
    char* end = nullptr;
    if (arg == "--seconds") {
      seconds = std::strtod(value.c_str(), &end);
      if (*end != '\0' || !(seconds > 0.0) || seconds > 86400.0) {
        return usage(("--seconds must be in (0, 86400], got '" + value + "'").c_str());
      }
    } else if (arg == "--rounds") {
      const long r = std::strtol(value.c_str(), &end, 10);
      if (*end != '\0' || value.empty() || r < 1 || r > 100) {
        return usage(("--rounds must be an integer in [1, 100], got '" + value + "'").c_str());
      }
      rounds = static_cast<int>(r);
    } else if (arg == "--domain") {
      const int last = tp::kMaxDomainId - (kConfigurations - 1);
      const long d = std::strtol(value.c_str(), &end, 10);
      if (*end != '\0' || value.empty() || d < 0 || d > last) {
        return usage(("--domain must be an integer in [0, " + std::to_string(last) + "], got '" +
                      value + "'")
                         .c_str());
      }
      domain = static_cast<int>(d);
    } else {
      return usage(("unknown option '" + arg + "'").c_str());
    }
  }
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  signal(SIGPIPE, SIG_IGN);  // a child that died is reported by the failed write

  const std::string pid = std::to_string(getpid());
  const Identities plain{"bench-vessel-" + pid, "bench-station-" + pid, {}, {}};
  std::vector<Result> results;
  try {
    const TempDir work(fs::temp_directory_path() / ("helmtune-security-bench-" + pid));
    const fs::path fleet = work.path / "fleet.json";
    std::ofstream(fleet) << "{\"fleet\": \"security-bench\", \"vehicles\": [\"" << plain.vehicle
                         << "\"], \"stations\": [\"" << plain.station << "\"]}\n";
    make_keystore(fleet, work.path / "keys");
    Identities secure = plain;
    secure.vehicle_dir = work.path / "keys" / "identities" / plain.vehicle;
    secure.station_dir = work.path / "keys" / "identities" / plain.station;
    std::printf(
        "bench_security: telemetry at %.0f Hz, %g s per configuration in %d rounds, "
        "loopback UDP, domains %d-%d\n",
        kRate_hz, seconds, rounds, domain, domain + kConfigurations - 1);
    results = measure(domain, plain, secure, seconds, rounds);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_security: %s\n", e.what());
    return 1;
  }
  if (g_stop) {
    std::fprintf(stderr, "bench_security: interrupted\n");
    return 130;
  }

  std::printf("\n%-32s %9s %9s %9s %9s %8s %6s\n", "configuration", "p50 [us]", "p90 [us]",
              "p99 [us]", "max [us]", "samples", "lost");
  for (Result& r : results) {
    r.p50 = percentile(r.latency_us, 0.5);
    r.p90 = percentile(r.latency_us, 0.9);
    r.p99 = percentile(r.latency_us, 0.99);
    r.max = percentile(r.latency_us, 1.0);
    const auto received = static_cast<std::uint64_t>(r.latency_us.size());
    std::printf("%-32s %9.0f %9.0f %9.0f %9.0f %8llu %6llu\n", r.name.c_str(), r.p50, r.p90, r.p99,
                r.max, static_cast<unsigned long long>(received),
                static_cast<unsigned long long>(r.sent > received ? r.sent - received : 0));
  }
  std::printf("\nsecurity cost, raw Fast DDS (2 vs 1):  p50 x%.2f, p90 x%.2f, p99 x%.2f\n",
              results[1].p50 / results[0].p50, results[1].p90 / results[0].p90,
              results[1].p99 / results[0].p99);
  std::printf("security cost, helmtune (4 vs 3):      p50 x%.2f, p90 x%.2f, p99 x%.2f\n",
              results[3].p50 / results[2].p50, results[3].p90 / results[2].p90,
              results[3].p99 / results[2].p99);
  const double ratio = results[3].p99 / results[1].p99;
  std::printf(
      "helmtune with security against raw with security (4 vs 2): p99 x%.2f, goal "
      "within x1.5\n%s\n",
      ratio, ratio <= 1.5 ? "GOAL MET" : "GOAL MISSED");
  return 0;
}
