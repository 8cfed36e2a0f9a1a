// The fleet description (fleet.json) and the role table: which topics each kind of
// identity may publish and read, in which partitions. The table is the one source of the
// permissions files, the help text and docs/security.md.
#pragma once

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace helmtune::certs {

// A bad description, a failed openssl step or a keystore that cannot be used.
class CertsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Role { kVehicle, kStation, kViewer, kReplay };

enum class Direction { kPublish, kSubscribe };

// The topic groups a rule names.
enum class TopicSet { kVehicle, kStation, kAll };

inline constexpr std::array<std::string_view, 9> kVehicleTopics = {
    "helmtune/telemetry",    "helmtune/identification",  "helmtune/proposal",
    "helmtune/active_gains", "helmtune/command_ack",     "helmtune/agent_status",
    "helmtune/event",        "helmtune/experiment_data", "helmtune/limits"};
inline constexpr std::array<std::string_view, 2> kStationTopics = {"helmtune/command",
                                                                   "helmtune/heartbeat"};
inline constexpr std::string_view kAllTopics = "helmtune/*";

// Partition patterns; "{name}" stands for the identity's name.
struct AccessRule {
  Direction direction = Direction::kPublish;
  TopicSet topics = TopicSet::kAll;
  std::array<std::string_view, 2> partitions{};  // unused entries are empty
};

struct RoleSpec {
  Role role;
  std::string_view name;      // identity.json "role"
  std::string_view list_key;  // the fleet.json key that lists them
  std::string_view duty;      // one line for help and docs
  std::array<AccessRule, 2> rules;
  std::size_t rule_count;
};

// Vehicle ids under this prefix are the replay's; no vehicle may take one.
inline constexpr std::string_view kReplayVehiclePrefix = "replay-";

inline constexpr std::array<RoleSpec, 4> kRoles = {{
    {Role::kVehicle,
     "vehicle",
     "vehicles",
     "an agent on a boat; name = its vehicle_id",
     {{{Direction::kPublish, TopicSet::kVehicle, {"vehicle/{name}", ""}},
       {Direction::kSubscribe, TopicSet::kStation, {"station/*", ""}}}},
     2},
    {Role::kStation,
     "station",
     "stations",
     "sends commands (ground station or ctl); name = the sender name",
     {{{Direction::kPublish, TopicSet::kStation, {"station/{name}", ""}},
       {Direction::kSubscribe, TopicSet::kAll, {"vehicle/*", "station/*"}}}},
     2},
    {Role::kViewer,
     "viewer",
     "viewers",
     "reads only (a second screen, the desk)",
     {{{Direction::kSubscribe, TopicSet::kAll, {"vehicle/*", "station/*"}}, {}}},
     1},
    {Role::kReplay,
     "replay",
     "replays",
     "reads, and republishes recorded vehicle data under replay-* vehicle ids",
     {{{Direction::kPublish, TopicSet::kVehicle, {"vehicle/replay-*", ""}},
       {Direction::kSubscribe, TopicSet::kAll, {"vehicle/*", "station/*"}}}},
     2},
}};

const RoleSpec& role_spec(Role role);
std::string_view to_string(Role role);
// The topic names of a group (kAll: the one pattern "helmtune/*").
std::vector<std::string_view> topics_of(TopicSet set);
// The role's rules in words, e.g. "publishes the vehicle topics in vehicle/<name>; reads the
// station topics in station/*" (the help text and the table of docs/security.md).
std::string rules_text(const RoleSpec& role);
// The rule's partitions with "{name}" replaced by `name`.
std::vector<std::string> partitions_of(const AccessRule& rule, std::string_view name);

// Names of the fleet and of identities: 1-63 characters of A-Z a-z 0-9 _ -.
inline constexpr std::size_t kMaxNameChars = 63;
bool valid_name(std::string_view name);

struct Identity {
  std::string name;
  Role role = Role::kVehicle;
};

struct Fleet {
  std::string fleet;
  int valid_days = 365;              // of each identity certificate
  std::vector<Identity> identities;  // in the file's order: vehicles, stations, viewers, replays

  const Identity* find(std::string_view name) const;
};

inline constexpr int kMinValidDays = 1;
inline constexpr int kMaxValidDays = 3650;

// Reads a description; every error starts with `source_name` and names the key and the rule.
Fleet parse_fleet(std::string_view json_text, std::string_view source_name);

// The description as JSON (the copy kept in the keystore), parse_fleet's inverse.
std::string fleet_json(const Fleet& fleet);

}  // namespace helmtune::certs
