// The black box: every message a program publishes or receives, recorded to MCAP files with
// the IDL text as schema (encoding omgidl) and the CDR bytes as written on the wire (message
// encoding cdr), in chunks compressed as the options say (the agent and the ground station
// choose zstd). Files are named by vehicle, role and UTC start time, rotate at a size or
// duration, and recording stops with a warning when the disk's free space falls below a
// floor. The writing happens on a thread of its own: record() only copies the bytes into a
// bounded queue, so a control loop never waits for the disk.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "helmtune/mcap/mcap.hpp"
#include "helmtune/transport/cdr.hpp"

namespace helmtune::recording {

// The IDL the message types were generated from (the schema data of every channel).
const std::string& idl_text();

struct RecorderOptions {
  std::filesystem::path directory;
  std::string vehicle_id;
  std::string role = "agent";                   // part of the file name: agent, ground
  std::uint64_t rotate_bytes = 256ull << 20;    // start a new file beyond this size
  double rotate_seconds = 3600.0;               // or after this long
  std::uint64_t min_free_bytes = 512ull << 20;  // stop recording below this free space
  std::size_t queue_capacity = 4096;            // messages waiting for the disk
  mcap::KeyValueMap header;                     // written into every file as metadata "helmtune"
  std::uint64_t chunk_bytes = 64 * 1024;        // an MCAP chunk is closed and flushed at this size
  std::chrono::milliseconds flush_interval{1000};  // or after this long
  // Of each chunk. None unless asked: a file cut at a fraction of its size then loses that
  // fraction of its messages, which tests of the log tools rely on.
  mcap::Compression compression = mcap::Compression::kNone;
};

struct RecorderStatus {
  bool recording = false;
  std::filesystem::path file;                // current file, empty when stopped
  std::vector<std::filesystem::path> files;  // every file written so far
  std::uint64_t messages = 0;                // written
  std::uint64_t dropped = 0;                 // lost to a full queue
  std::string warning;                       // why recording stopped, if it did
};

class Recorder {
 public:
  // Creates the directory and the first file; throws std::runtime_error naming the path.
  explicit Recorder(RecorderOptions options);
  ~Recorder();  // close()
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Never blocks on the disk; `time_ns` is the log time (ns since the Unix epoch).
  template <transport::Message T>
  void record(const T& message, std::uint64_t time_ns) {
    enqueue(transport::MessageTraits<T>::kType, transport::to_cdr(message), time_ns);
  }

  // Writes what is queued, the summary and footer, and stops the thread. Idempotent.
  void close();
  RecorderStatus status() const;

 private:
  struct Item {
    transport::MessageType type;
    std::vector<std::uint8_t> cdr;
    std::uint64_t time_ns;
  };
  void enqueue(transport::MessageType type, std::vector<std::uint8_t> cdr, std::uint64_t time_ns);
  void run();
  void open_file(std::uint64_t time_ns);
  void write(const Item& item);
  bool disk_has_room();

  RecorderOptions options_;
  mcap::Writer writer_;  // only the thread touches it after start
  std::map<transport::MessageType, std::uint16_t> channels_;
  std::map<transport::MessageType, std::uint32_t> sequence_;
  std::uint64_t file_start_ns_ = 0;
  std::uint64_t next_space_check_ns_ = 0;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Item> queue_;
  bool closing_ = false;
  RecorderStatus status_;
  std::thread thread_;
};

// A file name for `vehicle` and `role` started at `unix_ns`: vehicle_role_YYYYmmddTHHMMSSZ.mcap
std::string file_name(const std::string& vehicle, const std::string& role, std::uint64_t unix_ns);

}  // namespace helmtune::recording
