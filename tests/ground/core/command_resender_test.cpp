// The station's command-resend protocol: resend times, giving up, acks stopping the resends
// and reported once, and the bounded memory of acknowledged ids.
#include "helmtune/ground/command_resender.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace helmtune::ground {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Calls due() every 100 ms from t = 0 up to and including end_ms and returns the times at
// which `payload` came back. Millisecond ticks keep the multiples of 0.5 s exact.
std::vector<double> resend_times(CommandResender<std::string>& resender, const std::string& payload,
                                 int end_ms) {
  std::vector<double> times;
  for (int ms = 100; ms <= end_ms; ms += 100) {
    const double now_s = ms / 1000.0;
    for (const std::string& p : resender.due(now_s)) {
      if (p == payload) times.push_back(now_s);
    }
  }
  return times;
}

std::string error_of(const CommandResenderConfig& config) {
  try {
    check_config(config);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(CommandResender, DefaultsAreHalfASecondForFiveSecondsAndRemember256Acks) {
  const CommandResenderConfig config;
  EXPECT_EQ(config.resend_period_s, 0.5);
  EXPECT_EQ(config.resend_for_s, 5.0);
  EXPECT_EQ(config.remembered_acks, 256u);
}

TEST(CommandResender, ResendsEveryHalfSecondUpToFiveSecondsThenGivesUp) {
  CommandResender<std::string> resender;
  resender.on_sent(1, "mode heading-hold", 0.0);
  EXPECT_TRUE(resender.due(0.0).empty());  // just sent
  const std::vector<double> times = resend_times(resender, "mode heading-hold", 6000);
  const std::vector<double> expected{0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0};
  EXPECT_EQ(times, expected);
  EXPECT_FALSE(resender.outstanding(1));
  EXPECT_EQ(resender.outstanding_count(), 0u);
}

TEST(CommandResender, GivesUpOnceMoreThanFiveSecondsHavePassed) {
  CommandResender<std::string> resender;
  resender.on_sent(4, "abort", 10.0);
  EXPECT_EQ(resender.due(15.0), std::vector<std::string>{"abort"});  // 5 s: not more
  EXPECT_TRUE(resender.outstanding(4));
  EXPECT_TRUE(resender.due(15.25).empty());
  EXPECT_FALSE(resender.outstanding(4));
  EXPECT_TRUE(resender.due(15.5).empty());  // forgotten, not resent again
}

TEST(CommandResender, GivenUpCommandsAreReportedOnceAndAckedOnesNever) {
  CommandResender<std::string> resender;
  resender.on_sent(4, "heading", 10.0);
  resender.on_sent(5, "idle", 10.1);
  resender.on_sent(6, "abort", 10.2);
  EXPECT_TRUE(resender.on_ack(5));
  (void)resender.due(12.0);
  EXPECT_TRUE(resender.take_given_up().empty());
  (void)resender.due(15.3);  // 4 and 6 first sent more than 5 s ago
  EXPECT_EQ(resender.take_given_up(), (std::vector<std::uint64_t>{4, 6}));
  EXPECT_TRUE(resender.take_given_up().empty());  // taken
}

TEST(CommandResender, NextResendIsAPeriodAfterTheLateOne) {
  CommandResender<std::string> resender;
  resender.on_sent(1, "a", 0.0);
  EXPECT_TRUE(resender.due(0.4).empty());
  EXPECT_EQ(resender.due(0.75).size(), 1u);  // a late frame
  EXPECT_TRUE(resender.due(1.0).empty());
  EXPECT_TRUE(resender.due(1.2).empty());
  EXPECT_EQ(resender.due(1.25).size(), 1u);
}

TEST(CommandResender, ReturnsTheSamePayloadInCommandIdOrder) {
  CommandResender<std::string> resender;
  resender.on_sent(7, "seven", 0.0);
  resender.on_sent(3, "three", 0.1);
  EXPECT_EQ(resender.due(0.5), std::vector<std::string>{"seven"});  // 3 is not due yet
  const std::vector<std::string> both = resender.due(1.0);
  EXPECT_EQ(both, (std::vector<std::string>{"three", "seven"}));
}

TEST(CommandResender, SendingAnIdAgainReplacesItsPayloadAndTimes) {
  CommandResender<std::string> resender;
  resender.on_sent(1, "old", 0.0);
  resender.on_sent(1, "new", 0.25);
  EXPECT_EQ(resender.outstanding_count(), 1u);
  EXPECT_TRUE(resender.due(0.5).empty());
  EXPECT_EQ(resender.due(0.75), std::vector<std::string>{"new"});
  EXPECT_EQ(resender.due(5.25).size(), 1u);  // 5.0 s after the second send
  EXPECT_TRUE(resender.due(5.5).empty());
}

TEST(CommandResender, AnAckStopsTheResendsOfThatCommandOnly) {
  CommandResender<std::string> resender;
  resender.on_sent(1, "one", 0.0);
  resender.on_sent(2, "two", 0.0);
  EXPECT_TRUE(resender.on_ack(1));
  EXPECT_FALSE(resender.outstanding(1));
  EXPECT_TRUE(resender.outstanding(2));
  EXPECT_EQ(resender.due(0.5), std::vector<std::string>{"two"});
  EXPECT_EQ(resender.due(1.0), std::vector<std::string>{"two"});
}

TEST(CommandResender, AnAckAfterResendsStopsThem) {
  CommandResender<std::string> resender;
  resender.on_sent(1, "one", 0.0);
  EXPECT_EQ(resender.due(0.5).size(), 1u);
  EXPECT_EQ(resender.due(1.0).size(), 1u);
  EXPECT_TRUE(resender.on_ack(1));
  EXPECT_EQ(resend_times(resender, "one", 6000), std::vector<double>{});
}

TEST(CommandResender, ARepeatedAckIsReportedOnce) {
  CommandResender<std::string> resender;
  resender.on_sent(5, "start", 0.0);
  EXPECT_EQ(resender.due(0.5).size(), 1u);  // the first send's ack was lost, or is late
  EXPECT_TRUE(resender.on_ack(5));
  EXPECT_FALSE(resender.on_ack(5));  // the resend's ack
  EXPECT_FALSE(resender.on_ack(5));
  EXPECT_EQ(resender.outstanding_count(), 0u);
}

TEST(CommandResender, AcksOfUnknownIdsAreReportedOnceAndLeaveOthersOutstanding) {
  CommandResender<std::string> resender;
  resender.on_sent(1, "one", 0.0);
  EXPECT_TRUE(resender.on_ack(99));  // never sent, or given up already
  EXPECT_FALSE(resender.on_ack(99));
  EXPECT_TRUE(resender.outstanding(1));
  EXPECT_EQ(resender.due(0.5), std::vector<std::string>{"one"});
}

TEST(CommandResender, AnAckOfAGivenUpCommandIsStillReported) {
  CommandResender<std::string> resender;
  resender.on_sent(1, "one", 0.0);
  EXPECT_TRUE(resender.due(5.5).empty());
  EXPECT_FALSE(resender.outstanding(1));
  EXPECT_TRUE(resender.on_ack(1));
}

TEST(CommandResender, RemembersTheLast256AcknowledgedIds) {
  CommandResender<std::string> resender;
  for (std::uint64_t id = 1; id <= 256; ++id) EXPECT_TRUE(resender.on_ack(id)) << id;
  EXPECT_FALSE(resender.on_ack(1));   // 256 remembered: 1 is still among them
  EXPECT_TRUE(resender.on_ack(257));  // forgets 1
  EXPECT_FALSE(resender.on_ack(2));   // the oldest now
  EXPECT_FALSE(resender.on_ack(256));
  EXPECT_TRUE(resender.on_ack(1));  // forgotten: reported again, and forgets 2
  EXPECT_TRUE(resender.on_ack(2));
}

TEST(CommandResender, AConfiguredPeriodDurationAndMemory) {
  CommandResenderConfig config;
  config.resend_period_s = 1.0;
  config.resend_for_s = 2.5;
  config.remembered_acks = 2;
  CommandResender<std::string> resender(config);
  resender.on_sent(1, "one", 0.0);
  EXPECT_EQ(resend_times(resender, "one", 4000), (std::vector<double>{1.0, 2.0}));
  EXPECT_TRUE(resender.on_ack(10));
  EXPECT_TRUE(resender.on_ack(11));
  EXPECT_FALSE(resender.on_ack(10));
  EXPECT_TRUE(resender.on_ack(12));  // forgets 10
  EXPECT_TRUE(resender.on_ack(10));
}

TEST(CommandResender, NonFiniteTimesChangeNothing) {
  CommandResender<std::string> resender;
  resender.on_sent(1, "one", 0.0);
  EXPECT_TRUE(resender.due(kNaN).empty());
  EXPECT_TRUE(resender.due(std::numeric_limits<double>::infinity()).empty());
  EXPECT_TRUE(resender.outstanding(1));  // not given up either
  EXPECT_EQ(resender.due(0.5), std::vector<std::string>{"one"});
  resender.on_sent(2, "two", kNaN);  // sent once, never resent
  EXPECT_FALSE(resender.outstanding(2));
  EXPECT_EQ(resender.due(1.0), std::vector<std::string>{"one"});
}

TEST(CommandResender, BadConfigurationIsRefusedNamingTheField) {
  CommandResenderConfig config;
  EXPECT_EQ(error_of(config), "");
  config.resend_period_s = 0.0;
  EXPECT_EQ(error_of(config), "command resender: resend_period_s must be finite and > 0, got 0");
  config.resend_period_s = kNaN;
  EXPECT_EQ(error_of(config), "command resender: resend_period_s must be finite and > 0, got nan");
  config = {};
  config.resend_for_s = -1.0;
  EXPECT_EQ(error_of(config), "command resender: resend_for_s must be finite and >= 0, got -1");
  config = {};
  config.remembered_acks = 0;
  EXPECT_EQ(error_of(config), "command resender: remembered_acks must be >= 1, got 0");
  EXPECT_THROW(CommandResender<std::string>{config}, std::invalid_argument);
  EXPECT_THROW(AcknowledgedIds{0}, std::invalid_argument);
}

TEST(CommandResender, ZeroDurationSendsOnlyOnce) {
  CommandResenderConfig config;
  config.resend_for_s = 0.0;
  CommandResender<std::string> resender(config);
  resender.on_sent(1, "one", 0.0);
  EXPECT_TRUE(resender.due(0.0).empty());
  EXPECT_TRUE(resender.outstanding(1));
  EXPECT_TRUE(resender.due(0.5).empty());
  EXPECT_FALSE(resender.outstanding(1));
}

TEST(AcknowledgedIds, InsertReportsNewIdsAndKeepsTheCapacity) {
  AcknowledgedIds ids(3);
  EXPECT_TRUE(ids.insert(1));
  EXPECT_TRUE(ids.insert(2));
  EXPECT_FALSE(ids.insert(1));
  EXPECT_EQ(ids.size(), 2u);
  EXPECT_TRUE(ids.insert(3));
  EXPECT_TRUE(ids.insert(4));
  EXPECT_EQ(ids.size(), 3u);
  EXPECT_FALSE(ids.contains(1));
  EXPECT_TRUE(ids.contains(2));
  EXPECT_TRUE(ids.contains(4));
}

}  // namespace
}  // namespace helmtune::ground
