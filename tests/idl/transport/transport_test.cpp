// helmtune_transport: every topic type survives a round trip field for field, latched topics
// reach late joiners, keyed instances stay apart, and the same holds across processes.
//
// Each test process uses its own domain (HELMTUNE_TEST_DOMAIN_ID, else one of 20-59 by pid:
// the transport block of helmtune/test_support/dds_domain.hpp) and suffixes its topic names with
// its pid, so tests running in parallel never see each other's samples.
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "helmtune/test_support/dds_domain.hpp"
#include "helmtune/test_support/process.hpp"
#include "helmtune/transport/transport.hpp"

namespace helmtune::transport {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr seconds kMatchTimeout{10};
constexpr seconds kDataTimeout{10};

int test_domain() { return test_support::test_domain(test_support::kTransportDomains); }

std::string suffix() { return "/test" + std::to_string(getpid()); }

std::string test_topic(std::string_view name) { return std::string(name) + suffix(); }

NodeOptions node_options(std::string name, std::string profiles_file = {},
                         std::string profile = "helmtune_participant") {
  NodeOptions options;
  options.domain_id = test_domain();
  options.name = std::move(name);
  options.profiles_file = std::move(profiles_file);
  options.profile = std::move(profile);
  return options;
}

NodeOptions local_node(std::string name) { return node_options(std::move(name)); }

// Takes samples until `count` arrived or the timeout passed (from a Reader or a FairReader).
template <typename R>
auto collect(R& reader, std::size_t count, milliseconds timeout) {
  using T = typename decltype(reader.take_all())::value_type;
  std::vector<T> samples;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (samples.size() < count && std::chrono::steady_clock::now() < deadline) {
    reader.wait_for_data(milliseconds(20));
    for (auto& sample : reader.take_all()) samples.push_back(std::move(sample));
  }
  return samples;
}

// ---------------------------------------------------------------------------------------
// Distinctive samples (no field left at its default)

msg::GainsSet make_gains(double scale) {
  msg::GainsSet gains;
  gains.k_i(0.0123 * scale);
  gains.k_p(1.75 * scale);
  gains.k_d(-2.5e-3 * scale);
  gains.drag_comp(0.333 * scale);
  gains.yaw_rate_limit_rps(0.21 * scale);
  gains.bias_torque(-0.0625 * scale);
  return gains;
}

msg::Telemetry make_telemetry(const std::string& vehicle, std::uint32_t seq) {
  msg::Telemetry t;
  t.vehicle_id(vehicle);
  t.stamp_ns(1'700'000'000'000'000'000 + seq);
  t.loop_time_s(0.125 * seq);
  t.mode(msg::MODE_SELF_OSCILLATION);
  t.heading_rad(0.01 * seq - 3.0);
  t.reference_rad(1.5707963267948966);
  t.heading_error_rad(-0.7853981633974483);
  t.yaw_rate_rps(0.042);
  t.rudder_cmd_rad(-0.3490658503988659);
  t.rudder_max_rad(0.6108652381980153);
  t.relay_state(msg::RELAY_LOW);
  t.relay_input_rad(0.125);
  t.relay_output_rad(0.3490658503988659);
  t.relay_hysteresis_rad(0.0174532925199433);
  t.estimator(msg::ESTIMATOR_KALMAN);
  t.compass_age_s(0.0375);
  t.seq(seq);
  return t;
}

msg::IdentificationStatus make_identification() {
  msg::IdentificationStatus s;
  s.vehicle_id("alpha");
  s.stamp_ns(-42);
  s.experiment_id(9);
  s.phase(msg::PHASE_FAILED);
  s.half_periods_collected(7);
  s.half_periods_required(12);
  s.spread_amplitude(0.031);
  s.spread_period(0.052);
  s.spread_hysteresis(0.017);
  s.spread_threshold(0.05);
  s.amplitude_rad(0.2617993877991494);
  s.offset_rad(-0.0087);
  s.period_s(14.25);
  s.hysteresis_measured_rad(0.0193);
  s.time_high_s(7.5);
  s.time_low_s(6.75);
  s.bias_torque(-0.011);
  s.elapsed_s(181.125);
  s.time_limit_s(600.0);
  // Longer than the 255 characters fastddsgen assumes when sizing unbounded strings.
  s.reason("time limit reached: " + std::string(400, 'x'));
  return s;
}

msg::GainsProposal make_proposal(const std::string& vehicle, std::uint32_t id,
                                 msg::ProposalState state) {
  msg::GainsProposal p;
  p.vehicle_id(vehicle);
  p.proposal_id(id);
  p.experiment_id(id + 100);
  p.inertia(4.56);
  p.quadratic_drag(7.89);
  p.linear_drag(0.12);
  p.bias_torque(-0.034);
  p.omega_rps(0.4409);
  p.gains(make_gains(static_cast<double>(id)));
  p.design_frequency_rps(0.45);
  p.predicted_overshoot(0.0041);
  p.predicted_first_max_s(9.8);
  p.predicted_settling_s(17.3);
  p.state(state);
  p.stamp_ns(5'000'000'000LL * id);
  return p;
}

msg::ActiveGains make_active_gains(const std::string& vehicle, std::uint32_t source) {
  msg::ActiveGains a;
  a.vehicle_id(vehicle);
  a.gains(make_gains(3.0));
  a.source_proposal_id(source);
  a.since_ns(987'654'321'000);
  return a;
}

msg::Command make_command(std::uint64_t id, const std::string& sender = "ground-station/1") {
  msg::Command c;
  c.vehicle_id("alpha");
  c.sender(sender);
  c.session(0x8000'0000'0000'0003ULL);
  c.command_id(id);
  c.kind(msg::CMD_START_EXPERIMENT);
  c.heading_rad(2.0943951023931957);
  c.rudder_rad(-0.1);
  c.proposal_id(31);
  c.estimator(msg::ESTIMATOR_EULER_BACKWARD);
  c.relay_rudder_rad(0.35);
  c.hysteresis_rad(0.02);
  c.half_periods_required(10);
  c.spread_threshold(0.04);
  c.time_limit_s(900.0);
  c.safety_band_rad(0.7);
  c.stamp_ns(static_cast<std::int64_t>(id) * 1000 + 7);
  return c;
}

msg::CommandAck make_ack() {
  msg::CommandAck a;
  a.vehicle_id("bravo");
  a.sender("cli");
  a.session(0xFFFF'FFFF'FFFF'FFFFULL);
  a.command_id(0xFFFF'FFFF'0000'0001ULL);
  a.kind(msg::CMD_REJECT_PROPOSAL);
  a.result(msg::RESULT_EXPIRED);
  a.reason("no pending proposal 31");
  a.stamp_ns(123);
  return a;
}

msg::AgentStatus make_status(std::uint64_t overruns) {
  msg::AgentStatus s;
  s.vehicle_id("alpha");
  s.stamp_ns(77'000'000'000 + static_cast<std::int64_t>(overruns));
  s.version("0.1.0-test");
  s.uptime_s(3600.5);
  s.loop_period_mean_s(0.125);
  s.loop_period_jitter_s(0.00031);
  s.loop_period_max_s(0.1312);
  s.overruns(overruns);
  s.cpu_per_step_mean_s(0.00042);
  s.cpu_per_step_max_s(0.0019);
  s.compass_healthy(true);
  s.compass_age_s(0.061);
  s.simulated(true);
  s.speed_factor(20.0);
  s.ground_stations_seen(2);
  s.last_ground_contact_s(1.5);
  s.commands_received(100);
  s.commands_rejected(7);
  s.commands_expired(3);
  s.commands_duplicate(11);
  s.commands_dropped(4984);
  s.heartbeats_received(1234);
  s.senders_tracked(5);
  s.senders_evicted(6);
  s.warning("shared-memory leftovers of a crashed agent cleaned at start");
  return s;
}

msg::Heartbeat make_heartbeat(const std::string& sender) {
  msg::Heartbeat h;
  h.vehicle_id("alpha");
  h.sender(sender);
  h.session(99);
  h.stamp_ns(-5);
  return h;
}

msg::AgentEvent make_event() {
  msg::AgentEvent e;
  e.vehicle_id("alpha");
  e.stamp_ns(42);
  e.loop_time_s(12.5);
  e.severity(msg::EVENT_WARNING);
  e.source("link");
  e.text("no ground station heard for 10 s: heading hold");
  return e;
}

// ---------------------------------------------------------------------------------------
// Field-by-field comparisons (operator== alone would not say which field differs)

void expect_gains_eq(const msg::GainsSet& a, const msg::GainsSet& b) {
  EXPECT_EQ(a.k_i(), b.k_i());
  EXPECT_EQ(a.k_p(), b.k_p());
  EXPECT_EQ(a.k_d(), b.k_d());
  EXPECT_EQ(a.drag_comp(), b.drag_comp());
  EXPECT_EQ(a.yaw_rate_limit_rps(), b.yaw_rate_limit_rps());
  EXPECT_EQ(a.bias_torque(), b.bias_torque());
}

void expect_fields_eq(const msg::Telemetry& a, const msg::Telemetry& b) {
  EXPECT_EQ(a.vehicle_id(), b.vehicle_id());
  EXPECT_EQ(a.stamp_ns(), b.stamp_ns());
  EXPECT_EQ(a.loop_time_s(), b.loop_time_s());
  EXPECT_EQ(a.mode(), b.mode());
  EXPECT_EQ(a.heading_rad(), b.heading_rad());
  EXPECT_EQ(a.reference_rad(), b.reference_rad());
  EXPECT_EQ(a.heading_error_rad(), b.heading_error_rad());
  EXPECT_EQ(a.yaw_rate_rps(), b.yaw_rate_rps());
  EXPECT_EQ(a.rudder_cmd_rad(), b.rudder_cmd_rad());
  EXPECT_EQ(a.rudder_max_rad(), b.rudder_max_rad());
  EXPECT_EQ(a.relay_state(), b.relay_state());
  EXPECT_EQ(a.relay_input_rad(), b.relay_input_rad());
  EXPECT_EQ(a.relay_output_rad(), b.relay_output_rad());
  EXPECT_EQ(a.relay_hysteresis_rad(), b.relay_hysteresis_rad());
  EXPECT_EQ(a.estimator(), b.estimator());
  EXPECT_EQ(a.compass_age_s(), b.compass_age_s());
  EXPECT_EQ(a.seq(), b.seq());
  EXPECT_TRUE(a == b);
}

void expect_fields_eq(const msg::IdentificationStatus& a, const msg::IdentificationStatus& b) {
  EXPECT_EQ(a.vehicle_id(), b.vehicle_id());
  EXPECT_EQ(a.stamp_ns(), b.stamp_ns());
  EXPECT_EQ(a.experiment_id(), b.experiment_id());
  EXPECT_EQ(a.phase(), b.phase());
  EXPECT_EQ(a.half_periods_collected(), b.half_periods_collected());
  EXPECT_EQ(a.half_periods_required(), b.half_periods_required());
  EXPECT_EQ(a.spread_amplitude(), b.spread_amplitude());
  EXPECT_EQ(a.spread_period(), b.spread_period());
  EXPECT_EQ(a.spread_hysteresis(), b.spread_hysteresis());
  EXPECT_EQ(a.spread_threshold(), b.spread_threshold());
  EXPECT_EQ(a.amplitude_rad(), b.amplitude_rad());
  EXPECT_EQ(a.offset_rad(), b.offset_rad());
  EXPECT_EQ(a.period_s(), b.period_s());
  EXPECT_EQ(a.hysteresis_measured_rad(), b.hysteresis_measured_rad());
  EXPECT_EQ(a.time_high_s(), b.time_high_s());
  EXPECT_EQ(a.time_low_s(), b.time_low_s());
  EXPECT_EQ(a.bias_torque(), b.bias_torque());
  EXPECT_EQ(a.elapsed_s(), b.elapsed_s());
  EXPECT_EQ(a.time_limit_s(), b.time_limit_s());
  EXPECT_EQ(a.reason(), b.reason());
  EXPECT_TRUE(a == b);
}

void expect_fields_eq(const msg::GainsProposal& a, const msg::GainsProposal& b) {
  EXPECT_EQ(a.vehicle_id(), b.vehicle_id());
  EXPECT_EQ(a.proposal_id(), b.proposal_id());
  EXPECT_EQ(a.experiment_id(), b.experiment_id());
  EXPECT_EQ(a.inertia(), b.inertia());
  EXPECT_EQ(a.quadratic_drag(), b.quadratic_drag());
  EXPECT_EQ(a.linear_drag(), b.linear_drag());
  EXPECT_EQ(a.bias_torque(), b.bias_torque());
  EXPECT_EQ(a.omega_rps(), b.omega_rps());
  expect_gains_eq(a.gains(), b.gains());
  EXPECT_EQ(a.design_frequency_rps(), b.design_frequency_rps());
  EXPECT_EQ(a.predicted_overshoot(), b.predicted_overshoot());
  EXPECT_EQ(a.predicted_first_max_s(), b.predicted_first_max_s());
  EXPECT_EQ(a.predicted_settling_s(), b.predicted_settling_s());
  EXPECT_EQ(a.state(), b.state());
  EXPECT_EQ(a.stamp_ns(), b.stamp_ns());
  EXPECT_TRUE(a == b);
}

void expect_fields_eq(const msg::ActiveGains& a, const msg::ActiveGains& b) {
  EXPECT_EQ(a.vehicle_id(), b.vehicle_id());
  expect_gains_eq(a.gains(), b.gains());
  EXPECT_EQ(a.source_proposal_id(), b.source_proposal_id());
  EXPECT_EQ(a.since_ns(), b.since_ns());
  EXPECT_TRUE(a == b);
}

void expect_fields_eq(const msg::Command& a, const msg::Command& b) {
  EXPECT_EQ(a.vehicle_id(), b.vehicle_id());
  EXPECT_EQ(a.sender(), b.sender());
  EXPECT_EQ(a.session(), b.session());
  EXPECT_EQ(a.command_id(), b.command_id());
  EXPECT_EQ(a.kind(), b.kind());
  EXPECT_EQ(a.heading_rad(), b.heading_rad());
  EXPECT_EQ(a.rudder_rad(), b.rudder_rad());
  EXPECT_EQ(a.proposal_id(), b.proposal_id());
  EXPECT_EQ(a.estimator(), b.estimator());
  EXPECT_EQ(a.relay_rudder_rad(), b.relay_rudder_rad());
  EXPECT_EQ(a.hysteresis_rad(), b.hysteresis_rad());
  EXPECT_EQ(a.half_periods_required(), b.half_periods_required());
  EXPECT_EQ(a.spread_threshold(), b.spread_threshold());
  EXPECT_EQ(a.time_limit_s(), b.time_limit_s());
  EXPECT_EQ(a.safety_band_rad(), b.safety_band_rad());
  EXPECT_EQ(a.stamp_ns(), b.stamp_ns());
  EXPECT_TRUE(a == b);
}

void expect_fields_eq(const msg::CommandAck& a, const msg::CommandAck& b) {
  EXPECT_EQ(a.vehicle_id(), b.vehicle_id());
  EXPECT_EQ(a.sender(), b.sender());
  EXPECT_EQ(a.session(), b.session());
  EXPECT_EQ(a.command_id(), b.command_id());
  EXPECT_EQ(a.kind(), b.kind());
  EXPECT_EQ(a.result(), b.result());
  EXPECT_EQ(a.reason(), b.reason());
  EXPECT_EQ(a.stamp_ns(), b.stamp_ns());
  EXPECT_TRUE(a == b);
}

void expect_fields_eq(const msg::AgentStatus& a, const msg::AgentStatus& b) {
  EXPECT_EQ(a.vehicle_id(), b.vehicle_id());
  EXPECT_EQ(a.stamp_ns(), b.stamp_ns());
  EXPECT_EQ(a.version(), b.version());
  EXPECT_EQ(a.uptime_s(), b.uptime_s());
  EXPECT_EQ(a.loop_period_mean_s(), b.loop_period_mean_s());
  EXPECT_EQ(a.loop_period_jitter_s(), b.loop_period_jitter_s());
  EXPECT_EQ(a.loop_period_max_s(), b.loop_period_max_s());
  EXPECT_EQ(a.overruns(), b.overruns());
  EXPECT_EQ(a.cpu_per_step_mean_s(), b.cpu_per_step_mean_s());
  EXPECT_EQ(a.cpu_per_step_max_s(), b.cpu_per_step_max_s());
  EXPECT_EQ(a.compass_healthy(), b.compass_healthy());
  EXPECT_EQ(a.compass_age_s(), b.compass_age_s());
  EXPECT_EQ(a.simulated(), b.simulated());
  EXPECT_EQ(a.speed_factor(), b.speed_factor());
  EXPECT_EQ(a.ground_stations_seen(), b.ground_stations_seen());
  EXPECT_EQ(a.last_ground_contact_s(), b.last_ground_contact_s());
  EXPECT_EQ(a.commands_received(), b.commands_received());
  EXPECT_EQ(a.commands_rejected(), b.commands_rejected());
  EXPECT_EQ(a.commands_expired(), b.commands_expired());
  EXPECT_EQ(a.commands_duplicate(), b.commands_duplicate());
  EXPECT_EQ(a.commands_dropped(), b.commands_dropped());
  EXPECT_EQ(a.heartbeats_received(), b.heartbeats_received());
  EXPECT_EQ(a.senders_tracked(), b.senders_tracked());
  EXPECT_EQ(a.senders_evicted(), b.senders_evicted());
  EXPECT_EQ(a.warning(), b.warning());
  EXPECT_TRUE(a == b);
}

void expect_fields_eq(const msg::AgentEvent& a, const msg::AgentEvent& b) {
  EXPECT_EQ(a.vehicle_id(), b.vehicle_id());
  EXPECT_EQ(a.stamp_ns(), b.stamp_ns());
  EXPECT_EQ(a.loop_time_s(), b.loop_time_s());
  EXPECT_EQ(a.severity(), b.severity());
  EXPECT_EQ(a.source(), b.source());
  EXPECT_EQ(a.text(), b.text());
  EXPECT_TRUE(a == b);
}

// ---------------------------------------------------------------------------------------
// Presets and names

TEST(TransportQos, PresetsMatchTheDocumentedTable) {
  constexpr QosProfile telemetry = qos_profile(Qos::Telemetry);
  EXPECT_FALSE(telemetry.reliable);
  EXPECT_FALSE(telemetry.transient_local);
  EXPECT_EQ(telemetry.depth, 4);

  constexpr QosProfile identification = qos_profile(Qos::Identification);
  EXPECT_TRUE(identification.reliable);
  EXPECT_FALSE(identification.transient_local);
  EXPECT_EQ(identification.depth, 10);

  constexpr QosProfile latched = qos_profile(Qos::Latched);
  EXPECT_TRUE(latched.reliable);
  EXPECT_TRUE(latched.transient_local);
  EXPECT_EQ(latched.depth, 1);

  constexpr QosProfile command = qos_profile(Qos::Command);
  EXPECT_TRUE(command.reliable);
  EXPECT_FALSE(command.transient_local);
  EXPECT_EQ(command.depth, 32);

  EXPECT_TRUE(command.per_sender);

  constexpr QosProfile status = qos_profile(Qos::Status);
  EXPECT_FALSE(status.reliable);
  EXPECT_FALSE(status.transient_local);
  EXPECT_EQ(status.depth, 1);

  constexpr QosProfile heartbeat = qos_profile(Qos::Heartbeat);
  EXPECT_FALSE(heartbeat.reliable);
  EXPECT_FALSE(heartbeat.transient_local);
  EXPECT_EQ(heartbeat.depth, 1);
  EXPECT_TRUE(heartbeat.per_sender);

  constexpr QosProfile event = qos_profile(Qos::Event);
  EXPECT_TRUE(event.reliable);
  EXPECT_FALSE(event.transient_local);
  EXPECT_EQ(event.depth, 32);
  EXPECT_FALSE(event.per_sender);

  EXPECT_EQ(to_string(Qos::Latched), "Latched");
}

TEST(TransportTopics, EachTypeHasItsTopicAndPreset) {
  EXPECT_EQ(MessageTraits<msg::Telemetry>::kTopic, "helmtune/telemetry");
  EXPECT_EQ(MessageTraits<msg::IdentificationStatus>::kTopic, "helmtune/identification");
  EXPECT_EQ(MessageTraits<msg::GainsProposal>::kTopic, "helmtune/proposal");
  EXPECT_EQ(MessageTraits<msg::ActiveGains>::kTopic, "helmtune/active_gains");
  EXPECT_EQ(MessageTraits<msg::Command>::kTopic, "helmtune/command");
  EXPECT_EQ(MessageTraits<msg::CommandAck>::kTopic, "helmtune/command_ack");
  EXPECT_EQ(MessageTraits<msg::AgentStatus>::kTopic, "helmtune/agent_status");
  EXPECT_EQ(MessageTraits<msg::Heartbeat>::kTopic, "helmtune/heartbeat");
  EXPECT_EQ(MessageTraits<msg::AgentEvent>::kTopic, "helmtune/event");
  EXPECT_EQ(MessageTraits<msg::AgentLimits>::kTopic, "helmtune/limits");

  EXPECT_EQ(MessageTraits<msg::Telemetry>::kQos, Qos::Telemetry);
  EXPECT_EQ(MessageTraits<msg::IdentificationStatus>::kQos, Qos::Identification);
  EXPECT_EQ(MessageTraits<msg::GainsProposal>::kQos, Qos::Latched);
  EXPECT_EQ(MessageTraits<msg::ActiveGains>::kQos, Qos::Latched);
  EXPECT_EQ(MessageTraits<msg::Command>::kQos, Qos::Command);
  EXPECT_EQ(MessageTraits<msg::CommandAck>::kQos, Qos::Command);
  EXPECT_EQ(MessageTraits<msg::AgentStatus>::kQos, Qos::Status);
  EXPECT_EQ(MessageTraits<msg::Heartbeat>::kQos, Qos::Heartbeat);
  EXPECT_EQ(MessageTraits<msg::AgentEvent>::kQos, Qos::Event);
  EXPECT_EQ(MessageTraits<msg::AgentLimits>::kQos, Qos::Latched);
  EXPECT_EQ(type_name(MessageType::kAgentLimits), "helmtune::msg::AgentLimits");
  EXPECT_EQ(type_name(MessageType::kHeartbeat), "helmtune::msg::Heartbeat");
  EXPECT_EQ(type_name(MessageType::kAgentEvent), "helmtune::msg::AgentEvent");

  EXPECT_EQ(type_name(MessageType::kGainsProposal), "helmtune::msg::GainsProposal");
}

TEST(TransportTopics, WriterAndReaderDefaultToTheTypesTopicAndPreset) {
  Node node(local_node("defaults"));
  Writer<msg::GainsProposal> writer(node);
  Reader<msg::Telemetry> reader(node);
  EXPECT_EQ(writer.topic(), "helmtune/proposal");
  EXPECT_EQ(writer.qos(), Qos::Latched);
  EXPECT_EQ(reader.topic(), "helmtune/telemetry");
  EXPECT_EQ(reader.qos(), Qos::Telemetry);
}

// ---------------------------------------------------------------------------------------
// Node

TEST(TransportNode, DomainIdComesFromOptionsElseTheEnvironment) {
  const int from_env = test_domain() + 1;
  ASSERT_EQ(setenv("HELMTUNE_DOMAIN_ID", std::to_string(from_env).c_str(), 1), 0);
  EXPECT_EQ(default_domain_id(), from_env);
  {
    NodeOptions options = node_options("env");
    options.domain_id = -1;
    Node from_environment(options);
    EXPECT_EQ(from_environment.domain_id(), from_env);
    EXPECT_EQ(from_environment.name(), "env");
  }
  Node explicit_domain(test_domain(), "explicit");
  EXPECT_EQ(explicit_domain.domain_id(), test_domain());

  ASSERT_EQ(setenv("HELMTUNE_DOMAIN_ID", "seventeen", 1), 0);
  try {
    default_domain_id();
    ADD_FAILURE() << "a malformed HELMTUNE_DOMAIN_ID was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("HELMTUNE_DOMAIN_ID"), std::string::npos) << e.what();
  }
  ASSERT_EQ(setenv("HELMTUNE_DOMAIN_ID", "233", 1), 0);
  EXPECT_THROW(default_domain_id(), std::runtime_error);
  ASSERT_EQ(unsetenv("HELMTUNE_DOMAIN_ID"), 0);
  EXPECT_EQ(default_domain_id(), 0);
}

TEST(TransportNode, OutOfRangeDomainIdThrows) {
  try {
    Node node(kMaxDomainId + 1);
    ADD_FAILURE() << "domain " << node.domain_id() << " was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("233"), std::string::npos) << e.what();
  }
}

TEST(TransportNode, DefaultNameIsHelmtune) {
  Node node(test_domain());
  EXPECT_EQ(node.name(), "helmtune");
}

TEST(TransportNode, TopicCarryingAnotherTypeThrowsNamingTheTopic) {
  Node node(local_node("mismatch"));
  const std::string name = test_topic("helmtune/shared");
  Writer<msg::Telemetry> telemetry(node, name, Qos::Telemetry);
  try {
    Reader<msg::Command> commands(node, name, Qos::Command);
    ADD_FAILURE() << "a Command reader was created on a Telemetry topic";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(name), std::string::npos) << what;
    EXPECT_NE(what.find("helmtune::msg::Telemetry"), std::string::npos) << what;
  }
  // The same type on the same topic shares it.
  Reader<msg::Telemetry> telemetry_reader(node, name, Qos::Telemetry);
  EXPECT_TRUE(telemetry_reader.wait_for_matched(1, kMatchTimeout));
}

// Roles: a vehicle's readers hear only stations, and a sender check sees the partition of
// each sample's writer ("station/<name>"), so a command names the station that sent it.
TEST(TransportRoles, PartitionsSeparateRolesAndNameTheWriter) {
  const Node agent(vehicle_options(test_domain(), "boat"));
  const Node operator_node(station_options(test_domain(), "operator"));
  const Node plain(test_domain(), "plain");  // default partition, reads every partition
  std::vector<std::string> partitions;
  std::mutex mutex;
  FairReader<msg::Command> commands(
      agent, FairQueueLimits{}, [&](const msg::Command&, const std::optional<std::string>& p) {
        std::lock_guard<std::mutex> lock(mutex);
        partitions.push_back(p.value_or("unknown"));
        return p == "station/operator" ? std::string() : std::string("refused");
      });
  Writer<msg::Command> from_operator(operator_node);
  Writer<msg::Command> from_plain(plain);
  Reader<msg::Telemetry> everything(plain);
  Writer<msg::Telemetry> telemetry(agent);

  ASSERT_TRUE(from_operator.wait_for_matched(1, std::chrono::seconds(10)));
  ASSERT_TRUE(everything.wait_for_matched(1, std::chrono::seconds(10)));
  // The default partition is not a station's: never matched by the vehicle.
  EXPECT_FALSE(from_plain.wait_for_matched(1, std::chrono::milliseconds(1500)));
  EXPECT_EQ(operator_node.publish_partition(), "station/operator");
  EXPECT_EQ(agent.publish_partition(), "vehicle/boat");

  msg::Command c;
  c.vehicle_id("boat");
  c.sender("operator");
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(from_operator.write(c));
  ASSERT_TRUE(from_plain.write(c));
  msg::Telemetry t;
  t.vehicle_id("boat");
  ASSERT_TRUE(telemetry.write(t));
  ASSERT_TRUE(from_operator.wait_for_acknowledgments(std::chrono::seconds(5)));
  for (int i = 0; i < 50 && commands.pending() < 3; ++i) {
    commands.wait_for_data(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(commands.take_all().size(), 3U);
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(partitions, std::vector<std::string>(3, "station/operator"));
  }
  EXPECT_EQ(commands.refusals().count, 0U);
  EXPECT_TRUE(everything.wait_for_data(std::chrono::seconds(5)));
  EXPECT_EQ(everything.take_all().size(), 1U);
  EXPECT_EQ(partition::station_of("station/ops"), std::optional<std::string>("ops"));
  EXPECT_EQ(partition::station_of("station/"), std::nullopt);
  EXPECT_EQ(partition::station_of("vehicle/ops"), std::nullopt);
}

// A security directory that is missing a file is named with the file, before DDS.
TEST(TransportSecurity, IncompleteIdentityDirectoryThrowsNamingTheFile) {
  const std::string dir =
      std::filesystem::temp_directory_path() / ("helmtune-sec-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  NodeOptions options;
  options.domain_id = test_domain();
  options.security_dir = dir;
  try {
    const Node node(options);
    ADD_FAILURE() << "created without certificates";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "helmtune::transport: security directory '" + dir +
                                         "' has no ca.cert.pem (helmtune-certs create makes "
                                         "one directory per identity)");
  }
  options.security_dir = dir + "/none";
  EXPECT_THROW(Node{options}, std::runtime_error);
  std::filesystem::remove_all(dir);
}

TEST(TransportNode, MissingProfilesFileThrowsNamingIt) {
  try {
    Node node(node_options("missing", "/nonexistent/helmtune_profiles.xml"));
    ADD_FAILURE() << "a missing profiles file was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/helmtune_profiles.xml"), std::string::npos)
        << e.what();
  }
}

TEST(TransportNode, UnknownProfileThrowsNamingIt) {
  try {
    Node node(node_options("unknown", HELMTUNE_FASTDDS_PROFILES, "no_such_profile"));
    ADD_FAILURE() << "an unknown profile was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_profile"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------
// Round trips, one per topic type, between two participants of this process

class TransportRoundTrip : public ::testing::Test {
 protected:
  Node publisher_{local_node("publisher")};
  Node subscriber_{local_node("subscriber")};

  // Reliable presets: one write after matching must arrive, exactly once.
  template <Message T>
  void expect_reliable_round_trip(const T& sample, std::string_view topic_name) {
    const std::string name = test_topic(topic_name);
    Writer<T> writer(publisher_, name, MessageTraits<T>::kQos);
    Reader<T> reader(subscriber_, name, MessageTraits<T>::kQos);
    ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
    ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));
    ASSERT_TRUE(writer.write(sample));
    ASSERT_TRUE(writer.wait_for_acknowledgments(kDataTimeout));
    const std::vector<T> received = collect(reader, 1, kDataTimeout);
    ASSERT_EQ(received.size(), 1U);
    expect_fields_eq(received[0], sample);
    std::this_thread::sleep_for(milliseconds(100));
    EXPECT_FALSE(reader.take().has_value()) << "sample delivered twice";
    EXPECT_EQ(reader.received(), 1U);
    EXPECT_EQ(reader.dropped(), 0U);
  }
};

TEST_F(TransportRoundTrip, Telemetry) {
  const std::string name = test_topic(topic::kTelemetry);
  Writer<msg::Telemetry> writer(publisher_, name, Qos::Telemetry);
  Reader<msg::Telemetry> reader(subscriber_, name, Qos::Telemetry);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));
  // Best effort: publish a stream as the agent does and check what arrives.
  std::vector<msg::Telemetry> received;
  const auto deadline = std::chrono::steady_clock::now() + kDataTimeout;
  for (std::uint32_t seq = 1; received.size() < 3 && std::chrono::steady_clock::now() < deadline;
       ++seq) {
    ASSERT_TRUE(writer.write(make_telemetry("alpha", seq)));
    std::this_thread::sleep_for(milliseconds(10));
    for (auto& t : reader.take_all()) received.push_back(std::move(t));
  }
  ASSERT_GE(received.size(), 3U);
  for (std::size_t i = 0; i < received.size(); ++i) {
    SCOPED_TRACE("sample " + std::to_string(i));
    expect_fields_eq(received[i], make_telemetry("alpha", received[i].seq()));
    if (i > 0) {
      EXPECT_GT(received[i].seq(), received[i - 1].seq());
    }
  }
}

TEST_F(TransportRoundTrip, IdentificationStatus) {
  expect_reliable_round_trip(make_identification(), topic::kIdentification);
}

TEST_F(TransportRoundTrip, GainsProposal) {
  expect_reliable_round_trip(make_proposal("alpha", 3, msg::PROPOSAL_PENDING), topic::kProposal);
}

TEST_F(TransportRoundTrip, ActiveGains) {
  expect_reliable_round_trip(make_active_gains("alpha", 0), topic::kActiveGains);
}

TEST_F(TransportRoundTrip, Command) {
  expect_reliable_round_trip(make_command(41), topic::kCommand);
}

TEST_F(TransportRoundTrip, CommandAck) {
  expect_reliable_round_trip(make_ack(), topic::kCommandAck);
}

TEST_F(TransportRoundTrip, AgentEvent) { expect_reliable_round_trip(make_event(), topic::kEvent); }

TEST_F(TransportRoundTrip, Heartbeat) {
  const std::string name = test_topic(topic::kHeartbeat);
  Writer<msg::Heartbeat> writer(publisher_, name, Qos::Heartbeat);
  Reader<msg::Heartbeat> reader(subscriber_, name, Qos::Heartbeat);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));
  std::optional<msg::Heartbeat> received;
  const auto deadline = std::chrono::steady_clock::now() + kDataTimeout;
  while (!received && std::chrono::steady_clock::now() < deadline) {
    ASSERT_TRUE(writer.write(make_heartbeat("ctl-1")));
    reader.wait_for_data(milliseconds(20));
    received = reader.take();
  }
  ASSERT_TRUE(received.has_value());
  EXPECT_TRUE(*received == make_heartbeat("ctl-1"));
}

TEST_F(TransportRoundTrip, AgentStatus) {
  const std::string name = test_topic(topic::kAgentStatus);
  Writer<msg::AgentStatus> writer(publisher_, name, Qos::Status);
  Reader<msg::AgentStatus> reader(subscriber_, name, Qos::Status);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));
  std::optional<msg::AgentStatus> received;
  const auto deadline = std::chrono::steady_clock::now() + kDataTimeout;
  for (std::uint64_t n = 1; !received && std::chrono::steady_clock::now() < deadline; ++n) {
    ASSERT_TRUE(writer.write(make_status(n)));
    reader.wait_for_data(milliseconds(20));
    received = reader.take();
  }
  ASSERT_TRUE(received.has_value());
  expect_fields_eq(*received, make_status(received->overruns()));
}

