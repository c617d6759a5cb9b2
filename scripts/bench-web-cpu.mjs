// Where the machine's CPU goes during `?bench=draw` (Linux only; build dist/ first).
//
// Runs the benchmark once in headless chromium and, over its measured stroke only, reports:
//   1. CPU time per drawn frame of each chromium process type (from /proc/<pid>/stat), e.g. how much
//      the GPU process (SwiftShader rasterising WebGL on the CPU) takes next to the page's renderer;
//   2. the hypervisor's steal time over the stroke (/proc/stat);
//   3. with `perf` available (root), the page's main thread from scheduler events: for each busy
//      period (runs of the thread separated by sleeps > 3 ms, about one per frame) its wall time,
//      its time on a CPU and its time runnable but waiting for one.
// Usage: node scripts/bench-web-cpu.mjs [query]   e.g. `off=heat,particles`
import { spawn, execFileSync } from 'node:child_process';
import fs from 'node:fs';
import fsp from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { launchHeadless } from '../tests/e2e/lib/browser.mjs';
import { serveDir } from '../tests/e2e/lib/server.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const query = process.argv[2] ? `&${process.argv[2]}` : '';
const TICK_MS = 1000 / 100; // USER_HZ

/** Chromium processes: pid -> process type (`--type=`, 'browser' without one). */
function chromiumProcesses() {
  const out = new Map();
  for (const pid of fs.readdirSync('/proc').filter((d) => /^\d+$/.test(d))) {
    try {
      const cmd = fs.readFileSync(`/proc/${pid}/cmdline`, 'utf8');
      if (!cmd.split('\0')[0].includes('chrom')) continue;
      out.set(pid, (cmd.match(/--type=([a-z-]+)/) ?? [null, 'browser'])[1]);
    } catch {
      // The process ended meanwhile.
    }
  }
  return out;
}

/** CPU ms (user + system) so far per process type. */
function cpuByType() {
  const out = new Map();
  for (const [pid, type] of chromiumProcesses()) {
    try {
      const f = fs.readFileSync(`/proc/${pid}/stat`, 'utf8').split(') ')[1].split(' ');
      out.set(type, (out.get(type) ?? 0) + (Number(f[11]) + Number(f[12])) * TICK_MS);
    } catch {
      // The process ended meanwhile.
    }
  }
  return out;
}

/** Time (ms, all CPUs) the hypervisor ran something else while this machine's CPUs wanted to run. */
function stealMs() {
  const f = fs.readFileSync('/proc/stat', 'utf8').split('\n')[0].trim().split(/\s+/);
  return Number(f[8] ?? 0) * TICK_MS;
}

function hasPerf() {
  try {
    execFileSync('perf', ['--version'], { stdio: 'ignore' });
    return process.getuid?.() === 0;
  } catch {
    return false;
  }
}

const quantile = (values, q) => {
  const v = [...values].sort((a, b) => a - b);
  return v[Math.min(v.length - 1, Math.max(0, Math.ceil(q * v.length) - 1))];
};

/** Busy periods of thread `tid` from `perf sched timehist` lines. */
function busyPeriods(lines, tid) {
  const periods = [];
  let cur = null;
  for (const line of lines) {
    if (!line.includes(`[${tid}]`)) continue;
    const m = line.trim().match(/^(\d+\.\d+)\s+\[\d+\]\s+\S+\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)/);
    if (!m) continue;
    const [end, wait, delay, run] = [Number(m[1]) * 1000, Number(m[2]), Number(m[3]), Number(m[4])];
    if (cur && wait > 3) {
      periods.push(cur);
      cur = null;
    }
    if (!cur) cur = { start: end - run, cpu: 0, waiting: 0, end };
    else cur.waiting += delay;
    cur.cpu += run;
    cur.end = end;
  }
  if (cur) periods.push(cur);
  return periods.map((p) => ({ wall: p.end - p.start, cpu: p.cpu, waiting: p.waiting })).filter((p) => p.wall > 1.5);
}

const server = await serveDir(path.join(ROOT, 'dist'));
const profile = await fsp.mkdtemp(path.join(os.tmpdir(), 'gpmds-bench-cpu-'));
const context = await launchHeadless(profile);
const traceFile = path.join(profile, 'sched.data');
try {
  const page = await context.newPage();
  await page.goto(`${server.url}?bench=draw${query}`, { waitUntil: 'load' });
  const phase = async (p) =>
    page.waitForFunction(
      (want) => typeof window.gpmdsStatus === 'function' && JSON.parse(window.gpmdsStatus()).bench?.phase === want,
      p,
      { timeout: 300_000, polling: 20 },
    );
  await phase('draw');
  const perf = hasPerf()
    ? spawn('perf', ['sched', 'record', '-o', traceFile, '--', 'sleep', '3600'], { stdio: 'ignore' })
    : null;
  const before = cpuByType();
  const steal0 = stealMs();
  const t0 = Date.now();
  await phase('done');
  const wall = Date.now() - t0;
  const after = cpuByType();
  const steal = stealMs() - steal0;
  if (perf) {
    perf.kill('SIGINT');
    await new Promise((r) => perf.on('exit', r));
  }
  const s = JSON.parse(await page.evaluate(() => window.gpmdsStatus()));
  const frames = s.bench.frames;
  console.log(`in-app report: ${frames} frames, frame CPU p50 ${s.bench.p50} ms, p95 ${s.bench.p95} ms`);
  console.log(`measured stroke: ${(wall / 1000).toFixed(1)} s wall, ${(wall / frames).toFixed(1)} ms between frames`);
  console.log(`  steal (CPU time taken by the hypervisor): ${steal.toFixed(0)} ms over the stroke`);
  for (const [type, ms] of after) {
    const per = (ms - (before.get(type) ?? 0)) / frames;
    if (per >= 0.05) console.log(`  ${type.padEnd(12)} ${per.toFixed(1)} ms CPU per frame`);
  }
  if (perf) {
    const lines = execFileSync('perf', ['sched', 'timehist', '-i', traceFile], { maxBuffer: 1 << 30 })
      .toString()
      .split('\n');
    // The page's renderer is the one whose main thread ran longest.
    const renderers = [...chromiumProcesses()].filter(([, t]) => t === 'renderer').map(([pid]) => pid);
    const best = renderers
      .map((pid) => ({ pid, periods: busyPeriods(lines, pid) }))
      .sort((a, b) => b.periods.reduce((x, p) => x + p.cpu, 0) - a.periods.reduce((x, p) => x + p.cpu, 0))[0];
    const p = best?.periods ?? [];
    if (p.length) {
      const f = (k, q) => quantile(p.map((x) => x[k]), q).toFixed(2);
      console.log(`renderer main thread: ${p.length} busy periods > 1.5 ms`);
      for (const k of ['wall', 'cpu', 'waiting']) console.log(`  ${k.padEnd(8)} p50 ${f(k, 0.5)} ms, p95 ${f(k, 0.95)} ms`);
    }
  } else {
    console.log('(perf not available or not root: no scheduler breakdown)');
  }
} finally {
  await context.close();
  await server.close();
  await fsp.rm(profile, { recursive: true, force: true });
}
