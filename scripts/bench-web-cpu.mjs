// Where the machine's CPU goes during `?bench=draw` (Linux only; build dist/ first).
//
// Runs the benchmark once in headless chromium and, over its measured stroke only, reports:
//   1. CPU time per drawn frame of each chromium process type (from /proc/<pid>/stat), e.g. how much
//      the GPU process (SwiftShader rasterising WebGL on the CPU) takes next to the page's renderer;
//   2. the hypervisor's steal time over the stroke (/proc/stat);
//   3. with `perf` available (root), from scheduler events on all CPUs: how often and for how long
//      the page's main thread was preempted (runnable, but switched out for another thread), and
//      which threads ran while it waited. Frame CPU time in the app is wall time, so this is the
//      part of it that is not the app's work;
//   4. then, per measured frame (the report's `timeline`, mapped from the page's clock to the kernel's
//      monotonic clock that perf records with), the main thread's time on a CPU and its time
//      preempted inside the frame's window.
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

/** Label ("process type:thread name") of every chromium thread, by tid. */
function chromiumThreads() {
  const out = new Map();
  for (const [pid, type] of chromiumProcesses()) {
    try {
      for (const tid of fs.readdirSync(`/proc/${pid}/task`)) {
        out.set(tid, `${type}:${fs.readFileSync(`/proc/${pid}/task/${tid}/comm`, 'utf8').trim()}`);
      }
    } catch {
      // The process ended meanwhile.
    }
  }
  return out;
}

/** `sched_switch` events from `perf script` lines: {cpu, t (ms), prev, state, next, nextComm}. */
function switches(lines) {
  const re = /\[(\d+)\]\s+([\d.]+):\s+sched:sched_switch:.*prev_pid=(\d+) .*prev_state=(\S+) ==> next_comm=(.*?) next_pid=(\d+)/;
  const out = [];
  for (const line of lines) {
    const m = line.match(re);
    if (m) out.push({ cpu: m[1], t: Number(m[2]) * 1000, prev: m[3], state: m[4], nextComm: m[5], next: m[6] });
  }
  return out;
}

/**
 * Thread `tid`'s time line from the switches: the intervals [from, to] (ms) it was on a CPU, and those
 * it was preempted (switched out in state R, until switched in again). One pass.
 */
function threadIntervals(events, tid) {
  const onCpu = [];
  const preempted = [];
  let since = null; // switched in at
  let out = null; // switched out runnable at
  for (const e of events) {
    if (e.prev === tid) {
      if (since !== null) onCpu.push([since, e.t]);
      since = null;
      out = e.state.startsWith('R') ? e.t : null;
    }
    if (e.next === tid) {
      if (out !== null) preempted.push([out, e.t]);
      out = null;
      since = e.t;
    }
  }
  return { onCpu, preempted };
}

/** Total overlap (ms) of the disjoint, ordered `intervals` with [a, b]. O(log n + overlapping). */
function overlap(intervals, a, b) {
  let lo = 0;
  for (let hi = intervals.length; lo < hi; ) {
    const mid = (lo + hi) >> 1;
    if (intervals[mid][1] <= a) lo = mid + 1;
    else hi = mid;
  }
  let sum = 0;
  for (let j = lo; j < intervals.length && intervals[j][0] < b; j++) {
    sum += Math.max(0, Math.min(b, intervals[j][1]) - Math.max(a, intervals[j][0]));
  }
  return sum;
}

/**
 * Offset (ms) from the page's `performance.now()` to the kernel's monotonic clock (node's
 * `process.hrtime`), through the wall clock: both this process and the page know where their clock's
 * zero lies in Unix time (`performance.timeOrigin`).
 */
async function clockOffset(page) {
  const pageOrigin = await page.evaluate(() => performance.timeOrigin);
  const t = Number(process.hrtime.bigint()) / 1e6;
  const unix = performance.timeOrigin + performance.now();
  return pageOrigin - (unix - t);
}