TEST_F(TransportRoundTrip, ReliableCommandBurstArrivesCompleteAndInOrder) {
  const std::string commands_topic = test_topic(topic::kCommand);
  Writer<msg::Command> writer(publisher_, commands_topic, Qos::Command);
  Reader<msg::Command> reader(subscriber_, commands_topic, Qos::Command);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));
  constexpr std::uint64_t kBurst = 32;  // the preset's depth
  for (std::uint64_t id = 1; id <= kBurst; ++id) ASSERT_TRUE(writer.write(make_command(id)));
  const std::vector<msg::Command> received = collect(reader, kBurst, kDataTimeout);
  ASSERT_EQ(received.size(), kBurst);
  for (std::uint64_t i = 0; i < kBurst; ++i) {
    EXPECT_EQ(received[i].command_id(), i + 1);
    EXPECT_EQ(received[i].stamp_ns(), static_cast<std::int64_t>(i + 1) * 1000 + 7);
  }
}

// ---------------------------------------------------------------------------------------
// Reader queue

TEST(TransportReader, TakeOnAnEmptyReaderReturnsAtOnce) {
  Node node(local_node("empty"));
  Reader<msg::Command> reader(node, test_topic(topic::kCommand), Qos::Command);
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 1000; ++i) {
    EXPECT_FALSE(reader.take().has_value());
    EXPECT_TRUE(reader.take_all().empty());
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, milliseconds(500));
  EXPECT_FALSE(reader.wait_for_data(milliseconds(50)));
  EXPECT_EQ(reader.pending(), 0U);
  EXPECT_EQ(reader.matched_writers(), 0);
}

