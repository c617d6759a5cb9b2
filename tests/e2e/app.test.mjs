// Browser end-to-end test of the release web build (dist/, from `trunk build --release`), driven by
// playwright-core in Debian's headless chromium (WebGL2 through SwiftShader).
// Run: node --test tests/e2e/
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { decodePng, pixel, colourDistance } from './lib/png.mjs';
import { runBench } from './lib/bench.mjs';
import { VIEWPORT, launchBrowser, launchHeadless } from './lib/browser.mjs';
import { serveDir } from './lib/server.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const DIST = path.join(ROOT, 'dist');
const ARTIFACTS = path.join(ROOT, 'test-artifacts');
// The side panel is 290 points wide (app/src/layout.rs: PANEL_WIDTH); right of it is the canvas.
const CANVAS = { left: 300, top: 10, right: VIEWPORT.width - 10, bottom: VIEWPORT.height - 10 };

let server, context, page, profile;
const consoleErrors = [];
const pageErrors = [];

async function status() {
  const text = await page.evaluate(() => window.gpmdsStatus());
  return JSON.parse(text);
}

async function screenshot(name) {
  const buf = await page.screenshot({ path: path.join(ARTIFACTS, name) });
  return decodePng(buf);
}

before(async () => {
  await fs.access(path.join(DIST, 'index.html')).catch(() => {
    throw new Error('dist/index.html missing: run `trunk build --release` first');
  });
  await fs.mkdir(ARTIFACTS, { recursive: true });
  server = await serveDir(DIST);
  profile = await fs.mkdtemp(path.join(os.tmpdir(), 'gpmds-chromium-'));
  context = await launchHeadless(profile);
  page = context.pages()[0] ?? (await context.newPage());
  page.on('console', (msg) => {
    if (msg.type() === 'error') consoleErrors.push(msg.text());
  });
  page.on('pageerror', (err) => pageErrors.push(String(err)));
  await page.goto(server.url, { waitUntil: 'load' });
  await page.waitForFunction(
    () => typeof window.gpmdsStatus === 'function' && JSON.parse(window.gpmdsStatus()).frames > 2,
    null,
    { timeout: 90_000 },
  );
});

after(async () => {
  await context?.close();
  await server?.close();
  if (profile) await fs.rm(profile, { recursive: true, force: true });
});

test('the app starts: loading text gone, no error box', async () => {
  assert.equal(await page.locator('#loading_text').count(), 0, 'loading text still shown');
  assert.equal(await page.locator('#gpmds_error').isVisible(), false, 'error box is visible');
});

test('the canvas draws into the opaque WebGL2 context the app created (no multisampling, no depth)', async () => {
  // getContext returns the canvas's existing context: the one created before eframe started.
  const attrs = await page.evaluate(() => {
    const gl = document.getElementById('gpmds_canvas').getContext('webgl2');
    return gl && gl.getContextAttributes();
  });
  assert.ok(attrs, 'no WebGL2 context on the canvas');
  assert.deepEqual(
    { alpha: attrs.alpha, antialias: attrs.antialias, depth: attrs.depth, stencil: attrs.stencil },
    { alpha: false, antialias: false, depth: false, stencil: false },
  );
});

test('gpmdsStatus() is JSON with the documented fields, and frames advance', async () => {
  const s1 = await status();
  for (const key of ['frames', 'collected', 'selected', 'rejected', 'revision', 'frame_cpu_ms_p95', 'last_error']) {
    assert.ok(key in s1, `status lacks ${key}: ${JSON.stringify(s1)}`);
  }
  assert.equal(s1.last_error, null);
  assert.equal(typeof s1.frames, 'number');
  // egui repaints on input: hovering the canvas must produce new frames.
  for (let i = 0; i < 5; i++) await page.mouse.move(600 + 20 * i, 400);
  await page.waitForFunction((f) => JSON.parse(window.gpmdsStatus()).frames > f, s1.frames, { timeout: 20_000 });
  const s2 = await status();
  assert.ok(s2.frames > s1.frames, `frames ${s1.frames} -> ${s2.frames}`);
  assert.ok(s2.streamlines > 10, `only ${s2.streamlines} streamlines`);
});

