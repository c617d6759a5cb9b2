import { launchHeadless } from './tests/e2e/lib/browser.mjs';
import { serveDir } from './tests/e2e/lib/server.mjs';
import fs from 'node:fs';
const srv = await serveDir('dist');
const ctx = await launchHeadless(fs.mkdtempSync('/tmp/prof-'));
const page = await ctx.newPage();
const errors = [];
page.on('console', m => { if (m.type() === 'error') errors.push(m.text()); });
for (const q of process.argv.slice(2)) {
  await page.goto(`${srv.url}?${q}`, { waitUntil: "load" });
  await page.waitForFunction(() => typeof window.gpmdsStatus === "function" && JSON.parse(window.gpmdsStatus()).frames > 5, null, { timeout: 90000 });
  await page.waitForTimeout(2500);
  const s = JSON.parse(await page.evaluate(() => window.gpmdsStatus()));
  console.log(q, 'M', s.m, 'selected', s.selected, 'collected', s.collected);
  await page.screenshot({ path: `/tmp/shots/${q.replace(/[^a-z0-9]/gi, '_')}.png` });
}
console.log('errors', errors.length, errors.slice(0, 3));
await ctx.close(); await srv.close();
