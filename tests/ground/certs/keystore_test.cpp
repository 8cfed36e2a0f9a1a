// helmtune-certs against the real openssl: what it writes must verify with openssl itself.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "helmtune/test_support/process.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/test_support/shell.hpp"

namespace {

namespace fs = std::filesystem;
using helmtune::test_support::ProgramResult;
using helmtune::test_support::read_file;
using helmtune::test_support::run_program;
using helmtune::test_support::ScratchDir;

const char* const kExample = R"({
  "fleet": "charlie-trials",
  "valid_days": 365,
  "vehicles": ["charlie"],
  "stations": ["operator", "ctl"],
  "viewers": ["desk"],
  "replays": ["desk-replay"]
})";
const std::vector<std::string> kNames = {"charlie", "ctl", "desk", "desk-replay", "operator"};

ProgramResult certs(std::vector<std::string> args) {
  args.insert(args.begin(), HELMTUNE_CERTS);
  return run_program(args);
}

ProgramResult openssl(const std::vector<std::string>& args) {
  std::vector<std::string> argv{"openssl"};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_program(argv);
}

void write(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string without_cr(std::string s) {
  s.erase(std::remove(s.begin(), s.end(), '\r'), s.end());
  return s;
}

// "key=value" line of openssl's output.
std::string field(const std::string& out, const std::string& key) {
  const std::size_t at = out.find(key + "=");
  if (at == std::string::npos) return {};
  const std::size_t start = at + key.size() + 1;
  return out.substr(start, out.find('\n', start) - start);
}

std::string element(const std::string& xml, const std::string& tag) {
  const std::size_t start = xml.find("<" + tag + ">");
  if (start == std::string::npos) return {};
  const std::size_t from = start + tag.size() + 2;
  return xml.substr(from, xml.find("</" + tag + ">", from) - from);
}

unsigned mode_of(const fs::path& p) {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) return 0;
  return st.st_mode & 0777u;
}

class CertsKeystore : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(helmtune::test_support::have_program("openssl")) << "openssl is not installed";
    fleet_ = scratch_.file("fleet.json");
    dir_ = scratch_.file("keystore");
    write(fleet_, kExample);
  }

  ProgramResult create() { return certs({"create", fleet_.string(), dir_.string()}); }
  fs::path id(const std::string& name) const { return dir_ / "identities" / name; }
  std::string ca_file() const { return (dir_ / "ca" / "ca.cert.pem").string(); }

  ScratchDir scratch_{"certs"};
  fs::path fleet_;
  fs::path dir_;
};

