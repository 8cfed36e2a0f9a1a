// Approved gains on disk: exact round trip, atomic replacement, rejection of files that are
// partial, corrupt or hold invalid values, the history and revert, recovery of leftovers, a
// full disk, the saver thread, and kill -9 in the middle of saves.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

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
  j["current"]["gains"]["k_i_v_rad_per_rad_s"] = -1.0;
  write_file(store.path(), j.dump());
  expect_rejected(store, "k_i");

  j = good;
  j["current"]["model"]["inertia_v_rad_s2"] = 0.0;
  write_file(store.path(), j.dump());
  expect_rejected(store, "inertia");

  j = good;
  j["current"]["gains"].erase("k_d_v_rad_s_per_rad");
  write_file(store.path(), j.dump());
  expect_rejected(store, "missing key current.gains.k_d_v_rad_s_per_rad");

  j = good;
  j["current"]["gains"]["k_p_v_rad_per_rad"] = "99";
  write_file(store.path(), j.dump());
  expect_rejected(store, "current.gains.k_p_v_rad_per_rad is not a number");

  j = good;
  j["current"]["proposal_id"] = 4294967296u;
  write_file(store.path(), j.dump());
  expect_rejected(store, "current.proposal_id");

  j = good;
  j["format_version"] = 3;
  write_file(store.path(), j.dump());
  expect_rejected(store, "format_version 3 is not supported (expected 1 or 2)");

  j = good;
  j["format_version"] = 2.0;
  write_file(store.path(), j.dump());
  expect_rejected(store, "format_version");

  j = good;
  j.erase("history");
  write_file(store.path(), j.dump());
  expect_rejected(store, "missing key history");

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

StoredGains numbered(std::uint32_t proposal_id) {
  StoredGains g = sample_gains();
  g.proposal_id = proposal_id;
  g.experiment_id = proposal_id + 1000;
  g.gains.k_p = 0.01 * proposal_id;
  return g;
}

std::vector<std::uint32_t> previous_ids(const GainsHistory& h) {
  std::vector<std::uint32_t> ids;
  for (const StoredGains& g : h.previous) ids.push_back(g.proposal_id);
  return ids;
}

TEST_F(GainsStoreTest, HistoryKeepsTheTenPreviousNewestFirst) {
  const GainsStore store(dir_.string());
  for (std::uint32_t id = 101; id <= 112; ++id) store.save(numbered(id));

  std::string error = "stale";
  const GainsHistory h = store.load_history(&error);
  EXPECT_EQ(error, "");
  ASSERT_TRUE(h.current.has_value());
  expect_same(*h.current, numbered(112));
  EXPECT_EQ(previous_ids(h),
            (std::vector<std::uint32_t>{111, 110, 109, 108, 107, 106, 105, 104, 103, 102}));
  for (const StoredGains& g : h.previous) expect_same(g, numbered(g.proposal_id));
  expect_same(*store.load(), numbered(112));

  const nlohmann::json j = nlohmann::json::parse(read_file(store.path()));
  EXPECT_EQ(j.at("format_version"), 2);
  EXPECT_EQ(j.at("current").at("proposal_id"), 112);
  ASSERT_EQ(j.at("history").size(), 10u);
  EXPECT_EQ(j.at("history").at(0).at("proposal_id"), 111);
  EXPECT_EQ(j.at("history").at(9).at("proposal_id"), 102);
  EXPECT_EQ(j.at("history").at(9).at("experiment_id"), 1102);
}

TEST_F(GainsStoreTest, RevertWalksBackOneStepPerCallAndIsDurable) {
  const GainsStore store(dir_.string());
  for (std::uint32_t id = 101; id <= 112; ++id) store.save(numbered(id));

  for (std::uint32_t expected = 111; expected >= 102; --expected) {
    const StoredGains now = store.revert();
    expect_same(now, numbered(expected));
    // A new store on the same directory (a restart) sees the revert.
    const GainsHistory h = GainsStore(dir_.string()).load_history();
    ASSERT_TRUE(h.current.has_value());
    EXPECT_EQ(h.current->proposal_id, expected);
    ASSERT_EQ(h.previous.size(), expected - 102);
    if (!h.previous.empty()) {
      EXPECT_EQ(h.previous.front().proposal_id, expected - 1);
      EXPECT_EQ(h.previous.back().proposal_id, 102u);
    }
  }
  EXPECT_FALSE(fs::exists(store.temp_path()));

  const std::string before = read_file(store.path());
  try {
    store.revert();
    FAIL() << "revert did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "nothing to revert to: " + store.path() + " holds only proposal 102");
  }
  EXPECT_EQ(read_file(store.path()), before);
}

