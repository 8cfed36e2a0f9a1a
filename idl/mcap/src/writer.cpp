#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <limits>
#include <mutex>
#include <thread>
#include <utility>

#include "compression.hpp"
#include "helmtune/mcap/crc32.hpp"
#include "helmtune/mcap/mcap.hpp"
#include "records.hpp"

#ifndef HELMTUNE_MCAP_VERSION
#define HELMTUNE_MCAP_VERSION "unknown"
#endif

namespace helmtune::mcap {

using detail::ByteWriter;

std::string default_library() { return std::string("helmtune ") + HELMTUNE_MCAP_VERSION; }

namespace {

// What the Summary section needs to know about one written Chunk (spec "Chunk Index").
struct ChunkIndexEntry {
  std::uint64_t start_time = 0;
  std::uint64_t end_time = 0;
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::uint64_t compressed_size = 0;
  std::uint64_t records_size = 0;  // uncompressed
};

// Spec "Metadata Index".
struct MetadataIndexEntry {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::string name;
};

std::string schema_record(const Schema& s) {
  ByteWriter c;
  c.u16(s.id);
  c.str(s.name);
  c.str(s.encoding);
  c.str(s.data);
  ByteWriter r;
  r.record(detail::kSchema, c.buffer());
  return std::move(r.buffer());
}

std::string channel_record(const Channel& ch) {
  ByteWriter c;
  c.u16(ch.id);
  c.u16(ch.schema_id);
  c.str(ch.topic);
  c.str(ch.message_encoding);
  c.string_map(ch.metadata);
  ByteWriter r;
  r.record(detail::kChannel, c.buffer());
  return std::move(r.buffer());
}

}  // namespace

struct Writer::State {
  State(const std::filesystem::path& p, WriterOptions o)
      : path(p), options(std::move(o)), compressor(options.compression, options.zstd_level) {}

  std::filesystem::path path;
  WriterOptions options;
  detail::Compressor compressor;
  std::string compressed;  // reused between Chunks
  int fd = -1;
  std::uint64_t offset = 0;
  Crc32 data_crc;  // every byte before Data End, magic and Header included
  std::vector<Schema> schemas;
  std::vector<Channel> channels;

  // The open Chunk.
  ByteWriter chunk_records;
  std::uint64_t chunk_start = 0;
  std::uint64_t chunk_end = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index;

  std::vector<ChunkIndexEntry> chunk_indexes;
  std::vector<MetadataIndexEntry> metadata_indexes;
  Statistics stats;

  // WriterOptions::background_fsync: sync() asks this thread to fsync; an fsync it could not
  // do is thrown by the next sync() (or close()).
  std::thread syncer;
  std::mutex sync_mutex;
  std::condition_variable sync_wake;
  bool sync_asked = false;
  bool sync_stop = false;
  int sync_error = 0;

  ~State() { stop_syncer(); }
  State(const State&) = delete;
  State& operator=(const State&) = delete;

  void start_syncer() {
    syncer = std::thread([this] {
      std::unique_lock<std::mutex> lock(sync_mutex);
      for (;;) {
        sync_wake.wait(lock, [this] { return sync_asked || sync_stop; });
        if (sync_stop) return;  // close() fsyncs once more itself
        sync_asked = false;
        lock.unlock();
        const int err = ::fsync(fd) != 0 ? errno : 0;
        lock.lock();
        if (err != 0 && sync_error == 0) sync_error = err;
      }
    });
  }

  void stop_syncer() {
    if (!syncer.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(sync_mutex);
      sync_stop = true;
    }
    sync_wake.notify_one();
    syncer.join();
  }

  [[noreturn]] void fail(const std::string& what) {
    const int err = errno;
    stop_syncer();  // before the descriptor is closed under it
    if (fd >= 0) ::close(fd);
    fd = -1;
    throw Error(path.string() + ": " + what + ": " + std::strerror(err));
  }

  // One write(2) for the whole buffer (looping only on a short write or EINTR).
  void write_all(std::string_view bytes, bool in_data_section) {
    if (in_data_section) data_crc.update(bytes);
    const char* p = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0) {
      const ssize_t n = ::write(fd, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        fail("write failed");
      }
      p += n;
      left -= static_cast<std::size_t>(n);
    }
    offset += bytes.size();
  }