TEST_F(CertsKeystore, CreateMakesAKeystoreThatOpensslVerifies) {
  const ProgramResult r = create();
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("made the fleet CA"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("signed the governance and the permissions of 5 identities"),
            std::string::npos);
  EXPECT_EQ(r.out.find("PRIVATE KEY"), std::string::npos);
  EXPECT_EQ(r.err.find("PRIVATE KEY"), std::string::npos);
  EXPECT_EQ(mode_of(dir_ / "ca" / "ca.key.pem"), 0600u);

  // The CA: self-signed, P-256, ten years.
  const ProgramResult ca = openssl({"x509", "-in", ca_file(), "-noout", "-text"});
  ASSERT_EQ(ca.status, 0) << ca.err;
  EXPECT_NE(ca.out.find("ASN1 OID: prime256v1"), std::string::npos);
  EXPECT_NE(ca.out.find("CA:TRUE"), std::string::npos);
  const ProgramResult ca_days =
      openssl({"x509", "-in", ca_file(), "-noout", "-checkend", std::to_string(3649L * 86400)});
  EXPECT_EQ(ca_days.status, 0) << "the CA expires within 3649 days";
  const ProgramResult ca_end =
      openssl({"x509", "-in", ca_file(), "-noout", "-checkend", std::to_string(3651L * 86400)});
  EXPECT_EQ(ca_end.status, 1) << "the CA is valid beyond 3651 days";

  const std::string governance = read_file(dir_ / "governance.xml");
  ASSERT_FALSE(governance.empty());
  const std::string crl = read_file(dir_ / "ca" / "crl.pem");
  ASSERT_FALSE(crl.empty());
  const ProgramResult crl_text =
      openssl({"crl", "-in", (dir_ / "ca" / "crl.pem").string(), "-noout", "-text"});
  EXPECT_NE(crl_text.out.find("No Revoked Certificates."), std::string::npos) << crl_text.out;

  const std::map<std::string, std::string> roles = {{"charlie", "vehicle"},
                                                    {"ctl", "station"},
                                                    {"desk", "viewer"},
                                                    {"desk-replay", "replay"},
                                                    {"operator", "station"}};
  for (const auto& [name, role] : roles) {
    SCOPED_TRACE(name);
    const fs::path d = id(name);
    const std::string cert = (d / "cert.pem").string();
    EXPECT_EQ(mode_of(d / "key.pem"), 0600u);
    EXPECT_EQ(read_file(d / "ca.cert.pem"), read_file(ca_file()));
    EXPECT_EQ(read_file(d / "crl.pem"), crl);

    const ProgramResult verify = openssl({"verify", "-CAfile", ca_file(), cert});
    EXPECT_EQ(verify.status, 0) << verify.err;
    EXPECT_EQ(verify.out, cert + ": OK\n");
    const ProgramResult with_crl = openssl(
        {"verify", "-crl_check", "-CAfile", ca_file(), "-CRLfile", (d / "crl.pem").string(), cert});
    EXPECT_EQ(with_crl.status, 0) << with_crl.err;

    // The key is P-256 and belongs to the certificate.
    const ProgramResult key_pub = openssl({"pkey", "-in", (d / "key.pem").string(), "-pubout"});
    const ProgramResult cert_pub = openssl({"x509", "-in", cert, "-noout", "-pubkey"});
    EXPECT_EQ(key_pub.out, cert_pub.out);
    const ProgramResult key_text =
        openssl({"pkey", "-in", (d / "key.pem").string(), "-noout", "-text_pub"});
    EXPECT_NE(key_text.out.find("prime256v1"), std::string::npos);

    const ProgramResult info =
        openssl({"x509", "-in", cert, "-noout", "-subject", "-nameopt", "RFC2253", "-issuer",
                 "-startdate", "-enddate", "-dateopt", "iso_8601"});
    ASSERT_EQ(info.status, 0) << info.err;
    const std::string subject = field(info.out, "subject");
    EXPECT_EQ(subject, "CN=" + name + ",OU=charlie-trials,O=helmtune");
    EXPECT_EQ(field(info.out, "issuer"), "CN=charlie-trials fleet CA,OU=charlie-trials,O=helmtune");
    // valid_days 365: expires after 364 days, not after 366.
    EXPECT_EQ(
        openssl({"x509", "-in", cert, "-noout", "-checkend", std::to_string(364L * 86400)}).status,
        0);
    EXPECT_EQ(
        openssl({"x509", "-in", cert, "-noout", "-checkend", std::to_string(366L * 86400)}).status,
        1);

    // Both signed documents verify against the CA and give back the XML.
    const ProgramResult gov = openssl({"smime", "-verify", "-text", "-in",
                                       (d / "governance.p7s").string(), "-CAfile", ca_file()});
    EXPECT_EQ(gov.status, 0) << gov.err;
    EXPECT_EQ(without_cr(gov.out), governance);
    const std::string permissions = read_file(d / "permissions.xml");
    const ProgramResult perm = openssl({"smime", "-verify", "-text", "-in",
                                        (d / "permissions.p7s").string(), "-CAfile", ca_file()});
    EXPECT_EQ(perm.status, 0) << perm.err;
    EXPECT_EQ(without_cr(perm.out), permissions);

    // The grant is the certificate's subject and validity.
    EXPECT_EQ(element(permissions, "subject_name"), subject);
    std::string not_before = field(info.out, "notBefore");  // "2026-12-20 07:30:00Z"
    std::string not_after = field(info.out, "notAfter");
    ASSERT_EQ(not_before.size(), 20u);
    not_before[10] = 'T';
    not_after[10] = 'T';
    EXPECT_EQ(element(permissions, "not_before"), not_before.substr(0, 19));
    EXPECT_EQ(element(permissions, "not_after"), not_after.substr(0, 19));

    EXPECT_EQ(read_file(d / "identity.json"), "{\n  \"name\": \"" + name + "\",\n  \"role\": \"" +
                                                  role +
                                                  "\",\n  \"fleet\": \"charlie-trials\"\n}\n");
  }
}

