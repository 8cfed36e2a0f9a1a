#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <new>
#include <utility>

#include "compression.hpp"
#include "helmtune/mcap/crc32.hpp"
#include "helmtune/mcap/mcap.hpp"
#include "parse.hpp"
#include "records.hpp"

namespace helmtune::mcap {

using detail::ByteReader;
using detail::kRecordPrefix;
using detail::op_name;
using detail::parse_channel;
using detail::parse_message;
using detail::parse_metadata;
using detail::parse_schema;
using detail::ParseError;

namespace {

// A Chunk, or a Message record outside Chunks: what MessageCursor loads.
struct Block {
  std::uint64_t start_time = 0;
  std::uint64_t end_time = 0;
  std::uint64_t offset = 0;  // of the record's opcode byte
  std::uint64_t length = 0;  // of the whole record
  bool is_chunk = true;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

// A framed record read from the file.
struct Record {
  std::uint8_t op = 0;
  std::string content;
  std::uint64_t length = 0;  // prefix included
};

std::string hex(unsigned v, int digits) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%0*X", digits, v);
  return buf;
}

bool known_op(std::uint8_t op) { return op >= detail::kHeader && op <= detail::kDataEnd; }

Statistics parse_statistics(std::string_view content) {
  ByteReader r(content);
  Statistics st;
  st.message_count = r.u64();
  st.schema_count = r.u16();
  st.channel_count = r.u32();
  st.attachment_count = r.u32();
  st.metadata_count = r.u32();
  st.chunk_count = r.u32();
  st.message_start_time = r.u64();
  st.message_end_time = r.u64();
  ByteReader counts(r.bytes(r.u32()));
  while (counts.remaining() > 0) {
    const std::uint16_t channel_id = counts.u16();
    st.channel_message_counts[channel_id] = counts.u64();
  }
  return st;
}

void count_message(Statistics& st, const Message& m) {
  if (st.message_count == 0) {
    st.message_start_time = m.log_time;
    st.message_end_time = m.log_time;
  }
  ++st.message_count;
  ++st.channel_message_counts[m.channel_id];
  st.message_start_time = std::min(st.message_start_time, m.log_time);
  st.message_end_time = std::max(st.message_end_time, m.log_time);
}

}  // namespace

struct Reader::State {
  std::filesystem::path path;
  std::ifstream file;
  std::uint64_t size = 0;
  std::uint64_t data_start = 0;  // first record after the Header
  Header header;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::vector<Metadata> metadata;
  Statistics stats;
  bool used_summary = false;
  std::vector<Warning> warnings;
  std::vector<Block> blocks;  // sorted by (start_time, offset)

  void warn(std::uint64_t offset, std::string text) {
    for (const Warning& w : warnings) {
      if (w.offset == offset && w.text == text) return;
    }
    warnings.push_back(Warning{offset, std::move(text)});
  }

  // Reads n bytes at offset; the caller has checked that they are inside the file.
  std::string read_at(std::uint64_t offset, std::uint64_t n) {
    std::string out(n, '\0');
    file.clear();
    file.seekg(static_cast<std::streamoff>(offset));
    file.read(out.data(), static_cast<std::streamsize>(n));
    if (!file || static_cast<std::uint64_t>(file.gcount()) != n) {
      throw Error(path.string() + ": read of " + std::to_string(n) + " bytes at offset " +
                  std::to_string(offset) + " failed");
    }
    return out;
  }

  bool inside(std::uint64_t offset, std::uint64_t n, std::uint64_t limit) const {
    return offset <= limit && n <= limit - offset;
  }

  // The record starting at offset if it is complete before `limit`; otherwise a warning
  // (when `why` is given) and nullopt.
  std::optional<Record> record_at(std::uint64_t offset, std::uint64_t limit, const char* why) {
    if (!inside(offset, kRecordPrefix, limit)) {
      if (why != nullptr) {
        warn(offset, std::string(why) + " at offset " + std::to_string(offset) +
                         ": record header needs 9 bytes, " +
                         std::to_string(offset < limit ? limit - offset : 0) + " left");
      }
      return std::nullopt;
    }
    const std::string prefix = read_at(offset, kRecordPrefix);
    ByteReader r(prefix);
    Record rec;
    rec.op = r.u8();
    const std::uint64_t len = r.u64();
    if (!inside(offset + kRecordPrefix, len, limit)) {
      if (why != nullptr) {
        warn(offset, std::string(why) + " at offset " + std::to_string(offset) + ": " +
                         op_name(rec.op) + " record (opcode 0x" + hex(rec.op, 2) + ") of " +
                         std::to_string(len) + " bytes, only " +
                         std::to_string(limit - offset - kRecordPrefix) + " left");
      }
      return std::nullopt;
    }
    rec.content = read_at(offset + kRecordPrefix, len);
    rec.length = kRecordPrefix + len;
    return rec;
  }

