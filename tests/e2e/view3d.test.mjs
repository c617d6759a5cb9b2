// The 3-D view (issue 15) in the release web build: `?example=fig1` on a laptop window at scale 1
// (mouse) and a phone window at scale 2 (touch), started as real devices (lib/browser.mjs). Checks:
// a non-blank 3-D scene with selected samples, reshaped and untouched trajectories and a surface; a
// drag orbits, the wheel and a pinch zoom; a stroke on the drawing plane adds samples and undo takes
// it back; a click in Launch mode adds a trajectory; the orbit benchmark's frame times; no console
// errors. Run: node --test tests/e2e/
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { decodePng, pixel, colourDistance } from './lib/png.mjs';
import { WINDOWS, launchDevice, setViewport } from './lib/browser.mjs';
import { pinch, tap, touchDrag } from './lib/input.mjs';
import { serveDir } from './lib/server.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const DIST = path.join(ROOT, 'dist');
const ARTIFACTS = path.join(ROOT, 'test-artifacts');

let server;

before(async () => {
  await fs.access(path.join(DIST, 'index.html')).catch(() => {
    throw new Error('dist/index.html missing: run `trunk build --release` first');
  });
  await fs.mkdir(ARTIFACTS, { recursive: true });
  server = await serveDir(DIST);
});

after(async () => {
  await server?.close();
});

const centre = (r) => ({ x: 0.5 * (r[0] + r[2]), y: 0.5 * (r[1] + r[3]) });

/** A page at `win` and `scale` on a fresh profile, opened at `query`, with its errors collected. */
async function open(win, scale, query) {
  const profile = await fs.mkdtemp(path.join(os.tmpdir(), 'gpmds-3d-'));
  const context = await launchDevice(profile, { ...win, scale });
  const page = context.pages()[0] ?? (await context.newPage());
  const errors = [];
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(m.text());
  });
  page.on('pageerror', (e) => errors.push(String(e)));
  const cdp = await context.newCDPSession(page);
  await setViewport(cdp, win);
  await page.goto(`${server.url}?${query}`, { waitUntil: 'load' });
  const status = async () => JSON.parse(await page.evaluate(() => window.gpmdsStatus()));
  const close = async () => {
    await context.close();
    await fs.rm(profile, { recursive: true, force: true });
  };
  return { page, cdp, errors, status, close };
}

/** Waits until the 3-D scene is complete (trajectories and surface for the current model). */
async function settled(page, timeout = 120_000) {
  await page.waitForFunction(
    () => {
      if (typeof window.gpmdsStatus !== 'function') return false;
      const s = JSON.parse(window.gpmdsStatus()).spatial;
      return s && s.scene.progress >= 1 && s.scene.trajectories > 0;
    },
    null,
    { timeout },
  );
}

/** Mouse drag from `a` to `b` in `steps` moves. */
async function mouseDrag(page, a, b, steps = 20) {
  await page.mouse.move(a.x, a.y);
  await page.mouse.down();
  for (let k = 1; k <= steps; k++) {
    await page.mouse.move(a.x + ((b.x - a.x) * k) / steps, a.y + ((b.y - a.y) * k) / steps);
  }
  await page.mouse.up();
}

/** Fraction of sampled canvas pixels that differ from the background, and distinct colours. */
function coverage(img, canvas, scale) {
  const [x0, y0, x1, y1] = canvas.map((v) => Math.round(v * scale));
  const bg = pixel(img, x1 - 6 * scale, y0 + 60 * scale);
  let differing = 0, total = 0;
  const colours = new Set();
  for (let y = y0; y < y1; y += 3 * scale) {
    for (let x = x0; x < x1; x += 3 * scale) {
      const p = pixel(img, x, y);
      total++;
      if (colourDistance(p, bg) > 30) differing++;
      colours.add((p[0] >> 3) * 1024 + (p[1] >> 3) * 32 + (p[2] >> 3));
    }
  }
  return { fraction: differing / total, colours: colours.size };
}

