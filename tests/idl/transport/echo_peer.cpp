// Test peer for tests/idl/transport/transport_test.cpp, run as a separate process:
//   helmtune_transport_echo_peer DOMAIN TOPIC_SUFFIX [PROFILES_FILE PROFILE]
// Publishes a latched ActiveGains for vehicle "echo", then answers the first Command on
// helmtune/command<suffix> with a CommandAck that echoes it, waits for the ack to be
// acknowledged, and exits 0. Exits 2 if no command arrives within 30 s, 1 on errors.
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>

#include "helmtune/transport/transport.hpp"

namespace transport = helmtune::transport;
namespace msg = helmtune::msg;

int main(int argc, char** argv) {
  if (argc != 3 && argc != 5) {
    std::fprintf(stderr, "usage: %s DOMAIN TOPIC_SUFFIX [PROFILES_FILE PROFILE]\n", argv[0]);
    return 1;
  }
  try {
    const std::string suffix = argv[2];
    transport::NodeOptions options;
    options.domain_id = std::stoi(argv[1]);
    options.name = "echo_peer";
    if (argc == 5) {
      options.profiles_file = argv[3];
      options.profile = argv[4];
    }
    transport::Node node(options);
    transport::Writer<msg::ActiveGains> gains(
        node, std::string(transport::topic::kActiveGains) + suffix, transport::Qos::Latched);
    transport::Reader<msg::Command> commands(node, std::string(transport::topic::kCommand) + suffix,
                                             transport::Qos::Command);
    transport::Writer<msg::CommandAck> acks(
        node, std::string(transport::topic::kCommandAck) + suffix, transport::Qos::Command);

    msg::ActiveGains active;
    active.vehicle_id("echo");
    active.gains().k_p(1.25);
    active.gains().k_d(-0.5);
    active.source_proposal_id(77);
    active.since_ns(123456789012345);
    if (!gains.write(active)) return 1;

    if (!commands.wait_for_data(std::chrono::seconds(30))) return 2;
    const msg::Command command = *commands.take();

    msg::CommandAck ack;
    ack.vehicle_id(command.vehicle_id());
    ack.sender(command.sender());
    ack.session(command.session());
    ack.command_id(command.command_id());
    ack.kind(command.kind());
    ack.result(msg::RESULT_ACCEPTED);
    ack.reason("echo:" + command.sender() + ":" + std::to_string(command.heading_rad()));
    ack.stamp_ns(command.stamp_ns() + 1);
    if (!acks.wait_for_matched(1, std::chrono::seconds(10))) return 1;
    if (!acks.write(ack)) return 1;
    return acks.wait_for_acknowledgments(std::chrono::seconds(10)) ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "echo_peer: %s\n", e.what());
    return 1;
  }
}
