#!/usr/bin/env node
// The viewer contract of slope's /viz topics, read with the libraries the web
// viewers (Foxglove, Lichtblick) are built on: @mcap/core for the file and
// protobufjs for the messages, decoded only from the schemas in the file.
//
// Usage: node contract.mjs [--self-test] [--layout LAYOUT.json] [--kinematics DIR] [--analysis DIR] FILE.mcap [FILE.mcap ...]
//        (a --layout, --kinematics or --analysis applies to the files after it; --self-test: each
//        rule must catch a broken copy)
//
// Rules checked on every file:
//  - the viewer topics exist with schema foxglove.SceneUpdate (/viz/*) or
//    foxglove.FrameTransforms (/tf), schema and message encoding protobuf;
//  - every entity and transform is in frame `world` (parent `world` for /tf),
//    with a non-empty id that stays the same on its topic, and a timestamp equal
//    to the message's log time;
//  - every LINE_LIST has an even number of points (or indices);
//  - every number in a viewer message is finite; /viz/particles has one sphere per
//    particle of /dem/scene;
//  - log times increase: strictly per viewer topic, and never decrease in file order;
//  - /dem/stats has no fake zero: a monitor whose disc is empty has no mean (schema v3
//    omits it; a v1-v2 log's 0 beside a count of 0 is reported); nor /viz/monitor_tagged
//    (JSON): a mean exactly where tagged grains are in the slope;
//  - with --kinematics (a `slope-topo kinematics` output of the same log) and --analysis
//    (an `analyze` output of it): the readings topics say what those outputs say
//    (readings.mjs: /viz/slip = the trace, /viz/monitor_tagged = monitor_<name>.csv,
//    /viz/h1 = the located bars, made of edges of the analysed network);
//  - with --layout: the 3D panel's topics exist; every Plot path resolves to a finite
//    number in every message of its topic, or to nothing where its field is optional
//    (a gap in the plot); and the camera (top-down, orthographic, in frame `world`) holds
//    the material in a panel PANEL_ASPECT wide per unit of height, with at most MAX_MARGIN
//    of it on each side along the axis it fills. The material is what is drawn: every
//    sphere of /viz/particles and cube of /viz/plate in the file (src/viz/layout.rs fits
//    it; the walls are left out). The 3D panel hides the frame axes of every /tf frame,
//    no Plot legend floats over its curves, and nothing its topics draw lies above the
//    plate.
// Prints one line per file and rule, and a closing "N passed, N failed" line; exit 1 on a failure.
import { open, readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";
import { abovePlateProblems, h1Problems, monitorProblems as taggedProblems, readAnalysis, readKinematics, slipProblems } from "./readings.mjs";

const VIZ_SCHEMAS = {
  "/viz/particles": "foxglove.SceneUpdate",
  "/viz/force_chains": "foxglove.SceneUpdate",
  "/viz/broken_bonds": "foxglove.SceneUpdate",
  "/viz/monitor": "foxglove.SceneUpdate",
  "/viz/monitor_tagged": "slope.TaggedMonitor",
  "/viz/slip": "foxglove.SceneUpdate",
  "/viz/h1": "foxglove.SceneUpdate",
  "/viz/plate": "foxglove.SceneUpdate",
  "/tf": "foxglove.FrameTransforms",
};
// Topics whose messages are JSON with a JSON Schema (the rest are protobuf).
const JSON_TOPICS = new Set(["/viz/monitor_tagged"]);
const REQUIRED = ["/viz/particles", "/viz/force_chains", "/viz/broken_bonds", "/tf"];
const FRAME_ID = "world";
const LINE_LIST = 2;
const TO_OBJECT = { longs: Number, enums: Number, defaults: true, arrays: true };
// The 3D panel's width / height the layouts are fitted for (src/viz/layout.rs PANEL_ASPECT).
const PANEL_ASPECT = 1.0;
// Largest margin on each side along the axis the scene fills, as a fraction of the scene.
const MAX_MARGIN = 0.15;

function typeOf(schema) {
  const set = descriptor.FileDescriptorSet.decode(schema.data);
  const root = protobuf.Root.fromDescriptor(set);
  return root.lookupType(schema.name);
}

const stampNs = (t) => (t ? BigInt(t.seconds ?? 0) * 1_000_000_000n + BigInt(t.nanos ?? 0) : null);

// Every problem of one decoded viewer message, as strings.
export function messageProblems(topic, logTime, msg, ids) {
  const out = [];
  const where = `${topic} @ ${logTime}`;
  const finite = (v, path) => {
    if (typeof v === "number" && !Number.isFinite(v)) out.push(`${where}: ${path} = ${v} is not finite`);
    else if (Array.isArray(v)) v.forEach((x, k) => finite(x, `${path}[${k}]`));
    else if (v && typeof v === "object" && !(v instanceof Uint8Array)) for (const [k, x] of Object.entries(v)) finite(x, `${path}.${k}`);
  };
  finite(msg, "msg");
  if (JSON_TOPICS.has(topic)) {
    // the tagged mean: present exactly when a tagged grain is in the slope
    const has = msg.vy_m_s !== undefined;
    if (has !== msg.in_slope > 0) out.push(`${where}: mean ${msg.vy_m_s} with ${msg.in_slope} tagged grains in the slope`);
    return out;
  }
  if (topic === "/tf") {
    if (!msg.transforms.length) out.push(`${where}: no transform`);
    for (const t of msg.transforms) {
      if (t.parent_frame_id !== FRAME_ID) out.push(`${where}: parent frame \`${t.parent_frame_id}\`, expected \`${FRAME_ID}\``);
      if (stampNs(t.timestamp) !== logTime) out.push(`${where}: transform timestamp ${stampNs(t.timestamp)} != log time ${logTime}`);
    }
    return out;
  }
  if (!msg.entities.length) out.push(`${where}: no entity`);
  for (const e of msg.entities) {
    if (e.frame_id !== FRAME_ID) out.push(`${where}: entity \`${e.id}\` in frame \`${e.frame_id}\`, expected \`${FRAME_ID}\``);
    if (!e.id) out.push(`${where}: entity without id`);
    if (ids.has(topic) && !ids.get(topic).has(e.id)) out.push(`${where}: entity id \`${e.id}\` is new (ids on this topic: ${[...ids.get(topic)]})`);
    if (stampNs(e.timestamp) !== logTime) out.push(`${where}: entity \`${e.id}\` timestamp ${stampNs(e.timestamp)} != log time ${logTime}`);
    for (const [k, l] of e.lines.entries()) {
      if (l.type !== LINE_LIST) continue;
      const n = l.indices.length ? l.indices.length : l.points.length;
      if (n % 2 !== 0) out.push(`${where}: LINE_LIST ${e.id}.lines[${k}] has an odd count ${n}`);
    }
  }
  return out;
}

// The value at a Plot path such as `/dem/stats.monitors[0].vy` in a decoded message of
// protobufjs type `type`: { value, optional } (optional: the last field is proto3
// `optional`, absent when unset), or { error } when the path names no field of the type.
function resolve(type, obj, fieldPath) {
  if (type?.jsonSchema) {
    // a JSON message: the field must be a property of its schema; absent when not required
    const props = type.jsonSchema.properties ?? {};
    if (!(fieldPath in props)) return { error: `no property \`${fieldPath}\` in ${type.jsonSchema.title}` };
    return { value: obj?.[fieldPath], optional: !(type.jsonSchema.required ?? []).includes(fieldPath) };
  }
  let v = obj;
  let t = type;
  let optional = false;
  for (const part of fieldPath.split(".")) {
    const m = /^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$/.exec(part);
    const field = m && t?.fields?.[m[1]];
    if (!field) return { error: `no field \`${m ? m[1] : part}\` in ${t?.fullName ?? "a scalar"}` };
    // proto3 `optional` (a synthetic oneof) or a oneof member: absent when unset.
    optional = Boolean(field.options?.proto3_optional || field.partOf);
    v = v?.[m[1]]; // protobufjs keeps the proto field names, as the viewers' Plot paths do
    for (const idx of m[2].matchAll(/\[(\d+)\]/g)) v = v?.[Number(idx[1])];
    t = field.resolvedType;
  }
  return { value: v, optional };
}

// The material the layout's camera must hold: what is drawn (spheres of
// /viz/particles, cubes of /viz/plate).
export function sceneExtent(messages) {
  const drawn = { x0: Infinity, x1: -Infinity, y0: Infinity, y1: -Infinity };
  const add = (b, x, y) => {
    b.x0 = Math.min(b.x0, x);
    b.x1 = Math.max(b.x1, x);
    b.y0 = Math.min(b.y0, y);
    b.y1 = Math.max(b.y1, y);
  };
  for (const m of messages) {
    if (m.topic !== "/viz/particles" && m.topic !== "/viz/plate") continue;
    for (const e of m.obj.entities)
      for (const p of [...e.spheres, ...e.cubes]) {
        const { x, y } = p.pose.position;
        add(drawn, x - p.size.x / 2, y - p.size.y / 2);
        add(drawn, x + p.size.x / 2, y + p.size.y / 2);
      }
  }
  return Number.isFinite(drawn.x0) ? drawn : null;
}

// The box of the walls of /dem/scene, cut at the top of `e` (what a camera fitted to
// the container holds; the self-test shows the rule refuses it).
export function wallExtent(scene, e) {
  const all = { ...e };
  for (const w of scene?.walls ?? [])
    for (const [x, y] of [[w.x0, w.y0], [w.x1, w.y1]]) {
      const yc = Math.min(y, e.y1);
      all.x0 = Math.min(all.x0, x);
      all.x1 = Math.max(all.x1, x);
      all.y0 = Math.min(all.y0, yc);
      all.y1 = Math.max(all.y1, yc);
    }
  return all;
}

// Every problem of the layout's drawing rules: the frame axes of every /tf frame
// hidden, no floating Plot legend.
export function drawingProblems(layout, frameIds) {
  const out = [];
  for (const [id, cfg] of Object.entries(layout.configById ?? {})) {
    if (id.startsWith("3D!")) {
      for (const f of frameIds)
        if (cfg.transforms?.[`frame:${f}`]?.visible !== false) out.push(`${id}: the axes of frame \`${f}\` are shown (transforms["frame:${f}"].visible is not false)`);
    }
    if (id.startsWith("Plot!") && cfg.showLegend !== false && (cfg.legendDisplay ?? "floating") === "floating")
      out.push(`${id}: its legend floats over the curves (legendDisplay "floating")`);
  }
  return out;
}

// Every problem of the 3D panel's camera for a scene of extent `e` (sceneExtent).
export function cameraProblems(layout, e) {
  const out = [];
  const panels = Object.entries(layout.configById ?? {}).filter(([id]) => id.startsWith("3D!"));
  if (panels.length !== 1) return [`${panels.length} 3D panels, expected 1`];
  const [id, cfg] = panels[0];
  const c = cfg.cameraState ?? {};
  if (c.perspective !== false || c.phi !== 0 || c.thetaOffset !== 0)
    out.push(`${id}: camera perspective=${c.perspective} phi=${c.phi} thetaOffset=${c.thetaOffset}, expected a top-down orthographic view (false, 0, 0)`);
  if (cfg.followTf !== FRAME_ID) out.push(`${id}: followTf \`${cfg.followTf}\`, expected \`${FRAME_ID}\``);
  const [tx, ty] = c.targetOffset ?? [];
  const d = c.distance;
  if (![tx, ty, d].every(Number.isFinite) || !(d > 0)) return [...out, `${id}: targetOffset ${JSON.stringify(c.targetOffset)} / distance ${d} are not a view`];
  const view = { x0: tx - (d * PANEL_ASPECT) / 2, x1: tx + (d * PANEL_ASPECT) / 2, y0: ty - d / 2, y1: ty + d / 2 };
  const mm = (v) => `${(v * 1e3 + 0).toFixed(1)} mm`;
  const where = `view x ${mm(view.x0)} … ${mm(view.x1)}, y ${mm(view.y0)} … ${mm(view.y1)}; scene x ${mm(e.x0)} … ${mm(e.x1)}, y ${mm(e.y0)} … ${mm(e.y1)}`;
  const margins = { left: e.x0 - view.x0, right: view.x1 - e.x1, bottom: e.y0 - view.y0, top: view.y1 - e.y1 };
  for (const [side, m] of Object.entries(margins)) if (m < 0) out.push(`${id}: the view cuts ${mm(-m)} off the scene's ${side} (${where})`);
  const w = e.x1 - e.x0;
  const h = e.y1 - e.y0;
  const [axis, size, sides] = w / (view.x1 - view.x0) >= h / (view.y1 - view.y0) ? ["x", w, ["left", "right"]] : ["y", h, ["bottom", "top"]];
  for (const side of sides)
    if (margins[side] > MAX_MARGIN * size)
      out.push(`${id}: ${((100 * margins[side]) / size).toFixed(0)} % of the scene's ${axis} extent as margin on the ${side}, more than ${100 * MAX_MARGIN} % (${where})`);
  return out;
}

// Every fake zero of a /dem/stats message: a monitor mean written for an empty disc.
export function monitorProblems(logTime, stats) {
  const out = [];
  const where = `/dem/stats @ ${logTime}`;
  for (const [k, r] of (stats.monitors ?? []).entries()) {
    const means = [r.vx, r.vy];
    if (r.count === 0 && means.some((v) => v !== undefined)) out.push(`${where}: monitors[${k}] has count 0 and a mean (${means})`);
    if (r.count > 0 && !means.every(Number.isFinite)) out.push(`${where}: monitors[${k}] has count ${r.count} and no finite mean (${means})`);
  }
  for (const [k, n] of (stats.monitor_count ?? []).entries())
    if (n === 0 && k < (stats.monitor_vy ?? []).length) out.push(`${where}: monitor_vy[${k}] = ${stats.monitor_vy[k]} written for an empty disc (schema v1-v2; v3 omits it)`);
  return out;
}

function plotPaths(layout) {
  const paths = [];
  for (const [id, cfg] of Object.entries(layout.configById ?? {}))
    if (id.startsWith("Plot!")) for (const p of cfg.paths ?? []) paths.push(p.value);
  return paths;
}

function sceneTopics(layout) {
  const topics = [];
  for (const [id, cfg] of Object.entries(layout.configById ?? {}))
    if (id.startsWith("3D!")) for (const [t, c] of Object.entries(cfg.topics ?? {})) if (c.visible) topics.push(t);
  return topics;
}

async function readAll(file) {
  const fh = await open(file, "r");
  const readable = {
    size: async () => BigInt((await fh.stat()).size),
    read: async (offset, size) => {
      const buf = new Uint8Array(Number(size));
      await fh.read(buf, 0, buf.length, Number(offset));
      return buf;
    },
  };
  const decompressHandlers = await loadDecompressHandlers();
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  const types = new Map();
  for (const [id, s] of reader.schemasById) {
    if (s.encoding === "protobuf") types.set(id, typeOf(s));
    if (s.encoding === "jsonschema") types.set(id, { jsonSchema: JSON.parse(new TextDecoder().decode(s.data)) });
  }
  const messages = [];
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const ch = reader.channelsById.get(m.channelId);
    const t = types.get(ch.schemaId);
    const obj = !t ? null : t.jsonSchema ? JSON.parse(new TextDecoder().decode(m.data)) : t.toObject(t.decode(m.data), TO_OBJECT);
    messages.push({ topic: ch.topic, logTime: m.logTime, type: t, obj });
  }
  const meta = {};
  for await (const r of reader.readMetadata({ name: "slope.viz" })) Object.assign(meta, Object.fromEntries(r.metadata));
  await fh.close();
  // File order, through the streaming reader (what a viewer's linear fallback sees).
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(await readFile(file));
  const channels = new Map();
  const fileOrder = [];
  for (let r; (r = stream.nextRecord()); ) {
    if (r.type === "Channel") channels.set(r.id, r.topic);
    if (r.type === "Message") fileOrder.push({ topic: channels.get(r.channelId), logTime: r.logTime });
  }
  return { reader, messages, fileOrder, meta };
}

