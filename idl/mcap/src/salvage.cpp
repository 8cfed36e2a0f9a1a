#include "helmtune/mcap/salvage.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <new>
#include <variant>

#include "compression.hpp"
#include "helmtune/mcap/crc32.hpp"
#include "parse.hpp"
#include "records.hpp"

namespace helmtune::mcap {

using detail::ByteReader;
using detail::kRecordPrefix;
using detail::ParseError;

namespace {

// The record's name, or the opcode of an unknown one.
std::string op_name(std::uint8_t op) {
  if (op >= detail::kHeader && op <= detail::kDataEnd) return detail::op_name(op);
  char buf[32];
  std::snprintf(buf, sizeof buf, "unknown (opcode 0x%02X)", op);
  return buf;
}

using ChunkRecord = std::variant<Schema, Channel, Message>;

class Scan {
 public:
  Scan(const std::filesystem::path& path, const SalvageSink& sink) : path_(path), sink_(sink) {}

  SalvageReport run() {
    file_.open(path_, std::ios::binary);
    if (!file_) throw Error(path_.string() + ": cannot open: " + std::strerror(errno));
    std::error_code ec;
    size_ = std::filesystem::file_size(path_, ec);
    if (ec) throw Error(path_.string() + ": cannot get its size: " + ec.message());
    report_.file_bytes = size_;
    const std::uint64_t magic = detail::kMagic.size();
    if (size_ < magic || read_at(0, magic) != detail::kMagic) {
      throw Error(path_.string() + ": not an MCAP file: it does not start with the MCAP magic " +
                  "(89 4D 43 41 50 30 0D 0A)");
    }
    report_.closed = closed();
    std::uint64_t at = magic;
    if (!header(at)) return finish(at);
    while (true) {
      if (at == size_) {
        stop(at, "the file ends after the record before offset " + std::to_string(at) +
                     ", without Data End, Summary and Footer");
        break;
      }
      if (size_ - at < kRecordPrefix) {
        stop(at, "cut inside the record header at offset " + std::to_string(at) + " (" +
                     std::to_string(size_ - at) + " of its 9 bytes in the file)");
        break;
      }
      const std::string prefix_bytes = read_at(at, kRecordPrefix);
      ByteReader prefix_reader(prefix_bytes);
      const std::uint8_t op = prefix_reader.u8();
      const std::uint64_t len = prefix_reader.u64();
      const std::uint64_t left = size_ - at - kRecordPrefix;
      if (op == 0) {
        stop(at, "no record at offset " + std::to_string(at) +
                     " (opcode 0x00: zeros or garbage from there on)");
        break;
      }
      if (len > left) {
        if (op == detail::kChunk) {
          cut_chunk(at, len, left);
          stop(at, "cut inside the Chunk at offset " + std::to_string(at) + " (" +
                       std::to_string(kRecordPrefix + left) + " of its " +
                       std::to_string(kRecordPrefix + len) + " bytes in the file)");
        } else {
          stop(at, "cut inside the " + op_name(op) + " record at offset " + std::to_string(at) +
                       " (" + std::to_string(kRecordPrefix + left) + " of its " +
                       std::to_string(kRecordPrefix + len) + " bytes in the file)");
        }
        break;
      }
      const std::string content = read_at(at + kRecordPrefix, len);
      const std::uint64_t next = at + kRecordPrefix + len;
      if (op == detail::kDataEnd || op == detail::kFooter) {
        report_.data_end = true;
        stop(next, op == detail::kDataEnd ? "Data End" : "Footer");
        break;
      }
      record(at, op, content);
      at = next;
    }
    return finish(report_.end_offset);
  }

 private:
  SalvageReport finish(std::uint64_t at) {
    report_.end_offset = at;
    return std::move(report_);
  }

  void stop(std::uint64_t at, std::string why) {
    report_.end_offset = at;
    report_.end_reason = std::move(why);
  }

  void warn(std::uint64_t at, std::string text) {
    report_.warnings.push_back(Warning{at, std::move(text)});
  }

  std::string read_at(std::uint64_t offset, std::uint64_t n) {
    std::string out(n, '\0');
    file_.clear();
    file_.seekg(static_cast<std::streamoff>(offset));
    file_.read(out.data(), static_cast<std::streamsize>(n));
    if (!file_ || static_cast<std::uint64_t>(file_.gcount()) != n) {
      throw Error(path_.string() + ": read of " + std::to_string(n) + " bytes at offset " +
                  std::to_string(offset) + " failed");
    }
    return out;
  }

