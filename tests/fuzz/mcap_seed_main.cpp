// Writes the small MCAP seed of the fuzz corpus with the project's writer: two schemas, three
// channels (one without schema), metadata and messages over three chunks.
//
//   fuzz_mcap_seed <file>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <vector>

#include "helmtune/mcap/mcap.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_mcap_seed <file>\n");
    return 2;
  }
  try {
    namespace mcap = helmtune::mcap;
    mcap::WriterOptions options;
    options.chunk_size = 512;
    options.flush_interval = std::chrono::milliseconds(1000);
    options.fsync = false;
    mcap::Writer w;
    w.open(argv[1], options);
    const std::uint16_t telemetry = w.add_schema(
        "helmtune::msg::Telemetry", "omgidl",
        "module helmtune { module msg { struct Telemetry { double heading_rad; }; }; };");
    const std::uint16_t command =
        w.add_schema("helmtune::msg::Command", "omgidl",
                     "module helmtune { module msg { struct Command { string sender; }; }; };");
    const std::uint16_t ch_telemetry =
        w.add_channel("helmtune/telemetry", "cdr", telemetry, {{"qos", "best_effort"}});
    const std::uint16_t ch_command = w.add_channel("helmtune/command", "cdr", command);
    const std::uint16_t ch_text = w.add_channel("agent/log", "text", 0);
    w.write_metadata("helmtune", {{"vehicle_id", "charlie"}, {"config", "{}"}});
    std::uint32_t seq = 0;
    for (std::uint64_t i = 0; i < 40; ++i) {
      const std::uint64_t t_ns = 1'000'000'000ull + i * 125'000'000ull;
      const std::vector<std::uint8_t> body = {0x00, 0x01, 0x00, 0x00, static_cast<std::uint8_t>(i),
                                              0x40, 0x09, 0x21};
      w.write_message(ch_telemetry, ++seq, t_ns, t_ns, body);
      if (i % 8 == 0) {
        const std::vector<std::uint8_t> cmd = {0x00, 0x01, 0x00, 0x00, 0x03, 0x00,
                                               0x00, 0x00, 'g',  'c',  0x00};
        w.write_message(ch_command, ++seq, t_ns + 1, t_ns + 1, cmd);
      }
      if (i % 13 == 0) {
        const std::vector<std::uint8_t> text = {'s', 't', 'e', 'p'};
        w.write_message(ch_text, ++seq, t_ns + 2, t_ns, text);
      }
    }
    w.close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_mcap_seed: %s\n", e.what());
    return 1;
  }
  return 0;
}
