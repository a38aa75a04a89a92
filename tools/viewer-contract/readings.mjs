// The readings topics of slope's viewer files against what the study's own
// outputs say, read without slope's code:
//  - /viz/slip: at the frames kinematics.json holds a reading of (the final frame,
//    and the slip's formation), the traced line strip's points equal the reading's
//    trace, the exit marker sits at its exit, and the label names its class and angle;
//  - /viz/monitor_tagged: its mean (and counts) equal monitor_<name>.csv's tagged
//    columns at every frame, absent exactly where the CSV has none;
//  - /viz/h1: at every frame barcodes.json holds, the bars the file's slope.viz
//    metadata selects, three lines each (cycle, birth edge, death triangle) through
//    the centres of the bar's particles in that frame's /dem/particles, every edge an
//    edge of the analysed network: for `rips`, node centres within the bar's birth
//    (cycle), at it (birth edge) and within its death (triangle, its longest side at
//    it), in mean diameters; for `force`, a contact in compression of the frame;
//  - the 3D panel draws nothing above the plate: every primitive of its topics lies
//    below the bottom of every /viz/plate cube.
import { readFile } from "node:fs/promises";
import path from "node:path";

const REL = 1e-9;
const close = (a, b) => Math.abs(a - b) <= REL * Math.max(1, Math.abs(a), Math.abs(b));
// Log time (ns, BigInt) of a frame time in seconds, as slope's record::time_to_ns.
export const ns = (t) => BigInt(Math.round(t * 1e9));

// Reads a kinematics output directory: kinematics.json and monitor_<name>.csv.
export async function readKinematics(dir) {
  const json = JSON.parse(await readFile(path.join(dir, "kinematics.json"), "utf8"));
  const name = json.monitor?.name;
  let rows = [];
  if (name) {
    const lines = (await readFile(path.join(dir, `monitor_${name}.csv`), "utf8")).trim().split("\n");
    const head = lines[0].split(",");
    rows = lines.slice(1).map((l) => Object.fromEntries(l.split(",").map((v, k) => [head[k], v])));
  }
  return { json, name, rows };
}

// The readings of kinematics.json with their frame times: [{what, time, reading}].
function slipReadings(k) {
  const m = k.json.mechanism ?? {};
  const out = [];
  if (m.final) out.push({ what: "final frame", time: k.json.time_range_s[1], reading: m.final });
  if (m.at_formation && m.formed_at_s !== null) out.push({ what: "formation", time: m.formed_at_s, reading: m.at_formation });
  return out;
}

// Problems of /viz/slip against kinematics.json; `compared` counts frames with a trace.
export function slipProblems(messages, k) {
  const out = [];
  let compared = 0;
  const slip = new Map(messages.filter((m) => m.topic === "/viz/slip").map((m) => [m.logTime, m.obj.entities[0]]));
  for (const { what, time, reading } of slipReadings(k)) {
    const e = slip.get(ns(time));
    if (!e) continue; // a frame the export did not draw
    const where = `/viz/slip @ ${ns(time)} (${what}, ${reading.class})`;
    const trace = reading.trace ?? [];
    if (trace.length >= 2) {
      compared++;
      const pts = e.lines[0]?.points ?? [];
      if (pts.length !== trace.length) out.push(`${where}: ${pts.length} points, the trace has ${trace.length}`);
      else pts.forEach((p, i) => {
        if (p.x !== trace[i][0] || p.y !== trace[i][1]) out.push(`${where}: point ${i} (${p.x}, ${p.y}) != trace (${trace[i]})`);
      });
    } else if (e.lines.length && e.lines[0].points.length > 2) out.push(`${where}: a traced line, the reading has no trace`);
    if (reading.exit) {
      const s = e.spheres[0]?.pose?.position;
      if (!s || s.x !== reading.exit[0] || s.y !== reading.exit[1]) out.push(`${where}: exit marker at ${JSON.stringify(s)}, the exit is ${reading.exit}`);
    }
    const text = e.texts[0]?.text ?? "";
    const angle = reading.angle_deg === null || reading.angle_deg === undefined ? null : `${reading.angle_deg.toFixed(1)}°`;
    if (!text.startsWith(reading.class) || (angle && !text.includes(angle))) out.push(`${where}: label "${text}" does not say ${reading.class} ${angle ?? ""}`);
  }
  if (!compared) out.push("no drawn frame of a kinematics reading with a trace to compare (draw the final frame of a run with a face slip)");
  return { problems: out, compared };
}

