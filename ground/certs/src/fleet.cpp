#include "helmtune/certs/fleet.hpp"

#include <algorithm>
#include <map>
#include <set>
#include <utility>

#include <nlohmann/json.hpp>

namespace helmtune::certs {
namespace {

using nlohmann::json;

constexpr std::array<std::string_view, 2> kFleetKeys = {"fleet", "valid_days"};

std::string name_rule() {
  return "must be 1-" + std::to_string(kMaxNameChars) + " characters of A-Z a-z 0-9 _ -";
}

// A value as quoted in a message: strings in single quotes, the rest as JSON; long ones cut.
std::string shown(const json& v) {
  constexpr std::size_t kMaxChars = 100;
  std::string text = v.is_string() ? "'" + v.get<std::string>() + "'"
                                   : v.dump(-1, ' ', false, json::error_handler_t::replace);
  if (text.size() > kMaxChars) text = text.substr(0, kMaxChars) + "...";
  return text;
}

std::string expected_keys() {
  std::string out;
  for (const std::string_view k : kFleetKeys) out += (out.empty() ? "" : ", ") + std::string(k);
  for (const RoleSpec& r : kRoles) out += ", " + std::string(r.list_key);
  return out;
}

// Parses with nlohmann, refusing duplicate keys (the library keeps the last one silently).
json parse_json(std::string_view text, const std::string& source) {
  std::vector<std::set<std::string>> keys_seen;
  std::string duplicate;
  const json::parser_callback_t callback = [&](int, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        keys_seen.emplace_back();
        break;
      case json::parse_event_t::object_end:
        if (!keys_seen.empty()) keys_seen.pop_back();
        break;
      case json::parse_event_t::key:
        if (!keys_seen.empty() && !keys_seen.back().insert(parsed.get<std::string>()).second &&
            duplicate.empty()) {
          duplicate = parsed.get<std::string>();
        }
        break;
      default:
        break;
    }
    return true;
  };
  json j;
  try {
    j = json::parse(text.begin(), text.end(), callback, /*allow_exceptions=*/true,
                    /*ignore_comments=*/false);
  } catch (const json::parse_error& e) {
    // nlohmann says "[json.exception.parse_error.101] parse error at line 2, column 5: ...".
    const std::string what = e.what();
    const std::size_t at = what.find("at line ");
    throw CertsError(source + ": invalid JSON " +
                     (at != std::string::npos ? what.substr(at)
                                              : "at byte " + std::to_string(e.byte) + ": " + what));
  }
  if (!duplicate.empty()) throw CertsError(source + ": duplicate key '" + duplicate + "'");
  return j;
}

}  // namespace

const RoleSpec& role_spec(Role role) {
  for (const RoleSpec& r : kRoles) {
    if (r.role == role) return r;
  }
  throw std::logic_error("certs: role missing from kRoles");
}

std::string_view to_string(Role role) { return role_spec(role).name; }

std::vector<std::string_view> topics_of(TopicSet set) {
  switch (set) {
    case TopicSet::kVehicle:
      return {kVehicleTopics.begin(), kVehicleTopics.end()};
    case TopicSet::kStation:
      return {kStationTopics.begin(), kStationTopics.end()};
    case TopicSet::kAll:
      break;
  }
  return {kAllTopics};
}

std::string rules_text(const RoleSpec& role) {
  std::string out;
  for (std::size_t i = 0; i < role.rule_count; ++i) {
    const AccessRule& rule = role.rules[i];
    out += out.empty() ? "" : "; ";
    out += rule.direction == Direction::kPublish ? "publishes " : "reads ";
    switch (rule.topics) {
      case TopicSet::kVehicle:
        out += "the vehicle topics";
        break;
      case TopicSet::kStation:
        out += "the station topics";
        break;
      case TopicSet::kAll:
        out += "all topics";
        break;
    }
    out += " in ";
    std::string partitions;
    for (const std::string& p : partitions_of(rule, "<name>")) {
      partitions += (partitions.empty() ? "" : " and ") + p;
    }
    out += partitions;
  }
  return out;
}

std::vector<std::string> partitions_of(const AccessRule& rule, std::string_view name) {
  constexpr std::string_view kPlaceholder = "{name}";
  std::vector<std::string> out;
  for (const std::string_view pattern : rule.partitions) {
    if (pattern.empty()) continue;
    std::string p(pattern);
    if (const std::size_t at = p.find(kPlaceholder); at != std::string::npos) {
      p.replace(at, kPlaceholder.size(), name);
    }
    out.push_back(std::move(p));
  }
  return out;
}

