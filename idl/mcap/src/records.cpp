#include "records.hpp"

#include <limits>

namespace helmtune::mcap::detail {

const char* op_name(std::uint8_t op) {
  switch (op) {
    case kHeader:
      return "Header";
    case kFooter:
      return "Footer";
    case kSchema:
      return "Schema";
    case kChannel:
      return "Channel";
    case kMessage:
      return "Message";
    case kChunk:
      return "Chunk";
    case kMessageIndex:
      return "Message Index";
    case kChunkIndex:
      return "Chunk Index";
    case kAttachment:
      return "Attachment";
    case kAttachmentIndex:
      return "Attachment Index";
    case kStatistics:
      return "Statistics";
    case kMetadata:
      return "Metadata";
    case kMetadataIndex:
      return "Metadata Index";
    case kSummaryOffset:
      return "Summary Offset";
    case kDataEnd:
      return "Data End";
    default:
      return "unknown";
  }
}

void ByteWriter::str(std::string_view s) {
  if (s.size() > std::numeric_limits<std::uint32_t>::max()) {
    throw std::length_error("mcap: string longer than 4 GiB");
  }
  u32(static_cast<std::uint32_t>(s.size()));
  bytes(s);
}

void ByteWriter::string_map(const std::map<std::string, std::string>& m) {
  ByteWriter entries;
  for (const auto& [key, value] : m) {
    entries.str(key);
    entries.str(value);
  }
  if (entries.size() > std::numeric_limits<std::uint32_t>::max()) {
    throw std::length_error("mcap: map longer than 4 GiB");
  }
  u32(static_cast<std::uint32_t>(entries.size()));
  bytes(entries.buffer());
}

void ByteWriter::record(std::uint8_t op, std::string_view content) {
  u8(op);
  u64(content.size());
  bytes(content);
}

std::uint64_t ByteReader::take(int n) {
  if (remaining() < static_cast<std::uint64_t>(n)) {
    throw ParseError("field runs past the end of the record");
  }
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) {
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(data_[pos_ + i])) << (8 * i);
  }
  pos_ += static_cast<std::uint64_t>(n);
  return v;
}

std::string_view ByteReader::bytes(std::uint64_t n) {
  if (n > remaining()) throw ParseError("field runs past the end of the record");
  std::string_view out = data_.substr(pos_, n);
  pos_ += n;
  return out;
}

std::map<std::string, std::string> ByteReader::string_map() {
  ByteReader entries(bytes(u32()));
  std::map<std::string, std::string> out;
  while (entries.remaining() > 0) {
    std::string key(entries.str());
    std::string value(entries.str());
    out.insert_or_assign(std::move(key), std::move(value));
  }
  return out;
}

}  // namespace helmtune::mcap::detail