TEST(TransportReader, FullQueueDropsTheOldestAndCountsThem) {
  Node publisher(local_node("publisher"));
  Node subscriber(local_node("subscriber"));
  const std::string name = test_topic(topic::kCommand);
  Writer<msg::Command> writer(publisher, name, Qos::Command);
  Reader<msg::Command> reader(subscriber, name, Qos::Command, /*queue_capacity=*/4);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));
  for (std::uint64_t id = 1; id <= 10; ++id) ASSERT_TRUE(writer.write(make_command(id)));
  ASSERT_TRUE(writer.wait_for_acknowledgments(kDataTimeout));
  const auto deadline = std::chrono::steady_clock::now() + kDataTimeout;
  while (reader.received() < 10 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(5));
  }
  EXPECT_EQ(reader.received(), 10U);
  EXPECT_EQ(reader.dropped(), 6U);
  EXPECT_EQ(reader.pending(), 4U);
  const std::vector<msg::Command> kept = reader.take_all();
  ASSERT_EQ(kept.size(), 4U);
  EXPECT_EQ(kept[0].command_id(), 7U);
  EXPECT_EQ(kept[3].command_id(), 10U);
  EXPECT_EQ(reader.pending(), 0U);
}

TEST(TransportReader, TakeFromAnotherThreadWhileSamplesArrive) {
  Node publisher(local_node("publisher"));
  Node subscriber(local_node("subscriber"));
  const std::string name = test_topic(topic::kCommand);
  Writer<msg::Command> writer(publisher, name, Qos::Command);
  Reader<msg::Command> reader(subscriber, name, Qos::Command);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));
  constexpr std::uint64_t kCount = 200;
  std::thread producer([&writer] {
    for (std::uint64_t id = 1; id <= kCount; ++id) {
      writer.write(make_command(id));
      if (id % 16 == 0) std::this_thread::sleep_for(milliseconds(2));
    }
  });
  const std::vector<msg::Command> received = collect(reader, kCount, kDataTimeout);
  producer.join();
  ASSERT_EQ(received.size(), kCount);
  for (std::uint64_t i = 0; i < kCount; ++i) EXPECT_EQ(received[i].command_id(), i + 1);
}