test('the canvas is not blank', async () => {
  const img = await screenshot('app-initial.png');
  const bg = pixel(img, CANVAS.left + 5, CANVAS.bottom - 40);
  let differing = 0, total = 0;
  const colours = new Set();
  for (let y = CANVAS.top; y < CANVAS.bottom; y += 3) {
    for (let x = CANVAS.left; x < CANVAS.right; x += 3) {
      const p = pixel(img, x, y);
      total++;
      if (colourDistance(p, bg) > 30) differing++;
      colours.add((p[0] >> 3) * 1024 + (p[1] >> 3) * 32 + (p[2] >> 3));
    }
  }
  const fraction = differing / total;
  assert.ok(fraction > 0.03, `only ${(100 * fraction).toFixed(2)}% of canvas pixels differ from the background`);
  assert.ok(colours.size > 40, `only ${colours.size} distinct colours`);
});

test('a left drag draws a stroke along its path', async () => {
  const before = await screenshot('app-before-drag.png');
  const s0 = await status();
  const a = { x: 700, y: 250 };
  const b = { x: 1050, y: 560 };
  await page.mouse.move(a.x, a.y);
  await page.mouse.down();
  await page.mouse.move(b.x, b.y, { steps: 25 });
  await page.mouse.up();
  await page.waitForFunction((n) => JSON.parse(window.gpmdsStatus()).strokes > n, s0.strokes, { timeout: 20_000 });
  await page.waitForTimeout(300);
  // Move away so the hover read-out is the only thing that changes near the pointer.
  await page.mouse.move(CANVAS.left + 40, CANVAS.top + 40);
  const s1 = await status();
  assert.ok(s1.collected >= s0.collected + 10, `collected ${s0.collected} -> ${s1.collected}`);
  assert.ok(s1.revision > s0.revision, `revision ${s0.revision} -> ${s1.revision}`);
  assert.ok(s1.selected > s0.selected, `selected ${s0.selected} -> ${s1.selected}`);
  // The GP's rows: the selected samples plus at most two funnel rows beside each.
  assert.ok(s1.m >= s1.selected && s1.m <= 3 * s1.selected, `M ${s1.m}, selected ${s1.selected}`);
  const afterImg = await screenshot('app-after-drag.png');
  let changed = 0;
  const n = 40;
  for (let k = 2; k < n - 2; k++) {
    const x = a.x + ((b.x - a.x) * k) / n;
    const y = a.y + ((b.y - a.y) * k) / n;
    if (colourDistance(pixel(before, x, y), pixel(afterImg, x, y)) > 40) changed++;
  }
  assert.ok(changed >= 0.8 * (n - 4), `only ${changed}/${n - 4} points along the drag changed colour`);
});

test('shift+click launches a trajectory', async () => {
  const s0 = await status();
  const p = { x: 420, y: 650 };
  await page.mouse.move(CANVAS.left + 40, CANVAS.top + 40);
  const before = await screenshot('app-before-launch.png');
  await page.keyboard.down('Shift');
  await page.mouse.move(p.x, p.y);
  await page.mouse.down();
  await page.mouse.up();
  await page.keyboard.up('Shift');
  await page.waitForFunction((n) => JSON.parse(window.gpmdsStatus()).trajectories > n, s0.trajectories, { timeout: 20_000 });
  await page.mouse.move(CANVAS.left + 40, CANVAS.top + 40);
  await page.waitForTimeout(1500);
  const s1 = await status();
  assert.equal(s1.strokes, s0.strokes, 'a click must not add a stroke');
  const afterImg = await screenshot('app-after-launch.png');
  // The trajectory starts at the click: pixels around it change.
  let changed = 0;
  for (let dy = -6; dy <= 6; dy += 2) {
    for (let dx = -6; dx <= 6; dx += 2) {
      if (colourDistance(pixel(before, p.x + dx, p.y + dy), pixel(afterImg, p.x + dx, p.y + dy)) > 40) changed++;
    }
  }
  assert.ok(changed >= 5, `only ${changed} pixels changed around the launch point`);
});

test('examples load from the URL (?example=N) and render', async () => {
  const ex = await context.newPage();
  ex.on('pageerror', (err) => pageErrors.push(String(err)));
  ex.on('console', (msg) => {
    if (msg.type() === 'error') consoleErrors.push(msg.text());
  });
  for (const n of [0, 2, 3]) {
    await ex.goto(`${server.url}?example=${n}`, { waitUntil: 'load' });
    await ex.waitForFunction(
      () => typeof window.gpmdsStatus === 'function' && JSON.parse(window.gpmdsStatus()).selected > 3,
      null,
      { timeout: 60_000 },
    );
    await ex.mouse.move(CANVAS.left + 40, CANVAS.top + 40);
    await ex.waitForTimeout(400);
    await ex.screenshot({ path: path.join(ARTIFACTS, `app-example-${n}.png`) });
  }
  await ex.close();
});

