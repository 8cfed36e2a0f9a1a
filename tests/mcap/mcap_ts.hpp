// For tests that check files with the official MCAP TypeScript library (@mcap/core) through
// tests/mcap/ts/read_mcap.mjs: a shell runner and the one-time npm install.
#pragma once

#include <sys/stat.h>
#include <sys/wait.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <system_error>
#include <thread>
#include <utility>

namespace helmtune::mcap_ts {

namespace fs = std::filesystem;

// Runs a shell command; returns its exit status and stdout.
inline std::pair<int, std::string> run(const std::string& command) {
  std::string out;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return {-1, out};
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

inline std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Installs tests/mcap/ts/node_modules (npm ci) once; a lock directory under /tmp keeps
// parallel test runs from installing at the same time. Returns an error message, or "" when
// ready.
inline std::string ensure_mcap_core(const fs::path& ts_dir) {
  const fs::path marker = ts_dir / "node_modules" / "@mcap" / "core" / "package.json";
  if (fs::exists(marker)) return "";
  const fs::path lock =
      fs::temp_directory_path() /
      ("helmtune-mcap-npm-" + std::to_string(std::hash<std::string>{}(ts_dir.string())) + ".lock");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  while (::mkdir(lock.c_str(), 0755) != 0) {
    if (fs::exists(marker)) return "";
    std::error_code ec;
    const auto age = fs::file_time_type::clock::now() - fs::last_write_time(lock, ec);
    if (!ec && age > std::chrono::minutes(10)) fs::remove(lock, ec);  // left by a killed run
    if (std::chrono::steady_clock::now() > deadline)
      return "timed out waiting for " + lock.string();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  std::string error;
  if (!fs::exists(marker)) {
    const auto [status, out] =
        run("npm ci --prefix " + quote(ts_dir.string()) + " --no-audit --no-fund 2>&1");
    if (status != 0 || !fs::exists(marker)) {
      error = "npm ci --prefix " + ts_dir.string() + " failed (exit " + std::to_string(status) +
              "):\n" + out;
    }
  }
  std::error_code ec;
  fs::remove(lock, ec);
  return error;
}

}  // namespace helmtune::mcap_ts
