#include "helmtune/transport/security.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace helmtune::transport {

namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::runtime_error("helmtune::transport: " + what);
}

constexpr const char* kIdentityFile = "identity.json";

}  // namespace

const char* to_string(SecurityRole role) {
  switch (role) {
    case SecurityRole::Vehicle:
      return "vehicle";
    case SecurityRole::Station:
      return "station";
    case SecurityRole::Viewer:
      return "viewer";
    case SecurityRole::Replay:
      return "replay";
  }
  return "?";
}

std::vector<std::string> security_files() {
  return {"ca.cert.pem", "cert.pem", "key.pem", "governance.p7s", "permissions.p7s", kIdentityFile};
}

SecurityIdentity load_security_identity(const std::string& directory) {
  namespace fs = std::filesystem;
  std::error_code error;
  if (!fs::is_directory(directory, error)) {
    fail("security directory '" + directory + "' not found");
  }
  for (const std::string& name : security_files()) {
    const fs::path file = fs::path(directory) / name;
    if (!fs::is_regular_file(file, error)) {
      fail("security directory '" + directory + "' has no " + name +
           " (helmtune-certs create makes one directory per identity)");
    }
    std::ifstream probe(file);
    if (!probe) fail("cannot read " + file.string());
  }
  SecurityIdentity identity;
  identity.directory = fs::absolute(directory).lexically_normal().string();
  identity.has_crl = fs::is_regular_file(fs::path(directory) / "crl.pem", error);

  const fs::path file = fs::path(directory) / kIdentityFile;
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::json json = nlohmann::json::parse(text.str(), nullptr, false);
  auto text_of = [&](const char* key) {
    if (!json.is_object() || !json.contains(key) || !json[key].is_string() ||
        json[key].get<std::string>().empty()) {
      fail(file.string() + ": '" + key + "' must be a non-empty string");
    }
    return json[key].get<std::string>();
  };
  if (json.is_discarded()) fail(file.string() + ": not valid JSON");
  identity.name = text_of("name");
  identity.fleet = text_of("fleet");
  const std::string role = text_of("role");
  if (role == "vehicle") {
    identity.role = SecurityRole::Vehicle;
  } else if (role == "station") {
    identity.role = SecurityRole::Station;
  } else if (role == "viewer") {
    identity.role = SecurityRole::Viewer;
  } else if (role == "replay") {
    identity.role = SecurityRole::Replay;
  } else {
    fail(file.string() + ": role '" + role + "' is not vehicle, station, viewer or replay");
  }
  return identity;
}

void require_role(const SecurityIdentity& identity, SecurityRole role, const std::string& name,
                  const std::string& program) {
  const bool role_ok = identity.role == role;
  const bool name_ok = name.empty() || identity.name == name;
  if (role_ok && name_ok) return;
  std::string want = std::string("a ") + to_string(role) + " identity";
  if (!name.empty()) want += " named '" + name + "'";
  throw std::runtime_error("security identity '" + identity.name + "' in " + identity.directory +
                           " is a " + to_string(identity.role) + "; " + program + " needs " + want);
}

}  // namespace helmtune::transport
