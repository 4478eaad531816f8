// The mapfocus replay page: draws a run served by mapfocus.viz.replay.server.
// Plain JS, no library, nothing fetched from another host (it works offline).
// Every drawn thing carries data attributes in arena metres (data-x, data-y,
// data-behaviour, data-object, data-status, ...) so a test can read what is shown.
"use strict";

const NS = "http://www.w3.org/2000/svg";
const TYPE_COLOURS = ["#0072b2", "#009e73", "#cc79a7", "#56b4e9", "#d55e00", "#f0e442", "#999999"];
const OBJECT_COLOURS = { item: "#e69f00", robot: "#0072b2", home: "#2ca02c", intention: "#cc79a7",
                         communication: "#56b4e9", obstacle: "#666666" };
const S = { info: null, header: null, frames: [], times: [], decisions: [], events: [],
            index: 0, playing: false, speed: 1, robot: null, follow: true, live: false,
            done: false, simT: 0, lastWall: 0, stateTimer: null, stateAsked: null,
            decisionsShown: 0, eventsShown: 0, dtimes: [] };
window.mapfocusReplay = S;

const $ = (id) => document.getElementById(id);
function el(tag, attrs, parent) {
  const e = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs || {})) if (v !== undefined) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}
async function getJSON(url) {
  const r = await fetch(url, { cache: "no-store" });
  if (!r.ok) throw new Error(`${url}: ${r.status}`);
  return r.json();
}
function bisectRight(a, x) { // the number of a's values <= x
  let lo = 0, hi = a.length;
  while (lo < hi) { const m = (lo + hi) >> 1; if (a[m] <= x + 1e-9) lo = m + 1; else hi = m; }
  return lo;
}
const fmt = (t) => Number(t).toFixed(2);

// -- the arena ----------------------------------------------------------------------------
let W = 10, H = 10;
const sy = (y) => H - y; // SVG's y grows downwards; the arena's upwards
const robotNodes = new Map();
const itemNodes = new Map();

function buildArena() {
  const h = S.header, svg = $("arena");
  W = h.arena.width; H = h.arena.height;
  svg.setAttribute("viewBox", `-0.2 -0.2 ${W + 0.4} ${H + 0.4}`);
  for (const p of ["world-model", "focused-map"]) $(p).setAttribute("viewBox", `-0.2 -0.2 ${W + 0.4} ${H + 0.4}`);
  const [x0, y0, x1, y1] = h.arena.home;
  for (const target of [svg, $("world-model"), $("focused-map")]) {
    el("rect", { class: "home", id: target === svg ? "home" : undefined, x: x0, y: sy(y1),
                 width: x1 - x0, height: y1 - y0, "data-x0": x0, "data-y0": y0, "data-x1": x1,
                 "data-y1": y1 }, target);
    el("rect", { class: "wall", x: 0, y: 0, width: W, height: H }, target);
  }
  const label = el("text", { class: "home-label", x: x0 + 0.05, y: sy(y0) - 0.08 }, svg);
  label.textContent = "home";
  S.layerItems = el("g", { id: "items" }, svg);
  S.layerRobots = el("g", { id: "robots" }, svg);
  const types = [...new Set(h.robots.map((r) => r.type || ""))].sort();
  S.colours = Object.fromEntries(types.map((t, i) => [t, TYPE_COLOURS[i % TYPE_COLOURS.length]]));
  S.radius = Object.fromEntries(h.robots.map((r) => [r.id, r.radius || 0.15]));
  S.types = Object.fromEntries(h.robots.map((r) => [r.id, r.type || ""]));
  const select = $("robot-select");
  for (const r of h.robots) {
    const o = document.createElement("option"); o.value = r.id; o.textContent = r.id;
    select.appendChild(o);
  }
  $("title").textContent = `${h.scenario || "run"}: ${h.robots.length} robots, seed ${h.seed}`;
}

function robotNode(id) {
  let g = robotNodes.get(id);
  if (g) return g;
  const r = S.radius[id] || 0.15;
  g = el("g", { class: "robot", "data-robot": id, id: `robot-${id}` }, S.layerRobots);
  el("circle", { r, cx: 0, cy: 0, fill: S.colours[S.types[id]] || "#999" }, g);
  el("line", { class: "heading", x1: 0, y1: 0, x2: r * 1.6, y2: 0 }, g);
  el("path", { class: "stop-mark", d: `M${-r} ${-r}L${r} ${r}M${-r} ${r}L${r} ${-r}` }, g);
  g.label = el("text", { class: "robot-label", "data-label": id }, S.layerRobots);
  g.addEventListener("click", () => chooseRobot(id));
  robotNodes.set(id, g);
  return g;
}

