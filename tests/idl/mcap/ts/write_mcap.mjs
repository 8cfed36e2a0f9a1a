// Writes an MCAP file with the official @mcap/core McapWriter, chunks compressed by
// @foxglove/wasm-zstd, for tests/idl/mcap/mcap_test.cpp to read back with helmtune's reader.
// The content is tests/idl/mcap/mcap_test.cpp's sample: schemas Telemetry and Command, channels
// helmtune/telemetry, helmtune/command and helmtune/status, 100 messages (message i on channel
// i % 3, sequence i / 3, log time T0 + i * 10 ms, publish time 1 us earlier, 10 + (i * 7) % 50
// bytes of (i * 31 + k) & 0xFF), and metadata "session".
// Usage: node write_mcap.mjs FILE.mcap zstd|none CHUNK_BYTES   (exit 1 on any error)
import { McapWriter, TempBuffer } from "@mcap/core";
import * as zstd from "@foxglove/wasm-zstd";
import { writeFile } from "node:fs/promises";

const kT0 = 1_700_000_000_000_000_000n;
const kStep = 10_000_000n;
const kTelemetryIdl =
  "module helmtune { module msg { struct Telemetry { double heading; double rudder; }; }; };";
const kCommandIdl =
  "module helmtune { module msg { struct Command { unsigned long id; string verb; }; }; };";

function payload(i) {
  const out = new Uint8Array(10 + ((i * 7) % 50));
  for (let k = 0; k < out.length; ++k) out[k] = (i * 31 + k) & 0xff;
  return out;
}

const [path, compression, chunkBytes] = process.argv.slice(2);
if (path === undefined || !["zstd", "none"].includes(compression) || !(Number(chunkBytes) > 0)) {
  process.stderr.write("usage: node write_mcap.mjs FILE.mcap zstd|none CHUNK_BYTES\n");
  process.exit(64);
}
try {
  await zstd.isLoaded;
  const buffer = new TempBuffer();
  const writer = new McapWriter({
    writable: buffer,
    chunkSize: Number(chunkBytes),
    compressChunk:
      compression === "zstd"
        ? (data) => ({ compression: "zstd", compressedData: zstd.compress(data, 3) })
        : undefined,
  });
  await writer.start({ profile: "helmtune", library: "@mcap/core" });
  const text = new TextEncoder();
  const telemetry = await writer.registerSchema({
    name: "helmtune::msg::Telemetry",
    encoding: "omgidl",
    data: text.encode(kTelemetryIdl),
  });
  const command = await writer.registerSchema({
    name: "helmtune::msg::Command",
    encoding: "omgidl",
    data: text.encode(kCommandIdl),
  });
  const channels = [
    await writer.registerChannel({
      topic: "helmtune/telemetry",
      messageEncoding: "cdr",
      schemaId: telemetry,
      metadata: new Map([["qos", "sensor"], ["rate_hz", "8"]]),
    }),
    await writer.registerChannel({
      topic: "helmtune/command",
      messageEncoding: "cdr",
      schemaId: command,
      metadata: new Map(),
    }),
    await writer.registerChannel({
      topic: "helmtune/status",
      messageEncoding: "cdr",
      schemaId: telemetry,
      metadata: new Map(),
    }),
  ];
  await writer.addMetadata({ name: "session", metadata: new Map([["vehicle", "charlie"]]) });
  for (let i = 0; i < 100; ++i) {
    const logTime = kT0 + BigInt(i) * kStep;
    await writer.addMessage({
      channelId: channels[i % 3],
      sequence: Math.floor(i / 3),
      logTime,
      publishTime: logTime - 1000n,
      data: payload(i),
    });
  }
  await writer.end();
  await writeFile(path, buffer.get());
} catch (error) {
  process.stderr.write(`write_mcap.mjs: ${path}: ${error?.stack ?? error}\n`);
  process.exit(1);
}
