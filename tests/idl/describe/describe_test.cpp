// The one description of the messages against the IDL itself: every struct's fields in IDL
// order with their types and sequence bounds, every enum's enumerators, and units that agree
// with the field names' suffixes. Adding an IDL field without describing it fails here, naming
// the field.
#include "helmtune/describe/describe.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace helmtune::describe {
namespace {

struct IdlMember {
  std::string type;  // "double", "Mode", "GainsSet", "sequence<double>"
  std::string name;
  std::size_t bound = 0;  // of a sequence
};

struct Idl {
  std::map<std::string, std::vector<std::string>> enums;
  std::map<std::string, std::vector<IdlMember>> structs;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

Idl read_idl() {
  std::ifstream in(HELMTUNE_IDL_PATH);
  std::string text;
  for (std::string line; std::getline(in, line);) {
    text += line.substr(0, line.find("//")) + "\n";
  }
  Idl idl;
  const std::regex enum_re(R"(enum\s+(\w+)\s*\{([^}]*)\})");
  for (std::sregex_iterator it(text.begin(), text.end(), enum_re), end; it != end; ++it) {
    std::stringstream body((*it)[2].str());
    for (std::string item; std::getline(body, item, ',');) {
      if (!trim(item).empty()) idl.enums[(*it)[1].str()].push_back(trim(item));
    }
  }
  const std::regex struct_re(R"(struct\s+(\w+)\s*\{([^}]*)\})");
  const std::regex member_re(R"(^(?:@key\s+)?(.+?)\s+(\w+)$)");
  const std::regex sequence_re(R"(sequence<\s*(\w+)\s*,\s*(\d+)\s*>)");
  for (std::sregex_iterator it(text.begin(), text.end(), struct_re), end; it != end; ++it) {
    std::vector<IdlMember>& members = idl.structs[(*it)[1].str()];
    std::stringstream body((*it)[2].str());
    for (std::string item; std::getline(body, item, ';');) {
      std::smatch m;
      const std::string statement = std::regex_replace(trim(item), std::regex(R"(\s+)"), " ");
      if (statement.empty()) continue;
      if (!std::regex_match(statement, m, member_re)) {
        ADD_FAILURE() << "cannot read IDL member '" << statement << "'";
        continue;
      }
      IdlMember member{m[1].str(), m[2].str()};
      std::smatch s;
      if (std::regex_match(member.type, s, sequence_re)) {
        const std::string element = s[1].str();  // s points into member.type
        member.bound = std::stoul(s[2].str());
        member.type = "sequence<" + element + ">";
      }
      members.push_back(member);
    }
  }
  return idl;
}

template <typename S>
constexpr std::string_view struct_name();
#define HELMTUNE_STRUCT_NAME(S)                      \
  template <>                                        \
  constexpr std::string_view struct_name<msg::S>() { \
    return #S;                                       \
  }
HELMTUNE_STRUCT_NAME(GainsSet)
HELMTUNE_STRUCT_NAME(ParameterEstimate)
HELMTUNE_STRUCT_NAME(ModelEstimate)
HELMTUNE_STRUCT_NAME(StepPrediction)
HELMTUNE_STRUCT_NAME(ValidationFigure)
HELMTUNE_STRUCT_NAME(StepValidation)
HELMTUNE_STRUCT_NAME(FitQuality)
HELMTUNE_STRUCT_NAME(Telemetry)
HELMTUNE_STRUCT_NAME(IdentificationStatus)
HELMTUNE_STRUCT_NAME(GainsProposal)
HELMTUNE_STRUCT_NAME(ActiveGains)
HELMTUNE_STRUCT_NAME(Command)
HELMTUNE_STRUCT_NAME(CommandAck)
HELMTUNE_STRUCT_NAME(Heartbeat)
HELMTUNE_STRUCT_NAME(AgentEvent)
HELMTUNE_STRUCT_NAME(DeviceHealth)
HELMTUNE_STRUCT_NAME(RecorderHealth)
HELMTUNE_STRUCT_NAME(AgentStatus)
HELMTUNE_STRUCT_NAME(AgentLimits)
HELMTUNE_STRUCT_NAME(ExperimentData)
#undef HELMTUNE_STRUCT_NAME

template <typename T>
std::string scalar_type() {
  if constexpr (IdlEnum<T>) {
    return std::string(EnumNames<T>::kType);
  } else if constexpr (std::is_same_v<T, double>) {
    return "double";
  } else if constexpr (std::is_same_v<T, bool>) {
    return "boolean";
  } else if constexpr (std::is_same_v<T, std::uint32_t>) {
    return "uint32";
  } else if constexpr (std::is_same_v<T, std::int64_t>) {
    return "int64";
  } else if constexpr (std::is_same_v<T, std::uint64_t>) {
    return "uint64";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return "string";
  } else if constexpr (std::is_class_v<T>) {
    return std::string(struct_name<T>());
  }
  return "?";
}

struct Described {
  IdlMember member;
  Unit unit = Unit::kNone;
};

// Records the top-level fields of one struct as the description visits them.
class Collector {
 public:
  template <typename T>
  void field(std::string_view name, const T&, Unit unit) {
    out.push_back({{scalar_type<T>(), std::string(name)}, unit});
  }
  template <typename S>
  void object(std::string_view name, const S&) {
    out.push_back({{scalar_type<S>(), std::string(name)}, Unit::kNone});
  }
  template <typename T>
  void sequence(std::string_view name, const std::vector<T>&, Unit unit, std::size_t bound) {
    out.push_back({{"sequence<" + scalar_type<T>() + ">", std::string(name), bound}, unit});
  }
  std::vector<Described> out;
};

class DescribeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { idl_ = new Idl(read_idl()); }
  static void TearDownTestSuite() { delete idl_; }

