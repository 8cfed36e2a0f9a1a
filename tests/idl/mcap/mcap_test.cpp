// helmtune_mcap: round trip, file layout, crash recovery, the salvage scan, corruption,
// seeking, zstd and lz4 chunks, and a cross-check with the official @mcap/core TypeScript library
// both ways (tests/idl/mcap/ts/read_mcap.mjs, write_mcap.mjs).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "helmtune/mcap/crc32.hpp"
#include "helmtune/mcap/mcap.hpp"
#include "helmtune/mcap/salvage.hpp"
#include "helmtune/test_support/mcap_core.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/test_support/shell.hpp"

namespace mcap = helmtune::mcap;
namespace fs = std::filesystem;

namespace {

using helmtune::test_support::ensure_mcap_core;
using helmtune::test_support::have_program;
using helmtune::test_support::quote;
using helmtune::test_support::read_file;
using helmtune::test_support::run;

constexpr std::string_view kMagic{"\x89MCAP0\r\n", 8};

const char* const kTelemetryIdl =
    "module helmtune { module msg { struct Telemetry { double heading; double rudder; }; }; };";
const char* const kCommandIdl =
    "module helmtune { module msg { struct Command { unsigned long id; string verb; }; }; };";

constexpr std::size_t kMessages = 100;
constexpr std::uint64_t kT0 = 1'700'000'000'000'000'000ull;
constexpr std::uint64_t kStep = 10'000'000;  // 10 ms

std::uint64_t log_time(std::size_t i) { return kT0 + i * kStep; }

std::vector<std::uint8_t> payload(std::size_t i) {
  std::vector<std::uint8_t> out(10 + (i * 7) % 50);
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = static_cast<std::uint8_t>(i * 31 + k);
  return out;
}

// This test's scratch directory, removed with everything in it.
class TempDir : public helmtune::test_support::ScratchDir {
 public:
  TempDir() : ScratchDir("helmtune-mcap-test") {}
};

void write_file(const fs::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::uint64_t le64(std::string_view b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) {
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(b[at + i])) << (8 * i);
  }
  return v;
}

std::uint32_t le32(std::string_view b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) {
    v |= static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + i])) << (8 * i);
  }
  return v;
}

const mcap::KeyValueMap kTelemetryChannelMetadata{{"qos", "sensor"}, {"rate_hz", "8"}};
const mcap::KeyValueMap kSessionMetadata{{"vehicle", "charlie"}, {"config", "charlie.json"}};
const mcap::KeyValueMap kEndMetadata{{"reason", "operator"}};

// The sample file: 2 schemas, 3 channels, 100 messages (channel i % 3) in 3 Chunks of 40, 35
// and 25 messages, 2 Metadata records.
void write_sample(const fs::path& path, bool fsync = false,
                  mcap::Compression compression = mcap::Compression::kNone,
                  bool background_fsync = false) {
  mcap::WriterOptions options;
  options.chunk_size = 1 << 20;
  options.flush_interval = std::chrono::hours(1);
  options.fsync = fsync;
  options.background_fsync = background_fsync;
  options.compression = compression;
  mcap::Writer opened;
  opened.open(path, options);
  mcap::Writer writer = std::move(opened);  // an open writer moves with its syncing thread
  const std::uint16_t telemetry =
      writer.add_schema("helmtune::msg::Telemetry", "omgidl", kTelemetryIdl);
  const std::uint16_t command = writer.add_schema("helmtune::msg::Command", "omgidl", kCommandIdl);
  EXPECT_EQ(telemetry, 1);
  EXPECT_EQ(command, 2);
  EXPECT_EQ(writer.add_schema("helmtune::msg::Telemetry", "omgidl", kTelemetryIdl), telemetry);
  const std::array<std::uint16_t, 3> channels{
      writer.add_channel("helmtune/telemetry", "cdr", telemetry, kTelemetryChannelMetadata),
      writer.add_channel("helmtune/command", "cdr", command),
      writer.add_channel("helmtune/status", "cdr", telemetry)};
  EXPECT_EQ(channels[0], 0);
  EXPECT_EQ(channels[2], 2);
  writer.write_metadata("session", kSessionMetadata);
  for (std::size_t i = 0; i < kMessages; ++i) {
    const std::vector<std::uint8_t> data = payload(i);
    writer.write_message(channels[i % 3], static_cast<std::uint32_t>(i / 3), log_time(i),
                         log_time(i) - 1000, data);
    if (i == 39 || i == 74) writer.flush();
  }
  writer.write_metadata("end", kEndMetadata);
  writer.close();
  EXPECT_FALSE(writer.is_open());
}

void expect_sample_message(const mcap::Message& m, std::size_t i) {
  EXPECT_EQ(m.channel_id, i % 3) << i;
  EXPECT_EQ(m.sequence, i / 3) << i;
  EXPECT_EQ(m.log_time, log_time(i)) << i;
  EXPECT_EQ(m.publish_time, log_time(i) - 1000) << i;
  EXPECT_EQ(m.data, payload(i)) << i;
}

bool has_warning(const mcap::Reader& reader, std::string_view text, std::uint64_t offset) {
  for (const mcap::Warning& w : reader.warnings()) {
    if (w.offset == offset && w.text.find(text) != std::string::npos) return true;
  }
  return false;
}

std::string all_warnings(const mcap::Reader& reader) {
  std::string out;
  for (const mcap::Warning& w : reader.warnings()) out += "\n  " + w.text;
  return out;
}

TEST(McapCrc32, StandardCheckValues) {
  EXPECT_EQ(mcap::crc32(std::string_view("123456789")), 0xCBF43926u);
  EXPECT_EQ(mcap::crc32(std::string_view("")), 0u);
  EXPECT_EQ(mcap::crc32(std::string_view("The quick brown fox jumps over the lazy dog")),
            0x414FA339u);
  mcap::Crc32 crc;
  crc.update(std::string_view("1234"));
  crc.update(std::string_view("56789"));
  EXPECT_EQ(crc.value(), 0xCBF43926u);
}

TEST(McapRoundTrip, SchemasChannelsMessagesAndMetadata) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path);

  mcap::Reader reader;
  reader.open(path);
  EXPECT_TRUE(reader.used_summary());
  EXPECT_TRUE(reader.warnings().empty()) << all_warnings(reader);
  EXPECT_EQ(reader.header().profile, "helmtune");
  EXPECT_EQ(reader.header().library, mcap::default_library());
  EXPECT_EQ(mcap::default_library().rfind("helmtune ", 0), 0u);

  ASSERT_EQ(reader.schemas().size(), 2u);
  const mcap::Schema& telemetry = reader.schemas().at(1);
  EXPECT_EQ(telemetry.name, "helmtune::msg::Telemetry");
  EXPECT_EQ(telemetry.encoding, "omgidl");
  EXPECT_EQ(telemetry.data, kTelemetryIdl);
  EXPECT_EQ(reader.schemas().at(2).name, "helmtune::msg::Command");
  EXPECT_EQ(reader.schemas().at(2).data, kCommandIdl);

  ASSERT_EQ(reader.channels().size(), 3u);
  const mcap::Channel& ch0 = reader.channels().at(0);
  EXPECT_EQ(ch0.topic, "helmtune/telemetry");
  EXPECT_EQ(ch0.message_encoding, "cdr");
  EXPECT_EQ(ch0.schema_id, 1);
  EXPECT_EQ(ch0.metadata, kTelemetryChannelMetadata);
  EXPECT_EQ(reader.channels().at(1).topic, "helmtune/command");
  EXPECT_EQ(reader.channels().at(1).schema_id, 2);
  EXPECT_TRUE(reader.channels().at(1).metadata.empty());
  EXPECT_EQ(reader.channels().at(2).schema_id, 1);

  ASSERT_EQ(reader.metadata().size(), 2u);
  EXPECT_EQ(reader.metadata()[0].name, "session");
  EXPECT_EQ(reader.metadata()[0].metadata, kSessionMetadata);
  EXPECT_EQ(reader.metadata()[1].name, "end");
  EXPECT_EQ(reader.metadata()[1].metadata, kEndMetadata);

  const std::vector<mcap::Message> messages = reader.read_messages();
  ASSERT_EQ(messages.size(), kMessages);
  for (std::size_t i = 0; i < kMessages; ++i) expect_sample_message(messages[i], i);
  EXPECT_TRUE(reader.warnings().empty()) << all_warnings(reader);
}