// ---------------------------------------------------------------------------------------
// Per-sender fairness

// helmtune-ctl makes a new sender per run: a long-lived agent must keep hearing and answering
// new senders after hundreds have come and gone (more than kMaxSenderInstances, so that the
// ack writer recycles its instances).
TEST(TransportFairReader, HundredsOfShortLivedSendersAreAllHeardAndAnswered) {
  Node agent(local_node("agent"));
  const std::string commands_topic = test_topic(topic::kCommand);
  const std::string acks_topic = test_topic(topic::kCommandAck);
  FairReader<msg::Command> commands(agent, commands_topic, Qos::Command);
  Writer<msg::CommandAck> acks(agent, acks_topic, Qos::Command);
  constexpr int kSenders = kMaxSenderInstances + 44;
  int heard = 0, answered = 0;
  for (int i = 0; i < kSenders; ++i) {
    const std::string sender = "ctl-test-" + std::to_string(i);
    Node client(local_node(sender));
    Writer<msg::Command> command_w(client, commands_topic, Qos::Command);
    Reader<msg::CommandAck> ack_r(client, acks_topic, Qos::Command);
    ASSERT_TRUE(command_w.wait_for_matched(1, kMatchTimeout)) << sender;
    ASSERT_TRUE(ack_r.wait_for_matched(1, kMatchTimeout)) << sender;
    ASSERT_TRUE(acks.wait_for_matched(1, kMatchTimeout)) << sender;
    ASSERT_TRUE(command_w.write(make_command(1, sender)));
    const std::vector<msg::Command> got = collect(commands, 1, kDataTimeout);
    if (got.size() == 1 && got[0].sender() == sender) {
      ++heard;
      msg::CommandAck ack = make_ack();
      ack.vehicle_id(got[0].vehicle_id());
      ack.sender(sender);
      ack.command_id(1);
      ASSERT_TRUE(acks.write(ack)) << sender;
      const std::vector<msg::CommandAck> reply = collect(ack_r, 1, kDataTimeout);
      if (reply.size() == 1 && reply[0].sender() == sender) ++answered;
    }
  }
  EXPECT_EQ(heard, kSenders);
  EXPECT_EQ(answered, kSenders);
  EXPECT_EQ(commands.dropped(), 0U);
  EXPECT_LE(commands.instances(), FairQueueLimits{}.max_instances);
}

