// Fuzz target: the agent's configuration file (parse_config). Any text either loads or throws
// ConfigError with a message; nothing else may escape. A configuration that loads must also
// start the agent: the supervisor is built from it and stepped on its simulated vessel, and
// its rudder stays finite and within rudder.max_deg.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>

#include "helmtune/agent/config.hpp"
#include "helmtune/agent/supervisor.hpp"
#include "helmtune/vessel_sim.hpp"

namespace {

[[noreturn]] void fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_config: %s: %s\n", what, detail.c_str());
  __builtin_trap();
}

void run_agent(const helmtune::agent::AgentConfig& config) {
  using namespace helmtune::agent;
  // A field vehicle's devices are not opened here: the supervisor runs on the simulated
  // vessel of the same file (or the default one).
  Supervisor sup(config, std::nullopt);
  helmtune::SimulatedVessel vessel(config.simulation);
  const double dt_s = 1.0 / config.control_rate_hz;
  const double max_rad = config.autopilot.rudder_max_rad;
  for (int i = 0; i < 16; ++i) {
    StepInput in;
    in.now_s = i * dt_s;
    in.link_s = in.now_s;
    in.compass = vessel.compass();
    in.propeller_n2 = vessel.propeller_n2();
    if (i == 1) {
      CommandRequest c;
      c.sender = "fuzz";
      c.session = 1;
      c.command_id = 1;
      c.kind = CommandKind::kSetHeading;
      c.heading_rad = 1.0;
      in.commands.push_back(c);
    }
    const StepOutput out = sup.step(in);
    if (!std::isfinite(out.rudder_rad) || std::abs(out.rudder_rad) > max_rad * (1.0 + 1e-9)) {
      fail("rudder out of its limit", std::to_string(out.rudder_rad));
    }
    vessel.command_rudder(out.rudder_rad);
    vessel.advance(dt_s);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  helmtune::agent::AgentConfig config;
  try {
    config = helmtune::agent::parse_config(text, "/fuzz/agent.json");
  } catch (const helmtune::agent::ConfigError& e) {
    if (std::string(e.what()).empty()) fail("ConfigError without a message", text);
    return 0;
  } catch (const std::exception& e) {
    fail("parse_config threw something other than ConfigError", e.what());
  }
  try {
    run_agent(config);
  } catch (const std::exception& e) {
    fail("a configuration that loads does not start the agent", e.what());
  }
  return 0;
}
