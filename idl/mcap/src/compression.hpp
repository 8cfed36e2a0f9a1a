// Chunk compression (spec "Chunk": compression "" / "zstd" / "lz4", lz4 being the LZ4 frame
// format) on top of libzstd and liblz4.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "helmtune/mcap/mcap.hpp"

namespace helmtune::mcap::detail {

// The string a Chunk record carries: "", "zstd", "lz4".
std::string_view spec_string(Compression compression);

// Keeps the compression contexts of one writer between Chunks.
class Compressor {
 public:
  Compressor(Compression compression, int zstd_level);
  ~Compressor();
  Compressor(const Compressor&) = delete;
  Compressor& operator=(const Compressor&) = delete;

  // Compresses `records` into `out` (replacing its contents); kNone copies. Throws Error when
  // the library fails.
  void compress(std::string_view records, std::string& out);

 private:
  Compression compression_;
  int zstd_level_;
  void* zstd_ = nullptr;  // ZSTD_CCtx
};

// Decompresses `data` of a Chunk whose compression is `compression` ("zstd" or "lz4") into
// `out`, which ends up exactly `uncompressed_size` bytes long. Throws ParseError saying what
// is wrong: invalid data, more or fewer bytes than uncompressed_size.
void decompress(std::string_view compression, std::string_view data,
                std::uint64_t uncompressed_size, std::string& out);

}  // namespace helmtune::mcap::detail
