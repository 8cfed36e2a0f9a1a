#include "helmtune/certs/openssl.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

#include "helmtune/certs/fleet.hpp"

extern char** environ;

namespace helmtune::certs {
namespace {

// Closes its descriptors on every path out.
struct Pipe {
  int fd[2] = {-1, -1};
  Pipe() {
    if (::pipe2(fd, O_CLOEXEC) != 0) throw CertsError(std::string("pipe: ") + std::strerror(errno));
  }
  ~Pipe() {
    close_read();
    close_write();
  }
  Pipe(const Pipe&) = delete;
  Pipe& operator=(const Pipe&) = delete;
  void close_read() {
    if (fd[0] >= 0) ::close(fd[0]);
    fd[0] = -1;
  }
  void close_write() {
    if (fd[1] >= 0) ::close(fd[1]);
    fd[1] = -1;
  }
};

struct FileActions {
  posix_spawn_file_actions_t actions;
  FileActions() { posix_spawn_file_actions_init(&actions); }
  ~FileActions() { posix_spawn_file_actions_destroy(&actions); }
  FileActions(const FileActions&) = delete;
  FileActions& operator=(const FileActions&) = delete;
};

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

ProcessResult run_process(const std::vector<std::string>& argv, const std::filesystem::path& cwd) {
  if (argv.empty()) throw std::logic_error("run_process: empty argv");
  Pipe out;
  Pipe err;
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);

  pid_t pid = -1;
  int spawn_error = 0;
  {
    FileActions fa;
    posix_spawn_file_actions_addopen(&fa.actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&fa.actions, out.fd[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&fa.actions, err.fd[1], STDERR_FILENO);
    if (!cwd.empty()) posix_spawn_file_actions_addchdir_np(&fa.actions, cwd.c_str());
    spawn_error = ::posix_spawnp(&pid, args[0], &fa.actions, nullptr, args.data(), environ);
  }
  out.close_write();
  err.close_write();
  if (spawn_error != 0) {
    throw CertsError("cannot run " + argv[0] + ": " + std::strerror(spawn_error) +
                     (spawn_error == ENOENT ? " (not found on PATH)" : ""));
  }

  ProcessResult result;
  std::array<pollfd, 2> fds{{{out.fd[0], POLLIN, 0}, {err.fd[0], POLLIN, 0}}};
  std::array<std::string*, 2> texts{&result.out, &result.err};
  int open = 2;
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
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

std::string Openssl::run(std::string_view step, const std::vector<std::string>& args,
                         const std::filesystem::path& cwd) const {
  std::vector<std::string> argv{program_};
  argv.insert(argv.end(), args.begin(), args.end());
  ProcessResult r;
  try {
    r = run_process(argv, cwd);
  } catch (const CertsError& e) {
    throw CertsError(std::string(step) + ": " + e.what() + " (install the Debian package openssl)");
  }
  if (r.status != 0) {
    const std::string what = args.empty() ? program_ : program_ + " " + args.front();
    const std::string how = r.status < 0 ? "was ended by a signal"
                                         : "failed with exit code " + std::to_string(r.status);
    const std::string err = trimmed(r.err);
    throw CertsError(std::string(step) + ": " + what + " " + how + (err.empty() ? "" : ": " + err));
  }
  return r.out;
}

void Openssl::check_available() const { run("checking openssl", {"version"}); }

}  // namespace helmtune::certs
