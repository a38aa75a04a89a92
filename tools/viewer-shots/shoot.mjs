#!/usr/bin/env node
// Screenshots of slope's viewer topics in a real Lichtblick web build: one per
// topic group, each the layout export-viz wrote with only that group's 3D topics
// shown, at one log time. A small server on loopback serves the build (with the
// layout as its default, the placeholder Lichtblick's own deployments fill) and
// the .mcap with HTTP Range requests; Debian's Chromium opens it as a remote file.
//
// usage: node shoot.mjs --app WEB_BUILD_DIR --mcap FILE.mcap --layout LAYOUT.json
//                       --time SECONDS --out DIR [--wait SECONDS]
import http from "node:http";
import { createReadStream } from "node:fs";
import { readFile, stat, mkdir } from "node:fs/promises";
import path from "node:path";
import { chromium } from "playwright-core";

const arg = (name, dflt) => {
  const k = process.argv.indexOf(`--${name}`);
  if (k < 0 && dflt === undefined) throw new Error(`missing --${name}`);
  return k < 0 ? dflt : process.argv[k + 1];
};
const app = arg("app");
const mcap = arg("mcap");
const layout = JSON.parse(await readFile(arg("layout"), "utf8"));
const time = Number(arg("time"));
const out = arg("out");
const waitS = Number(arg("wait", "20"));
const PLACEHOLDER = "/*LICHTBLICK_SUITE_DEFAULT_LAYOUT_PLACEHOLDER*/";

// The topic groups: the drawing alone, then each reading on top of it.
const DRAWING = ["/viz/particles", "/viz/force_chains", "/viz/broken_bonds", "/viz/plate"];
const GROUPS = [
  ["drawing", DRAWING],
  ["slip", [...DRAWING, "/viz/slip"]],
  ["monitor", [...DRAWING, "/viz/monitor"]],
  ["h1", [...DRAWING, "/viz/h1"]],
];

let current = layout;
const types = { ".html": "text/html", ".js": "text/javascript", ".css": "text/css", ".json": "application/json", ".wasm": "application/wasm", ".svg": "image/svg+xml", ".png": "image/png", ".woff2": "font/woff2", ".ttf": "font/ttf" };
const server = http.createServer(async (req, res) => {
  const url = new URL(req.url, "http://x");
  res.setHeader("Access-Control-Allow-Origin", "*");
  res.setHeader("Access-Control-Allow-Headers", "Range");
  res.setHeader("Access-Control-Expose-Headers", "Content-Length, Content-Range, Accept-Ranges");
  if (req.method === "OPTIONS") return res.end();
  try {
    if (url.pathname === "/data.mcap") {
      const size = (await stat(mcap)).size;
      const m = /bytes=(\d+)-(\d*)/.exec(req.headers.range ?? "");
      res.setHeader("Accept-Ranges", "bytes");
      if (!m) {
        res.writeHead(200, { "Content-Length": size, "Content-Type": "application/octet-stream" });
        return createReadStream(mcap).pipe(res);
      }
      const start = Number(m[1]);
      const end = m[2] ? Math.min(Number(m[2]), size - 1) : size - 1;
      res.writeHead(206, { "Content-Length": end - start + 1, "Content-Range": `bytes ${start}-${end}/${size}`, "Content-Type": "application/octet-stream" });
      return createReadStream(mcap, { start, end }).pipe(res);
    }
    let file = path.join(app, decodeURIComponent(url.pathname));
    if (url.pathname === "/" || !(await stat(file).catch(() => null))?.isFile()) file = path.join(app, "index.html");
    if (file.endsWith("index.html")) {
      const html = (await readFile(file, "utf8")).replace(PLACEHOLDER, JSON.stringify(current));
      res.writeHead(200, { "Content-Type": "text/html" });
      return res.end(html);
    }
    res.writeHead(200, { "Content-Type": types[path.extname(file)] ?? "application/octet-stream" });
    createReadStream(file).pipe(res);
  } catch (e) {
    res.writeHead(500);
    res.end(String(e));
  }
});
await new Promise((ok) => server.listen(0, "127.0.0.1", ok));
const base = `http://127.0.0.1:${server.address().port}`;

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--use-gl=swiftshader", "--enable-unsafe-swiftshader"],
});
await mkdir(out, { recursive: true });
const stamp = new Date(time * 1000).toISOString();
let failed = 0;
for (const [name, topics] of GROUPS) {
  current = structuredClone(layout);
  const [, d3] = Object.entries(current.configById).find(([id]) => id.startsWith("3D!"));
  for (const t of Object.keys(d3.topics)) d3.topics[t].visible = topics.includes(t);
  const context = await browser.newContext({ viewport: { width: 1600, height: 1000 } });
  const page = await context.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  const url = `${base}/?openIn=web&ds=remote-file&ds.url=${encodeURIComponent(base + "/data.mcap")}&time=${encodeURIComponent(stamp)}`;
  await page.goto(url, { waitUntil: "load" });
  await page.waitForSelector("canvas", { timeout: 60_000 }).catch(() => errors.push("no canvas after 60 s"));
  if (name === GROUPS[0][0]) {
    // what the viewer warns about (its Alerts tab), for docs/viewer.md
    await page.waitForTimeout(waitS * 1000);
    await page.getByRole("tab", { name: /Alerts/ }).click({ timeout: 10_000 }).catch(() => {});
    await page.waitForTimeout(1000);
    const text = await page.locator("body").innerText();
    const at = text.indexOf("Alerts");
    console.log(`alerts: ${text.slice(at, at + 400).replace(/\s+/g, " ")}`);
  }
  // the left sidebar (panel settings) takes a fifth of the window: hide it
  const sidebar = page.getByText("Select a panel to edit its settings.");
  for (let k = 0; k < 5 && (await sidebar.isVisible()); k++) {
    await page.click('[data-testid="left-sidebar-button"]', { timeout: 10_000, force: true }).catch(() => {});
    await page.waitForTimeout(1000);
  }
  await page.mouse.move(800, 990);
  if (await sidebar.isVisible()) errors.push("the left sidebar is still open");
  await page.waitForTimeout(waitS * 1000);
  const file = path.join(out, `viewer-${name}.png`);
  await page.screenshot({ path: file });
  console.log(`${file}: ${topics.join(", ")} at ${stamp}${errors.length ? `; page errors: ${errors.slice(0, 3).join(" | ")}` : ""}`);
  failed += errors.length > 0;
  await context.close();
}
await browser.close();
server.close();
process.exitCode = failed ? 1 : 0;