TEST_F(CertsKeystore, ASecondCreateKeepsKeysAndAddsTheNewStation) {
  ASSERT_EQ(create().status, 0);
  std::map<fs::path, std::string> before;
  for (const fs::path& p : {dir_ / "ca" / "ca.key.pem", dir_ / "ca" / "ca.cert.pem"}) {
    before[p] = read_file(p);
  }
  for (const std::string& n : kNames) {
    before[id(n) / "key.pem"] = read_file(id(n) / "key.pem");
    before[id(n) / "cert.pem"] = read_file(id(n) / "cert.pem");
  }
  const std::string old_permissions = read_file(id("operator") / "permissions.p7s");

  std::string more = kExample;
  more.replace(more.find("\"ctl\"]"), 6, "\"ctl\", \"bridge\"]");
  write(fleet_, more);
  const ProgramResult r = create();
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.find("made the fleet CA"), std::string::npos);
  EXPECT_NE(r.out.find("added bridge: " + dir_.string() + "/identities/bridge\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("kept charlie\n"), std::string::npos);
  EXPECT_NE(r.out.find("signed the governance and the permissions of 6 identities"),
            std::string::npos);

  for (const auto& [path, bytes] : before) {
    ASSERT_FALSE(bytes.empty()) << path;
    EXPECT_EQ(read_file(path), bytes) << path << " changed";
  }
  // Signed again: the signing time differs, the document does not.
  EXPECT_NE(read_file(id("operator") / "permissions.p7s"), old_permissions);

  const fs::path bridge = id("bridge");
  EXPECT_EQ(mode_of(bridge / "key.pem"), 0600u);
  const ProgramResult verify =
      openssl({"verify", "-CAfile", ca_file(), (bridge / "cert.pem").string()});
  EXPECT_EQ(verify.status, 0) << verify.err;
  const std::string permissions = read_file(bridge / "permissions.xml");
  EXPECT_NE(permissions.find("<partition>station/bridge</partition>"), std::string::npos);
  EXPECT_EQ(element(permissions, "subject_name"), "CN=bridge,OU=charlie-trials,O=helmtune");
  EXPECT_NE(read_file(dir_ / "fleet.json").find("\"bridge\""), std::string::npos);

  const ProgramResult list = certs({"list", dir_.string()});
  ASSERT_EQ(list.status, 0) << list.err;
  EXPECT_NE(list.out.find("bridge"), std::string::npos);
  EXPECT_EQ(std::count(list.out.begin(), list.out.end(), '\n'), 7);  // header + 6
}

TEST_F(CertsKeystore, AnIdentityLeftOutOfTheDescriptionIsReportedNotDeleted) {
  ASSERT_EQ(create().status, 0);
  std::string fewer = kExample;
  fewer.replace(fewer.find("[\"desk\"]"), 8, "[]");
  write(fleet_, fewer);
  const std::string key = read_file(id("desk") / "key.pem");
  const ProgramResult r = create();
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(
      r.out.find("not in the description (left as it is): " + dir_.string() + "/identities/desk\n"),
      std::string::npos)
      << r.out;
  EXPECT_EQ(read_file(id("desk") / "key.pem"), key);
  EXPECT_EQ(read_file(dir_ / "fleet.json").find("\"desk\""), std::string::npos);
}

TEST_F(CertsKeystore, RevokeListsTheSerialInTheCrlAndListSaysRevoked) {
  ASSERT_EQ(create().status, 0);
  const std::string cert = (id("ctl") / "cert.pem").string();
  const std::string serial =
      field(openssl({"x509", "-in", cert, "-noout", "-serial"}).out, "serial");
  ASSERT_FALSE(serial.empty());

  const ProgramResult r = certs({"revoke", dir_.string(), "ctl"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("revoked ctl (serial " + serial + ")"), std::string::npos) << r.out;
  for (const std::string& n : kNames) {
    const bool listed = r.out.find("  " + id(n).string() + "\n") != std::string::npos;
    EXPECT_EQ(listed, n != "ctl") << n << " in\n" << r.out;
  }

  const ProgramResult crl =
      openssl({"crl", "-in", (dir_ / "ca" / "crl.pem").string(), "-noout", "-text"});
  ASSERT_EQ(crl.status, 0) << crl.err;
  EXPECT_NE(crl.out.find("Serial Number: " + serial), std::string::npos) << crl.out;
  for (const std::string& n : kNames) {
    EXPECT_EQ(read_file(id(n) / "crl.pem"), read_file(dir_ / "ca" / "crl.pem")) << n;
  }
  const ProgramResult check = openssl({"verify", "-crl_check", "-CAfile", ca_file(), "-CRLfile",
                                       (id("charlie") / "crl.pem").string(), cert});
  EXPECT_NE(check.status, 0);
  EXPECT_NE((check.out + check.err).find("certificate revoked"), std::string::npos);
  EXPECT_EQ(read_file(dir_ / "fleet.json").find("\"ctl\""), std::string::npos);
  EXPECT_NE(read_file(dir_ / "fleet.json").find("\"operator\""), std::string::npos);

  const ProgramResult list = certs({"list", dir_.string()});
  ASSERT_EQ(list.status, 0) << list.err;
  std::map<std::string, std::string> lines;
  std::istringstream rows(list.out);
  for (std::string line; std::getline(rows, line);) lines[line.substr(0, line.find(' '))] = line;
  ASSERT_EQ(lines.size(), 6u) << list.out;  // header + 5
  EXPECT_NE(lines["ctl"].find(" station "), std::string::npos) << lines["ctl"];
  EXPECT_NE(lines["ctl"].find(" " + serial + " "), std::string::npos) << lines["ctl"];
  EXPECT_EQ(lines["ctl"].substr(lines["ctl"].size() - 7), "REVOKED");
  for (const std::string n : {"charlie", "desk", "operator", "desk-replay"}) {
    EXPECT_EQ(lines[n].find("REVOKED"), std::string::npos) << lines[n];
    EXPECT_EQ(lines[n].substr(lines[n].size() - 5), "valid") << lines[n];
  }
  EXPECT_EQ(list.out.find("PRIVATE KEY"), std::string::npos);

  const ProgramResult again = certs({"revoke", dir_.string(), "ctl"});
  EXPECT_EQ(again.status, 1);
  EXPECT_EQ(again.err, "helmtune-certs: ctl is already revoked (serial " + serial + ")\n");
  // The description still names ctl: create refuses until it goes or its dir is removed.
  const ProgramResult stale = create();
  EXPECT_EQ(stale.status, 1);
  EXPECT_EQ(stale.err, "helmtune-certs: ctl was revoked (serial " + serial +
                           "); remove it from the description, or remove " + id("ctl").string() +
                           " to issue it a new certificate\n");
}

TEST_F(CertsKeystore, ABadDescriptionIsRefusedBeforeAnythingIsWritten) {
  write(fleet_, R"({"fleet": "f", "stations": ["operator", "ops laptop"]})");
  const ProgramResult r = create();
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "helmtune-certs: " + fleet_.string() +
                       ": stations[1]: 'ops laptop' must be 1-63 characters of A-Z a-z 0-9 _ -\n");
  EXPECT_FALSE(fs::exists(dir_));

  write(fleet_, "{\n  \"fleet\": \"f\"\n  \"vehicles\": []\n}\n");
  const ProgramResult json = create();
  EXPECT_EQ(json.status, 1);
  EXPECT_EQ(json.err, "helmtune-certs: " + fleet_.string() +
                          ": invalid JSON at line 3, column 12: syntax error while parsing object "
                          "- unexpected string literal; expected '}'\n");

  const ProgramResult missing =
      certs({"create", scratch_.file("none.json").string(), dir_.string()});
  EXPECT_EQ(missing.status, 1);
  EXPECT_EQ(missing.err, "helmtune-certs: cannot read " + scratch_.file("none.json").string() +
                             ": No such file or directory\n");
}

TEST_F(CertsKeystore, AnotherFleetsKeystoreIsRefused) {
  ASSERT_EQ(create().status, 0);
  write(fleet_, R"({"fleet": "delta", "vehicles": ["charlie"]})");
  const ProgramResult r = create();
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "helmtune-certs: " + dir_.string() +
                       " holds the keystore of fleet 'charlie-trials', the description names "
                       "fleet 'delta'\n");
}

