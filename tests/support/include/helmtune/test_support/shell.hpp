// Shell helpers for tests that drive programs through sh: quoting, running a command line
// and capturing its output and status, reading a whole file.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace helmtune::test_support {

// `s` as one sh word in single quotes; any character, quotes and newlines included, survives.
std::string quote(std::string_view s);

struct RunResult {
  int status = -1;  // exit code; -1 if it could not start or did not exit normally
  std::string out;  // standard output (stderr goes where the command line sends it)
};

// Runs `command` with sh -c and waits for it.
RunResult run(const std::string& command);

// True if sh finds `program` (command -v).
bool have_program(const std::string& program);

// The bytes of `path`; empty if it cannot be read.
std::string read_file(const std::filesystem::path& path);

}  // namespace helmtune::test_support
