#include "fields.hpp"

#include <array>
#include <numbers>

namespace helmtune::log {

void Row::field(std::string_view name, double v, describe::Unit unit) {
  std::string column(name);
  if (degrees_ && (unit == describe::Unit::kRadian || unit == describe::Unit::kRadianPerSecond)) {
    v = v * 180.0 / std::numbers::pi;
    const std::string_view from = unit == describe::Unit::kRadian ? "_rad" : "_rps";
    const std::string_view to = unit == describe::Unit::kRadian ? "_deg" : "_dps";
    if (column.size() > from.size() && column.ends_with(from)) {
      column.replace(column.size() - from.size(), from.size(), to);
    } else {
      column += to;
    }
  }
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  put(column, std::string(buf.data(), res.ptr));
}

std::string_view topic_of(transport::MessageType type) {
  return with_type(type, []<typename T>() { return transport::MessageTraits<T>::kTopic; });
}

void export_columns(Row& row, std::uint64_t log_time_ns, double t_s, const std::string& source,
                    const std::string& file) {
  row.add("log_time_ns", log_time_ns);
  row.add("t_s", t_s);
  row.add("recorded_by", source);
  row.add("file", file);
}

std::vector<std::string> csv_header(transport::MessageType type, bool degrees) {
  return with_type(type, [degrees]<typename T>() {
    Row row(degrees);
    export_columns(row, 0, 0.0, "", "");
    fields(T{}, row);
    return row.names();
  });
}

std::optional<transport::MessageType> channel_type(
    const mcap::Channel& channel, const std::map<std::uint16_t, mcap::Schema>& schemas) {
  if (channel.message_encoding != "cdr") return std::nullopt;
  const auto schema = schemas.find(channel.schema_id);
  if (schema == schemas.end()) return std::nullopt;
  for (const transport::MessageType type : kAllTypes) {
    if (channel.topic == topic_of(type) && schema->second.name == transport::type_name(type)) {
      return type;
    }
  }
  return std::nullopt;
}

std::string csv_quote(const std::string& field) {
  std::string out = "\"";
  for (const char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

std::string undecodable(const mcap::Channel& channel, const mcap::Message& message) {
  return channel.topic + " message " + std::to_string(message.sequence) + " at log time " +
         std::to_string(message.log_time) + " ns (" + utc_time(message.log_time) + ", " +
         std::to_string(message.data.size()) + " bytes): cannot decode, skipped";
}

}  // namespace helmtune::log
