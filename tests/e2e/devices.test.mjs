// The device matrix of issue 12: the release web build (dist/) on a laptop (1280x800), a tablet
// (1024x768) and a phone (412x860) window at device scales 1, 2 and 3, each started the way a real
// high-DPI screen runs (lib/browser.mjs: launchDevice), with mouse, touch (CDP touch events) and pen
// (CDP pointer events with pointerType "pen") input.
//
// Every combination runs the input checks (they are what differs between scales: hit testing and
// painting in device pixels): mouse, touch and pen strokes draw along their own paths, Shift+click
// and a long-press launch, a two-finger pinch zooms about the fingers, a panel control is hit where
// it is drawn, the help opens by key. "Save picture" is checked once per window and once per scale
// (laptop x1, tablet x2, phone x3): the PNG encoder does not depend on the window, and the
// device-pixel size it must match is checked on all three scales that way. The hint's reload check
// runs once (phone x1).
//
// The pages run with `?off=points,particles`: the training points cover the raw stroke (the path
// checks look for the stroke's own green under the path), and the animated particles make the page
// repaint nonstop, which at scale 3 (9 MP per frame through SwiftShader on 2 cores) slows every
// injected event to a frame's pace and the matrix to many minutes. Both layers are tested at scale 1
// in app.test.mjs. Run: node --test tests/e2e/
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { decodePng, pixel, colourDistance } from './lib/png.mjs';
import { WINDOWS, launchDevice, setViewport } from './lib/browser.mjs';
import { longPress, penDrag, pinch, tap, touchDrag } from './lib/input.mjs';
import { serveDir } from './lib/server.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const DIST = path.join(ROOT, 'dist');
const ARTIFACTS = path.join(ROOT, 'test-artifacts');
const SCALES = [1, 2, 3];
// The laptop at scale 3 (3840 x 2400 device pixels, 9.2 MP per frame that SwiftShader renders on the
// CPU) also switches off the full-screen heat texture and the convergence shading: with them each
// injected event waited a frame of seconds and its strokes timed out. Its input checks are the same.
const SKIP = new Set([]);
const LIGHT = new Set(['laptop@3']);
const PICTURE = new Set(['laptop@1', 'tablet@2', 'phone@3']);
const SCREENSHOTS = new Set(['laptop@1', 'laptop@2', 'tablet@2', 'phone@3']);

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

const lerp = (a, b, t) => ({ x: a.x + (b.x - a.x) * t, y: a.y + (b.y - a.y) * t });
const centre = (r) => ({ x: 0.5 * (r[0] + r[2]), y: 0.5 * (r[1] + r[3]) });

/** A page on a fresh profile at `win` and `scale`, loaded and drawing. */
async function openDevice(win, scale, light = false) {
  const profile = await fs.mkdtemp(path.join(os.tmpdir(), 'gpmds-device-'));
  const context = await launchDevice(profile, { ...win, scale });
  await context.addInitScript(() => {
    window.__pointerTypes = [];
    addEventListener('pointerdown', (e) => window.__pointerTypes.push(e.pointerType), true);
  });
  const page = context.pages()[0] ?? (await context.newPage());
  const errors = [];
  page.on('console', (msg) => {
    if (msg.type() === 'error') errors.push(msg.text());
  });
  page.on('pageerror', (err) => errors.push(String(err)));
  const cdp = await context.newCDPSession(page);
  await setViewport(cdp, win);
  const off = light ? 'points,particles,heat,convergence' : 'points,particles';
  await page.goto(`${server.url}?off=${off}`, { waitUntil: 'load' });
  await page.waitForFunction(
    () => typeof window.gpmdsStatus === 'function' && JSON.parse(window.gpmdsStatus()).frames > 2,
    null,
    { timeout: 90_000 },
  );
  const status = async () => JSON.parse(await page.evaluate(() => window.gpmdsStatus()));
  const close = async () => {
    await context.close();
    await fs.rm(profile, { recursive: true, force: true });
  };
  return { page, cdp, status, errors, close };
}