  // Spec "Chunk": the uncompressed records of a Chunk record (in `storage` if they had to be
  // decompressed), after checking compression, size and CRC; nullopt (with a warning) if the
  // Chunk cannot be used.
  std::optional<std::string_view> chunk_records(std::uint64_t offset, std::string_view content,
                                                std::string& storage) {
    const std::string at = "Chunk at offset " + std::to_string(offset);
    try {
      ByteReader r(content);
      r.u64();  // message_start_time
      r.u64();  // message_end_time
      const std::uint64_t uncompressed_size = r.u64();
      const std::uint32_t uncompressed_crc = r.u32();
      const std::string_view compression = r.str();
      std::string_view records = r.bytes(r.u64());
      if (compression.empty()) {
        if (records.size() != uncompressed_size) {
          warn(offset, at + " holds " + std::to_string(records.size()) +
                           " bytes of records but says " + std::to_string(uncompressed_size) +
                           ": skipped");
          return std::nullopt;
        }
      } else if (compression == "zstd" || compression == "lz4") {
        if (uncompressed_size > kMaxChunkUncompressedBytes) {
          warn(offset, at + " says it holds " + std::to_string(uncompressed_size) +
                           " bytes uncompressed, more than the limit of " +
                           std::to_string(kMaxChunkUncompressedBytes >> 20) + " MiB: skipped");
          return std::nullopt;
        }
        try {
          detail::decompress(compression, records, uncompressed_size, storage);
        } catch (const ParseError& e) {
          warn(offset, at + " (" + std::string(compression) + "): " + e.what() + ": skipped");
          return std::nullopt;
        } catch (const std::bad_alloc&) {
          warn(offset, at + ": no memory for its " + std::to_string(uncompressed_size) +
                           " bytes uncompressed: skipped");
          return std::nullopt;
        }
        records = storage;
      } else {
        warn(offset, at + " uses unknown compression '" + std::string(compression) +
                         "' (this reader knows zstd and lz4): skipped");
        return std::nullopt;
      }
      if (uncompressed_crc != 0) {
        const std::uint32_t crc = crc32(records);
        if (crc != uncompressed_crc) {
          warn(offset, "CRC mismatch in " + at + " (stored 0x" + hex(uncompressed_crc, 8) +
                           ", computed 0x" + hex(crc, 8) + "): skipped");
          return std::nullopt;
        }
      }
      return records;
    } catch (const ParseError& e) {
      warn(offset, "invalid Chunk record at offset " + std::to_string(offset) + ": " + e.what() +
                       ": skipped");
      return std::nullopt;
    }
  }

  // The records inside a Chunk: Messages into `messages`, Schemas and Channels into the
  // given maps (if not null). All or nothing: false (with a warning) if any record is bad.
  bool parse_chunk(std::uint64_t offset, std::string_view records, std::vector<Message>& messages,
                   std::map<std::uint16_t, Schema>* chunk_schemas,
                   std::map<std::uint16_t, Channel>* chunk_channels) {
    ByteReader r(records);
    try {
      while (r.remaining() > 0) {
        const std::uint64_t at = r.pos();
        const std::uint8_t op = r.u8();
        const std::string_view content = r.bytes(r.u64());
        switch (op) {
          case detail::kMessage:
            messages.push_back(parse_message(content));
            break;
          case detail::kSchema:
            if (chunk_schemas != nullptr) {
              Schema s = parse_schema(content);
              const std::uint16_t id = s.id;
              chunk_schemas->insert_or_assign(id, std::move(s));
            }
            break;
          case detail::kChannel:
            if (chunk_channels != nullptr) {
              Channel ch = parse_channel(content);
              const std::uint16_t id = ch.id;
              chunk_channels->insert_or_assign(id, std::move(ch));
            }
            break;
          default:
            warn(offset, "unknown opcode 0x" + hex(op, 2) + " at byte " + std::to_string(at) +
                             " of the Chunk at offset " + std::to_string(offset) + ": skipped");
            break;
        }
      }
    } catch (const ParseError& e) {
      warn(offset, "invalid record inside the Chunk at offset " + std::to_string(offset) + ": " +
                       e.what() + ": Chunk skipped");
      messages.clear();
      return false;
    }
    return true;
  }