TEST_F(GainsStoreTest, SaveAfterRevertStartsFromTheRevertedGains) {
  const GainsStore store(dir_.string());
  for (std::uint32_t id = 1; id <= 3; ++id) store.save(numbered(id));
  store.revert();
  store.save(numbered(4));
  const GainsHistory h = store.load_history();
  ASSERT_TRUE(h.current.has_value());
  EXPECT_EQ(h.current->proposal_id, 4u);
  EXPECT_EQ(previous_ids(h), (std::vector<std::uint32_t>{2, 1}));
}

TEST_F(GainsStoreTest, RevertWithoutAFileThrows) {
  const GainsStore store(dir_.string());
  try {
    store.revert();
    FAIL() << "revert did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "nothing to revert to: no approved gains in " + store.path());
  }
  EXPECT_FALSE(fs::exists(store.path()));
}

TEST_F(GainsStoreTest, RevertOfARejectedFileThrowsAndKeepsIt) {
  const GainsStore store(dir_.string());
  write_file(store.path(), "{");
  try {
    store.revert();
    FAIL() << "revert did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("cannot revert: " + store.path() + ": invalid JSON", 0),
              0u)
        << e.what();
  }
  EXPECT_EQ(read_file(store.path()), "{");
}

// The layout written before the history existed: one record at the top level.
TEST_F(GainsStoreTest, Version1FileReadsAsCurrentWithAnEmptyHistory) {
  const GainsStore store(dir_.string());
  write_file(store.path(), R"({
  "approved_by": "ground",
  "approved_unix_ms": 1712345678901,
  "experiment_id": 17,
  "format_version": 1,
  "gains": {"bias_torque_v_rad": -0.5, "drag_compensation_v_rad_s2": 1140.4,
            "k_d_v_rad_s_per_rad": 314.0, "k_i_v_rad_per_rad_s": 0.3,
            "k_p_v_rad_per_rad": 0.25, "yaw_rate_limit_rad_s": 1.25},
  "model": {"bias_torque_v_rad": -0.5, "inertia_v_rad_s2": 285.5, "linear_drag_v_rad_s": 0.0,
            "quadratic_drag_v_rad_s2": 1140.4},
  "proposal_id": 7
})");
  std::string error = "stale";
  const GainsHistory h = store.load_history(&error);
  EXPECT_EQ(error, "");
  ASSERT_TRUE(h.current.has_value());
  EXPECT_TRUE(h.previous.empty());
  EXPECT_EQ(h.current->proposal_id, 7u);
  EXPECT_EQ(h.current->experiment_id, 17u);
  EXPECT_EQ(h.current->approved_by, "ground");
  EXPECT_EQ(h.current->approved_unix_ms, 1712345678901);
  EXPECT_EQ(h.current->gains.k_p, 0.25);
  EXPECT_EQ(h.current->gains.yaw_rate_limit_rps, 1.25);
  EXPECT_EQ(h.current->model.inertia, 285.5);

  // The next save writes version 2 with the old record as history.
  store.save(numbered(8));
  const GainsHistory after = store.load_history();
  ASSERT_TRUE(after.current.has_value());
  EXPECT_EQ(after.current->proposal_id, 8u);
  ASSERT_EQ(after.previous.size(), 1u);
  expect_same(after.previous[0], *h.current);
  EXPECT_EQ(nlohmann::json::parse(read_file(store.path())).at("format_version"), 2);
}

TEST_F(GainsStoreTest, BadHistoryEntriesRejectTheFile) {
  const GainsStore store(dir_.string());
  for (std::uint32_t id = 1; id <= 3; ++id) store.save(numbered(id));
  const nlohmann::json good = nlohmann::json::parse(read_file(store.path()));

  nlohmann::json j = good;
  j["history"][1]["gains"]["k_i_v_rad_per_rad_s"] = "x";
  write_file(store.path(), j.dump());
  expect_rejected(store, "history[1].gains.k_i_v_rad_per_rad_s is not a number");

  j = good;
  j["history"] = nlohmann::json::array();
  for (int i = 0; i < 11; ++i) j["history"].push_back(good["current"]);
  write_file(store.path(), j.dump());
  expect_rejected(store, "history has 11 entries, at most 10");

  j = good;
  j["history"] = nlohmann::json::object();
  write_file(store.path(), j.dump());
  expect_rejected(store, "history is not an array");
  EXPECT_TRUE(store.load_history().previous.empty());
}