TEST(McapRoundTrip, SummaryStatistics) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path);
  mcap::Reader reader;
  reader.open(path);
  const mcap::Statistics& st = reader.statistics();
  EXPECT_EQ(st.message_count, 100u);
  EXPECT_EQ(st.schema_count, 2u);
  EXPECT_EQ(st.channel_count, 3u);
  EXPECT_EQ(st.attachment_count, 0u);
  EXPECT_EQ(st.metadata_count, 2u);
  EXPECT_EQ(st.chunk_count, 3u);
  EXPECT_EQ(st.message_start_time, log_time(0));
  EXPECT_EQ(st.message_end_time, log_time(99));
  const std::map<std::uint16_t, std::uint64_t> counts{{0, 34}, {1, 33}, {2, 33}};
  EXPECT_EQ(st.channel_message_counts, counts);

  const std::vector<mcap::ChunkInfo> chunks = reader.chunks();
  ASSERT_EQ(chunks.size(), 3u);
  EXPECT_EQ(chunks[0].message_start_time, log_time(0));
  EXPECT_EQ(chunks[0].message_end_time, log_time(39));
  EXPECT_EQ(chunks[1].message_start_time, log_time(40));
  EXPECT_EQ(chunks[1].message_end_time, log_time(74));
  EXPECT_EQ(chunks[2].message_start_time, log_time(75));
  EXPECT_EQ(chunks[2].message_end_time, log_time(99));
  EXPECT_LT(chunks[0].offset + chunks[0].length, chunks[1].offset);
}

TEST(McapFile, MagicAtBothEndsAndFooterPointsToSummary) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path);
  const std::string b = read_file(path);
  ASSERT_GT(b.size(), 100u);
  EXPECT_EQ(b.substr(0, 8), kMagic);
  EXPECT_EQ(b.substr(b.size() - 8), kMagic);
  EXPECT_EQ(b[8], '\x01');  // Header

  // Footer: opcode 0x02, length 20, summary_start, summary_offset_start, summary_crc.
  const std::size_t footer = b.size() - 8 - 29;
  EXPECT_EQ(b[footer], '\x02');
  EXPECT_EQ(le64(b, footer + 1), 20u);
  const std::uint64_t summary_start = le64(b, footer + 9);
  const std::uint64_t summary_offset_start = le64(b, footer + 17);
  const std::uint32_t summary_crc = le32(b, footer + 25);
  ASSERT_LT(summary_start, summary_offset_start);
  ASSERT_LT(summary_offset_start, footer);
  // Data End (opcode 0x0F, 4-byte CRC) right before the Summary, which starts with a Schema.
  EXPECT_EQ(b[summary_start - 13], '\x0F');
  EXPECT_EQ(le64(b, summary_start - 12), 4u);
  const std::uint32_t data_crc = le32(b, summary_start - 4);
  EXPECT_EQ(data_crc, mcap::crc32(std::string_view(b).substr(0, summary_start - 13)));
  EXPECT_EQ(b[summary_start], '\x03');
  EXPECT_EQ(b[summary_offset_start], '\x0E');
  EXPECT_EQ(summary_crc,
            mcap::crc32(std::string_view(b).substr(summary_start, footer + 25 - summary_start)));

  // Summary Offset records: one per group (Schema, Channel, Chunk Index, Metadata Index,
  // Statistics), each pointing to a record of its opcode inside the Summary.
  std::size_t at = summary_offset_start;
  std::vector<int> groups;
  while (at < footer) {
    ASSERT_EQ(b[at], '\x0E');
    const std::uint64_t len = le64(b, at + 1);
    ASSERT_EQ(len, 17u);
    const int op = static_cast<unsigned char>(b[at + 9]);
    const std::uint64_t start = le64(b, at + 10);
    const std::uint64_t length = le64(b, at + 18);
    EXPECT_GE(start, summary_start);
    EXPECT_LE(start + length, summary_offset_start);
    EXPECT_EQ(static_cast<unsigned char>(b[start]), op);
    groups.push_back(op);
    at += 9 + len;
  }
  EXPECT_EQ(at, footer);
  EXPECT_EQ(groups, (std::vector<int>{0x03, 0x04, 0x08, 0x0D, 0x0B}));
}

TEST(McapRecover, CompleteFileScansToTheSameResult) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path);
  mcap::Reader reader;
  reader.open(path, mcap::ReadMode::kRecover);
  EXPECT_FALSE(reader.used_summary());
  EXPECT_TRUE(reader.warnings().empty()) << all_warnings(reader);
  EXPECT_EQ(reader.schemas().size(), 2u);
  EXPECT_EQ(reader.channels().size(), 3u);
  EXPECT_EQ(reader.channels().at(0).metadata, kTelemetryChannelMetadata);
  ASSERT_EQ(reader.metadata().size(), 2u);
  EXPECT_EQ(reader.metadata()[1].metadata, kEndMetadata);
  EXPECT_EQ(reader.statistics().message_count, 100u);
  EXPECT_EQ(reader.statistics().chunk_count, 3u);
  EXPECT_EQ(reader.statistics().message_end_time, log_time(99));
  const std::vector<mcap::Message> messages = reader.read_messages();
  ASSERT_EQ(messages.size(), kMessages);
  for (std::size_t i = 0; i < kMessages; ++i) expect_sample_message(messages[i], i);
}

// Cuts the sample file at `cut` bytes and checks that both read modes give exactly the
// messages of the Chunks that are complete before the cut.
void check_cut(const fs::path& full, const std::string& bytes,
               const std::vector<mcap::ChunkInfo>& chunks, std::size_t cut) {
  SCOPED_TRACE("cut at " + std::to_string(cut) + " of " + std::to_string(bytes.size()));
  const fs::path path = full.parent_path() / "cut.mcap";
  write_file(path, std::string_view(bytes).substr(0, cut));
  const std::array<std::size_t, 3> per_chunk{40, 35, 25};
  std::size_t expected = 0;
  std::optional<std::uint64_t> cut_chunk;
  for (std::size_t c = 0; c < chunks.size(); ++c) {
    if (chunks[c].offset + chunks[c].length <= cut) {
      expected += per_chunk[c];
    } else if (chunks[c].offset < cut && !cut_chunk) {
      cut_chunk = chunks[c].offset;
    }
  }
  for (mcap::ReadMode mode : {mcap::ReadMode::kRecover, mcap::ReadMode::kAuto}) {
    mcap::Reader reader;
    reader.open(path, mode);
    EXPECT_FALSE(reader.used_summary());
    ASSERT_FALSE(reader.warnings().empty());
    bool names_offset = false;
    for (const mcap::Warning& w : reader.warnings()) {
      EXPECT_LE(w.offset, cut) << w.text;
      if (w.text.find("offset " + std::to_string(w.offset)) != std::string::npos) {
        names_offset = true;
      }
    }
    EXPECT_TRUE(names_offset) << all_warnings(reader);
    if (cut_chunk) {
      EXPECT_TRUE(
          has_warning(reader, "truncated at offset " + std::to_string(*cut_chunk), *cut_chunk))
          << all_warnings(reader);
    }
    EXPECT_EQ(reader.statistics().message_count, expected);
    const std::vector<mcap::Message> messages = reader.read_messages();
    ASSERT_EQ(messages.size(), expected);
    for (std::size_t i = 0; i < expected; ++i) expect_sample_message(messages[i], i);
    if (cut >= chunks[0].offset) {  // every Schema and Channel record precedes the Chunks
      EXPECT_EQ(reader.schemas().size(), 2u);
      EXPECT_EQ(reader.channels().size(), 3u);
    }
  }
}

TEST(McapRecover, TruncatedAtEvery97thByteReadsTheCompleteChunksOnly) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path);
  const std::string bytes = read_file(path);
  mcap::Reader full;
  full.open(path);
  const std::vector<mcap::ChunkInfo> chunks = full.chunks();
  ASSERT_EQ(chunks.size(), 3u);
  std::size_t cuts = 0;
  for (std::size_t cut = 8; cut < bytes.size(); cut += 97) {
    check_cut(path, bytes, chunks, cut);
    ++cuts;
  }
  EXPECT_GT(cuts, 30u);
}

