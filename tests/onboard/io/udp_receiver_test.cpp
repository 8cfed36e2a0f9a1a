// The UDP receiver on loopback: delivery with the sender, timeouts, the source filter
// (senders bound to 127.0.0.1 and 127.0.0.2), oversize datagrams, bad configuration.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <string>

#include "helmtune/io/udp_receiver.hpp"
#include "helmtune/test_support/errors.hpp"

namespace helmtune::io {
namespace {

// A UDP socket bound to `address`:0 that sends to 127.0.0.1:`port`.
class Sender {
 public:
  explicit Sender(const char* address) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    ::inet_pton(AF_INET, address, &a.sin_addr);
    bound_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    socklen_t len = sizeof a;
    if (bound_) ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~Sender() {
    if (fd_ >= 0) ::close(fd_);
  }
  Sender(const Sender&) = delete;
  Sender& operator=(const Sender&) = delete;

  bool bound() const { return bound_; }
  std::uint16_t port() const { return port_; }
  bool send(std::uint16_t to_port, const std::string& payload) const {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(to_port);
    ::inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
    const ssize_t n = ::sendto(fd_, payload.data(), payload.size(), 0,
                               reinterpret_cast<sockaddr*>(&to), sizeof to);
    return n == static_cast<ssize_t>(payload.size());
  }

 private:
  int fd_ = -1;
  bool bound_ = false;
  std::uint16_t port_ = 0;
};

UdpReceiverConfig loopback() {
  UdpReceiverConfig c;
  c.bind_address = "127.0.0.1";
  return c;
}

using test_support::error_of;

TEST(UdpReceiver, DeliversThePayloadAndTheSender) {
  UdpReceiver rx(loopback());
  ASSERT_NE(rx.port(), 0);
  Sender tx("127.0.0.1");
  ASSERT_TRUE(tx.bound());
  ASSERT_TRUE(tx.send(rx.port(), std::string("$HEHDT,123.4,T*2B\r\n")));
  ASSERT_TRUE(tx.send(rx.port(), std::string("\0\x01\xff", 3)));
  const auto d = rx.receive(1000);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->payload, "$HEHDT,123.4,T*2B\r\n");
  EXPECT_EQ(d->sender_address, "127.0.0.1");
  EXPECT_EQ(d->sender_port, tx.port());
  const auto binary = rx.receive(1000);
  ASSERT_TRUE(binary.has_value());
  EXPECT_EQ(binary->payload, std::string("\0\x01\xff", 3));
  EXPECT_EQ(rx.counters().received, 2u);
  EXPECT_EQ(rx.counters().filtered, 0u);
  EXPECT_EQ(rx.counters().truncated, 0u);
}

TEST(UdpReceiver, NothingWithinTheTimeoutIsNullopt) {
  UdpReceiver rx(loopback());
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(rx.receive(80).has_value());
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(waited_s, 0.075);
  EXPECT_LT(waited_s, 1.0);
  EXPECT_FALSE(rx.receive(0).has_value());
  EXPECT_EQ(rx.counters().received, 0u);
}

TEST(UdpReceiver, SourceFilterDropsOtherSenders) {
  UdpReceiverConfig c;  // 0.0.0.0
  c.source_address = "127.0.0.2";
  UdpReceiver rx(c);
  Sender other("127.0.0.1");
  Sender wanted("127.0.0.2");
  ASSERT_TRUE(other.bound());
  ASSERT_TRUE(wanted.bound()) << "127.0.0.2 cannot be bound on this machine";
  ASSERT_TRUE(other.send(rx.port(), "other-1"));
  ASSERT_TRUE(other.send(rx.port(), "other-2"));
  ASSERT_TRUE(wanted.send(rx.port(), "wanted"));
  const auto d = rx.receive(1000);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->payload, "wanted");
  EXPECT_EQ(d->sender_address, "127.0.0.2");
  EXPECT_EQ(rx.counters().received, 1u);
  EXPECT_EQ(rx.counters().filtered, 2u);
  ASSERT_TRUE(other.send(rx.port(), "other-3"));
  EXPECT_FALSE(rx.receive(100).has_value());
  EXPECT_EQ(rx.counters().filtered, 3u);
}

TEST(UdpReceiver, OversizeDatagramsAreCountedTruncatedAndDropped) {
  UdpReceiverConfig c = loopback();
  c.max_datagram_bytes = 16;
  UdpReceiver rx(c);
  Sender tx("127.0.0.1");
  ASSERT_TRUE(tx.send(rx.port(), std::string(17, 'x')));
  ASSERT_TRUE(tx.send(rx.port(), std::string(16, 'y')));
  const auto d = rx.receive(1000);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->payload, std::string(16, 'y'));
  EXPECT_EQ(rx.counters().truncated, 1u);
  EXPECT_EQ(rx.counters().received, 1u);
}

TEST(UdpReceiver, DefaultBoundIs2048Bytes) {
  UdpReceiver rx(loopback());
  Sender tx("127.0.0.1");
  ASSERT_TRUE(tx.send(rx.port(), std::string(2049, 'a')));
  ASSERT_TRUE(tx.send(rx.port(), std::string(2048, 'b')));
  const auto d = rx.receive(1000);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->payload.size(), 2048u);
  EXPECT_EQ(rx.counters().truncated, 1u);
}

TEST(UdpReceiver, AMovedReceiverKeepsItsSocketAndCounters) {
  UdpReceiver first(loopback());
  Sender tx("127.0.0.1");
  ASSERT_TRUE(tx.send(first.port(), "one"));
  ASSERT_TRUE(first.receive(1000).has_value());
  UdpReceiver second(std::move(first));
  ASSERT_TRUE(tx.send(second.port(), "two"));
  const auto d = second.receive(1000);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->payload, "two");
  EXPECT_EQ(second.counters().received, 2u);
}

TEST(UdpReceiver, BadConfigurationIsNamed) {
  UdpReceiverConfig c;
  c.bind_address = "300.1.1.1";
  EXPECT_EQ(error_of([&] { UdpReceiver rx(c); }),
            "UDP bind address must be a dotted IPv4 address, got '300.1.1.1'");
  c = UdpReceiverConfig{};
  c.source_address = "localhost";
  EXPECT_EQ(error_of([&] { UdpReceiver rx(c); }),
            "UDP source address must be a dotted IPv4 address, got 'localhost'");
  c = UdpReceiverConfig{};
  c.max_datagram_bytes = 0;
  EXPECT_EQ(error_of([&] { UdpReceiver rx(c); }),
            "UDP max datagram size must be in [1, 65507] bytes, got 0");
  c.max_datagram_bytes = 70000;
  EXPECT_THROW(UdpReceiver rx(c), std::invalid_argument);
}

TEST(UdpReceiver, AnAddressNotOnThisMachineCannotBeBound) {
  UdpReceiverConfig c;
  c.bind_address = "192.0.2.1";  // TEST-NET-1
  c.port = 40000;
  EXPECT_EQ(error_of([&] { UdpReceiver rx(c); }),
            "UDP 192.0.2.1:40000: cannot bind: Cannot assign requested address");
}

}  // namespace
}  // namespace helmtune::io
