#include "log_core.hpp"

#include <cstdio>
#include <ctime>
#include <fstream>
#include <map>
#include <ostream>
#include <system_error>

#include "fields.hpp"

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
  info.vehicle_id = meta(reader, "vehicle_id");
  info.agent_version = meta(reader, "agent_version");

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
  std::map<std::uint32_t, msg::GainsProposal> proposals;  // newest by proposal id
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
    if (type == transport::MessageType::kIdentificationStatus) {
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

void print_info(const LogInfo& info, std::ostream& out) {
  out << "file:          " << info.path.string() << "\n";
  out << "size:          " << info.file_bytes << " bytes\n";
  out << "vehicle:       " << (info.vehicle_id.empty() ? "?" : info.vehicle_id) << "\n";
  out << "agent version: " << (info.agent_version.empty() ? "?" : info.agent_version) << "\n";
  if (info.messages > 0) {
    out << "start:         " << utc_time(info.start_ns) << "\n";
    out << "end:           " << utc_time(info.end_ns) << "\n";
  }
  out << "duration:      " << number(info.duration_s, 6) << " s\n";
  out << "messages:      " << info.messages << "\n";
  out << "topics:\n";
  for (const TopicInfo& t : info.topics) {
    char line[256];
    std::snprintf(line, sizeof line, "  %-26s %8llu msgs %9.3f Hz  %s\n", t.topic.c_str(),
                  static_cast<unsigned long long>(t.count), t.rate_hz,
                  t.schema.empty() ? "(no schema)" : t.schema.c_str());
    out << line;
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

ExportResult export_csv(const std::filesystem::path& path, const std::filesystem::path& dir) {
  mcap::Reader reader;
  reader.open(path);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());

  ExportResult result;
  std::map<std::uint16_t, transport::MessageType> types;
  std::map<transport::MessageType, std::ofstream> files;
  for (const auto& [id, channel] : reader.channels()) {
    const auto type = channel_type(channel, reader.schemas());
    if (!type) {
      result.warnings.push_back("channel " + std::to_string(id) + " (topic " + channel.topic +
                                "): not a helmtune topic, not exported");
      continue;
    }
    types[id] = *type;
    if (files.count(*type) != 0) continue;
    std::string name(topic_of(*type));
    name = name.substr(name.find('/') + 1) + ".csv";
    const std::filesystem::path file = dir / name;
    std::ofstream& out = files[*type];
    out.open(file);
    if (!out) throw std::runtime_error("cannot write " + file.string());
    const std::vector<std::string> header = csv_header(*type);
    for (std::size_t i = 0; i < header.size(); ++i) out << (i ? "," : "") << header[i];
    out << "\r\n";
    result.files.push_back(file);
  }
  mcap::MessageCursor cursor = reader.messages();
  while (auto m = cursor.next()) {
    const auto type = types.find(m->channel_id);
    if (type == types.end()) continue;
    Row row;
    row.add("log_time_ns", m->log_time);
    const bool ok = with_type(type->second, [&]<typename T>() {
      T message;
      if (!transport::from_cdr(m->data.data(), m->data.size(), message)) return false;
      fields(message, row);
      return true;
    });
    if (!ok) {
      result.warnings.push_back(undecodable(reader.channels().at(m->channel_id), *m));
      continue;
    }
    std::ofstream& out = files[type->second];
    const auto& values = row.values();
    for (std::size_t i = 0; i < values.size(); ++i) out << (i ? "," : "") << values[i];
    out << "\r\n";
    ++result.rows;
  }
  for (auto& [type, out] : files) {
    out.flush();
    if (!out) throw std::runtime_error("writing a CSV in " + dir.string() + " failed");
  }
  for (const mcap::Warning& w : reader.warnings()) result.warnings.push_back(w.text);
  return result;
}

}  // namespace helmtune::log
