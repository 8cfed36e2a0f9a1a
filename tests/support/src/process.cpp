#include "helmtune/test_support/process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <thread>
#include <utility>

extern char** environ;

namespace helmtune::test_support {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::chrono::milliseconds kPoll{20};

int result_of(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }

// Signal mask and dispositions for a child, whatever the test process has set.
class SpawnAttributes {
 public:
  SpawnAttributes() {
    posix_spawnattr_init(&attr_);
    sigset_t none;
    sigemptyset(&none);
    posix_spawnattr_setsigmask(&attr_, &none);
    sigset_t defaults;
    sigemptyset(&defaults);
    for (const int sig : {SIGTERM, SIGINT, SIGPIPE}) sigaddset(&defaults, sig);
    posix_spawnattr_setsigdefault(&attr_, &defaults);
    posix_spawnattr_setflags(&attr_, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  }
  ~SpawnAttributes() { posix_spawnattr_destroy(&attr_); }
  SpawnAttributes(const SpawnAttributes&) = delete;
  SpawnAttributes& operator=(const SpawnAttributes&) = delete;
  const posix_spawnattr_t* get() const { return &attr_; }

 private:
  posix_spawnattr_t attr_;
};

class FileActions {
 public:
  FileActions() { posix_spawn_file_actions_init(&actions_); }
  ~FileActions() { posix_spawn_file_actions_destroy(&actions_); }
  FileActions(const FileActions&) = delete;
  FileActions& operator=(const FileActions&) = delete;
  posix_spawn_file_actions_t* get() { return &actions_; }

 private:
  posix_spawn_file_actions_t actions_;
};

std::vector<char*> argv_of(std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  return argv;
}

// posix_spawnp; the pid, or -1.
pid_t spawn_with(const std::vector<std::string>& args, FileActions& actions) {
  if (args.empty()) return -1;
  std::vector<std::string> copy = args;
  std::vector<char*> argv = argv_of(copy);
  const SpawnAttributes attr;
  pid_t pid = -1;
  if (posix_spawnp(&pid, argv[0], actions.get(), attr.get(), argv.data(), environ) != 0) {
    return -1;
  }
  return pid;
}

}  // namespace

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::filesystem::path& log) {
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return;
  spawn(argv, fd);
  ::close(fd);
}

ChildProcess::ChildProcess(const std::vector<std::string>& argv, int output_fd) {
  spawn(argv, output_fd);
}

void ChildProcess::spawn(const std::vector<std::string>& argv, int output_fd) {
  FileActions actions;
  if (output_fd >= 0) {
    posix_spawn_file_actions_adddup2(actions.get(), output_fd, STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(actions.get(), output_fd, STDERR_FILENO);
  }
  pid_ = spawn_with(argv, actions);
  started_ = pid_ > 0;
}

ChildProcess::~ChildProcess() {
  if (started_ && !reaped_) stop();
}

ChildProcess::ChildProcess(ChildProcess&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)),
      started_(std::exchange(other.started_, false)),
      reaped_(std::exchange(other.reaped_, false)),
      result_(std::exchange(other.result_, -2)) {}

ChildProcess& ChildProcess::operator=(ChildProcess&& other) noexcept {
  if (this != &other) {
    if (started_ && !reaped_) stop();
    pid_ = std::exchange(other.pid_, -1);
    started_ = std::exchange(other.started_, false);
    reaped_ = std::exchange(other.reaped_, false);
    result_ = std::exchange(other.result_, -2);
  }
  return *this;
}

bool ChildProcess::reap(bool block) {
  if (reaped_) return true;
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, block ? 0 : WNOHANG);
  if (r == pid_) {
    result_ = result_of(status);
  } else if (r == -1 && errno == ECHILD) {
    result_ = -1;  // reaped elsewhere: the result is lost
  } else {
    return false;
  }
  reaped_ = true;
  return true;
}

int ChildProcess::kill_and_reap() {
  ::kill(pid_, SIGKILL);
  reap(true);
  return result_;
}

bool ChildProcess::running() { return started_ && !reap(false); }

bool ChildProcess::send_signal(int sig) { return running() && ::kill(pid_, sig) == 0; }

int ChildProcess::stop(int sig, std::chrono::milliseconds timeout) {
  if (!started_) return -2;
  if (reap(false)) return result_;
  ::kill(pid_, sig);
  return wait_exit(timeout);
}

int ChildProcess::wait_exit(std::chrono::milliseconds timeout) {
  if (!started_) return -2;
  const auto end = Clock::now() + timeout;
  while (!reap(false)) {
    if (Clock::now() >= end) return kill_and_reap();
    std::this_thread::sleep_for(kPoll);
  }
  return result_;
}

ProgramResult run_program(const std::vector<std::string>& argv) {
  ProgramResult result;
  int out[2];
  int err[2];
  if (::pipe2(out, O_CLOEXEC) != 0) return result;
  if (::pipe2(err, O_CLOEXEC) != 0) {
    ::close(out[0]);
    ::close(out[1]);
    return result;
  }
  const auto start = Clock::now();
  pid_t pid = -1;
  {
    FileActions actions;
    posix_spawn_file_actions_adddup2(actions.get(), out[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(actions.get(), err[1], STDERR_FILENO);
    pid = spawn_with(argv, actions);
  }
  ::close(out[1]);
  ::close(err[1]);
  // Both pipes at once, so that a child filling one while the other is read cannot block.
  std::array<pollfd, 2> fds{{{out[0], POLLIN, 0}, {err[0], POLLIN, 0}}};
  std::array<std::string*, 2> texts{&result.out, &result.err};
  int open = pid > 0 ? 2 : 0;
  while (open > 0) {
    if (::poll(fds.data(), fds.size(), -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (std::size_t i = 0; i < fds.size(); ++i) {
      if (fds[i].fd < 0 || fds[i].revents == 0) continue;
      char buffer[4096];
      const ssize_t n = ::read(fds[i].fd, buffer, sizeof buffer);
      if (n > 0) {
        texts[i]->append(buffer, static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        fds[i].fd = -1;
        --open;
      }
    }
  }
  ::close(out[0]);
  ::close(err[0]);
  if (pid <= 0) return result;
  int status = 0;
  if (::waitpid(pid, &status, 0) == pid) {
    if (WIFEXITED(status)) result.status = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) result.err += "killed by signal " + std::to_string(WTERMSIG(status));
  }
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace helmtune::test_support