  // Footer record and closing magic at the end.
  bool closed() {
    const std::uint64_t magic = detail::kMagic.size();
    const std::uint64_t tail = kRecordPrefix + detail::kFooterContent + magic;
    if (size_ < magic + tail) return false;
    const std::string end = read_at(size_ - tail, tail);
    if (end.substr(kRecordPrefix + detail::kFooterContent) != detail::kMagic) return false;
    ByteReader r(end);
    return r.u8() == detail::kFooter && r.u64() == detail::kFooterContent;
  }

  // The Header record after the magic; false if the file ends inside it.
  bool header(std::uint64_t& at) {
    if (size_ - at < kRecordPrefix) {
      stop(at, "cut inside the Header record at offset " + std::to_string(at));
      return false;
    }
    const std::string prefix_bytes = read_at(at, kRecordPrefix);
    ByteReader prefix(prefix_bytes);
    const std::uint8_t op = prefix.u8();
    const std::uint64_t len = prefix.u64();
    if (op != detail::kHeader) {
      throw Error(path_.string() + ": malformed MCAP: the record after the magic is " +
                  op_name(op) + ", not a Header");
    }
    if (len > size_ - at - kRecordPrefix) {
      stop(at, "cut inside the Header record at offset " + std::to_string(at));
      return false;
    }
    Header h;
    try {
      const std::string content = read_at(at + kRecordPrefix, len);
      ByteReader r(content);
      h.profile = r.str();
      h.library = r.str();
    } catch (const ParseError& e) {
      warn(at, "invalid Header record at offset " + std::to_string(at) + ": " + e.what());
    }
    if (sink_.header) sink_.header(h);
    at += kRecordPrefix + len;
    return true;
  }

  void record(std::uint64_t at, std::uint8_t op, const std::string& content) {
    try {
      switch (op) {
        case detail::kSchema:
          emit(detail::parse_schema(content));
          break;
        case detail::kChannel:
          emit(detail::parse_channel(content));
          break;
        case detail::kMessage:
          emit(detail::parse_message(content));
          ++report_.loose_messages;
          break;
        case detail::kMetadata: {
          const Metadata md = detail::parse_metadata(content);
          ++report_.metadata;
          if (sink_.metadata) sink_.metadata(md);
          break;
        }
        case detail::kChunk:
          chunk(at, content);
          break;
        case detail::kMessageIndex:
          break;
        case detail::kAttachment:
          ++report_.attachments;
          warn(at, "Attachment record at offset " + std::to_string(at) + ": not carried over");
          break;
        case detail::kHeader:
          warn(at, "second Header record at offset " + std::to_string(at) + ": skipped");
          break;
        default:
          warn(at, op_name(op) + " record at offset " + std::to_string(at) +
                       " in the Data section: skipped");
          break;
      }
    } catch (const ParseError& e) {
      warn(at, "invalid " + op_name(op) + " record at offset " + std::to_string(at) + ": " +
                   e.what() + ": skipped");
      if (op == detail::kChunk) {
        SkippedChunk skipped;
        skipped.offset = at;
        skipped.reason = std::string("invalid fields: ") + e.what();
        report_.skipped.push_back(skipped);
      }
    }
  }

  void emit(const ChunkRecord& r) {
    if (const auto* s = std::get_if<Schema>(&r)) {
      ++report_.schemas;
      if (sink_.schema) sink_.schema(*s);
    } else if (const auto* ch = std::get_if<Channel>(&r)) {
      ++report_.channels;
      if (sink_.channel) sink_.channel(*ch);
    } else if (sink_.message) {
      sink_.message(std::get<Message>(r));
    }
  }

  // The records of `records`, all of them or (on a malformed one) none.
  static std::vector<ChunkRecord> chunk_records(std::string_view records) {
    std::vector<ChunkRecord> out;
    ByteReader r(records);
    while (r.remaining() > 0) {
      const std::uint8_t op = r.u8();
      const std::string_view content = r.bytes(r.u64());
      if (op == detail::kMessage) out.emplace_back(detail::parse_message(content));
      if (op == detail::kSchema) out.emplace_back(detail::parse_schema(content));
      if (op == detail::kChannel) out.emplace_back(detail::parse_channel(content));
    }
    return out;
  }

