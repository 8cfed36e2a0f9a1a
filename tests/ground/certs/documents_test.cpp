#include "helmtune/certs/documents.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace helmtune::certs {
namespace {

using namespace std::chrono_literals;

// The texts of every <tag>...</tag> in `xml`, in order (the documents have no nesting of a
// tag inside itself).
std::vector<std::string> elements(const std::string& xml, const std::string& tag) {
  std::vector<std::string> out;
  const std::string open = "<" + tag + ">";
  const std::string close = "</" + tag + ">";
  for (std::size_t at = xml.find(open); at != std::string::npos; at = xml.find(open, at)) {
    const std::size_t start = at + open.size();
    const std::size_t end = xml.find(close, start);
    if (end == std::string::npos) break;
    out.push_back(xml.substr(start, end - start));
    at = end;
  }
  return out;
}

struct Criteria {
  std::vector<std::string> topics;
  std::vector<std::string> partitions;
};

std::vector<Criteria> criteria(const std::string& xml, const std::string& tag) {
  std::vector<Criteria> out;
  for (const std::string& block : elements(xml, tag)) {
    out.push_back({elements(block, "topic"), elements(block, "partition")});
  }
  return out;
}

const std::vector<std::string> kVehicle = {
    "helmtune/telemetry",    "helmtune/identification",  "helmtune/proposal",
    "helmtune/active_gains", "helmtune/command_ack",     "helmtune/agent_status",
    "helmtune/event",        "helmtune/experiment_data", "helmtune/limits"};
const std::vector<std::string> kStation = {"helmtune/command", "helmtune/heartbeat"};
const std::vector<std::string> kAll = {"helmtune/*"};

class CertsDocuments : public ::testing::Test {
 protected:
  Fleet fleet_{"charlie-trials",
               365,
               {{"charlie", Role::kVehicle},
                {"operator", Role::kStation},
                {"desk", Role::kViewer},
                {"desk-replay", Role::kReplay}}};
  // 2026-12-20T07:30:00Z and a year later.
  Validity validity_{std::chrono::sys_seconds(1797751800s), std::chrono::sys_seconds(1829287800s)};

