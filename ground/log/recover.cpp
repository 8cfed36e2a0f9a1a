// helmtune-log recover: a file that was not closed rewritten as an indexed MCAP file.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <map>
#include <ostream>
#include <system_error>
#include <variant>

#include "log_core.hpp"

namespace helmtune::log {
namespace {

namespace fs = std::filesystem;

void fsync_path(const fs::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0 || ::fsync(fd) != 0) {
    const int err = errno;
    if (fd >= 0) ::close(fd);
    throw std::runtime_error("cannot fsync " + path.string() + ": " + std::strerror(err));
  }
  ::close(fd);
}

// Removes the temporary file unless released.
struct TempFile {
  fs::path path;
  bool keep = false;
  ~TempFile() {
    if (keep) return;
    std::error_code ec;
    fs::remove(path, ec);
  }
};

std::string range_text(std::uint64_t a, std::uint64_t b) {
  return utc_time(a) + " to " + utc_time(b);
}

}  // namespace

RecoverResult recover(const fs::path& in, const fs::path& out, const RecoverOptions& options) {
  RecoverResult result;
  result.in = in;
  result.out = out;
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (fs::equivalent(in, out, ec)) {
      throw UsageError("OUT " + out.string() + " is IN; recover never writes the file it reads");
    }
    if (fs::is_directory(out, ec)) {
      throw UsageError("OUT " + out.string() + " is a directory; give the file to write");
    }
    if (!options.force) {
      throw UsageError("OUT " + out.string() + " exists; --force replaces it");
    }
  } else if (fs::weakly_canonical(in, ec) == fs::weakly_canonical(out, ec)) {
    throw UsageError("OUT " + out.string() + " is IN; recover never writes the file it reads");
  }
  const fs::path dir = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  if (!fs::is_directory(dir, ec)) {
    throw std::runtime_error("cannot write " + out.string() + ": no directory " + dir.string());
  }

  TempFile temp{dir / ("." + out.filename().string() + ".recover-" + std::to_string(::getpid()))};
  mcap::Writer writer;
  mcap::Header header;
  using Pending = std::variant<mcap::Schema, mcap::Channel, mcap::Metadata>;
  std::vector<Pending> pending;  // what came before the writer was opened
  std::map<std::uint16_t, std::uint16_t> schema_ids;
  std::map<std::uint16_t, std::uint16_t> channel_ids;

  const auto add = [&](const Pending& p) {
    if (const auto* s = std::get_if<mcap::Schema>(&p)) {
      schema_ids[s->id] = writer.add_schema(s->name, s->encoding, s->data);
    } else if (const auto* ch = std::get_if<mcap::Channel>(&p)) {
      std::uint16_t schema = 0;
      if (ch->schema_id != 0) {
        const auto it = schema_ids.find(ch->schema_id);
        if (it == schema_ids.end()) {
          result.warnings.push_back("channel " + std::to_string(ch->id) + " (" + ch->topic +
                                    ") names schema " + std::to_string(ch->schema_id) +
                                    ", which is not in the file: written without a schema");
        } else {
          schema = it->second;
        }
      }
      channel_ids[ch->id] =
          writer.add_channel(ch->topic, ch->message_encoding, schema, ch->metadata);
    } else {
      const auto& md = std::get<mcap::Metadata>(p);
      writer.write_metadata(md.name, md.metadata);
    }
  };
  const auto open = [&](const std::string& compression) {
    mcap::WriterOptions w;
    w.profile = header.profile;
    if (!header.library.empty()) w.library = header.library;
    w.fsync = false;  // once, before the rename
    const std::optional<mcap::Compression> c =
        options.compression ? options.compression : mcap::parse_compression(compression);
    w.compression = c.value_or(mcap::Compression::kNone);
    result.compression = std::string(mcap::to_string(w.compression));
    writer.open(temp.path, w);
    for (const Pending& p : pending) add(p);
    pending.clear();
  };

  mcap::SalvageSink sink;
  sink.header = [&](const mcap::Header& h) { header = h; };
  const auto take = [&](Pending p) {
    if (writer.is_open()) {
      add(p);
    } else {
      pending.push_back(std::move(p));
    }
  };
  sink.schema = [&](const mcap::Schema& s) { take(s); };
  sink.channel = [&](const mcap::Channel& ch) { take(ch); };
  sink.metadata = [&](const mcap::Metadata& md) { take(md); };
  sink.chunk = [&](const std::string& compression) {
    if (!writer.is_open()) open(compression);
  };
  sink.message = [&](const mcap::Message& m) {
    if (!writer.is_open()) open("");
    const auto it = channel_ids.find(m.channel_id);
    if (it == channel_ids.end()) {
      ++result.dropped;
      return;
    }
    writer.write_message(it->second, m.sequence, m.log_time, m.publish_time, m.data);
    ++result.messages;
  };
  result.scan = mcap::salvage(in, sink);
  if (!writer.is_open()) open("");
  if (result.dropped > 0) {
    result.warnings.push_back(std::to_string(result.dropped) +
                              " messages on channels without a Channel record: left out");
  }
  const mcap::SalvageReport& scan = result.scan;
  if (scan.cut && scan.cut->fields_complete && scan.chunk_messages > 0) {
    const double per_message =
        static_cast<double>(scan.chunk_record_bytes) / static_cast<double>(scan.chunk_messages);
    const std::uint64_t missing = scan.cut->uncompressed_size > scan.cut->records_used
                                      ? scan.cut->uncompressed_size - scan.cut->records_used
                                      : 0;
    const auto estimate =
        static_cast<std::uint64_t>(std::llround(static_cast<double>(missing) / per_message));
    result.lost_estimate = missing > 0 ? std::max<std::uint64_t>(estimate, 1) : 0;
  }
  writer.write_metadata("recovery", {{"from", in.filename().string()},
                                     {"from_bytes", std::to_string(scan.file_bytes)},
                                     {"messages", std::to_string(result.messages)},
                                     {"scan_end", scan.end_reason},
                                     {"recovered_by", mcap::default_library()}});
  writer.close();

  // Read back before it replaces anything.
  mcap::Reader check;
  check.open(temp.path);
  if (!check.used_summary() || check.statistics().message_count != result.messages ||
      !check.warnings().empty()) {
    throw std::runtime_error("the rewritten file " + temp.path.string() +
                             " does not read back through its summary with " +
                             std::to_string(result.messages) + " messages" +
                             (check.warnings().empty() ? "" : ": " + check.warnings()[0].text));
  }
  result.chunks = check.statistics().chunk_count;
  result.channels = check.channels().size();
  result.schemas = check.schemas().size();
  result.metadata_records = check.metadata().size();
  result.out_bytes = fs::file_size(temp.path);
  fsync_path(temp.path, O_RDONLY);
  fs::rename(temp.path, out, ec);
  if (ec) throw std::runtime_error("cannot rename to " + out.string() + ": " + ec.message());
  temp.keep = true;
  fsync_path(dir, O_RDONLY | O_DIRECTORY);
  return result;
}

