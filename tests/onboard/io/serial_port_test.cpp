// The serial port against a pair of ptys joined by socat (started and stopped by each test,
// links in the test's own scratch directory): termios settings, both directions, every byte
// value unchanged, 64 kB bursts, timeouts, socat killed mid-read reported as a disconnect
// within 1 s, reopening after socat restarts, and a Maestro client talking to an emulator
// across the link. Bad baud and missing devices need no socat.
#include <fcntl.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

#include "helmtune/io/maestro.hpp"
#include "helmtune/io/serial_port.hpp"
#include "helmtune/test_support/errors.hpp"
#include "helmtune/test_support/process.hpp"
#include "helmtune/test_support/pty_pair.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/test_support/shell.hpp"

namespace helmtune::io {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using test_support::PtyPair;
using test_support::ScratchDir;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

using test_support::error_of;

class SerialPortTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test_support::have_program("socat")) GTEST_SKIP() << "socat is not installed";
    ASSERT_TRUE(pair_.start()) << "socat did not create its ptys";
  }

  ScratchDir dir_{"helmtune-io-serial"};
  PtyPair pair_{dir_};
};

// Reads until `n` bytes came or `timeout_s` passed.
std::string read_exactly(SerialPort& port, std::size_t n, double timeout_s) {
  std::string out;
  char buf[4096];
  const auto t0 = Clock::now();
  while (out.size() < n && seconds_since(t0) < timeout_s) {
    const IoResult r = port.read_some(buf, std::min(sizeof buf, n - out.size()), 100);
    if (r.status == IoStatus::kOk) out.append(buf, r.bytes);
    if (r.status == IoStatus::kDisconnected || r.status == IoStatus::kError) break;
  }
  return out;
}

TEST_F(SerialPortTest, ConfiguresRaw8N1WithoutFlowControlExclusively) {
  SerialPort port(pair_.a(), 230400);
  EXPECT_TRUE(port.is_open());
  EXPECT_EQ(port.baud(), 230400);
  // A second descriptor on the same tty sees its settings (root may open it despite
  // TIOCEXCL; TIOCGEXCL says whether the flag is set).
  const int fd = ::open(pair_.a().c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    // Without root, the exclusive flag shows itself this way; the settings cannot be read.
    EXPECT_EQ(errno, EBUSY);
    EXPECT_NE(geteuid(), 0u);
    return;
  }
  int exclusive = 0;
  EXPECT_EQ(::ioctl(fd, TIOCGEXCL, &exclusive), 0);
  EXPECT_EQ(exclusive, 1);
  termios tio{};
  ASSERT_EQ(::tcgetattr(fd, &tio), 0);
  ::close(fd);
  EXPECT_EQ(tio.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));
  EXPECT_EQ(tio.c_cflag & (PARENB | CSTOPB | CRTSCTS), 0u);
  EXPECT_NE(tio.c_cflag & CREAD, 0u);
  EXPECT_NE(tio.c_cflag & CLOCAL, 0u);
  EXPECT_EQ(tio.c_iflag & (IXON | IXOFF | IXANY | ICRNL | INLCR | ISTRIP), 0u);
  EXPECT_EQ(tio.c_lflag & (ICANON | ECHO | ISIG | IEXTEN), 0u);
  EXPECT_EQ(tio.c_oflag & OPOST, 0u);
  EXPECT_EQ(::cfgetospeed(&tio), static_cast<speed_t>(B230400));
  EXPECT_EQ(::cfgetispeed(&tio), static_cast<speed_t>(B230400));
}

TEST_F(SerialPortTest, ASecondOpenOfAnExclusivePortFailsWithoutRoot) {
  SerialPort port(pair_.a(), 9600);
  if (geteuid() == 0) GTEST_SKIP() << "root opens exclusive ttys (TIOCGEXCL is checked above)";
  EXPECT_EQ(error_of([&] { SerialPort again(pair_.a(), 9600); }),
            "serial port " + pair_.a() + ": cannot open: Device or resource busy");
}

TEST_F(SerialPortTest, BytesGoBothWays) {
  SerialPort a(pair_.a(), 115200);
  SerialPort b(pair_.b(), 115200);
  const IoResult w = b.write_all("hello from b", 1000);
  EXPECT_EQ(w.status, IoStatus::kOk);
  EXPECT_EQ(w.bytes, 12u);
  EXPECT_EQ(read_exactly(a, 12, 2.0), "hello from b");
  EXPECT_EQ(a.write_all("and back", 1000).status, IoStatus::kOk);
  EXPECT_EQ(read_exactly(b, 8, 2.0), "and back");
}