  void sync() {
    if (!options.fsync) return;
    if (syncer.joinable()) {
      int err = 0;
      {
        std::lock_guard<std::mutex> lock(sync_mutex);
        err = sync_error;
        sync_asked = true;
      }
      if (err != 0) {
        errno = err;
        fail("fsync failed");
      }
      sync_wake.notify_one();
      return;
    }
    if (sync_error != 0) {  // of the stopped syncer
      errno = sync_error;
      fail("fsync failed");
    }
    if (::fsync(fd) != 0) fail("fsync failed");
  }

  // Writes the open Chunk and its Message Index records (spec "Chunk", "Message Index").
  void write_chunk() {
    if (chunk_index.empty()) return;
    const std::string& records = chunk_records.buffer();
    ByteWriter content;
    content.u64(chunk_start);
    content.u64(chunk_end);
    content.u64(records.size());
    content.u32(crc32(records));
    content.str(detail::spec_string(options.compression));
    std::string_view body = records;
    if (options.compression != Compression::kNone) {
      compressor.compress(records, compressed);
      body = compressed;
    }
    content.u64(body.size());
    content.bytes(body);
    ByteWriter out;
    out.record(detail::kChunk, content.buffer());

    ChunkIndexEntry entry;
    entry.start_time = chunk_start;
    entry.end_time = chunk_end;
    entry.offset = offset;
    entry.length = out.size();
    entry.compressed_size = body.size();
    entry.records_size = records.size();
    for (auto& [channel_id, index] : chunk_index) {
      std::stable_sort(index.begin(), index.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      ByteWriter mi;
      mi.u16(channel_id);
      mi.u32(static_cast<std::uint32_t>(index.size() * 16));
      for (const auto& [log_time, record_offset] : index) {
        mi.u64(log_time);
        mi.u64(record_offset);
      }
      entry.message_index_offsets[channel_id] = offset + out.size();
      out.record(detail::kMessageIndex, mi.buffer());
    }
    entry.message_index_length = out.size() - entry.length;

    write_all(out.buffer(), true);
    chunk_indexes.push_back(std::move(entry));
    ++stats.chunk_count;
    chunk_records.buffer().clear();
    chunk_index.clear();
  }

  void require_open() const {
    if (fd < 0) throw std::logic_error("mcap::Writer: not open");
  }
};

Writer::Writer() = default;
Writer::~Writer() {
  try {
    close();
  } catch (...) {
    // A destructor cannot report; call close() to see errors.
  }
}
Writer::Writer(Writer&&) noexcept = default;
Writer& Writer::operator=(Writer&& other) noexcept {
  if (this != &other) {
    try {
      close();
    } catch (...) {
      // As in the destructor.
    }
    state_ = std::move(other.state_);
  }
  return *this;
}

void Writer::open(const std::filesystem::path& path, WriterOptions options) {
  close();
  if (options.chunk_size == 0) throw std::invalid_argument("mcap::Writer: chunk_size is 0");
  if (options.compression != Compression::kNone && options.compression != Compression::kZstd &&
      options.compression != Compression::kLz4) {
    throw std::invalid_argument("mcap::Writer: unknown compression " +
                                std::to_string(static_cast<int>(options.compression)));
  }
  auto state = std::make_unique<State>(path, std::move(options));  // checks zstd_level
  state->fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (state->fd < 0) state->fail("cannot create");
  ByteWriter header;
  header.str(state->options.profile);
  header.str(state->options.library);
  ByteWriter out;
  out.bytes(detail::kMagic);
  out.record(detail::kHeader, header.buffer());
  state->write_all(out.buffer(), true);
  state->sync();
  if (state->options.fsync && state->options.background_fsync) state->start_syncer();
  state_ = std::move(state);
}

bool Writer::is_open() const { return state_ && state_->fd >= 0; }

const std::filesystem::path& Writer::path() const {
  static const std::filesystem::path kEmpty;
  return state_ ? state_->path : kEmpty;
}

std::uint16_t Writer::add_schema(std::string_view name, std::string_view encoding,
                                 std::string_view data) {
  if (!is_open()) throw std::logic_error("mcap::Writer: not open");
  for (const Schema& s : state_->schemas) {
    if (s.name == name && s.encoding == encoding && s.data == data) return s.id;
  }
  if (state_->schemas.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::length_error("mcap::Writer: too many schemas");
  }
  Schema s;
  s.id = static_cast<std::uint16_t>(state_->schemas.size() + 1);
  s.name = name;
  s.encoding = encoding;
  s.data = data;
  state_->write_all(schema_record(s), true);
  state_->schemas.push_back(std::move(s));
  return state_->schemas.back().id;
}

std::uint16_t Writer::add_channel(std::string_view topic, std::string_view message_encoding,
                                  std::uint16_t schema_id, const KeyValueMap& metadata) {
  if (!is_open()) throw std::logic_error("mcap::Writer: not open");
  if (schema_id > state_->schemas.size()) {
    throw std::invalid_argument("mcap::Writer: unknown schema id " + std::to_string(schema_id));
  }
  for (const Channel& ch : state_->channels) {
    if (ch.topic == topic && ch.message_encoding == message_encoding && ch.schema_id == schema_id &&
        ch.metadata == metadata) {
      return ch.id;
    }
  }
  if (state_->channels.size() > std::numeric_limits<std::uint16_t>::max()) {
    throw std::length_error("mcap::Writer: too many channels");
  }
  Channel ch;
  ch.id = static_cast<std::uint16_t>(state_->channels.size());
  ch.schema_id = schema_id;
  ch.topic = topic;
  ch.message_encoding = message_encoding;
  ch.metadata = metadata;
  state_->write_all(channel_record(ch), true);
  state_->channels.push_back(std::move(ch));
  return state_->channels.back().id;
}

void Writer::write_message(std::uint16_t channel_id, std::uint32_t sequence,
                           std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                           std::span<const std::uint8_t> data) {
  if (!is_open()) throw std::logic_error("mcap::Writer: not open");
  State& s = *state_;
  if (channel_id >= s.channels.size()) {
    throw std::invalid_argument("mcap::Writer: unknown channel id " + std::to_string(channel_id));
  }
  ByteWriter content;
  content.u16(channel_id);
  content.u32(sequence);
  content.u64(log_time_ns);
  content.u64(publish_time_ns);
  content.bytes(std::string_view(reinterpret_cast<const char*>(data.data()), data.size()));

  if (s.chunk_index.empty()) {
    s.chunk_start = log_time_ns;
    s.chunk_end = log_time_ns;
  }
  s.chunk_start = std::min(s.chunk_start, log_time_ns);
  s.chunk_end = std::max(s.chunk_end, log_time_ns);
  s.chunk_index[channel_id].emplace_back(log_time_ns, s.chunk_records.size());
  s.chunk_records.record(detail::kMessage, content.buffer());

  if (s.stats.message_count == 0) {
    s.stats.message_start_time = log_time_ns;
    s.stats.message_end_time = log_time_ns;
  }
  ++s.stats.message_count;
  ++s.stats.channel_message_counts[channel_id];
  s.stats.message_start_time = std::min(s.stats.message_start_time, log_time_ns);
  s.stats.message_end_time = std::max(s.stats.message_end_time, log_time_ns);

  const auto interval_ns = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(s.options.flush_interval).count());
  if (s.chunk_records.size() >= s.options.chunk_size ||
      s.chunk_end - s.chunk_start >= interval_ns) {
    flush();
  }
}

