#include "parse.hpp"

#include "records.hpp"

namespace helmtune::mcap::detail {

Schema parse_schema(std::string_view content) {
  ByteReader r(content);
  Schema s;
  s.id = r.u16();
  s.name = r.str();
  s.encoding = r.str();
  s.data = r.str();
  if (s.id == 0) throw ParseError("schema id 0 is reserved");
  return s;
}

Channel parse_channel(std::string_view content) {
  ByteReader r(content);
  Channel ch;
  ch.id = r.u16();
  ch.schema_id = r.u16();
  ch.topic = r.str();
  ch.message_encoding = r.str();
  ch.metadata = r.string_map();
  return ch;
}

Message parse_message(std::string_view content) {
  ByteReader r(content);
  Message m;
  m.channel_id = r.u16();
  m.sequence = r.u32();
  m.log_time = r.u64();
  m.publish_time = r.u64();
  const std::string_view data = r.rest();
  m.data.assign(data.begin(), data.end());
  return m;
}

Metadata parse_metadata(std::string_view content) {
  ByteReader r(content);
  Metadata md;
  md.name = r.str();
  md.metadata = r.string_map();
  return md;
}

}  // namespace helmtune::mcap::detail