async function checkFile(file, opts, record) {
  const { layout, kinematics, analysis } = opts;
  const { reader, messages, fileOrder, meta } = await readAll(file);
  const byTopic = new Map();
  for (const ch of reader.channelsById.values()) byTopic.set(ch.topic, ch);
  // schemas and encodings
  const schemaProblems = [];
  const scene0 = messages.find((m) => m.topic === "/dem/scene")?.obj;
  const required = [
    ...REQUIRED,
    ...(byTopic.has("/dem/plate") ? ["/viz/plate", "/viz/slip"] : []),
    ...(scene0?.monitors?.length ? ["/viz/monitor", "/viz/monitor_tagged"] : []),
    ...(analysis ? ["/viz/h1"] : []),
  ];
  for (const t of required) if (!byTopic.has(t)) schemaProblems.push(`missing topic ${t}`);
  for (const [topic, want] of Object.entries(VIZ_SCHEMAS)) {
    const ch = byTopic.get(topic);
    if (!ch) continue;
    const s = reader.schemasById.get(ch.schemaId);
    if (s?.name !== want) schemaProblems.push(`${topic}: schema \`${s?.name}\`, expected \`${want}\``);
    const [se, me] = JSON_TOPICS.has(topic) ? ["jsonschema", "json"] : ["protobuf", "protobuf"];
    if (s?.encoding !== se || ch.messageEncoding !== me)
      schemaProblems.push(`${topic}: encodings ${s?.encoding}/${ch.messageEncoding}, expected ${se}/${me}`);
  }
  record(file, "schema names and encodings", schemaProblems);
  // per-message rules
  const ids = new Map();
  const msgProblems = [];
  const scene = messages.find((m) => m.topic === "/dem/scene")?.obj;
  let vizCount = 0;
  for (const m of messages) {
    if (!(m.topic in VIZ_SCHEMAS)) continue;
    vizCount++;
    msgProblems.push(...messageProblems(m.topic, m.logTime, m.obj, ids));
    if (m.topic !== "/tf" && !JSON_TOPICS.has(m.topic) && !ids.has(m.topic)) ids.set(m.topic, new Set(m.obj.entities.map((e) => e.id)));
    if (m.topic === "/viz/particles" && scene) {
      const n = m.obj.entities.reduce((a, e) => a + e.spheres.length, 0);
      if (n !== scene.radius.length) msgProblems.push(`/viz/particles @ ${m.logTime}: ${n} spheres for ${scene.radius.length} particles`);
    }
  }
  if (!vizCount) msgProblems.push("no viewer message");
  record(file, `frame ids, entity ids, timestamps = log time, LINE_LIST counts, finite numbers (${vizCount} messages)`, msgProblems);
  // log times
  const timeProblems = [];
  const last = new Map();
  for (const m of messages) {
    if (!(m.topic in VIZ_SCHEMAS)) continue;
    if (last.has(m.topic) && m.logTime <= last.get(m.topic)) timeProblems.push(`${m.topic}: log time ${m.logTime} after ${last.get(m.topic)}`);
    last.set(m.topic, m.logTime);
  }
  let prev = -1n;
  for (const m of fileOrder) {
    if (m.logTime < prev) timeProblems.push(`file order: ${m.topic} at ${m.logTime} after a message at ${prev}`);
    prev = m.logTime > prev ? m.logTime : prev;
  }
  record(file, "increasing log times", timeProblems.slice(0, 20));
  const stats = messages.filter((m) => m.topic === "/dem/stats");
  record(file, `no monitor mean for an empty disc (${stats.length} /dem/stats messages)`, stats.flatMap((m) => monitorProblems(m.logTime, m.obj)));
  // readings
  let k = null;
  let a = null;
  if (kinematics) {
    k = await readKinematics(kinematics);
    const sp = slipProblems(messages, k);
    record(file, `/viz/slip = the kinematics trace of the same frame (${sp.compared} frames with a trace, ${kinematics})`, sp.problems);
    if (k.name) {
      const mp = taggedProblems(messages, k);
      record(file, `/viz/monitor_tagged = monitor_${k.name}.csv's tagged mean (${mp.compared} frames)`, mp.problems);
    }
  }
  if (analysis) {
    a = await readAnalysis(analysis);
    const hp = h1Problems(messages, a, meta);
    record(file, `/viz/h1 = the located bars of ${analysis}, made of edges of the analysed network (${hp.compared} frames, ${hp.edges} edges)`, hp.problems);
  }
  // layout
  const extent = sceneExtent(messages);
  if (layout) {
    const lp = [];
    for (const t of sceneTopics(layout)) if (!byTopic.has(t)) lp.push(`3D panel topic ${t} is not in the file`);
    for (const path of plotPaths(layout)) {
      const dot = path.indexOf(".");
      const topic = path.slice(0, dot);
      const field = path.slice(dot + 1);
      const ms = messages.filter((m) => m.topic === topic);
      if (!ms.length) lp.push(`Plot path ${path}: no message on ${topic}`);
      for (const m of ms) {
        const r = resolve(m.type, m.obj, field);
        if (r.error) {
          lp.push(`Plot path ${path}: ${r.error}`);
          break;
        }
        if (r.value === undefined && r.optional) continue; // a gap, not a value
        if (typeof r.value !== "number" || !Number.isFinite(r.value)) {
          lp.push(`Plot path ${path} @ ${m.logTime}: ${JSON.stringify(r.value)} is not a finite number`);
          break;
        }
      }
    }
    record(file, `layout: 3D topics present, Plot fields numeric or gaps (${plotPaths(layout).length} paths)`, lp);
    record(file, `layout: the camera holds the material, at most ${100 * MAX_MARGIN} % margin a side`, extent ? cameraProblems(layout, extent) : ["no drawing to fit"]);
    record(file, "layout: frame axes hidden, no floating legend", drawingProblems(layout, frameIds(messages)));
    record(file, "layout: the 3D panel draws nothing above the plate", abovePlateProblems(messages, sceneTopics(layout)));
  }
  return { messages, extent, scene: scene0, meta, k, a };
}

