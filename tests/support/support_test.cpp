// helmtune_test_support: quoting survives sh, commands and programs give their status and
// output, child processes stop with their exit status (or are killed after the timeout),
// scratch directories go away, domain ids stay in their blocks, tmux sessions can be read.
#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "helmtune/test_support/dds_domain.hpp"
#include "helmtune/test_support/process.hpp"
#include "helmtune/test_support/scratch_dir.hpp"
#include "helmtune/test_support/shell.hpp"
#include "helmtune/test_support/tmux.hpp"

namespace helmtune::test_support {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

const std::vector<std::string> kAwkward = {"",
                                           "plain",
                                           "two words",
                                           "it's",
                                           "'",
                                           "''",
                                           "a'b'c",
                                           "\"double\"",
                                           "back\\slash",
                                           "$HOME",
                                           "`date`",
                                           "*",
                                           "-n",
                                           "line\nbreak\n",
                                           "tab\there",
                                           "semi; colon && x",
                                           "$(echo no)",
                                           "%s %d",
                                           "end'"};

TEST(Quote, RoundTripsThroughShPrintf) {
  for (const std::string& s : kAwkward) {
    const RunResult r = run("printf %s " + quote(s));
    EXPECT_EQ(r.status, 0) << s;
    EXPECT_EQ(r.out, s) << quote(s);
  }
}

TEST(Quote, RoundTripsThroughANestedShC) {
  for (const std::string& s : kAwkward) {
    const RunResult r = run("sh -c " + quote("printf %s " + quote(s)));
    EXPECT_EQ(r.out, s) << quote(s);
  }
}

TEST(Run, GivesTheExitStatusAndStandardOutput) {
  const RunResult r = run("echo hello; echo hidden >&2; exit 3");
  EXPECT_EQ(r.status, 3);
  EXPECT_EQ(r.out, "hello\n");
  EXPECT_EQ(run("true").status, 0);
  EXPECT_EQ(run("kill -9 $$").status, -1);
}

TEST(Run, FindsPrograms) {
  EXPECT_TRUE(have_program("sh"));
  EXPECT_FALSE(have_program("helmtune-no-such-program"));
  EXPECT_FALSE(have_program("sh; true"));
}

TEST(ReadFile, GivesEveryByteOrNothing) {
  const ScratchDir dir("helmtune-support-test");
  const std::string bytes("a\0b\r\nc", 6);
  std::ofstream(dir.file("f"), std::ios::binary) << bytes;
  EXPECT_EQ(read_file(dir.file("f")), bytes);
  EXPECT_EQ(read_file(dir.file("missing")), "");
}

// Waits until `file` holds `text`.
bool wait_for_file_text(const fs::path& file, const std::string& text,
                        std::chrono::milliseconds timeout = 10s) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    if (read_file(file).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

TEST(ChildProcess, StopWithSigtermGivesTheExitStatus) {
  const ScratchDir dir("helmtune-support-test");
  ChildProcess child({"sh", "-c",
                      "trap 'echo bye; exit 7' TERM; echo ready; "
                      "while :; do sleep 0.05; done"},
                     dir.file("child.log"));
  ASSERT_TRUE(child.started());
  ASSERT_TRUE(wait_for_file_text(dir.file("child.log"), "ready"));
  EXPECT_TRUE(child.running());
  const auto t = Clock::now();
  EXPECT_EQ(child.stop(SIGTERM, 10s), 7);
  EXPECT_LT(seconds_since(t), 5.0);
  EXPECT_FALSE(child.running());
  EXPECT_EQ(child.stop(), 7) << "a second stop gives the same result";
  EXPECT_EQ(read_file(dir.file("child.log")), "ready\nbye\n");
}

TEST(ChildProcess, OneThatIgnoresSigtermIsKilledAfterTheTimeout) {
  const ScratchDir dir("helmtune-support-test");
  ChildProcess child({"sh", "-c", "trap '' TERM; echo ready; while :; do sleep 0.05; done"},
                     dir.file("child.log"));
  ASSERT_TRUE(wait_for_file_text(dir.file("child.log"), "ready"));
  const auto t = Clock::now();
  EXPECT_EQ(child.stop(SIGTERM, 300ms), -1);
  EXPECT_GE(seconds_since(t), 0.3);
  EXPECT_FALSE(child.running());
}

TEST(ChildProcess, WaitExitGivesTheExitCodeOrKillsAfterTheTimeout) {
  ChildProcess quick({"sh", "-c", "exit 5"});
  EXPECT_EQ(quick.wait_exit(10s), 5);
  ChildProcess slow({"sleep", "30"});
  const auto t = Clock::now();
  EXPECT_EQ(slow.wait_exit(200ms), -1);
  EXPECT_GE(seconds_since(t), 0.2);
  EXPECT_LT(seconds_since(t), 10.0);
}

TEST(ChildProcess, WritesBothStreamsToTheGivenDescriptor) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  ChildProcess child({"sh", "-c", "echo out; echo err >&2"}, fds[1]);
  close(fds[1]);
  EXPECT_EQ(child.wait_exit(10s), 0);
  std::string text;
  char buffer[256];
  for (ssize_t n = 0; (n = read(fds[0], buffer, sizeof buffer)) > 0;) {
    text.append(buffer, static_cast<std::size_t>(n));
  }
  close(fds[0]);
  EXPECT_EQ(text, "out\nerr\n");
}

TEST(ChildProcess, TheDestructorStopsIt) {
  pid_t pid = -1;
  {
    ChildProcess child({"sleep", "30"});
    ASSERT_TRUE(child.running());
    pid = child.pid();
  }
  EXPECT_EQ(kill(pid, 0), -1) << "still there";
  EXPECT_EQ(errno, ESRCH);
}

TEST(ChildProcess, MovedItIsStoppedOnce) {
  ChildProcess a({"sleep", "30"});
  ChildProcess b = std::move(a);
  EXPECT_FALSE(a.started());  // moved from: empty
  EXPECT_TRUE(b.running());
  a = std::move(b);
  EXPECT_TRUE(a.running());
  EXPECT_EQ(a.stop(SIGTERM, 10s), -1);
}

TEST(ChildProcess, AProgramThatCannotStart) {
  ChildProcess child({"/nonexistent/helmtune-no-such-program"});
  EXPECT_FALSE(child.started());
  EXPECT_FALSE(child.running());
  EXPECT_EQ(child.stop(), -2);
  EXPECT_EQ(ChildProcess().wait_exit(1s), -2);
}

TEST(ChildProcess, SigtermReachesItWhenTheTestBlocksIt) {
  sigset_t term;
  sigemptyset(&term);
  sigaddset(&term, SIGTERM);
  ASSERT_EQ(pthread_sigmask(SIG_BLOCK, &term, nullptr), 0);
  ChildProcess child({"sleep", "30"});
  ASSERT_EQ(pthread_sigmask(SIG_UNBLOCK, &term, nullptr), 0);
  const auto t = Clock::now();
  EXPECT_EQ(child.stop(SIGTERM, 10s), -1);
  EXPECT_LT(seconds_since(t), 5.0) << "SIGTERM was blocked in the child";
}

TEST(RunProgram, GivesStatusBothStreamsAndTime) {
  const ProgramResult r = run_program({"sh", "-c", "echo out; echo err >&2; exit 4"});
  EXPECT_EQ(r.status, 4);
  EXPECT_EQ(r.out, "out\n");
  EXPECT_EQ(r.err, "err\n");
  EXPECT_GT(r.seconds, 0.0);
  const ProgramResult killed = run_program({"sh", "-c", "kill -9 $$"});
  EXPECT_EQ(killed.status, -1);
  EXPECT_EQ(killed.err, "killed by signal 9");
  EXPECT_EQ(run_program({"/nonexistent/helmtune-no-such-program"}).status, -1);
}

TEST(RunProgram, LargeOutputOnBothStreamsDoesNotBlock) {
  const ProgramResult r = run_program(
      {"sh", "-c", "head -c 300000 /dev/zero | tr '\\0' e >&2; head -c 300000 /dev/zero"});
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.err.size(), 300000u);
  EXPECT_EQ(r.out.size(), 300000u);
}