  void read_header() {
    const std::uint64_t at = detail::kMagic.size();
    std::optional<Record> rec = record_at(at, size, "truncated");
    if (!rec) {
      data_start = size;
      return;
    }
    if (rec->op != detail::kHeader) {
      throw Error(path.string() + ": malformed MCAP: the record after the magic is opcode 0x" +
                  hex(rec->op, 2) + ", not a Header");
    }
    try {
      ByteReader r(rec->content);
      header.profile = r.str();
      header.library = r.str();
    } catch (const ParseError& e) {
      warn(at, "invalid Header record at offset " + std::to_string(at) + ": " + e.what());
    }
    data_start = at + rec->length;
  }

  // Spec "Footer" and "Summary Section". True if the summary was complete and valid.
  bool read_summary() {
    const std::uint64_t magic = detail::kMagic.size();
    const std::uint64_t footer_length = kRecordPrefix + detail::kFooterContent;
    if (size < data_start + footer_length + magic ||
        read_at(size - magic, magic) != detail::kMagic) {
      warn(size, "no closing magic at offset " + std::to_string(size) +
                     ": the file was not closed or was cut; scanning the Data section");
      return false;
    }
    const std::uint64_t footer_at = size - magic - footer_length;
    const std::string footer = read_at(footer_at, footer_length);
    ByteReader fr(footer);
    const std::uint8_t op = fr.u8();
    const std::uint64_t len = fr.u64();
    if (op != detail::kFooter || len != detail::kFooterContent) {
      warn(footer_at, "no Footer record at offset " + std::to_string(footer_at) +
                          " before the closing magic; scanning the Data section");
      return false;
    }
    const std::uint64_t summary_start = fr.u64();
    fr.u64();  // summary_offset_start
    const std::uint32_t summary_crc = fr.u32();
    if (summary_start == 0) {
      warn(footer_at, "the Footer at offset " + std::to_string(footer_at) +
                          " says there is no Summary section; scanning the Data section");
      return false;
    }
    if (summary_start < data_start || summary_start > footer_at) {
      warn(footer_at, "the Footer at offset " + std::to_string(footer_at) +
                          " points to a Summary section outside the file (offset " +
                          std::to_string(summary_start) + "); scanning the Data section");
      return false;
    }
    const std::string summary = read_at(summary_start, footer_at - summary_start);
    if (summary_crc != 0) {
      Crc32 crc;
      crc.update(summary);
      crc.update(std::string_view(footer).substr(0, kRecordPrefix + 16));
      if (crc.value() != summary_crc) {
        warn(summary_start, "CRC mismatch in the Summary section at offset " +
                                std::to_string(summary_start) + "; scanning the Data section");
        return false;
      }
    }

    std::map<std::uint16_t, Schema> sum_schemas;
    std::map<std::uint16_t, Channel> sum_channels;
    std::vector<Block> sum_blocks;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> metadata_indexes;
    std::optional<Statistics> sum_stats;
    ByteReader r(summary);
    std::uint64_t at = summary_start;
    try {
      while (r.remaining() > 0) {
        at = summary_start + r.pos();
        const std::uint8_t rop = r.u8();
        const std::string_view content = r.bytes(r.u64());
        ByteReader c(content);
        switch (rop) {
          case detail::kSchema: {
            Schema s = parse_schema(content);
            const std::uint16_t id = s.id;
            sum_schemas.insert_or_assign(id, std::move(s));
            break;
          }
          case detail::kChannel: {
            Channel ch = parse_channel(content);
            const std::uint16_t id = ch.id;
            sum_channels.insert_or_assign(id, std::move(ch));
            break;
          }
          case detail::kChunkIndex: {
            Block b;
            b.start_time = c.u64();
            b.end_time = c.u64();
            b.offset = c.u64();
            const std::uint64_t chunk_length = c.u64();
            b.length = chunk_length;
            if (!inside(b.offset, chunk_length, summary_start) || b.offset < data_start ||
                b.start_time > b.end_time) {
              throw ParseError("Chunk at offset " + std::to_string(b.offset) + " of " +
                               std::to_string(chunk_length) + " bytes is outside the data");
            }
            c.bytes(c.u32());  // message_index_offsets
            c.u64();           // message_index_length
            b.compression = c.str();
            b.compressed_size = c.u64();
            b.uncompressed_size = c.u64();
            sum_blocks.push_back(b);
            break;
          }
          case detail::kMetadataIndex: {
            const std::uint64_t md_offset = c.u64();
            const std::uint64_t md_length = c.u64();
            metadata_indexes.emplace_back(md_offset, md_length);
            break;
          }
          case detail::kStatistics:
            sum_stats = parse_statistics(content);
            break;
          case detail::kSummaryOffset:
          case detail::kAttachmentIndex:
            break;
          default:
            if (known_op(rop)) {
              throw ParseError(std::string(op_name(rop)) + " record is not allowed here");
            }
            warn(at, "unknown opcode 0x" + hex(rop, 2) + " at offset " + std::to_string(at) +
                         " in the Summary section: skipped");
            break;
        }
      }
    } catch (const ParseError& e) {
      warn(at, "invalid record at offset " + std::to_string(at) +
                   " in the Summary section: " + e.what() + "; scanning the Data section");
      return false;
    }
    if (sum_blocks.empty() && sum_stats && sum_stats->message_count > 0) {
      warn(summary_start, "the Summary section at offset " + std::to_string(summary_start) +
                              " has no Chunk Index records; scanning the Data section");
      return false;
    }

    schemas = std::move(sum_schemas);
    channels = std::move(sum_channels);
    blocks = std::move(sum_blocks);
    for (const auto& [md_offset, md_length] : metadata_indexes) {
      std::optional<Record> rec = record_at(md_offset, summary_start, nullptr);
      if (!rec || rec->op != detail::kMetadata || rec->length != md_length) {
        warn(md_offset, "Metadata Index points to no Metadata record at offset " +
                            std::to_string(md_offset) + ": skipped");
        continue;
      }
      try {
        metadata.push_back(parse_metadata(rec->content));
      } catch (const ParseError& e) {
        warn(md_offset, "invalid Metadata record at offset " + std::to_string(md_offset) + ": " +
                            e.what() + ": skipped");
      }
    }
    if (sum_stats) {
      stats = *sum_stats;
    } else {
      stats = Statistics{};
      stats.schema_count = static_cast<std::uint16_t>(schemas.size());
      stats.channel_count = static_cast<std::uint32_t>(channels.size());
      stats.metadata_count = static_cast<std::uint32_t>(metadata.size());
      stats.chunk_count = static_cast<std::uint32_t>(blocks.size());
      count_all_messages();
    }
    used_summary = true;
    return true;
  }

