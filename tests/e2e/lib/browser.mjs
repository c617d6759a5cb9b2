// Headless chromium as every browser check here starts it: Debian's chromium, a fresh profile,
// SwiftShader WebGL (no GPU on the machine), a 1280x800 viewport at scale 1 — or, for the device
// matrix, a real device scale and window size (see `launchDevice`).
import { chromium } from 'playwright-core';

/** Viewport of every run (the bench's figures are for this size). */
export const VIEWPORT = { width: 1280, height: 800 };

/** The windows of the device matrix (CSS pixels): a laptop, a tablet and a phone. */
export const WINDOWS = {
  laptop: { width: 1280, height: 800 },
  tablet: { width: 1024, height: 768 },
  phone: { width: 412, height: 860 },
};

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

/**
 * A persistent headless context on `profile` whose window is `width` x `height` CSS pixels at a real
 * device scale `scale` (devicePixelRatio), with touch input enabled.
 *
 * The recipe, and its trap: a device scale other than 1 must come from Chromium itself,
 * `--force-device-scale-factor=N` with `--window-size=W,H`, and the context must be created with
 * `viewport: null` (no viewport emulation). Never use Playwright's `deviceScaleFactor` (CDP device
 * metrics emulation): headless Chromium then reports `devicePixelRatio` N while a ResizeObserver's
 * `device-pixel-content-box` stays at CSS size, so eframe sizes the canvas at 1x but lays egui out at
 * Nx and nothing draws. That is an artefact of the emulation, not what any user sees.
 *
 * Headless Chromium keeps a window at least 500 CSS pixels wide and takes its frame off the window
 * height, so `setViewport` then sets the page's exact size (a phone's 412 x 860) through CDP
 * `Emulation.setDeviceMetricsOverride` with `deviceScaleFactor: 0`, which means "do not override the
 * scale": the size changes, the real device scale stays (the canvas then has W*N x H*N pixels, which
 * the device tests check).
 *
 * Touch: `hasTouch: true` here, then CDP `Input.dispatchTouchEvent` through a CDP session (see
 * lib/input.mjs). Pen: CDP `Input.dispatchMouseEvent` with `pointerType: 'pen'` (eframe's web backend
 * takes pointerdown/pointerup and mousemove, which a pen produces too; touch comes as touch events).
 */
export function launchDevice(profile, { width, height, scale }) {
  return chromium.launchPersistentContext(profile, {
    ...LAUNCH,
    args: [...LAUNCH.args, `--force-device-scale-factor=${scale}`, `--window-size=${width},${height}`],
    viewport: null,
    hasTouch: true,
  });
}

/** Sets the page's size to `width` x `height` CSS pixels without touching the device scale (see above). */
export function setViewport(cdp, { width, height }) {
  return cdp.send('Emulation.setDeviceMetricsOverride', { width, height, deviceScaleFactor: 0, mobile: false });
}
