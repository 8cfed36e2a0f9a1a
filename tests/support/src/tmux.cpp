#include "helmtune/test_support/tmux.hpp"

#include <chrono>
#include <cstdlib>
#include <thread>
#include <utility>

#include "helmtune/test_support/shell.hpp"

namespace helmtune::test_support {

namespace {
constexpr const char* kSession = "gs";
}

TmuxSession::TmuxSession(std::string socket) : socket_(std::move(socket)) {}

TmuxSession::~TmuxSession() { kill(); }

bool TmuxSession::available() { return have_program("tmux"); }

std::string TmuxSession::tmux() const { return "tmux -L " + quote(socket_) + " -f /dev/null"; }

bool TmuxSession::start(const std::string& command, int columns, int rows) {
  const std::string line = tmux() + " new-session -d -s " + kSession + " -x " +
                           std::to_string(columns) + " -y " + std::to_string(rows) + " " +
                           quote("env -u TMUX " + command) + " >/dev/null 2>&1";
  return std::system(line.c_str()) == 0;
}

namespace {
// A tmux server busy with another client can refuse a command: send again, a few times.
void send(const std::string& line) {
  for (int attempt = 0; attempt < 5 && run(line).status != 0; ++attempt) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}
}  // namespace

void TmuxSession::keys(const std::string& tmux_keys) {
  send(tmux() + " send-keys -t " + kSession + " " + tmux_keys + " >/dev/null 2>&1");
}

void TmuxSession::type(const std::string& text) {
  send(tmux() + " send-keys -t " + kSession + " -l " + quote(text) + " >/dev/null 2>&1");
}

std::string TmuxSession::screen() {
  last_screen_ = run(tmux() + " capture-pane -p -t " + kSession + " 2>/dev/null").out;
  return last_screen_;
}

std::optional<std::string> TmuxSession::wait_for(
    const std::function<bool(const std::string&)>& pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    std::string s = screen();
    if (pred(s)) return s;
    if (!give_up_text_.empty() && s.find(give_up_text_) != std::string::npos) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return std::nullopt;
}

std::optional<std::string> TmuxSession::wait_for_text(const std::string& text,
                                                      std::chrono::milliseconds timeout) {
  return wait_for([&](const std::string& s) { return s.find(text) != std::string::npos; }, timeout);
}

std::optional<std::string> TmuxSession::wait_for_all(const std::vector<std::string>& texts,
                                                     std::chrono::milliseconds timeout) {
  return wait_for(
      [&](const std::string& s) {
        for (const std::string& t : texts) {
          if (s.find(t) == std::string::npos) return false;
        }
        return true;
      },
      timeout);
}

void TmuxSession::kill() { run(tmux() + " kill-server >/dev/null 2>&1"); }

}  // namespace helmtune::test_support