TEST(McapRecover, TruncatedInsideTheLastChunk) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path);
  const std::string bytes = read_file(path);
  mcap::Reader full;
  full.open(path);
  const std::vector<mcap::ChunkInfo> chunks = full.chunks();
  ASSERT_EQ(chunks.size(), 3u);
  const mcap::ChunkInfo& last = chunks[2];
  for (std::uint64_t cut = last.offset; cut <= last.offset + last.length; cut += 13) {
    check_cut(path, bytes, chunks, static_cast<std::size_t>(cut));
  }
  // One byte short of complete, and exactly complete.
  check_cut(path, bytes, chunks, static_cast<std::size_t>(last.offset + last.length - 1));
  check_cut(path, bytes, chunks, static_cast<std::size_t>(last.offset + last.length));
}

// What mcap::salvage hands on, in order.
struct Salvaged {
  std::vector<mcap::Schema> schemas;
  std::vector<mcap::Channel> channels;
  std::vector<mcap::Metadata> metadata;
  std::vector<std::string> chunks;  // compression per Chunk announced
  std::vector<mcap::Message> messages;
  mcap::SalvageReport report;
};

Salvaged salvage_file(const fs::path& path) {
  Salvaged out;
  mcap::SalvageSink sink;
  sink.schema = [&](const mcap::Schema& s) { out.schemas.push_back(s); };
  sink.channel = [&](const mcap::Channel& c) { out.channels.push_back(c); };
  sink.metadata = [&](const mcap::Metadata& m) { out.metadata.push_back(m); };
  sink.chunk = [&](const std::string& c) { out.chunks.push_back(c); };
  sink.message = [&](const mcap::Message& m) { out.messages.push_back(m); };
  out.report = mcap::salvage(path, sink);
  return out;
}

// The uncompressed sample cut anywhere: the messages of the complete Chunks and, of the cut
// Chunk, exactly those whose records end before the cut, in file order.
TEST(McapSalvage, CutAnywhereGivesEveryCompleteRecord) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path);
  const std::string bytes = read_file(path);
  mcap::Reader full;
  full.open(path);
  const std::vector<mcap::ChunkInfo> chunks = full.chunks();
  ASSERT_EQ(chunks.size(), 3u);
  // Where each message's record ends: a Chunk's records start after its 40 bytes of fields.
  std::vector<std::uint64_t> record_end(kMessages);
  const std::array<std::size_t, 3> first{0, 40, 75};
  for (std::size_t c = 0; c < 3; ++c) {
    std::uint64_t at = chunks[c].offset + 9 + 40;
    for (std::size_t i = first[c]; i < (c < 2 ? first[c + 1] : kMessages); ++i) {
      at += 9 + 22 + payload(i).size();
      record_end[i] = at;
    }
    ASSERT_EQ(at, chunks[c].offset + chunks[c].length) << c;
  }
  const Salvaged whole = salvage_file(path);
  EXPECT_TRUE(whole.report.closed);
  EXPECT_TRUE(whole.report.data_end);
  EXPECT_EQ(whole.report.chunks, 3u);
  EXPECT_EQ(whole.report.chunk_messages, kMessages);
  EXPECT_EQ(whole.metadata.size(), 2u);

  const fs::path cut_path = dir.file("cut.mcap");
  std::size_t partial = 0;
  for (std::size_t cut = 8; cut < bytes.size(); cut += 31) {
    SCOPED_TRACE("cut at " + std::to_string(cut));
    write_file(cut_path, std::string_view(bytes).substr(0, cut));
    const Salvaged s = salvage_file(cut_path);
    std::size_t expected = 0;
    while (expected < kMessages && record_end[expected] <= cut) ++expected;
    ASSERT_EQ(s.messages.size(), expected);
    for (std::size_t i = 0; i < expected; ++i) expect_sample_message(s.messages[i], i);
    EXPECT_EQ(s.report.messages(), expected);
    EXPECT_FALSE(s.report.closed);
    std::size_t complete = 0;
    for (std::size_t c = 0; c < 3; ++c) {
      if (chunks[c].offset + chunks[c].length <= cut) ++complete;
    }
    EXPECT_EQ(s.report.chunks, complete);
    if (s.report.cut) {
      EXPECT_EQ(s.report.cut->offset, chunks[complete].offset);
      EXPECT_EQ(s.report.cut->present_bytes, cut - chunks[complete].offset);
      EXPECT_EQ(s.report.end_offset, chunks[complete].offset);
      if (s.report.cut->salvaged_messages > 0) ++partial;
    }
    if (cut >= chunks[0].offset) {
      EXPECT_EQ(s.schemas.size(), 2u);
      EXPECT_EQ(s.channels.size(), 3u);
    }
  }
  EXPECT_GT(partial, 20u);
}

// A cut compressed Chunk gives nothing, and says what it was.
TEST(McapSalvage, CutCompressedChunkIsNamed) {
  TempDir dir;
  for (const mcap::Compression compression : {mcap::Compression::kZstd, mcap::Compression::kLz4}) {
    const fs::path path = dir.file("sample.mcap");
    write_sample(path, false, compression);
    mcap::Reader full;
    full.open(path);
    const mcap::ChunkInfo middle = full.chunks().at(1);
    const fs::path cut = dir.file("cut.mcap");
    write_file(cut, std::string_view(read_file(path)).substr(0, middle.offset + middle.length / 2));
    const Salvaged s = salvage_file(cut);
    ASSERT_EQ(s.messages.size(), 40u);
    ASSERT_TRUE(s.report.cut.has_value());
    EXPECT_TRUE(s.report.cut->fields_complete);
    EXPECT_EQ(s.report.cut->compression, std::string(mcap::to_string(compression)));
    EXPECT_EQ(s.report.cut->message_start_time, middle.message_start_time);
    EXPECT_EQ(s.report.cut->message_end_time, middle.message_end_time);
    EXPECT_EQ(s.report.cut->uncompressed_size, middle.uncompressed_size);
    EXPECT_EQ(s.report.cut->salvaged_messages, 0u);
    EXPECT_EQ(s.chunks, std::vector<std::string>{std::string(mcap::to_string(compression))});
  }
}

// Damage anywhere: a clean error or a report, never more messages than the Reader's scan
// finds unless a cut Chunk's records were salvaged.
TEST(McapSalvage, GarbageNeverCrashes) {
  TempDir dir;
  for (const mcap::Compression compression : {mcap::Compression::kNone, mcap::Compression::kZstd}) {
    const fs::path path = dir.file("sample.mcap");
    write_sample(path, false, compression);
    const std::string clean = read_file(path);
    const fs::path bad = dir.file("bad.mcap");
    std::uint32_t seed = 777;
    for (int round = 0; round < 300; ++round) {
      std::string bytes = clean;
      for (int k = 0; k < 3; ++k) {
        seed = seed * 1664525u + 1013904223u;
        const std::size_t at = 8 + seed % (bytes.size() - 8);
        seed = seed * 1664525u + 1013904223u;
        bytes[at] = static_cast<char>(seed >> 24);
      }
      seed = seed * 1664525u + 1013904223u;
      if (round % 3 == 0) bytes.resize(8 + seed % (bytes.size() - 8));
      write_file(bad, bytes);
      try {
        const Salvaged s = salvage_file(bad);
        mcap::Reader reader;
        reader.open(bad, mcap::ReadMode::kRecover);
        const std::uint64_t salvaged = s.report.cut ? s.report.cut->salvaged_messages : 0;
        EXPECT_EQ(s.report.messages(), s.messages.size());
        EXPECT_EQ(s.messages.size() - salvaged, reader.statistics().message_count) << round;
      } catch (const mcap::Error&) {
        // A header broken beyond use is a clean error.
      }
    }
  }
}

TEST(McapCorrupt, FlippedByteInAChunkIsACrcMismatchAndTheOtherChunksRead) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path);
  std::string bytes = read_file(path);
  std::vector<mcap::ChunkInfo> chunks;
  {
    mcap::Reader full;
    full.open(path);
    chunks = full.chunks();
  }
  ASSERT_EQ(chunks.size(), 3u);
  const std::uint64_t bad = chunks[1].offset;
  bytes[bad + chunks[1].length / 2] ^= 0x10;
  const fs::path corrupt = dir.file("corrupt.mcap");
  write_file(corrupt, bytes);

  for (mcap::ReadMode mode : {mcap::ReadMode::kAuto, mcap::ReadMode::kRecover}) {
    mcap::Reader reader;
    reader.open(corrupt, mode);
    EXPECT_EQ(reader.used_summary(), mode == mcap::ReadMode::kAuto);
    const std::vector<mcap::Message> messages = reader.read_messages();
    ASSERT_EQ(messages.size(), 65u);
    for (std::size_t i = 0; i < 40; ++i) expect_sample_message(messages[i], i);
    for (std::size_t i = 40; i < 65; ++i) expect_sample_message(messages[i], i + 35);
    EXPECT_TRUE(has_warning(reader, "CRC mismatch in Chunk at offset " + std::to_string(bad), bad))
        << all_warnings(reader);
    EXPECT_EQ(reader.warnings().size(), 1u) << all_warnings(reader);
    if (mode == mcap::ReadMode::kRecover) {
      EXPECT_EQ(reader.statistics().message_count, 65u);
      EXPECT_EQ(reader.chunks().size(), 2u);
    }
  }
}