// One sender floods 5000 commands as fast as it can while another sends 6: every one of
// the 6 arrives; the flood loses only its own, counted.
TEST(TransportFairReader, AFloodingSenderCannotPushOutAnothersCommands) {
  Node agent(local_node("agent"));
  Node flooder(local_node("flooder"));
  Node operator_node(local_node("operator"));
  const std::string name = test_topic(topic::kCommand);
  FairReader<msg::Command> reader(agent, name, Qos::Command);
  Writer<msg::Command> flood(flooder, name, Qos::Command);
  Writer<msg::Command> op(operator_node, name, Qos::Command);
  ASSERT_TRUE(flood.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(op.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(2, kMatchTimeout));

  std::thread flooding([&flood] {
    for (std::uint64_t id = 1; id <= 5000; ++id) flood.write(make_command(id, "flooder"));
  });
  // The reader is drained at the agent's 8 Hz, as the control loop does.
  std::vector<msg::Command> taken;
  std::thread operating([&op] {
    for (std::uint64_t id = 1; id <= 6; ++id) {
      op.write(make_command(id, "operator"));
      std::this_thread::sleep_for(milliseconds(20));
    }
  });
  const auto deadline = std::chrono::steady_clock::now() + kDataTimeout;
  std::size_t from_operator = 0;
  while (from_operator < 6 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(125));
    for (auto& c : reader.take_all()) {
      if (c.sender() == "operator") ++from_operator;
      taken.push_back(std::move(c));
    }
  }
  flooding.join();
  operating.join();
  EXPECT_EQ(from_operator, 6U);
  for (const auto& d : reader.drops()) EXPECT_EQ(d.newest.sender(), "flooder");
  std::printf("flood: %llu received by the reader, %llu dropped; operator 6 of 6\n",
              static_cast<unsigned long long>(reader.received()),
              static_cast<unsigned long long>(reader.dropped()));
  EXPECT_GT(reader.dropped(), 0U);
  EXPECT_EQ(reader.received(), taken.size() + reader.dropped() + reader.pending());
}