/** A CSS-pixel screenshot of the box around `points` (grown by `pad`), with a reader in page coordinates. */
async function shot(page, points, pad = 8) {
  const xs = points.map((p) => p.x), ys = points.map((p) => p.y);
  const clip = {
    x: Math.max(0, Math.floor(Math.min(...xs) - pad)),
    y: Math.max(0, Math.floor(Math.min(...ys) - pad)),
  };
  clip.width = Math.ceil(Math.max(...xs) + pad) - clip.x;
  clip.height = Math.ceil(Math.max(...ys) + pad) - clip.y;
  const img = decodePng(await page.screenshot({ clip, scale: 'css' }));
  const at = (x, y) => {
    const px = Math.min(img.width - 1, Math.max(0, Math.round(x - clip.x)));
    const py = Math.min(img.height - 1, Math.max(0, Math.round(y - clip.y)));
    return pixel(img, px, py);
  };
  return { at };
}

/** The raw stroke's green: what a drawn stroke leaves on its path. */
function isMark([r, g, b]) {
  return g > 140 && g > r + 60 && g > b + 40;
}

/** How many of the `n` path points from `a` to `b` (ends excluded) have a mark within 2 CSS pixels. */
function marksAlong(img, a, b, n = 24) {
  let hits = 0;
  for (let k = 2; k <= n - 2; k++) {
    const p = lerp(a, b, k / n);
    let found = false;
    for (let dy = -2; dy <= 2 && !found; dy++) {
      for (let dx = -2; dx <= 2 && !found; dx++) found = isMark(img.at(p.x + dx, p.y + dy));
    }
    if (found) hits++;
  }
  return { hits, total: n - 3 };
}

/** Draws with `gesture` from `a` to `b`; asserts one more stroke whose marks follow the path. */
async function strokeDraws(dev, a, b, gesture) {
  const s0 = await dev.status();
  const before = await shot(dev.page, [a, b]);
  await gesture(a, b);
  await dev.page.waitForFunction((n) => JSON.parse(window.gpmdsStatus()).strokes > n, s0.strokes, { timeout: 30_000 });
  await dev.page.waitForTimeout(250);
  const s1 = await dev.status();
  assert.equal(s1.strokes, s0.strokes + 1, 'one stroke per drag');
  assert.ok(s1.collected >= s0.collected + 5, `collected ${s0.collected} -> ${s1.collected}`);
  const afterImg = await shot(dev.page, [a, b]);
  const was = marksAlong(before, a, b);
  const now = marksAlong(afterImg, a, b);
  assert.ok(was.hits <= 0.3 * was.total, `the path was marked before the stroke (${was.hits}/${was.total})`);
  assert.ok(now.hits >= 0.85 * now.total, `only ${now.hits}/${now.total} points along the path show the stroke`);
}

/** Launches with `gesture` at `p`; asserts one more trajectory, no stroke, pixels changed around `p`. */
async function launches(dev, p, gesture) {
  const s0 = await dev.status();
  const box = [{ x: p.x - 8, y: p.y - 8 }, { x: p.x + 8, y: p.y + 8 }];
  const before = await shot(dev.page, box, 0);
  await gesture(p);
  await dev.page.waitForFunction((n) => JSON.parse(window.gpmdsStatus()).trajectories > n, s0.trajectories, { timeout: 30_000 });
  await dev.page.waitForTimeout(600);
  const s1 = await dev.status();
  assert.equal(s1.trajectories, s0.trajectories + 1, 'exactly one launch');
  assert.equal(s1.strokes, s0.strokes, 'a launch must not draw a stroke');
  const afterImg = await shot(dev.page, box, 0);
  let changed = 0;
  for (let dy = -6; dy <= 6; dy += 2) {
    for (let dx = -6; dx <= 6; dx += 2) {
      if (colourDistance(before.at(p.x + dx, p.y + dy), afterImg.at(p.x + dx, p.y + dy)) > 40) changed++;
    }
  }
  assert.ok(changed >= 5, `only ${changed}/49 pixels changed around the launch point`);
}