// The frame ids /tf names (parents and children).
function frameIds(messages) {
  const ids = new Set();
  for (const m of messages) if (m.topic === "/tf") for (const t of m.obj.transforms) [t.parent_frame_id, t.child_frame_id].forEach((f) => ids.add(f));
  return [...ids];
}

// Replaces, in a copy of `messages`, the first message of `topic` at `logTime`
// (any time when null) by `f` of a clone of it.
function mutated(messages, topic, f, logTime = null) {
  const k = messages.findIndex((m) => m.topic === topic && (logTime === null || m.logTime === logTime));
  if (k < 0) return null;
  const copy = messages.slice();
  copy[k] = { ...messages[k], obj: structuredClone(messages[k].obj) };
  return f(copy[k].obj) === false ? null : copy;
}

// The readings and drawing rules against broken copies.
function selfTestReadings({ messages, extent, scene, meta, k, a }, layout, record) {
  const expect = (name, found, bad) =>
    record("self-test", `${name}: ${bad ? "caught" : "clean"}`, found.length > 0 === bad ? [] : [bad ? "not caught" : found.join("; ")]);
  const tagged = messages.find((m) => m.topic === "/viz/monitor_tagged" && m.obj.in_slope > 0);
  if (tagged) {
    const zero = structuredClone(tagged.obj);
    Object.assign(zero, { in_slope: 0, left: zero.grains, vy_m_s: 0 });
    const gone = structuredClone(tagged.obj);
    delete gone.vy_m_s;
    expect("tagged mean as fitted", messageProblems(tagged.topic, tagged.logTime, tagged.obj, new Map()), false);
    expect("a tagged 0 without grains in the slope", messageProblems(tagged.topic, tagged.logTime, zero, new Map()), true);
    expect("no tagged mean with grains in the slope", messageProblems(tagged.topic, tagged.logTime, gone, new Map()), true);
  }
  if (k) {
    const sp = slipProblems(messages, k);
    const at = [k.json.time_range_s[1], k.json.mechanism?.formed_at_s].filter((t) => t !== null && t !== undefined);
    const slipAt = messages.find((m) => m.topic === "/viz/slip" && at.some((t) => BigInt(Math.round(t * 1e9)) === m.logTime) && m.obj.entities[0].lines.length);
    if (slipAt) {
      expect("/viz/slip as exported", sp.problems, false);
      const moved = mutated(messages, "/viz/slip", (o) => (o.entities[0].lines[0].points[1].x += 1e-6), slipAt.logTime);
      expect("a slip trace point moved 1 µm", slipProblems(moved, k).problems, true);
      const angle = mutated(messages, "/viz/slip", (o) => (o.entities[0].texts[0].text = o.entities[0].texts[0].text.replace(/\d+\.\d°/, "1.0°")), slipAt.logTime);
      expect("a slip label with another angle", slipProblems(angle, k).problems, true);
    }
    const m = messages.find((x) => x.topic === "/viz/monitor_tagged" && x.obj.vy_m_s !== undefined && x.obj.vy_m_s !== 0);
    if (m) {
      const off = mutated(messages, "/viz/monitor_tagged", (o) => (o.vy_m_s *= 1 + 1e-12), m.logTime);
      expect("a tagged mean off by 1e-12", taggedProblems(off, k).problems, true);
      const disc = mutated(messages, "/viz/monitor_tagged", (o) => (o.in_slope += 1), m.logTime);
      expect("a tagged count off by one", taggedProblems(disc, k).problems, true);
    }
  }
  if (a) {
    expect("/viz/h1 as exported", h1Problems(messages, a, meta).problems, false);
    const h = messages.find((m) => m.topic === "/viz/h1" && m.obj.entities[0].lines.length >= 3);
    const p = h && messages.find((m) => m.topic === "/dem/particles" && m.logTime === h.logTime)?.obj;
    if (h && p) {
      // a cycle point moved to the next particle's centre
      const shifted = mutated(messages, "/viz/h1", (o) => {
        const q = o.entities[0].lines[0].points[0];
        const i = p.x.findIndex((x, j) => x === q.x && p.y[j] === q.y);
        Object.assign(q, { x: p.x[(i + 1) % p.x.length], y: p.y[(i + 1) % p.x.length] });
      }, h.logTime);
      expect("a cycle point at another particle", h1Problems(shifted, a, meta).problems, true);
      const dropped = mutated(messages, "/viz/h1", (o) => o.entities[0].lines.splice(-3, 3), h.logTime);
      expect("a bar left out", h1Problems(dropped, a, meta).problems, true);
      // a loop through particle centres, but across a pair that is no edge of the network
      const a2 = structuredClone(a);
      const f2 = a2.frames.find((f) => BigInt(Math.round(f.time * 1e9)) === h.logTime);
      const kept = f2.h1_bars.filter((b) => keepsForSelfTest(meta, b));
      const far = p.x.findIndex((x) => Math.abs(x - p.x[kept[0].cycle[1]]) > 0.05);
      if (far >= 0) {
        kept[0].cycle[1] = far;
        const moved = mutated(messages, "/viz/h1", (o) => Object.assign(o.entities[0].lines[0].points[1], { x: p.x[far], y: p.y[far] }), h.logTime);
        expect("a loop through a pair that is no edge", h1Problems(moved, a2, meta).problems, true);
      }
    }
  }
  if (layout) {
    const axes = structuredClone(layout);
    for (const [id, cfg] of Object.entries(axes.configById)) if (id.startsWith("3D!")) delete cfg.transforms;
    expect("frame axes shown", drawingProblems(axes, frameIds(messages)), true);
    const floating = structuredClone(layout);
    for (const [id, cfg] of Object.entries(floating.configById)) if (id.startsWith("Plot!")) cfg.legendDisplay = "floating";
    expect("a floating legend", drawingProblems(floating, frameIds(messages)), true);
    const topics = sceneTopics(layout);
    expect("nothing above the plate", abovePlateProblems(messages, topics), false);
    // the plate as it was drawn before: centred on z = 0, under the bond markers
    const low = mutated(messages, "/viz/plate", (o) => o.entities[0].cubes.forEach((c) => (c.pose.position.z = 0)));
    if (low) expect("the plate at z = 0", abovePlateProblems(low, topics), true);
    if (extent && scene?.walls?.length) {
      const walls = wallExtent(scene, extent);
      if (walls.x1 - walls.x0 > 1.4 * (extent.x1 - extent.x0)) {
        const fit = fitCamera(walls);
        const l = structuredClone(layout);
        const [, cfg] = Object.entries(l.configById).find(([id]) => id.startsWith("3D!"));
        Object.assign(cfg.cameraState, { targetOffset: [fit.x, fit.y, 0], distance: fit.distance });
        expect("camera fitted to the container's walls", cameraProblems(l, extent), true);
      }
    }
  }
}

