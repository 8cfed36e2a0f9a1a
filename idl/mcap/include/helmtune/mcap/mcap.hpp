// helmtune_mcap: a small MCAP (https://mcap.dev/spec, major version 0) writer and reader.
//
// Files written here are chunked (each Chunk compressed with zstd by default, lz4 or none),
// indexed (Message Index records after each Chunk, a Summary section with Schema, Channel,
// Chunk Index, Metadata Index and Statistics records, a Summary Offset section) and
// crash-tolerant: Schema and Channel records also go into the Data section before the first
// Chunk that uses them, every Chunk (with its Message Index records) is written with one
// write(2) and fsync'ed, so a file cut anywhere is readable up to its last complete Chunk
// (Reader, ReadMode::kRecover or the automatic fallback of ReadMode::kAuto).
//
// The reader decompresses zstd and lz4 (frame format) Chunks, checking uncompressed_size and
// uncompressed_crc; a Chunk that fails a check, claims more than kMaxChunkUncompressedBytes
// or uses another compression is skipped with a warning naming its offset.
//
// C++20 and POSIX (open/write/fsync, a thread for background_fsync), libzstd and liblz4.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace helmtune::mcap {

// Thrown for I/O failures and for files that are not MCAP; what() names the path and the
// problem.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using KeyValueMap = std::map<std::string, std::string>;

// "helmtune <project version>", the default Header library.
std::string default_library();

// Header record.
struct Header {
  std::string profile;
  std::string library;
};

// Schema record. id 0 is reserved (a Channel without schema).
struct Schema {
  std::uint16_t id = 0;
  std::string name;
  std::string encoding;  // e.g. "omgidl"
  std::string data;      // raw schema bytes (for omgidl: the IDL text)
};

// Channel record.
struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  // e.g. "cdr"
  KeyValueMap metadata;
};

// Message record.
struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;      // ns
  std::uint64_t publish_time = 0;  // ns
  std::vector<std::uint8_t> data;
};

// Metadata record.
struct Metadata {
  std::string name;
  KeyValueMap metadata;
};

// Statistics record (attachments are never written, so attachment_count is what the file
// says).
struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;  // ns; 0 without messages
  std::uint64_t message_end_time = 0;    // ns
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

// Chunk compression. On an hour of 8 Hz telemetry (bench/recording_bench.cpp) zstd makes the
// file 2.7x smaller for 17 ms more CPU per hour, lz4 2.2x smaller for less CPU than none (fewer
// bytes to write).
enum class Compression { kNone, kZstd, kLz4 };

// "none", "zstd", "lz4".
std::string_view to_string(Compression compression);
// The inverse of to_string; nullopt for anything else.
std::optional<Compression> parse_compression(std::string_view name);

// The reader refuses a compressed Chunk that says it holds more than this (a decompression
// bomb, or a corrupt size).
inline constexpr std::uint64_t kMaxChunkUncompressedBytes = 256ull << 20;

// Level 3 writes a file 2 % smaller than level 1 for twice the extra CPU (same bench).
inline constexpr int kDefaultZstdLevel = 1;

// Assign the members you need (GCC 12 warns about designated initializers that leave
// members out).
struct WriterOptions {
  std::string profile = "helmtune";
  std::string library = default_library();
  // The open Chunk is written once its records reach this many bytes...
  std::uint64_t chunk_size = 64 * 1024;
  // ... or once its messages span this much log time (last - first log_time).
  std::chrono::milliseconds flush_interval{1000};
  // fsync(2) after every Chunk, Metadata and close (off only for tests and benchmarks).
  bool fsync = true;
  // With fsync: on a thread of the writer's own, so that a slow fsync (tens of ms on a busy
  // disk, more on an SD card) does not hold back the next write(2). A crash of the process
  // loses nothing written; a power cut, also what that thread had not yet synced. close()
  // fsyncs before it returns either way, and a failed fsync is thrown by the next flush(),
  // write_metadata() or close().
  bool background_fsync = false;
  Compression compression = Compression::kZstd;
  // zstd's level, [ZSTD_minCLevel(), ZSTD_maxCLevel()]; higher is smaller and slower.
  int zstd_level = kDefaultZstdLevel;
};

// Writes one MCAP file. Not thread-safe. Methods throw Error on I/O failure (after which the
// writer is closed; the file keeps what was written before), std::invalid_argument /
// std::length_error on arguments the format cannot hold (unknown ids, strings over 4 GiB),
// and std::logic_error when called while not open.
class Writer {
 public:
  Writer();
  ~Writer();  // close(), errors ignored
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  Writer(Writer&&) noexcept;
  Writer& operator=(Writer&&) noexcept;

  // Creates (truncates) `path` and writes the magic and the Header record.
  void open(const std::filesystem::path& path, WriterOptions options = {});
  bool is_open() const;
  const std::filesystem::path& path() const;