TEST_F(CertsKeystore, UnwritableDirIsAnError) {
  write(scratch_.file("plain"), "not a directory");
  const fs::path below = scratch_.file("plain") / "keystore";
  const ProgramResult r = certs({"create", fleet_.string(), below.string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "helmtune-certs: cannot create directory " + (below / "ca").string() +
                       ": Not a directory\n");
}

TEST_F(CertsKeystore, MissingOpensslIsNamed) {
  const ProgramResult r =
      certs({"--openssl", "/nonexistent/openssl", "create", fleet_.string(), dir_.string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err,
            "helmtune-certs: checking openssl: cannot run /nonexistent/openssl: No such file or "
            "directory (not found on PATH) (install the Debian package openssl)\n");
  EXPECT_FALSE(fs::exists(dir_));
}

TEST_F(CertsKeystore, AFailingOpensslStepIsNamedWithItsError) {
  const fs::path fake = scratch_.file("fake-openssl");
  write(fake,
        "#!/bin/sh\n"
        "[ \"$1\" = version ] && { echo 'OpenSSL 0.0 fake'; exit 0; }\n"
        "echo 'no entropy today' >&2\n"
        "exit 3\n");
  fs::permissions(fake, fs::perms::owner_all);
  const ProgramResult r =
      certs({"--openssl", fake.string(), "create", fleet_.string(), dir_.string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(r.err, "helmtune-certs: making the CA key: " + fake.string() +
                       " genpkey failed with exit code 3: no entropy today\n");
}

TEST_F(CertsKeystore, ListAndRevokeNeedAKeystore) {
  fs::create_directories(dir_);
  const ProgramResult list = certs({"list", dir_.string()});
  EXPECT_EQ(list.status, 1);
  EXPECT_EQ(list.err, "helmtune-certs: " + dir_.string() +
                          " is not a helmtune keystore (no ca/ca.key.pem); make one with "
                          "helmtune-certs create\n");
  ASSERT_EQ(create().status, 0);
  const ProgramResult unknown = certs({"revoke", dir_.string(), "nobody"});
  EXPECT_EQ(unknown.status, 1);
  EXPECT_EQ(unknown.err,
            "helmtune-certs: no identity 'nobody' in " + dir_.string() +
                "/identities (identities: charlie, ctl, desk, desk-replay, operator)\n");
}

TEST_F(CertsKeystore, EverySubcommandHasHelp) {
  for (const char* sub : {"create", "revoke", "list"}) {
    const ProgramResult r = certs({sub, "--help"});
    EXPECT_EQ(r.status, 0) << sub;
    EXPECT_NE(r.out.find("DIR"), std::string::npos) << r.out;
  }
  const ProgramResult top = certs({"--help"});
  EXPECT_EQ(top.status, 0);
  for (const char* word :
       {"create", "revoke", "list", "vehicles:", "stations:", "viewers:", "replays:"}) {
    EXPECT_NE(top.out.find(word), std::string::npos) << word << " in\n" << top.out;
  }
}

}  // namespace
