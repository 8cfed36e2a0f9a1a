// The openssl command, run from an argument vector (no shell), its output captured.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace helmtune::certs {

struct ProcessResult {
  int status = -1;  // exit code; -1 if ended by a signal
  std::string out;
  std::string err;
};

// Runs argv[0] (found on PATH without a slash) in `cwd` (empty: this process's) with stdin
// from /dev/null and waits. Throws CertsError if it cannot be started (a missing program is
// named).
ProcessResult run_process(const std::vector<std::string>& argv,
                          const std::filesystem::path& cwd = {});

class Openssl {
 public:
  explicit Openssl(std::string program = "openssl") : program_(std::move(program)) {}

  // `openssl args...`; its standard output. A failure throws CertsError naming `step`, the
  // openssl subcommand and quoting openssl's standard error.
  std::string run(std::string_view step, const std::vector<std::string>& args,
                  const std::filesystem::path& cwd = {}) const;

  // Throws CertsError unless the program runs (`openssl version`).
  void check_available() const;

  const std::string& program() const { return program_; }

 private:
  std::string program_;
};

}  // namespace helmtune::certs
