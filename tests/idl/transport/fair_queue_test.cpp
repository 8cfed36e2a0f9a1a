// The per-instance queue behind FairReader, without DDS: instances are served in turn, a
// flooding instance drops only its own samples, and the number of instances stays bounded.
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "helmtune/transport/reader.hpp"

namespace helmtune::transport {
namespace {

using Queue = detail::FairSampleQueue<std::string>;

detail::SampleMeta key(std::uint8_t id) {
  detail::SampleMeta meta;
  meta.instance[0] = id;
  return meta;
}

detail::SampleMeta gone(std::uint8_t id) {
  detail::SampleMeta meta = key(id);
  meta.valid = false;
  meta.writers_gone = true;
  return meta;
}

TEST(FairQueue, InstancesAreServedInTurn) {
  Queue q(16, 8);
  for (const char* s : {"a1", "a2", "a3"}) q.push(s, key(1));
  for (const char* s : {"b1", "b2"}) q.push(s, key(2));
  q.push("c1", key(3));
  EXPECT_EQ(q.pop_all(), (std::vector<std::string>{"a1", "b1", "c1", "a2", "b2", "a3"}));
  EXPECT_EQ(q.size(), 0u);
  EXPECT_FALSE(q.pop().has_value());
}

TEST(FairQueue, AFloodingInstanceDropsOnlyItsOwnOldestSamples) {
  Queue q(16, 8);
  q.push("op1", key(2));
  for (int i = 0; i < 5000; ++i) q.push("flood" + std::to_string(i), key(1));
  for (int i = 2; i <= 6; ++i) q.push("op" + std::to_string(i), key(2));
  EXPECT_EQ(q.received(), 5006u);
  EXPECT_EQ(q.dropped(), 5000u - 16u);
  EXPECT_EQ(q.size(), 22u);
  const std::vector<std::string> all = q.pop_all();
  ASSERT_EQ(all.size(), 22u);
  int operator_samples = 0;
  for (const std::string& s : all) operator_samples += s.rfind("op", 0) == 0 ? 1 : 0;
  EXPECT_EQ(operator_samples, 6);
  EXPECT_EQ(all[1], "flood4984");  // the newest 16 of the flood are kept
  const auto drops = q.drops();
  ASSERT_EQ(drops.size(), 1u);
  EXPECT_EQ(drops[0].dropped, 4984u);
  EXPECT_EQ(drops[0].newest, "flood4983");
}

TEST(FairQueue, OneSamplePerInstanceKeepsTheNewest) {
  Queue q(1, 8);  // heartbeats: only the newest matters
  for (const char* s : {"a1", "a2", "a3"}) q.push(s, key(1));
  q.push("b1", key(2));
  EXPECT_EQ(q.size(), 2u);
  EXPECT_EQ(q.dropped(), 2u);
  EXPECT_EQ(q.pop_all(), (std::vector<std::string>{"a3", "b1"}));
  EXPECT_FALSE(q.pop().has_value());
  q.push("a4", key(1));
  EXPECT_EQ(q.pop_all(), (std::vector<std::string>{"a4"}));
}

TEST(FairQueue, ANewInstanceReplacesTheLeastRecentlyHeardEmptyOne) {
  Queue q(4, 2);
  q.push("a", key(1));
  q.push("b", key(2));
  q.pop_all();
  q.push("b2", key(2));
  q.push("c", key(3));  // 1 is empty and heard longest ago: forgotten
  EXPECT_EQ(q.instances(), 2u);
  EXPECT_EQ(q.dropped(), 0u);
  q.push("d", key(4));  // 2 and 3 hold samples: refused, counted
  EXPECT_EQ(q.dropped(), 1u);
  EXPECT_EQ(q.pop_all(), (std::vector<std::string>{"b2", "c"}));
  q.push("d", key(4));
  EXPECT_EQ(q.instances(), 2u);
  EXPECT_EQ(q.pop_all(), (std::vector<std::string>{"d"}));
}

TEST(FairQueue, AnEmptyInstanceWhoseWritersAreGoneIsForgotten) {
  Queue q(4, 8);
  q.push("a", key(1));
  q.push("", gone(1));  // still holds a sample: kept
  EXPECT_EQ(q.instances(), 1u);
  EXPECT_EQ(q.pop_all(), (std::vector<std::string>{"a"}));
  q.push("", gone(1));
  EXPECT_EQ(q.instances(), 0u);
  EXPECT_EQ(q.received(), 1u);
}

TEST(FairQueue, MemoryStaysBoundedWithManyShortLivedInstances) {
  Queue q(16, 64);
  for (int i = 0; i < 120000; ++i) {
    detail::SampleMeta meta;
    meta.instance[0] = static_cast<std::uint8_t>(i);
    meta.instance[1] = static_cast<std::uint8_t>(i >> 8);
    meta.instance[2] = static_cast<std::uint8_t>(i >> 16);
    q.push("x", meta);
    if (i % 10 == 0) q.pop_all();
  }
  EXPECT_LE(q.instances(), 64u);
}

}  // namespace
}  // namespace helmtune::transport