  void count_all_messages();

  // Spec "Data Section", read record by record from the Header on.
  void scan() {
    schemas.clear();
    channels.clear();
    metadata.clear();
    blocks.clear();
    stats = Statistics{};
    used_summary = false;
    std::uint64_t at = data_start;
    bool ended = false;
    while (!ended) {
      if (at == size) {
        warn(at, "truncated at offset " + std::to_string(at) +
                     ": the file ends without Data End and Footer");
        break;
      }
      std::optional<Record> rec = record_at(at, size, "truncated");
      if (!rec) break;
      const std::uint8_t op = rec->op;
      try {
        switch (op) {
          case detail::kSchema: {
            Schema s = parse_schema(rec->content);
            const std::uint16_t id = s.id;
            schemas.insert_or_assign(id, std::move(s));
            break;
          }
          case detail::kChannel: {
            Channel ch = parse_channel(rec->content);
            const std::uint16_t id = ch.id;
            channels.insert_or_assign(id, std::move(ch));
            break;
          }
          case detail::kMessage: {
            const Message m = parse_message(rec->content);
            count_message(stats, m);
            blocks.push_back(Block{m.log_time, m.log_time, at, rec->length, false, {}, 0, 0});
            break;
          }
          case detail::kChunk:
            scan_chunk(at, rec->length, rec->content);
            break;
          case detail::kMetadata:
            metadata.push_back(parse_metadata(rec->content));
            break;
          case detail::kDataEnd:
          case detail::kFooter:
            ended = true;
            break;
          case detail::kHeader:
            warn(at, "second Header record at offset " + std::to_string(at) + ": skipped");
            break;
          default:
            if (op == 0) {
              warn(at, "invalid opcode 0x00 at offset " + std::to_string(at) + ": stopping");
              ended = true;
            } else if (!known_op(op)) {
              warn(at, "unknown opcode 0x" + hex(op, 2) + " at offset " + std::to_string(at) +
                           ": skipped");
            }
            break;
        }
      } catch (const ParseError& e) {
        warn(at, "invalid " + std::string(op_name(op)) + " record at offset " + std::to_string(at) +
                     ": " + e.what() + ": skipped");
      }
      at += rec->length;
    }
    const std::uint64_t magic = detail::kMagic.size();
    if (ended && (size < at + magic || read_at(size - magic, magic) != detail::kMagic)) {
      warn(at,
           "the file is cut after offset " + std::to_string(at) + ": Summary or Footer incomplete");
    }
    std::stable_sort(blocks.begin(), blocks.end(), [](const Block& a, const Block& b) {
      return a.start_time != b.start_time ? a.start_time < b.start_time : a.offset < b.offset;
    });
    stats.schema_count = static_cast<std::uint16_t>(schemas.size());
    stats.channel_count = static_cast<std::uint32_t>(channels.size());
    stats.metadata_count = static_cast<std::uint32_t>(metadata.size());
  }

