// Reads run.mcap with @mcap/core's indexed reader (the summary, then the chunks) and draws
// the world frame from above: /map's route lines and obstacles, every */truth/pose as a
// track, /belief/pose as squares, /estimate/poses as the interval's three poses. When done
// #summary holds {topic: message count} and body[data-ready] is set (the test reads both).
import { McapIndexedReader } from "@mcap/core";

const COLOURS = ["#4fc3f7", "#ffb74d", "#81c784", "#e57373", "#ba68c8"];
const params = new URLSearchParams(location.search);
const file = params.get("file") ?? "/run.mcap";

function memoryReadable(bytes) {
  return { size: async () => BigInt(bytes.length),
           read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)) };
}

async function readRun(bytes) {
  const reader = await McapIndexedReader.Initialize({ readable: memoryReadable(bytes) });
  const run = { counts: {}, map: [], blocks: [], tracks: new Map(), belief: [], estimates: [],
                start: reader.statistics?.messageStartTime, end: reader.statistics?.messageEndTime };
  const decoder = new TextDecoder();
  for await (const m of reader.readMessages()) {
    const topic = reader.channelsById.get(m.channelId).topic;
    run.counts[topic] = (run.counts[topic] ?? 0) + 1;
    if (topic === "/can/frames" || topic.endsWith("/camera/image") || topic === "/tf") continue;
    const msg = JSON.parse(decoder.decode(m.data));
    if (topic === "/map") {
      for (const e of msg.entities) {
        for (const l of e.lines) run.map.push(...l.points);
        for (const c of e.cubes) run.blocks.push(c.pose.position);
      }
    } else if (topic.endsWith("/truth/pose")) {
      if (!run.tracks.has(topic)) run.tracks.set(topic, []);
      run.tracks.get(topic).push(msg.pose.position);
    } else if (topic === "/belief/pose") {
      run.belief.push(msg.pose.position);
    } else if (topic === "/estimate/poses") {
      run.estimates.push(msg.poses.map((p) => p.position));
    }
  }
  return run;
}

function draw(run) {
  const canvas = document.getElementById("view");
  const g = canvas.getContext("2d");
  const xs = run.map.map((p) => p.x), ys = run.map.map((p) => p.y);
  const [x0, x1, y0, y1] = [Math.min(...xs) - 0.5, Math.max(...xs) + 0.5, Math.min(...ys) - 0.5, Math.max(...ys) + 0.5];
  const scale = Math.min(canvas.width / (x1 - x0), canvas.height / (y1 - y0));
  const at = (p) => [(p.x - x0) * scale, (y1 - p.y) * scale];  // world Y up, canvas Y down
  g.lineCap = "round";
  g.strokeStyle = "#777"; g.lineWidth = 0.08 * scale;
  for (let i = 0; i + 1 < run.map.length; i += 2) {
    g.beginPath(); g.moveTo(...at(run.map[i])); g.lineTo(...at(run.map[i + 1])); g.stroke();
  }
  g.fillStyle = "#c62828";
  for (const b of run.blocks) { const [x, y] = at(b); g.fillRect(x - 0.15 * scale, y - 0.15 * scale, 0.3 * scale, 0.3 * scale); }
  const legend = [];
  [...run.tracks.entries()].forEach(([topic, track], i) => {
    g.strokeStyle = COLOURS[i % COLOURS.length]; g.lineWidth = 3;
    g.beginPath(); track.forEach((p, k) => (k ? g.lineTo(...at(p)) : g.moveTo(...at(p)))); g.stroke();
    legend.push(`<span style="color:${g.strokeStyle}">&#9644; ${topic} (${track.length} poses)</span>`);
  });
  g.strokeStyle = "#fff176"; g.lineWidth = 2;
  for (const p of run.belief) { const [x, y] = at(p); g.strokeRect(x - 7, y - 7, 14, 14); }
  g.fillStyle = "#f06292";
  for (const est of run.estimates) for (const p of est) { const [x, y] = at(p); g.beginPath(); g.arc(x, y, 6, 0, 2 * Math.PI); g.fill(); }
  if (run.belief.length) legend.push(`<span style="color:#fff176">&#9633; /belief/pose (${run.belief.length})</span>`);
  if (run.estimates.length) legend.push(`<span style="color:#f06292">&#9679; /estimate/poses (${run.estimates.length})</span>`);
  document.getElementById("legend").innerHTML = legend.join("");
}

try {
  const bytes = new Uint8Array(await (await fetch(file)).arrayBuffer());
  const run = await readRun(bytes);
  draw(run);
  const seconds = run.start !== undefined ? Number(run.end - run.start) / 1e9 : 0;
  document.getElementById("title").textContent =
    `${file}: ${Object.values(run.counts).reduce((a, b) => a + b, 0)} messages on ${Object.keys(run.counts).length} channels, ${seconds.toFixed(2)} s of bus time`;
  document.getElementById("summary").textContent = JSON.stringify(run.counts, null, 1);
} catch (e) {
  document.getElementById("title").textContent = `cannot read ${file}: ${e}`;
}
document.body.dataset.ready = "1";