TEST(McapCorrupt, NotAnMcapFileIsAClearError) {
  TempDir dir;
  const fs::path text = dir.file("notes.txt");
  write_file(text, "heading 90, rudder 3 -- not a log\n");
  mcap::Reader reader;
  try {
    reader.open(text);
    FAIL() << "no exception";
  } catch (const mcap::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(text.string()), std::string::npos) << what;
    EXPECT_NE(what.find("not an MCAP file: bad magic at offset 0"), std::string::npos) << what;
  }
  const fs::path empty = dir.file("empty.mcap");
  write_file(empty, "");
  EXPECT_THROW(reader.open(empty), mcap::Error);
  EXPECT_THROW(reader.open(dir.file("missing.mcap")), mcap::Error);

  const fs::path sample = dir.file("sample.mcap");
  write_sample(sample);
  std::string bytes = read_file(sample);
  bytes[1] = 'X';
  write_file(sample, bytes);
  EXPECT_THROW(reader.open(sample), mcap::Error);
}

TEST(McapCorrupt, UnknownOpcodeRecordIsSkippedWithAWarning) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path);
  std::string bytes = read_file(path);
  // After the Header: a record of opcode 0x42 with 5 bytes of content.
  const std::size_t header_end = 8 + 9 + le64(bytes, 9);
  std::string unknown("\x42", 1);
  unknown += std::string("\x05\0\0\0\0\0\0\0", 8) + "abcde";
  bytes.insert(header_end, unknown);
  const fs::path odd = dir.file("odd.mcap");
  write_file(odd, bytes);

  mcap::Reader reader;
  reader.open(odd, mcap::ReadMode::kRecover);
  EXPECT_TRUE(has_warning(reader, "unknown opcode 0x42 at offset " + std::to_string(header_end),
                          header_end))
      << all_warnings(reader);
  EXPECT_EQ(reader.warnings().size(), 1u) << all_warnings(reader);
  EXPECT_EQ(reader.read_messages().size(), kMessages);
  EXPECT_EQ(reader.channels().size(), 3u);

  // The Summary's offsets are now 14 bytes off: the automatic mode must not crash.
  mcap::Reader automatic;
  automatic.open(odd);
  EXPECT_LE(automatic.read_messages().size(), kMessages);
}

TEST(McapCorrupt, GarbageNeverCrashes) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path);
  const std::string clean = read_file(path);
  const fs::path bad = dir.file("bad.mcap");
  std::uint32_t seed = 12345;
  for (int round = 0; round < 200; ++round) {
    std::string bytes = clean;
    for (int k = 0; k < 4; ++k) {
      seed = seed * 1664525u + 1013904223u;
      const std::size_t at = 8 + seed % (bytes.size() - 8);
      seed = seed * 1664525u + 1013904223u;
      bytes[at] = static_cast<char>(seed >> 24);
    }
    write_file(bad, bytes);
    for (mcap::ReadMode mode : {mcap::ReadMode::kAuto, mcap::ReadMode::kRecover}) {
      try {
        mcap::Reader reader;
        reader.open(bad, mode);
        EXPECT_LE(reader.read_messages().size(), kMessages);
      } catch (const mcap::Error&) {
        // A header broken beyond use is a clean error.
      }
    }
  }
}

TEST(McapSeek, FirstMessageAtOrAfterTheStartTimeReadingOnlyItsChunk) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path);
  mcap::Reader reader;
  reader.open(path);
  ASSERT_TRUE(reader.used_summary());

  mcap::MessageCursor cursor = reader.messages(log_time(50) - 1);
  std::optional<mcap::Message> first = cursor.next();
  ASSERT_TRUE(first);
  expect_sample_message(*first, 50);
  EXPECT_EQ(cursor.chunks_read(), 1u);  // the second Chunk only
  std::size_t rest = 0;
  while (cursor.next()) ++rest;
  EXPECT_EQ(rest, 49u);
  EXPECT_EQ(cursor.chunks_read(), 2u);

  mcap::MessageCursor exact = reader.messages(log_time(75));
  first = exact.next();
  ASSERT_TRUE(first);
  expect_sample_message(*first, 75);
  EXPECT_EQ(exact.chunks_read(), 1u);

  mcap::MessageCursor after = reader.messages(log_time(99) + 1);
  EXPECT_FALSE(after.next());
  EXPECT_EQ(after.chunks_read(), 0u);

  const std::vector<mcap::Message> window = reader.read_messages(log_time(30), log_time(45));
  ASSERT_EQ(window.size(), 16u);
  expect_sample_message(window.front(), 30);
  expect_sample_message(window.back(), 45);
}

TEST(McapSeek, InterleavedChunksComeOutInLogTimeOrder) {
  TempDir dir;
  const fs::path path = dir.file("interleaved.mcap");
  {
    mcap::WriterOptions options;
    options.chunk_size = 1 << 20;
    options.flush_interval = std::chrono::hours(1);
    options.fsync = false;
    mcap::Writer writer;
    writer.open(path, options);
    const std::uint16_t ch = writer.add_channel("t", "cdr", 0);
    // Chunk 1: times 0, 20, 40, ...; Chunk 2: 10, 30, 50, ... (overlapping ranges).
    for (std::uint64_t t = 0; t < 200; t += 20) writer.write_message(ch, 0, t, t, {});
    writer.flush();
    for (std::uint64_t t = 10; t < 200; t += 20) writer.write_message(ch, 1, t, t, {});
    writer.close();
  }
  for (mcap::ReadMode mode : {mcap::ReadMode::kAuto, mcap::ReadMode::kRecover}) {
    mcap::Reader reader;
    reader.open(path, mode);
    const std::vector<mcap::Message> messages = reader.read_messages(35);
    ASSERT_EQ(messages.size(), 16u);
    for (std::size_t i = 0; i < messages.size(); ++i) {
      EXPECT_EQ(messages[i].log_time, 40 + 10 * i);
    }
  }
}

TEST(McapWriter, ChunksCloseOnSizeAndLogTimeAndAreReadableBeforeClose) {
  TempDir dir;
  const fs::path path = dir.file("live.mcap");
  mcap::WriterOptions options;
  options.chunk_size = 1000;  // of records before compression
  options.flush_interval = std::chrono::milliseconds(100);
  options.compression = mcap::Compression::kNone;  // the sizes below are the records' own
  mcap::Writer writer;
  writer.open(path, options);
  const std::uint16_t ch = writer.add_channel("helmtune/telemetry", "cdr", 0);
  const std::vector<std::uint8_t> small(4, 0xAB);
  // 10 ms apart: a Chunk spans 100 ms of log time, so it closes with its 11th message.
  for (std::size_t i = 0; i < 11; ++i) {
    writer.write_message(ch, static_cast<std::uint32_t>(i), i * kStep, i * kStep, small);
  }
  EXPECT_EQ(writer.buffered_bytes(), 0u);
  const std::uint64_t after_first = writer.bytes_written();
  EXPECT_EQ(after_first, fs::file_size(path));
  // A Message record with 100 bytes of data is 9 + 22 + 100 = 131 bytes: 8 fill a Chunk.
  const std::vector<std::uint8_t> big(100, 0xCD);
  for (std::size_t i = 0; i < 7; ++i) writer.write_message(ch, 0, 200 * kStep, 0, big);
  EXPECT_EQ(writer.buffered_bytes(), 7u * 131u);
  EXPECT_EQ(writer.bytes_written(), after_first);
  writer.write_message(ch, 0, 200 * kStep, 0, big);
  EXPECT_EQ(writer.buffered_bytes(), 0u);
  EXPECT_GT(writer.bytes_written(), after_first + 8 * 131);
  writer.write_message(ch, 0, 201 * kStep, 0, big);  // stays in the open Chunk

  // What a crash now would leave: two complete Chunks.
  {
    mcap::Reader reader;
    reader.open(path);
    EXPECT_FALSE(reader.used_summary());
    EXPECT_EQ(reader.statistics().message_count, 19u);
    EXPECT_EQ(reader.chunks().size(), 2u);
    EXPECT_EQ(reader.channels().size(), 1u);
  }
  writer.close();
  mcap::Reader reader;
  reader.open(path);
  EXPECT_TRUE(reader.used_summary());
  EXPECT_EQ(reader.statistics().message_count, 20u);
  EXPECT_EQ(reader.statistics().chunk_count, 3u);
}