// Problems of /viz/monitor_tagged against monitor_<name>.csv.
export function monitorProblems(messages, k) {
  const out = [];
  const tagged = messages.filter((m) => m.topic === "/viz/monitor_tagged");
  const byNs = new Map(k.rows.map((r) => [ns(Number(r.time_s)), r]));
  let compared = 0;
  for (const m of tagged) {
    const r = byNs.get(m.logTime);
    const where = `/viz/monitor_tagged @ ${m.logTime}`;
    if (!r) {
      out.push(`${where}: no row of monitor_${k.name}.csv at this time`);
      continue;
    }
    compared++;
    const want = r.tagged_vy_m_s === "" ? undefined : Number(r.tagged_vy_m_s);
    if (m.obj.vy_m_s !== want) out.push(`${where}: mean ${m.obj.vy_m_s}, monitor_${k.name}.csv ${want}`);
    if (String(m.obj.in_slope) !== r.tagged_in_slope || String(m.obj.left) !== r.tagged_left)
      out.push(`${where}: ${m.obj.in_slope} in the slope / ${m.obj.left} left, the CSV ${r.tagged_in_slope} / ${r.tagged_left}`);
    if (m.obj.monitor !== k.name) out.push(`${where}: monitor ${m.obj.monitor}, kinematics read ${k.name}`);
  }
  const scenes = messages.filter((m) => m.topic === "/viz/monitor").length;
  if (scenes !== tagged.length) out.push(`${scenes} /viz/monitor messages, ${tagged.length} /viz/monitor_tagged`);
  if (!compared) out.push("no /viz/monitor_tagged message to compare");
  return { problems: out, compared };
}

export async function readAnalysis(dir) {
  const file = dir.endsWith(".json") ? dir : path.join(dir, "barcodes.json");
  return JSON.parse(await readFile(file, "utf8"));
}

// Whether a located bar is drawn under the file's slope.viz metadata.
function keeps(meta, b) {
  const beyond = meta.h1_beyond === "none" || meta.h1_beyond === undefined ? null : Number(meta.h1_beyond);
  const minP = Number(meta.h1_min_persistence ?? 0);
  if (beyond !== null && !(b.death !== null && b.death > beyond)) return false;
  const p = b.death === null ? Infinity : b.death - b.birth;
  return p >= minP;
}

