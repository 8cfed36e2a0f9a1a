#include "helmtune/test_support/mcap_core.hpp"

#include <sys/stat.h>

#include <chrono>
#include <functional>
#include <system_error>
#include <thread>

#include "helmtune/test_support/shell.hpp"

namespace helmtune::test_support {

namespace fs = std::filesystem;

std::string ensure_mcap_core(const fs::path& ts_dir) {
  // Every package of tests/idl/mcap/ts/package.json: an install older than one of them is redone.
  const fs::path modules = ts_dir / "node_modules";
  const auto installed = [&modules] {
    for (const char* package : {"@mcap/core", "@foxglove/wasm-zstd", "@foxglove/wasm-lz4"}) {
      if (!fs::exists(modules / package / "package.json")) return false;
    }
    return true;
  };
  if (installed()) return "";
  const fs::path lock =
      fs::temp_directory_path() /
      ("helmtune-mcap-npm-" + std::to_string(std::hash<std::string>{}(ts_dir.string())) + ".lock");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  while (::mkdir(lock.c_str(), 0755) != 0) {
    if (installed()) return "";
    std::error_code ec;
    const auto age = fs::file_time_type::clock::now() - fs::last_write_time(lock, ec);
    if (!ec && age > std::chrono::minutes(10)) fs::remove(lock, ec);  // left by a killed run
    if (std::chrono::steady_clock::now() > deadline) {
      return "timed out waiting for " + lock.string();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  std::string error;
  if (!installed()) {
    const RunResult npm =
        run("npm ci --prefix " + quote(ts_dir.string()) + " --no-audit --no-fund 2>&1");
    if (npm.status != 0 || !installed()) {
      error = "npm ci --prefix " + ts_dir.string() + " failed (exit " + std::to_string(npm.status) +
              "):\n" + npm.out;
    }
  }
  std::error_code ec;
  fs::remove(lock, ec);
  return error;
}

}  // namespace helmtune::test_support