// fsync on the writer's own thread: byte for byte the file an fsync in line writes, and
// what a process killed after a flush() leaves has every flushed Chunk.
TEST(McapWriter, BackgroundFsyncWritesTheSameFileAndAKillKeepsTheFlushedChunks) {
  TempDir dir;
  write_sample(dir.file("inline.mcap"), /*fsync=*/true, mcap::Compression::kZstd);
  write_sample(dir.file("background.mcap"), /*fsync=*/true, mcap::Compression::kZstd,
               /*background_fsync=*/true);
  const std::string inline_bytes = read_file(dir.file("inline.mcap"));
  ASSERT_GT(inline_bytes.size(), 1000u);
  EXPECT_EQ(read_file(dir.file("background.mcap")), inline_bytes);

  const fs::path cut = dir.file("killed.mcap");
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipe_fds[0]);
    mcap::WriterOptions options;
    options.background_fsync = true;
    options.flush_interval = std::chrono::hours(1);
    mcap::Writer writer;
    writer.open(cut, options);
    const std::uint16_t ch = writer.add_channel("helmtune/telemetry", "cdr", 0);
    for (std::uint32_t i = 0; i < 300; ++i) {
      writer.write_message(ch, i, i * kStep, i * kStep, payload(i));
      if (i % 100 == 99) writer.flush();
    }
    writer.write_message(ch, 300, 300 * kStep, 300 * kStep, payload(300));  // not flushed
    const char done = 'x';
    (void)!::write(pipe_fds[1], &done, 1);
    for (;;) ::pause();
  }
  ::close(pipe_fds[1]);
  char done = 0;
  ASSERT_EQ(::read(pipe_fds[0], &done, 1), 1);
  ::close(pipe_fds[0]);
  ::kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  mcap::Reader reader;
  reader.open(cut);
  EXPECT_FALSE(reader.used_summary());
  const std::vector<mcap::Message> messages = reader.read_messages();
  ASSERT_EQ(messages.size(), 300u);
  for (std::uint32_t i = 0; i < 300; ++i) {
    EXPECT_EQ(messages[i].sequence, i);
    EXPECT_EQ(messages[i].data, payload(i));
  }
}

// ---- Chunk compression ----

std::string compression_name(const ::testing::TestParamInfo<mcap::Compression>& info) {
  return std::string(mcap::to_string(info.param));
}

// The string a Chunk of this compression carries.
std::string spec_string(mcap::Compression c) {
  return c == mcap::Compression::kNone ? "" : std::string(mcap::to_string(c));
}

class McapCompression : public ::testing::TestWithParam<mcap::Compression> {};

INSTANTIATE_TEST_SUITE_P(Each, McapCompression,
                         ::testing::Values(mcap::Compression::kNone, mcap::Compression::kZstd,
                                           mcap::Compression::kLz4),
                         compression_name);

TEST(McapCompressionNames, ParseAndPrint) {
  EXPECT_EQ(mcap::to_string(mcap::Compression::kNone), "none");
  EXPECT_EQ(mcap::to_string(mcap::Compression::kZstd), "zstd");
  EXPECT_EQ(mcap::to_string(mcap::Compression::kLz4), "lz4");
  EXPECT_EQ(mcap::parse_compression("zstd"), mcap::Compression::kZstd);
  EXPECT_EQ(mcap::parse_compression("lz4"), mcap::Compression::kLz4);
  EXPECT_EQ(mcap::parse_compression("none"), mcap::Compression::kNone);
  EXPECT_EQ(mcap::parse_compression(""), std::nullopt);
  EXPECT_EQ(mcap::parse_compression("ZSTD"), std::nullopt);
  EXPECT_EQ(mcap::WriterOptions{}.compression, mcap::Compression::kZstd);
  EXPECT_LE(mcap::WriterOptions{}.zstd_level, 3);
}

TEST_P(McapCompression, EveryMessageComesBackInBothReadModes) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path, false, GetParam());
  for (mcap::ReadMode mode : {mcap::ReadMode::kAuto, mcap::ReadMode::kRecover}) {
    SCOPED_TRACE(mode == mcap::ReadMode::kAuto ? "kAuto" : "kRecover");
    mcap::Reader reader;
    reader.open(path, mode);
    EXPECT_EQ(reader.used_summary(), mode == mcap::ReadMode::kAuto);
    EXPECT_EQ(reader.schemas().size(), 2u);
    EXPECT_EQ(reader.channels().size(), 3u);
    ASSERT_EQ(reader.metadata().size(), 2u);
    EXPECT_EQ(reader.metadata()[0].metadata, kSessionMetadata);
    EXPECT_EQ(reader.statistics().message_count, kMessages);
    const std::vector<mcap::ChunkInfo> chunks = reader.chunks();
    ASSERT_EQ(chunks.size(), 3u);
    const std::array<std::size_t, 3> per_chunk{40, 35, 25};
    for (std::size_t c = 0; c < chunks.size(); ++c) {
      EXPECT_EQ(chunks[c].compression, spec_string(GetParam())) << c;
      std::uint64_t records = 0;
      for (std::size_t k = 0; k < per_chunk[c]; ++k) {
        const std::size_t i = (c == 0 ? 0 : c == 1 ? 40 : 75) + k;
        records += 9 + 22 + payload(i).size();  // Message record: prefix, fields, data
      }
      EXPECT_EQ(chunks[c].uncompressed_size, records) << c;
      if (GetParam() == mcap::Compression::kNone) {
        EXPECT_EQ(chunks[c].compressed_size, records) << c;
      } else {
        EXPECT_LT(chunks[c].compressed_size, records * 3 / 4) << c;
      }
    }
    const std::vector<mcap::Message> messages = reader.read_messages();
    ASSERT_EQ(messages.size(), kMessages);
    for (std::size_t i = 0; i < kMessages; ++i) expect_sample_message(messages[i], i);
    EXPECT_TRUE(reader.warnings().empty()) << all_warnings(reader);
  }
}

TEST_P(McapCompression, ChunkRecordCarriesTheCompressionSizeAndCrc) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path, false, GetParam());
  const std::string b = read_file(path);
  mcap::Reader reader;
  reader.open(path);
  const mcap::ChunkInfo first = reader.chunks().at(0);
  // Chunk content: start, end, uncompressed_size, uncompressed_crc, compression, records.
  const std::size_t at = static_cast<std::size_t>(first.offset) + 9;
  EXPECT_EQ(b[first.offset], '\x06');
  EXPECT_EQ(le64(b, at), log_time(0));
  EXPECT_EQ(le64(b, at + 8), log_time(39));
  EXPECT_EQ(le64(b, at + 16), first.uncompressed_size);
  const std::uint32_t name_length = le32(b, at + 28);
  EXPECT_EQ(b.substr(at + 32, name_length), spec_string(GetParam()));
  EXPECT_EQ(le64(b, at + 32 + name_length), first.compressed_size);
  EXPECT_EQ(first.length, 9 + 40 + name_length + first.compressed_size);
  // The CRC is of the uncompressed records: the first Message record starts with opcode 0x05.
  std::string records;
  for (const mcap::Message& m : reader.read_messages(log_time(0), log_time(39))) {
    std::string content(2 + 4 + 8 + 8, '\0');
    for (int k = 0; k < 2; ++k) content[k] = static_cast<char>(m.channel_id >> (8 * k));
    for (int k = 0; k < 4; ++k) content[2 + k] = static_cast<char>(m.sequence >> (8 * k));
    for (int k = 0; k < 8; ++k) content[6 + k] = static_cast<char>(m.log_time >> (8 * k));
    for (int k = 0; k < 8; ++k) content[14 + k] = static_cast<char>(m.publish_time >> (8 * k));
    content.append(m.data.begin(), m.data.end());
    records += '\x05';
    for (int k = 0; k < 8; ++k) records += static_cast<char>(content.size() >> (8 * k));
    records += content;
  }
  EXPECT_EQ(records.size(), first.uncompressed_size);
  EXPECT_EQ(le32(b, at + 24), mcap::crc32(records));
}