test('the convergence layer finishes a pass on the "Limits" example, reports its counts and shades the trapped starts', async () => {
  const cv = await context.newPage();
  cv.on('pageerror', (err) => pageErrors.push(String(err)));
  cv.on('console', (msg) => {
    if (msg.type() === 'error') consoleErrors.push(msg.text());
  });
  await cv.goto(`${server.url}?example=4&off=particles`, { waitUntil: 'load' });
  await cv.waitForFunction(
    () => {
      if (typeof window.gpmdsStatus !== 'function') return false;
      const s = JSON.parse(window.gpmdsStatus());
      return s.selected > 3 && s.convergence && s.convergence.passes >= 1 && !s.convergence.running;
    },
    null,
    { timeout: 180_000, polling: 250 },
  );
  await cv.mouse.move(CANVAS.left + 40, CANVAS.top + 40);
  await cv.waitForTimeout(300);
  const s = JSON.parse(await cv.evaluate(() => window.gpmdsStatus()));
  const c = s.convergence;
  console.log(`convergence: ${JSON.stringify(c)}`);
  const counts = c.counts;
  const total = counts.reached + counts.cycle + counts.stall + counts.too_slow + counts.diverged;
  assert.equal(total, c.cells, `counts ${JSON.stringify(counts)} do not add up to ${c.cells} cells`);
  assert.ok(c.cells > 500, `only ${c.cells} cells`);
  assert.ok(counts.cycle > counts.reached, `the loop should catch most starts: ${JSON.stringify(counts)}`);
  assert.ok(counts.reached > 0, 'starts inside the loop still reach x*');
  assert.equal(s.last_error, null, `last_error: ${s.last_error}`);
  // The trapped starts are shaded: the canvas corner (outside the loop) is tinted purple.
  const img = decodePng(await cv.screenshot({ path: path.join(ARTIFACTS, 'app-convergence.png') }));
  let tinted = 0;
  for (let dy = 0; dy < 5; dy++) {
    for (let dx = 0; dx < 5; dx++) {
      const [r, g, b] = pixel(img, CANVAS.left + 30 + 15 * dx, CANVAS.bottom - 120 + 15 * dy);
      if (b > g + 20 && r > g) tinted++;
    }
  }
  assert.ok(tinted >= 15, `only ${tinted}/25 pixels near the canvas corner carry the cycle colour`);
  await cv.close();
});

test('?bench=draw replays a drawing session and reports frame-time percentiles', async () => {
  const bench = await context.newPage();
  bench.on('console', (msg) => {
    if (msg.type() === 'error') consoleErrors.push(msg.text());
    if (msg.text().includes('bench=draw')) console.log(msg.text());
  });
  bench.on('pageerror', (err) => pageErrors.push(String(err)));
  const s = await runBench(bench, server.url, { timeout: 240_000 });
  console.log(`bench: ${JSON.stringify(s.bench)}`);
  await bench.screenshot({ path: path.join(ARTIFACTS, 'app-bench.png') });
  await fs.writeFile(path.join(ARTIFACTS, 'bench.json'), JSON.stringify(s.bench, null, 2));
  await bench.close();
  assert.ok(s.bench.frames >= 200, `only ${s.bench.frames} measured frames`);
  for (const k of ['p50', 'p95', 'max']) assert.equal(typeof s.bench[k], 'number', `${k} missing`);
  // The percentiles are the nearest-rank ones of the frames reported in the timeline (recomputed here).
  const cpu = s.bench.timeline.map(([, ms]) => ms).sort((a, b) => a - b);
  assert.equal(cpu.length, s.bench.frames, 'one timeline entry per measured frame');
  const rank = (q) => cpu[Math.min(cpu.length, Math.max(1, Math.ceil(q * cpu.length))) - 1];
  for (const [k, q] of [['p50', 0.5], ['p95', 0.95], ['max', 1]]) {
    assert.ok(Math.abs(s.bench[k] - rank(q)) < 1e-3, `${k} ${s.bench[k]} vs ${rank(q)} from the timeline`);
  }
  const parts = s.bench.parts;
  assert.ok(parts.slowest_frames >= 1 && parts.p50.update > 0, `no frame parts: ${JSON.stringify(parts)}`);
  assert.ok(parts.slowest.update <= parts.slowest_cpu, 'the update is part of the frame CPU time');
  assert.ok(s.bench.selected >= 900, `only ${s.bench.selected} selected points before the measured stroke`);
  assert.equal(s.bench.warmup_frames, s.bench.frames, 'the same stroke is drawn once unmeasured first');
  assert.equal(typeof s.bench.warmup_p95, 'number', 'warm-up percentile missing');
  assert.equal(s.last_error, null, `last_error: ${s.last_error}`);
});

