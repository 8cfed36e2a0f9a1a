// The black box: every message a program publishes or receives, recorded to MCAP files with
// the IDL text as schema (encoding omgidl) and the CDR bytes as written on the wire (message
// encoding cdr), in chunks compressed as the options say (the agent and the ground station
// choose zstd). Files are named by vehicle, role and UTC start time, rotate at a size or
// duration, and recording stops with a warning when the disk's free space falls below a
// floor. The writing happens on a thread of its own: record() only copies the bytes into a
// bounded queue, so a control loop never waits for the disk.
//
// State in every file: the latest message of each state type (is_state) per vehicle is kept,
// and each file a rotation starts with holds those first, so a file read alone shows the
// gains, proposal, limits, identification and agent status in force. They are written with
// the new file's start as log time (the log time of the message that rotated it, so a
// replay or a report of that file starts at its start) and their own publish time. A metadata
// record "helmtune.restated" before them says how many they are ("messages") and their log
// time ("log_time_ns"): the first that many messages at that log time are copies of messages
// of the previous file, which a reader of both skips (helmtune-log export).
//
// Times: log time is when this program sent or received the message, publish time when its
// sender wrote it (both ns since the Unix epoch, as rosbag2 records them). The agent records
// what it publishes (publish time = log time) and the commands it takes; the station stamps
// each message at its arrival (the DDS reception time) with the writer's source timestamp as
// publish time.
//
// Crash loss: a message is in the file (written with write(2)) at most flush_interval after
// record(), by its log time or by the clock, whichever comes first; a kill -9 loses at most
// that, plus the time one chunk takes to write. Each chunk is fsync'ed on a thread of its own
// (mcap::WriterOptions::background_fsync), so a slow fsync does not delay the next chunk; a
// power cut loses also what that thread has not yet synced.
//
// Total size: with max_total_bytes, the oldest files of this vehicle and role in the
// directory are deleted (never the one being written) once they all exceed it; each
// deletion is a notice (take_notices) naming the file.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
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
  std::chrono::milliseconds flush_interval{1000};  // or after this long (log time or clock)
  // Keep the recordings of this vehicle and role in the directory under this many bytes by
  // deleting the oldest (0: no cap).
  std::uint64_t max_total_bytes = 0;
  // Of each chunk. None unless asked: a file cut at a fraction of its size then loses that
  // fraction of its messages, which tests of the log tools rely on.
  mcap::Compression compression = mcap::Compression::kNone;
};

struct RecorderStatus {
  bool recording = false;
  std::filesystem::path file;                  // current file, empty when stopped
  std::vector<std::filesystem::path> files;    // every file written so far
  std::uint64_t messages = 0;                  // written
  std::uint64_t dropped = 0;                   // lost to a full queue
  std::uint64_t bytes = 0;                     // written to the files, all of them
  std::uint64_t restated = 0;                  // state messages written again at rotations
  std::vector<std::filesystem::path> deleted;  // by the total-size cap
  std::string warning;                         // why recording stopped, if it did
};

// The types whose latest value per vehicle is state rather than an event: the latched topics
// (GainsProposal, ActiveGains, AgentLimits), the experiment's progress (IdentificationStatus)
// and the agent's health (AgentStatus). Every file a rotation starts begins with them.
// The metadata record before the restated state of a rotated file (see above).
inline constexpr std::string_view kRestatedMetadata = "helmtune.restated";

constexpr bool is_state(transport::MessageType type) {
  using transport::MessageType;
  return type == MessageType::kGainsProposal || type == MessageType::kActiveGains ||
         type == MessageType::kAgentLimits || type == MessageType::kIdentificationStatus ||
         type == MessageType::kAgentStatus;
}

class Recorder {
 public:
  // Creates the directory and the first file; throws std::runtime_error naming the path.
  explicit Recorder(RecorderOptions options);
  ~Recorder();  // close()
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Never blocks on the disk; `time_ns` is the log time and `publish_ns` the publish time
  // (ns since the Unix epoch; 0: the log time).
  template <transport::Message T>
  void record(const T& message, std::uint64_t time_ns, std::uint64_t publish_ns = 0) {
    constexpr transport::MessageType type = transport::MessageTraits<T>::kType;
    std::string key;
    if constexpr (is_state(type)) key = message.vehicle_id();
    enqueue(type, transport::to_cdr(message), time_ns, publish_ns == 0 ? time_ns : publish_ns,
            std::move(key));
  }

  // Writes what is queued, the summary and footer, and stops the thread. Idempotent.
  void close();
  RecorderStatus status() const;
  // What happened since the last call that a log should say (files deleted by the cap).
  std::vector<std::string> take_notices();

 private:
  struct Item {
    transport::MessageType type;
    std::vector<std::uint8_t> cdr;
    std::uint64_t time_ns;     // log time
    std::uint64_t publish_ns;  // publish time
    std::string key;           // vehicle id of a state message
  };
  void enqueue(transport::MessageType type, std::vector<std::uint8_t> cdr, std::uint64_t time_ns,
               std::uint64_t publish_ns, std::string key);
  void run();
  void open_file(std::uint64_t time_ns);
  void restate(std::uint64_t time_ns);
  void write(const Item& item);
  void flush_chunk();
  bool disk_has_room();
  void enforce_total_cap();

  using Clock = std::chrono::steady_clock;
  RecorderOptions options_;
  // Only the thread touches these after start.
  mcap::Writer writer_;
  std::map<transport::MessageType, std::uint16_t> channels_;
  std::map<transport::MessageType, std::uint32_t> sequence_;
  std::map<std::pair<transport::MessageType, std::string>, Item> state_;
  std::uint64_t file_start_ns_ = 0;
  std::uint64_t next_space_check_ns_ = 0;
  std::uint64_t closed_bytes_ = 0;                // of the files closed so far
  std::optional<Clock::time_point> chunk_since_;  // when the open chunk got its first message
  std::set<std::filesystem::path> undeletable_;   // told once, then left alone

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Item> queue_;
  bool closing_ = false;
  RecorderStatus status_;
  std::vector<std::string> notices_;
  std::thread thread_;
};

// A file name for `vehicle` and `role` started at `unix_ns`: vehicle_role_YYYYmmddTHHMMSSZ.mcap;
// with `count` > 1 (a second file started within the same second) vehicle_role_..Z_<count>.mcap.
std::string file_name(const std::string& vehicle, const std::string& role, std::uint64_t unix_ns,
                      unsigned count = 1);

// The recordings of `vehicle` and `role` in `directory` (names as file_name gives them), oldest
// first; other files are not listed.
std::vector<std::filesystem::path> recordings(const std::filesystem::path& directory,
                                              const std::string& vehicle, const std::string& role);

}  // namespace helmtune::recording