// ---------------------------------------------------------------------------------------
// Latched topics and keyed instances

TEST(TransportLatched, LateJoiningReaderGetsTheLastProposal) {
  Node agent(local_node("agent"));
  const std::string name = test_topic(topic::kProposal);
  Writer<msg::GainsProposal> writer(agent, name, Qos::Latched);
  ASSERT_TRUE(writer.write(make_proposal("alpha", 1, msg::PROPOSAL_PENDING)));
  ASSERT_TRUE(writer.write(make_proposal("alpha", 1, msg::PROPOSAL_SUPERSEDED)));
  ASSERT_TRUE(writer.write(make_proposal("alpha", 2, msg::PROPOSAL_PENDING)));

  // A client that starts after the agent published, in another participant.
  Node client(local_node("client"));
  Reader<msg::GainsProposal> reader(client, name, Qos::Latched);
  const std::vector<msg::GainsProposal> received = collect(reader, 1, kDataTimeout);
  ASSERT_EQ(received.size(), 1U);
  expect_fields_eq(received[0], make_proposal("alpha", 2, msg::PROPOSAL_PENDING));
  // Keep-last 1: the superseded history is not replayed.
  std::this_thread::sleep_for(milliseconds(300));
  EXPECT_TRUE(reader.take_all().empty());

  // Updates after joining arrive as usual.
  ASSERT_TRUE(writer.write(make_proposal("alpha", 2, msg::PROPOSAL_APPROVED)));
  const std::vector<msg::GainsProposal> update = collect(reader, 1, kDataTimeout);
  ASSERT_EQ(update.size(), 1U);
  EXPECT_EQ(update[0].proposal_id(), 2U);
  EXPECT_EQ(update[0].state(), msg::PROPOSAL_APPROVED);
}