  template <typename S>
  void expect_as_in_idl() {
    const std::string name(struct_name<S>());
    checked_structs_.insert(name);
    const auto found = idl_->structs.find(name);
    ASSERT_NE(found, idl_->structs.end()) << "struct " << name << " is not in the IDL";
    Collector c;
    fields(S{}, c);
    const std::vector<IdlMember>& idl = found->second;
    for (std::size_t i = 0; i < std::max(idl.size(), c.out.size()); ++i) {
      if (i >= c.out.size()) {
        ADD_FAILURE() << name << "." << idl[i].name << " (" << idl[i].type
                      << ") is in the IDL but not described";
        continue;
      }
      if (i >= idl.size()) {
        ADD_FAILURE() << name << "." << c.out[i].member.name << " is described but not in the IDL";
        continue;
      }
      EXPECT_EQ(c.out[i].member.name, idl[i].name) << name << " field " << i;
      EXPECT_EQ(c.out[i].member.type, idl[i].type) << name << "." << idl[i].name;
      EXPECT_EQ(c.out[i].member.bound, idl[i].bound) << name << "." << idl[i].name;
      expect_unit_matches_name(name, c.out[i]);
    }
  }

  static void expect_unit_matches_name(const std::string& where, const Described& d) {
    const std::string& n = d.member.name;
    const std::pair<const char*, Unit> suffixes[] = {
        {"_rad", Unit::kRadian},    {"_rps", Unit::kRadianPerSecond},
        {"_ns", Unit::kNanosecond}, {"_s", Unit::kSecond},
        {"_hz", Unit::kHertz},      {"_mps", Unit::kMetrePerSecond}};
    for (const auto& [suffix, unit] : suffixes) {
      const bool named = n.ends_with(suffix);
      if (named) {
        EXPECT_EQ(d.unit, unit) << where << "." << n << " is named " << suffix
                                << " but its unit is '" << symbol(d.unit) << "'";
        return;
      }
      // --degrees renames by the suffix, so an angle must carry it.
      if (unit == Unit::kRadian || unit == Unit::kRadianPerSecond) {
        EXPECT_NE(d.unit, unit) << where << "." << n << " is in " << symbol(unit)
                                << " but not named " << suffix;
      }
    }
  }

  template <typename E>
  void expect_enum_as_in_idl() {
    const std::string name(EnumNames<E>::kType);
    checked_enums_.insert(name);
    const auto found = idl_->enums.find(name);
    ASSERT_NE(found, idl_->enums.end()) << "enum " << name << " is not in the IDL";
    const std::vector<std::string> described(std::begin(EnumNames<E>::kNames),
                                             std::end(EnumNames<E>::kNames));
    EXPECT_EQ(described, found->second) << "enum " << name;
  }

