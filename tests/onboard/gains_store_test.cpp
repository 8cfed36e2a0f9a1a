// Approved gains on disk: exact round trip, atomic replacement, and rejection of files that
// are partial, corrupt or hold invalid values.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "helmtune/agent/gains_store.hpp"

namespace helmtune::agent {
namespace {

namespace fs = std::filesystem;

StoredGains sample_gains() {
  StoredGains s;
  s.gains.k_i = 0.1 + 0.2;
  s.gains.k_p = 1.0 / 3.0;
  s.gains.k_d = 314.15926535897931;
  s.gains.drag_compensation = 1140.4000000000001;
  s.gains.yaw_rate_limit_rps = 1.3380959112345678;
  s.gains.bias_torque = -1.0995574287564276;
  s.model = {285.51, 1140.4, 1e-300, -1.0995574287564276};
  s.proposal_id = 4294967295u;
  s.experiment_id = 17;
  s.approved_by = "ground \"station\" \xC3\xA9";
  s.approved_unix_ms = 1712345678901;
  return s;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

void expect_same(const StoredGains& a, const StoredGains& b) {
  EXPECT_EQ(a.gains.k_i, b.gains.k_i);
  EXPECT_EQ(a.gains.k_p, b.gains.k_p);
  EXPECT_EQ(a.gains.k_d, b.gains.k_d);
  EXPECT_EQ(a.gains.drag_compensation, b.gains.drag_compensation);
  EXPECT_EQ(a.gains.yaw_rate_limit_rps, b.gains.yaw_rate_limit_rps);
  EXPECT_EQ(a.gains.bias_torque, b.gains.bias_torque);
  EXPECT_EQ(a.model.inertia, b.model.inertia);
  EXPECT_EQ(a.model.quadratic_drag, b.model.quadratic_drag);
  EXPECT_EQ(a.model.linear_drag, b.model.linear_drag);
  EXPECT_EQ(a.model.bias_torque, b.model.bias_torque);
  EXPECT_EQ(a.proposal_id, b.proposal_id);
  EXPECT_EQ(a.experiment_id, b.experiment_id);
  EXPECT_EQ(a.approved_by, b.approved_by);
  EXPECT_EQ(a.approved_unix_ms, b.approved_unix_ms);
}

class GainsStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("helmtune_gains_test_" + std::to_string(::getpid()) + "_" + std::to_string(rd()));
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Loading must fail with a message that names the file and contains `what`.
  void expect_rejected(const GainsStore& store, const std::string& what) const {
    std::string error;
    EXPECT_FALSE(store.load(&error).has_value());
    EXPECT_NE(error.find(store.path()), std::string::npos) << error;
    EXPECT_NE(error.find(what), std::string::npos) << error;
  }

  fs::path dir_;
};

TEST_F(GainsStoreTest, ConstructorCreatesTheDirectory) {
  const GainsStore store((dir_ / "a" / "b").string());
  EXPECT_TRUE(fs::is_directory(dir_ / "a" / "b"));
  EXPECT_EQ(fs::path(store.path()), dir_ / "a" / "b" / "approved_gains.json");
}

TEST_F(GainsStoreTest, NoFileIsNulloptWithoutError) {
  const GainsStore store(dir_.string());
  std::string error = "stale";
  EXPECT_FALSE(store.load(&error).has_value());
  EXPECT_EQ(error, "");
  EXPECT_FALSE(store.load().has_value());
}

TEST_F(GainsStoreTest, RoundTripIsExact) {
  const GainsStore store(dir_.string());
  const StoredGains g = sample_gains();
  store.save(g);
  std::string error = "stale";
  const auto loaded = store.load(&error);
  ASSERT_TRUE(loaded.has_value()) << error;
  EXPECT_EQ(error, "");
  expect_same(*loaded, g);
  EXPECT_FALSE(fs::exists(store.path() + ".tmp"));
  // A second store on the same directory (a restart) reads the same.
  const auto again = GainsStore(dir_.string()).load();
  ASSERT_TRUE(again.has_value());
  expect_same(*again, g);
}

TEST_F(GainsStoreTest, SaveReplacesThePreviousGains) {
  const GainsStore store(dir_.string());
  StoredGains first = sample_gains();
  store.save(first);
  StoredGains second = sample_gains();
  second.gains.k_i = 42.0;
  second.proposal_id = 2;
  store.save(second);
  const auto loaded = store.load();
  ASSERT_TRUE(loaded.has_value());
  expect_same(*loaded, second);
}

TEST_F(GainsStoreTest, TruncatedFileIsRejected) {
  const GainsStore store(dir_.string());
  store.save(sample_gains());
  const std::string full = read_file(store.path());
  write_file(store.path(), full.substr(0, full.size() / 2));
  expect_rejected(store, "invalid JSON");
}

TEST_F(GainsStoreTest, EmptyFileIsRejected) {
  const GainsStore store(dir_.string());
  write_file(store.path(), "");
  expect_rejected(store, "invalid JSON");
}

TEST_F(GainsStoreTest, LeftoverTmpFromACrashIsIgnored) {
  const GainsStore store(dir_.string());
  const StoredGains g = sample_gains();
  store.save(g);
  const std::string full = read_file(store.path());
  write_file(store.path() + ".tmp", full.substr(0, full.size() / 3));
  auto loaded = store.load();
  ASSERT_TRUE(loaded.has_value());
  expect_same(*loaded, g);

  // The next save overwrites the leftover.
  StoredGains next = g;
  next.experiment_id = 18;
  store.save(next);
  loaded = store.load();
  ASSERT_TRUE(loaded.has_value());
  expect_same(*loaded, next);
  EXPECT_FALSE(fs::exists(store.path() + ".tmp"));
}

TEST_F(GainsStoreTest, InvalidValuesAreRejected) {
  const GainsStore store(dir_.string());
  store.save(sample_gains());
  const nlohmann::json good = nlohmann::json::parse(read_file(store.path()));

  nlohmann::json j = good;
  j["gains"]["k_i_v_rad_per_rad_s"] = -1.0;
  write_file(store.path(), j.dump());
  expect_rejected(store, "k_i");

  j = good;
  j["model"]["inertia_v_rad_s2"] = 0.0;
  write_file(store.path(), j.dump());
  expect_rejected(store, "inertia");

  j = good;
  j["gains"].erase("k_d_v_rad_s_per_rad");
  write_file(store.path(), j.dump());
  expect_rejected(store, "missing key gains.k_d_v_rad_s_per_rad");

  j = good;
  j["gains"]["k_p_v_rad_per_rad"] = "99";
  write_file(store.path(), j.dump());
  expect_rejected(store, "gains.k_p_v_rad_per_rad is not a number");

  j = good;
  j["proposal_id"] = 4294967296u;
  write_file(store.path(), j.dump());
  expect_rejected(store, "proposal_id");

  j = good;
  j["format_version"] = 2;
  write_file(store.path(), j.dump());
  expect_rejected(store, "format_version");

  j = good;
  j["extra"] = 1;
  write_file(store.path(), j.dump());
  expect_rejected(store, "unexpected key extra");

  write_file(store.path(), "[]");
  expect_rejected(store, "not an object");
}

TEST_F(GainsStoreTest, FailedSaveLeavesThePreviousFile) {
  const GainsStore store(dir_.string());
  const StoredGains g = sample_gains();
  store.save(g);
  // A directory where the temporary file goes: open() fails even for root.
  fs::create_directories(store.path() + ".tmp/blocker");
  StoredGains next = g;
  next.gains.k_i = 99.0;
  try {
    store.save(next);
    FAIL() << "save did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(store.path() + ".tmp"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Is a directory"), std::string::npos) << e.what();
  }
  const auto loaded = store.load();
  ASSERT_TRUE(loaded.has_value());
  expect_same(*loaded, g);
}

