// Fuzz target: the MCAP reader (helmtune/mcap/mcap.hpp) on any bytes. The input is written
// to a memory file and opened in both read modes; everything the reader offers is read:
// header, schemas, channels, metadata, statistics, chunk list, warnings, every message in
// log-time order and a time window of them. Only mcap::Error may come out of open(); the
// reads after it must not throw. Traps if messages come out of order or outside the window
// asked for, or if the chunk list is not sorted by start time.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "helmtune/mcap/mcap.hpp"

namespace {

namespace mcap = helmtune::mcap;

[[noreturn]] void fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_mcap: %s: %s\n", what, detail.c_str());
  __builtin_trap();
}

// The input as a file the reader opens by path (/proc/self/fd/N of a memfd).
class MemoryFile {
 public:
  MemoryFile(const std::uint8_t* data, std::size_t size) {
    fd_ = memfd_create("fuzz_mcap", MFD_CLOEXEC);
    if (fd_ < 0) fail("memfd_create failed", std::to_string(size));
    for (std::size_t done = 0; done < size;) {
      const ssize_t n = write(fd_, data + done, size - done);
      if (n <= 0) fail("write to the memory file failed", std::to_string(done));
      done += static_cast<std::size_t>(n);
    }
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  ~MemoryFile() { close(fd_); }
  MemoryFile(const MemoryFile&) = delete;
  MemoryFile& operator=(const MemoryFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  int fd_ = -1;
  std::string path_;
};

void read_everything(mcap::Reader& reader) {
  const mcap::Header& header = reader.header();
  std::size_t bytes = header.profile.size() + header.library.size();
  for (const auto& [id, schema] : reader.schemas()) bytes += schema.data.size() + id;
  for (const auto& [id, channel] : reader.channels()) bytes += channel.topic.size() + id;
  for (const mcap::Metadata& m : reader.metadata()) bytes += m.name.size() + m.metadata.size();
  const mcap::Statistics& stats = reader.statistics();
  bytes += stats.channel_message_counts.size();
  const std::vector<mcap::ChunkInfo> chunks = reader.chunks();
  for (std::size_t i = 1; i < chunks.size(); ++i) {
    if (chunks[i].message_start_time < chunks[i - 1].message_start_time) {
      fail("chunks not sorted by start time", std::to_string(i));
    }
  }
  static_cast<void>(reader.used_summary());

  std::uint64_t first_ns = 0, last_ns = 0;
  std::size_t count = 0;
  mcap::MessageCursor cursor = reader.messages();
  while (std::optional<mcap::Message> m = cursor.next()) {
    if (count > 0 && m->log_time < last_ns) {
      fail("messages out of log-time order",
           std::to_string(m->log_time) + " after " + std::to_string(last_ns));
    }
    if (count == 0) first_ns = m->log_time;
    last_ns = m->log_time;
    bytes += m->data.size();
    ++count;
  }
  // The first half of the log-time span again, as a window.
  const std::uint64_t mid_ns = first_ns + (last_ns - first_ns) / 2;
  for (const mcap::Message& m : reader.read_messages(first_ns, mid_ns)) {
    if (m.log_time < first_ns || m.log_time > mid_ns) {
      fail("message outside the window asked for", std::to_string(m.log_time));
    }
  }
  for (const mcap::Warning& w : reader.warnings()) {
    if (w.text.empty()) fail("warning without a text", std::to_string(w.offset));
  }
  static_cast<void>(bytes);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const MemoryFile file(data, size);
  for (const mcap::ReadMode mode : {mcap::ReadMode::kAuto, mcap::ReadMode::kRecover}) {
    mcap::Reader reader;
    try {
      reader.open(file.path(), mode);
    } catch (const mcap::Error& e) {
      if (std::string(e.what()).find(file.path()) == std::string::npos) {
        fail("open error does not name the file", e.what());
      }
      continue;
    } catch (const std::exception& e) {
      fail("open threw something other than mcap::Error", e.what());
    }
    try {
      read_everything(reader);
    } catch (const std::exception& e) {
      fail("reading an opened file threw", e.what());
    }
  }
  return 0;
}