TEST_P(McapCompression, TruncatedAtEvery97thByteReadsTheCompleteChunksOnly) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path, false, GetParam());
  const std::string bytes = read_file(path);
  mcap::Reader full;
  full.open(path);
  const std::vector<mcap::ChunkInfo> chunks = full.chunks();
  ASSERT_EQ(chunks.size(), 3u);
  std::size_t cuts = 0;
  for (std::size_t cut = 8; cut < bytes.size(); cut += 97) {
    check_cut(path, bytes, chunks, cut);
    ++cuts;
  }
  for (std::uint64_t cut = chunks[2].offset; cut <= chunks[2].offset + chunks[2].length; cut += 7) {
    check_cut(path, bytes, chunks, static_cast<std::size_t>(cut));
  }
  EXPECT_GT(cuts, 10u);
}

TEST_P(McapCompression, GarbageNeverCrashes) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path, false, GetParam());
  const std::string clean = read_file(path);
  mcap::Reader full;
  full.open(path);
  const mcap::ChunkInfo middle = full.chunks().at(1);
  const fs::path bad = dir.file("bad.mcap");
  std::uint32_t seed = 4242;
  for (int round = 0; round < 200; ++round) {
    std::string bytes = clean;
    for (int k = 0; k < 3; ++k) {
      // Half the damage inside the middle Chunk's compressed records.
      seed = seed * 1664525u + 1013904223u;
      const std::size_t at =
          round % 2 == 0
              ? 8 + seed % (bytes.size() - 8)
              : static_cast<std::size_t>(middle.offset + middle.length - middle.compressed_size +
                                         seed % middle.compressed_size);
      seed = seed * 1664525u + 1013904223u;
      bytes[at] = static_cast<char>(seed >> 24);
    }
    write_file(bad, bytes);
    for (mcap::ReadMode mode : {mcap::ReadMode::kAuto, mcap::ReadMode::kRecover}) {
      try {
        mcap::Reader reader;
        reader.open(bad, mode);
        const std::vector<mcap::Message> messages = reader.read_messages();
        EXPECT_LE(messages.size(), kMessages);
        if (round % 2 == 1 && messages.size() < kMessages) {
          EXPECT_FALSE(reader.warnings().empty());
        }
      } catch (const mcap::Error&) {
        // A header broken beyond use is a clean error.
      }
    }
  }
}

// The sample with its middle Chunk changed by `edit` (given the file and the Chunk's offset;
// it returns the warning it expects): in both read modes exactly that warning, at that offset,
// and the other two Chunks' 65 messages.
void expect_middle_chunk_skipped(
    mcap::Compression compression,
    const std::function<std::string(std::string&, std::size_t)>& edit) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path, false, compression);
  std::string bytes = read_file(path);
  std::uint64_t bad = 0;
  {
    mcap::Reader full;
    full.open(path);
    bad = full.chunks().at(1).offset;
  }
  const std::string text = edit(bytes, static_cast<std::size_t>(bad));
  const fs::path corrupt = dir.file("corrupt.mcap");
  write_file(corrupt, bytes);
  for (mcap::ReadMode mode : {mcap::ReadMode::kAuto, mcap::ReadMode::kRecover}) {
    SCOPED_TRACE(mode == mcap::ReadMode::kAuto ? "kAuto" : "kRecover");
    mcap::Reader reader;
    reader.open(corrupt, mode);
    EXPECT_EQ(reader.used_summary(), mode == mcap::ReadMode::kAuto);
    const std::vector<mcap::Message> messages = reader.read_messages();
    ASSERT_EQ(messages.size(), 65u) << all_warnings(reader);
    for (std::size_t i = 0; i < 40; ++i) expect_sample_message(messages[i], i);
    for (std::size_t i = 40; i < 65; ++i) expect_sample_message(messages[i], i + 35);
    ASSERT_EQ(reader.warnings().size(), 1u) << all_warnings(reader);
    EXPECT_EQ(reader.warnings()[0].offset, bad);
    EXPECT_EQ(reader.warnings()[0].text, text);
  }
}

std::string chunk_at(std::size_t offset) { return "Chunk at offset " + std::to_string(offset); }

void set_le(std::string& b, std::size_t at, std::uint64_t v, int n) {
  for (int k = 0; k < n; ++k) b[at + k] = static_cast<char>((v >> (8 * k)) & 0xFFu);
}

// Offsets inside a Chunk record (from its opcode byte).
constexpr std::size_t kSizeField = 9 + 16;
constexpr std::size_t kCrcField = 9 + 24;
constexpr std::size_t kNameField = 9 + 28;
// The first byte of the (compressed) records, after a compression name of `name_length`.
std::size_t records_field(std::size_t name_length) { return kNameField + 4 + name_length + 8; }

TEST_P(McapCompression, BadCrcSkipsTheChunk) {
  expect_middle_chunk_skipped(GetParam(), [](std::string& b, std::size_t at) {
    const std::uint32_t computed = le32(b, at + kCrcField);
    const std::uint32_t stored = computed ^ 0x00010000u;
    set_le(b, at + kCrcField, stored, 4);
    char text[160];
    std::snprintf(text, sizeof text,
                  "CRC mismatch in Chunk at offset %zu (stored 0x%08X, computed 0x%08X): skipped",
                  at, stored, computed);
    return std::string(text);
  });
}

TEST_P(McapCompression, UncompressedSizeOneLargerSkipsTheChunk) {
  const mcap::Compression c = GetParam();
  expect_middle_chunk_skipped(c, [c](std::string& b, std::size_t at) {
    const std::uint64_t size = le64(b, at + kSizeField);
    set_le(b, at + kSizeField, size + 1, 8);
    const std::string n = std::to_string(size);
    const std::string n1 = std::to_string(size + 1);
    if (c == mcap::Compression::kNone) {
      return chunk_at(at) + " holds " + n + " bytes of records but says " + n1 + ": skipped";
    }
    return chunk_at(at) + " (" + spec_string(c) + "): decompresses to " + n + " bytes, not the " +
           n1 + " of its uncompressed_size: skipped";
  });
}

TEST_P(McapCompression, UncompressedSizeOneSmallerSkipsTheChunk) {
  const mcap::Compression c = GetParam();
  expect_middle_chunk_skipped(c, [c](std::string& b, std::size_t at) {
    const std::uint64_t size = le64(b, at + kSizeField);
    set_le(b, at + kSizeField, size - 1, 8);
    const std::string n = std::to_string(size);
    const std::string less = std::to_string(size - 1);
    switch (c) {
      case mcap::Compression::kNone:
        return chunk_at(at) + " holds " + n + " bytes of records but says " + less + ": skipped";
      case mcap::Compression::kZstd:  // the frame header states the size
        return chunk_at(at) + " (zstd): decompresses to more than the " + less +
               " bytes of its uncompressed_size (its zstd frame says " + n + "): skipped";
      case mcap::Compression::kLz4:  // found while decompressing
        return chunk_at(at) + " (lz4): decompresses to more than the " + less +
               " bytes of its uncompressed_size: skipped";
    }
    return std::string();
  });
}

TEST(McapCompressionCorrupt, ADecompressionBombIsRefused) {
  for (mcap::Compression c : {mcap::Compression::kZstd, mcap::Compression::kLz4}) {
    SCOPED_TRACE(spec_string(c));
    expect_middle_chunk_skipped(c, [](std::string& b, std::size_t at) {
      set_le(b, at + kSizeField, 1ull << 40, 8);  // 1 TiB
      return chunk_at(at) +
             " says it holds 1099511627776 bytes uncompressed, more than the limit of 256 MiB: "
             "skipped";
    });
    // The limit itself is allowed: the size is then merely wrong.
    expect_middle_chunk_skipped(c, [c](std::string& b, std::size_t at) {
      const std::uint64_t size = le64(b, at + kSizeField);
      set_le(b, at + kSizeField, mcap::kMaxChunkUncompressedBytes, 8);
      return chunk_at(at) + " (" + spec_string(c) + "): decompresses to " + std::to_string(size) +
             " bytes, not the 268435456 of its uncompressed_size: skipped";
    });
  }
}

