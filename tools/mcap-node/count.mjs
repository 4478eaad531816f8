// A second, independent MCAP reader for mapfocus's tests (tests/test_mcap.py):
// the TypeScript @mcap/core under node. Reads FILE twice -- record by record
// with McapStreamReader (every chunk decompressed with fzstd, CRCs checked),
// and through the summary's indexes with McapIndexedReader -- and prints the
// number of messages per channel topic as one JSON object (sorted by topic).
// Exits 1 if the two reads disagree, or if a message is not valid JSON.
//
//   node tools/mcap-node/count.mjs run.mcap   ->   {"/arena":1,"/log":812,...}
import { open, readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { decompress } from "fzstd";

const decompressHandlers = {
  zstd: (buffer, size) => decompress(buffer, new Uint8Array(Number(size))),
};
const decoder = new TextDecoder("utf-8", { fatal: true });

function sorted(counts) {
  return Object.fromEntries([...counts.entries()].sort(([a], [b]) => (a < b ? -1 : a > b ? 1 : 0)));
}

async function streamCounts(path) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(await readFile(path));
  const topics = new Map();
  const counts = new Map();
  for (let record; (record = reader.nextRecord()); ) {
    if (record.type === "Channel") {
      topics.set(record.id, record.topic);
      if (!counts.has(record.topic)) counts.set(record.topic, 0);
    } else if (record.type === "Message") {
      const topic = topics.get(record.channelId);
      JSON.parse(decoder.decode(record.data)); // every message is JSON
      counts.set(topic, counts.get(topic) + 1);
    }
  }
  if (!reader.done()) throw new Error(`${path}: the file ends before its footer`);
  return sorted(counts);
}

async function indexedCounts(path) {
  const handle = await open(path, "r");
  try {
    const readable = {
      size: async () => BigInt((await handle.stat()).size),
      read: async (offset, size) => {
        const buffer = new Uint8Array(Number(size));
        await handle.read(buffer, 0, Number(size), Number(offset));
        return buffer;
      },
    };
    const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
    const counts = new Map([...reader.channelsById.values()].map((c) => [c.topic, 0]));
    for await (const message of reader.readMessages()) {
      const topic = reader.channelsById.get(message.channelId).topic;
      counts.set(topic, counts.get(topic) + 1);
    }
    return sorted(counts);
  } finally {
    await handle.close();
  }
}

const path = process.argv[2];
if (!path) {
  console.error("usage: node count.mjs FILE.mcap");
  process.exit(2);
}
try {
  const stream = await streamCounts(path);
  const indexed = await indexedCounts(path);
  if (JSON.stringify(stream) !== JSON.stringify(indexed)) {
    console.error(`${path}: the stream and the index disagree: ${JSON.stringify(indexed)}`);
    process.exit(1);
  }
  console.log(JSON.stringify(stream));
} catch (err) {
  console.error(`${path}: ${err.message}`);
  process.exit(1);
}
