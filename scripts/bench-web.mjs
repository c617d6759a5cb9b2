// Runs one of the app's scripted benchmarks (`?bench=draw` by default) in headless chromium against
// dist/ (build it first: `trunk build --release`) and prints each run's report as JSON.
// Usage: node scripts/bench-web.mjs [runs] [query]   e.g. `3 off=heat,particles` (display layers off);
// GPMDS_BENCH=slider runs the length-scale slider bench instead; CHROMIUM_PATH overrides /usr/bin/chromium.
import fs from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { runBench } from '../tests/e2e/lib/bench.mjs';
import { launchHeadless } from '../tests/e2e/lib/browser.mjs';
import { serveDir } from '../tests/e2e/lib/server.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const runs = Number(process.argv[2] ?? 1);
const query = process.argv[3] ? `&${process.argv[3]}` : '';
const server = await serveDir(path.join(ROOT, 'dist'));
const profile = await fs.mkdtemp(path.join(os.tmpdir(), 'gpmds-bench-'));
const context = await launchHeadless(profile);
try {
  for (let r = 0; r < runs; r++) {
    const page = await context.newPage();
    page.on('pageerror', (err) => console.error(`page error: ${err}`));
    const s = await runBench(page, server.url, { kind: process.env.GPMDS_BENCH ?? 'draw', query });
    console.log(JSON.stringify({ run: r + 1, load: os.loadavg()[0].toFixed(2), ...s.bench }));
    await page.close();
  }
} finally {
  await context.close();
  await server.close();
  await fs.rm(profile, { recursive: true, force: true });
}
