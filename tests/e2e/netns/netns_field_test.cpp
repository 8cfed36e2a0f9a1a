// The field link end to end, boat and shore in two network namespaces: telemetry loss seen
// at the shore against the loss injected each way; an approval round trip at 20 % loss and a
// 15 s cut during the next experiment (the agent's ground-link timeout aborts it; the shore
// sees the true state when the link returns); the ground station in the shore showing the
// link lost during a cut and back after. Label "netns".
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "helmtune/test_support/shell.hpp"
#include "helmtune/test_support/tmux.hpp"
#include "netns_fixture.hpp"

namespace helmtune::netns_test {
namespace {

using test_support::ProgramResult;
using test_support::quote;
using test_support::TmuxSession;

constexpr double kTelemetryRate_hz = 8.0;      // one sample per control step (config: 8 Hz)
constexpr double kLossWindow_s = 20.0;         // 160 samples per loss figure
constexpr double kGroundLinkTimeout_s = 10.0;  // safety.ground_link_timeout_s as shipped
constexpr double kCut_s = 15.0;

std::optional<std::uint64_t> seq_of(const std::string& line) {
  const std::optional<std::string> s = field(line, "seq");
  if (!s || s->empty()) return std::nullopt;
  return std::stoull(*s);
}

// The seq of every telemetry line in `text`.
std::vector<std::uint64_t> telemetry_seqs(const std::string& text) {
  std::vector<std::uint64_t> seqs;
  for (const std::string& line : lines_with(text, "telemetry ")) {
    if (const std::optional<std::uint64_t> s = seq_of(line)) seqs.push_back(*s);
  }
  return seqs;
}

// (1) 5 % and then 20 % of the packets dropped each way during heading hold: the share of
// the 8 Hz telemetry that the shore misses, from the gaps in seq, follows the injected loss.
TEST_F(NetnsLink, TelemetryLossAtTheShoreFollowsTheInjectedLoss) {
  ASSERT_TRUE(start_agent()) << agent_log();
  const ProgramResult heading = ctl({"heading", "90"}, 20.0);
  ASSERT_EQ(heading.status, 0) << heading.out << heading.err;
  start_watch();
  ASSERT_TRUE(wait_until([this] { return telemetry_lines() >= 8; }, 20.0)) << log("watch.log");

  struct Band {
    int percent;
    double low, high;  // [%] about 3 standard deviations of 160 samples either side
  };
  for (const Band band : {Band{5, 0.3, 12.0}, Band{20, 10.0, 32.0}}) {
    const std::vector<std::uint64_t> before = telemetry_seqs(log("watch.log"));
    ASSERT_FALSE(before.empty());
    link_->set_loss(band.percent);
    const std::uint64_t first = before.back();
    const Clock::time_point t0 = Clock::now();
    wait_until([&] { return since_s(t0) >= kLossWindow_s; }, kLossWindow_s + 1.0);
    const double window_s = since_s(t0);
    const std::vector<std::uint64_t> seqs = telemetry_seqs(log("watch.log"));
    const std::uint64_t last = seqs.back();
    ASSERT_GT(last, first + 100) << "telemetry stalled at " << band.percent << " % loss";
    const std::set<std::uint64_t> received(std::find(seqs.begin(), seqs.end(), first) + 1,
                                           seqs.end());
    const auto expected = static_cast<double>(last - first);
    const auto got = static_cast<double>(received.size());
    const double lost_pct = 100.0 * (1.0 - got / expected);
    const double rate_lost_pct = 100.0 * (1.0 - got / (kTelemetryRate_hz * window_s));
    figure("telemetry at " + std::to_string(band.percent) +
           " % loss each way: " + fixed(lost_pct, 1) + " % of " + std::to_string(last - first) +
           " samples missed at the shore (seq gaps; " + fixed(rate_lost_pct, 1) +
           " % against 8 Hz x " + fixed(window_s, 1) + " s)");
    EXPECT_GE(lost_pct, band.low) << band.percent << " % injected";
    EXPECT_LE(lost_pct, band.high) << band.percent << " % injected";
    // The samples that are lost are lost: seq counts the steps one by one.
    EXPECT_NEAR(expected, kTelemetryRate_hz * window_s, 0.1 * kTelemetryRate_hz * window_s);
  }
  link_->set_loss(0);
  const std::string last = last_line(log("watch.log"), "telemetry ");
  EXPECT_NE(last.find("mode=HEADING_HOLD"), std::string::npos) << last;
}

class NetnsExperiment : public NetnsLink {
 protected:
  // The shipped configuration, but an experiment ends on consistent measurements rather
  // than on narrow intervals, so that one asked for 50 half-periods runs through a cut.
  std::filesystem::path write_config() const {
    std::ifstream in(std::string(HELMTUNE_SOURCE_DIR) + "/config/charlie.json");
    nlohmann::json config = nlohmann::json::parse(in);
    config["experiment"]["end_rule"] = "consistency";
    const std::filesystem::path path = scratch_->file("agent.json");
    std::ofstream(path) << config.dump(2);
    return path;
  }

