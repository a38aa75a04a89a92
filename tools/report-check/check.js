#!/usr/bin/env node
// Loads a slope report page (a study's index.html) in headless Chromium and
// fails unless: the page loads without console errors, page errors or failed
// requests; every <img> has decoded (naturalWidth > 0) and is laid out with a
// non-zero size; every inline <svg> is laid out with a non-zero size; the
// page holds at least --min-images images. Writes a full-page screenshot.
//
// usage: node check.js PAGE.html --screenshot OUT.png [--min-images N]
// Chromium: $CHROMIUM or /usr/bin/chromium (Debian's package).
'use strict';
const fs = require('fs');
const os = require('os');
const path = require('path');
const { pathToFileURL } = require('url');
const { chromium } = require('playwright-core');

function parseArgs(argv) {
  const a = { page: null, screenshot: null, minImages: 1 };
  for (let i = 0; i < argv.length; i++) {
    const v = argv[i];
    if (v === '--screenshot') a.screenshot = argv[++i];
    else if (v === '--min-images') a.minImages = Number(argv[++i]);
    else if (!a.page) a.page = v;
    else throw new Error(`unexpected argument ${v}`);
  }
  if (!a.page || !a.screenshot || !Number.isInteger(a.minImages)) {
    throw new Error('usage: node check.js PAGE.html --screenshot OUT.png [--min-images N]');
  }
  return a;
}

async function main() {
  const args = parseArgs(process.argv.slice(2));
  const page_path = path.resolve(args.page);
  if (!fs.existsSync(page_path)) throw new Error(`${page_path} does not exist`);
  const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
  if (!fs.existsSync(executablePath)) {
    throw new Error(`${executablePath} not found: apt-get install -y chromium (or set CHROMIUM)`);
  }
  // A fresh profile each run (Playwright passes it as --user-data-dir).
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'report-check-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath,
    headless: true,
    args: [
      '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
    ],
    viewport: { width: 1400, height: 900 },
  });
  const problems = [];
  try {
    const page = context.pages()[0] || (await context.newPage());
    page.on('console', (m) => {
      if (m.type() === 'error') problems.push(`console error: ${m.text()}`);
    });
    page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
    page.on('requestfailed', (r) =>
      problems.push(`request failed: ${r.url()} (${r.failure() ? r.failure().errorText : '?'})`));
    const resp = await page.goto(pathToFileURL(page_path).href, { waitUntil: 'load', timeout: 60000 });
    if (resp && !resp.ok()) problems.push(`page status ${resp.status()}`);
    // Decode every image before measuring (the load event has fired, so a
    // broken one is already settled).
    const found = await page.evaluate(async () => {
      const imgs = Array.from(document.images);
      await Promise.all(imgs.map((i) => (i.decode ? i.decode().catch(() => {}) : null)));
      const box = (el) => { const r = el.getBoundingClientRect(); return [r.width, r.height]; };
      return {
        images: imgs.map((i) => ({ src: i.getAttribute('src'), complete: i.complete,
          natural: [i.naturalWidth, i.naturalHeight], box: box(i) })),
        svgs: Array.from(document.querySelectorAll('svg')).filter((s) => !s.parentElement.closest('svg'))
          .map((s, k) => ({ index: k, box: box(s) })),
        title: document.title,
      };
    });
    for (const i of found.images) {
      if (!i.complete || i.natural[0] === 0 || i.natural[1] === 0) {
        problems.push(`image not rendered: ${i.src} (complete=${i.complete}, natural ${i.natural.join('x')})`);
      } else if (i.box[0] <= 0 || i.box[1] <= 0) {
        problems.push(`image laid out with zero size: ${i.src} (${i.box.join('x')})`);
      }
    }
    for (const s of found.svgs) {
      if (s.box[0] <= 0 || s.box[1] <= 0) problems.push(`inline svg #${s.index} has zero size (${s.box.join('x')})`);
    }
    const count = found.images.length + found.svgs.length;
    if (count < args.minImages) problems.push(`only ${count} images/svgs on the page, expected at least ${args.minImages}`);
    await page.screenshot({ path: args.screenshot, fullPage: true });
    const size = fs.statSync(args.screenshot).size;
    console.log(`${page_path}: "${found.title}", ${found.images.length} images, ${found.svgs.length} inline svgs; screenshot ${args.screenshot} (${size} bytes)`);
  } finally {
    await context.close();
    fs.rmSync(profile, { recursive: true, force: true });
  }
  if (problems.length) {
    for (const p of problems) console.error(`FAIL ${p}`);
    console.error(`${problems.length} problem(s) on ${page_path}`);
    process.exit(1);
  }
  console.log('report check passed');
}

main().catch((e) => { console.error(`error: ${e.message}`); process.exit(2); });