  void scan_chunk(std::uint64_t at, std::uint64_t length, std::string_view content) {
    std::string storage;
    const std::optional<std::string_view> records = chunk_records(at, content, storage);
    if (!records) return;
    std::vector<Message> messages;
    std::map<std::uint16_t, Schema> chunk_schemas;
    std::map<std::uint16_t, Channel> chunk_channels;
    if (!parse_chunk(at, *records, messages, &chunk_schemas, &chunk_channels)) return;
    for (auto& [id, s] : chunk_schemas) schemas.insert_or_assign(id, std::move(s));
    for (auto& [id, ch] : chunk_channels) channels.insert_or_assign(id, std::move(ch));
    if (messages.empty()) return;
    Block b{messages.front().log_time, messages.front().log_time, at, length, true, {}, 0, 0};
    ByteReader fields(content);
    fields.u64();  // message_start_time
    fields.u64();  // message_end_time
    b.uncompressed_size = fields.u64();
    fields.u32();  // uncompressed_crc
    b.compression = fields.str();
    b.compressed_size = fields.u64();
    for (const Message& m : messages) {
      count_message(stats, m);
      b.start_time = std::min(b.start_time, m.log_time);
      b.end_time = std::max(b.end_time, m.log_time);
    }
    blocks.push_back(b);
    ++stats.chunk_count;
  }