TEST_P(McapCompression, GarbageRecordsSkipTheChunk) {
  const mcap::Compression c = GetParam();
  expect_middle_chunk_skipped(c, [c](std::string& b, std::size_t at) {
    const std::size_t records = at + records_field(spec_string(c).size());
    for (std::size_t k = 0; k < 4; ++k) b[records + k] = 'G';  // over a frame's magic number
    switch (c) {
      case mcap::Compression::kNone: {  // the first Message record's framing: the CRC fails
        const std::uint32_t stored = le32(b, at + kCrcField);
        const std::uint32_t computed =
            mcap::crc32(std::string_view(b).substr(records, le64(b, at + kSizeField)));
        char text[160];
        std::snprintf(text, sizeof text,
                      "CRC mismatch in Chunk at offset %zu (stored 0x%08X, computed 0x%08X): "
                      "skipped",
                      at, stored, computed);
        return std::string(text);
      }
      case mcap::Compression::kZstd:
        return chunk_at(at) + " (zstd): invalid zstd data (no frame header): skipped";
      case mcap::Compression::kLz4:
        return chunk_at(at) + " (lz4): invalid lz4 data (ERROR_frameType_unknown): skipped";
    }
    return std::string();
  });
}

TEST(McapCompressionCorrupt, UnknownCompressionIsNamed) {
  expect_middle_chunk_skipped(mcap::Compression::kZstd, [](std::string& b, std::size_t at) {
    b.replace(at + kNameField + 4, 4, "brot");
    return chunk_at(at) +
           " uses unknown compression 'brot' (this reader knows zstd and lz4): skipped";
  });
}

TEST(McapCompressionCorrupt, FlippedBitsInsideTheZstdDataNeverPassAsGoodRecords) {
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path, false, mcap::Compression::kZstd);
  const std::string clean = read_file(path);
  mcap::ChunkInfo middle;
  {
    mcap::Reader full;
    full.open(path);
    middle = full.chunks().at(1);
  }
  const std::size_t records = static_cast<std::size_t>(middle.offset) + records_field(4);
  const fs::path bad = dir.file("bad.mcap");
  std::size_t skipped = 0;
  for (std::size_t k = 4; k < middle.compressed_size; k += 5) {
    std::string bytes = clean;
    bytes[records + k] ^= 0x04;
    write_file(bad, bytes);
    mcap::Reader reader;
    reader.open(bad);
    const std::vector<mcap::Message> messages = reader.read_messages();
    // Either the flip changed nothing that matters (the whole sample reads) or the Chunk is
    // skipped with one warning naming it; never a message that was not written.
    if (messages.size() == kMessages) {
      for (std::size_t i = 0; i < kMessages; ++i) expect_sample_message(messages[i], i);
      continue;
    }
    ASSERT_EQ(messages.size(), 65u) << "flip at " << k << all_warnings(reader);
    for (std::size_t i = 0; i < 40; ++i) expect_sample_message(messages[i], i);
    for (std::size_t i = 40; i < 65; ++i) expect_sample_message(messages[i], i + 35);
    ASSERT_EQ(reader.warnings().size(), 1u) << all_warnings(reader);
    EXPECT_EQ(reader.warnings()[0].offset, middle.offset);
    EXPECT_NE(reader.warnings()[0].text.find(chunk_at(static_cast<std::size_t>(middle.offset))),
              std::string::npos)
        << reader.warnings()[0].text;
    ++skipped;
  }
  EXPECT_GT(skipped, middle.compressed_size / 10);
}