// A file that was read and did not parse cannot be walked back anyway; refusing to save
// over it would block every later approval.
TEST_F(GainsStoreTest, SaveOverACorruptFileStartsANewHistory) {
  const GainsStore store(dir_.string());
  write_file(store.path(), "{\"format_version\": 2, \"cur");
  store.save(numbered(5));
  const GainsHistory h = store.load_history();
  ASSERT_TRUE(h.current.has_value());
  EXPECT_EQ(h.current->proposal_id, 5u);
  EXPECT_TRUE(h.previous.empty());
}

TEST_F(GainsStoreTest, RecoverRemovesOnlyTheLeftoverTempFile) {
  const GainsStore store(dir_.string());
  store.save(numbered(1));
  const std::string saved = read_file(store.path());
  write_file(store.temp_path(), std::string(412, 'x'));
  write_file(dir_ / "approved_gains.json.bak", "keep me");
  write_file(dir_ / "notes.tmp", "keep me too");

  EXPECT_EQ(store.recover(), std::vector<std::string>{"removed " + store.temp_path() +
                                                      " (412 bytes) left by an interrupted save"});
  EXPECT_FALSE(fs::exists(store.temp_path()));
  EXPECT_EQ(read_file(dir_ / "approved_gains.json.bak"), "keep me");
  EXPECT_EQ(read_file(dir_ / "notes.tmp"), "keep me too");
  EXPECT_EQ(read_file(store.path()), saved);
  EXPECT_TRUE(store.recover().empty());
}

TEST_F(GainsStoreTest, RecoverReportsButKeepsATempThatIsNotAFile) {
  const GainsStore store(dir_.string());
  fs::create_directories(fs::path(store.temp_path()) / "inside");
  EXPECT_EQ(store.recover(),
            std::vector<std::string>{store.temp_path() +
                                     " is not a regular file; left in place (saves fail until "
                                     "it is gone)"});
  EXPECT_TRUE(fs::is_directory(fs::path(store.temp_path()) / "inside"));
}

TEST_F(GainsStoreTest, RecoverOfACorruptFileLeavesItForLoadToReport) {
  const GainsStore store(dir_.string());
  write_file(store.path(), "garbage");
  EXPECT_TRUE(store.recover().empty());
  EXPECT_EQ(read_file(store.path()), "garbage");
  expect_rejected(store, "invalid JSON");
}

// The store's directory on its own small tmpfs, so that a save can run out of space.
class GainsStoreFullDiskTest : public GainsStoreTest {
 protected:
  void SetUp() override {
    GainsStoreTest::SetUp();
    fs::create_directories(dir_);
    if (::mount("tmpfs", dir_.c_str(), "tmpfs", 0, "size=64k") != 0) {
      skip_reason_ = "cannot mount a tmpfs at " + dir_.string() + ": " + std::strerror(errno);
      return;
    }
    mounted_ = true;
  }
  void TearDown() override {
    if (mounted_) {
      EXPECT_EQ(::umount2(dir_.c_str(), MNT_DETACH), 0) << std::strerror(errno);
    }
    GainsStoreTest::TearDown();
  }

  // Fills the file system with `filler` until a write fails; returns that errno.
  int fill() const {
    const int fd = ::open((dir_ / "filler").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) return errno;
    const std::string block(4096, 'f');
    int err = 0;
    while (err == 0) {
      if (::write(fd, block.data(), block.size()) < 0) err = errno;
    }
    ::close(fd);
    return err;
  }

  bool mounted_ = false;
  std::string skip_reason_;
};

