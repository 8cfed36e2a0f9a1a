#include "log_core.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <system_error>
#include <utility>

#include "fields.hpp"
#include "merge.hpp"

namespace helmtune::log {
namespace {

std::string meta(const mcap::Reader& reader, const std::string& key) {
  for (const mcap::Metadata& m : reader.metadata()) {
    if (m.name != "helmtune") continue;
    const auto it = m.metadata.find(key);
    if (it != m.metadata.end()) return it->second;
  }
  return {};
}

std::string number(double v, int precision = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

}  // namespace

std::string utc_time(std::uint64_t unix_ns) {
  const auto seconds = static_cast<std::time_t>(unix_ns / 1'000'000'000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%S", &utc);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03uZ", stamp,
                static_cast<unsigned>(unix_ns % 1'000'000'000 / 1'000'000));
  return out;
}

LogInfo read_info(const std::filesystem::path& path) {
  mcap::Reader reader;
  reader.open(path);
  LogInfo info;
  info.path = path;
  std::error_code ec;
  info.file_bytes = std::filesystem::file_size(path, ec);
  info.library = reader.header().library;
  info.profile = reader.header().profile;
  info.vehicle_id = meta(reader, "vehicle_id");
  info.agent_version = meta(reader, "agent_version");
  info.source = source_label(path, reader.metadata());
  info.indexed = reader.used_summary();
  info.attachments = reader.statistics().attachment_count;
  info.metadata = reader.metadata();
  {
    std::map<std::string, CompressionInfo> by_name;
    for (const mcap::ChunkInfo& c : reader.chunks()) {
      const std::string name = c.compression.empty() ? "none" : c.compression;
      CompressionInfo& ci = by_name[name];
      ci.name = name;
      ++ci.chunks;
      ci.stored_bytes += c.compressed_size;
      ci.uncompressed_bytes += c.uncompressed_size;
      ++info.chunks;
    }
    for (auto& [name, ci] : by_name) info.compression.push_back(ci);
  }

  struct Span {
    std::uint64_t first = 0, last = 0;
  };
  std::map<std::uint16_t, TopicInfo> topics;
  std::map<std::uint16_t, Span> spans;
  std::map<std::uint16_t, std::optional<transport::MessageType>> types;
  for (const auto& [id, channel] : reader.channels()) {
    TopicInfo& t = topics[id];
    t.channel_id = id;
    t.topic = channel.topic;
    const auto schema = reader.schemas().find(channel.schema_id);
    t.schema = schema == reader.schemas().end() ? "" : schema->second.name;
    t.schema_encoding = schema == reader.schemas().end() ? "" : schema->second.encoding;
    t.message_encoding = channel.message_encoding;
    types[id] = channel_type(channel, reader.schemas());
    t.known = types[id].has_value();
    if (!t.known) {
      info.warnings.push_back("channel " + std::to_string(id) + " (topic " + channel.topic +
                              ", schema " + (t.schema.empty() ? "none" : t.schema) + ", encoding " +
                              channel.message_encoding +
                              "): not a helmtune topic, counted but not decoded");
    }
  }

  std::map<std::uint32_t, ExperimentInfo> experiments;
  std::map<std::uint32_t, msg::GainsProposal> proposals;       // newest by proposal id
  std::string trial_vehicle;                                   // whose loop time is the trial's
  std::optional<std::pair<std::uint64_t, double>> trial_last;  // log time, loop time
  mcap::MessageCursor cursor = reader.messages();
  while (auto m = cursor.next()) {
    const auto channel = reader.channels().find(m->channel_id);
    if (channel == reader.channels().end()) {
      info.warnings.push_back("message at log time " + std::to_string(m->log_time) +
                              " ns on unknown channel " + std::to_string(m->channel_id));
      continue;
    }
    if (info.messages == 0) info.start_ns = m->log_time;
    info.end_ns = std::max(info.end_ns, m->log_time);
    ++info.messages;
    TopicInfo& t = topics[m->channel_id];
    Span& s = spans[m->channel_id];
    if (t.count == 0) s.first = m->log_time;
    s.last = std::max(s.last, m->log_time);
    ++t.count;
    const auto type = types[m->channel_id];
    if (type == transport::MessageType::kTelemetry) {
      msg::Telemetry sample;
      if (!transport::from_cdr(m->data.data(), m->data.size(), sample)) {
        info.warnings.push_back(undecodable(channel->second, *m));
        continue;
      }
      if (trial_vehicle.empty()) trial_vehicle = sample.vehicle_id();
      if (sample.vehicle_id() == trial_vehicle && std::isfinite(sample.loop_time_s())) {
        if (trial_last) {
          const double log_step = static_cast<double>(m->log_time - trial_last->first) * 1e-9;
          const double step = sample.loop_time_s() - trial_last->second;
          info.trial_s += step >= 0.0 ? step : log_step;  // went back: the agent restarted
          info.trial_log_s += log_step;
        }
        trial_last = {m->log_time, sample.loop_time_s()};
      }
    } else if (type == transport::MessageType::kIdentificationStatus) {
      msg::IdentificationStatus st;
      if (!transport::from_cdr(m->data.data(), m->data.size(), st)) {
        info.warnings.push_back(undecodable(channel->second, *m));
        continue;
      }
      ExperimentInfo& e = experiments[st.experiment_id()];
      e.experiment_id = st.experiment_id();
      e.phase = enum_name(st.phase());
      e.reason = st.reason();
      e.end_ns = m->log_time;
    } else if (type == transport::MessageType::kGainsProposal) {
      msg::GainsProposal p;
      if (!transport::from_cdr(m->data.data(), m->data.size(), p)) {
        info.warnings.push_back(undecodable(channel->second, *m));
        continue;
      }
      proposals[p.proposal_id()] = p;
    } else if (type == transport::MessageType::kExperimentData) {
      msg::ExperimentData d;
      if (!transport::from_cdr(m->data.data(), m->data.size(), d)) {
        info.warnings.push_back(undecodable(channel->second, *m));
        continue;
      }
      ExperimentInfo& e = experiments[d.experiment_id()];
      e.experiment_id = d.experiment_id();
      if (e.phase.empty()) e.phase = enum_name(d.phase());
      e.recorded = true;
      e.steps = d.step_time_s().size();
      e.compass_samples = d.compass_stamp_s().size();
    }
  }
  for (const auto& [id, p] : proposals) {
    const auto e = experiments.find(p.experiment_id());
    if (e == experiments.end()) continue;
    ProposalInfo pi;
    pi.proposal_id = p.proposal_id();
    pi.inertia = p.inertia();
    pi.quadratic_drag = p.quadratic_drag();
    pi.bias_torque = p.bias_torque();
    pi.state = enum_name(p.state());
    e->second.proposal = pi;  // ids increase: the newest wins
  }
  for (auto& [id, e] : experiments) info.experiments.push_back(e);
  for (auto& [id, t] : topics) {
    const Span& s = spans[id];
    t.first_ns = s.first;
    t.last_ns = s.last;
    if (t.count >= 2 && s.last > s.first) {
      t.rate_hz = static_cast<double>(t.count - 1) / (static_cast<double>(s.last - s.first) * 1e-9);
    }
    info.topics.push_back(t);
  }
  info.duration_s = static_cast<double>(info.end_ns - info.start_ns) * 1e-9;
  std::vector<std::string> reader_warnings;
  for (const mcap::Warning& w : reader.warnings()) reader_warnings.push_back(w.text);
  info.warnings.insert(info.warnings.begin(), reader_warnings.begin(), reader_warnings.end());
  return info;
}

namespace {

// "812 B", "30.9 KiB", "1.25 MiB".
std::string bytes_text(std::uint64_t n) {
  if (n < 1024) return std::to_string(n) + " B";
  const double kib = static_cast<double>(n) / 1024.0;
  if (kib < 1024.0) return number(kib, 4) + " KiB";
  return number(kib / 1024.0, 4) + " MiB";
}

// "2025-12-06T05:46:40.000Z (1765000000.000000000)", as mcap info shows times.
std::string time_text(std::uint64_t unix_ns) {
  char ns[32];
  std::snprintf(ns, sizeof ns, "%llu.%09llu",
                static_cast<unsigned long long>(unix_ns / 1'000'000'000),
                static_cast<unsigned long long>(unix_ns % 1'000'000'000));
  return utc_time(unix_ns) + " (" + ns + ")";
}

void print_compression(const std::vector<CompressionInfo>& compression, std::ostream& out) {
  out << "compression:" << (compression.empty() ? " no chunks" : "") << "\n";
  for (const CompressionInfo& c : compression) {
    out << "  " << c.name << ": " << c.chunks << (c.chunks == 1 ? " chunk, " : " chunks, ")
        << bytes_text(c.stored_bytes) << " stored of " << bytes_text(c.uncompressed_bytes);
    if (c.uncompressed_bytes > 0) {
      out << " ("
          << number(100.0 * static_cast<double>(c.stored_bytes) /
                        static_cast<double>(c.uncompressed_bytes),
                    3)
          << " %)";
    }
    out << "\n";
  }
}

// The agent's speed over the log time, when the trial ran measurably faster or slower than
// it (a simulation at --speed K); nullopt at real time or without telemetry.
std::optional<double> trial_speed(double trial_s, double trial_log_s) {
  if (!(trial_s > 0.0) || !(trial_log_s > 0.0)) return std::nullopt;
  const double speed = trial_s / trial_log_s;
  if (std::abs(speed - 1.0) < 0.05) return std::nullopt;
  return speed;
}

void print_trial(double trial_s, double trial_log_s, std::ostream& out) {
  if (!(trial_s > 0.0)) return;
  out << "trial time:    " << number(trial_s, 6) << " s of the agent's loop time";
  if (const auto speed = trial_speed(trial_s, trial_log_s)) {
    out << ", x" << number(*speed, 3) << " the log time (rates per trial second below too)";
  }
  out << "\n";
}

void print_topic(const TopicInfo& t, bool with_id, std::optional<double> speed, std::ostream& out) {
  char line[256];
  const std::string id = with_id ? "(" + std::to_string(t.channel_id) + ")" : "";
  std::snprintf(line, sizeof line, "  %-*s%-26s %8llu msgs %9.3f Hz", with_id ? 5 : 0, id.c_str(),
                t.topic.c_str(), static_cast<unsigned long long>(t.count), t.rate_hz);
  out << line;
  if (speed && t.rate_hz > 0.0) {
    std::snprintf(line, sizeof line, " (%.3f Hz in trial time)", t.rate_hz / *speed);
    out << line;
  }
  if (!with_id) {
    out << "\n";
    return;
  }
  out << "  " << (t.schema.empty() ? "(no schema)" : t.schema);
  if (!t.schema_encoding.empty()) out << " [" << t.schema_encoding << "]";
  out << " " << (t.message_encoding.empty() ? "(no encoding)" : t.message_encoding) << "\n";
}

// A metadata value on one line: whole, or its first line up to 60 bytes and its size.
std::string metadata_value(const std::string& v, bool full) {
  if (full) return v;
  std::string line = v.substr(0, v.find('\n'));
  if (line.size() == v.size() && v.size() <= 60) return v;
  if (line.size() > 60) line.resize(60);
  return line + " ... (" + std::to_string(v.size()) + " bytes; info --full-metadata)";
}

}  // namespace

void print_info(const LogInfo& info, std::ostream& out, const PrintOptions& options) {
  out << "file:          " << info.path.string() << "\n";
  out << "size:          " << info.file_bytes << " bytes\n";
  out << "library:       " << (info.library.empty() ? "?" : info.library) << "\n";
  out << "profile:       " << (info.profile.empty() ? "?" : info.profile) << "\n";
  out << "vehicle:       " << (info.vehicle_id.empty() ? "?" : info.vehicle_id) << "\n";
  out << "agent version: " << (info.agent_version.empty() ? "?" : info.agent_version) << "\n";
  out << "source:        " << info.source << "\n";
  if (info.messages > 0) {
    out << "start:         " << time_text(info.start_ns) << "\n";
    out << "end:           " << time_text(info.end_ns) << "\n";
  }
  out << "duration:      " << number(info.duration_s, 6) << " s\n";
  print_trial(info.trial_s, info.trial_log_s, out);
  out << "messages:      " << info.messages << "\n";
  out << "chunks:        " << info.chunks
      << (info.indexed ? " (indexed: read through its summary)"
                       : " (not indexed: the file was not closed or is damaged, its data "
                         "scanned; helmtune-log recover rewrites it indexed)")
      << "\n";
  print_compression(info.compression, out);
  out << "channels:\n";
  for (const TopicInfo& t : info.topics) {
    print_topic(t, true, trial_speed(info.trial_s, info.trial_log_s), out);
  }
  out << "attachments:   " << info.attachments << "\n";
  out << "metadata:      " << info.metadata.size()
      << (info.metadata.size() == 1 ? " record" : " records") << "\n";
  for (const mcap::Metadata& m : info.metadata) {
    out << "  " << m.name << ":\n";
    for (const auto& [key, value] : m.metadata) {
      out << "    " << key << ": " << metadata_value(value, options.full_metadata) << "\n";
    }
  }
  out << "experiments:" << (info.experiments.empty() ? " none" : "") << "\n";
  for (const ExperimentInfo& e : info.experiments) {
    out << "  experiment " << e.experiment_id << ": " << e.phase;
    if (!e.reason.empty()) out << " (" << e.reason << ")";
    if (e.proposal) {
      const ProposalInfo& p = *e.proposal;
      out << ", I_r " << number(p.inertia) << " k_rr " << number(p.quadratic_drag) << " tau* "
          << number(p.bias_torque) << ", proposal " << p.proposal_id << " " << p.state;
    }
    if (e.recorded) {
      out << "; record of " << e.steps << " steps and " << e.compass_samples
          << " compass samples (identify --experiment " << e.experiment_id << ")";
    }
    out << "\n";
  }
  for (const std::string& w : info.warnings) out << "warning: " << w << "\n";
}

TotalInfo total_info(const std::vector<LogInfo>& infos) {
  TotalInfo total;
  std::map<std::string, CompressionInfo> compression;
  std::map<std::string, TopicInfo> topics;
  bool any = false;
  for (const LogInfo& info : infos) {
    ++total.files;
    total.file_bytes += info.file_bytes;
    total.messages += info.messages;
    total.chunks += info.chunks;
    total.trial_s += info.trial_s;
    total.trial_log_s += info.trial_log_s;
    if (info.messages > 0) {
      total.start_ns = any ? std::min(total.start_ns, info.start_ns) : info.start_ns;
      total.end_ns = any ? std::max(total.end_ns, info.end_ns) : info.end_ns;
      any = true;
    }
    if (std::find(total.sources.begin(), total.sources.end(), info.source) == total.sources.end()) {
      total.sources.push_back(info.source);
    }
    for (const CompressionInfo& c : info.compression) {
      CompressionInfo& sum = compression[c.name];
      sum.name = c.name;
      sum.chunks += c.chunks;
      sum.stored_bytes += c.stored_bytes;
      sum.uncompressed_bytes += c.uncompressed_bytes;
    }
    for (const TopicInfo& t : info.topics) {
      TopicInfo& sum = topics[t.topic];
      if (sum.topic.empty()) {
        sum = t;
        continue;
      }
      if (t.count > 0) {
        sum.first_ns = sum.count > 0 ? std::min(sum.first_ns, t.first_ns) : t.first_ns;
        sum.last_ns = std::max(sum.last_ns, t.last_ns);
      }
      sum.count += t.count;
    }
  }
  total.duration_s = static_cast<double>(total.end_ns - total.start_ns) * 1e-9;
  for (auto& [name, c] : compression) total.compression.push_back(c);
  for (auto& [name, t] : topics) {
    t.rate_hz = t.count >= 2 && t.last_ns > t.first_ns
                    ? static_cast<double>(t.count - 1) /
                          (static_cast<double>(t.last_ns - t.first_ns) * 1e-9)
                    : 0.0;
    total.topics.push_back(t);
  }
  return total;
}

void print_total(const TotalInfo& total, std::ostream& out) {
  out << "total:         " << total.files << " files, " << total.file_bytes << " bytes\n";
  out << "sources:       ";
  for (std::size_t i = 0; i < total.sources.size(); ++i) {
    out << (i ? ", " : "") << total.sources[i];
  }
  out << "\n";
  if (total.messages > 0) {
    out << "start:         " << time_text(total.start_ns) << "\n";
    out << "end:           " << time_text(total.end_ns) << "\n";
  }
  out << "duration:      " << number(total.duration_s, 6) << " s\n";
  print_trial(total.trial_s, total.trial_log_s, out);
  out << "messages:      " << total.messages << "\n";
  out << "chunks:        " << total.chunks << "\n";
  print_compression(total.compression, out);
  out << "channels:\n";
  for (const TopicInfo& t : total.topics) {
    print_topic(t, false, trial_speed(total.trial_s, total.trial_log_s), out);
  }
  if (total.duplicates) {
    out << "duplicates:    " << *total.duplicates
        << " messages recorded by more than one source within " << number(total.dedupe_window_s)
        << " s (export --dedupe leaves them out)\n";
  }
}

std::string source_label(const std::filesystem::path& path, const std::vector<mcap::Metadata>& md) {
  for (const mcap::Metadata& m : md) {
    if (m.name != "helmtune") continue;
    const auto get = [&m](const char* key) {
      const auto it = m.metadata.find(key);
      return it == m.metadata.end() ? std::string() : it->second;
    };
    if (m.metadata.count("agent_version") != 0) return "agent:" + get("vehicle_id");
    if (m.metadata.count("station_version") != 0) {
      const std::string sender = get("sender");
      return "ground:" + (sender.empty() ? get("vehicle_id") : sender);
    }
  }
  // <vehicle>_<role>_YYYYmmddTHHMMSSZ.mcap: the rotation's files share "<vehicle>_<role>".
  const std::string stem = path.stem().string();
  const std::size_t cut = stem.rfind('_');
  if (cut != std::string::npos && stem.size() - cut == 17 && stem.back() == 'Z' &&
      stem[cut + 9] == 'T') {
    return stem.substr(0, cut);
  }
  return path.filename().string();
}

TimePoint parse_time_point(const std::string& text, const std::string& option) {
  TimePoint t;
  t.text = text;
  const auto bad = [&](const std::string& why) {
    return UsageError(option + " '" + text + "': " + why);
  };
  const bool relative = !text.empty() &&
                        text.find_first_not_of("0123456789.") == std::string::npos &&
                        std::count(text.begin(), text.end(), '.') <= 1 && text != ".";
  if (relative) {
    t.seconds = std::strtod(text.c_str(), nullptr);
    return t;
  }
  // YYYY-MM-DD[T ]HH:MM[:SS[.fff]][Z]
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0, used = 0;
  if (std::sscanf(text.c_str(), "%4d-%2d-%2d%*1[T ]%2d:%2d%n", &year, &month, &day, &hour, &minute,
                  &used) != 5) {
    throw bad(
        "neither seconds since the first message of the first file (e.g. 90.5) nor a UTC time "
        "(e.g. 2025-12-06T05:46:40Z)");
  }
  std::size_t at = static_cast<std::size_t>(used);
  std::uint64_t fraction_ns = 0;
  if (at < text.size() && text[at] == ':') {
    if (at + 3 > text.size() || !std::isdigit(static_cast<unsigned char>(text[at + 1])) ||
        !std::isdigit(static_cast<unsigned char>(text[at + 2]))) {
      throw bad("the seconds need two digits (HH:MM:SS)");
    }
    second = (text[at + 1] - '0') * 10 + (text[at + 2] - '0');
    at += 3;
    if (at < text.size() && text[at] == '.') {
      ++at;
      std::uint64_t scale = 100'000'000;
      const std::size_t digits_start = at;
      while (at < text.size() && std::isdigit(static_cast<unsigned char>(text[at]))) {
        fraction_ns += static_cast<std::uint64_t>(text[at] - '0') * scale;
        scale /= 10;
        ++at;
      }
      if (at == digits_start) throw bad("no digits after the decimal point");
    }
  }
  if (at < text.size() && text[at] == 'Z') ++at;
  if (at != text.size()) {
    throw bad(text[at] == '+' || text[at] == '-'
                  ? "only UTC times are accepted (end in Z or nothing, no offset)"
                  : "unexpected '" + text.substr(at) + "' after the time");
  }
  std::tm tm{};
  tm.tm_year = year - 1900;
  tm.tm_mon = month - 1;
  tm.tm_mday = day;
  tm.tm_hour = hour;
  tm.tm_min = minute;
  tm.tm_sec = second;
  const std::time_t seconds = timegm(&tm);
  std::tm check{};
  gmtime_r(&seconds, &check);
  if (year < 1970 || check.tm_year != year - 1900 || check.tm_mon != month - 1 ||
      check.tm_mday != day || check.tm_hour != hour || check.tm_min != minute ||
      check.tm_sec != second) {
    throw bad("no such UTC time (after 1970, month 1-12, day of the month, 00:00:00-23:59:59)");
  }
  t.absolute = true;
  t.unix_ns = static_cast<std::uint64_t>(seconds) * 1'000'000'000 + fraction_ns;
  return t;
}

std::uint64_t resolve_time(const TimePoint& t, std::uint64_t first_ns) {
  if (t.absolute) return t.unix_ns;
  const double ns = t.seconds * 1e9;
  const double room = static_cast<double>(std::numeric_limits<std::uint64_t>::max() - first_ns);
  if (!(ns < room)) return std::numeric_limits<std::uint64_t>::max();
  return first_ns + static_cast<std::uint64_t>(std::llround(ns));
}

ExportResult export_csv(const std::vector<std::filesystem::path>& paths,
                        const std::filesystem::path& dir, const ExportOptions& options) {
  const std::vector<std::unique_ptr<Input>> inputs = open_inputs(paths);
  const bool several = inputs.size() > 1;
  const auto named = [several](const Input& in, const std::string& text) {
    return several ? in.path.string() + ": " + text : text;
  };

  ExportResult result;
  // The type of every channel, and the topics present.
  std::map<std::pair<std::size_t, std::uint16_t>, transport::MessageType> types;
  std::map<std::string, bool> present;  // topic: decodable in some file
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const mcap::Reader& reader = inputs[i]->reader;
    for (const auto& [id, channel] : reader.channels()) {
      const auto type = channel_type(channel, reader.schemas());
      present[channel.topic] = present[channel.topic] || type.has_value();
      if (!type) {
        result.warnings.push_back(named(*inputs[i], "channel " + std::to_string(id) + " (topic " +
                                                        channel.topic +
                                                        "): not a helmtune topic, not exported"));
        continue;
      }
      types[{i, id}] = *type;
    }
  }
  std::set<std::string> wanted;
  for (const std::string& topic : options.topics) {
    const auto it = present.find(topic);
    if (it == present.end()) {
      std::string list;
      for (const auto& [name, known] : present) list += (list.empty() ? "" : ", ") + name;
      throw UsageError("--topics: no topic '" + topic + "' in " +
                       (several ? "the files" : paths[0].string()) + "; the topics are " +
                       (list.empty() ? "none" : list));
    }
    if (!it->second) {
      throw UsageError("--topics: '" + topic +
                       "' is not a helmtune topic (its schema or encoding is not one of "
                       "helmtune's), so it cannot be exported");
    }
    wanted.insert(topic);
  }
  const std::uint64_t first = first_log_time(inputs);
  result.first_ns = first;
  result.start_ns = options.start ? resolve_time(*options.start, first) : 0;
  result.end_ns =
      options.end ? resolve_time(*options.end, first) : std::numeric_limits<std::uint64_t>::max();
  if (options.start && options.end && result.start_ns > result.end_ns) {
    throw UsageError("--start " + options.start->text + " (" + utc_time(result.start_ns) +
                     ") is after --end " + options.end->text + " (" + utc_time(result.end_ns) +
                     ")");
  }
  if (options.dedupe && !(options.dedupe_window_s >= 0.0 && options.dedupe_window_s <= 3600.0)) {
    throw UsageError("--dedupe-window must be in [0, 3600] s, got " +
                     number(options.dedupe_window_s));
  }

  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  std::map<transport::MessageType, std::ofstream> files;
  for (auto it = types.begin(); it != types.end();) {
    const transport::MessageType type = it->second;
    if (!wanted.empty() && wanted.count(std::string(topic_of(type))) == 0) {
      it = types.erase(it);
      continue;
    }
    ++it;
    if (files.count(type) != 0) continue;
    std::string name(topic_of(type));
    name = name.substr(name.find('/') + 1) + ".csv";
    const std::filesystem::path file = dir / name;
    std::ofstream& out = files[type];
    out.open(file);
    if (!out) throw std::runtime_error("cannot write " + file.string());
    const std::vector<std::string> header = csv_header(type, options.degrees);
    for (std::size_t i = 0; i < header.size(); ++i) out << (i ? "," : "") << header[i];
    out << "\r\n";
    result.files.push_back(file);
  }

  const std::optional<std::uint64_t> window =
      options.dedupe ? std::optional<std::uint64_t>(
                           static_cast<std::uint64_t>(std::llround(options.dedupe_window_s * 1e9)))
                     : std::nullopt;
  MergedMessages merged(inputs, result.start_ns, result.end_ns, window);
  std::vector<std::string> file_names;
  for (const auto& in : inputs) file_names.push_back(in->path.string());
  while (auto item = merged.next()) {
    const mcap::Message& m = item->message;
    const auto type = types.find({item->input, m.channel_id});
    if (type == types.end()) continue;
    const Input& in = *inputs[item->input];
    Row row(options.degrees);
    export_columns(row, m.log_time, static_cast<double>(m.log_time - first) / 1e9, in.source,
                   file_names[item->input]);
    const bool ok = with_type(type->second, [&]<typename T>() {
      T message;
      if (!transport::from_cdr(m.data.data(), m.data.size(), message)) return false;
      fields(message, row);
      return true;
    });
    if (!ok) {
      result.warnings.push_back(named(in, undecodable(in.reader.channels().at(m.channel_id), m)));
      continue;
    }
    std::ofstream& out = files[type->second];
    const auto& values = row.values();
    for (std::size_t i = 0; i < values.size(); ++i) out << (i ? "," : "") << values[i];
    out << "\r\n";
    ++result.rows;
    ++result.rows_by_topic[std::string(topic_of(type->second))];
  }
  result.duplicates = merged.duplicates();
  result.restated = merged.restated();
  for (auto& [type, out] : files) {
    out.flush();
    if (!out) throw std::runtime_error("writing a CSV in " + dir.string() + " failed");
  }
  for (const auto& in : inputs) {
    for (const mcap::Warning& w : in->reader.warnings()) {
      result.warnings.push_back(named(*in, w.text));
    }
  }
  if (result.rows == 0 && (options.start || options.end)) {
    std::uint64_t last = first;
    for (const auto& in : inputs) last = std::max(last, in->last_ns);
    result.warnings.push_back("nothing exported from " + utc_time(result.start_ns) + " to " +
                              (options.end ? utc_time(result.end_ns) : "the end") + ": the " +
                              (several ? "files span " : "file spans ") + utc_time(first) + " to " +
                              utc_time(last) + " (" +
                              number(static_cast<double>(last - first) / 1e9, 6) + " s)");
  }
  return result;
}

ExportResult export_csv(const std::filesystem::path& path, const std::filesystem::path& dir) {
  return export_csv(std::vector<std::filesystem::path>{path}, dir);
}

std::uint64_t count_duplicates(const std::vector<std::filesystem::path>& paths, double window_s) {
  const std::vector<std::unique_ptr<Input>> inputs = open_inputs(paths);
  MergedMessages merged(inputs, 0, std::numeric_limits<std::uint64_t>::max(),
                        static_cast<std::uint64_t>(std::llround(window_s * 1e9)));
  while (merged.next()) {
  }
  return merged.duplicates();
}

}  // namespace helmtune::log
