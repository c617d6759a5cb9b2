// Headless chromium as every browser check here starts it: Debian's chromium, a fresh profile,
// SwiftShader WebGL (no GPU on the machine), a 1280x800 viewport at scale 1.
import { chromium } from 'playwright-core';

/** Viewport of every run (the bench's figures are for this size). */
export const VIEWPORT = { width: 1280, height: 800 };

/** Browser options: the executable (CHROMIUM_PATH overrides Debian's) and its flags. */
export const LAUNCH = {
  executablePath: process.env.CHROMIUM_PATH ?? '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--enable-unsafe-swiftshader', '--disable-dev-shm-usage'],
};

/** Launches a persistent headless context on the fresh profile directory `profile`. */
export function launchHeadless(profile) {
  return chromium.launchPersistentContext(profile, { ...LAUNCH, viewport: VIEWPORT, deviceScaleFactor: 1 });
}

/** Launches a headless browser without a profile (contexts made with `newContext`). */
export function launchBrowser() {
  return chromium.launch(LAUNCH);
}