/** Fraction of pixels of the widget rectangle `r` that differ between two shots. */
function changedIn(a, b, r) {
  let changed = 0, total = 0;
  for (let y = r[1] + 2; y < r[3] - 2; y += 2) {
    for (let x = r[0] + 2; x < r[2] - 2; x += 2) {
      total++;
      if (colourDistance(a.at(x, y), b.at(x, y)) > 25) changed++;
    }
  }
  return changed / Math.max(1, total);
}

/** Presses the control recorded as `name` where the app drew it (mouse or finger) and waits a frame. */
async function press(dev, name, touch) {
  const r = (await dev.status()).widgets[name];
  assert.ok(r, `no control named ${name}`);
  const p = centre(r);
  if (touch) await tap(dev.cdp, p);
  else await dev.page.mouse.click(p.x, p.y);
  await dev.page.waitForTimeout(300);
  return r;
}

/** Fails with the status when `pred(status)` does not come true within a few seconds. */
async function until(dev, pred, what) {
  const deadline = Date.now() + 15_000;
  let s = await dev.status();
  while (!pred(s) && Date.now() < deadline) {
    await dev.page.waitForTimeout(100);
    s = await dev.status();
  }
  assert.ok(pred(s), `${what}: ${JSON.stringify({ mode: s.mode, drawer: s.drawer_open, help: s.help_open })}`);
  return s;
}