  // The messages of one block, or nothing (with a warning) if it cannot be read.
  std::vector<Message> load_block(const Block& b) {
    std::vector<Message> out;
    std::optional<Record> rec = record_at(b.offset, size, "unreadable record");
    const std::uint8_t want = b.is_chunk ? detail::kChunk : detail::kMessage;
    if (!rec) return out;
    if (rec->op != want) {
      warn(b.offset, std::string("no ") + op_name(want) + " record at offset " +
                         std::to_string(b.offset) + " (found opcode 0x" + hex(rec->op, 2) +
                         "): skipped");
      return out;
    }
    if (!b.is_chunk) {
      try {
        out.push_back(parse_message(rec->content));
      } catch (const ParseError& e) {
        warn(b.offset, "invalid Message record at offset " + std::to_string(b.offset) + ": " +
                           e.what() + ": skipped");
      }
      return out;
    }
    std::string storage;
    const std::optional<std::string_view> records = chunk_records(b.offset, rec->content, storage);
    if (records) parse_chunk(b.offset, *records, out, nullptr, nullptr);
    return out;
  }
};

void Reader::State::count_all_messages() {
  for (const Block& b : blocks) {
    for (const Message& m : load_block(b)) count_message(stats, m);
  }
}

Reader::Reader() = default;
Reader::~Reader() = default;
Reader::Reader(Reader&&) noexcept = default;
Reader& Reader::operator=(Reader&&) noexcept = default;

void Reader::open(const std::filesystem::path& path, ReadMode mode) {
  auto state = std::make_unique<State>();
  state->path = path;
  state->file.open(path, std::ios::binary);
  if (!state->file) {
    throw Error(path.string() + ": cannot open: " + std::strerror(errno));
  }
  std::error_code ec;
  state->size = std::filesystem::file_size(path, ec);
  if (ec) throw Error(path.string() + ": cannot get its size: " + ec.message());
  const std::uint64_t magic = detail::kMagic.size();
  if (state->size < magic) {
    throw Error(path.string() + ": not an MCAP file: " + std::to_string(state->size) +
                " bytes, shorter than the 8-byte magic");
  }
  const std::string head = state->read_at(0, magic);
  if (head != detail::kMagic) {
    std::string found;
    for (char c : head) found += (found.empty() ? "" : " ") + hex(static_cast<unsigned char>(c), 2);
    throw Error(path.string() +
                ": not an MCAP file: bad magic at offset 0 (expected 89 4D 43 41 50 30 0D 0A, "
                "found " +
                found + ")");
  }
  state->read_header();
  if (mode == ReadMode::kRecover || !state->read_summary()) state->scan();
  std::stable_sort(state->blocks.begin(), state->blocks.end(), [](const Block& a, const Block& b) {
    return a.start_time != b.start_time ? a.start_time < b.start_time : a.offset < b.offset;
  });
  state_ = std::move(state);
}

namespace {
void check_open(bool open) {
  if (!open) throw std::logic_error("mcap::Reader: not open");
}
}  // namespace

const Header& Reader::header() const {
  check_open(state_ != nullptr);
  return state_->header;
}
const std::map<std::uint16_t, Schema>& Reader::schemas() const {
  check_open(state_ != nullptr);
  return state_->schemas;
}
const std::map<std::uint16_t, Channel>& Reader::channels() const {
  check_open(state_ != nullptr);
  return state_->channels;
}
const std::vector<Metadata>& Reader::metadata() const {
  check_open(state_ != nullptr);
  return state_->metadata;
}
const Statistics& Reader::statistics() const {
  check_open(state_ != nullptr);
  return state_->stats;
}
std::vector<ChunkInfo> Reader::chunks() const {
  check_open(state_ != nullptr);
  std::vector<ChunkInfo> out;
  for (const Block& b : state_->blocks) {
    if (b.is_chunk) {
      out.push_back(ChunkInfo{b.offset, b.length, b.start_time, b.end_time, b.compression,
                              b.compressed_size, b.uncompressed_size});
    }
  }
  return out;
}
bool Reader::used_summary() const {
  check_open(state_ != nullptr);
  return state_->used_summary;
}
const std::vector<Warning>& Reader::warnings() const {
  check_open(state_ != nullptr);
  return state_->warnings;
}

MessageCursor Reader::messages(std::uint64_t start_ns, std::uint64_t end_ns) {
  check_open(state_ != nullptr);
  return MessageCursor(this, start_ns, end_ns);
}

std::vector<Message> Reader::read_messages(std::uint64_t start_ns, std::uint64_t end_ns) {
  MessageCursor cursor = messages(start_ns, end_ns);
  std::vector<Message> out;
  while (std::optional<Message> m = cursor.next()) out.push_back(std::move(*m));
  return out;
}

MessageCursor::MessageCursor(Reader* reader, std::uint64_t start_ns, std::uint64_t end_ns)
    : reader_(reader), start_ns_(start_ns), end_ns_(end_ns) {}

namespace {
// Min-heap on (log_time, file offset, order within the Chunk).
template <typename P>
bool later(const P& a, const P& b) {
  if (a.log_time != b.log_time) return a.log_time > b.log_time;
  if (a.file_offset != b.file_offset) return a.file_offset > b.file_offset;
  return a.order > b.order;
}
}  // namespace

void MessageCursor::load(std::size_t index) {
  Reader::State& s = *reader_->state_;
  const Block& b = s.blocks[index];
  std::vector<Message> messages = s.load_block(b);
  ++chunks_read_;
  std::uint64_t order = 0;
  for (Message& m : messages) {
    ++order;
    if (m.log_time < start_ns_ || m.log_time > end_ns_) continue;
    const std::uint64_t t = m.log_time;
    heap_.push_back(Pending{t, b.offset, order, std::move(m)});
    std::push_heap(heap_.begin(), heap_.end(), later<Pending>);
  }
}

std::optional<Message> MessageCursor::next() {
  const std::vector<Block>& blocks = reader_->state_->blocks;
  while (next_block_ < blocks.size()) {
    const Block& b = blocks[next_block_];
    if (b.start_time > end_ns_) {
      next_block_ = blocks.size();
      break;
    }
    if (b.end_time < start_ns_) {
      ++next_block_;
      continue;
    }
    // A block starting after the earliest pending message cannot hold anything earlier.
    if (!heap_.empty() && b.start_time > heap_.front().log_time) break;
    load(next_block_++);
  }
  if (heap_.empty()) return std::nullopt;
  std::pop_heap(heap_.begin(), heap_.end(), later<Pending>);
  Message m = std::move(heap_.back().message);
  heap_.pop_back();
  return m;
}

}  // namespace helmtune::mcap
