#include "compression.hpp"

#include <lz4frame.h>
#include <zstd.h>
#include <zstd_errors.h>

#include <memory>

#include "records.hpp"

namespace helmtune::mcap {

std::string_view to_string(Compression compression) {
  switch (compression) {
    case Compression::kNone:
      return "none";
    case Compression::kZstd:
      return "zstd";
    case Compression::kLz4:
      return "lz4";
  }
  return "none";
}

std::optional<Compression> parse_compression(std::string_view name) {
  if (name == "none") return Compression::kNone;
  if (name == "zstd") return Compression::kZstd;
  if (name == "lz4") return Compression::kLz4;
  return std::nullopt;
}

namespace detail {

std::string_view spec_string(Compression compression) {
  return compression == Compression::kNone ? std::string_view() : to_string(compression);
}

Compressor::Compressor(Compression compression, int zstd_level)
    : compression_(compression), zstd_level_(zstd_level) {
  if (compression_ == Compression::kZstd) {
    if (zstd_level_ < ZSTD_minCLevel() || zstd_level_ > ZSTD_maxCLevel()) {
      throw std::invalid_argument(
          "mcap::Writer: zstd_level must be in [" + std::to_string(ZSTD_minCLevel()) + ", " +
          std::to_string(ZSTD_maxCLevel()) + "], got " + std::to_string(zstd_level_));
    }
    zstd_ = ZSTD_createCCtx();
    if (zstd_ == nullptr) throw Error("mcap::Writer: cannot create a zstd context");
  }
}

Compressor::~Compressor() { ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(zstd_)); }

void Compressor::compress(std::string_view records, std::string& out) {
  switch (compression_) {
    case Compression::kNone:
      out.assign(records);
      return;
    case Compression::kZstd: {
      out.resize(ZSTD_compressBound(records.size()));
      const std::size_t n =
          ZSTD_compressCCtx(static_cast<ZSTD_CCtx*>(zstd_), out.data(), out.size(), records.data(),
                            records.size(), zstd_level_);
      if (ZSTD_isError(n)) {
        throw Error(std::string("mcap::Writer: zstd compression failed: ") + ZSTD_getErrorName(n));
      }
      out.resize(n);
      return;
    }
    case Compression::kLz4: {
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.contentSize = records.size();
      out.resize(LZ4F_compressFrameBound(records.size(), &prefs));
      const std::size_t n =
          LZ4F_compressFrame(out.data(), out.size(), records.data(), records.size(), &prefs);
      if (LZ4F_isError(n)) {
        throw Error(std::string("mcap::Writer: lz4 compression failed: ") + LZ4F_getErrorName(n));
      }
      out.resize(n);
      return;
    }
  }
}

namespace {

std::string more_than(std::uint64_t uncompressed_size) {
  return "decompresses to more than the " + std::to_string(uncompressed_size) +
         " bytes of its uncompressed_size";
}

void decompress_zstd(std::string_view data, std::uint64_t uncompressed_size, std::string& out) {
  // The first frame's header alone can show the size is wrong, before any allocation.
  const unsigned long long first = ZSTD_getFrameContentSize(data.data(), data.size());
  if (first == ZSTD_CONTENTSIZE_ERROR) throw ParseError("invalid zstd data (no frame header)");
  if (first != ZSTD_CONTENTSIZE_UNKNOWN && first > uncompressed_size) {
    throw ParseError(more_than(uncompressed_size) + " (its zstd frame says " +
                     std::to_string(first) + ")");
  }
  out.resize(uncompressed_size);
  const std::size_t n = ZSTD_decompress(out.data(), out.size(), data.data(), data.size());
  if (ZSTD_isError(n)) {
    if (ZSTD_getErrorCode(n) == ZSTD_error_dstSize_tooSmall) {
      throw ParseError(more_than(uncompressed_size));
    }
    throw ParseError(std::string("invalid zstd data (") + ZSTD_getErrorName(n) + ")");
  }
  if (n != uncompressed_size) {
    throw ParseError("decompresses to " + std::to_string(n) + " bytes, not the " +
                     std::to_string(uncompressed_size) + " of its uncompressed_size");
  }
}

struct Lz4ContextDeleter {
  void operator()(LZ4F_dctx* ctx) const { LZ4F_freeDecompressionContext(ctx); }
};

void decompress_lz4(std::string_view data, std::uint64_t uncompressed_size, std::string& out) {
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) {
    throw ParseError("cannot create an lz4 context");
  }
  const std::unique_ptr<LZ4F_dctx, Lz4ContextDeleter> ctx(raw);
  out.resize(uncompressed_size);
  std::size_t in = 0;
  std::size_t produced = 0;
  // Frame after frame until the data is used up; no progress means cut data or a full output.
  for (;;) {
    std::size_t dst_n = out.size() - produced;
    std::size_t src_n = data.size() - in;
    const std::size_t hint = LZ4F_decompress(ctx.get(), out.data() + produced, &dst_n,
                                             data.data() + in, &src_n, nullptr);
    if (LZ4F_isError(hint)) {
      throw ParseError(std::string("invalid lz4 data (") + LZ4F_getErrorName(hint) + ")");
    }
    in += src_n;
    produced += dst_n;
    if (hint == 0 && in == data.size()) break;
    if (hint != 0 && src_n == 0 && dst_n == 0) {
      if (produced == out.size()) throw ParseError(more_than(uncompressed_size));
      throw ParseError("lz4 data ends inside a frame");
    }
  }
  if (produced != uncompressed_size) {
    throw ParseError("decompresses to " + std::to_string(produced) + " bytes, not the " +
                     std::to_string(uncompressed_size) + " of its uncompressed_size");
  }
}

}  // namespace

void decompress(std::string_view compression, std::string_view data,
                std::uint64_t uncompressed_size, std::string& out) {
  if (compression == "zstd") {
    decompress_zstd(data, uncompressed_size, out);
  } else if (compression == "lz4") {
    decompress_lz4(data, uncompressed_size, out);
  } else {
    throw ParseError("unknown compression '" + std::string(compression) + "'");
  }
}

}  // namespace detail
}  // namespace helmtune::mcap