TEST_F(GainsStoreFullDiskTest, SaveOnAFullDiskThrowsAndKeepsTheOldFile) {
  if (!mounted_) GTEST_SKIP() << skip_reason_;
  const GainsStore store(dir_.string());
  store.save(numbered(1));
  const std::string before = read_file(store.path());
  ASSERT_EQ(fill(), ENOSPC);

  try {
    store.save(numbered(2));
    FAIL() << "save did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot write " + store.temp_path() + ": No space left on device");
  }
  EXPECT_EQ(read_file(store.path()), before);
  const auto loaded = store.load();
  ASSERT_TRUE(loaded.has_value());
  expect_same(*loaded, numbered(1));
  EXPECT_FALSE(fs::exists(store.temp_path()));
  EXPECT_TRUE(store.recover().empty());

  // Once there is room again, the same save goes through.
  fs::remove(dir_ / "filler");
  store.save(numbered(2));
  const GainsHistory h = store.load_history();
  ASSERT_TRUE(h.current.has_value());
  EXPECT_EQ(h.current->proposal_id, 2u);
  EXPECT_EQ(previous_ids(h), std::vector<std::uint32_t>{1});
}

TEST_F(GainsStoreFullDiskTest, AsyncSaveOnAFullDiskReportsTheError) {
  if (!mounted_) GTEST_SKIP() << skip_reason_;
  const GainsStore store(dir_.string());
  store.save(numbered(1));
  ASSERT_EQ(fill(), ENOSPC);
  AsyncGainsSaver saver(store);
  ASSERT_EQ(saver.submit(numbered(2)), 1u);
  const auto r = saver.wait(std::chrono::seconds(10));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->ticket, 1u);
  EXPECT_FALSE(r->ok);
  EXPECT_EQ(r->error, "cannot write " + store.temp_path() + ": No space left on device");
  EXPECT_FALSE(r->current.has_value());
  expect_same(*store.load(), numbered(1));
  EXPECT_FALSE(fs::exists(store.temp_path()));
}

// Results of `n` jobs, in the order the saver gives them.
std::vector<AsyncGainsSaver::Result> wait_for(AsyncGainsSaver& saver, int n) {
  std::vector<AsyncGainsSaver::Result> out;
  for (int i = 0; i < n; ++i) {
    auto r = saver.wait(std::chrono::seconds(10));
    if (!r) break;
    out.push_back(std::move(*r));
  }
  return out;
}

TEST_F(GainsStoreTest, AsyncResultsArriveInTicketOrder) {
  const GainsStore store(dir_.string());
  AsyncGainsSaver saver(store);
  EXPECT_FALSE(saver.poll().has_value());
  EXPECT_FALSE(saver.busy());
  EXPECT_EQ(saver.submit(numbered(1)), 1u);
  EXPECT_EQ(saver.submit(numbered(2)), 2u);
  EXPECT_EQ(saver.submit(numbered(3)), 3u);
  const auto results = wait_for(saver, 3);
  ASSERT_EQ(results.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(results[i].ticket, i + 1);
    EXPECT_TRUE(results[i].ok) << results[i].error;
    EXPECT_EQ(results[i].error, "");
    ASSERT_TRUE(results[i].current.has_value());
    expect_same(*results[i].current, numbered(static_cast<std::uint32_t>(i + 1)));
  }
  EXPECT_FALSE(saver.busy());
  EXPECT_FALSE(saver.poll().has_value());
  const GainsHistory h = store.load_history();
  ASSERT_TRUE(h.current.has_value());
  EXPECT_EQ(h.current->proposal_id, 3u);
  EXPECT_EQ(previous_ids(h), (std::vector<std::uint32_t>{2, 1}));
}