// What the agent accepts reaches a station that starts after the agent published it.
TEST(TransportLatched, LateJoiningReaderGetsTheAgentLimits) {
  Node agent(local_node("agent"));
  const std::string name = test_topic(topic::kAgentLimits);
  Writer<msg::AgentLimits> writer(agent, name, MessageTraits<msg::AgentLimits>::kQos);
  msg::AgentLimits l;
  l.vehicle_id("alpha");
  l.stamp_ns(42);
  l.hysteresis_min_rad(0.0261799);
  l.time_limit_min_s(30.0);
  l.half_periods_max(50);
  l.manual_link_loss("heading_hold");
  ASSERT_TRUE(writer.write(l));

  Node station(local_node("station"));
  Reader<msg::AgentLimits> reader(station, name, MessageTraits<msg::AgentLimits>::kQos);
  const std::vector<msg::AgentLimits> received = collect(reader, 1, kDataTimeout);
  ASSERT_EQ(received.size(), 1U);
  EXPECT_EQ(received[0], l);
  EXPECT_DOUBLE_EQ(received[0].time_limit_min_s(), 30.0);
  EXPECT_EQ(received[0].half_periods_max(), 50U);
  EXPECT_EQ(received[0].manual_link_loss(), "heading_hold");
}

TEST(TransportLatched, VolatileReaderDoesNotGetHistory) {
  Node agent(local_node("agent"));
  const std::string name = test_topic(topic::kCommand);
  Writer<msg::Command> writer(agent, name, Qos::Command);
  ASSERT_TRUE(writer.write(make_command(1)));
  Node late(local_node("late"));
  Reader<msg::Command> reader(late, name, Qos::Command);
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  EXPECT_FALSE(reader.wait_for_data(milliseconds(300)));
  ASSERT_TRUE(writer.write(make_command(2)));
  const std::vector<msg::Command> received = collect(reader, 1, kDataTimeout);
  ASSERT_EQ(received.size(), 1U);
  EXPECT_EQ(received[0].command_id(), 2U);
}

TEST(TransportKeyed, LateJoinerGetsTheLastValueOfEachVehicle) {
  Node agent(local_node("agents"));
  const std::string name = test_topic(topic::kActiveGains);
  Writer<msg::ActiveGains> writer(agent, name, Qos::Latched);
  ASSERT_TRUE(writer.write(make_active_gains("alpha", 1)));
  ASSERT_TRUE(writer.write(make_active_gains("bravo", 10)));
  ASSERT_TRUE(writer.write(make_active_gains("alpha", 2)));
  ASSERT_TRUE(writer.write(make_active_gains("alpha", 3)));

  Node station(local_node("station"));
  Reader<msg::ActiveGains> reader(station, name, Qos::Latched);
  const std::vector<msg::ActiveGains> received = collect(reader, 2, kDataTimeout);
  std::this_thread::sleep_for(milliseconds(300));
  const std::vector<msg::ActiveGains> extra = reader.take_all();
  EXPECT_TRUE(extra.empty()) << extra.size() << " more samples than one per vehicle";

  ASSERT_EQ(received.size(), 2U);
  std::map<std::string, msg::ActiveGains> by_vehicle;
  for (const auto& gains : received) by_vehicle[gains.vehicle_id()] = gains;
  ASSERT_EQ(by_vehicle.count("alpha"), 1U);
  ASSERT_EQ(by_vehicle.count("bravo"), 1U);
  // alpha's third update did not overwrite bravo, nor the reverse.
  expect_fields_eq(by_vehicle["alpha"], make_active_gains("alpha", 3));
  expect_fields_eq(by_vehicle["bravo"], make_active_gains("bravo", 10));
}

