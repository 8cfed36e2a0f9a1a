// The records of an MCAP file that was not closed (a process killed, a power cut, a full disk):
// a scan of the Data section from the Header on that hands every usable record to a sink in
// file order, including the complete records at the start of an uncompressed Chunk cut off by
// the end of the file. The Summary section, if any, is not read.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "helmtune/mcap/mcap.hpp"

namespace helmtune::mcap {

// What the scan finds, in file order. Any member may be empty (the event is then dropped).
struct SalvageSink {
  std::function<void(const Header&)> header;
  std::function<void(const Schema&)> schema;
  std::function<void(const Channel&)> channel;
  std::function<void(const Metadata&)> metadata;
  // Before the messages of a Chunk: its compression as in the file ("", "zstd", "lz4").
  std::function<void(const std::string& compression)> chunk;
  std::function<void(const Message&)> message;
};

// A Chunk that the file ends inside.
struct CutChunk {
  std::uint64_t offset = 0;              // of its opcode byte
  std::uint64_t record_bytes = 0;        // the whole record as its length says (prefix included)
  std::uint64_t present_bytes = 0;       // of those, in the file
  bool fields_complete = false;          // its fields up to the records are in the file
  std::string compression;               // as in the file (with fields_complete)
  std::uint64_t message_start_time = 0;  // as the Chunk says (with fields_complete)
  std::uint64_t message_end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint64_t records_present = 0;  // bytes of its (uncompressed) records in the file
  std::uint64_t records_used = 0;     // of those, in complete records
  std::uint64_t salvaged_messages = 0;
  std::uint64_t last_salvaged_log_time = 0;
};

// A complete Chunk whose records could not be used (bad CRC, size, compression).
struct SkippedChunk {
  std::uint64_t offset = 0;
  std::string compression;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::string reason;
};

struct SalvageReport {
  std::uint64_t file_bytes = 0;
  // The file ends with a Footer and the closing magic (it was closed).
  bool closed = false;
  // The scan reached a Data End (or Footer) record.
  bool data_end = false;
  // Where the usable records end and why the scan stopped there.
  std::uint64_t end_offset = 0;
  std::string end_reason;
  std::uint64_t schemas = 0;  // records handed to the sink
  std::uint64_t channels = 0;
  std::uint64_t metadata = 0;
  std::uint64_t chunks = 0;                                    // complete, usable Chunks
  std::map<std::string, std::uint64_t> chunks_by_compression;  // "none", "zstd", "lz4"
  std::uint64_t chunk_messages = 0;                            // messages in them
  std::uint64_t chunk_record_bytes = 0;                        // their uncompressed records
  std::uint64_t loose_messages = 0;                            // Message records outside Chunks
  std::uint64_t attachments = 0;                               // Attachment records (not handed on)
  std::vector<SkippedChunk> skipped;
  std::optional<CutChunk> cut;
  std::vector<Warning> warnings;

  std::uint64_t messages() const {
    return chunk_messages + loose_messages + (cut ? cut->salvaged_messages : 0);
  }
};

// Scans `path`. Throws Error (naming the path) if it cannot be read or does not start with
// the MCAP magic, and whatever the sink throws.
SalvageReport salvage(const std::filesystem::path& path, const SalvageSink& sink);

}  // namespace helmtune::mcap
