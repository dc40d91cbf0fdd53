// The operator console page: draws what the planning host publishes on /ws (map, snapshot,
// event, answer messages: planning_host/console/README.md) and sends commands to
// /api/command. Plain JS, no libraries, works offline. A fleet (planning_host fleet-serve
// --console: the map lists robots, a snapshot has one part per robot) is drawn every robot
// in its own colour; the buttons and keys are for the robot chosen in the robot selector.
// Every request but this page's files needs the console's token (console_server.hpp): it
// comes in the URL's fragment (#token=..., which the browser never sends to a server) or
// the token field, and goes out as the header X-Console-Token and, on the WebSocket, as
// the subprotocol rig-token.TOKEN. Text from the planning host goes in as text (textContent,
// text nodes), never as HTML: a robot's name is whatever fleet-serve was given. (innerHTML
// only ever empties an element here.)
"use strict";
const NS = "http://www.w3.org/2000/svg";
const $ = (id) => document.getElementById(id);
const DIR = { N: [0, -1], E: [1, 0], S: [0, 1], W: [-1, 0] };
const st = (s) => s ? `S(${s.x},${s.y},${s.dir})` : "-";
let mapInfo = null;
let layer = {};
let fleet = null;  // the map's robots [{name, node, colour}] when the page shows a fleet

// An HTML element with its class and children (strings become text nodes).
function h(tag, cls, ...children) {
  const e = document.createElement(tag);
  if (cls) e.className = cls;
  for (const c of children) e.append(c);
  return e;
}

function swatch(colour) {
  const s = h("span", "swatch");
  s.style.background = colour;
  return s;
}