void print_recovery(const RecoverResult& r, std::ostream& out) {
  const mcap::SalvageReport& s = r.scan;
  out << "recovered " << r.in.string() << " (" << s.file_bytes << " bytes) into " << r.out.string()
      << " (" << r.out_bytes << " bytes)\n";
  out << "input:    ";
  if (s.data_end) {
    out << (s.closed ? "closed (it has a Footer)" : "not closed (its Summary or Footer is cut)")
        << "; its Data section ends at offset " << s.end_offset << "\n";
  } else {
    out << "not closed; its records end at offset " << s.end_offset << ": " << s.end_reason << "\n";
  }
  out << "chunks:   " << s.chunks << " complete";
  for (const auto& [name, n] : s.chunks_by_compression) out << ", " << name << " " << n;
  out << ": " << s.chunk_messages << " messages\n";
  if (s.loose_messages > 0) out << "loose:    " << s.loose_messages << " messages outside chunks\n";
  for (const mcap::SkippedChunk& k : s.skipped) {
    out << "skipped:  the chunk at offset " << k.offset << " ("
        << (k.compression.empty() ? "none" : k.compression) << "): " << k.reason;
    if (k.message_end_time > 0) {
      out << "; its messages from " << range_text(k.message_start_time, k.message_end_time)
          << " are lost";
    }
    out << "\n";
  }
  if (s.cut) {
    const mcap::CutChunk& c = *s.cut;
    out << "cut:      the chunk at offset " << c.offset << " (" << c.present_bytes << " of its "
        << c.record_bytes << " bytes in the file";
    if (!c.fields_complete) {
      out << "): cut before its records begin, nothing in it can be read\n";
    } else if (!c.compression.empty()) {
      out << ", " << c.compression << ", log time "
          << range_text(c.message_start_time, c.message_end_time)
          << "): a compressed chunk cannot be read in part; its messages are lost";
      if (r.lost_estimate) {
        out << " (about " << *r.lost_estimate
            << ", from its uncompressed size and the bytes per message of the complete chunks)";
      } else {
        out << " (how many is not in the file)";
      }
      out << "\n";
    } else {
      out << ", not compressed, log time " << range_text(c.message_start_time, c.message_end_time)
          << "): " << c.salvaged_messages << " messages salvaged from the first " << c.records_used
          << " of its " << c.uncompressed_size
          << " bytes of records (not CRC-checked: the CRC covers the missing bytes)";
      if (r.lost_estimate && *r.lost_estimate > 0) {
        out << "; lost: the rest, about " << *r.lost_estimate << " messages up to "
            << utc_time(c.message_end_time);
      }
      out << "\n";
    }
  }
  out << "output:   " << r.messages << " messages in " << r.chunks << " chunks (" << r.compression
      << "), " << r.channels << " channels, " << r.schemas << " schemas, " << r.metadata_records
      << " metadata records (with \"recovery\"); summary, chunk indexes, "
      << "statistics and footer written and read back\n";
  for (const mcap::Warning& w : s.warnings) out << "warning: " << w.text << "\n";
  for (const std::string& w : r.warnings) out << "warning: " << w << "\n";
}

}  // namespace helmtune::log