/**
 * The time each thread ran, on any CPU, while a thread was preempted for more than 0.5 ms
 * (`intervals`: its preempted intervals; "idle" is a CPU with nothing to run), most first.
 */
function whoRanDuring(events, intervals, label) {
  const long = intervals.filter(([a, b]) => b - a > 0.5);
  const running = new Map(); // cpu -> {name, since}
  const who = new Map();
  // Credits a run on one CPU from a to b to `name`, for its overlap with the long intervals.
  const credit = (name, a, b) => {
    const ms = overlap(long, a, b);
    if (ms > 0) who.set(name, (who.get(name) ?? 0) + ms);
  };
  for (const e of events) {
    const r = running.get(e.cpu);
    if (r) credit(r.name, r.since, e.t);
    running.set(e.cpu, { name: e.next === '0' ? 'idle' : label(e.next, e.nextComm), since: e.t });
  }
  return [...who].sort((a, b) => b[1] - a[1]);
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
    ? spawn('perf', ['sched', 'record', '-k', 'CLOCK_MONOTONIC', '-o', traceFile, '--', 'sleep', '3600'], {
        stdio: 'ignore',
      })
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
    const names = chromiumThreads();
    const lines = execFileSync('perf', ['script', '-i', traceFile], {
      maxBuffer: 1 << 30,
      stdio: ['ignore', 'pipe', 'ignore'],
    })
      .toString()
      .split('\n');
    const events = switches(lines);
    // The page's main thread: the renderer main thread (tid = pid) that was switched in most often.
    const renderers = [...chromiumProcesses()].filter(([, t]) => t === 'renderer').map(([pid]) => pid);
    const switchIns = new Map(renderers.map((pid) => [pid, 0]));
    for (const e of events) if (switchIns.has(e.next)) switchIns.set(e.next, switchIns.get(e.next) + 1);
    const main = [...switchIns].sort((a, b) => b[1] - a[1])[0]?.[0];
    if (main) {
      const label = (tid, comm) => names.get(tid) ?? `other:${comm}`;
      const { onCpu, preempted: intervals } = threadIntervals(events, main);
      const who = whoRanDuring(events, intervals, label);
      const lengths = intervals.map(([a, b]) => b - a);
      const total = lengths.reduce((x, y) => x + y, 0);
      console.log(
        `renderer main thread preempted ${intervals.length} times: ${total.toFixed(0)} ms in all, ` +
          `${(total / frames).toFixed(2)} ms per frame; single preemption p95 ${quantile(lengths, 0.95).toFixed(2)} ms, ` +
          `max ${Math.max(0, ...lengths).toFixed(1)} ms`,
      );
      console.log('  while it waited more than 0.5 ms, these ran (ms, both CPUs):');
      for (const [name, ms] of who.slice(0, 8)) console.log(`    ${ms.toFixed(1).padStart(8)}  ${name}`);
      const clock = await clockOffset(page);
      const perFrame = s.bench.timeline.map(([start, ms]) => {
        const [a, b] = [start + clock, start + clock + ms];
        return { wall: ms, cpu: overlap(onCpu, a, b), preempted: overlap(intervals, a, b) };
      });
      const f = (k, q) => quantile(perFrame.map((x) => x[k]), q).toFixed(2);
      console.log(
        'per measured frame (its window starts with the update, as long as the frame CPU time the app reported):',
      );
      for (const k of ['wall', 'cpu', 'preempted']) {
        console.log(`  ${k.padEnd(9)} p50 ${f(k, 0.5)} ms, p95 ${f(k, 0.95)} ms, max ${f(k, 1)} ms`);
      }
    }
  } else {
    console.log('(perf not available or not root: no scheduler breakdown)');
  }
} finally {
  await context.close();
  await server.close();
  await fsp.rm(profile, { recursive: true, force: true });
}