// The camera src/viz/layout.rs would fit to `e` (5 % margin, no rounding).
function fitCamera(e) {
  const [w, h] = [e.x1 - e.x0, e.y1 - e.y0];
  const [x, y] = [(e.x0 + e.x1) / 2, (e.y0 + e.y1) / 2];
  return { x, y, distance: Math.max((1.1 * w) / PANEL_ASPECT, 1.1 * h) };
}

// The bars the file's metadata selects (readings.mjs's rule, for picking a mutant).
function keepsForSelfTest(meta, b) {
  const beyond = meta.h1_beyond === "none" ? null : Number(meta.h1_beyond);
  if (beyond !== null && !(b.death !== null && b.death > beyond)) return false;
  return (b.death === null ? Infinity : b.death - b.birth) >= Number(meta.h1_min_persistence);
}

// Each rule must catch a broken copy of a real message or layout.
function selfTest(checked, layout, record) {
  selfTestReadings(checked, layout, record);
  const { messages, extent } = checked;
  const first = (topic, has = () => true) => {
    const m = messages.find((x) => x.topic === topic && has(x.obj)) ?? messages.find((x) => x.topic === topic);
    return m && { topic: m.topic, logTime: m.logTime, obj: structuredClone(m.obj) };
  };
  const cases = [];
  const chains = first("/viz/force_chains", (o) => o.entities[0]?.lines[0]?.points.length > 0);
  const tf = first("/tf");
  const parts = first("/viz/particles");
  if (!chains || !tf || !parts) {
    record("self-test", "needs /viz/particles, /viz/force_chains and /tf", ["missing"]);
    return;
  }
  const line = chains.obj.entities[0].lines.find((l) => l.points.length);
  cases.push(["clean copy passes", chains, null]);
  cases.push(["wrong frame id", parts, (m) => (m.obj.entities[0].frame_id = "map")]);
  cases.push(["timestamp off by 1 ns", parts, (m) => (m.obj.entities[0].timestamp.nanos += 1)]);
  cases.push(["odd LINE_LIST", chains, (m) => line && m.obj.entities[0].lines[0].points.pop()]);
  cases.push(["NaN position", parts, (m) => (m.obj.entities[0].spheres[0].pose.position.x = NaN)]);
  cases.push(["new entity id", parts, (m) => (m.obj.entities[0].id = "particles2")]);
  cases.push(["tf parent", tf, (m) => (m.obj.transforms[0].parent_frame_id = "odom")]);
  for (const [name, orig, mutate] of cases) {
    const m = structuredClone(orig);
    if (mutate) mutate(m);
    const ids = new Map([[m.topic, new Set([orig.obj.entities?.[0]?.id].filter(Boolean))]]);
    const found = messageProblems(m.topic, m.logTime, m.obj, m.topic === "/tf" ? new Map() : ids);
    const ok = mutate ? found.length > 0 : found.length === 0;
    record("self-test", `${name}: ${mutate ? "caught" : "clean"}`, ok ? [] : [mutate ? "not caught" : found.join("; ")]);
  }
  const stats = messages.find((m) => m.topic === "/dem/stats" && m.obj.monitors?.length);
  if (stats) {
    const fake = structuredClone(stats.obj);
    fake.monitors[0] = { count: 0, vx: 0, vy: 0 };
    const gap = structuredClone(stats.obj);
    gap.monitors[0] = { count: 0 };
    const lost = structuredClone(stats.obj);
    delete lost.monitors[0].vy;
    const v2 = { monitor_vy: [0], monitor_count: [0] };
    for (const [name, obj, bad] of [["empty disc without a mean", gap, false], ["a 0 for an empty disc", fake, true], ["no mean for a full disc", lost, true], ["a v2 zero for an empty disc", v2, true]]) {
      const found = monitorProblems(stats.logTime, obj);
      record("self-test", `${name}: ${bad ? "caught" : "clean"}`, found.length > 0 === bad ? [] : [bad ? "not caught" : found.join("; ")]);
    }
  }
  if (layout && extent) {
    const w = extent.x1 - extent.x0;
    const camera = (f) => {
      const l = structuredClone(layout);
      const [, cfg] = Object.entries(l.configById).find(([id]) => id.startsWith("3D!"));
      f(cfg.cameraState);
      return l;
    };
    const cases = [
      ["camera as fitted", layout, false],
      // The camera of the layout before it was fitted (for the crest at x = 0).
      ["camera of the unfitted layout", camera((c) => ((c.targetOffset = [0.065, 0.06, 0]), (c.distance = 0.42))), true],
      ["camera zoomed out 1.5x", camera((c) => (c.distance *= 1.5)), true],
      ["camera shifted by 10 % of the scene", camera((c) => (c.targetOffset[0] += 0.1 * w)), true],
      ["camera tilted", camera((c) => (c.phi = 30)), true],
    ];
    for (const [name, l, bad] of cases) {
      const found = cameraProblems(l, extent);
      record("self-test", `${name}: ${bad ? "caught" : "clean"}`, found.length > 0 === bad ? [] : [bad ? "not caught" : found.join("; ")]);
    }
  }
}

