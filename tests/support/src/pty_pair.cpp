#include "helmtune/test_support/pty_pair.hpp"

#include <chrono>
#include <csignal>
#include <system_error>
#include <thread>

namespace helmtune::test_support {

namespace fs = std::filesystem;

PtyPair::PtyPair(const ScratchDir& dir, const std::string& name)
    : a_(dir.file(name + "-a")), b_(dir.file(name + "-b")), log_(dir.file(name + "-socat.log")) {}

bool PtyPair::start() {
  std::error_code ec;
  fs::remove(a_, ec);  // a killed socat leaves its links behind
  fs::remove(b_, ec);
  socat_ = ChildProcess({"socat", "-d", "-d", "pty,raw,echo=0,link=" + a_.string(),
                         "pty,raw,echo=0,link=" + b_.string()},
                        log_);
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5)) {
    if (fs::exists(a_) && fs::exists(b_)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// Like an unplugged USB adapter, whose device node goes: the links go with the ptys, so that
// nothing opens the pty that a parallel test is given under the same number meanwhile.
void PtyPair::kill() {
  socat_.stop(SIGKILL);
  std::error_code ec;
  fs::remove(a_, ec);
  fs::remove(b_, ec);
}

}  // namespace helmtune::test_support
