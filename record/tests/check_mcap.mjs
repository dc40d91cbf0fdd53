// check_mcap: reads run.mcap with MCAP's own TypeScript reader (@mcap/core), streamed with
// every CRC checked and again through its summary (the way a viewer seeks), and holds it to
// the run it came from:
//   - the channels are exactly those expected (--topics), each on its schema, schema
//     encoding "jsonschema", message encoding "json", every message parsing as JSON;
//   - the Statistics and the chunk indexes agree with the messages read;
//   - /can/frames equals candump.log frame for frame: count, order, bus timestamp (the
//     log's microseconds), id, flags and data bytes, in the log's order (sequence = line).
// usage: node check_mcap.mjs --mcap FILE --candump FILE --topics T1,T2,... [--min-chunks N]
// Prints "check_mcap: N passed, N failed"; exit status 1 when anything failed.
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { readFileSync } from "node:fs";
import { parseArgs } from "node:util";

const { values: args } = parseArgs({
  options: {
    mcap: { type: "string" }, candump: { type: "string" }, topics: { type: "string" },
    "min-chunks": { type: "string", default: "1" },
  },
});
for (const required of ["mcap", "candump", "topics"]) {
  if (!args[required]) { console.error(`check_mcap: --${required} is required`); process.exit(2); }
}

let passed = 0, failed = 0;
function check(ok, what) {
  if (ok) { passed++; } else { failed++; console.log(`FAIL: ${what}`); }
}

const SCHEMAS = {
  "/map": "foxglove.SceneUpdate", "/routes": "foxglove.SceneUpdate", "/deq": "rig.DeqSnapshot",
  "/belief/pose": "foxglove.PoseInFrame", "/estimate/poses": "foxglove.PosesInFrame",
  "/tf": "foxglove.FrameTransform", "/log": "foxglove.Log", "/can/frames": "rig.CanFrame",
};
function expectedSchema(topic) {
  if (SCHEMAS[topic]) return SCHEMAS[topic];
  if (topic.endsWith("/truth/pose")) return "foxglove.PoseInFrame";
  if (topic.endsWith("/camera/image")) return "foxglove.RawImage";
  return undefined;
}

// candump -L lines: "(SECONDS.MICROS) IFACE ID#DATA" or "ID##FDATA" [T|R].
function readCandump(path) {
  const frames = [];
  for (const line of readFileSync(path, "utf8").split("\n")) {
    if (!line.trim()) continue;
    const m = /^\((\d+)\.(\d{6})\) (\S+) ([0-9A-Fa-f]+)#(#([0-9A-Fa-f]))?([0-9A-Fa-f]*|R\d*)( [TR])?$/.exec(line);
    if (!m) throw new Error(`${path}: unreadable line: ${line}`);
    const data = m[7].startsWith("R") ? [] : (m[7].match(/../g) ?? []).map((h) => parseInt(h, 16));
    frames.push({ t_ns: BigInt(m[1]) * 1000000000n + BigInt(m[2]) * 1000n, iface: m[3],
                  idText: m[4], fd: m[5] !== undefined, flags: m[6] ? parseInt(m[6], 16) : 0, data });
  }
  return frames;
}

const bytes = readFileSync(args.mcap);
// 1. Streamed, CRCs checked.
const stream = new McapStreamReader({ validateCrcs: true });
stream.append(new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength));
const schemas = new Map(), channels = new Map(), messages = [];
for (let r; (r = stream.nextRecord()); ) {
  if (r.type === "Schema") schemas.set(r.id, r);
  else if (r.type === "Channel") channels.set(r.id, r);
  else if (r.type === "Message") messages.push(r);
}
check(stream.done(), "the stream reader reached the footer");

const topics = [...channels.values()].map((c) => c.topic).sort();
const want = args.topics.split(",").sort();
check(JSON.stringify(topics) === JSON.stringify(want), `channels ${topics} are ${want}`);
for (const c of channels.values()) {
  const s = schemas.get(c.schemaId);
  check(s && s.name === expectedSchema(c.topic), `${c.topic}: schema ${s?.name} is ${expectedSchema(c.topic)}`);
  check(s && s.encoding === "jsonschema", `${c.topic}: schema encoding ${s?.encoding}`);
  check(c.messageEncoding === "json", `${c.topic}: message encoding ${c.messageEncoding}`);
  let schemaJson;
  try { schemaJson = JSON.parse(new TextDecoder().decode(s.data)); } catch { schemaJson = undefined; }
  check(schemaJson?.title === s?.name && schemaJson?.type === "object", `${c.topic}: schema is a JSON Schema titled ${s?.name}`);
}
const perTopic = new Map();
let badJson = 0;
for (const m of messages) {
  const topic = channels.get(m.channelId).topic;
  try { m.json = JSON.parse(new TextDecoder().decode(m.data)); } catch { badJson++; }
  perTopic.set(topic, (perTopic.get(topic) ?? 0) + 1);
}
check(badJson === 0, `${badJson} messages are not JSON`);
for (const t of want) check((perTopic.get(t) ?? 0) > 0, `${t} has messages`);

// 2. Through the summary, as a viewer seeks.
const indexed = await McapIndexedReader.Initialize({
  readable: { size: async () => BigInt(bytes.length),
              read: async (offset, size) => new Uint8Array(bytes.buffer, bytes.byteOffset + Number(offset), Number(size)) },
});
check(indexed.statistics?.messageCount === BigInt(messages.length), `Statistics.messageCount ${indexed.statistics?.messageCount} = ${messages.length}`);
check(indexed.chunkIndexes.length >= Number(args["min-chunks"]), `${indexed.chunkIndexes.length} chunks >= ${args["min-chunks"]}`);
check(indexed.channelsById.size === channels.size, "the summary has every channel");
let seen = 0, previous = -1n, ordered = true;
for await (const m of indexed.readMessages({ validateCrcs: true })) {
  seen++;
  if (m.logTime < previous) ordered = false;
  previous = m.logTime;
}
check(seen === messages.length, `readMessages gave ${seen} of ${messages.length}`);
check(ordered, "readMessages gave them in log-time order");

// 3. The CAN channel is candump.log, frame for frame.
const log = readCandump(args.candump);
const can = messages.filter((m) => channels.get(m.channelId).topic === "/can/frames");
check(can.length === log.length, `/can/frames has ${can.length} messages, candump.log ${log.length} frames`);
let mismatches = 0;
for (let i = 0; i < Math.min(can.length, log.length); i++) {
  const m = can[i], f = log[i], j = m.json;
  const same = m.sequence === i && m.logTime === f.t_ns && BigInt(j.timestamp.sec) * 1000000000n + BigInt(j.timestamp.nsec) === f.t_ns &&
    j.id === (parseInt(f.idText, 16) & 0x1fffffff) && j.extended === (f.idText.length === 8 && !j.error) &&
    // flags: candump's flags digit as it is (BRS 1, ESI 2, FDF 4 on Linux's FD frames).
    j.fd === f.fd && j.flags === f.flags && (j.brs ? 1 : 0) + (j.esi ? 2 : 0) === (f.flags & 3) &&
    j.interface === f.iface &&
    JSON.stringify(j.data) === JSON.stringify(f.data);
  if (!same && mismatches++ < 5) console.log(`frame ${i}: ${JSON.stringify(j)} at ${m.logTime} is not ${JSON.stringify(f, (k, v) => (typeof v === "bigint" ? v.toString() : v))}`);
}
check(mismatches === 0, `${mismatches} CAN messages differ from candump.log`);
console.log(`check_mcap: ${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