function drawFrame(f) {
  const stopped = new Set(f.stopped || []);
  const seen = new Set();
  for (const row of f.robots) {
    const [id, x, y, heading, held, behaviour] = row;
    const g = robotNode(id); seen.add(id);
    g.setAttribute("transform", `translate(${x} ${sy(y)}) rotate(${-heading * 180 / Math.PI})`);
    g.dataset.x = x; g.dataset.y = y; g.dataset.heading = heading;
    g.dataset.behaviour = behaviour || ""; g.dataset.holding = held || "";
    g.dataset.stopped = stopped.has(id) ? "true" : "false";
    g.classList.toggle("stopped", stopped.has(id));
    g.classList.toggle("chosen", id === S.robot);
    const left = x > W - 3.5; // near the right wall the label goes to the robot's left
    g.label.setAttribute("x", x + (left ? -1 : 1) * ((S.radius[id] || 0.15) + 0.04));
    g.label.setAttribute("text-anchor", left ? "end" : "start");
    g.label.setAttribute("y", sy(y) - 0.12);
    g.label.textContent = `${id} ${behaviour || ""}${stopped.has(id) ? " (stopped)" : ""}`;
  }
  for (const [id, g] of robotNodes) if (!seen.has(id)) { g.remove(); g.label.remove(); robotNodes.delete(id); }
  const items = new Set();
  const pos = Object.fromEntries(f.robots.map((r) => [r[0], r]));
  for (const [id, x, y, holder] of f.items) {
    items.add(id);
    let n = itemNodes.get(id);
    if (!n) {
      n = { link: el("line", { class: "link" }, S.layerItems),
            support: el("circle", { class: "support", r: S.header.support_radius || 1 }, S.layerItems),
            disc: el("circle", { class: "item", r: S.header.item_radius || 0.1, "data-item": id }, S.layerItems) };
      itemNodes.set(id, n);
    }
    n.disc.setAttribute("cx", x); n.disc.setAttribute("cy", sy(y));
    n.disc.dataset.x = x; n.disc.dataset.y = y; n.disc.dataset.holder = holder || "";
    n.disc.classList.toggle("held", !!holder);
    const h = holder && pos[holder];
    n.link.style.display = h ? "" : "none"; n.support.style.display = h ? "" : "none";
    if (h) {
      n.link.setAttribute("x1", x); n.link.setAttribute("y1", sy(y));
      n.link.setAttribute("x2", h[1]); n.link.setAttribute("y2", sy(h[2]));
      n.support.setAttribute("cx", x); n.support.setAttribute("cy", sy(y));
    }
  }
  for (const [id, n] of itemNodes) if (!items.has(id)) { n.disc.remove(); n.link.remove(); n.support.remove(); itemNodes.delete(id); }
  const census = {};
  for (const row of f.robots) census[row[5] || "-"] = (census[row[5] || "-"] || 0) + 1;
  $("census").textContent = Object.entries(census).sort().map(([b, n]) => `${b}: ${n}`).join("   ");
  $("delivered").textContent = `delivered ${f.delivered ?? 0} / ${S.header.items ?? "?"}`;
}

// -- time -------------------------------------------------------------------------------
function show(index) {
  if (!S.frames.length) return;
  index = Math.max(0, Math.min(index, S.frames.length - 1));
  S.index = index;
  const f = S.frames[index];
  drawFrame(f);
  const svg = $("arena");
  svg.dataset.index = index; svg.dataset.t = f.t;
  $("time").dataset.t = f.t;
  $("time").textContent = `t = ${fmt(f.t)} s` + (S.live ? ` of ${fmt(S.times[S.times.length - 1])} s` : "");
  $("slider").value = index;
  followLogs(f.t);
  askState();
}

function addFrames(frames) {
  for (const f of frames) { S.frames.push(f); S.times.push(f.t);
    for (const e of f.events || []) addEvent(f.t, e); }
  $("slider").max = Math.max(0, S.frames.length - 1);
}

function tickPlay(now) {
  if (!S.playing) return;
  const dt = (now - S.lastWall) / 1000; S.lastWall = now;
  S.simT += dt * S.speed;
  const last = S.times.length - 1;
  if (S.simT >= S.times[last]) {
    S.simT = S.times[last];
    if (!S.live || S.done) setPlaying(false);
  }
  show(Math.max(0, bisectRight(S.times, S.simT) - 1));
  if (S.playing) requestAnimationFrame(tickPlay);
}
function setPlaying(on) {
  S.playing = on;
  $("play").innerHTML = on ? "&#10074;&#10074; pause" : "&#9654; play";
  $("play").dataset.playing = on ? "true" : "false";
  if (on) {
    if (S.index >= S.frames.length - 1 && (!S.live || S.done)) S.index = 0;
    S.simT = S.times[S.index] || 0; S.lastWall = performance.now(); S.follow = false;
    requestAnimationFrame(tickPlay);
  }
}

