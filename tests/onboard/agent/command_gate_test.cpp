// The command gate: exactly-once execution per (sender, session, command_id), content
// conflicts, the age limit on the sender's own clock, commands in progress, bounded memory
// and ground contact.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "helmtune/agent/command_gate.hpp"

namespace helmtune::agent {
namespace {

using Admission = CommandGate::Admission;

// The sender's clock runs 1000 s ahead of the agent's, plus the transport delay.
constexpr double kSenderAheadS = 1000.0;

std::int64_t sender_ns(double agent_s) {
  return static_cast<std::int64_t>(std::llround((agent_s + kSenderAheadS) * 1e9));
}

CommandRequest command(std::uint64_t id, double sent_agent_s, const std::string& sender = "ground",
                       std::uint64_t session = 7) {
  CommandRequest c;
  c.sender = sender;
  c.session = session;
  c.command_id = id;
  c.stamp_ns = sender_ns(sent_agent_s);
  c.kind = CommandKind::kSetHeading;
  c.heading_rad = 1.0;
  return c;
}

CommandGateConfig limits(double max_age_s, std::size_t sessions = 64, std::size_t replies = 256) {
  CommandGateConfig c;
  c.max_age_s = max_age_s;
  c.max_sessions = sessions;
  c.max_replies_per_session = replies;
  return c;
}

// Admits and, if it is to be executed, completes with an acceptance.
CommandGate::Gate run(CommandGate& gate, const CommandRequest& c, double now_s) {
  CommandGate::Gate g = gate.admit(c, now_s);
  if (g.admission == Admission::kExecute) {
    gate.complete(c, reply_to(c, CommandResult::kAccepted), now_s);
  }
  return g;
}

TEST(CommandGate, ANewCommandIsExecutedOnce) {
  CommandGate gate;
  const CommandRequest c = command(1, 10.0);
  EXPECT_EQ(run(gate, c, 10.05).admission, Admission::kExecute);
  const CommandGate::Gate again = gate.admit(c, 10.6);
  EXPECT_EQ(again.admission, Admission::kRepeat);
  EXPECT_EQ(again.reply.result, CommandResult::kAccepted);
  EXPECT_EQ(again.reply.command_id, 1u);
  EXPECT_EQ(again.reply.session, 7u);
  EXPECT_EQ(gate.counters().received, 2u);
  EXPECT_EQ(gate.counters().duplicate, 1u);
}

TEST(CommandGate, ARepeatGetsTheFirstReplyHoweverManyCommandsPassed) {
  CommandGate gate;
  CommandRequest first = command(1, 0.0);
  ASSERT_EQ(gate.admit(first, 0.01).admission, Admission::kExecute);
  gate.complete(first, reply_to(first, CommandResult::kRejected, "value out of range"), 0.01);
  // 200 other commands of the same session and 1000 of other senders pass.
  for (std::uint64_t id = 2; id <= 201; ++id) {
    const double t = 0.01 * static_cast<double>(id);
    run(gate, command(id, t), t + 0.01);
  }
  for (int i = 0; i < 1000; ++i) run(gate, command(1, 2.0, "other" + std::to_string(i % 50)), 2.01);
  const CommandGate::Gate again = gate.admit(first, 4.9);
  ASSERT_EQ(again.admission, Admission::kRepeat);
  EXPECT_EQ(again.reply.result, CommandResult::kRejected);
  EXPECT_EQ(again.reply.reason, "value out of range");
  EXPECT_EQ(gate.counters().rejected, 1u);
}

TEST(CommandGate, TheSameIdWithDifferentContentIsRejected) {
  CommandGate gate;
  const CommandRequest c = command(5, 0.0);
  run(gate, c, 0.01);
  CommandRequest other = c;
  other.heading_rad = 2.0;
  const CommandGate::Gate g = gate.admit(other, 0.5);
  EXPECT_EQ(g.admission, Admission::kConflict);
  EXPECT_EQ(g.reply.result, CommandResult::kRejected);
  EXPECT_EQ(g.reply.reason, "command_id 5 reused with different content");
  other = c;
  other.kind = CommandKind::kIdle;
  EXPECT_EQ(gate.admit(other, 0.6).admission, Admission::kConflict);
  EXPECT_EQ(gate.counters().rejected, 2u);
  // The stamp is not content: a resend with another stamp is a repeat.
  other = c;
  other.stamp_ns += 1000;
  EXPECT_EQ(gate.admit(other, 0.7).admission, Admission::kRepeat);
}

TEST(CommandGate, SessionsAndSendersAreApart) {
  CommandGate gate;
  EXPECT_EQ(run(gate, command(1, 0.0, "a", 1), 0.01).admission, Admission::kExecute);
  EXPECT_EQ(run(gate, command(1, 0.0, "a", 2), 0.01).admission, Admission::kExecute);
  EXPECT_EQ(run(gate, command(1, 0.0, "b", 1), 0.01).admission, Admission::kExecute);
  EXPECT_EQ(gate.senders_tracked(), 3u);
}

TEST(CommandGate, ACommandOlderThanTheLimitOnTheSendersClockExpires) {
  CommandGate gate(limits(5.0));
  // Offset from a heartbeat with 20 ms of delay.
  gate.heartbeat("ground", 7, sender_ns(100.0), 100.02);
  // 4.9 s late: still within the limit.
  EXPECT_EQ(run(gate, command(1, 101.0), 105.9).admission, Admission::kExecute);
  // Sent 10 s before it arrives (held up by a link outage): expired, not executed.
  const CommandRequest late = command(2, 100.0, "ground");
  const CommandGate::Gate g = gate.admit(late, 110.02);
  ASSERT_EQ(g.admission, Admission::kExpired);
  EXPECT_EQ(g.reply.result, CommandResult::kExpired);
  EXPECT_NE(g.reply.reason.find("10 s old"), std::string::npos) << g.reply.reason;
  EXPECT_EQ(gate.counters().expired, 1u);
  // Its resend gets the same answer.
  EXPECT_EQ(gate.admit(late, 110.5).admission, Admission::kRepeat);
  EXPECT_EQ(gate.admit(late, 110.5).reply.result, CommandResult::kExpired);
}

TEST(CommandGate, TheOffsetIsTheMinimumDelaySeen) {
  CommandGate gate(limits(1.0));
  // First sample 0.8 s delayed, then one with 0.01 s: the offset drops to the smaller delay.
  EXPECT_EQ(run(gate, command(1, 0.0), 0.8).admission, Admission::kExecute);
  EXPECT_EQ(run(gate, command(2, 1.0), 1.01).admission, Admission::kExecute);
  // 1.5 s of delay is now 1.49 s of age.
  EXPECT_EQ(gate.admit(command(3, 2.0), 3.5).admission, Admission::kExpired);
  // 0.9 s of delay is 0.89 s of age.
  EXPECT_EQ(gate.admit(command(4, 3.0), 3.9).admission, Admission::kExecute);
}

TEST(CommandGate, ARepeatWhileInProgressGetsNoReplyAndIsNotExecuted) {
  CommandGate gate;
  CommandRequest approve = command(1, 0.0);
  approve.kind = CommandKind::kApprove;
  approve.proposal_id = 3;
  ASSERT_EQ(gate.admit(approve, 0.01).admission, Admission::kExecute);
  EXPECT_EQ(gate.admit(approve, 0.5).admission, Admission::kInProgress);
  gate.complete(approve, reply_to(approve, CommandResult::kAccepted), 0.9);
  EXPECT_EQ(gate.admit(approve, 1.0).admission, Admission::kRepeat);
}

TEST(CommandGate, ForgottenIdsOfASessionAreRefusedAsExpired) {
  CommandGate gate(limits(5.0, 64, 256));
  for (std::uint64_t id = 1; id <= 300; ++id) run(gate, command(id, 0.0), 0.01);
  // Ids 1..44 are forgotten: refused, never executed again.
  const CommandGate::Gate g = gate.admit(command(10, 0.0), 0.02);
  EXPECT_EQ(g.admission, Admission::kExpired);
  EXPECT_NE(g.reply.reason.find("highest 300"), std::string::npos) << g.reply.reason;
  EXPECT_EQ(gate.admit(command(45, 0.0), 0.02).admission, Admission::kRepeat);
  EXPECT_EQ(run(gate, command(301, 0.0), 0.02).admission, Admission::kExecute);
}

TEST(CommandGate, TheLeastRecentlyHeardSessionIsEvicted) {
  CommandGate gate(limits(5.0, 3));
  run(gate, command(1, 0.0, "a"), 0.0);
  run(gate, command(1, 1.0, "b"), 1.0);
  run(gate, command(1, 2.0, "c"), 2.0);
  gate.heartbeat("a", 7, sender_ns(3.0), 3.0);  // a is heard again: b is now the oldest
  run(gate, command(1, 4.0, "d"), 4.0);
  EXPECT_EQ(gate.senders_tracked(), 3u);
  EXPECT_EQ(gate.counters().evicted, 1u);
  EXPECT_EQ(gate.admit(command(1, 0.0, "a"), 5.0).admission, Admission::kRepeat);
  // b comes back: its old command is refused, not executed again.
  EXPECT_EQ(gate.admit(command(1, 1.0, "b"), 5.0).admission, Admission::kExpired);
  EXPECT_EQ(run(gate, command(2, 5.0, "b"), 5.0).admission, Admission::kExecute);
}

TEST(CommandGate, MemoryStaysBoundedWith120kSenders) {
  CommandGate gate(limits(5.0, 64));
  for (int i = 0; i < 120000; ++i) {
    const double t = 1e-4 * i;
    run(gate, command(1, t, "ctl-" + std::to_string(i), 1000 + i), t);
  }
  EXPECT_LE(gate.senders_tracked(), 64u);
  EXPECT_EQ(gate.counters().evicted, 120000u - 64u);
  EXPECT_EQ(gate.counters().received, 120000u);
}

TEST(CommandGate, GroundContactFromCommandsAndHeartbeats) {
  CommandGate gate;
  EXPECT_TRUE(std::isinf(gate.since_contact_s(0.0)));
  gate.heartbeat("ground", 7, sender_ns(1.0), 1.0);
  EXPECT_DOUBLE_EQ(gate.since_contact_s(3.5), 2.5);
  run(gate, command(1, 4.0, "ctl", 9), 4.0);
  EXPECT_DOUBLE_EQ(gate.since_contact_s(4.5), 0.5);
  EXPECT_EQ(gate.senders_heard_within(1.0, 4.5), 1u);
  EXPECT_EQ(gate.senders_heard_within(10.0, 4.5), 2u);
  EXPECT_EQ(gate.counters().heartbeats, 1u);
  gate.count_dropped(3);
  EXPECT_EQ(gate.counters().dropped, 3u);
}

TEST(CommandGate, BadConfigurationThrows) {
  EXPECT_THROW(CommandGate(limits(0.0)), std::invalid_argument);
  EXPECT_THROW(CommandGate(limits(NAN)), std::invalid_argument);
  EXPECT_THROW(CommandGate(limits(5.0, 0)), std::invalid_argument);
}

TEST(CommandContent, ComparesEveryParameterButNotTheStamp) {
  CommandRequest a = command(1, 0.0);
  CommandRequest b = a;
  b.stamp_ns += 5;
  b.command_id = 9;
  EXPECT_TRUE(same_content(a, b));
  EXPECT_EQ(content_digest(a), content_digest(b));
  b = a;
  b.time_limit_s = 10.0;
  EXPECT_FALSE(same_content(a, b));
  EXPECT_NE(content_digest(a), content_digest(b));
  b = a;
  b.estimator = EstimatorKind::kEulerBackward;
  EXPECT_FALSE(same_content(a, b));
  EXPECT_NE(content_digest(a), content_digest(b));
}

}  // namespace
}  // namespace helmtune::agent