TEST_F(SerialPortTest, EveryByteValuePassesUnchanged) {
  SerialPort a(pair_.a(), 57600);
  SerialPort b(pair_.b(), 57600);
  // NUL, ^C, ^Q/^S (XON/XOFF), CR, LF, DEL, 0xFF and the rest, four times over.
  std::string all;
  for (int round = 0; round < 4; ++round) {
    for (int v = 0; v < 256; ++v) all += static_cast<char>(static_cast<unsigned char>(v));
  }
  ASSERT_EQ(b.write_all(all, 2000).status, IoStatus::kOk);
  const std::string got = read_exactly(a, all.size(), 3.0);
  ASSERT_EQ(got.size(), all.size());
  EXPECT_EQ(got, all);
}

TEST_F(SerialPortTest, A64kBurstArrivesWholeWhileTheWriterWaitsForRoom) {
  SerialPort a(pair_.a(), 230400);
  SerialPort b(pair_.b(), 230400);
  std::mt19937 rng(20240607u);
  std::string burst(64 * 1024, '\0');
  for (char& c : burst) c = static_cast<char>(rng() & 0xFFu);
  IoResult w;
  std::thread writer([&] { w = b.write_all(burst, 10000); });
  const std::string got = read_exactly(a, burst.size(), 10.0);
  writer.join();
  EXPECT_EQ(w.status, IoStatus::kOk) << w.error;
  EXPECT_EQ(w.bytes, burst.size());
  ASSERT_EQ(got.size(), burst.size());
  EXPECT_TRUE(got == burst) << "the burst came back changed";
}

TEST_F(SerialPortTest, AnIdlePortTimesOutWithNothing) {
  SerialPort a(pair_.a(), 9600);
  char buf[16];
  const auto t0 = Clock::now();
  const IoResult r = a.read_some(buf, sizeof buf, 100);
  const double waited_s = seconds_since(t0);
  EXPECT_EQ(r.status, IoStatus::kTimeout);
  EXPECT_EQ(r.bytes, 0u);
  EXPECT_GE(waited_s, 0.095);
  EXPECT_LT(waited_s, 1.0);
  EXPECT_EQ(a.read_some(buf, sizeof buf, 0).status, IoStatus::kTimeout);
}

TEST_F(SerialPortTest, AWriteNobodyDrainsTimesOutWithTheCountWritten) {
  SerialPort a(pair_.a(), 230400);
  SerialPort b(pair_.b(), 230400);  // open but never read: the buffers fill up
  const std::string lots(8 * 1024 * 1024, 'z');
  const auto t0 = Clock::now();
  const IoResult w = a.write_all(lots, 300);
  const double waited_s = seconds_since(t0);
  EXPECT_EQ(w.status, IoStatus::kTimeout);
  EXPECT_GT(w.bytes, 0u);
  EXPECT_LT(w.bytes, lots.size());
  EXPECT_GE(waited_s, 0.29);
  EXPECT_LT(waited_s, 2.0);
  EXPECT_NE(w.error.find("bytes before the timeout"), std::string::npos) << w.error;
}

TEST_F(SerialPortTest, SocatKilledMidReadIsADisconnectWithinOneSecond) {
  SerialPort a(pair_.a(), 115200);
  std::atomic<bool> killed{false};
  Clock::time_point killed_at;
  std::thread killer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    killed_at = Clock::now();
    killed = true;
    pair_.kill();
  });
  char buf[64];
  const IoResult r = a.read_some(buf, sizeof buf, 5000);
  const auto returned_at = Clock::now();
  killer.join();
  ASSERT_TRUE(killed.load());
  EXPECT_EQ(r.status, IoStatus::kDisconnected) << to_string(r.status) << " " << r.error;
  EXPECT_LT(std::chrono::duration<double>(returned_at - killed_at).count(), 1.0);
  EXPECT_NE(r.error.find(pair_.a()), std::string::npos) << r.error;
  // It stays disconnected, for reads and writes alike, without waiting.
  const auto t0 = Clock::now();
  EXPECT_EQ(a.read_some(buf, sizeof buf, 2000).status, IoStatus::kDisconnected);
  const IoResult w = a.write_all("x", 2000);
  EXPECT_EQ(w.status, IoStatus::kDisconnected) << w.error;
  EXPECT_LT(seconds_since(t0), 1.0);
}