// A FIFO at the temporary name makes the save block in open() until a reader comes: a disk
// that hangs. submit() and poll() must still return, and the queue must stay bounded.
TEST_F(GainsStoreTest, AsyncSubmitDoesNotWaitForTheDisk) {
  const GainsStore store(dir_.string());
  ASSERT_EQ(::mkfifo(store.temp_path().c_str(), 0644), 0) << std::strerror(errno);
  AsyncGainsSaver saver(store);
  const auto start = std::chrono::steady_clock::now();
  for (std::uint64_t t = 1; t <= AsyncGainsSaver::kMaxPending; ++t) {
    EXPECT_EQ(saver.submit(numbered(static_cast<std::uint32_t>(t))), t);
  }
  EXPECT_EQ(saver.submit(numbered(99)), 0u);  // full: the caller refuses the approval
  EXPECT_EQ(saver.submit_revert(), 0u);
  EXPECT_FALSE(saver.poll().has_value());
  EXPECT_FALSE(saver.wait(std::chrono::milliseconds(20)).has_value());
  EXPECT_TRUE(saver.busy());
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));

  // The disk comes back: the first save hits the FIFO (fsync fails), the rest go through.
  const int reader = ::open(store.temp_path().c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(reader, 0) << std::strerror(errno);
  const auto results = wait_for(saver, static_cast<int>(AsyncGainsSaver::kMaxPending));
  ::close(reader);
  ASSERT_EQ(results.size(), AsyncGainsSaver::kMaxPending);
  EXPECT_EQ(results[0].ticket, 1u);
  EXPECT_FALSE(results[0].ok);
  EXPECT_EQ(results[0].error, "cannot fsync " + store.temp_path() + ": Invalid argument");
  for (std::size_t i = 1; i < results.size(); ++i) {
    EXPECT_EQ(results[i].ticket, i + 1);
    EXPECT_TRUE(results[i].ok) << results[i].error;
  }
  EXPECT_EQ(saver.submit(numbered(6)), 6u);
  ASSERT_TRUE(saver.wait(std::chrono::seconds(10)).has_value());
  const GainsHistory h = store.load_history();
  ASSERT_TRUE(h.current.has_value());
  EXPECT_EQ(h.current->proposal_id, 6u);
  EXPECT_EQ(previous_ids(h), (std::vector<std::uint32_t>{5, 4, 3, 2}));
}

TEST_F(GainsStoreTest, AsyncFailingSaveReportsTheError) {
  const GainsStore store(dir_.string());
  store.save(numbered(1));
  AsyncGainsSaver saver(store);
  // The directory is replaced by a file.
  fs::remove_all(dir_);
  write_file(dir_, "not a directory");
  ASSERT_EQ(saver.submit(numbered(2)), 1u);
  auto r = saver.wait(std::chrono::seconds(10));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->ticket, 1u);
  EXPECT_FALSE(r->ok);
  EXPECT_EQ(r->error, "cannot create " + store.temp_path() + ": Not a directory");

  fs::remove(dir_);
  fs::create_directories(dir_);
  ASSERT_EQ(saver.submit(numbered(3)), 2u);
  r = saver.wait(std::chrono::seconds(10));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->ticket, 2u);
  EXPECT_TRUE(r->ok) << r->error;
  expect_same(*store.load(), numbered(3));
}

TEST_F(GainsStoreTest, AsyncRevert) {
  const GainsStore store(dir_.string());
  store.save(numbered(1));
  store.save(numbered(2));
  AsyncGainsSaver saver(store);
  ASSERT_EQ(saver.submit_revert(), 1u);
  ASSERT_EQ(saver.submit_revert(), 2u);
  const auto results = wait_for(saver, 2);
  ASSERT_EQ(results.size(), 2u);
  EXPECT_TRUE(results[0].ok) << results[0].error;
  ASSERT_TRUE(results[0].current.has_value());
  expect_same(*results[0].current, numbered(1));
  EXPECT_FALSE(results[1].ok);
  EXPECT_EQ(results[1].error, "nothing to revert to: " + store.path() + " holds only proposal 1");
  expect_same(*store.load(), numbered(1));
}

TEST_F(GainsStoreTest, AsyncDestructorCompletesQueuedSaves) {
  const GainsStore store(dir_.string());
  // The first save blocks on a FIFO until a reader opens it, well after the destructor began.
  ASSERT_EQ(::mkfifo(store.temp_path().c_str(), 0644), 0) << std::strerror(errno);
  int reader = -1;
  std::thread unblock;
  {
    AsyncGainsSaver saver(store);
    for (std::uint32_t id = 1; id <= 5; ++id) ASSERT_EQ(saver.submit(numbered(id)), id);
    unblock = std::thread([&reader, path = store.temp_path()] {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      reader = ::open(path.c_str(), O_RDONLY | O_NONBLOCK);
    });
  }
  unblock.join();
  // Closed only now, so that the blocked save never writes into a FIFO without a reader.
  ASSERT_GE(reader, 0) << std::strerror(errno);
  ::close(reader);
  const GainsHistory h = store.load_history();
  ASSERT_TRUE(h.current.has_value());
  expect_same(*h.current, numbered(5));
  EXPECT_EQ(previous_ids(h), (std::vector<std::uint32_t>{4, 3, 2}));
  EXPECT_FALSE(fs::exists(store.temp_path()));
}

