// Opens an MCAP file with the official @mcap/core McapIndexedReader alone (no fallback to a
// scan: the Footer, the Summary section, its Chunk Indexes and each Chunk's Message Index
// records must be there and right) and checks what an indexed file promises: the Statistics
// record's message and chunk counts and per-channel counts equal what the indexes give, and
// the messages come in log-time order. Prints one JSON object {profile, library,
// chunk_indexes, statistics, channels, metadata, message_counts, messages: [{topic, sequence,
// log_time, publish_time, data_hex}]} for tests/ground/log (helmtune-log recover).
// Usage: node check_indexed.mjs FILE.mcap   (exit 1 with the problem on stderr)
import { McapIndexedReader } from "@mcap/core";
import decompressLz4 from "@foxglove/wasm-lz4";
import * as zstd from "@foxglove/wasm-zstd";
import { open } from "node:fs/promises";

await zstd.isLoaded;
await decompressLz4.isLoaded;
const decompressHandlers = {
  zstd: (data, size) => zstd.decompress(data, Number(size)),
  lz4: (data, size) => decompressLz4(data, Number(size)),
};

function check(condition, what) {
  if (!condition) throw new Error(what);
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
    const stats = reader.statistics;
    check(stats !== undefined, "no Statistics record in the Summary section");
    check(
      reader.chunkIndexes.length === stats.chunkCount,
      `${reader.chunkIndexes.length} Chunk Index records, Statistics: ${stats.chunkCount} chunks`,
    );
    const messages = [];
    const counts = {};
    const perChannel = new Map();
    let last;
    for await (const message of reader.readMessages({ validateCrcs: true })) {
      const topic = reader.channelsById.get(message.channelId)?.topic;
      check(topic !== undefined, `message on channel ${message.channelId}, which has no record`);
      check(
        last === undefined || message.logTime >= last,
        `log time ${message.logTime} after ${last}: not in log-time order`,
      );
      last = message.logTime;
      counts[topic] = (counts[topic] ?? 0) + 1;
      perChannel.set(message.channelId, (perChannel.get(message.channelId) ?? 0n) + 1n);
      messages.push({
        topic,
        sequence: message.sequence,
        log_time: message.logTime.toString(),
        publish_time: message.publishTime.toString(),
        data_hex: Buffer.from(message.data).toString("hex"),
      });
    }
    check(
      BigInt(messages.length) === stats.messageCount,
      `${messages.length} messages through the indexes, Statistics says ${stats.messageCount}`,
    );
    for (const [channelId, count] of stats.channelMessageCounts) {
      const read = perChannel.get(channelId) ?? 0n;
      check(read === count, `channel ${channelId}: ${read} messages read, Statistics: ${count}`);
    }
    if (messages.length > 0) {
      check(
        BigInt(messages[0].log_time) === stats.messageStartTime &&
          BigInt(messages[messages.length - 1].log_time) === stats.messageEndTime,
        "Statistics' message start or end time differs from the messages'",
      );
    }
    const metadata = [];
    for await (const record of reader.readMetadata()) {
      metadata.push({ name: record.name, metadata: Object.fromEntries(record.metadata) });
    }
    return {
      profile: reader.header.profile,
      library: reader.header.library,
      chunk_indexes: reader.chunkIndexes.length,
      statistics: {
        message_count: Number(stats.messageCount),
        chunk_count: stats.chunkCount,
        channel_count: stats.channelCount,
        metadata_count: stats.metadataCount,
      },
      channels: [...reader.channelsById.values()].map((c) => ({
        id: c.id,
        topic: c.topic,
        schema_name: reader.schemasById.get(c.schemaId)?.name ?? "",
        message_encoding: c.messageEncoding,
      })),
      metadata,
      message_counts: counts,
      messages,
    };
  } finally {
    await handle.close();
  }
}

const args = process.argv.slice(2);
if (args.length !== 1) {
  process.stderr.write("usage: node check_indexed.mjs FILE.mcap\n");
  process.exit(64);
}
try {
  process.stdout.write(JSON.stringify(await readIndexed(args[0])) + "\n");
} catch (error) {
  process.stderr.write(`check_indexed.mjs: ${args[0]}: ${error?.stack ?? error}\n`);
  process.exit(1);
}