const args = process.argv.slice(2);
const opts = { layout: null, kinematics: null, analysis: null };
let self = false;
const files = []; // [file, opts]
for (let k = 0; k < args.length; k++) {
  if (args[k] === "--layout") opts.layout = JSON.parse(await readFile(args[++k], "utf8"));
  else if (args[k] === "--kinematics") opts.kinematics = args[++k];
  else if (args[k] === "--analysis") opts.analysis = args[++k];
  else if (args[k] === "--self-test") self = true;
  else files.push([args[k], { ...opts }]);
}
if (!files.length) {
  console.error("usage: node contract.mjs [--self-test] [--layout LAYOUT.json] [--kinematics DIR] [--analysis DIR] FILE.mcap ... [--layout OTHER.json FILE.mcap ...]");
  process.exit(2);
}
let passed = 0;
let failed = 0;
const record = (file, rule, problems) => {
  if (problems.length) {
    failed++;
    console.log(`FAIL ${file}: ${rule}`);
    for (const p of problems.slice(0, 10)) console.log(`     ${p}`);
  } else {
    passed++;
    console.log(`ok   ${file}: ${rule}`);
  }
};
for (const [f, o] of files) {
  try {
    const checked = await checkFile(f, o, record);
    if (self) selfTest(checked, o.layout, record);
  } catch (e) {
    record(f, "readable by @mcap/core with CRCs", [String(e?.stack ?? e)]);
  }
}
console.log(`contract: ${passed} passed, ${failed} failed`);
process.exitCode = failed ? 1 : 0;
