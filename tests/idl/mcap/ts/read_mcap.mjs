// Reads an MCAP file with the official @mcap/core library, once with McapIndexedReader (Footer,
// Summary section, Chunk Indexes) and once with McapStreamReader (every record from the start),
// and prints one JSON object {indexed: {...}, stream: {...}} for tests/idl/mcap/mcap_test.cpp.
// Chunks compressed with zstd or lz4 are decompressed with @foxglove/wasm-zstd and
// @foxglove/wasm-lz4. With --messages each view also lists every message (topic, sequence,
// times, data in hex) in the order read.
// Usage: node read_mcap.mjs [--messages] FILE.mcap   (exit 1 on any error, with the message
// on stderr)
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import decompressLz4 from "@foxglove/wasm-lz4";
import * as zstd from "@foxglove/wasm-zstd";
import { open, readFile } from "node:fs/promises";

await zstd.isLoaded;
await decompressLz4.isLoaded;
const decompressHandlers = {
  zstd: (data, size) => zstd.decompress(data, Number(size)),
  lz4: (data, size) => decompressLz4(data, Number(size)),
};
let listMessages = false;

function sortedObject(map) {
  return Object.fromEntries([...map.entries()].sort(([a], [b]) => (a < b ? -1 : a > b ? 1 : 0)));
}

function describeSchema(schema) {
  return {
    id: schema.id,
    name: schema.name,
    encoding: schema.encoding,
    data_length: schema.data.byteLength,
  };
}

function describeChannel(channel, schemasById) {
  return {
    id: channel.id,
    topic: channel.topic,
    schema_name: schemasById.get(channel.schemaId)?.name ?? "",
    message_encoding: channel.messageEncoding,
    metadata: sortedObject(channel.metadata),
  };
}

// Per-topic message counts and time bounds, and whether log times never went backwards.
class MessageTally {
  constructor() {
    this.counts = {};
    this.total = 0;
    this.inLogTimeOrder = true;
    this.last = undefined;
    this.first = undefined;
    this.messages = [];
  }
  add(topic, message) {
    this.counts[topic] = (this.counts[topic] ?? 0) + 1;
    this.total += 1;
    if (this.last !== undefined && message.logTime < this.last) this.inLogTimeOrder = false;
    if (this.first === undefined) this.first = message.logTime;
    this.last = message.logTime;
    if (listMessages) {
      this.messages.push({
        topic,
        sequence: message.sequence,
        log_time: message.logTime.toString(),
        publish_time: message.publishTime.toString(),
        data_hex: Buffer.from(message.data).toString("hex"),
      });
    }
  }
  toJSON() {
    return {
      message_counts: this.counts,
      message_total: this.total,
      in_log_time_order: this.inLogTimeOrder,
      first_log_time: this.first === undefined ? null : this.first.toString(),
      last_log_time: this.last === undefined ? null : this.last.toString(),
      ...(listMessages ? { messages: this.messages } : {}),
    };
  }
}

async function readIndexed(path) {
  const handle = await open(path, "r");
  try {
    const readable = {
      size: async () => BigInt((await handle.stat()).size),
      read: async (offset, size) => {
        const length = Number(size);
        const buffer = new Uint8Array(length);
        const { bytesRead } = await handle.read(buffer, 0, length, Number(offset));
        if (bytesRead !== length) throw new Error(`short read of ${length} bytes at ${offset}`);
        return buffer;
      },
    };
    const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
    const tally = new MessageTally();
    for await (const message of reader.readMessages()) {
      tally.add(reader.channelsById.get(message.channelId)?.topic ?? "?", message);
    }
    const metadata = [];
    for await (const record of reader.readMetadata()) {
      metadata.push({ name: record.name, metadata: sortedObject(record.metadata) });
    }
    const stats = reader.statistics;
    return {
      profile: reader.header.profile,
      library: reader.header.library,
      schemas: [...reader.schemasById.values()].map(describeSchema),
      channels: [...reader.channelsById.values()].map((c) =>
        describeChannel(c, reader.schemasById),
      ),
      ...tally.toJSON(),
      metadata,
      used_summary: true,
      chunk_indexes: reader.chunkIndexes.length,
      statistics:
        stats === undefined
          ? null
          : {
              message_count: Number(stats.messageCount),
              chunk_count: stats.chunkCount,
              metadata_count: stats.metadataCount,
              message_start_time: stats.messageStartTime.toString(),
              message_end_time: stats.messageEndTime.toString(),
            },
    };
  } finally {
    await handle.close();
  }
}

async function readStream(path) {
  const reader = new McapStreamReader({ validateCrcs: true, decompressHandlers });
  reader.append(await readFile(path));
  let header;
  const schemasById = new Map();
  const channelsById = new Map();
  const metadata = [];
  const tally = new MessageTally();
  let dataEnd = false;
  let footer = false;
  for (let record; (record = reader.nextRecord()); ) {
    switch (record.type) {
      case "Header":
        header = record;
        break;
      case "Schema":
        schemasById.set(record.id, record);
        break;
      case "Channel":
        channelsById.set(record.id, record);
        break;
      case "Message":
        tally.add(channelsById.get(record.channelId)?.topic ?? "?", record);
        break;
      case "Metadata":
        metadata.push({ name: record.name, metadata: sortedObject(record.metadata) });
        break;
      case "DataEnd":
        dataEnd = true;
        break;
      case "Footer":
        footer = true;
        break;
      default:
        break;
    }
  }
  if (!reader.done()) {
    throw new Error(`McapStreamReader stopped with ${reader.bytesRemaining()} bytes left`);
  }
  return {
    profile: header?.profile ?? null,
    library: header?.library ?? null,
    schemas: [...schemasById.values()].map(describeSchema),
    channels: [...channelsById.values()].map((c) => describeChannel(c, schemasById)),
    ...tally.toJSON(),
    metadata,
    used_summary: false,
    data_end: dataEnd,
    footer,
  };
}

const args = process.argv.slice(2);
if (args[0] === "--messages") {
  listMessages = true;
  args.shift();
}
const path = args[0];
if (path === undefined || args.length !== 1) {
  process.stderr.write("usage: node read_mcap.mjs [--messages] FILE.mcap\n");
  process.exit(64);
}
try {
  const indexed = await readIndexed(path);
  const stream = await readStream(path);
  process.stdout.write(JSON.stringify({ indexed, stream }) + "\n");
} catch (error) {
  process.stderr.write(`read_mcap.mjs: ${path}: ${error?.stack ?? error}\n`);
  process.exit(1);
}