// Problems of /viz/h1 against barcodes.json and the frame's particles and contacts.
export function h1Problems(messages, analysis, meta) {
  const out = [];
  if (!meta || meta.h1_min_persistence === undefined) return { problems: ["the file's slope.viz metadata has no h1_* keys (exported without --analysis?)"], compared: 0 };
  const at = (topic) => new Map(messages.filter((m) => m.topic === topic).map((m) => [m.logTime, m.obj]));
  const [h1, particles, contacts] = [at("/viz/h1"), at("/dem/particles"), at("/dem/contacts")];
  let compared = 0;
  let edges = 0;
  for (const f of analysis.frames) {
    const t = ns(f.time);
    const p = particles.get(t);
    if (!p) continue; // outside the exported window
    const where = `/viz/h1 @ ${t}`;
    const e = h1.get(t)?.entities?.[0];
    if (!e) {
      out.push(`${where}: no message at a frame the analysis read`);
      continue;
    }
    if (!p.x.length) {
      out.push(`${where}: /dem/particles has no plain positions (a --compact log); check a plain one`);
      continue;
    }
    compared++;
    const bars = f.h1_bars.filter((b) => keeps(meta, b));
    if (e.lines.length !== 3 * bars.length) {
      out.push(`${where}: ${e.lines.length} lines for ${bars.length} bars (${meta.h1_drawn}), expected 3 each`);
      continue;
    }
    const d = f.mean_diameter_mm / 1e3;
    const eps = (i, j) => Math.hypot(p.x[i] - p.x[j], p.y[i] - p.y[j]) / d;
    const pairs = new Set();
    if (analysis.filtration === "force") {
      const c = contacts.get(t);
      c?.i.forEach((i, k) => {
        if (c.kind[k] === 0 && c.force_n[k] > 0) pairs.add(`${Math.min(i, c.j[k])}-${Math.max(i, c.j[k])}`);
      });
    }
    const isEdge = (i, j, limit, what) => {
      edges++;
      if (analysis.filtration === "force") return pairs.has(`${Math.min(i, j)}-${Math.max(i, j)}`) || out.push(`${where}: ${what} ${i}-${j} is no contact of the frame`);
      const v = eps(i, j);
      return v <= limit * (1 + REL) + REL || out.push(`${where}: ${what} ${i}-${j} at ε ${v}, past ${limit}`);
    };
    bars.forEach((b, k) => {
      const [cycle, birth, tri] = e.lines.slice(3 * k, 3 * k + 3);
      const ids = [b.cycle, b.birth_edge, b.death_triangle ?? []];
      [cycle, birth, tri].forEach((l, n) => {
        const want = ids[n];
        if (l.points.length !== want.length || l.points.some((q, i) => q.x !== p.x[want[i]] || q.y !== p.y[want[i]]))
          out.push(`${where}: bar ${k} line ${n} does not pass through the centres of particles ${want}`);
      });
      const c = b.cycle;
      c.forEach((i, n) => isEdge(i, c[(n + 1) % c.length], b.birth, `bar ${k} cycle edge`));
      isEdge(b.birth_edge[0], b.birth_edge[1], b.birth, `bar ${k} birth edge`);
      if (analysis.filtration !== "force" && !close(eps(...b.birth_edge), b.birth)) out.push(`${where}: bar ${k} birth edge at ε ${eps(...b.birth_edge)}, not its birth ${b.birth}`);
      if (b.death_triangle) {
        const [x, y, z] = b.death_triangle;
        for (const [i, j] of [[x, y], [x, z], [y, z]]) isEdge(i, j, b.death, `bar ${k} death triangle side`);
        const top = Math.max(eps(x, y), eps(x, z), eps(y, z));
        if (analysis.filtration !== "force" && !close(top, b.death)) out.push(`${where}: bar ${k} death triangle at ε ${top}, not its death ${b.death}`);
      }
    });
  }
  if (!compared) out.push("no frame of the analysis in the file");
  return { problems: out.slice(0, 20), compared, edges };
}

// The top (z) of a primitive of a decoded scene entity, and the bottom of a plate cube.
function tops(e) {
  const z = [];
  for (const s of [...e.spheres, ...e.cubes]) z.push(s.pose.position.z + s.size.z / 2);
  for (const l of e.lines) for (const p of l.points) z.push(p.z + (l.pose?.position?.z ?? 0));
  for (const t of e.texts ?? []) z.push(t.pose.position.z);
  return z;
}

// Problems of the layout's 3D panel: anything drawn above the plate's bottom.
export function abovePlateProblems(messages, topics) {
  const plates = messages.filter((m) => m.topic === "/viz/plate");
  if (!plates.length) return [];
  let bottom = Infinity;
  for (const m of plates) for (const e of m.obj.entities) for (const c of e.cubes) bottom = Math.min(bottom, c.pose.position.z - c.size.z / 2);
  const out = [];
  for (const t of topics) {
    if (t === "/viz/plate") continue;
    let top = -Infinity;
    for (const m of messages) if (m.topic === t) for (const e of m.obj.entities) for (const z of tops(e)) top = Math.max(top, z);
    if (top >= bottom) out.push(`${t} reaches z = ${(top * 1e3).toFixed(2)} mm, above the plate's bottom at ${(bottom * 1e3).toFixed(2)} mm`);
  }
  return out;
}
