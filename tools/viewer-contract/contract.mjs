#!/usr/bin/env node
// The viewer contract of slope's /viz topics, read with the libraries the web
// viewers (Foxglove, Lichtblick) are built on: @mcap/core for the file and
// protobufjs for the messages, decoded only from the schemas in the file.
//
// Usage: node contract.mjs [--layout LAYOUT.json] FILE.mcap [FILE.mcap ...]
//        node contract.mjs --self-test FILE.mcap   (each rule must catch a broken copy)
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
//  - with --layout: the 3D panel's topics exist, and every Plot path resolves to a
//    finite number in every message of its topic.
// Prints one line per file and rule, and a closing "N passed, N failed" line; exit 1 on a failure.
import { open, readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";

const VIZ_SCHEMAS = {
  "/viz/particles": "foxglove.SceneUpdate",
  "/viz/force_chains": "foxglove.SceneUpdate",
  "/viz/broken_bonds": "foxglove.SceneUpdate",
  "/viz/plate": "foxglove.SceneUpdate",
  "/tf": "foxglove.FrameTransforms",
};
const REQUIRED = ["/viz/particles", "/viz/force_chains", "/viz/broken_bonds", "/tf"];
const FRAME_ID = "world";
const LINE_LIST = 2;
const TO_OBJECT = { longs: Number, enums: Number, defaults: true, arrays: true };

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

// The value at a Plot path such as `/dem/stats.monitor_vy[0]` in a decoded message.
function resolve(obj, fieldPath) {
  let v = obj;
  for (const part of fieldPath.split(".")) {
    const m = /^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$/.exec(part);
    if (!m) return undefined;
    v = v?.[m[1]]; // protobufjs keeps the proto field names, as the viewers' Plot paths do
    for (const idx of m[2].matchAll(/\[(\d+)\]/g)) v = v?.[Number(idx[1])];
  }
  return v;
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
  for (const [id, s] of reader.schemasById) if (s.encoding === "protobuf") types.set(id, typeOf(s));
  const messages = [];
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const ch = reader.channelsById.get(m.channelId);
    const t = types.get(ch.schemaId);
    messages.push({ topic: ch.topic, logTime: m.logTime, obj: t ? t.toObject(t.decode(m.data), TO_OBJECT) : null });
  }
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
  return { reader, messages, fileOrder };
}

async function checkFile(file, layout, record) {
  const { reader, messages, fileOrder } = await readAll(file);
  const byTopic = new Map();
  for (const ch of reader.channelsById.values()) byTopic.set(ch.topic, ch);
  // schemas and encodings
  const schemaProblems = [];
  const required = [...REQUIRED, ...(byTopic.has("/dem/plate") ? ["/viz/plate"] : [])];
  for (const t of required) if (!byTopic.has(t)) schemaProblems.push(`missing topic ${t}`);
  for (const [topic, want] of Object.entries(VIZ_SCHEMAS)) {
    const ch = byTopic.get(topic);
    if (!ch) continue;
    const s = reader.schemasById.get(ch.schemaId);
    if (s?.name !== want) schemaProblems.push(`${topic}: schema \`${s?.name}\`, expected \`${want}\``);
    if (s?.encoding !== "protobuf" || ch.messageEncoding !== "protobuf")
      schemaProblems.push(`${topic}: encodings ${s?.encoding}/${ch.messageEncoding}, expected protobuf/protobuf`);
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
    if (m.topic !== "/tf" && !ids.has(m.topic)) ids.set(m.topic, new Set(m.obj.entities.map((e) => e.id)));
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
  // layout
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
        const v = resolve(m.obj, field);
        if (typeof v !== "number" || !Number.isFinite(v)) {
          lp.push(`Plot path ${path} @ ${m.logTime}: ${JSON.stringify(v)} is not a finite number`);
          break;
        }
      }
    }
    record(file, `layout: 3D topics present, Plot fields numeric (${plotPaths(layout).length} paths)`, lp);
  }
  return messages;
}

// Each rule must catch a broken copy of a real message.
function selfTest(messages, record) {
  const first = (topic) => structuredClone(messages.find((m) => m.topic === topic));
  const cases = [];
  const chains = first("/viz/force_chains");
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
}

const args = process.argv.slice(2);
let layout = null;
let self = false;
const files = [];
for (let k = 0; k < args.length; k++) {
  if (args[k] === "--layout") layout = JSON.parse(await readFile(args[++k], "utf8"));
  else if (args[k] === "--self-test") self = true;
  else files.push(args[k]);
}
if (!files.length) {
  console.error("usage: node contract.mjs [--layout LAYOUT.json] [--self-test] FILE.mcap ...");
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
for (const f of files) {
  try {
    const messages = await checkFile(f, layout, record);
    if (self) selfTest(messages, record);
  } catch (e) {
    record(f, "readable by @mcap/core with CRCs", [String(e)]);
  }
}
console.log(`contract: ${passed} passed, ${failed} failed`);
process.exitCode = failed ? 1 : 0;