// -- logs that follow the slider --------------------------------------------------------
function addDecision(d) {
  const li = document.createElement("li");
  li.dataset.t = d.t; li.dataset.robot = d.robot; li.dataset.behaviour = d.behaviour || "";
  const conds = Object.entries(d.conditions || {}).map(([k, v]) => `${k}=${v}`).join(" ");
  li.textContent = `${fmt(d.t)} ${d.robot} ${d.state || ""} -> ${d.behaviour || "-"}` +
    `${d.role ? "@" + d.role : ""} (rule ${d.rule ?? "-"}${d.fired ? ", " + d.fired : ""}) ${conds}`;
  li.classList.add("future");
  $("decisions").appendChild(li);
  S.decisions.push(d); S.dtimes.push(d.t);
}
function addEvent(t, text) {
  const li = document.createElement("li");
  li.dataset.t = t; li.textContent = `${fmt(t)} ${text}`;
  li.classList.toggle("fault", text.startsWith("fault ") || text.startsWith("stop"));
  li.classList.add("future");
  $("events").appendChild(li);
  S.events.push(t);
}
function reveal(list, times, shown, t) {
  const n = bisectRight(times, t);
  const items = list.children;
  for (let i = Math.min(shown, n); i < Math.max(shown, n); i++) items[i].classList.toggle("future", i >= n);
  return n;
}
function followLogs(t) {
  S.decisionsShown = reveal($("decisions"), S.dtimes, S.decisionsShown, t);
  S.eventsShown = reveal($("events"), S.events, S.eventsShown, t);
  // the record in force for each robot: the last one at or before t
  const items = $("decisions").children, found = new Set();
  for (const li of $("decisions").querySelectorAll("li.current")) li.classList.remove("current");
  for (let i = S.decisionsShown - 1; i >= 0 && found.size < robotNodes.size; i--) {
    const r = S.decisions[i].robot;
    if (!found.has(r)) { found.add(r); items[i].classList.add("current"); }
  }
  const mine = $("decisions-mine").checked;
  for (const li of items) li.classList.toggle("other", mine && li.dataset.robot !== S.robot);
  const last = S.decisionsShown - 1;
  if (last >= 0) scrollInside($("decisions"), items[last]);
  if (S.eventsShown > 0) scrollInside($("events"), $("events").children[S.eventsShown - 1]);
}
function scrollInside(box, li) { // scroll the log, never the page
  box.scrollTop = Math.max(0, li.offsetTop - box.clientHeight + li.offsetHeight + 4);
}

// -- the chosen robot: its map focus (Fig. 5) and its tree ------------------------------
function chooseRobot(id) {
  S.robot = id; $("robot-select").value = id;
  $("focus-robot").textContent = id; $("tree-robot").textContent = id;
  for (const [rid, g] of robotNodes) g.classList.toggle("chosen", rid === id);
  followLogs(S.times[S.index] || 0);
  askState(true);
}
function askState(now) {
  if (!S.robot) return;
  if (now) clearTimeout(S.stateTimer);
  else if (S.stateTimer) return; // asked already: a dragged slider or a live run asks 8 times a second
  S.stateTimer = setTimeout(loadState, now ? 0 : 120);
}
async function loadState() {
  S.stateTimer = null;
  const robot = S.robot, t = S.times[S.index] || 0, key = `${robot}@${t}`;
  if (S.stateAsked === key && !S.live) return;
  S.stateAsked = key;
  let st;
  try { st = await getJSON(`/api/state?robot=${encodeURIComponent(robot)}&t=${t}`); }
  catch (e) { $("focus-note").textContent = String(e); return; }
  if (S.robot !== robot) return;
  drawFocus(st);
  drawTree(st.tree);
  const box = $("focus");
  box.dataset.stateRobot = robot; box.dataset.stateT = st.t ?? ""; box.dataset.askedT = t;
  box.dataset.source = st.source || "";
  $("focus-when").textContent = st.t == null ? "" : `(state at t = ${fmt(st.t)} s, ${st.source})`;
  $("focus-note").textContent = st.note || "";
}
function drawFocus(st) {
  const inFocus = new Set((st.focused_map || []).map((o) => o.id));
  const pose = S.frames[S.index].robots.find((r) => r[0] === st.robot);
  for (const [panel, objs] of [["world-model", st.world_model || []], ["focused-map", st.focused_map || []]]) {
    const svg = $(panel);
    svg.querySelectorAll(".obj, .me").forEach((n) => n.remove());
    const everywhere = {};
    for (const o of objs) {
      if (o.x == null || o.y == null) { everywhere[o.type] = (everywhere[o.type] || 0) + 1;
        const mark = el("g", { "data-object": o.id, "data-type": o.type, "data-everywhere": "true" }, svg);
        mark.style.display = "none"; mark.classList.add("obj"); continue; }
      const c = el("circle", { class: "obj", cx: o.x, cy: sy(o.y), r: o.type === "item" ? 0.12 : 0.16,
                               fill: OBJECT_COLOURS[o.type] || "#999", "data-object": o.id,
                               "data-type": o.type, "data-x": o.x, "data-y": o.y }, svg);
      if (panel === "world-model" && !inFocus.has(o.id)) c.classList.add("dropped");
      el("title", {}, c).textContent = `${o.id} (${o.type})`;
    }
    if (pose) {
      const [, x, y, h] = pose, r = 0.25;
      el("path", { class: "me", transform: `translate(${x} ${sy(y)}) rotate(${-h * 180 / Math.PI})`,
                   d: `M${r} 0L${-r * 0.7} ${r * 0.6}L${-r * 0.7} ${-r * 0.6}Z` }, svg);
    }
    $(`everywhere-${panel}`).textContent = Object.keys(everywhere).length ?
      "EveryWhere: " + Object.entries(everywhere).sort().map(([k, n]) => `${n} ${k}`).join(", ") : "";
  }
}
function drawTree(tree) {
  const box = $("tree");
  box.textContent = "";
  if (!tree) { box.innerHTML = '<p class="note">no tree recorded</p>'; return; }
  const ul = document.createElement("ul");
  const add = (node, parent) => {
    const li = document.createElement("li");
    li.dataset.status = node.status; if (node.uid != null) li.dataset.uid = node.uid;
    const span = document.createElement("span");
    span.textContent = `${node.name} [${node.tag}] ${node.status}`;
    li.appendChild(span);
    if (node.children && node.children.length) {
      const sub = document.createElement("ul");
      for (const c of node.children) add(c, sub);
      li.appendChild(sub);
    }
    parent.appendChild(li);
  };
  add(tree, ul);
  box.appendChild(ul);
}

