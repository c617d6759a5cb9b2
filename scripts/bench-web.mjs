// Runs one of the app's scripted benchmarks (`?bench=draw` by default) in headless chromium against
// dist/ (build it first: `trunk build --release`) and prints each run's report as JSON.
// Usage: node scripts/bench-web.mjs [runs] [query] [--scale=N]   e.g. `3 off=heat,particles` (display
// layers off); `--scale=2` runs at device scale 2 (a 1280x800 window started with
// --force-device-scale-factor, see tests/e2e/lib/browser.mjs: four times the pixels), `--scale=1` the
// same recipe at scale 1 (the baseline for it). Without --scale: the 1280x800 viewport of the e2e tests.
// GPMDS_BENCH=slider (or rejudge, history, feed, seds) runs that bench instead of draw; CHROMIUM_PATH overrides /usr/bin/chromium.
import fs from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { runBench } from '../tests/e2e/lib/bench.mjs';
import { VIEWPORT, launchDevice, launchHeadless, setViewport } from '../tests/e2e/lib/browser.mjs';
import { serveDir } from '../tests/e2e/lib/server.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const flags = process.argv.slice(2).filter((a) => a.startsWith('--'));
const args = process.argv.slice(2).filter((a) => !a.startsWith('--'));
const runs = Number(args[0] ?? 1);
const query = args[1] ? `&${args[1]}` : '';
const scaleFlag = flags.find((f) => f.startsWith('--scale='));
const scale = scaleFlag ? Number(scaleFlag.slice('--scale='.length)) : null;
const server = await serveDir(path.join(ROOT, 'dist'));
const profile = await fs.mkdtemp(path.join(os.tmpdir(), 'gpmds-bench-'));
const context = scale ? await launchDevice(profile, { ...VIEWPORT, scale }) : await launchHeadless(profile);
try {
  for (let r = 0; r < runs; r++) {
    const page = await context.newPage();
    page.on('pageerror', (err) => console.error(`page error: ${err}`));
    if (scale) await setViewport(await context.newCDPSession(page), VIEWPORT);
    const s = await runBench(page, server.url, { kind: process.env.GPMDS_BENCH ?? 'draw', query });
    const { timeline: _timeline, ...report } = s.bench;
    const dpr = await page.evaluate(() => devicePixelRatio);
    console.log(JSON.stringify({ run: r + 1, scale: dpr, load: os.loadavg()[0].toFixed(2), ...report }));
    await page.close();
  }
} finally {
  await context.close();
  await server.close();
  await fs.rm(profile, { recursive: true, force: true });
}
