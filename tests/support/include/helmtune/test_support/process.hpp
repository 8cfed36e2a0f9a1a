// Child processes started from argv without a shell: ChildProcess for a program that runs
// beside the test (an agent, a replayer), run_program for one that is waited for.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>
#include <vector>

namespace helmtune::test_support {

// A started program; stopped (SIGTERM, then SIGKILL after 5 s) when destroyed. argv[0] is
// the program, found on PATH when it has no slash. The child gets an empty signal mask and
// the default action for SIGTERM, SIGINT and SIGPIPE whatever the test process set.
// Exit results: the exit code, -1 if ended by a signal (or killed here), -2 if never started.
class ChildProcess {
 public:
  ChildProcess() = default;
  // Standard output and error appended to `log`.
  ChildProcess(const std::vector<std::string>& argv, const std::filesystem::path& log);
  // Standard output and error on `output_fd`; with -1, those of the test process.
  explicit ChildProcess(const std::vector<std::string>& argv, int output_fd = -1);
  ~ChildProcess();
  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess& operator=(ChildProcess&& other) noexcept;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool started() const { return started_; }
  pid_t pid() const { return pid_; }
  // Started and not yet exited (reaps it if it has).
  bool running();
  // Sends `sig` and waits up to `timeout`, then kills it with SIGKILL. An already exited
  // child gives the result it exited with.
  int stop(int sig = SIGTERM, std::chrono::milliseconds timeout = std::chrono::seconds(5));
  // Waits up to `timeout` for it to exit by itself, then kills it with SIGKILL (-1).
  int wait_exit(std::chrono::milliseconds timeout);
  // Sends `sig` without waiting; false if it is not running.
  bool send_signal(int sig);

 private:
  void spawn(const std::vector<std::string>& argv, int output_fd);
  bool reap(bool block);
  int kill_and_reap();

  pid_t pid_ = -1;
  bool started_ = false;
  bool reaped_ = false;
  int result_ = -2;
};

struct ProgramResult {
  int status = -1;  // exit code; -1 if it could not start or was ended by a signal
  std::string out;
  std::string err;  // a signal that ended it is named at the end
  double seconds = 0.0;
};

// Runs argv (argv[0] as for ChildProcess) with stdout and stderr captured apart, and waits.
ProgramResult run_program(const std::vector<std::string>& argv);

}  // namespace helmtune::test_support