// Child of the kill test: saves proposal ids from `first` on, and reports "saved N\n" on
// `fd` after each save returns. Never returns.
[[noreturn]] void save_forever(const std::string& dir, std::uint32_t first, int fd) {
  try {
    const GainsStore store(dir);
    for (std::uint32_t id = first;; ++id) {
      store.save(numbered(id));
      const std::string line = "saved " + std::to_string(id) + "\n";
      if (::write(fd, line.data(), line.size()) < 0) ::_exit(2);
    }
  } catch (...) {
    ::_exit(1);
  }
}

// The last "saved N" line in `text`, or 0.
std::uint32_t last_saved(const std::string& text) {
  const std::size_t end = text.rfind('\n');
  if (end == std::string::npos) return 0;
  const std::size_t begin = text.rfind("saved ", end);
  return static_cast<std::uint32_t>(std::stoul(text.substr(begin + 6, end - begin - 6)));
}

TEST_F(GainsStoreTest, KillDuringSavesNeverLosesOrTearsTheFile) {
  const GainsStore store(dir_.string());
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<int> delay_us(0, 20000);
  constexpr int kTrials = 30;
  int in_flight_landed = 0;
  int leftovers = 0;
  std::uint32_t on_disk = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::close(fds[0]);
      save_forever(dir_.string(), on_disk + 1, fds[1]);
    }
    ::close(fds[1]);
    // Read while the child saves, so that it never waits on a full pipe. The clock starts at
    // its first save, so that a slow machine still gets kills in the middle of saves.
    std::string reported;
    char buf[4096];
    auto read_some = [&](int timeout_ms) {
      pollfd p{fds[0], POLLIN, 0};
      if (::poll(&p, 1, timeout_ms) <= 0) return;
      const ssize_t n = ::read(fds[0], buf, sizeof buf);
      if (n > 0) reported.append(buf, static_cast<std::size_t>(n));
    };
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (reported.find('\n') == std::string::npos && std::chrono::steady_clock::now() < give_up) {
      read_some(100);
    }
    const auto kill_at =
        std::chrono::steady_clock::now() + std::chrono::microseconds(delay_us(rng));
    while (std::chrono::steady_clock::now() < kill_at) read_some(0);
    ASSERT_EQ(::kill(child, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the child stopped by itself, status " << status;
    for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) {
      reported.append(buf, static_cast<std::size_t>(n));
    }
    ::close(fds[0]);

    const std::uint32_t saved = last_saved(reported);
    ASSERT_GT(saved, on_disk) << "trial " << trial << ": the child reported no save";
    std::string error;
    const GainsHistory h = store.load_history(&error);
    ASSERT_EQ(error, "") << "trial " << trial;
    ASSERT_TRUE(h.current.has_value()) << "trial " << trial;
    // Everything reported is on disk; at most the save in flight went further.
    EXPECT_GE(h.current->proposal_id, saved) << "trial " << trial;
    EXPECT_LE(h.current->proposal_id, saved + 1) << "trial " << trial;
    if (h.current->proposal_id > saved) ++in_flight_landed;
    // No approval in between was lost: the history counts down one by one.
    ASSERT_EQ(h.previous.size(), std::min<std::size_t>(h.current->proposal_id - 1, 10));
    for (std::size_t k = 0; k < h.previous.size(); ++k) {
      EXPECT_EQ(h.previous[k].proposal_id, h.current->proposal_id - 1 - k) << "trial " << trial;
    }
    expect_same(*h.current, numbered(h.current->proposal_id));
    on_disk = h.current->proposal_id;
    const std::vector<std::string> lines = store.recover();
    leftovers += static_cast<int>(lines.size());
    EXPECT_LE(lines.size(), 1u);
    EXPECT_FALSE(fs::exists(store.temp_path())) << "trial " << trial;
  }
  std::cout << "[          ] " << kTrials << " kills, " << in_flight_landed
            << " with the unreported save on disk, " << leftovers
            << " left a temporary file, last proposal " << on_disk << "\n";
}

}  // namespace
}  // namespace helmtune::agent
