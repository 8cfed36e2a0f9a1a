// helmtune-certs: makes and keeps the fleet's DDS Security keystore (docs/security.md).
#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "helmtune/certs/fleet.hpp"
#include "helmtune/certs/keystore.hpp"
#include "helmtune/version.hpp"

namespace {

namespace certs = helmtune::certs;

std::string role_table() {
  std::ostringstream s;
  s << "roles (the fleet.json key, who they are, what their permissions allow):\n";
  for (const certs::RoleSpec& r : certs::kRoles) {
    s << "  " << r.list_key << ": " << r.duty << "\n    " << certs::rules_text(r) << "\n";
  }
  s << "vehicle topics:";
  for (const std::string_view t : certs::kVehicleTopics) s << " " << t;
  s << "\nstation topics:";
  for (const std::string_view t : certs::kStationTopics) s << " " << t;
  s << "\n";
  return s.str();
}

std::string read_description(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw certs::CertsError("cannot read " + path + ": " + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int run_create(const std::string& fleet_path, const std::string& dir,
               const certs::Openssl& openssl) {
  const certs::Fleet fleet = certs::parse_fleet(read_description(fleet_path), fleet_path);
  const certs::CreateReport r = certs::create_keystore(fleet, dir, openssl);
  if (r.ca_created)
    std::cout << "made the fleet CA " << dir << "/ca (keep ca.key.pem off the boats)\n";
  for (const std::string& n : r.added)
    std::cout << "added " << n << ": " << dir << "/identities/" << n << "\n";
  for (const std::string& n : r.kept) std::cout << "kept " << n << "\n";
  std::cout << "signed the governance and the permissions of " << fleet.identities.size()
            << " identities\n";
  for (const std::string& n : r.not_in_description) {
    std::cout << "not in the description (left as it is): " << dir << "/identities/" << n << "\n";
  }
  return 0;
}

int run_revoke(const std::string& dir, const std::string& name, const certs::Openssl& openssl) {
  const certs::RevokeReport r = certs::revoke_identity(dir, name, openssl);
  std::cout << "revoked " << name << " (serial " << r.serial << ")\n";
  if (r.redeploy.empty()) {
    std::cout << "no other identity to redeploy\n";
  } else {
    std::cout << "copy crl.pem to every participant; redeploy:\n";
    for (const auto& d : r.redeploy) std::cout << "  " << d.string() << "\n";
  }
  return 0;
}

int run_list(const std::string& dir, const certs::Openssl& openssl) {
  const std::vector<certs::IdentityStatus> ids = certs::list_identities(dir, openssl);
  std::size_t width = 4;
  for (const auto& s : ids) width = std::max(width, s.name.size());
  std::cout << std::left << std::setw(static_cast<int>(width) + 2) << "name" << std::setw(9)
            << "role" << std::setw(10) << "serial" << std::setw(22) << "not after"
            << "status\n";
  for (const auto& s : ids) {
    std::cout << std::left << std::setw(static_cast<int>(width) + 2) << s.name << std::setw(9)
              << (s.role.empty() ? "?" : s.role) << std::setw(10)
              << (s.serial.empty() ? "-" : s.serial) << std::setw(22)
              << (s.not_after.empty() ? "-" : s.not_after) << (s.revoked ? "REVOKED" : "valid")
              << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "helmtune-certs: the fleet's DDS Security keystore (CA, identities, governance, "
      "permissions, CRL) from one fleet description"};
  app.set_version_flag("--version", helmtune::version_text("helmtune-certs"));
  app.require_subcommand(1);
  app.footer(role_table());
  std::string openssl_program = "openssl";
  app.add_option("--openssl", openssl_program, "the openssl program")->capture_default_str();

  std::string fleet_path, create_dir;
  CLI::App* create = app.add_subcommand(
      "create",
      "make the keystore DIR from FLEET.json, or bring it up to date: the CA and existing "
      "identities are kept, new ones issued, governance and permissions signed again");
  create->add_option("FLEET", fleet_path, "fleet description (JSON)")->required();
  create->add_option("DIR", create_dir, "keystore directory (created if missing)")->required();

  std::string revoke_dir, revoke_name;
  CLI::App* revoke = app.add_subcommand(
      "revoke", "revoke NAME's certificate: a new CRL in DIR/ca and every identity dir");
  revoke->add_option("DIR", revoke_dir, "keystore directory")->required();
  revoke->add_option("NAME", revoke_name, "identity to revoke")->required();

  std::string list_dir;
  CLI::App* list = app.add_subcommand(
      "list", "one line per identity: name, role, serial, not-after date, REVOKED or valid");
  list->add_option("DIR", list_dir, "keystore directory")->required();

  CLI11_PARSE(app, argc, argv);

  const certs::Openssl openssl(openssl_program);
  try {
    if (*create) return run_create(fleet_path, create_dir, openssl);
    if (*revoke) return run_revoke(revoke_dir, revoke_name, openssl);
    if (*list) return run_list(list_dir, openssl);
  } catch (const std::exception& e) {
    std::cerr << "helmtune-certs: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