/** Dispatches a file drop of `text` named `name` onto the canvas (as a user dragging a file in). */
async function dropFile(target, name, text) {
  await target.evaluate(({ name, text }) => {
    const dt = new DataTransfer();
    dt.items.add(new File([text], name));
    const canvas = document.getElementById('gpmds_canvas') ?? document.querySelector('canvas');
    for (const type of ['dragenter', 'dragover', 'drop']) {
      canvas.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  }, { name, text });
}

test('dropped files: a CSV of demonstrations loads, a corrupt session shows a message and changes nothing', async () => {
  const s0 = await status();
  const before = await screenshot('app-before-drop.png');
  let csv = 'demo,t,x,y\n';
  for (let d = 0; d < 2; d++) {
    for (let i = 0; i < 120; i++) {
      const u = i / 119;
      csv += `${d},${2 * u},${-40 * (1 - u)},${(20 + 5 * d) * Math.sin(Math.PI * u) * (1 - u)}\n`;
    }
  }
  await dropFile(page, 'arcs.csv', csv);
  await page.waitForTimeout(1500);
  const s1 = await status();
  assert.equal(s1.last_error, null, `CSV drop: ${s1.last_error}`);
  const withDemos = await screenshot('app-after-drop.png');
  let changed = 0;
  for (let y = CANVAS.top; y < CANVAS.bottom; y += 7) {
    for (let x = CANVAS.left; x < CANVAS.right; x += 7) {
      if (colourDistance(pixel(before, x, y), pixel(withDemos, x, y)) > 30) changed++;
    }
  }
  assert.ok(changed > 10, `the demonstrations did not show (${changed} pixels changed)`);
  await dropFile(page, 'broken.json', '{"format": "gpmds-session", "version": 1');
  await page.waitForFunction(
    () => (JSON.parse(window.gpmdsStatus()).last_error ?? '').includes('broken.json'),
    null,
    { timeout: 15_000 },
  );
  const s2 = await status();
  assert.equal(s2.selected, s0.selected, 'a corrupt session changed the model');
  assert.equal(s2.strokes, s0.strokes, 'a corrupt session changed the strokes');
});

test('the session survives a reload, its share link reproduces it elsewhere, a broken link is reported', async () => {
  const s0 = await status();
  assert.ok(s0.selected > 0, 'earlier tests should have drawn a stroke');
  await page.waitForTimeout(2500); // the app saves (at most) once a second after a change
  // The 2-D session's slot (the 3-D view has its own, `gpmds.session3d`: app/src/share_io.rs).
  const link = await page.evaluate(() => localStorage.getItem('gpmds.session'));
  assert.ok(link && link.startsWith('s1.'), `no saved 2-D session in localStorage: ${link}`);
  await page.reload({ waitUntil: 'load' });
  await page.waitForFunction(
    () => typeof window.gpmdsStatus === 'function' && JSON.parse(window.gpmdsStatus()).frames > 2,
    null,
    { timeout: 90_000 },
  );
  const s1 = await status();
  assert.equal(s1.selected, s0.selected, `after reload: selected ${s0.selected} -> ${s1.selected}`);
  assert.equal(s1.strokes, s0.strokes);
  const browser = await launchBrowser();
  try {
    const fresh = await (await browser.newContext({ viewport: VIEWPORT })).newPage();
    fresh.on('pageerror', (err) => pageErrors.push(String(err)));
    await fresh.goto(`${server.url}#${link}`, { waitUntil: 'load' });
    await fresh.waitForFunction(
      (n) => typeof window.gpmdsStatus === 'function' && JSON.parse(window.gpmdsStatus()).selected === n,
      s0.selected,
      { timeout: 60_000 },
    );
    await fresh.goto(`${server.url}?fresh#s1.this-is-not-a-session`, { waitUntil: 'load' });
    await fresh.waitForFunction(
      () => typeof window.gpmdsStatus === 'function' && JSON.parse(window.gpmdsStatus()).frames > 2,
      null,
      { timeout: 60_000 },
    );
    const bad = JSON.parse(await fresh.evaluate(() => window.gpmdsStatus()));
    assert.ok((bad.last_error ?? '').includes('not loaded'), `broken link: last_error = ${bad.last_error}`);
    assert.equal(bad.selected, 0);
  } finally {
    await browser.close();
  }
});

test('no console errors or page errors', () => {
  assert.deepEqual(pageErrors, [], `page errors: ${pageErrors.join('\n')}`);
  assert.deepEqual(consoleErrors, [], `console errors: ${consoleErrors.join('\n')}`);
});