function el(tag, attrs, parent) {
  const e = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

function drawMap(m) {
  mapInfo = m;
  const svg = $("map");
  svg.innerHTML = "";
  svg.setAttribute("viewBox", `-0.5 -0.5 ${m.width} ${m.height}`);
  const base = el("g", {}, svg);
  for (const [x, y] of m.routes) {
    const r = el("rect", { x: x - 0.45, y: y - 0.45, width: 0.9, height: 0.9, fill: "#ccc", "data-cell": `${x},${y}` }, base);
    r.addEventListener("click", (ev) => send(`${ev.shiftKey ? "unblock" : "block"} ${x},${y}`));
  }
  for (const [x, y] of m.decision_points) el("rect", { x: x - 0.3, y: y - 0.3, width: 0.6, height: 0.6, fill: "#888", "pointer-events": "none" }, base);
  for (const name of ["blocked", "world", "estimate", "plan", "goal", "robot", "truth"]) layer[name] = el("g", { id: "layer-" + name, "pointer-events": "none" }, svg);
  fleet = m.robots || null;
  $("single").hidden = !!fleet;
  $("fleet").hidden = !fleet;
  const sel = $("robot-select");
  sel.hidden = !fleet;
  if (fleet && sel.options.length !== fleet.length) {
    sel.innerHTML = "";
    for (const r of fleet) { const o = document.createElement("option"); o.value = o.textContent = r.name; sel.appendChild(o); }
    $("command").placeholder = `${fleet[0].name}: goal 3,9,E · ${fleet[0].name}: pause · block 9,9 (every robot's model)`;
  }
}

// The buttons' and keys' commands name the chosen robot in a fleet.
const forRobot = (line) => fleet ? `${$("robot-select").value}: ${line}` : line;

function arrow(g, s, color, id) {
  const [dx, dy] = DIR[s.dir];
  el("circle", { cx: s.x, cy: s.y, r: 0.42, fill: color, id, "data-state": `${s.x},${s.y},${s.dir}` }, g);
  el("line", { x1: s.x, y1: s.y, x2: s.x + dx * 0.6, y2: s.y + dy * 0.6, stroke: "#000", "stroke-width": 0.12 }, g);
}

// The simulator's true pose (when the robot offers it): a hollow magenta ring with its
// heading, labelled "truth" — what the planner cannot know, never mixed with its belief.
function drawTruth(t, colour = "#c0c", name = "") {
  if (!t) return;
  $("legend-truth").hidden = false;
  const g = el("g", { id: name ? "truth-" + name : "truth" }, layer.truth);
  el("circle", { cx: t.x, cy: t.y, r: 0.55, fill: "none", stroke: colour, "stroke-width": 0.14 }, g);
  el("line", { x1: t.x, y1: t.y, x2: t.x + Math.cos(t.theta_rad) * 0.8, y2: t.y - Math.sin(t.theta_rad) * 0.8,
               stroke: colour, "stroke-width": 0.14 }, g);
  const label = el("text", { x: t.x + 0.6, y: t.y - 0.6, "font-size": 0.8, fill: colour }, g);
  label.textContent = name ? `${name} truth` : "truth";
}

// The real world's edits (when the robot offers them): dashed magenta outlines on the map,
// the truth's colour, and a list in the "world" panel — never mixed with the planner's model.
function drawWorld(w) {
  $("legend-world").hidden = !w;
  $("world-panel").hidden = !w;
  $("world").innerHTML = "";
  if (!w) return;
  for (const e of w.edits) {
    const side = e.kind === "obstacle" ? e.side_cells : 0.9;
    el("rect", { x: e.x - side / 2, y: e.y - side / 2, width: side, height: side, fill: e.kind === "obstacle" ? "#c0c" : "none",
                 "fill-opacity": 0.25, stroke: "#c0c", "stroke-width": 0.1, "stroke-dasharray": "0.2 0.1",
                 "data-world": `${e.kind} ${e.x},${e.y}` }, layer.world);
    const li = document.createElement("li");
    li.dataset.kind = e.kind;
    li.textContent = e.kind === "obstacle" ? `obstacle at (${e.x},${e.y}), ${e.side_m} m square` :
      e.kind === "vanish" ? `line of (${e.x},${e.y}) has vanished` : `route at (${e.x},${e.y}) the map lacks`;
    $("world").appendChild(li);
  }
  if (!w.edits.length) { const li = document.createElement("li"); li.textContent = "the plain map: no edits"; $("world").appendChild(li); }
  if (w.dropped) { const li = document.createElement("li"); li.textContent = `${w.dropped} more not shown`; $("world").appendChild(li); }
}

function drawSnapshot(s) {
  if (mapInfo && s.robots) return drawFleet(s);
  if (!mapInfo || !s.planner) return;
  const p = s.planner;
  for (const g of Object.values(layer)) g.innerHTML = "";
  $("legend-truth").hidden = true;
  drawBlocked(s.history);
  if (p.estimate) {
    const e = p.estimate, lo = e.low, hi = e.high;
    el("rect", { x: Math.min(lo.x, hi.x) - 0.45, y: Math.min(lo.y, hi.y) - 0.45, width: Math.abs(hi.x - lo.x) + 0.9,
                 height: Math.abs(hi.y - lo.y) + 0.9, fill: "#fc0", opacity: 0.7, id: "estimate" }, layer.estimate);
  }
  const pts = s.route.map((q) => `${q.x},${q.y}`).join(" ");
  if (s.route.length > 1) el("polyline", { points: pts, fill: "none", stroke: "#39f", "stroke-width": 0.25, id: "plan" }, layer.plan);
  el("rect", { x: p.goal.x - 0.5, y: p.goal.y - 0.5, width: 1, height: 1, fill: "none", stroke: "#2a7a3a", "stroke-width": 0.15 }, layer.goal);
  arrow(layer.robot, p.present, "#e60", "robot");
  drawTruth(s.truth);
  drawWorld(s.world);

  $("status").textContent = `${p.status} · ${st(p.present)} → ${st(p.goal)}`;
  $("paused").hidden = !p.paused;
  $("planner").innerHTML = "";
  const rows = [["present (belief)", st(p.present)], ["goal", st(p.goal)], ["status", p.status + (p.unreachable_reason ? ": " + p.unreachable_reason : "")],
    ["mode", p.mode], ["criterion", p.criterion], ["rules", p.rules.join(", ")], ["plan complete", p.plan_complete],
    ["estimate", p.estimate ? p.estimate.text : "-"], ["hand-over", p.paused ? "paused" : "on"]];
  const t = document.createElement("table");
  for (const [k, v] of rows) { const tr = t.insertRow(); tr.insertCell().textContent = k; tr.insertCell().textContent = v; }
  $("planner").appendChild(t);

  fillDeqE($("deqe").tBodies[0], s.deq_e);
  fillDeqP($("deqp"), s.deq_p, s.deq_p.length);
  fillHistory(s.history);
  drawQuestion(p.question);
  $("link").textContent = linkText(s.link) + " · " + consoleText(s.console);
}

function drawBlocked(history) {
  for (const h of history) el("rect", { x: h.cell[0] - 0.45, y: h.cell[1] - 0.45, width: 0.9, height: 0.9, fill: "#000" }, layer.blocked);
}

function fillDeqE(body, deqE) {
  body.innerHTML = "";
  for (const e of deqE) {
    const tr = body.insertRow();
    tr.className = e.status;
    tr.dataset.id = e.id;
    for (const v of [e.id, st(e.state), e.action, st(e.target), e.status]) tr.insertCell().textContent = v;
  }
}

function fillDeqP(div, deqP, shown) {
  div.innerHTML = "";
  for (const n of deqP.slice(0, shown)) {
    const d = document.createElement("div");
    d.className = "deqp-node";
    const untried = n.untried.map((u) => `${u.rule}→${st(u.reached)} [${u.score.join(",")}]`).join("; ");
    d.textContent = `${st(n.state)}${n.chosen ? " —" + n.chosen.action + "→ " + st(n.chosen.reached) : ""}` +
      `${n.deq_e_id ? " (DEQ_E #" + n.deq_e_id + ")" : ""}${n.retracting ? " retracting" : ""}${untried ? " · untried: " + untried : ""}`;
    div.appendChild(d);
  }
}

function fillHistory(history) {
  $("history").innerHTML = "";
  for (const h of history) {
    const li = document.createElement("li");
    li.textContent = `(${h.cell[0]},${h.cell[1]}) impassable — ${h.source}, ${h.reason}, from ${st(h.from)} along [${h.along[0]},${h.along[1]}]`;
    $("history").appendChild(li);
  }
}

function consoleText(c) {
  return `console clients ${c.clients}, dropped ${c.dropped}, refused requests ${c.refused}`;
}

function linkText(l) {
  const errs = l.errors ? Object.entries(l.errors).map(([k, v]) => `${k} ${v}`).join(", ") : "";
  return l.state === "none" ? "no link" :
    `${l.state} · epochs ${l.epoch}/${l.peer_epoch} · ${l.fps_sent.toFixed(0)} frames/s out, ${l.fps_received.toFixed(0)} in · ` +
    `${l.frames_retransmitted} retransmitted · up ${l.link_up}, down ${l.link_down}, peer restarts ${l.peer_restarts}` +
    ` · errors: ${errs || "none"}`;
}

// A fleet's snapshot: every robot in its colour on the map (belief, route, goal, truth),
// the fleet's table (step, phase, who waits for whom), and per robot its DEQ_E, the top of
// its DEQ_P and its node's link.
function drawFleet(s) {
  for (const g of Object.values(layer)) g.innerHTML = "";
  $("legend-truth").hidden = true;
  drawBlocked(s.fleet.history);
  let world = null;
  for (const r of s.robots) {
    const p = r.robot.planner;
    const pts = r.robot.route.map((q) => `${q.x},${q.y}`).join(" ");
    if (r.robot.route.length > 1)
      el("polyline", { points: pts, fill: "none", stroke: r.colour, "stroke-width": 0.25, "stroke-opacity": 0.7, id: "plan-" + r.name }, layer.plan);
    el("rect", { x: p.goal.x - 0.5, y: p.goal.y - 0.5, width: 1, height: 1, fill: "none", stroke: r.colour, "stroke-width": 0.15,
                 id: "goal-" + r.name }, layer.goal);
    arrow(layer.robot, p.present, r.colour, "robot-" + r.name);
    const label = el("text", { x: p.present.x + 0.5, y: p.present.y + 0.9, "font-size": 0.8, fill: r.colour }, layer.robot);
    label.textContent = r.name;
    drawTruth(r.robot.truth, r.colour, r.name);
    world = world || r.robot.world;
  }
  drawWorld(world);
  const f = s.fleet;
  const paused = s.robots.filter((r) => r.robot.planner.paused).map((r) => r.name);
  $("status").textContent = `${s.robots.length} robots · fleet plan ${f.plans}` +
    (f.replan_due ? " · re-plan due" : "") + (f.finished ? " · finished" : "") + (f.unreachable_reason ? ` · ${f.unreachable_reason}` : "");
  $("paused").hidden = !paused.length;
  $("paused").textContent = `hand-over paused: ${paused.join(", ")}`;
  const t = document.createElement("table");
  const head = t.insertRow();
  for (const h of ["robot", "present (belief)", "goal", "fleet step", "phase", "waits for", "hand-over"]) head.insertCell().textContent = h;
  for (const r of s.robots) {
    const p = r.robot.planner, q = r.fleet;
    const tr = t.insertRow();
    tr.dataset.robot = r.name;
    tr.insertCell().append(swatch(r.colour), `${r.name} (node ${r.node})`);
    const step = q.current ? `${q.step}/${q.steps}: ${q.current.motion} ${st(q.current.from)} → ${st(q.current.to)}` : `${q.step}/${q.steps}`;
    const waits = q.waits_for.map((w) => `${w.robot}#${w.step}`).join(", ");
    for (const v of [st(p.present), q.goal, step, q.at_goal ? "at goal" : q.phase, waits || "-", p.paused ? "paused" : "on"]) tr.insertCell().textContent = v;
    tr.cells[5].className = "waits";
  }
  $("fleet-table").innerHTML = "";
  $("fleet-table").appendChild(t);
  const box = $("fleet-robots");
  for (const r of s.robots) {
    let d = $("fleet-robot-" + r.name);
    if (!d) {
      d = document.createElement("div");
      d.id = "fleet-robot-" + r.name;
      d.className = "fleet-robot";
      d.style.borderLeftColor = r.colour;
      const table = h("table", "deqe", h("thead", "", h("tr", "", ...["id", "state", "action", "target", "status"].map((t) => h("th", "", t)))),
                      h("tbody", ""));
      d.append(h("h3", "", swatch(r.colour), `${r.name}: DEQ_E — handed actions`), table,
               h("h3", "", `${r.name}: DEQ_P — top`), h("div", "deqp"), h("p", "link hint"));
      box.appendChild(d);
    }
    fillDeqE(d.querySelector("tbody"), r.robot.deq_e);
    fillDeqP(d.querySelector(".deqp"), r.robot.deq_p, 3);
    d.querySelector(".link").textContent = `link (node ${r.node}): ` + linkText(r.robot.link) + (r.fleet.in_conflict ? " · NODE CLAIMED TWICE" : "");
  }
  fillHistory(f.history);
  drawQuestion(null);
  $("link").textContent = consoleText(s.console) + ` · fleet: ${f.steps_started} steps started, ` +
    `${f.waits_for_others} waits for another robot, ${f.findings_shared} findings shared`;
}

// An open question (--ask-operator): one button per candidate answer, each sending
// `answer N CHOICE`. Rebuilt only when the question changes, so a click is not lost.
function drawQuestion(q) {
  const box = $("question");
  box.hidden = !q;
  if (!q) { box.dataset.id = ""; return; }
  if (box.dataset.id === String(q.id)) return;
  box.dataset.id = q.id;
  $("question-id").textContent = `(question ${q.id}, ${q.kind})`;
  $("question-text").textContent = q.text;
  $("question-auto").textContent = q.automatic;
  const c = $("question-choices");
  c.innerHTML = "";
  for (const choice of q.choices) {
    const b = document.createElement("button");
    b.type = "button";
    b.textContent = choice;
    b.dataset.choice = choice;
    b.onclick = () => send(`answer ${q.id} ${choice}`);
    c.appendChild(b);
  }
}

function addEvent(m) {
  const li = document.createElement("li");
  li.value = m.seq;
  li.textContent = m.robot ? `[${m.robot}] ${m.text}` : m.text;
  li.dataset.type = m.event.type;
  if (m.robot) li.dataset.robot = m.robot;
  const list = $("events");
  list.insertBefore(li, list.firstChild);
  while (list.children.length > 300) list.removeChild(list.lastChild);
}

function showAnswer(ok, text) {
  const a = $("answer");
  a.className = "answer " + (ok ? "ok" : "refused");
  a.textContent = (ok ? "accepted: " : "refused: ") + text;
}

async function send(line) {
  const headers = { "Content-Type": "text/plain", "X-Console-Token": $("token").value.trim() };
  try {
    const r = await fetch("/api/command", { method: "POST", headers, body: line });
    const j = await r.json();
    if (j.error) showAnswer(false, `${line}: ${j.error}`);
    else showAnswer(j.accepted, `${j.command}: ${j.text}`);
  } catch (e) {
    showAnswer(false, `${line}: ${e}`);
  }
}

function connect() {
  const token = $("token").value.trim();
  let ws;
  try {
    ws = new WebSocket(`ws://${location.host}/ws`, ["rig-console", "rig-token." + token]);
  } catch (e) {  // a token that cannot be a subprotocol name (no console takes one)
    $("conn").textContent = `cannot connect: ${e.message}`;
    $("conn").className = "badge down";
    $("token").onchange = connect;
    return;
  }
  ws.onopen = () => { $("conn").textContent = "live"; $("conn").className = "badge up"; };
  ws.onclose = () => {
    // The console refuses an upgrade without its token: say what to do, and try again.
    $("conn").textContent = token ? "disconnected" : "no token: open the URL tools/demo printed (…/#token=…)";
    $("conn").className = "badge down";
    setTimeout(connect, 1000);
  };
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === "map") drawMap(m);
    else if (m.type === "snapshot") drawSnapshot(m);
    else if (m.type === "event") addEvent(m);
    else if (m.type === "answer") showAnswer(m.accepted, `${m.command}: ${m.text}`);
  };
}

$("pause").onclick = () => send(forRobot("pause"));
$("resume").onclick = () => send(forRobot("resume"));
$("cancel").onclick = () => send(forRobot("cancel"));
$("mode").onclick = () => send(forRobot("mode " + $("mode-select").value));
$("controls").onsubmit = (ev) => { ev.preventDefault(); const c = $("command").value.trim(); if (c) send(c); };
document.addEventListener("keydown", (ev) => {
  if (ev.target.tagName === "INPUT" || ev.target.tagName === "SELECT") return;
  if (ev.key === "p") send(forRobot("pause"));
  if (ev.key === "r") send(forRobot("resume"));
});
const m = /token=([^&]+)/.exec(location.hash);
if (m) $("token").value = decodeURIComponent(m[1]);
connect();