  // Writes a Schema record to the Data section and returns its id (1, 2, ...). Adding a schema
  // identical to an earlier one returns the earlier id.
  std::uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view data);
  // Writes a Channel record to the Data section and returns its id (0, 1, ...). schema_id is 0
  // (no schema) or an id from add_schema. Adding an identical channel returns the earlier id.
  std::uint16_t add_channel(std::string_view topic, std::string_view message_encoding,
                            std::uint16_t schema_id, const KeyValueMap& metadata = {});
  // Appends a Message record to the open Chunk; writes the Chunk when it is full or spans
  // flush_interval of log time.
  void write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                     std::uint64_t publish_time_ns, std::span<const std::uint8_t> data);
  // Writes a Metadata record to the Data section (outside Chunks, as the spec requires).
  void write_metadata(std::string_view name, const KeyValueMap& metadata);
  // Writes the open Chunk (if any) and fsyncs.
  void flush();
  // Writes the open Chunk, Data End, the Summary and Summary Offset sections, the Footer and
  // the closing magic; fsyncs and closes. No-op when not open.
  void close();

  // Bytes in the file so far (what a size-based rotation should look at).
  std::uint64_t bytes_written() const;
  // Bytes of Message records in the open, not yet written Chunk (before compression).
  std::uint64_t buffered_bytes() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

enum class ReadMode {
  // Use the Summary section (Footer, Chunk Indexes) if it is there and valid, otherwise scan
  // the Data section like kRecover (with a warning saying why).
  kAuto,
  // Scan the Data section from the start, stopping at the first incomplete or unframeable
  // record (a cut file) with a warning naming its offset; Chunks with a bad CRC are skipped.
  kRecover,
};

// Something wrong with the file that the reader worked around. offset: byte offset in the
// file of the record concerned; text says what happened and repeats the offset.
struct Warning {
  std::uint64_t offset = 0;
  std::string text;
};

// Where a Chunk is in the file (from its Chunk Index record, or found by scanning).
struct ChunkInfo {
  std::uint64_t offset = 0;  // of the Chunk record's opcode byte
  std::uint64_t length = 0;  // of the whole record (Message Index records not included)
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::string compression;            // as in the file: "", "zstd", "lz4", ...
  std::uint64_t compressed_size = 0;  // of the records as stored
  std::uint64_t uncompressed_size = 0;
};

class Reader;

// Messages of a Reader in log-time order (ties: file order). Loads only the Chunks that
// overlap the requested time range, and at any time only the Chunks whose time ranges
// overlap. The Reader must outlive the cursor and not be moved meanwhile.
class MessageCursor {
 public:
  // The next message, or nullopt at the end.
  std::optional<Message> next();
  // Chunks (and loose Message records) read from the file so far.
  std::size_t chunks_read() const { return chunks_read_; }

 private:
  friend class Reader;
  struct Pending {
    std::uint64_t log_time;
    std::uint64_t file_offset;  // of the Chunk or Message record
    std::uint64_t order;        // within the Chunk
    Message message;
  };
  MessageCursor(Reader* reader, std::uint64_t start_ns, std::uint64_t end_ns);
  void load(std::size_t block);

  Reader* reader_;
  std::uint64_t start_ns_;
  std::uint64_t end_ns_;
  std::size_t next_block_ = 0;
  std::size_t chunks_read_ = 0;
  std::vector<Pending> heap_;
};

// Reads an MCAP file. Never trusts a length or offset from the file: corrupted input gives
// warnings(), not crashes. Throws Error (naming the path) if the file cannot be read or does
// not start with the MCAP magic.
class Reader {
 public:
  Reader();
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  Reader(Reader&&) noexcept;
  Reader& operator=(Reader&&) noexcept;

  void open(const std::filesystem::path& path, ReadMode mode = ReadMode::kAuto);

  const Header& header() const;
  // By id.
  const std::map<std::uint16_t, Schema>& schemas() const;
  const std::map<std::uint16_t, Channel>& channels() const;
  // In file order.
  const std::vector<Metadata>& metadata() const;
  // From the Statistics record, or counted while scanning.
  const Statistics& statistics() const;
  // The usable Chunks (with a bad CRC found while scanning: left out), by start time.
  std::vector<ChunkInfo> chunks() const;
  // Whether the Summary section was used (false: the Data section was scanned).
  bool used_summary() const;
  // Everything worked around so far, including while reading messages.
  const std::vector<Warning>& warnings() const;

  // Messages with start_ns <= log_time <= end_ns.
  MessageCursor messages(std::uint64_t start_ns = 0,
                         std::uint64_t end_ns = std::numeric_limits<std::uint64_t>::max());
  // All of messages(start_ns, end_ns) at once.
  std::vector<Message> read_messages(
      std::uint64_t start_ns = 0, std::uint64_t end_ns = std::numeric_limits<std::uint64_t>::max());

 private:
  friend class MessageCursor;
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace helmtune::mcap