TEST_F(GainsStoreTest, SaveIntoAnUnwritableDirectoryThrows) {
  // /proc/self exists but no file can be created in it, not even by root.
  if (!fs::is_directory("/proc/self")) GTEST_SKIP() << "no /proc";
  const GainsStore store("/proc/self");
  EXPECT_THROW(store.save(sample_gains()), std::runtime_error);
  EXPECT_FALSE(store.load().has_value());
}

TEST_F(GainsStoreTest, SaveIntoARemovedDirectoryThrows) {
  const GainsStore store(dir_.string());
  fs::remove_all(dir_);
  try {
    store.save(sample_gains());
    FAIL() << "save did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(dir_.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file or directory"), std::string::npos)
        << e.what();
  }
}

TEST_F(GainsStoreTest, InvalidGainsAreNotSaved) {
  const GainsStore store(dir_.string());
  const StoredGains g = sample_gains();
  store.save(g);
  StoredGains bad = g;
  bad.gains.yaw_rate_limit_rps = 0.0;
  EXPECT_THROW(store.save(bad), std::runtime_error);
  const auto loaded = store.load();
  ASSERT_TRUE(loaded.has_value());
  expect_same(*loaded, g);
}

TEST_F(GainsStoreTest, PathIsADirectoryIsRejectedOnLoad) {
  const GainsStore store(dir_.string());
  fs::create_directories(store.path());
  expect_rejected(store, "not a regular file");
}

}  // namespace
}  // namespace helmtune::agent
