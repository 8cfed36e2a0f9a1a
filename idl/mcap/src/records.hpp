// MCAP wire format (spec "Serialization"): little-endian integers, String = uint32 length +
// bytes, Map / Array = uint32 byte length + entries, record = opcode byte + uint64 length +
// content.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>

namespace helmtune::mcap::detail {

// Spec "Magic": 0x89 M C A P 0x30 \r \n.
inline constexpr std::string_view kMagic{"\x89MCAP0\r\n", 8};
// Opcode byte + uint64 content length.
inline constexpr std::uint64_t kRecordPrefix = 9;

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// The spec's name of an opcode ("Chunk Index"), "unknown" for another byte.
const char* op_name(std::uint8_t op);

// Footer content: summary_start, summary_offset_start, summary_crc.
inline constexpr std::uint64_t kFooterContent = 8 + 8 + 4;

// Appends little-endian fields to a byte string.
class ByteWriter {
 public:
  void u8(std::uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void bytes(std::string_view b) { out_.append(b); }
  // String: uint32 length prefix (throws std::length_error past 4 GiB).
  void str(std::string_view s);
  // Map<string, string>: uint32 byte length, then key/value Strings.
  void string_map(const std::map<std::string, std::string>& m);
  // Record framing: opcode + uint64 length of `content`.
  void record(std::uint8_t op, std::string_view content);

  std::string& buffer() { return out_; }
  std::size_t size() const { return out_.size(); }

 private:
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
  }
  std::string out_;
};

// Malformed content inside a framed record.
class ParseError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bounds-checked little-endian reads from a byte string; every read past the end throws
// ParseError.
class ByteReader {
 public:
  explicit ByteReader(std::string_view data) : data_(data) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(take(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(take(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(take(4)); }
  std::uint64_t u64() { return take(8); }
  std::string_view bytes(std::uint64_t n);
  std::string_view str() { return bytes(u32()); }
  std::map<std::string, std::string> string_map();
  std::string_view rest() { return bytes(remaining()); }
  std::uint64_t remaining() const { return data_.size() - pos_; }
  std::uint64_t pos() const { return pos_; }

 private:
  std::uint64_t take(int n);
  std::string_view data_;
  std::uint64_t pos_ = 0;
};

}  // namespace helmtune::mcap::detail