  // START_EXPERIMENT until accepted: the agent refuses one until the heading has settled.
  ProgramResult start_experiment(const std::vector<std::string>& options) const {
    std::vector<std::string> args{"experiment"};
    args.insert(args.end(), options.begin(), options.end());
    ProgramResult r;
    const Clock::time_point t0 = Clock::now();
    while (since_s(t0) < 90.0) {
      r = ctl(args, 30.0);
      if (r.status != 1) break;  // 1: rejected, the heading not yet settled
      std::this_thread::sleep_for(std::chrono::seconds(1));
    }
    return r;
  }

  std::string shore() const { return log("shore.log"); }
};

// (2) An experiment, its proposal and the approval at 20 % loss each way: the approval is
// answered ACCEPTED within 20 s and no command is refused as expired. (3) Then a 15 s cut
// during the next experiment: the agent aborts it once no ground station was heard for
// safety.ground_link_timeout_s (wall clock), and when the link returns the shore sees
// heading hold, the abort, the approved gains and the proposal.
TEST_F(NetnsExperiment, ApprovalUnderLossThenACutDuringTheNextExperiment) {
  constexpr double kSpeed = 10.0;
  ASSERT_TRUE(start_agent({std::to_string(static_cast<int>(kSpeed)), write_config(), {}}))
      << agent_log();
  const ProgramResult heading = ctl({"heading", "90"}, 20.0);
  ASSERT_EQ(heading.status, 0) << heading.out << heading.err;
  // A ground station on the shore: its heartbeats keep the agent's ground link.
  start_watcher("shore.log", "telemetry,identification,proposal,gains,acks,events", true);
  ASSERT_TRUE(wait_until([this] { return count_lines(shore(), "gains ") >= 1; }, 20.0));
  // The agent refuses an experiment until the heading is within half the safety band: wait
  // for the shore to see it settled rather than for a time.
  ASSERT_TRUE(wait_until(
      [this] {
        const std::optional<std::string> err = field(last_line(shore(), "telemetry "), "err");
        return err && std::fabs(std::stod(*err)) < 5.0;
      },
      60.0))
      << last_line(shore(), "telemetry ");

  link_->set_loss(20);
  const ProgramResult experiment = start_experiment({});
  ASSERT_EQ(experiment.status, 0) << experiment.out << experiment.err;
  const Clock::time_point started = Clock::now();
  std::string pending;
  ASSERT_TRUE(wait_until(
      [&] {
        const std::vector<std::string> p = lines_with(shore(), "proposal ", {"state=PENDING"});
        if (!p.empty()) pending = p.back();
        return !p.empty();
      },
      120.0))
      << "no proposal at the shore within 120 s of the experiment";
  const std::string id = field(pending, "id").value_or("");
  ASSERT_FALSE(id.empty()) << pending;
  figure("experiment at --speed 10 and 20 % loss each way: proposal " + id + " at the shore " +
         fixed(since_s(started), 1) + " s after the start was accepted");

  const ProgramResult approve = ctl({"approve", id}, 30.0);
  ASSERT_EQ(approve.status, 0) << approve.out << approve.err;
  EXPECT_EQ(approve.out.rfind("ACCEPTED APPROVE_PROPOSAL", 0), 0U) << approve.out;
  figure("approve " + id + " at 20 % loss each way: ACCEPTED " + fixed(approve.seconds, 2) +
         " s after helmtune-ctl started (a new participant: discovery included)");
  EXPECT_LT(approve.seconds, 20.0);
  ASSERT_TRUE(wait_until(
      [&] { return !lines_with(shore(), "gains ", {" source=" + id + " "}).empty(); }, 20.0))
      << "the approved gains did not reach the shore";

  // Nothing executed late: every ack the shore saw, for the station's and ctl's commands,
  // is ACCEPTED, and the agent counted no command as expired.
  // The ack is reliable, but at 20 % loss its repair to this watcher may come after the gains.
  EXPECT_TRUE(wait_until(
      [&] {
        return !lines_with(shore(), "ack ", {"kind=APPROVE_PROPOSAL", "result=ACCEPTED"}).empty();
      },
      15.0))
      << shore();
  // start_experiment() retries while the agent says the heading has not settled; those
  // REJECTED answers are the only ones allowed.
  const std::vector<std::string> acks = lines_with(shore(), "ack ");
  for (const std::string& a : acks) {
    if (a.find("let the heading settle first") != std::string::npos) continue;
    EXPECT_NE(a.find("result=ACCEPTED"), std::string::npos) << a;
  }
  const ProgramResult status = ctl({"status"}, 30.0);
  ASSERT_EQ(status.status, 0) << status.out << status.err;
  const std::string status_line = last_line(status.out, "status ");
  EXPECT_EQ(field(status_line, "expired"), "0") << status_line;
  // The agent's log, one line per answer: none expired, and the approval executed once
  // (resends are answered with the first reply, not executed again).
  const std::string agent = agent_log();
  EXPECT_EQ(agent.find(": expired"), std::string::npos) << agent;
  EXPECT_NE(agent.find("APPROVE_PROPOSAL from ctl-"), std::string::npos) << agent;
  std::size_t executed = 0;
  for (std::size_t at = agent.find("new gains active"); at != std::string::npos;
       at = agent.find("new gains active", at + 1)) {
    ++executed;
  }
  EXPECT_EQ(executed, 1U) << agent;
  figure("at 20 % loss each way: " + std::to_string(acks.size()) +
         " acks seen at the shore, none EXPIRED; the agent's count of expired commands " +
         field(status_line, "expired").value_or("?"));
  link_->set_loss(0);

  // The next experiment, long enough to outlast the cut (50 half-periods, an hour's limit).
  const ProgramResult next = start_experiment({"--half-periods", "50", "--time-limit", "3600"});
  ASSERT_EQ(next.status, 0) << next.out << next.err;
  ASSERT_TRUE(wait_until(
      [&] {
        return last_line(shore(), "telemetry ").find("mode=SELF_OSCILLATION") != std::string::npos;
      },
      10.0))
      << last_line(shore(), "telemetry ");

  const std::size_t agent_log_before = agent_log().size();
  link_->set_link_up(false);
  const Clock::time_point cut = Clock::now();
  const std::string last_before_cut = last_line(shore(), "telemetry ");
  std::optional<double> abort_s;
  wait_until(
      [&] {
        if (!abort_s &&
            agent_log().find("ground link lost", agent_log_before) != std::string::npos) {
          abort_s = since_s(cut);
        }
        return since_s(cut) >= kCut_s;
      },
      kCut_s + 1.0);
  const std::string during = agent_log().substr(agent_log_before);
  ASSERT_TRUE(abort_s.has_value())
      << "the agent did not notice the lost link within " << kCut_s << " s: " << during;
  EXPECT_NE(during.find("experiment aborted, holding the heading"), std::string::npos) << during;
  EXPECT_EQ(during.find("identified"), std::string::npos) << "the experiment ended by itself";
  const std::size_t lines_at_cut = count_lines(shore(), "telemetry ");

  link_->set_link_up(true);
  const Clock::time_point up = Clock::now();
  std::optional<double> telemetry_s, aborted_s, event_s;
  wait_until(
      [&] {
        const std::string text = shore();
        if (!telemetry_s && count_lines(text, "telemetry ") > lines_at_cut &&
            last_line(text, "telemetry ").find("mode=HEADING_HOLD") != std::string::npos) {
          telemetry_s = since_s(up);
        }
        if (!aborted_s && !lines_with(text, "identification ", {"phase=ABORTED"}).empty()) {
          aborted_s = since_s(up);
        }
        if (!event_s && !lines_with(text, "event ", {"ground link lost"}).empty()) {
          event_s = since_s(up);
        }
        return telemetry_s && aborted_s && event_s;
      },
      20.0);
  ASSERT_TRUE(telemetry_s) << "no heading-hold telemetry within 20 s of the link returning";
  ASSERT_TRUE(aborted_s) << "the abort did not reach the shore's watcher";
  ASSERT_TRUE(event_s) << "the link-lost event did not reach the shore's watcher";

  // When, on the agent's clock: its event against the last sample before the cut.
  const std::string event = lines_with(shore(), "event ", {"ground link lost"}).back();
  const double agent_s = std::stod(field(event, "t").value_or("nan")) -
                         std::stod(field(last_before_cut, "t").value_or("nan"));
  figure("15 s cut during an experiment at --speed 10: the agent aborted it " + fixed(*abort_s, 1) +
         " s (wall) after the cut, " + fixed(agent_s, 1) +
         " s of agent time after the last sample the shore had (ground link timeout " +
         fixed(kGroundLinkTimeout_s, 0) + " s, judged on the wall clock)");
  // The last heartbeat heard went at most 1 s before the cut.
  EXPECT_GT(*abort_s, kGroundLinkTimeout_s - 1.5);
  EXPECT_LT(*abort_s, kGroundLinkTimeout_s + 1.5);
  EXPECT_GT(agent_s / kSpeed, kGroundLinkTimeout_s - 2.0);
  EXPECT_LT(agent_s / kSpeed, kGroundLinkTimeout_s + 2.0);
  figure("after the 15 s cut, the shore's watcher had: heading-hold telemetry in " +
         fixed(*telemetry_s, 2) + " s, the experiment ABORTED in " + fixed(*aborted_s, 2) +
         " s, the link-lost event in " + fixed(*event_s, 2) + " s");
  EXPECT_LT(*telemetry_s, 5.0);
  EXPECT_LT(*aborted_s, 5.0);
  EXPECT_LT(*event_s, 5.0);

  // A new participant: status, the approved gains and the proposal, latched.
  std::optional<double> state_s;
  ProgramResult after;
  int attempts = 0;
  while (!state_s && since_s(up) < 30.0) {
    ++attempts;
    after = ctl({"status"}, 5.0);
    if (after.status == 0) state_s = since_s(up);
  }
  ASSERT_TRUE(state_s) << "no status within 30 s of the link returning: " << after.err;
  figure("after the 15 s cut, a new status (gains and proposal included) answered " +
         fixed(*state_s, 2) + " s after the link returned (" + std::to_string(attempts) +
         " attempt(s))");
  EXPECT_LT(*state_s, 10.0);
  EXPECT_NE(last_line(after.out, "gains ").find(" source=" + id + " "), std::string::npos)
      << after.out;
  const std::string proposal = last_line(after.out, "proposal vehicle=");  // not the table
  EXPECT_EQ(field(proposal, "id"), id) << after.out;
  EXPECT_EQ(field(proposal, "state"), "APPROVED") << after.out;
}

// (4) helmtune-ground in the shore namespace, in tmux: LINK OK, LINK LOST during a 15 s cut,
// LINK OK again soon after the link returns.
TEST_F(NetnsLink, GroundStationShowsTheLinkLostDuringACutAndOkAfter) {
  if (!TmuxSession::available()) GTEST_SKIP() << "tmux is not installed";
  ASSERT_TRUE(start_agent()) << agent_log();
  const ProgramResult heading = ctl({"heading", "90"}, 20.0);
  ASSERT_EQ(heading.status, 0) << heading.out << heading.err;

  TmuxSession tmux("helmtune-netns-" + std::to_string(::getpid()));
  tmux.give_up_on("GROUND EXITED");
  const std::string command =
      "ip netns exec " + quote(link_->shore()) + " " + quote(HELMTUNE_GROUND) + " --udp --peer " +
      link_->boat_address() + " --domain " + std::to_string(domain_) + " --no-bell 2>" +
      quote(scratch_->file("ground.err").string()) + "; echo GROUND EXITED $?; sleep 600";
  ASSERT_TRUE(tmux.start(command, 120, 40)) << "tmux new-session failed";
  const Clock::time_point started = Clock::now();
  ASSERT_TRUE(tmux.wait_for_all({"LINK OK", "charlie", "HEADING_HOLD"}, std::chrono::seconds(30)))
      << tmux.last_screen() << log("ground.err");
  figure("ground station in the shore: LINK OK " + fixed(since_s(started), 2) +
         " s after it started");

  link_->set_link_up(false);
  const Clock::time_point cut = Clock::now();
  ASSERT_TRUE(tmux.wait_for_text("LINK LOST", std::chrono::seconds(10))) << tmux.last_screen();
  const double lost_s = since_s(cut);
  wait_until([&] { return since_s(cut) >= kCut_s; }, kCut_s + 1.0);
  const std::string end_of_cut = tmux.screen();
  EXPECT_NE(end_of_cut.find("LINK LOST"), std::string::npos) << end_of_cut;
  EXPECT_EQ(end_of_cut.find("LINK OK"), std::string::npos) << end_of_cut;

  link_->set_link_up(true);
  const Clock::time_point up = Clock::now();
  ASSERT_TRUE(tmux.wait_for(
      [](const std::string& s) {
        return s.find("LINK OK") != std::string::npos && s.find("LINK LOST") == std::string::npos;
      },
      std::chrono::seconds(20)))
      << tmux.last_screen();
  const double ok_s = since_s(up);
  figure("ground station, 15 s cut: LINK LOST " + fixed(lost_s, 2) +
         " s after the cut (link timeout 3 s), LINK OK " + fixed(ok_s, 2) +
         " s after the link returned");
  EXPECT_GT(lost_s, 2.0);  // the station's --link-timeout, 3 s by default
  EXPECT_LT(lost_s, 6.0);
  EXPECT_LT(ok_s, 5.0);
  EXPECT_NE(tmux.screen().find("HEADING_HOLD"), std::string::npos) << tmux.last_screen();
}

}  // namespace
}  // namespace helmtune::netns_test