  static Idl* idl_;
  std::set<std::string> checked_structs_;
  std::set<std::string> checked_enums_;
};

Idl* DescribeTest::idl_ = nullptr;

TEST_F(DescribeTest, EveryStructIsDescribedFieldByFieldInIdlOrder) {
  ASSERT_EQ(idl_->structs.size(), 20u) << "a struct was added to or removed from the IDL: "
                                          "describe it and list it here";
  expect_as_in_idl<msg::GainsSet>();
  expect_as_in_idl<msg::ParameterEstimate>();
  expect_as_in_idl<msg::ModelEstimate>();
  expect_as_in_idl<msg::StepPrediction>();
  expect_as_in_idl<msg::ValidationFigure>();
  expect_as_in_idl<msg::StepValidation>();
  expect_as_in_idl<msg::FitQuality>();
  expect_as_in_idl<msg::Telemetry>();
  expect_as_in_idl<msg::IdentificationStatus>();
  expect_as_in_idl<msg::GainsProposal>();
  expect_as_in_idl<msg::ActiveGains>();
  expect_as_in_idl<msg::Command>();
  expect_as_in_idl<msg::CommandAck>();
  expect_as_in_idl<msg::Heartbeat>();
  expect_as_in_idl<msg::AgentEvent>();
  expect_as_in_idl<msg::DeviceHealth>();
  expect_as_in_idl<msg::RecorderHealth>();
  expect_as_in_idl<msg::AgentStatus>();
  expect_as_in_idl<msg::AgentLimits>();
  expect_as_in_idl<msg::ExperimentData>();
  std::set<std::string> in_idl;
  for (const auto& [name, members] : idl_->structs) in_idl.insert(name);
  EXPECT_EQ(checked_structs_, in_idl);
  // The reader saw the members: 21 in Telemetry, 30 in AgentStatus.
  EXPECT_EQ(idl_->structs.at("Telemetry").size(), 21u);
  EXPECT_EQ(idl_->structs.at("AgentStatus").size(), 30u);
}

TEST_F(DescribeTest, EveryEnumNamesItsEnumeratorsInIdlOrder) {
  expect_enum_as_in_idl<msg::Mode>();
  expect_enum_as_in_idl<msg::RelayState>();
  expect_enum_as_in_idl<msg::Estimator>();
  expect_enum_as_in_idl<msg::IdentificationPhase>();
  expect_enum_as_in_idl<msg::ProposalState>();
  expect_enum_as_in_idl<msg::CommandKind>();
  expect_enum_as_in_idl<msg::CommandResult>();
  expect_enum_as_in_idl<msg::ModelMethod>();
  expect_enum_as_in_idl<msg::EventSeverity>();
  expect_enum_as_in_idl<msg::ValidationState>();
  std::set<std::string> in_idl;
  for (const auto& [name, enumerators] : idl_->enums) in_idl.insert(name);
  EXPECT_EQ(checked_enums_, in_idl);
  EXPECT_EQ(idl_->enums.at("CommandKind").size(), 11u);
}

TEST(DescribeEnum, NamesLabelsAndUnknownValues) {
  EXPECT_EQ(name(msg::MODE_HEADING_HOLD), "MODE_HEADING_HOLD");
  EXPECT_EQ(label(msg::MODE_HEADING_HOLD), "HEADING_HOLD");
  EXPECT_EQ(label(msg::PHASE_NOT_STARTED), "NOT_STARTED");
  EXPECT_EQ(label(msg::ESTIMATOR_EULER_BACKWARD), "EULER_BACKWARD");
  EXPECT_EQ(label(msg::CMD_VALIDATE_STEP), "VALIDATE_STEP");
  const auto unknown = static_cast<msg::CommandKind>(99);
  EXPECT_FALSE(known(unknown));
  EXPECT_TRUE(known(msg::CMD_VALIDATE_STEP));
  EXPECT_EQ(name(unknown), "");
  EXPECT_EQ(label(unknown), "UNKNOWN");
  EXPECT_EQ(name_or_number(unknown), "99");
  EXPECT_EQ(name_or_number(msg::RESULT_EXPIRED), "RESULT_EXPIRED");
  EXPECT_EQ(parse<msg::IdentificationPhase>("PHASE_FAILED"), msg::PHASE_FAILED);
  EXPECT_EQ(parse<msg::IdentificationPhase>("FAILED"), msg::PHASE_FAILED);
  EXPECT_EQ(parse<msg::IdentificationPhase>("failed"), std::nullopt);
  EXPECT_EQ(labels<msg::EventSeverity>(), "INFO, WARNING, ERROR");
}

TEST(DescribeUnit, SymbolsOfEveryUnit) {
  EXPECT_EQ(symbol(Unit::kRadian), "rad");
  EXPECT_EQ(symbol(Unit::kRadianPerSecond), "rad/s");
  EXPECT_EQ(symbol(Unit::kVRadS2), "V rad s^2");
  EXPECT_EQ(unit_of_parameter("inertia"), Unit::kVRadS2);
  EXPECT_EQ(unit_of_parameter("linear_drag"), Unit::kVRadS);
  EXPECT_EQ(unit_of_parameter("bias_torque"), Unit::kVRad);
}

}  // namespace
}  // namespace helmtune::describe