TEST(TransportKeyed, InterleavedStreamsOfTwoVehiclesStayApart) {
  Node publisher(local_node("boats"));
  Node subscriber(local_node("station"));
  const std::string name = test_topic(topic::kIdentification);
  Writer<msg::IdentificationStatus> writer(publisher, name, Qos::Identification);
  Reader<msg::IdentificationStatus> reader(subscriber, name, Qos::Identification);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(reader.wait_for_matched(1, kMatchTimeout));
  constexpr std::uint32_t kPerVehicle = 8;
  for (std::uint32_t n = 1; n <= kPerVehicle; ++n) {
    msg::IdentificationStatus alpha = make_identification();
    alpha.vehicle_id("alpha");
    alpha.half_periods_collected(n);
    alpha.amplitude_rad(0.1 * n);
    msg::IdentificationStatus bravo = make_identification();
    bravo.vehicle_id("bravo");
    bravo.experiment_id(500);
    bravo.half_periods_collected(100 + n);
    bravo.amplitude_rad(-0.2 * n);
    ASSERT_TRUE(writer.write(alpha));
    ASSERT_TRUE(writer.write(bravo));
  }
  const std::vector<msg::IdentificationStatus> received =
      collect(reader, 2 * kPerVehicle, kDataTimeout);
  ASSERT_EQ(received.size(), 2 * kPerVehicle);
  std::map<std::string, std::vector<std::uint32_t>> collected;
  for (const auto& s : received) {
    collected[s.vehicle_id()].push_back(s.half_periods_collected());
    if (s.vehicle_id() == "alpha") {
      EXPECT_EQ(s.experiment_id(), 9U);
      EXPECT_EQ(s.amplitude_rad(), 0.1 * s.half_periods_collected());
    } else {
      EXPECT_EQ(s.vehicle_id(), "bravo");
      EXPECT_EQ(s.experiment_id(), 500U);
      EXPECT_EQ(s.amplitude_rad(), -0.2 * (s.half_periods_collected() - 100));
    }
  }
  const std::vector<std::uint32_t> alpha_expected{1, 2, 3, 4, 5, 6, 7, 8};
  const std::vector<std::uint32_t> bravo_expected{101, 102, 103, 104, 105, 106, 107, 108};
  EXPECT_EQ(collected["alpha"], alpha_expected);
  EXPECT_EQ(collected["bravo"], bravo_expected);
}

// ---------------------------------------------------------------------------------------
// Profiles file and other processes

TEST(TransportProfiles, LocalProfileTalksToACodeConfiguredNode) {
  Node from_file(
      node_options("from_file", HELMTUNE_FASTDDS_PROFILES, "helmtune_participant_local"));
  EXPECT_EQ(from_file.name(), "from_file");
  EXPECT_EQ(from_file.domain_id(), test_domain());
  // Loading the same file again is fine.
  Node second(node_options("second", HELMTUNE_FASTDDS_PROFILES, "helmtune_participant_local"));
  Node from_code(local_node("from_code"));
  const std::string name = test_topic(topic::kCommandAck);
  Writer<msg::CommandAck> writer(from_file, name, Qos::Command);
  Reader<msg::CommandAck> reader(from_code, name, Qos::Command);
  ASSERT_TRUE(writer.wait_for_matched(1, kMatchTimeout));
  ASSERT_TRUE(writer.write(make_ack()));
  const std::vector<msg::CommandAck> received = collect(reader, 1, kDataTimeout);
  ASSERT_EQ(received.size(), 1U);
  expect_fields_eq(received[0], make_ack());
}

// Runs the echo peer in a child process and checks both directions and latching across it.
void expect_echo_through_child(const std::vector<std::string>& extra_args) {
  std::vector<std::string> args{HELMTUNE_ECHO_PEER, std::to_string(test_domain()), suffix()};
  args.insert(args.end(), extra_args.begin(), extra_args.end());

  // Subscribe before the child starts so the child's first writes have a reader; the
  // ActiveGains reader would get the latched value anyway.
  Node node(local_node("parent"));
  Reader<msg::ActiveGains> gains(node, test_topic(topic::kActiveGains), Qos::Latched);
  Writer<msg::Command> commands(node, test_topic(topic::kCommand), Qos::Command);
  Reader<msg::CommandAck> acks(node, test_topic(topic::kCommandAck), Qos::Command);

  test_support::ChildProcess child(args);
  ASSERT_TRUE(child.started()) << "cannot start " << args[0];

  const std::vector<msg::ActiveGains> latched = collect(gains, 1, seconds(20));
  ASSERT_EQ(latched.size(), 1U);
  EXPECT_EQ(latched[0].vehicle_id(), "echo");
  EXPECT_EQ(latched[0].gains().k_p(), 1.25);
  EXPECT_EQ(latched[0].gains().k_d(), -0.5);
  EXPECT_EQ(latched[0].gains().k_i(), 0.0);
  EXPECT_EQ(latched[0].source_proposal_id(), 77U);
  EXPECT_EQ(latched[0].since_ns(), 123456789012345);

  ASSERT_TRUE(commands.wait_for_matched(1, kMatchTimeout));
  msg::Command command = make_command(4242);
  command.kind(msg::CMD_SET_HEADING);
  command.sender("parent-" + std::to_string(getpid()));
  command.heading_rad(0.5);
  ASSERT_TRUE(commands.write(command));

  const std::vector<msg::CommandAck> replies = collect(acks, 1, seconds(20));
  EXPECT_EQ(child.wait_exit(seconds(60)), 0);
  ASSERT_EQ(replies.size(), 1U);
  EXPECT_EQ(replies[0].vehicle_id(), "alpha");
  EXPECT_EQ(replies[0].command_id(), 4242U);
  EXPECT_EQ(replies[0].sender(), command.sender());
  EXPECT_EQ(replies[0].kind(), msg::CMD_SET_HEADING);
  EXPECT_EQ(replies[0].result(), msg::RESULT_ACCEPTED);
  EXPECT_EQ(replies[0].reason(), "echo:" + command.sender() + ":" + std::to_string(0.5));
  EXPECT_EQ(replies[0].stamp_ns(), command.stamp_ns() + 1);
}

TEST(TransportCrossProcess, EchoWithACodeConfiguredPeer) { expect_echo_through_child({}); }

TEST(TransportCrossProcess, EchoWithAPeerConfiguredFromTheProfilesFile) {
  expect_echo_through_child({HELMTUNE_FASTDDS_PROFILES, "helmtune_participant_local"});
}

}  // namespace
}  // namespace helmtune::transport
