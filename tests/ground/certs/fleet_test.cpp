#include "helmtune/certs/fleet.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "helmtune/test_support/errors.hpp"
#include "helmtune/test_support/shell.hpp"

namespace helmtune::certs {
namespace {

using test_support::error_of;

std::string parse_error(const std::string& text) {
  return error_of([&] { parse_fleet(text, "fleet.json"); });
}

TEST(CertsFleet, ParsesTheExample) {
  const std::string text =
      test_support::read_file(std::string(HELMTUNE_SOURCE_DIR) + "/config/fleet.example.json");
  ASSERT_FALSE(text.empty());
  const Fleet f = parse_fleet(text, "config/fleet.example.json");
  EXPECT_EQ(f.fleet, "charlie-trials");
  EXPECT_EQ(f.valid_days, 365);
  ASSERT_EQ(f.identities.size(), 5u);
  const std::pair<const char*, Role> expected[] = {{"charlie", Role::kVehicle},
                                                   {"operator", Role::kStation},
                                                   {"ctl", Role::kStation},
                                                   {"desk", Role::kViewer},
                                                   {"desk-replay", Role::kReplay}};
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(f.identities[i].name, expected[i].first);
    EXPECT_EQ(f.identities[i].role, expected[i].second);
  }
  ASSERT_NE(f.find("ctl"), nullptr);
  EXPECT_EQ(f.find("ctl")->role, Role::kStation);
  EXPECT_EQ(f.find("nobody"), nullptr);
}

TEST(CertsFleet, ValidDaysDefaultsTo365AndTakesItsBounds) {
  EXPECT_EQ(parse_fleet(R"({"fleet": "f", "vehicles": ["v"]})", "x").valid_days, 365);
  EXPECT_EQ(parse_fleet(R"({"fleet": "f", "valid_days": 1, "vehicles": ["v"]})", "x").valid_days,
            1);
  EXPECT_EQ(parse_fleet(R"({"fleet": "f", "valid_days": 3650, "vehicles": ["v"]})", "x").valid_days,
            3650);
}

TEST(CertsFleet, NamesOf63CharactersAreTheLongest) {
  const std::string n63(63, 'a');
  EXPECT_EQ(parse_fleet(R"({"fleet": ")" + n63 + R"(", "viewers": [")" + n63 + R"("]})", "x")
                .identities.at(0)
                .name,
            n63);
  EXPECT_EQ(parse_error(R"({"fleet": "f", "viewers": [")" + n63 + "b" + R"("]})"),
            "fleet.json: viewers[0]: '" + n63 + "b' must be 1-63 characters of A-Z a-z 0-9 _ -");
}

TEST(CertsFleet, BadNamesNameTheirPathAndTheRule) {
  EXPECT_EQ(parse_error(R"({"fleet": "f", "stations": ["operator", "ops laptop"]})"),
            "fleet.json: stations[1]: 'ops laptop' must be 1-63 characters of A-Z a-z 0-9 _ -");
  EXPECT_EQ(parse_error(R"({"fleet": "", "vehicles": ["v"]})"),
            "fleet.json: fleet: '' must be 1-63 characters of A-Z a-z 0-9 _ -");
  EXPECT_EQ(parse_error(R"({"fleet": "a/b", "vehicles": ["v"]})"),
            "fleet.json: fleet: 'a/b' must be 1-63 characters of A-Z a-z 0-9 _ -");
  EXPECT_EQ(parse_error(R"({"fleet": 7, "vehicles": ["v"]})"),
            "fleet.json: fleet: must be a string, got 7");
  EXPECT_EQ(parse_error(R"({"fleet": "f", "vehicles": ["v", 3]})"),
            "fleet.json: vehicles[1]: must be a string, got 3");
  EXPECT_EQ(parse_error(R"({"fleet": "f", "viewers": "desk"})"),
            "fleet.json: viewers: must be an array of names, got 'desk'");
  EXPECT_EQ(parse_error(R"({"fleet": "f", "vehicles": ["replay-7"]})"),
            "fleet.json: vehicles[0]: 'replay-7' must not start with 'replay-' (the vehicle ids "
            "of replays)");
}

TEST(CertsFleet, NamesAreUniqueAcrossRoles) {
  EXPECT_EQ(parse_error(R"({"fleet": "f", "vehicles": ["charlie"], "viewers": ["charlie"]})"),
            "fleet.json: viewers[0]: 'charlie' is already used by vehicles[0] (names must be "
            "unique across all roles)");
  EXPECT_EQ(parse_error(R"({"fleet": "f", "stations": ["a", "b", "a"]})"),
            "fleet.json: stations[2]: 'a' is already used by stations[0] (names must be unique "
            "across all roles)");
}

TEST(CertsFleet, KeysAreChecked) {
  EXPECT_EQ(parse_error(R"({"fleet": "f", "vehicles": ["v"], "boats": ["x"]})"),
            "fleet.json: unknown key 'boats' (expected one of: fleet, valid_days, vehicles, "
            "stations, viewers, replays)");
  EXPECT_EQ(parse_error(R"({"vehicles": ["v"]})"), "fleet.json: missing required key fleet");
  EXPECT_EQ(parse_error(R"({"fleet": "f", "vehicles": ["v"], "fleet": "g"})"),
            "fleet.json: duplicate key 'fleet'");
  EXPECT_EQ(parse_error(R"({"fleet": "f"})"),
            "fleet.json: the fleet has no identities (list at least one name under vehicles, "
            "stations, viewers, replays)");
  EXPECT_EQ(parse_error(R"({"fleet": "f", "vehicles": []})"),
            "fleet.json: the fleet has no identities (list at least one name under vehicles, "
            "stations, viewers, replays)");
  EXPECT_EQ(parse_error(R"(["f"])"),
            "fleet.json: the description must be a JSON object, got [\"f\"]");
}

TEST(CertsFleet, ValidDaysIsAnIntegerInRange) {
  const std::string rule = "fleet.json: valid_days: must be an integer in [1, 3650], got ";
  EXPECT_EQ(parse_error(R"({"fleet": "f", "valid_days": 0, "vehicles": ["v"]})"), rule + "0");
  EXPECT_EQ(parse_error(R"({"fleet": "f", "valid_days": 3651, "vehicles": ["v"]})"), rule + "3651");
  EXPECT_EQ(parse_error(R"({"fleet": "f", "valid_days": -5, "vehicles": ["v"]})"), rule + "-5");
  EXPECT_EQ(parse_error(R"({"fleet": "f", "valid_days": 36.5, "vehicles": ["v"]})"), rule + "36.5");
  EXPECT_EQ(parse_error(R"({"fleet": "f", "valid_days": "365", "vehicles": ["v"]})"),
            rule + "'365'");
  EXPECT_EQ(parse_error(R"({"fleet": "f", "valid_days": 18446744073709551615, "vehicles": ["v"]})"),
            rule + "18446744073709551615");
}

TEST(CertsFleet, BadJsonGivesLineAndColumn) {
  EXPECT_EQ(parse_error("{\n  \"fleet\": \"f\",\n  \"vehicles\": [\"v\",]\n}"),
            "fleet.json: invalid JSON at line 3, column 20: syntax error while parsing value - "
            "unexpected ']'; expected '[', '{', or a literal");
  EXPECT_EQ(parse_error(""),
            "fleet.json: invalid JSON at line 1, column 1: syntax error while parsing value - "
            "unexpected end of input; expected '[', '{', or a literal");
}

TEST(CertsFleet, TheKeptCopyParsesBackToTheSameFleet) {
  const Fleet f = parse_fleet(
      R"({"fleet": "f", "valid_days": 30, "replays": ["r"], "vehicles": ["a", "b"], "stations": ["s"]})",
      "x");
  const Fleet back = parse_fleet(fleet_json(f), "copy");
  EXPECT_EQ(back.fleet, "f");
  EXPECT_EQ(back.valid_days, 30);
  ASSERT_EQ(back.identities.size(), 4u);
  EXPECT_EQ(back.identities[0].name, "a");
  EXPECT_EQ(back.identities[1].name, "b");
  EXPECT_EQ(back.identities[2].name, "s");
  EXPECT_EQ(back.identities[2].role, Role::kStation);
  EXPECT_EQ(back.identities[3].name, "r");
  EXPECT_EQ(back.identities[3].role, Role::kReplay);
}

TEST(CertsFleet, RoleTableCoversEveryTopicOnce) {
  EXPECT_EQ(kRoles.size(), 4u);
  std::set<std::string_view> all(kVehicleTopics.begin(), kVehicleTopics.end());
  all.insert(kStationTopics.begin(), kStationTopics.end());
  EXPECT_EQ(all.size(), 11u);
  for (const std::string_view t : all) EXPECT_EQ(t.rfind("helmtune/", 0), 0u) << t;
  for (const RoleSpec& r : kRoles) {
    EXPECT_EQ(&role_spec(r.role), &r);
    ASSERT_GE(r.rule_count, 1u);
    ASSERT_LE(r.rule_count, r.rules.size());
  }
  EXPECT_EQ(to_string(Role::kReplay), "replay");
  EXPECT_EQ(partitions_of(kRoles[0].rules[0], "charlie"),
            std::vector<std::string>{"vehicle/charlie"});
}

TEST(CertsFleet, RulesInWordsAndTheDocsTableFollowTheRoleTable) {
  EXPECT_EQ(
      rules_text(role_spec(Role::kVehicle)),
      "publishes the vehicle topics in vehicle/<name>; reads the station topics in station/*");
  EXPECT_EQ(rules_text(role_spec(Role::kViewer)), "reads all topics in vehicle/* and station/*");
  const std::string docs =
      test_support::read_file(std::string(HELMTUNE_SOURCE_DIR) + "/docs/security.md");
  ASSERT_FALSE(docs.empty());
  for (const RoleSpec& r : kRoles) {
    const std::string row_start =
        "| " + std::string(r.name) + " | `" + std::string(r.list_key) + "` | ";
    const std::size_t at = docs.find(row_start);
    ASSERT_NE(at, std::string::npos) << row_start;
    const std::string row = docs.substr(at, docs.find('\n', at) - at);
    EXPECT_EQ(row.substr(row.size() - rules_text(r).size() - 2), rules_text(r) + " |") << row;
  }
  for (const std::string_view t : kVehicleTopics) {
    EXPECT_NE(docs.find("`" + std::string(t) + "`"), std::string::npos) << t;
  }
}

}  // namespace
}  // namespace helmtune::certs
