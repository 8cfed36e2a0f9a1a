#include "helmtune/certs/keystore.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>
#include <system_error>

#include <nlohmann/json.hpp>

namespace helmtune::certs {
namespace {

namespace fs = std::filesystem;

constexpr const char* kOrganization = "helmtune";
// The first serial the CA gives out (hex, as openssl's serial file holds it).
constexpr const char* kFirstSerial = "1000";

// The keystore's paths, from its root.
struct Layout {
  fs::path root;
  fs::path ca() const { return root / "ca"; }
  fs::path ca_key() const { return ca() / "ca.key.pem"; }
  fs::path ca_cert() const { return ca() / "ca.cert.pem"; }
  fs::path ca_config() const { return ca() / "openssl.cnf"; }
  fs::path crl() const { return ca() / "crl.pem"; }
  fs::path index() const { return ca() / "index.txt"; }
  fs::path fleet_copy() const { return root / "fleet.json"; }
  fs::path governance() const { return root / "governance.xml"; }
  fs::path identities() const { return root / "identities"; }
  fs::path identity(const std::string& name) const { return identities() / name; }
};

// umask 077 while a keystore is written: keys and everything else private to the user.
class ScopedUmask {
 public:
  explicit ScopedUmask(mode_t mask) : old_(::umask(mask)) {}
  ~ScopedUmask() { ::umask(old_); }
  ScopedUmask(const ScopedUmask&) = delete;
  ScopedUmask& operator=(const ScopedUmask&) = delete;

 private:
  mode_t old_;
};

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CertsError("cannot read " + path.string() + ": " + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (out) out << text;
  if (!out || !out.flush()) {
    throw CertsError("cannot write " + path.string() + ": " + std::strerror(errno));
  }
}

void make_dir(const fs::path& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) throw CertsError("cannot create directory " + path.string() + ": " + ec.message());
}

void copy_over(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec)
    throw CertsError("cannot copy " + from.string() + " to " + to.string() + ": " + ec.message());
}

void make_private(const fs::path& path) {
  std::error_code ec;
  fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write, ec);
  if (ec) throw CertsError("cannot set mode 0600 on " + path.string() + ": " + ec.message());
}

bool present(const fs::path& path) {
  std::error_code ec;
  return fs::exists(path, ec);
}

std::string ca_config(int crl_days) {
  std::ostringstream c;
  c << "# openssl ca configuration of the helmtune fleet CA, written by helmtune-certs.\n"
       "[ ca ]\n"
       "default_ca = fleet_ca\n"
       "\n"
       "[ fleet_ca ]\n"
       "dir = .\n"
       "database = $dir/index.txt\n"
       "serial = $dir/serial\n"
       "crlnumber = $dir/crlnumber\n"
       "new_certs_dir = $dir/issued\n"
       "certificate = $dir/ca.cert.pem\n"
       "private_key = $dir/ca.key.pem\n"
       "default_md = sha256\n"
       "default_crl_days = "
    << crl_days
    << "\n"
       "policy = identity_policy\n"
       "preserve = yes\n"
       "unique_subject = no\n"
       "email_in_dn = no\n"
       "copy_extensions = none\n"
       "x509_extensions = identity_cert\n"
       "\n"
       "# Only the fleet's own names: O and OU as the CA's.\n"
       "[ identity_policy ]\n"
       "organizationName = match\n"
       "organizationalUnitName = match\n"
       "commonName = supplied\n"
       "\n"
       "[ identity_cert ]\n"
       "basicConstraints = critical, CA:FALSE\n"
       "keyUsage = critical, digitalSignature\n"
       "subjectKeyIdentifier = hash\n"
       "authorityKeyIdentifier = keyid\n"
       "\n"
       "# digitalSignature: the CA also signs the governance and permissions (S/MIME).\n"
       "[ ca_cert ]\n"
       "basicConstraints = critical, CA:TRUE\n"
       "keyUsage = critical, digitalSignature, keyCertSign, cRLSign\n"
       "subjectKeyIdentifier = hash\n"
       "authorityKeyIdentifier = keyid:always\n"
       "\n"
       "[ req ]\n"
       "distinguished_name = req_dn\n"
       "[ req_dn ]\n";
  return c.str();
}

// "/O=helmtune/OU=<fleet>/CN=<name>": in RFC 2253 order this prints CN first.
std::string req_subject(const std::string& fleet, const std::string& cn) {
  return std::string("/O=") + kOrganization + "/OU=" + fleet + "/CN=" + cn;
}

