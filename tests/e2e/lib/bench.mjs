// Runs one of the app's scripted benchmarks (`?bench=draw`, `slider`, `history`, ...) in a page and returns the
// final status.
// Shared by the e2e test and scripts/bench-web.mjs.

/**
 * Opens `${url}?bench=${kind}${query}` in `page` (query: '' or '&key=value...'), waits until the
 * report says done and returns the parsed `window.gpmdsStatus()`.
 */
export async function runBench(page, url, { kind = 'draw', query = '', timeout = 300_000 } = {}) {
  await page.goto(`${url}?bench=${kind}${query}`, { waitUntil: 'load' });
  await page.waitForFunction(
    () => {
      if (typeof window.gpmdsStatus !== 'function') return false;
      const s = JSON.parse(window.gpmdsStatus());
      return s.bench && s.bench.done;
    },
    null,
    { timeout, polling: 500 },
  );
  return JSON.parse(await page.evaluate(() => window.gpmdsStatus()));
}