  // Spec "Chunk", complete in the file.
  void chunk(std::uint64_t at, std::string_view content) {
    SkippedChunk info;
    info.offset = at;
    ByteReader r(content);
    info.message_start_time = r.u64();
    info.message_end_time = r.u64();
    info.uncompressed_size = r.u64();
    const std::uint32_t crc = r.u32();
    info.compression = std::string(r.str());
    std::string_view records = r.bytes(r.u64());
    std::string storage;
    auto skip = [&](std::string reason) {
      info.reason = std::move(reason);
      warn(at, "Chunk at offset " + std::to_string(at) + ": " + info.reason + ": skipped");
      report_.skipped.push_back(info);
    };
    if (info.compression.empty()) {
      if (records.size() != info.uncompressed_size) {
        return skip("holds " + std::to_string(records.size()) + " bytes of records, not the " +
                    std::to_string(info.uncompressed_size) + " it says");
      }
    } else if (info.compression == "zstd" || info.compression == "lz4") {
      if (info.uncompressed_size > kMaxChunkUncompressedBytes) {
        return skip("says it holds " + std::to_string(info.uncompressed_size) +
                    " bytes uncompressed, more than the limit");
      }
      try {
        detail::decompress(info.compression, records, info.uncompressed_size, storage);
      } catch (const ParseError& e) {
        return skip(info.compression + ": " + e.what());
      } catch (const std::bad_alloc&) {
        return skip("no memory to decompress it");
      }
      records = storage;
    } else {
      return skip("unknown compression '" + info.compression + "'");
    }
    if (crc != 0 && crc32(records) != crc) return skip("CRC mismatch");
    std::vector<ChunkRecord> parsed;
    try {
      parsed = chunk_records(records);
    } catch (const ParseError& e) {
      return skip(std::string("invalid record inside: ") + e.what());
    }
    if (sink_.chunk) sink_.chunk(info.compression);
    for (const ChunkRecord& rec : parsed) {
      if (std::holds_alternative<Message>(rec)) ++report_.chunk_messages;
      emit(rec);
    }
    ++report_.chunks;
    ++report_.chunks_by_compression[info.compression.empty() ? "none" : info.compression];
    report_.chunk_record_bytes += records.size();
  }

  // A Chunk the file ends inside: its whole records if it is not compressed (the CRC covers
  // bytes that are missing, so they cannot be checked).
  void cut_chunk(std::uint64_t at, std::uint64_t len, std::uint64_t left) {
    CutChunk c;
    c.offset = at;
    c.record_bytes = kRecordPrefix + len;
    c.present_bytes = kRecordPrefix + left;
    const std::string content = read_at(at + kRecordPrefix, left);
    ByteReader r(content);
    try {
      c.message_start_time = r.u64();
      c.message_end_time = r.u64();
      c.uncompressed_size = r.u64();
      r.u32();  // uncompressed_crc
      c.compression = std::string(r.str());
      const std::uint64_t records_length = r.u64();
      c.records_present = std::min(records_length, r.remaining());
      c.fields_complete = true;
    } catch (const ParseError&) {
      report_.cut = c;
      return;
    }
    if (c.compression.empty()) {
      ByteReader records(r.bytes(c.records_present));
      bool announced = false;
      while (records.remaining() >= kRecordPrefix) {
        const std::uint64_t start = records.pos();
        const std::uint8_t op = records.u8();
        const std::uint64_t n = records.u64();
        if (n > records.remaining()) break;
        const std::string_view body = records.bytes(n);
        try {
          if (op == detail::kMessage) {
            const Message m = detail::parse_message(body);
            if (!announced && sink_.chunk) sink_.chunk(c.compression);
            announced = true;
            ++c.salvaged_messages;
            c.last_salvaged_log_time = m.log_time;
            emit(m);
          } else if (op == detail::kSchema) {
            emit(detail::parse_schema(body));
          } else if (op == detail::kChannel) {
            emit(detail::parse_channel(body));
          }
        } catch (const ParseError& e) {
          warn(at, "invalid record at byte " + std::to_string(start) +
                       " of the cut Chunk at offset " + std::to_string(at) + ": " + e.what() +
                       ": salvage stops there");
          break;
        }
        c.records_used = records.pos();
      }
    }
    report_.cut = c;
  }

  std::filesystem::path path_;
  const SalvageSink& sink_;
  std::ifstream file_;
  std::uint64_t size_ = 0;
  SalvageReport report_;
};

}  // namespace

SalvageReport salvage(const std::filesystem::path& path, const SalvageSink& sink) {
  return Scan(path, sink).run();
}

}  // namespace helmtune::mcap