void generate_key(const Openssl& openssl, const std::string& step, const fs::path& key) {
  openssl.run(step, {"genpkey", "-algorithm", "EC", "-pkeyopt", "ec_paramgen_curve:P-256", "-out",
                     key.string()});
  make_private(key);
}

// What the keystore reads from a certificate.
struct CertInfo {
  std::string subject;     // RFC 2253
  std::string serial;      // hex
  std::string not_before;  // "2026-12-20 07:30:00Z"
  std::string not_after;
};

std::string field(const std::string& out, const std::string& key, const fs::path& cert) {
  const std::string prefix = key + "=";
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind(prefix, 0) == 0) return line.substr(prefix.size());
  }
  throw CertsError("reading " + cert.string() + ": openssl x509 printed no " + key);
}

CertInfo read_cert(const Openssl& openssl, const fs::path& cert) {
  const std::string out =
      openssl.run("reading " + cert.string(),
                  {"x509", "-in", cert.string(), "-noout", "-subject", "-nameopt", "RFC2253",
                   "-serial", "-startdate", "-enddate", "-dateopt", "iso_8601"});
  return {field(out, "subject", cert), field(out, "serial", cert), field(out, "notBefore", cert),
          field(out, "notAfter", cert)};
}

// "2026-12-20 07:30:00Z" (openssl -dateopt iso_8601).
std::chrono::sys_seconds parse_iso_time(const std::string& text, const fs::path& cert) {
  std::tm tm{};
  std::istringstream s(text);
  s >> std::get_time(&tm, "%Y-%m-%d %H:%M:%S");
  if (s.fail())
    throw CertsError("reading " + cert.string() + ": cannot parse the date '" + text + "'");
  return std::chrono::sys_seconds(std::chrono::seconds(::timegm(&tm)));
}

// Serial (hex) -> status letter of openssl's CA database ('V' valid, 'R' revoked, 'E').
std::map<std::string, char> read_index(const Layout& ks) {
  std::map<std::string, char> status;
  if (!present(ks.index())) return status;
  std::istringstream lines(read_text(ks.index()));
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string> cols;
    std::istringstream row(line);
    for (std::string col; std::getline(row, col, '\t');) cols.push_back(col);
    if (cols.size() >= 4 && !cols[0].empty()) status[cols[3]] = cols[0][0];
  }
  return status;
}

void require_keystore(const Layout& ks) {
  for (const fs::path& p : {ks.ca_key(), ks.ca_cert(), ks.ca_config(), ks.index()}) {
    if (!present(p)) {
      throw CertsError(ks.root.string() + " is not a helmtune keystore (no " +
                       fs::relative(p, ks.root).string() +
                       "); make one with helmtune-certs create");
    }
  }
}

Fleet read_fleet_copy(const Layout& ks) {
  return parse_fleet(read_text(ks.fleet_copy()), ks.fleet_copy().string());
}