void Writer::write_metadata(std::string_view name, const KeyValueMap& metadata) {
  if (!is_open()) throw std::logic_error("mcap::Writer: not open");
  ByteWriter content;
  content.str(name);
  content.string_map(metadata);
  ByteWriter out;
  out.record(detail::kMetadata, content.buffer());
  MetadataIndexEntry entry;
  entry.offset = state_->offset;
  entry.length = out.size();
  entry.name = name;
  state_->write_all(out.buffer(), true);
  state_->metadata_indexes.push_back(std::move(entry));
  ++state_->stats.metadata_count;
  state_->sync();
}

void Writer::flush() {
  if (!is_open()) return;
  state_->write_chunk();
  state_->sync();
}

void Writer::close() {
  if (!is_open()) return;
  State& s = *state_;
  s.write_chunk();

  ByteWriter out;
  {
    ByteWriter data_end;
    data_end.u32(s.data_crc.value());
    out.record(detail::kDataEnd, data_end.buffer());
  }
  const std::uint64_t summary_start = s.offset + out.size();

  // Summary section, one group per record type (spec "Summary Section"), and a Summary Offset
  // record for each group.
  struct Group {
    std::uint8_t op;
    std::uint64_t start;
    std::uint64_t length;
  };
  std::vector<Group> groups;
  auto begin_group = [&](std::uint8_t op) {
    groups.push_back(Group{op, s.offset + out.size(), 0});
  };
  auto end_group = [&]() {
    Group& g = groups.back();
    g.length = s.offset + out.size() - g.start;
    if (g.length == 0) groups.pop_back();
  };

  begin_group(detail::kSchema);
  for (const Schema& schema : s.schemas) out.bytes(schema_record(schema));
  end_group();

  begin_group(detail::kChannel);
  for (const Channel& ch : s.channels) out.bytes(channel_record(ch));
  end_group();

  begin_group(detail::kChunkIndex);
  for (const ChunkIndexEntry& e : s.chunk_indexes) {
    ByteWriter c;
    c.u64(e.start_time);
    c.u64(e.end_time);
    c.u64(e.offset);
    c.u64(e.length);
    c.u32(static_cast<std::uint32_t>(e.message_index_offsets.size() * 10));
    for (const auto& [channel_id, mi_offset] : e.message_index_offsets) {
      c.u16(channel_id);
      c.u64(mi_offset);
    }
    c.u64(e.message_index_length);
    c.str(detail::spec_string(s.options.compression));
    c.u64(e.compressed_size);
    c.u64(e.records_size);  // uncompressed_size
    out.record(detail::kChunkIndex, c.buffer());
  }
  end_group();

  begin_group(detail::kMetadataIndex);
  for (const MetadataIndexEntry& e : s.metadata_indexes) {
    ByteWriter c;
    c.u64(e.offset);
    c.u64(e.length);
    c.str(e.name);
    out.record(detail::kMetadataIndex, c.buffer());
  }
  end_group();

  begin_group(detail::kStatistics);
  {
    Statistics& st = s.stats;
    st.schema_count = static_cast<std::uint16_t>(s.schemas.size());
    st.channel_count = static_cast<std::uint32_t>(s.channels.size());
    ByteWriter c;
    c.u64(st.message_count);
    c.u16(st.schema_count);
    c.u32(st.channel_count);
    c.u32(st.attachment_count);
    c.u32(st.metadata_count);
    c.u32(st.chunk_count);
    c.u64(st.message_start_time);
    c.u64(st.message_end_time);
    c.u32(static_cast<std::uint32_t>(st.channel_message_counts.size() * 10));
    for (const auto& [channel_id, count] : st.channel_message_counts) {
      c.u16(channel_id);
      c.u64(count);
    }
    out.record(detail::kStatistics, c.buffer());
  }
  end_group();

  const std::uint64_t summary_offset_start = s.offset + out.size();
  for (const Group& g : groups) {
    ByteWriter c;
    c.u8(g.op);
    c.u64(g.start);
    c.u64(g.length);
    out.record(detail::kSummaryOffset, c.buffer());
  }

  // Footer: the CRC covers the Summary and Summary Offset sections and the Footer up to and
  // including summary_offset_start.
  const std::size_t summary_pos = static_cast<std::size_t>(summary_start - s.offset);
  out.u8(detail::kFooter);
  out.u64(detail::kFooterContent);
  out.u64(summary_start);
  out.u64(summary_offset_start);
  out.u32(crc32(std::string_view(out.buffer()).substr(summary_pos)));
  out.bytes(detail::kMagic);

  s.write_all(out.buffer(), false);
  s.stop_syncer();
  s.sync();
  if (::close(s.fd) != 0) {
    s.fd = -1;
    throw Error(s.path.string() + ": close failed: " + std::strerror(errno));
  }
  s.fd = -1;
}

std::uint64_t Writer::bytes_written() const { return state_ ? state_->offset : 0; }

std::uint64_t Writer::buffered_bytes() const { return state_ ? state_->chunk_records.size() : 0; }

}  // namespace helmtune::mcap
