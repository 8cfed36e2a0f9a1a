// The Debian packages: made by CPack from this build tree into a scratch folder (what
// `./dev package` does from its own release build), unpacked with dpkg-deb -x, and checked as
// a maintainer would before shipping them to a fleet.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "helmtune/test_support/process.hpp"
#include "helmtune/test_support/shell.hpp"

namespace helmtune::package_test {
namespace {

namespace fs = std::filesystem;
namespace ts = helmtune::test_support;

const std::string kVersion = HELMTUNE_VERSION;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) out.push_back(line);
  }
  return out;
}

class Packages : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("helmtune-package-test-" + std::to_string(getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    made_ = new ts::ProgramResult(ts::run_program(
        {"cpack", "-G", "DEB", "--config", std::string(HELMTUNE_BINARY_DIR) + "/CPackConfig.cmake",
         "-B", dir_->string()}));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete made_;
  }
  void SetUp() override { ASSERT_EQ(made_->status, 0) << made_->out << made_->err; }

  static fs::path deb(const std::string& package) {
    return *dir_ / (package + "_" + kVersion + "_amd64.deb");
  }
  static std::string field(const std::string& package, const std::string& name) {
    const ts::ProgramResult r = ts::run_program({"dpkg-deb", "-f", deb(package).string(), name});
    return r.status == 0 ? r.out.substr(0, r.out.find_last_not_of('\n') + 1) : "";
  }
  static std::set<std::string> files(const std::string& package) {
    const ts::ProgramResult r = ts::run_program({"dpkg-deb", "-c", deb(package).string()});
    std::set<std::string> out;
    for (const std::string& line : lines_of(r.out)) {
      const std::string path = line.substr(line.rfind(' ') + 1);
      if (path.back() != '/') out.insert(path);
    }
    return out;
  }
  // Unpacked once per package into dir_/<package>.
  static fs::path unpacked(const std::string& package) {
    const fs::path root = *dir_ / package;
    if (!fs::exists(root)) {
      const ts::ProgramResult r =
          ts::run_program({"dpkg-deb", "-x", deb(package).string(), root.string()});
      EXPECT_EQ(r.status, 0) << r.err;
    }
    return root;
  }

  static fs::path* dir_;
  static ts::ProgramResult* made_;
};

fs::path* Packages::dir_ = nullptr;
ts::ProgramResult* Packages::made_ = nullptr;

// Every program runs from the unpacked package and says its version and revision.
TEST_F(Packages, ProgramsRunFromTheUnpackedPackagesAndTellTheirVersion) {
  const std::map<std::string, std::vector<std::string>> programs = {
      {"helmtune-agent", {"helmtune-agent"}},
      {"helmtune-ground",
       {"helmtune-ground", "helmtune-ctl", "helmtune-log", "helmtune-certs", "helmtune-vessel"}}};
  for (const auto& [package, names] : programs) {
    EXPECT_EQ(field(package, "Package"), package);
    EXPECT_EQ(field(package, "Version"), kVersion);
    for (const std::string& name : names) {
      const fs::path program = unpacked(package) / "usr/bin" / name;
      const ts::ProgramResult r = ts::run_program({program.string(), "--version"});
      EXPECT_EQ(r.status, 0) << name << ": " << r.err;
      EXPECT_EQ(r.out.rfind(name + " " + kVersion + " (git ", 0), 0U) << r.out;
    }
  }
}

// Depends lists Debian packages only, each installed on this machine (where the programs were
// built and run): dpkg-shlibdeps found them from the shared libraries.
TEST_F(Packages, DependsNamesOnlyDebianPackages) {
  for (const std::string package : {"helmtune-agent", "helmtune-ground"}) {
    const std::string depends = field(package, "Depends");
    ASSERT_FALSE(depends.empty()) << package;
    std::istringstream in(depends);
    int checked = 0;
    for (std::string item; std::getline(in, item, ',');) {
      const std::size_t start = item.find_first_not_of(' ');
      const std::string name = item.substr(start, item.find_first_of(" (", start) - start);
      const ts::ProgramResult q = ts::run_program({"dpkg-query", "-W", "-f=${Status}", name});
      EXPECT_EQ(q.out, "install ok installed") << package << " depends on '" << name << "'";
      ++checked;
    }
    EXPECT_GE(checked, 4) << depends;
  }
  EXPECT_NE(field("helmtune-agent", "Depends").find("libfastrtps2.9"), std::string::npos);
  EXPECT_NE(field("helmtune-agent", "Depends").find("libsystemd0"), std::string::npos);
  EXPECT_NE(field("helmtune-ground", "Depends").find("libncursesw6"), std::string::npos);
}

// The agent's package carries the unit, the service user's scripts and the examples; the two
// packages share no file, so both install on one machine.
TEST_F(Packages, AgentCarriesItsServiceAndThePackagesShareNoFile) {
  const std::set<std::string> agent = files("helmtune-agent");
  const std::set<std::string> ground = files("helmtune-ground");
  for (const char* path :
       {"./usr/bin/helmtune-agent", "./usr/lib/systemd/system/helmtune-agent.service",
        "./usr/share/helmtune/agent/charlie.json", "./usr/share/helmtune/agent/dds/boat.xml",
        "./usr/share/doc/helmtune-agent/security.md"}) {
    EXPECT_EQ(agent.count(path), 1U) << path;
  }
  for (const char* path : {"./usr/bin/helmtune-ground", "./usr/bin/helmtune-ctl",
                           "./usr/share/helmtune/ground/fleet.example.json",
                           "./usr/share/helmtune/ground/dds/shore.xml"}) {
    EXPECT_EQ(ground.count(path), 1U) << path;
  }
  for (const std::string& path : agent) EXPECT_EQ(ground.count(path), 0U) << path;

  const fs::path control = *dir_ / "control";
  ASSERT_EQ(
      ts::run_program({"dpkg-deb", "-e", deb("helmtune-agent").string(), control.string()}).status,
      0);
  for (const char* script : {"postinst", "prerm", "postrm"}) {
    const fs::path p = control / script;
    ASSERT_TRUE(fs::exists(p)) << script;
    EXPECT_NE(fs::status(p).permissions() & fs::perms::owner_exec, fs::perms::none) << script;
  }
  EXPECT_NE(ts::read_file(control / "postinst").find("useradd --system --user-group"),
            std::string::npos);
  // Stripped: the package is not the debug build.
  const ts::ProgramResult file_type = ts::run_program(
      {"readelf", "-S", (unpacked("helmtune-agent") / "usr/bin/helmtune-agent").string()});
  EXPECT_EQ(file_type.out.find(".debug_info"), std::string::npos);
}

}  // namespace
}  // namespace helmtune::package_test