test('laptop: ?example=fig1 shows the 3-D scene, and orbit, zoom, strokes, undo and launches work', async () => {
  const { page, errors, status, close } = await open(WINDOWS.laptop, 1, 'example=fig1');
  try {
    await settled(page);
    let s = await status();
    assert.equal(s.space, '3d');
    const sp = s.spatial;
    assert.ok(sp.selected > 5 && sp.selected < sp.collected, `selected ${sp.selected} of ${sp.collected}`);
    assert.ok(sp.scene.reshaped > 0 && sp.scene.reshaped < sp.scene.trajectories, JSON.stringify(sp.scene));
    assert.equal(sp.scene.reached, sp.scene.trajectories, 'every trajectory reaches the attractor');
    assert.ok(sp.scene.surface_triangles > 100, JSON.stringify(sp.scene));
    assert.ok(sp.drawn_triangles > 100 && sp.primitives > 1000, JSON.stringify(sp));
    const img = decodePng(await page.screenshot({ path: path.join(ARTIFACTS, 'view3d-fig1.png') }));
    const cov = coverage(img, s.canvas, 1);
    assert.ok(cov.fraction > 0.05, `only ${(100 * cov.fraction).toFixed(1)}% of the view differs from the background`);
    assert.ok(cov.colours > 40, `only ${cov.colours} colours`);

    // A drag turns the camera; the wheel zooms.
    const c = centre(s.canvas);
    const before = sp.camera;
    await mouseDrag(page, c, { x: c.x + 150, y: c.y + 40 });
    await page.waitForFunction((y) => JSON.parse(window.gpmdsStatus()).spatial.camera.yaw_deg !== y, before.yaw_deg);
    s = await status();
    assert.ok(Math.abs(s.spatial.camera.pitch_deg - before.pitch_deg) > 5, JSON.stringify(s.spatial.camera));
    await page.mouse.move(c.x, c.y);
    await page.mouse.wheel(0, -400);
    await page.waitForFunction((d) => JSON.parse(window.gpmdsStatus()).spatial.camera.distance < d, before.distance);

    // Draw mode: a stroke on the plane through the attractor adds samples; Ctrl+Z takes it back.
    await page.mouse.click(...Object.values(centre(s.widgets['view3d.draw'])));
    const counts = s.spatial;
    await mouseDrag(page, { x: c.x - 120, y: c.y - 60 }, { x: c.x + 100, y: c.y - 90 }, 30);
    await page.waitForFunction((n) => JSON.parse(window.gpmdsStatus()).spatial.strokes > n, counts.strokes);
    s = await status();
    assert.ok(s.spatial.collected > counts.collected + 5, `${counts.collected} -> ${s.spatial.collected}`);
    await page.keyboard.press('Control+z');
    await page.waitForFunction((n) => JSON.parse(window.gpmdsStatus()).spatial.strokes === n, counts.strokes);
    assert.equal((await status()).spatial.collected, counts.collected);

    // Launch mode: a click launches one more trajectory from the plane.
    await page.mouse.click(...Object.values(centre(s.widgets['view3d.launch'])));
    await settled(page);
    const n = (await status()).spatial.scene.trajectories;
    await page.mouse.click(c.x + 60, c.y - 30);
    await page.waitForFunction(
      (k) => {
        const sc = JSON.parse(window.gpmdsStatus()).spatial.scene;
        return sc.trajectories === k + 1 && sc.progress >= 1;
      },
      n,
      { timeout: 60_000 },
    );
    assert.equal((await status()).last_error, null);
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});

test('phone at scale 2: touch orbits, a pinch zooms, a touch stroke on the plane adds samples', async () => {
  const { page, cdp, errors, status, close } = await open(WINDOWS.phone, 2, 'example=fig1');
  try {
    await settled(page);
    let s = await status();
    assert.equal(s.space, '3d');
    assert.ok(s.narrow, 'a phone gets the narrow layout');
    const img = decodePng(await page.screenshot({ path: path.join(ARTIFACTS, 'view3d-phone.png') }));
    assert.ok(coverage(img, s.canvas, 2).fraction > 0.05, 'blank 3-D view on the phone');
    const c = centre(s.canvas);
    const before = s.spatial.camera;
    await touchDrag(cdp, c, { x: c.x + 90, y: c.y + 30 }, 16);
    await page.waitForFunction((y) => JSON.parse(window.gpmdsStatus()).spatial.camera.yaw_deg !== y, before.yaw_deg);
    await pinch(cdp, c, 60, 160);
    await page.waitForFunction((d) => JSON.parse(window.gpmdsStatus()).spatial.camera.distance < 0.9 * d, before.distance);
    s = await status();
    await tap(cdp, centre(s.widgets['view3d.draw']));
    await page.waitForFunction(() => JSON.parse(window.gpmdsStatus()).widgets['view3d.draw'] !== undefined);
    const counts = (await status()).spatial;
    await touchDrag(cdp, { x: c.x - 80, y: c.y + 40 }, { x: c.x + 70, y: c.y - 20 }, 24);
    await page.waitForFunction((n) => JSON.parse(window.gpmdsStatus()).spatial.strokes > n, counts.strokes);
    assert.ok((await status()).spatial.collected > counts.collected + 5);
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});

test('orbit benchmark: M >= 500, frame CPU while orbiting, the longest scene step of a frame at load and after a stroke', async () => {
  const { page, errors, close } = await open(WINDOWS.laptop, 1, 'bench=orbit');
  try {
    await page.waitForFunction(
      () => typeof window.gpmdsStatus === 'function' && JSON.parse(window.gpmdsStatus()).spatial?.orbit_bench?.done,
      null,
      { timeout: 300_000, polling: 500 },
    );
    const report = JSON.parse(await page.evaluate(() => window.gpmdsStatus())).spatial.orbit_bench;
    await fs.writeFile(path.join(ARTIFACTS, 'bench-orbit.json'), JSON.stringify(report, null, 2));
    assert.ok(report.m >= 500, JSON.stringify(report));
    assert.equal(report.frames, 180);
    assert.ok(report.p95 > 0 && report.build_max > 0, JSON.stringify(report));
    // The stroke after the orbit grew the GP and its rebuild was spread over frames.
    assert.ok(report.stroke_m > report.m && report.stroke_frames > 1 && report.stroke_build_max > 0, JSON.stringify(report));
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});
