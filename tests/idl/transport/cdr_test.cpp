// CDR bytes of the messages, as recorded: the wire encoding and back.
#include <gtest/gtest.h>

#include "helmtune/transport/cdr.hpp"

namespace helmtune::transport {
namespace {

TEST(TransportCdr, TelemetryRoundTripsWithTheLittleEndianEncapsulation) {
  msg::Telemetry t;
  t.vehicle_id("charlie");
  t.stamp_ns(123456789);
  t.loop_time_s(12.5);
  t.mode(msg::MODE_SELF_OSCILLATION);
  t.heading_rad(1.25);
  t.relay_state(msg::RELAY_LOW);
  t.seq(42);
  const std::vector<std::uint8_t> bytes = to_cdr(t);
  ASSERT_GE(bytes.size(), 4u);
  // RTPS encapsulation CDR_LE: 0x00 0x01, options 0x00 0x00.
  EXPECT_EQ(bytes[0], 0x00);
  EXPECT_EQ(bytes[1], 0x01);
  msg::Telemetry back;
  ASSERT_TRUE(from_cdr(bytes.data(), bytes.size(), back));
  EXPECT_EQ(back, t);
}

TEST(TransportCdr, EveryTypeRoundTrips) {
  msg::Command c;
  c.vehicle_id("v");
  c.sender("ground-1");
  c.session(5);
  c.command_id(77);
  c.kind(msg::CMD_APPROVE_PROPOSAL);
  c.proposal_id(3);
  msg::Command c2;
  ASSERT_TRUE(from_cdr(to_cdr(c).data(), to_cdr(c).size(), c2));
  EXPECT_EQ(c2, c);

  msg::CommandAck a;
  a.vehicle_id("v");
  a.reason(std::string(400, 'x'));
  msg::CommandAck a2;
  const auto ab = to_cdr(a);
  ASSERT_TRUE(from_cdr(ab.data(), ab.size(), a2));
  EXPECT_EQ(a2.reason().size(), 400u);

  msg::GainsProposal p;
  p.proposal_id(9);
  p.gains().k_i(26.0);
  msg::GainsProposal p2;
  const auto pb = to_cdr(p);
  ASSERT_TRUE(from_cdr(pb.data(), pb.size(), p2));
  EXPECT_EQ(p2.proposal_id(), 9u);
  EXPECT_DOUBLE_EQ(p2.gains().k_i(), 26.0);

  msg::IdentificationStatus s;
  s.experiment_id(4);
  msg::ActiveGains g;
  g.source_proposal_id(2);
  msg::AgentStatus st;
  st.version("0.1.0");
  msg::IdentificationStatus s2;
  msg::ActiveGains g2;
  msg::AgentStatus st2;
  const auto sb = to_cdr(s), gb = to_cdr(g), stb = to_cdr(st);
  ASSERT_TRUE(from_cdr(sb.data(), sb.size(), s2));
  ASSERT_TRUE(from_cdr(gb.data(), gb.size(), g2));
  ASSERT_TRUE(from_cdr(stb.data(), stb.size(), st2));
  EXPECT_EQ(s2.experiment_id(), 4u);
  EXPECT_EQ(g2.source_proposal_id(), 2u);
  EXPECT_EQ(st2.version(), "0.1.0");

  msg::Heartbeat h;
  h.vehicle_id("v");
  h.sender("ctl-host-1");
  h.session(0xDEAD'BEEF'0000'0001ULL);
  h.stamp_ns(-1);
  msg::Heartbeat h2;
  const auto hb = to_cdr(h);
  ASSERT_TRUE(from_cdr(hb.data(), hb.size(), h2));
  EXPECT_EQ(h2, h);

  msg::AgentEvent e;
  e.vehicle_id("v");
  e.severity(msg::EVENT_ERROR);
  e.text("approved gains not saved");
  msg::AgentEvent e2;
  const auto eb = to_cdr(e);
  ASSERT_TRUE(from_cdr(eb.data(), eb.size(), e2));
  EXPECT_EQ(e2, e);
}

TEST(TransportCdr, TruncatedOrEmptyBytesAreRefusedNotACrash) {
  msg::Telemetry t;
  t.vehicle_id("charlie-with-a-longer-name");
  const std::vector<std::uint8_t> bytes = to_cdr(t);
  msg::Telemetry back;
  EXPECT_FALSE(from_cdr(nullptr, 0, back));
  EXPECT_FALSE(from_cdr(bytes.data(), 3, back));
  for (std::size_t cut = 4; cut < bytes.size(); cut += 3) {
    SCOPED_TRACE(cut);
    EXPECT_FALSE(from_cdr(bytes.data(), cut, back));
  }
}

}  // namespace
}  // namespace helmtune::transport
