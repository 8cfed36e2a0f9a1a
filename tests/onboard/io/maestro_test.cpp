// The Maestro compact protocol: encoded bytes for known values (the User's Guide's own
// examples), reply decoding, range errors; the emulator's parser, speed limit and replies;
// the client against the emulator through in-memory streams, faults included.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "helmtune/io/maestro.hpp"
#include "helmtune/test_support/errors.hpp"

namespace helmtune::io {
namespace {

std::string bytes(std::initializer_list<unsigned> values) {
  std::string s;
  for (const unsigned v : values) s += static_cast<char>(static_cast<unsigned char>(v));
  return s;
}

using test_support::error_of;

// --- encoding and decoding ---

TEST(MaestroEncoding, SetTargetOf1500usOnChannel0IsTheGuidesExample) {
  EXPECT_EQ(maestro::encode_set_target(0, 6000), bytes({0x84, 0x00, 0x70, 0x2E}));
}

TEST(MaestroEncoding, SetSpeed140OnChannel5IsTheGuidesExample) {
  EXPECT_EQ(maestro::encode_set_speed(5, 140), bytes({0x87, 0x05, 0x0C, 0x01}));
}

TEST(MaestroEncoding, ValuesSplitIntoSevenBitHalvesLowFirst) {
  EXPECT_EQ(maestro::encode_set_target(23, 16383), bytes({0x84, 0x17, 0x7F, 0x7F}));
  EXPECT_EQ(maestro::encode_set_target(3, 0), bytes({0x84, 0x03, 0x00, 0x00}));
  EXPECT_EQ(maestro::encode_set_target(1, 128), bytes({0x84, 0x01, 0x00, 0x01}));
  EXPECT_EQ(maestro::encode_set_acceleration(1, 255), bytes({0x89, 0x01, 0x7F, 0x01}));
  EXPECT_EQ(maestro::encode_get_position(2), bytes({0x90, 0x02}));
  EXPECT_EQ(maestro::encode_get_errors(), bytes({0xA1}));
  EXPECT_EQ(maestro::encode_go_home(), bytes({0xA2}));
}

TEST(MaestroEncoding, OutOfRangeValuesAreNamed) {
  EXPECT_EQ(error_of([] { maestro::encode_set_target(24, 6000); }),
            "Maestro channel must be in [0, 23], got 24");
  EXPECT_EQ(error_of([] { maestro::encode_get_position(-1); }),
            "Maestro channel must be in [0, 23], got -1");
  EXPECT_EQ(error_of([] { maestro::encode_set_target(0, 16384); }),
            "Maestro target [0.25 us] must be in [0, 16383], got 16384");
  EXPECT_EQ(error_of([] { maestro::encode_set_speed(0, -1); }),
            "Maestro speed [0.25 us / 10 ms] must be in [0, 16383], got -1");
  EXPECT_EQ(error_of([] { maestro::encode_set_acceleration(0, 256); }),
            "Maestro acceleration [0.25 us / 10 ms / 80 ms] must be in [0, 255], got 256");
}

TEST(MaestroEncoding, PulseWidthRoundsToTheNearestQuarterMicrosecond) {
  EXPECT_EQ(maestro::target_qus_from_us(1500.0), 6000);
  EXPECT_EQ(maestro::target_qus_from_us(1500.1), 6000);
  EXPECT_EQ(maestro::target_qus_from_us(1500.2), 6001);
  EXPECT_EQ(maestro::target_qus_from_us(4095.75), 16383);
  EXPECT_THROW(maestro::target_qus_from_us(4096.0), std::invalid_argument);
  EXPECT_THROW(maestro::target_qus_from_us(-0.5), std::invalid_argument);
  EXPECT_THROW(maestro::target_qus_from_us(std::nan("")), std::invalid_argument);
}

TEST(MaestroDecoding, RepliesAreLittleEndianEightBitBytes) {
  EXPECT_EQ(maestro::decode_position_qus(bytes({0x70, 0x17})), 6000);
  EXPECT_EQ(maestro::decode_position_qus(bytes({0xFF, 0x3F})), 16383);
  EXPECT_EQ(maestro::decode_errors(bytes({0x10, 0x00})), maestro::kErrorSerialProtocol);
  EXPECT_EQ(maestro::decode_errors(bytes({0x00, 0x01})), maestro::kErrorScriptProgramCounter);
  EXPECT_EQ(error_of([] { maestro::decode_position_qus(bytes({0x70})); }),
            "Maestro get position reply must be 2 bytes, got 1");
  EXPECT_EQ(error_of([] {
              maestro::decode_errors(bytes({1, 2, 3}));
            }),
            "Maestro get errors reply must be 2 bytes, got 3");
}

TEST(MaestroDecoding, ErrorBitsAreNamed) {
  EXPECT_EQ(maestro::describe_errors(0), "none");
  EXPECT_EQ(maestro::describe_errors(0x0010), "serial protocol error");
  EXPECT_EQ(maestro::describe_errors(0x0031),
            "serial signal error, serial protocol error, serial timeout");
  EXPECT_EQ(maestro::describe_errors(0x8000), "bit 15");
}

// --- emulator ---

TEST(MaestroEmulator, UnlimitedSpeedTakesTheTargetAtOnce) {
  MaestroEmulator m;
  EXPECT_EQ(m.feed(maestro::encode_set_target(4, 7000)), "");
  EXPECT_EQ(m.target_qus(4), 7000);
  EXPECT_EQ(m.position_qus(4), 7000);
  EXPECT_EQ(m.commands(), 1u);
  EXPECT_EQ(m.errors(), 0);
}

TEST(MaestroEmulator, SpeedLimitMovesSpeedQuarterMicrosecondsPer10ms) {
  MaestroEmulator m;
  m.feed(maestro::encode_set_target(0, 6000));  // from off: jumps to 6000
  m.feed(maestro::encode_set_speed(0, 140));
  m.feed(maestro::encode_set_target(0, 7400));
  EXPECT_EQ(m.position_qus(0), 6000);
  for (int k = 0; k < 3; ++k) m.advance(0.010);
  EXPECT_EQ(m.position_qus(0), 6420);  // 3 x 140
  m.advance(0.025);
  EXPECT_EQ(m.position_qus(0), 6770);  // + 2.5 x 140
  m.advance(0.045);
  EXPECT_EQ(m.position_qus(0), 7400);  // 1400 in 100 ms, the guide's 3.5 us/ms
  m.advance(0.010);
  EXPECT_EQ(m.position_qus(0), 7400);  // holds at the target
  m.feed(maestro::encode_set_target(0, 7000));
  m.advance(0.020);
  EXPECT_EQ(m.position_qus(0), 7120);  // downwards at the same rate
  m.advance(0.0);
  EXPECT_EQ(m.position_qus(0), 7120);
}

TEST(MaestroEmulator, RepliesToGetPositionEvenWhenTheCommandIsSplit) {
  MaestroEmulator m;
  const std::string all = maestro::encode_set_target(2, 6000) + maestro::encode_get_position(2);
  std::string reply;
  for (std::size_t i = 0; i < all.size(); ++i) {
    reply += m.feed(all.substr(i, 1));
    if (i + 1 < all.size()) {
      EXPECT_EQ(reply, "");
    }
  }
  EXPECT_EQ(reply, bytes({0x70, 0x17}));
  EXPECT_EQ(m.commands(), 2u);
}

TEST(MaestroEmulator, GetErrorsReportsAndClearsTheProtocolError) {
  MaestroEmulator m;
  EXPECT_EQ(m.feed(bytes({0xB5})), "");  // not a Maestro command
  EXPECT_EQ(m.errors(), maestro::kErrorSerialProtocol);
  EXPECT_EQ(m.feed(maestro::encode_get_errors()), bytes({0x10, 0x00}));
  EXPECT_EQ(m.errors(), 0);
  EXPECT_EQ(m.feed(maestro::encode_get_errors()), bytes({0x00, 0x00}));
  EXPECT_EQ(m.ignored_bytes(), 1u);
}

TEST(MaestroEmulator, BadBytesSetTheProtocolErrorAndAreIgnored) {
  MaestroEmulator m;
  m.feed(bytes({0x05, 0x7F}));  // data bytes without a command
  EXPECT_EQ(m.ignored_bytes(), 2u);
  // A set target cut short by a get position: the target is not set, the query answers.
  EXPECT_EQ(m.feed(bytes({0x84, 0x00, 0x70, 0x90, 0x00})), bytes({0x00, 0x00}));
  EXPECT_EQ(m.target_qus(0), 0);
  EXPECT_EQ(m.ignored_bytes(), 5u);
  EXPECT_EQ(m.errors(), maestro::kErrorSerialProtocol);
  EXPECT_EQ(m.commands(), 1u);
}

TEST(MaestroEmulator, AChannelTheDeviceDoesNotHaveIsAProtocolError) {
  MaestroEmulator m(6);
  EXPECT_EQ(m.feed(maestro::encode_set_target(6, 6000)), "");
  EXPECT_EQ(m.errors(), maestro::kErrorSerialProtocol);
  EXPECT_EQ(m.ignored_bytes(), 4u);
  EXPECT_EQ(m.feed(maestro::encode_get_position(7)), "");
  EXPECT_EQ(m.ignored_bytes(), 6u);
  m.feed(maestro::encode_set_target(5, 5000));
  EXPECT_EQ(m.position_qus(5), 5000);
  EXPECT_EQ(error_of([&] { m.position_qus(6); }),
            "Maestro emulator channel must be in [0, 5], got 6");
  EXPECT_EQ(error_of([] { MaestroEmulator bad(8); }),
            "Maestro channel count must be 6, 12, 18 or 24, got 8");
}

TEST(MaestroEmulator, AccelerationAboveTheLimitIsRejected) {
  MaestroEmulator m;
  m.feed(maestro::encode_set_acceleration(3, 40));
  EXPECT_EQ(m.acceleration(3), 40);
  m.feed(bytes({0x89, 0x03, 0x00, 0x02}));  // 256
  EXPECT_EQ(m.acceleration(3), 40);
  EXPECT_EQ(m.errors(), maestro::kErrorSerialProtocol);
}

TEST(MaestroEmulator, GoHomeSendsEachChannelToItsHome) {
  MaestroEmulator m;
  m.set_home_qus(1, 4000);
  m.feed(maestro::encode_set_target(1, 8000));
  m.feed(maestro::encode_set_target(2, 7000));
  m.feed(maestro::encode_go_home());
  EXPECT_EQ(m.target_qus(1), 4000);
  EXPECT_EQ(m.position_qus(1), 4000);
  EXPECT_EQ(m.target_qus(2), 0);  // home 0: pulses off
  EXPECT_EQ(m.position_qus(2), 0);
  EXPECT_THROW(m.set_home_qus(1, 16384), std::invalid_argument);
}

TEST(MaestroEmulator, NegativeOrNonFiniteStepIsAnError) {
  MaestroEmulator m;
  EXPECT_EQ(error_of([&] { m.advance(-0.01); }),
            "Maestro emulator dt_s must be finite and >= 0, got -0.010000");
  EXPECT_THROW(m.advance(std::numeric_limits<double>::infinity()), std::invalid_argument);
}

// --- client ---

TEST(MaestroClient, DrivesTheEmulatorThroughAStream) {
  MaestroEmulator m;
  EmulatedMaestroStream stream(m);
  MaestroClient client(stream);
  client.set_target_us(0, 1500.0);
  EXPECT_EQ(m.target_qus(0), 6000);
  client.set_speed(0, 100);
  client.set_acceleration(0, 20);
  EXPECT_EQ(m.speed(0), 100);
  EXPECT_EQ(m.acceleration(0), 20);
  client.set_target_us(0, 2000.0);
  m.advance(0.050);  // 5 x 100 quarter-us
  EXPECT_DOUBLE_EQ(client.get_position_us(0, 100), 1625.0);
  m.advance(1.0);
  EXPECT_DOUBLE_EQ(client.get_position_us(0, 100), 2000.0);
  EXPECT_EQ(client.get_errors(100), 0);
  stream.write_all(bytes({0x01}), 0);
  EXPECT_EQ(client.get_errors(100), maestro::kErrorSerialProtocol);
  client.stop_pulses(0);
  EXPECT_DOUBLE_EQ(client.get_position_us(0, 100), 0.0);
  m.set_home_qus(0, 6000);
  client.go_home();
  EXPECT_DOUBLE_EQ(client.get_position_us(0, 100), 1500.0);
  EXPECT_EQ(client.stale_bytes_discarded(), 0u);
}

TEST(MaestroClient, ArgumentsOutsideTheLimitsAreNamedAndNotSent) {
  MaestroEmulator m;
  EmulatedMaestroStream stream(m);
  MaestroClient client(stream, MaestroClientConfig{1000.0, 2000.0, 100});
  EXPECT_EQ(error_of([&] { client.set_target_us(0, 2000.5); }),
            "Maestro channel 0 pulse width must be in [1000.000000, 2000.000000] us, got "
            "2000.500000");
  EXPECT_THROW(client.set_target_us(0, std::nan("")), std::invalid_argument);
  EXPECT_EQ(error_of([&] { client.set_target_us(24, 1500.0); }),
            "Maestro channel must be in [0, 23], got 24");
  EXPECT_THROW(client.set_speed(0, 20000), std::invalid_argument);
  EXPECT_EQ(m.commands(), 0u);
  EXPECT_THROW(MaestroClient(stream, MaestroClientConfig{2000.0, 1000.0, 100}),
               std::invalid_argument);
  EXPECT_THROW(MaestroClient(stream, MaestroClientConfig{500.0, 2500.0, -1}),
               std::invalid_argument);
}

// A stream with scripted replies: what the host writes is kept, and each write queues
// `reply_on_write`; reads hand out what is queued at most `chunk` bytes at a time, then
// time out. Bytes put in `queued` before a request are stale ones.
class ScriptedStream final : public ByteStream {
 public:
  IoResult write_all(std::string_view b, int /*timeout_ms*/) override {
    if (write_status != IoStatus::kOk) return IoResult{write_status, 0, "link down"};
    written += b;
    queued += reply_on_write;
    return IoResult{IoStatus::kOk, b.size(), {}};
  }
  IoResult read_some(char* buf, std::size_t n, int /*timeout_ms*/) override {
    ++reads;
    if (queued.empty()) return IoResult{IoStatus::kTimeout, 0, {}};
    const std::size_t count = std::min({n, chunk, queued.size()});
    queued.copy(buf, count);
    queued.erase(0, count);
    return IoResult{IoStatus::kOk, count, {}};
  }
  std::string written;
  std::string queued;
  std::string reply_on_write;
  std::size_t chunk = 64;
  int reads = 0;
  IoStatus write_status = IoStatus::kOk;
};

TEST(MaestroClient, AReplyInSingleBytesIsAssembled) {
  ScriptedStream s;
  s.chunk = 1;
  s.reply_on_write = bytes({0x71, 0x17});  // 6001 quarter-us
  MaestroClient client(s);
  EXPECT_DOUBLE_EQ(client.get_position_us(3, 100), 1500.25);
  EXPECT_EQ(s.written, bytes({0x90, 0x03}));
  EXPECT_EQ(s.reads, 3);  // the drain, then one read per byte
}

TEST(MaestroClient, StaleBytesAreDiscardedBeforeARequest) {
  ScriptedStream s;
  s.queued = bytes({0x01, 0x02, 0x03});
  s.reply_on_write = bytes({0x10, 0x00});
  MaestroClient client(s);
  EXPECT_EQ(client.get_errors(10), maestro::kErrorSerialProtocol);
  EXPECT_EQ(client.stale_bytes_discarded(), 3u);
  EXPECT_EQ(s.written, bytes({0xA1}));
}

TEST(MaestroClient, NoReplyIsATimeoutNamingWhatWasAsked) {
  ScriptedStream s;
  MaestroClient client(s);
  try {
    client.get_position_us(7, 50);
    FAIL() << "no exception";
  } catch (const MaestroError& e) {
    EXPECT_EQ(e.status(), IoStatus::kTimeout);
    EXPECT_STREQ(e.what(),
                 "Maestro get position of channel 7: no reply within 50 ms (got 0 of 2 bytes)");
  }
}

TEST(MaestroClient, ANegativeTimeoutIsRejectedBeforeAnythingIsSent) {
  ScriptedStream s;
  MaestroClient client(s);
  EXPECT_EQ(error_of([&] { client.get_position_us(1, -5); }),
            "Maestro get position of channel 1: timeout_ms must be >= 0, got -5");
  EXPECT_EQ(s.written, "");
}

TEST(MaestroClient, AHalfReplyIsATimeoutCountingTheBytes) {
  ScriptedStream s;
  s.reply_on_write = bytes({0x10});
  MaestroClient client(s);
  EXPECT_EQ(error_of([&] { client.get_errors(30); }),
            "Maestro get errors: no reply within 30 ms (got 1 of 2 bytes)");
}

TEST(MaestroClient, ALinkThatWentAwayIsReportedAsDisconnected) {
  ScriptedStream s;
  s.write_status = IoStatus::kDisconnected;
  MaestroClient client(s);
  try {
    client.set_target_us(0, 1500.0);
    FAIL() << "no exception";
  } catch (const MaestroError& e) {
    EXPECT_EQ(e.status(), IoStatus::kDisconnected);
    EXPECT_STREQ(e.what(), "Maestro set target: disconnected (link down)");
  }
}

}  // namespace
}  // namespace helmtune::io
