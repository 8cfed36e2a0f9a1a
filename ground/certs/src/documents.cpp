#include "helmtune/certs/documents.hpp"

#include <ctime>
#include <sstream>

namespace helmtune::certs {
namespace {

constexpr const char* kXmlHeader =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n";

// Names are checked to [A-Za-z0-9_-] and subjects are built from them, so nothing written
// here needs XML escaping but the subject, which is escaped anyway.
std::string escaped(std::string_view s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

void write_domains(std::ostringstream& x, const std::string& indent) {
  x << indent << "<domains>\n"
    << indent << "  <id_range>\n"
    << indent << "    <min>" << kMinDomainId << "</min>\n"
    << indent << "    <max>" << kMaxDomainId << "</max>\n"
    << indent << "  </id_range>\n"
    << indent << "</domains>\n";
}

void write_criteria(std::ostringstream& x, const AccessRule& rule, const Identity& identity) {
  const char* tag = rule.direction == Direction::kPublish ? "publish" : "subscribe";
  x << "        <" << tag << ">\n"
    << "          <topics>\n";
  for (const std::string_view t : topics_of(rule.topics)) {
    x << "            <topic>" << t << "</topic>\n";
  }
  x << "          </topics>\n"
    << "          <partitions>\n";
  for (const std::string& p : partitions_of(rule, identity.name)) {
    x << "            <partition>" << p << "</partition>\n";
  }
  x << "          </partitions>\n"
    << "        </" << tag << ">\n";
}

}  // namespace

std::string xml_time(std::chrono::sys_seconds t) {
  const std::time_t s = t.time_since_epoch().count();
  std::tm utc{};
  gmtime_r(&s, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &utc);
  return text;
}

std::string governance_xml(const Fleet& fleet) {
  std::ostringstream x;
  x << kXmlHeader
    << "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
       "omg_shared_ca_governance.xsd\">\n"
    << "  <!-- helmtune fleet " << fleet.fleet << " -->\n"
    << "  <domain_access_rules>\n"
    << "    <domain_rule>\n";
  write_domains(x, "      ");
  x << "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
    << "      <enable_join_access_control>true</enable_join_access_control>\n"
    << "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
    << "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
    << "      <rtps_protection_kind>SIGN</rtps_protection_kind>\n"
    << "      <topic_access_rules>\n"
    << "        <topic_rule>\n"
    << "          <topic_expression>*</topic_expression>\n"
    << "          <enable_discovery_protection>true</enable_discovery_protection>\n"
    << "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
    << "          <enable_read_access_control>true</enable_read_access_control>\n"
    << "          <enable_write_access_control>true</enable_write_access_control>\n"
    << "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>\n"
    << "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
    << "        </topic_rule>\n"
    << "      </topic_access_rules>\n"
    << "    </domain_rule>\n"
    << "  </domain_access_rules>\n"
    << "</dds>\n";
  return x.str();
}

std::string permissions_xml(const Fleet& fleet, const Identity& identity,
                            const std::string& subject_name, const Validity& validity) {
  const RoleSpec& role = role_spec(identity.role);
  std::ostringstream x;
  x << kXmlHeader
    << "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
       "omg_shared_ca_permissions.xsd\">\n"
    << "  <permissions>\n"
    << "    <grant name=\"" << fleet.fleet << "." << identity.name << "\">\n"
    << "      <subject_name>" << escaped(subject_name) << "</subject_name>\n"
    << "      <validity>\n"
    << "        <not_before>" << xml_time(validity.not_before) << "</not_before>\n"
    << "        <not_after>" << xml_time(validity.not_after) << "</not_after>\n"
    << "      </validity>\n"
    << "      <allow_rule>\n";
  write_domains(x, "        ");
  // The XSD wants every publish before every subscribe.
  for (const Direction d : {Direction::kPublish, Direction::kSubscribe}) {
    for (std::size_t i = 0; i < role.rule_count; ++i) {
      if (role.rules[i].direction == d) write_criteria(x, role.rules[i], identity);
    }
  }
  x << "      </allow_rule>\n"
    << "      <default>DENY</default>\n"
    << "    </grant>\n"
    << "  </permissions>\n"
    << "</dds>\n";
  return x.str();
}

std::string identity_subject(const Fleet& fleet, const Identity& identity) {
  return "CN=" + identity.name + ",OU=" + fleet.fleet + ",O=helmtune";
}

}  // namespace helmtune::certs