std::vector<std::string> identity_dirs(const Layout& ks) {
  std::vector<std::string> names;
  std::error_code ec;
  if (!fs::is_directory(ks.identities(), ec)) return names;
  for (const auto& entry : fs::directory_iterator(ks.identities(), ec)) {
    if (entry.is_directory()) names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

void sign(const Openssl& openssl, const Layout& ks, const std::string& step, const fs::path& in,
          const fs::path& out) {
  openssl.run(step, {"smime", "-sign", "-text", "-in", in.string(), "-out", out.string(), "-signer",
                     ks.ca_cert().string(), "-inkey", ks.ca_key().string()});
}

void generate_crl(const Openssl& openssl, const Layout& ks) {
  openssl.run("writing the CRL",
              {"ca", "-config", ks.ca_config().string(), "-gencrl", "-out", ks.crl().string()},
              ks.ca());
}

void create_ca(const Fleet& fleet, const Layout& ks, const Openssl& openssl) {
  generate_key(openssl, "making the CA key", ks.ca_key());
  openssl.run("making the CA certificate",
              {"req", "-config", ks.ca_config().string(), "-new", "-x509", "-key",
               ks.ca_key().string(), "-subj", req_subject(fleet.fleet, fleet.fleet + " fleet CA"),
               "-days", std::to_string(kCaValidDays), "-sha256", "-extensions", "ca_cert", "-out",
               ks.ca_cert().string()});
}

void issue_identity(const Fleet& fleet, const Identity& id, const Layout& ks,
                    const Openssl& openssl) {
  const fs::path dir = ks.identity(id.name);
  const fs::path request = ks.ca() / (id.name + ".csr");
  generate_key(openssl, "making the key of " + id.name, dir / "key.pem");
  openssl.run(
      "making the certificate request of " + id.name,
      {"req", "-config", ks.ca_config().string(), "-new", "-key", (dir / "key.pem").string(),
       "-subj", req_subject(fleet.fleet, id.name), "-out", request.string()});
  openssl.run("issuing the certificate of " + id.name,
              {"ca", "-batch", "-config", ks.ca_config().string(), "-in", request.string(), "-out",
               (dir / "cert.pem").string(), "-days", std::to_string(fleet.valid_days), "-notext"},
              ks.ca());
  std::error_code ec;
  fs::remove(request, ec);
}

std::string identity_json(const Fleet& fleet, const Identity& id) {
  nlohmann::ordered_json j;
  j["name"] = id.name;
  j["role"] = std::string(to_string(id.role));
  j["fleet"] = fleet.fleet;
  return j.dump(2) + "\n";
}

}  // namespace

CreateReport create_keystore(const Fleet& fleet, const fs::path& dir, const Openssl& openssl) {
  openssl.check_available();
  const ScopedUmask umask_077(077);
  const Layout ks{fs::absolute(dir)};
  CreateReport report;

  std::error_code ec;
  if (present(ks.root) && !fs::is_directory(ks.root, ec)) {
    throw CertsError(ks.root.string() + " exists and is not a directory");
  }
  make_dir(ks.ca());
  make_dir(ks.ca() / "issued");
  make_dir(ks.identities());
  if (::access(ks.root.c_str(), W_OK) != 0) {
    throw CertsError("cannot write to " + ks.root.string() + ": " + std::strerror(errno));
  }

  // The description must be of the fleet the CA was made for.
  if (present(ks.fleet_copy())) {
    const Fleet applied = read_fleet_copy(ks);
    if (applied.fleet != fleet.fleet) {
      throw CertsError(ks.root.string() + " holds the keystore of fleet '" + applied.fleet +
                       "', the description names fleet '" + fleet.fleet + "'");
    }
  }
  const bool have_key = present(ks.ca_key());
  const bool have_cert = present(ks.ca_cert());
  if (have_key != have_cert) {
    throw CertsError(ks.root.string() + ": the CA is incomplete (" +
                     (have_key ? "ca/ca.key.pem without ca/ca.cert.pem"
                               : "ca/ca.cert.pem without ca/ca.key.pem") +
                     "); restore it from the backup");
  }

  // Checked before anything is issued: an identity of the description must be whole and not
  // revoked.
  const std::map<std::string, char> index = read_index(ks);
  for (const Identity& id : fleet.identities) {
    const fs::path d = ks.identity(id.name);
    const bool key = present(d / "key.pem");
    const bool cert = present(d / "cert.pem");
    if (key != cert) {
      throw CertsError(d.string() + " has " +
                       (key ? "key.pem but no cert.pem" : "cert.pem but no key.pem") +
                       "; remove the directory to issue " + id.name + " again");
    }
    if (cert && have_cert) {
      const CertInfo info = read_cert(openssl, d / "cert.pem");
      if (const auto it = index.find(info.serial); it != index.end() && it->second == 'R') {
        throw CertsError(id.name + " was revoked (serial " + info.serial +
                         "); remove it from the description, or remove " + d.string() +
                         " to issue it a new certificate");
      }
      if (info.subject != identity_subject(fleet, id)) {
        throw CertsError(d.string() + "/cert.pem is for '" + info.subject + "', not '" +
                         identity_subject(fleet, id) + "'");
      }
    }
  }

  write_text(ks.ca_config(), ca_config(fleet.valid_days));
  if (!present(ks.index())) write_text(ks.index(), "");
  if (!present(ks.ca() / "serial"))
    write_text(ks.ca() / "serial", std::string(kFirstSerial) + "\n");
  if (!present(ks.ca() / "crlnumber"))
    write_text(ks.ca() / "crlnumber", std::string(kFirstSerial) + "\n");
  if (!have_key) {
    create_ca(fleet, ks, openssl);
    report.ca_created = true;
  }

  for (const Identity& id : fleet.identities) {
    const fs::path d = ks.identity(id.name);
    if (present(d / "cert.pem")) {
      report.kept.push_back(id.name);
      continue;
    }
    make_dir(d);
    issue_identity(fleet, id, ks, openssl);
    report.added.push_back(id.name);
  }

  generate_crl(openssl, ks);
  write_text(ks.governance(), governance_xml(fleet));
  const fs::path signed_governance = ks.ca() / "governance.p7s";
  sign(openssl, ks, "signing the governance", ks.governance(), signed_governance);

  for (const Identity& id : fleet.identities) {
    const fs::path d = ks.identity(id.name);
    const CertInfo info = read_cert(openssl, d / "cert.pem");
    const Validity validity{parse_iso_time(info.not_before, d / "cert.pem"),
                            parse_iso_time(info.not_after, d / "cert.pem")};
    copy_over(ks.ca_cert(), d / "ca.cert.pem");
    copy_over(signed_governance, d / "governance.p7s");
    copy_over(ks.crl(), d / "crl.pem");
    write_text(d / "permissions.xml", permissions_xml(fleet, id, info.subject, validity));
    sign(openssl, ks, "signing the permissions of " + id.name, d / "permissions.xml",
         d / "permissions.p7s");
    write_text(d / "identity.json", identity_json(fleet, id));
  }
  fs::remove(signed_governance, ec);

  for (const std::string& name : identity_dirs(ks)) {
    if (fleet.find(name) == nullptr) report.not_in_description.push_back(name);
  }
  write_text(ks.fleet_copy(), fleet_json(fleet));
  return report;
}

RevokeReport revoke_identity(const fs::path& dir, const std::string& name, const Openssl& openssl) {
  openssl.check_available();
  const ScopedUmask umask_077(077);
  const Layout ks{fs::absolute(dir)};
  require_keystore(ks);
  const std::vector<std::string> names = identity_dirs(ks);
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string known;
    for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
    throw CertsError("no identity '" + name + "' in " + ks.identities().string() +
                     " (identities: " + (known.empty() ? "none" : known) + ")");
  }
  const fs::path cert = ks.identity(name) / "cert.pem";
  if (!present(cert)) throw CertsError(ks.identity(name).string() + " has no cert.pem");
  const CertInfo info = read_cert(openssl, cert);
  const std::map<std::string, char> index = read_index(ks);
  if (const auto it = index.find(info.serial); it != index.end() && it->second == 'R') {
    throw CertsError(name + " is already revoked (serial " + info.serial + ")");
  }

  openssl.run("revoking " + name,
              {"ca", "-config", ks.ca_config().string(), "-revoke", cert.string()}, ks.ca());
  generate_crl(openssl, ks);

  RevokeReport report;
  report.serial = info.serial;
  for (const std::string& n : names) {
    copy_over(ks.crl(), ks.identity(n) / "crl.pem");
    if (n != name) report.redeploy.push_back(ks.identity(n));
  }
  if (present(ks.fleet_copy())) {
    Fleet applied = read_fleet_copy(ks);
    std::erase_if(applied.identities, [&](const Identity& id) { return id.name == name; });
    write_text(ks.fleet_copy(), fleet_json(applied));
  }
  return report;
}

std::vector<IdentityStatus> list_identities(const fs::path& dir, const Openssl& openssl) {
  openssl.check_available();
  const Layout ks{fs::absolute(dir)};
  require_keystore(ks);
  const std::map<std::string, char> index = read_index(ks);
  std::vector<IdentityStatus> out;
  for (const std::string& name : identity_dirs(ks)) {
    IdentityStatus s;
    s.name = name;
    const fs::path d = ks.identity(name);
    if (present(d / "identity.json")) {
      try {
        const auto j = nlohmann::json::parse(read_text(d / "identity.json"));
        s.role = j.at("role").get<std::string>();
      } catch (const nlohmann::json::exception& e) {
        throw CertsError((d / "identity.json").string() + ": " + e.what());
      }
    }
    if (present(d / "cert.pem")) {
      const CertInfo info = read_cert(openssl, d / "cert.pem");
      s.serial = info.serial;
      s.not_after = info.not_after;
      const auto it = index.find(info.serial);
      s.revoked = it != index.end() && it->second == 'R';
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace helmtune::certs