TEST_F(SerialPortTest, ReopensAfterSocatRestarts) {
  SerialPort a(pair_.a(), 19200);
  {
    SerialPort b(pair_.b(), 19200);
    ASSERT_EQ(b.write_all("before", 1000).status, IoStatus::kOk);
    EXPECT_EQ(read_exactly(a, 6, 2.0), "before");
  }
  pair_.kill();
  char buf[8];
  EXPECT_EQ(a.read_some(buf, sizeof buf, 2000).status, IoStatus::kDisconnected);
  ASSERT_TRUE(pair_.start());
  a.reopen();
  EXPECT_TRUE(a.is_open());
  SerialPort b(pair_.b(), 19200);
  ASSERT_EQ(b.write_all("after", 1000).status, IoStatus::kOk);
  EXPECT_EQ(read_exactly(a, 5, 2.0), "after");
}

TEST_F(SerialPortTest, AMovedPortKeepsTheDeviceAndTheOldOneIsClosed) {
  SerialPort first(pair_.a(), 38400);
  SerialPort b(pair_.b(), 38400);
  SerialPort a(std::move(first));
  EXPECT_TRUE(a.is_open());
  EXPECT_FALSE(first.is_open());  // NOLINT(bugprone-use-after-move): checking the moved-from
  char buf[4];
  const IoResult r = first.read_some(buf, sizeof buf, 0);
  EXPECT_EQ(r.status, IoStatus::kError);
  EXPECT_EQ(first.write_all("x", 0).status, IoStatus::kError);
  ASSERT_EQ(b.write_all("mv", 1000).status, IoStatus::kOk);
  EXPECT_EQ(read_exactly(a, 2, 2.0), "mv");
}

// A Maestro emulator on the far end of the link, fed by a thread, answers a client on the
// near end as the device would over its USB serial port.
TEST_F(SerialPortTest, MaestroClientTalksToAnEmulatorAcrossThePtys) {
  SerialPort host(pair_.a(), 115200);
  SerialPort device(pair_.b(), 115200);
  MaestroEmulator emulator;
  std::atomic<bool> stop{false};
  std::thread device_loop([&] {
    char buf[64];
    while (!stop) {
      const IoResult r = device.read_some(buf, sizeof buf, 20);
      if (r.status != IoStatus::kOk) continue;
      const std::string reply = emulator.feed(std::string_view(buf, r.bytes));
      if (!reply.empty()) device.write_all(reply, 1000);
    }
  });
  MaestroClient client(host);
  client.set_target_us(5, 1750.0);
  const double position_us = client.get_position_us(5, 2000);
  const std::uint16_t errors = client.get_errors(2000);
  stop = true;
  device_loop.join();
  EXPECT_DOUBLE_EQ(position_us, 1750.0);
  EXPECT_EQ(errors, 0);
  EXPECT_EQ(emulator.target_qus(5), 7000);
}

TEST(SerialPortErrors, AnUnsupportedBaudIsNamed) {
  EXPECT_EQ(error_of([] { SerialPort p("/dev/ttyUSB9", 12345); }),
            "serial port /dev/ttyUSB9: baud 12345 is not supported (expected 4800, 9600, "
            "19200, 38400, 57600, 115200 or 230400)");
  EXPECT_THROW(SerialPort("/dev/ttyUSB9", 0), std::invalid_argument);
  EXPECT_THROW(SerialPort("/dev/ttyUSB9", 460800), std::invalid_argument);
  EXPECT_TRUE(SerialPort::baud_supported(4800));
  EXPECT_FALSE(SerialPort::baud_supported(2400));
}

TEST(SerialPortErrors, AMissingDeviceIsNamedWithTheCause) {
  EXPECT_EQ(error_of([] { SerialPort p("/dev/helmtune-no-such-tty", 9600); }),
            "serial port /dev/helmtune-no-such-tty: cannot open: No such file or directory");
  EXPECT_EQ(error_of([] { SerialPort p("", 9600); }), "serial port: the device path is empty");
}

TEST(SerialPortErrors, AFileThatIsNotATerminalIsRejected) {
  EXPECT_EQ(error_of([] { SerialPort p("/dev/null", 9600); }),
            "serial port /dev/null: not a terminal (tcgetattr): Inappropriate ioctl for device");
}

TEST(SerialPortErrors, AClosedPortReportsErrorsInsteadOfCrashing) {
  SerialPort p;
  char buf[4];
  const IoResult r = p.read_some(buf, sizeof buf, 10);
  EXPECT_EQ(r.status, IoStatus::kError);
  EXPECT_EQ(r.error, "serial port : read on a closed port");
  EXPECT_EQ(p.write_all("x", 10).status, IoStatus::kError);
  EXPECT_THROW(p.reopen(), std::logic_error);
}

}  // namespace
}  // namespace helmtune::io
