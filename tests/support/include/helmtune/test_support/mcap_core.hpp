// The official MCAP TypeScript library (@mcap/core) for tests that cross-check files with
// tests/idl/mcap/ts/read_mcap.mjs: its one-time npm install.
#pragma once

#include <filesystem>
#include <string>

namespace helmtune::test_support {

// Installs <ts_dir>/node_modules (npm ci) once; a lock directory under the temp directory
// keeps parallel test runs from installing at the same time. An error message, or "" when
// ready.
std::string ensure_mcap_core(const std::filesystem::path& ts_dir);

}  // namespace helmtune::test_support