// -- live --------------------------------------------------------------------------------
function goLive() {
  const status = $("live-status");
  status.hidden = false; status.textContent = "live: running";
  $("follow").hidden = false;
  connect();
}
function connect() { // from what the page holds: a reconnection repeats nothing
  const status = $("live-status");
  const source = new EventSource(`/api/events?from=${S.frames.length}&decisions=${S.decisions.length}`);
  source.onerror = () => { source.close(); if (!S.done) setTimeout(connect, 1000); };
  source.addEventListener("steps", (ev) => {
    const batch = JSON.parse(ev.data);
    if (batch.start !== S.frames.length) return;
    addFrames(batch.steps);
    for (const d of batch.decisions) addDecision(d);
    if (S.follow && !S.playing) show(S.frames.length - 1);
  });
  source.addEventListener("end", () => {
    S.done = true; source.close();
    status.textContent = "live: finished"; status.dataset.done = "true";
    document.body.dataset.done = "true";
    if (S.follow) show(S.frames.length - 1);
  });
}

// -- start ------------------------------------------------------------------------------
async function main() {
  S.info = await getJSON("/api/run");
  S.header = S.info.header; S.live = S.info.live; S.done = S.info.done;
  if (!S.header) { setTimeout(main, 200); return; } // live, before the header is written
  buildArena();
  for (let start = 0; ; ) { // in chunks: a long run is thousands of steps
    const got = await getJSON(`/api/frames?start=${start}&stop=${start + 5000}`);
    addFrames(got.frames); start += got.frames.length;
    if (got.frames.length < 5000) break;
  }
  const ds = await getJSON("/api/decisions?start=0");
  for (const d of ds.decisions) addDecision(d);
  $("slider").addEventListener("input", () => {
    S.follow = false; show(Number($("slider").value));
    if (S.playing) S.simT = S.times[S.index];
  });
  $("play").addEventListener("click", () => setPlaying(!S.playing));
  $("speed").addEventListener("change", () => { S.speed = Number($("speed").value); });
  $("robot-select").addEventListener("change", () => chooseRobot($("robot-select").value));
  $("decisions-mine").addEventListener("change", () => followLogs(S.times[S.index] || 0));
  $("follow").addEventListener("click", () => { S.follow = true; setPlaying(false); show(S.frames.length - 1); });
  document.addEventListener("keydown", (e) => {
    if (e.key === " " && e.target.tagName !== "INPUT") { e.preventDefault(); setPlaying(!S.playing); }
  });
  if (S.header.robots.length) chooseRobot(S.header.robots[0].id);
  show(S.live && !S.done ? S.frames.length - 1 : 0);
  if (S.live && !S.done) goLive(); else if (S.live) { $("live-status").hidden = false; $("live-status").textContent = "live: finished"; document.body.dataset.done = "true"; }
  document.body.dataset.ready = "true";
}
main().catch((e) => { document.body.dataset.error = String(e); $("title").textContent = `error: ${e}`; });