TEST(ScratchDir, IsNamedAfterPidAndTestAndRemoved) {
  fs::path path;
  {
    const ScratchDir dir("helmtune-support-test");
    path = dir.path();
    EXPECT_EQ(path.filename().string(), "helmtune-support-test-" + std::to_string(getpid()) +
                                            "-IsNamedAfterPidAndTestAndRemoved");
    EXPECT_TRUE(fs::is_directory(path));
    EXPECT_TRUE(fs::is_empty(path));
    fs::create_directories(dir.file("a") / "b");
    std::ofstream(dir.file("a") / "b" / "c") << "x";
  }
  EXPECT_FALSE(fs::exists(path));
}

TEST(ScratchDir, StartsEmptyWhateverWasLeft) {
  fs::path path;
  {
    const ScratchDir first("helmtune-support-test");
    path = first.path();
    std::ofstream(first.file("left")) << "x";
    const ScratchDir second("helmtune-support-test");
    EXPECT_EQ(second.path(), path);
    EXPECT_FALSE(fs::exists(second.file("left")));
  }
  EXPECT_FALSE(fs::exists(path));
}

// Each process holds its id: the same on every call, and locked for as long as the process
// runs, so another process cannot take it (util-linux flock -n fails on it).
TEST(TestDomain, StaysInTheBlockIsHeldPerProcessOrTakesTheEnvironment) {
  const int d = test_domain(kGroundE2eDomains);
  EXPECT_GE(d, 60);
  EXPECT_LE(d, 99);
  EXPECT_EQ(test_domain(kGroundE2eDomains), d);
  const int agent = test_domain(kAgentDomains);
  EXPECT_GE(agent, 140);
  EXPECT_LE(agent, 229);
  const std::string lock = "/tmp/helmtune-test-domain-" + std::to_string(agent) + ".lock";
  EXPECT_EQ(run("flock -n " + lock + " true").status, 1);
  ASSERT_EQ(setenv("HELMTUNE_CTL_TEST_DOMAIN_ID", "7", 1), 0);
  EXPECT_EQ(test_domain(kCtlDomains), 7);
  ASSERT_EQ(unsetenv("HELMTUNE_CTL_TEST_DOMAIN_ID"), 0);
  const int ctl = test_domain(kCtlDomains);
  EXPECT_GE(ctl, 1);
  EXPECT_LE(ctl, 19);
}

TEST(TmuxSession, StartsTypesAndReadsTheScreen) {
  if (!TmuxSession::available()) GTEST_SKIP() << "tmux is not installed";
  TmuxSession tmux("helmtune-support-test-" + std::to_string(getpid()));
  ASSERT_TRUE(tmux.start("echo size $(stty size); cat", 100, 30));
  EXPECT_TRUE(tmux.wait_for_text("size 30 100", 10s)) << tmux.last_screen();
  tmux.type("it's typed");
  tmux.keys("Enter");
  EXPECT_TRUE(tmux.wait_for_all({"it's typed", "size"}, 10s)) << tmux.last_screen();
  tmux.give_up_on("size");
  const auto t = Clock::now();
  EXPECT_FALSE(tmux.wait_for_text("never shown", 10s));
  EXPECT_LT(seconds_since(t), 5.0) << "the wait did not give up";
  tmux.kill();
  EXPECT_EQ(tmux.screen(), "");
}

}  // namespace
}  // namespace helmtune::test_support