bool valid_name(std::string_view name) {
  if (name.empty() || name.size() > kMaxNameChars) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-';
  });
}

const Identity* Fleet::find(std::string_view name) const {
  for (const Identity& id : identities) {
    if (id.name == name) return &id;
  }
  return nullptr;
}

Fleet parse_fleet(std::string_view json_text, std::string_view source_name) {
  const std::string source(source_name);
  const json j = parse_json(json_text, source);
  if (!j.is_object()) {
    throw CertsError(source + ": the description must be a JSON object, got " + shown(j));
  }
  for (const auto& item : j.items()) {
    const bool known =
        std::find(kFleetKeys.begin(), kFleetKeys.end(), item.key()) != kFleetKeys.end() ||
        std::any_of(kRoles.begin(), kRoles.end(),
                    [&](const RoleSpec& r) { return r.list_key == item.key(); });
    if (!known) {
      throw CertsError(source + ": unknown key '" + item.key() +
                       "' (expected one of: " + expected_keys() + ")");
    }
  }

  Fleet fleet;
  if (!j.contains("fleet")) throw CertsError(source + ": missing required key fleet");
  const json& name = j.at("fleet");
  if (!name.is_string()) throw CertsError(source + ": fleet: must be a string, got " + shown(name));
  if (!valid_name(name.get<std::string>())) {
    throw CertsError(source + ": fleet: " + shown(name) + " " + name_rule());
  }
  fleet.fleet = name.get<std::string>();

  if (j.contains("valid_days")) {
    const json& v = j.at("valid_days");
    const bool in_range = v.is_number_integer() && v.get<std::int64_t>() >= kMinValidDays &&
                          v.get<std::int64_t>() <= kMaxValidDays &&
                          !(v.is_number_unsigned() && v.get<std::uint64_t>() > kMaxValidDays);
    if (!in_range) {
      throw CertsError(source + ": valid_days: must be an integer in [" +
                       std::to_string(kMinValidDays) + ", " + std::to_string(kMaxValidDays) +
                       "], got " + shown(v));
    }
    fleet.valid_days = static_cast<int>(v.get<std::int64_t>());
  }

  std::map<std::string, std::string> used_at;  // name -> "vehicles[0]"
  for (const RoleSpec& role : kRoles) {
    const std::string key(role.list_key);
    if (!j.contains(key)) continue;
    const json& list = j.at(key);
    if (!list.is_array()) {
      throw CertsError(source + ": " + key + ": must be an array of names, got " + shown(list));
    }
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string path = key + "[" + std::to_string(i) + "]";
      const json& v = list[i];
      if (!v.is_string())
        throw CertsError(source + ": " + path + ": must be a string, got " + shown(v));
      const std::string n = v.get<std::string>();
      if (!valid_name(n))
        throw CertsError(source + ": " + path + ": " + shown(v) + " " + name_rule());
      if (role.role == Role::kVehicle && n.rfind(kReplayVehiclePrefix, 0) == 0) {
        throw CertsError(source + ": " + path + ": " + shown(v) + " must not start with '" +
                         std::string(kReplayVehiclePrefix) + "' (the vehicle ids of replays)");
      }
      if (const auto it = used_at.find(n); it != used_at.end()) {
        throw CertsError(source + ": " + path + ": " + shown(v) + " is already used by " +
                         it->second + " (names must be unique across all roles)");
      }
      used_at.emplace(n, path);
      fleet.identities.push_back({n, role.role});
    }
  }
  if (fleet.identities.empty()) {
    std::string keys;
    for (const RoleSpec& r : kRoles) keys += (keys.empty() ? "" : ", ") + std::string(r.list_key);
    throw CertsError(source + ": the fleet has no identities (list at least one name under " +
                     keys + ")");
  }
  return fleet;
}

std::string fleet_json(const Fleet& fleet) {
  nlohmann::ordered_json j;
  j["fleet"] = fleet.fleet;
  j["valid_days"] = fleet.valid_days;
  for (const RoleSpec& role : kRoles) {
    nlohmann::ordered_json names = nlohmann::ordered_json::array();
    for (const Identity& id : fleet.identities) {
      if (id.role == role.role) names.push_back(id.name);
    }
    j[std::string(role.list_key)] = std::move(names);
  }
  return j.dump(2) + "\n";
}

}  // namespace helmtune::certs