for (const [name, win] of Object.entries(WINDOWS)) {
  for (const scale of SCALES) {
    const combo = `${name}@${scale}`;
    if (SKIP.has(combo)) continue;
    test(`${name} ${win.width}x${win.height} at device scale ${scale}`, async (t) => {
      const dev = await openDevice(win, scale, LIGHT.has(combo));
      try {
        const s = await dev.status();
        const [cx0, cy0, cx1, cy1] = s.canvas;
        const [cw, ch] = [cx1 - cx0, cy1 - cy0];
        const phone = name === 'phone';
        const touchUi = name !== 'laptop';
        // Strokes in three bands, left of the legends (top right), above the hint (bottom centre).
        const x0 = phone ? win.width / 4 : cx0 + 0.1 * cw;
        const x1 = phone ? cx0 + 0.72 * cw : cx0 + 0.5 * cw;
        const band = (f) => [{ x: x0, y: cy0 + f * ch }, { x: x1, y: cy0 + (f + 0.05) * ch }];

        await t.test('the page runs at the device scale and the canvas fills the window', async () => {
          const m = await dev.page.evaluate(() => {
            const c = document.getElementById('gpmds_canvas');
            return { dpr: devicePixelRatio, w: innerWidth, h: innerHeight, cw: c.width, ch: c.height };
          });
          assert.deepEqual(m, {
            dpr: scale, w: win.width, h: win.height, cw: win.width * scale, ch: win.height * scale,
          });
          assert.equal(s.pixels_per_point, scale);
          assert.equal(s.narrow, phone, 'narrow layout exactly on the phone');
          if (phone) {
            assert.deepEqual([cx0, cx1, cy1], [0, win.width, win.height], 'the canvas takes the phone screen');
            assert.ok(cy0 < 60, `toolbar ${cy0} points tall`);
            assert.equal(s.drawer_open, false, 'the drawer starts closed');
          } else {
            assert.ok(cx0 > 250 && cx1 === win.width, `canvas ${s.canvas} beside the side panel`);
          }
          assert.equal(s.hint, true, 'a fresh visit shows the first-visit hint');
          assert.equal(s.last_error, null);
        });

        await t.test('a mouse drag draws along its own path', async () => {
          const [a, b] = band(0.44);
          await strokeDraws(dev, a, b, async (p, q) => {
            await dev.page.mouse.move(p.x, p.y);
            await dev.page.mouse.down();
            await dev.page.mouse.move(q.x, q.y, { steps: 10 });
            await dev.page.mouse.up();
          });
          assert.equal((await dev.status()).hint, false, 'the hint goes after the first stroke');
        });

        await t.test('a one-finger touch drag draws', async () => {
          const [a, b] = band(0.58);
          await strokeDraws(dev, a, b, (p, q) => touchDrag(dev.cdp, p, q, 8));
        });

        await t.test('a pen drag draws (pointerType "pen")', async () => {
          const [a, b] = band(0.72);
          await strokeDraws(dev, a, b, (p, q) => penDrag(dev.cdp, p, q, 8));
          const types = await dev.page.evaluate(() => window.__pointerTypes);
          assert.ok(types.includes('pen'), `the page saw no pen pointer: ${types}`);
        });

        await t.test('Shift+click launches a trajectory', async () => {
          await launches(dev, { x: cx0 + 0.78 * cw, y: cy0 + 0.86 * ch }, async (p) => {
            await dev.page.keyboard.down('Shift');
            await dev.page.mouse.click(p.x, p.y);
            await dev.page.keyboard.up('Shift');
          });
        });

        await t.test('a long-press launches a trajectory', async () => {
          await launches(dev, { x: cx0 + 0.55 * cw, y: cy0 + 0.86 * ch }, (p) => longPress(dev.cdp, p, 900));
        });

        await t.test('a panel control is hit where it is drawn', async () => {
          if (phone) {
            const menu = await press(dev, 'menu', true);
            await until(dev, (st) => st.drawer_open, 'the menu button opens the drawer');
            await dev.page.waitForTimeout(300);
            const open = await dev.status();
            const launch = open.widgets['drawer.mode_launch'];
            assert.ok(launch, `no Launch control in the drawer: ${Object.keys(open.widgets)}`);
            const before = await shot(dev.page, [{ x: launch[0], y: launch[1] }, { x: launch[2], y: launch[3] }], 0);
            await press(dev, 'drawer.mode_launch', true);
            await until(dev, (st) => st.mode === 'launch', 'Launch in the drawer switches the mode');
            const afterImg = await shot(dev.page, [{ x: launch[0], y: launch[1] }, { x: launch[2], y: launch[3] }], 0);
            assert.ok(changedIn(before, afterImg, launch) > 0.25, 'the tapped control does not show as selected');
            if (SCREENSHOTS.has(combo)) await dev.page.screenshot({ path: path.join(ARTIFACTS, `device-${combo}-drawer.png`) });
            const drawer = open.widgets.drawer;
            await tap(dev.cdp, { x: 0.5 * (drawer[2] + win.width), y: cy0 + 0.5 * ch });
            const closed = await until(dev, (st) => !st.drawer_open, 'a tap beside the drawer closes it');
            assert.equal(closed.mode, 'launch');
            assert.ok(menu[3] <= cy0 + 1, 'the toolbar sits above the canvas');
            await press(dev, 'mode_draw', true);
            await until(dev, (st) => st.mode === 'draw', 'Draw on the toolbar switches back');
          } else {
            const launch = (await dev.status()).widgets.mode_launch;
            const box = [{ x: launch[0], y: launch[1] }, { x: launch[2], y: launch[3] }];
            const before = await shot(dev.page, box, 0);
            await press(dev, 'mode_launch', touchUi);
            await until(dev, (st) => st.mode === 'launch', 'the Launch control switches the mode');
            await dev.page.mouse.move(cx0 + 20, cy0 + 0.95 * ch); // no hover highlight in the shot
            await dev.page.waitForTimeout(200);
            const afterImg = await shot(dev.page, box, 0);
            assert.ok(changedIn(before, afterImg, launch) > 0.25, 'the pressed control does not show as selected');
            await press(dev, 'mode_draw', touchUi);
            await until(dev, (st) => st.mode === 'draw', 'the Draw control switches back');
          }
        });

        await t.test('? and Escape open and close the help', async () => {
          await dev.page.mouse.move(cx0 + 20, cy0 + 0.95 * ch);
          await dev.page.keyboard.press('?');
          await until(dev, (st) => st.help_open, '? opens the help');
          await dev.page.keyboard.press('Escape');
          await until(dev, (st) => !st.help_open, 'Escape closes the help');
          if (name === 'laptop') {
            await dev.page.keyboard.press('F1');
            await until(dev, (st) => st.help_open, 'F1 opens the help');
            await dev.page.keyboard.press('F1');
            await until(dev, (st) => !st.help_open, 'F1 closes the help');
          }
        });

        if (SCREENSHOTS.has(combo)) {
          await dev.page.mouse.move(cx0 + 20, cy0 + 0.95 * ch);
          await dev.page.screenshot({ path: path.join(ARTIFACTS, `device-${combo}.png`) });
        }

        await t.test('a two-finger pinch zooms about the fingers', async () => {
          const s0 = await dev.status();
          const mid = { x: cx0 + 0.5 * cw, y: cy0 + 0.3 * ch };
          const world = (st, p) => {
            const [wx, wy, k] = st.view;
            const c = centre(st.canvas);
            return [wx + (p.x - c.x) / k, wy - (p.y - c.y) / k];
          };
          await pinch(dev.cdp, mid, 50, 100, 10);
          await dev.page.waitForTimeout(400);
          const s1 = await dev.status();
          const ratio = s1.view[2] / s0.view[2];
          assert.ok(Math.abs(ratio - 2) < 0.25, `fingers twice as far apart zoomed by ${ratio.toFixed(3)}`);
          const [u0, v0] = world(s0, mid), [u1, v1] = world(s1, mid);
          const moved = Math.hypot(u1 - u0, v1 - v0) * s1.view[2];
          assert.ok(moved < 6, `the point between the fingers moved by ${moved.toFixed(1)} points`);
          assert.equal(s1.strokes, s0.strokes, 'a pinch must not draw');
        });

        if (PICTURE.has(combo)) {
          await t.test('Save picture downloads the canvas as a PNG at device resolution', async () => {
            const s0 = await dev.status();
            const download = dev.page.waitForEvent('download', { timeout: 60_000 });
            await press(dev, 'save_picture', touchUi);
            const file = await download;
            assert.match(file.suggestedFilename(), /\.png$/);
            const target = path.join(ARTIFACTS, `picture-${combo}.png`);
            await file.saveAs(target);
            const img = decodePng(await fs.readFile(target));
            const [px0, py0, px1, py1] = s0.canvas_px;
            assert.deepEqual([img.width, img.height], [px1 - px0, py1 - py0], 'PNG size = canvas size in device pixels');
            if (phone) assert.equal(img.width, win.width * scale, 'the phone picture is the full screen width');
            const counts = new Map();
            let n = 0;
            for (let y = 0; y < img.height; y += 4) {
              for (let x = 0; x < img.width; x += 4) {
                const [r, g, b] = pixel(img, x, y);
                const key = (r >> 3) * 1024 + (g >> 3) * 32 + (b >> 3);
                counts.set(key, (counts.get(key) ?? 0) + 1);
                n++;
              }
            }
            const top = Math.max(...counts.values());
            assert.ok(counts.size > 40, `only ${counts.size} colours: blank picture`);
            assert.ok(top < 0.97 * n, 'the picture is one colour');
            const s1 = await until(dev, (st) => st.pictures === s0.pictures + 1, 'the app counts the saved picture');
            assert.equal(s1.last_error, null, `last_error: ${s1.last_error}`);
          });
        }

        if (combo === 'phone@1') {
          await t.test('the hint stays away after a reload', async () => {
            await dev.page.waitForTimeout(1500); // the app saves at most once a second
            await dev.page.reload({ waitUntil: 'load' });
            await dev.page.waitForFunction(
              () => typeof window.gpmdsStatus === 'function' && JSON.parse(window.gpmdsStatus()).frames > 2,
              null,
              { timeout: 90_000 },
            );
            assert.equal((await dev.status()).hint, false, 'the hint came back after a reload');
          });
        }

        await t.test('no console errors or page errors', () => {
          assert.deepEqual(dev.errors, []);
        });
      } finally {
        await dev.close();
      }
    });
  }
}