TEST(McapCompressionWriter, ZstdLevelOutOfRangeIsAClearError) {
  TempDir dir;
  mcap::WriterOptions options;
  options.zstd_level = 99;
  mcap::Writer writer;
  try {
    writer.open(dir.file("x.mcap"), options);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("zstd_level must be in ["), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(", 22], got 99"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(writer.is_open());
}

// ---- Cross-check with @mcap/core (Node.js) ----

void expect_view(const nlohmann::json& v, bool indexed) {
  SCOPED_TRACE(indexed ? "McapIndexedReader" : "McapStreamReader");
  EXPECT_EQ(v.at("profile"), "helmtune");
  EXPECT_EQ(v.at("library"), mcap::default_library());
  EXPECT_EQ(v.at("used_summary"), indexed);
  const nlohmann::json& schemas = v.at("schemas");
  ASSERT_EQ(schemas.size(), 2u);
  std::map<std::string, nlohmann::json> by_name;
  for (const auto& s : schemas) by_name[s.at("name")] = s;
  ASSERT_TRUE(by_name.count("helmtune::msg::Telemetry"));
  ASSERT_TRUE(by_name.count("helmtune::msg::Command"));
  EXPECT_EQ(by_name["helmtune::msg::Telemetry"].at("encoding"), "omgidl");
  EXPECT_EQ(by_name["helmtune::msg::Command"].at("encoding"), "omgidl");
  EXPECT_EQ(by_name["helmtune::msg::Telemetry"].at("data_length"),
            std::string_view(kTelemetryIdl).size());
  EXPECT_EQ(by_name["helmtune::msg::Command"].at("data_length"),
            std::string_view(kCommandIdl).size());

  const nlohmann::json& channels = v.at("channels");
  ASSERT_EQ(channels.size(), 3u);
  std::map<std::string, nlohmann::json> by_topic;
  for (const auto& c : channels) by_topic[c.at("topic")] = c;
  for (const char* topic : {"helmtune/telemetry", "helmtune/command", "helmtune/status"}) {
    ASSERT_TRUE(by_topic.count(topic)) << topic;
    EXPECT_EQ(by_topic[topic].at("message_encoding"), "cdr") << topic;
  }
  EXPECT_EQ(by_topic["helmtune/telemetry"].at("schema_name"), "helmtune::msg::Telemetry");
  EXPECT_EQ(by_topic["helmtune/command"].at("schema_name"), "helmtune::msg::Command");
  EXPECT_EQ(by_topic["helmtune/status"].at("schema_name"), "helmtune::msg::Telemetry");
  EXPECT_EQ(by_topic["helmtune/telemetry"].at("metadata"),
            (nlohmann::json{{"qos", "sensor"}, {"rate_hz", "8"}}));
  EXPECT_TRUE(by_topic["helmtune/command"].at("metadata").empty());

  EXPECT_EQ(v.at("message_counts"),
            (nlohmann::json{
                {"helmtune/telemetry", 34}, {"helmtune/command", 33}, {"helmtune/status", 33}}));
  EXPECT_EQ(v.at("message_total"), 100);
  EXPECT_EQ(v.at("in_log_time_order"), true);
  EXPECT_EQ(v.at("first_log_time"), std::to_string(log_time(0)));
  EXPECT_EQ(v.at("last_log_time"), std::to_string(log_time(99)));

  const nlohmann::json& metadata = v.at("metadata");
  ASSERT_EQ(metadata.size(), 2u);
  EXPECT_EQ(metadata[0].at("name"), "session");
  EXPECT_EQ(metadata[0].at("metadata"),
            (nlohmann::json{{"vehicle", "charlie"}, {"config", "charlie.json"}}));
  EXPECT_EQ(metadata[1].at("name"), "end");
  EXPECT_EQ(metadata[1].at("metadata"), (nlohmann::json{{"reason", "operator"}}));
}

TEST(McapTs, OfficialMcapCoreReadsOurFiles) {
  ASSERT_TRUE(have_program("node"))
      << "node is not installed: this test needs Node.js (>= 18) and npm "
         "to run the official @mcap/core reader";
  ASSERT_TRUE(have_program("npm"))
      << "npm is not installed: this test needs it to install @mcap/core";
  const fs::path ts_dir = HELMTUNE_MCAP_TS_DIR;
  const std::string install_error = ensure_mcap_core(ts_dir);
  ASSERT_EQ(install_error, "");

  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path, /*fsync=*/true);
  const fs::path err = dir.file("node.err");
  const auto [status, out] = run("node " + quote((ts_dir / "read_mcap.mjs").string()) + " " +
                                 quote(path.string()) + " 2>" + quote(err.string()));
  ASSERT_EQ(status, 0) << "read_mcap.mjs failed:\n" << read_file(err) << out;
  nlohmann::json result;
  ASSERT_NO_THROW(result = nlohmann::json::parse(out)) << out;

  const nlohmann::json& indexed = result.at("indexed");
  expect_view(indexed, true);
  EXPECT_EQ(indexed.at("chunk_indexes"), 3);
  EXPECT_EQ(indexed.at("statistics").at("message_count"), 100);
  EXPECT_EQ(indexed.at("statistics").at("chunk_count"), 3);
  EXPECT_EQ(indexed.at("statistics").at("metadata_count"), 2);
  EXPECT_EQ(indexed.at("statistics").at("message_start_time"), std::to_string(log_time(0)));
  EXPECT_EQ(indexed.at("statistics").at("message_end_time"), std::to_string(log_time(99)));

  const nlohmann::json& stream = result.at("stream");
  expect_view(stream, false);
  EXPECT_EQ(stream.at("data_end"), true);
  EXPECT_EQ(stream.at("footer"), true);
}

// ---- Compressed files both ways with @mcap/core ----

// @mcap/core and the decompressors that read_mcap.mjs and write_mcap.mjs import. A
// node_modules installed before the decompressors were added is installed again from the lock
// file (ensure_mcap_core's npm ci, once its marker is gone).
std::string ensure_ts_packages(const fs::path& ts_dir) {
  if (!have_program("node") || !have_program("npm")) {
    return "node or npm is not installed: this test needs Node.js (>= 18) and npm to run the "
           "official @mcap/core library";
  }
  std::string error = ensure_mcap_core(ts_dir);
  if (!error.empty()) return error;
  const fs::path foxglove = ts_dir / "node_modules" / "@foxglove";
  if (fs::exists(foxglove / "wasm-zstd" / "package.json") &&
      fs::exists(foxglove / "wasm-lz4" / "package.json")) {
    return "";
  }
  std::error_code ec;
  fs::remove(ts_dir / "node_modules" / "@mcap" / "core" / "package.json", ec);
  error = ensure_mcap_core(ts_dir);
  if (error.empty() && !fs::exists(foxglove / "wasm-zstd" / "package.json")) {
    error = "npm ci did not install @foxglove/wasm-zstd into " + ts_dir.string();
  }
  return error;
}

std::string to_hex(const std::vector<std::uint8_t>& bytes) {
  static const char* const kDigits = "0123456789abcdef";
  std::string out;
  for (std::uint8_t b : bytes) {
    out += kDigits[b >> 4];
    out += kDigits[b & 0xF];
  }
  return out;
}

const std::array<const char*, 3> kSampleTopics{"helmtune/telemetry", "helmtune/command",
                                               "helmtune/status"};

class McapTsCompression : public McapCompression {};

INSTANTIATE_TEST_SUITE_P(Each, McapTsCompression,
                         ::testing::Values(mcap::Compression::kNone, mcap::Compression::kZstd,
                                           mcap::Compression::kLz4),
                         compression_name);

TEST_P(McapTsCompression, OfficialMcapCoreReadsOurChunksToTheSameBytes) {
  const fs::path ts_dir = HELMTUNE_MCAP_TS_DIR;
  ASSERT_EQ(ensure_ts_packages(ts_dir), "");
  TempDir dir;
  const fs::path path = dir.file("sample.mcap");
  write_sample(path, /*fsync=*/true, GetParam());
  const fs::path err = dir.file("node.err");
  const auto [status, out] =
      run("node " + quote((ts_dir / "read_mcap.mjs").string()) + " --messages " +
          quote(path.string()) + " 2>" + quote(err.string()));
  ASSERT_EQ(status, 0) << "read_mcap.mjs failed:\n" << read_file(err) << out;
  nlohmann::json result;
  ASSERT_NO_THROW(result = nlohmann::json::parse(out)) << out;

  mcap::Reader reader;
  reader.open(path);
  ASSERT_EQ(reader.chunks().at(0).compression, spec_string(GetParam()));
  const std::vector<mcap::Message> ours = reader.read_messages();
  ASSERT_EQ(ours.size(), kMessages);
  for (const char* view : {"indexed", "stream"}) {
    SCOPED_TRACE(view);
    const nlohmann::json& v = result.at(view);
    expect_view(v, std::string_view(view) == "indexed");
    const nlohmann::json& theirs = v.at("messages");
    ASSERT_EQ(theirs.size(), kMessages);
    for (std::size_t i = 0; i < kMessages; ++i) {
      const nlohmann::json& m = theirs[i];
      EXPECT_EQ(m.at("topic"), kSampleTopics[i % 3]) << i;
      EXPECT_EQ(m.at("sequence"), ours[i].sequence) << i;
      EXPECT_EQ(m.at("log_time"), std::to_string(ours[i].log_time)) << i;
      EXPECT_EQ(m.at("publish_time"), std::to_string(ours[i].publish_time)) << i;
      EXPECT_EQ(m.at("data_hex"), to_hex(ours[i].data)) << i;
      EXPECT_EQ(m.at("data_hex"), to_hex(payload(i))) << i;
    }
  }
  EXPECT_EQ(result.at("indexed").at("chunk_indexes"), 3);
  EXPECT_EQ(result.at("stream").at("footer"), true);
}

TEST(McapTs, OurReaderReadsMcapCoreWriterFiles) {
  const fs::path ts_dir = HELMTUNE_MCAP_TS_DIR;
  ASSERT_EQ(ensure_ts_packages(ts_dir), "");
  TempDir dir;
  for (const char* compression : {"zstd", "none"}) {
    SCOPED_TRACE(compression);
    const fs::path path = dir.file(std::string("mcap_core_") + compression + ".mcap");
    const fs::path err = dir.file("node.err");
    // 500-byte chunks: the 100 messages (about 5 KB of records) fill several.
    const auto [status, out] =
        run("node " + quote((ts_dir / "write_mcap.mjs").string()) + " " + quote(path.string()) +
            " " + compression + " 500 2>" + quote(err.string()));
    ASSERT_EQ(status, 0) << "write_mcap.mjs failed:\n" << read_file(err) << out;
    for (mcap::ReadMode mode : {mcap::ReadMode::kAuto, mcap::ReadMode::kRecover}) {
      SCOPED_TRACE(mode == mcap::ReadMode::kAuto ? "kAuto" : "kRecover");
      mcap::Reader reader;
      reader.open(path, mode);
      EXPECT_EQ(reader.used_summary(), mode == mcap::ReadMode::kAuto);
      EXPECT_EQ(reader.header().profile, "helmtune");
      EXPECT_EQ(reader.header().library, "@mcap/core");
      const std::vector<mcap::ChunkInfo> chunks = reader.chunks();
      EXPECT_GE(chunks.size(), 5u);
      for (const mcap::ChunkInfo& c : chunks) {
        EXPECT_EQ(c.compression, std::string_view(compression) == "none" ? "" : compression);
      }
      ASSERT_EQ(reader.schemas().size(), 2u);
      EXPECT_EQ(reader.schemas().at(1).name, "helmtune::msg::Telemetry");
      EXPECT_EQ(reader.schemas().at(1).data, kTelemetryIdl);
      EXPECT_EQ(reader.schemas().at(2).data, kCommandIdl);
      ASSERT_EQ(reader.channels().size(), 3u);
      std::map<std::uint16_t, std::string> topic_of;
      for (const auto& [id, ch] : reader.channels()) topic_of[id] = ch.topic;
      for (const auto& [id, ch] : reader.channels()) {
        if (ch.topic == "helmtune/telemetry") {
          EXPECT_EQ(ch.metadata, kTelemetryChannelMetadata);
        }
      }
      ASSERT_EQ(reader.metadata().size(), 1u);
      EXPECT_EQ(reader.metadata()[0].name, "session");
      EXPECT_EQ(reader.metadata()[0].metadata.at("vehicle"), "charlie");
      EXPECT_EQ(reader.statistics().message_count, kMessages);
      const std::vector<mcap::Message> messages = reader.read_messages();
      ASSERT_EQ(messages.size(), kMessages);
      for (std::size_t i = 0; i < kMessages; ++i) {
        const mcap::Message& m = messages[i];
        EXPECT_EQ(topic_of[m.channel_id], kSampleTopics[i % 3]) << i;
        EXPECT_EQ(m.sequence, i / 3) << i;
        EXPECT_EQ(m.log_time, log_time(i)) << i;
        EXPECT_EQ(m.publish_time, log_time(i) - 1000) << i;
        EXPECT_EQ(m.data, payload(i)) << i;
      }
      EXPECT_TRUE(reader.warnings().empty()) << all_warnings(reader);
    }
  }
}

}  // namespace