  std::string permissions(const std::string& name) const {
    const Identity& id = *fleet_.find(name);
    return permissions_xml(fleet_, id, identity_subject(fleet_, id), validity_);
  }
};

TEST_F(CertsDocuments, TimesAreWrittenInUtcWithoutAZone) {
  EXPECT_EQ(xml_time(validity_.not_before), "2026-12-20T07:30:00");
  EXPECT_EQ(xml_time(validity_.not_after), "2027-12-20T07:30:00");
  EXPECT_EQ(xml_time(std::chrono::sys_seconds(0s)), "1970-01-01T00:00:00");
}

TEST_F(CertsDocuments, GovernanceFollowsTheXsdOrder) {
  const std::string xml = governance_xml(fleet_);
  const std::vector<std::string> order = {
      "<dds ",
      "<domain_access_rules>",
      "<domain_rule>",
      "<domains>",
      "<min>0</min>",
      "<max>232</max>",
      "<allow_unauthenticated_participants>false</allow_unauthenticated_participants>",
      "<enable_join_access_control>true</enable_join_access_control>",
      "<discovery_protection_kind>ENCRYPT</discovery_protection_kind>",
      "<liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>",
      "<rtps_protection_kind>SIGN</rtps_protection_kind>",
      "<topic_access_rules>",
      "<topic_rule>",
      "<topic_expression>*</topic_expression>",
      "<enable_discovery_protection>true</enable_discovery_protection>",
      "<enable_liveliness_protection>true</enable_liveliness_protection>",
      "<enable_read_access_control>true</enable_read_access_control>",
      "<enable_write_access_control>true</enable_write_access_control>",
      "<metadata_protection_kind>ENCRYPT</metadata_protection_kind>",
      "<data_protection_kind>ENCRYPT</data_protection_kind>",
      "</topic_rule>",
      "</topic_access_rules>",
      "</domain_rule>",
      "</domain_access_rules>",
      "</dds>"};
  std::size_t at = 0;
  for (const std::string& part : order) {
    const std::size_t found = xml.find(part, at);
    ASSERT_NE(found, std::string::npos) << part << " missing or out of order in\n" << xml;
    at = found + part.size();
  }
  EXPECT_EQ(elements(xml, "domain_rule").size(), 1u);
  EXPECT_EQ(elements(xml, "topic_rule").size(), 1u);
  EXPECT_NE(xml.find("omg_shared_ca_governance.xsd"), std::string::npos);
}

TEST_F(CertsDocuments, GrantHeaderHasTheSubjectValidityAndDefaultDeny) {
  const std::string xml = permissions("charlie");
  EXPECT_NE(xml.find("<grant name=\"charlie-trials.charlie\">"), std::string::npos);
  EXPECT_EQ(elements(xml, "subject_name"),
            std::vector<std::string>{"CN=charlie,OU=charlie-trials,O=helmtune"});
  EXPECT_EQ(elements(xml, "not_before"), std::vector<std::string>{"2026-12-20T07:30:00"});
  EXPECT_EQ(elements(xml, "not_after"), std::vector<std::string>{"2027-12-20T07:30:00"});
  EXPECT_EQ(elements(xml, "default"), std::vector<std::string>{"DENY"});
  EXPECT_EQ(elements(xml, "min"), std::vector<std::string>{"0"});
  EXPECT_EQ(elements(xml, "max"), std::vector<std::string>{"232"});
  EXPECT_EQ(elements(xml, "allow_rule").size(), 1u);
  EXPECT_EQ(xml.find("deny_rule"), std::string::npos);
  // XSD order: subject_name, validity, allow_rule (domains, publish..., subscribe...), default.
  EXPECT_LT(xml.find("<subject_name>"), xml.find("<validity>"));
  EXPECT_LT(xml.find("<validity>"), xml.find("<allow_rule>"));
  EXPECT_LT(xml.find("<domains>"), xml.find("<publish>"));
  EXPECT_LT(xml.find("</publish>"), xml.find("<subscribe>"));
  EXPECT_LT(xml.find("</allow_rule>"), xml.find("<default>"));
}

TEST_F(CertsDocuments, VehiclePublishesItsOwnPartitionAndReadsStations) {
  const std::string xml = permissions("charlie");
  const auto pub = criteria(xml, "publish");
  const auto sub = criteria(xml, "subscribe");
  ASSERT_EQ(pub.size(), 1u);
  EXPECT_EQ(pub[0].topics, kVehicle);
  EXPECT_EQ(pub[0].partitions, std::vector<std::string>{"vehicle/charlie"});
  ASSERT_EQ(sub.size(), 1u);
  EXPECT_EQ(sub[0].topics, kStation);
  EXPECT_EQ(sub[0].partitions, std::vector<std::string>{"station/*"});
}

TEST_F(CertsDocuments, StationCommandsInItsPartitionAndReadsAll) {
  const std::string xml = permissions("operator");
  const auto pub = criteria(xml, "publish");
  const auto sub = criteria(xml, "subscribe");
  ASSERT_EQ(pub.size(), 1u);
  EXPECT_EQ(pub[0].topics, kStation);
  EXPECT_EQ(pub[0].partitions, std::vector<std::string>{"station/operator"});
  ASSERT_EQ(sub.size(), 1u);
  EXPECT_EQ(sub[0].topics, kAll);
  EXPECT_EQ(sub[0].partitions, (std::vector<std::string>{"vehicle/*", "station/*"}));
}

TEST_F(CertsDocuments, ViewerOnlyReads) {
  const std::string xml = permissions("desk");
  EXPECT_TRUE(criteria(xml, "publish").empty());
  const auto sub = criteria(xml, "subscribe");
  ASSERT_EQ(sub.size(), 1u);
  EXPECT_EQ(sub[0].topics, kAll);
  EXPECT_EQ(sub[0].partitions, (std::vector<std::string>{"vehicle/*", "station/*"}));
}

TEST_F(CertsDocuments, ReplayReadsAndPublishesVehicleTopicsUnderReplayIds) {
  const std::string xml = permissions("desk-replay");
  const auto pub = criteria(xml, "publish");
  const auto sub = criteria(xml, "subscribe");
  ASSERT_EQ(pub.size(), 1u);
  EXPECT_EQ(pub[0].topics, kVehicle);
  EXPECT_EQ(pub[0].partitions, std::vector<std::string>{"vehicle/replay-*"});
  ASSERT_EQ(sub.size(), 1u);
  EXPECT_EQ(sub[0].topics, kAll);
  EXPECT_EQ(sub[0].partitions, (std::vector<std::string>{"vehicle/*", "station/*"}));
}

TEST_F(CertsDocuments, SubjectIsCnOuO) {
  EXPECT_EQ(identity_subject(fleet_, fleet_.identities[1]),
            "CN=operator,OU=charlie-trials,O=helmtune");
}

}  // namespace
}  // namespace helmtune::certs
