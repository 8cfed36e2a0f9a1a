// helmtune DDS transport: Node, Writer<T>, Reader<T>, QoS presets, topic names, messages.
//
//   helmtune::transport::Node node(/*domain_id=*/7, "agent");
//   helmtune::transport::Writer<helmtune::msg::Telemetry> telemetry(node);
//   helmtune::transport::Reader<helmtune::msg::Command> commands(node);
//   ...
//   for (auto& command : commands.take_all()) handle(command);
#pragma once

#include "helmtune/transport/cdr.hpp"
#include "helmtune/transport/node.hpp"
#include "helmtune/transport/qos.hpp"
#include "helmtune/transport/reader.hpp"
#include "helmtune/transport/roles.hpp"
#include "helmtune/transport/security.hpp"
#include "helmtune/transport/topics.hpp"
#include "helmtune/transport/writer.hpp"
