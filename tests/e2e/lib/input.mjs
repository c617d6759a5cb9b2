// Touch, pen and mouse gestures through the Chrome DevTools Protocol (a CDP session on the page), as
// a finger or a pen would produce them: eframe reads touch events for touch, and pointerdown/pointerup
// plus mousemove for a mouse or a pen. Coordinates are CSS pixels.

const lerp = (a, b, t) => ({ x: a.x + (b.x - a.x) * t, y: a.y + (b.y - a.y) * t });
const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

/** One finger from `a` to `b` in `steps` moves. */
export async function touchDrag(cdp, a, b, steps = 20) {
  await cdp.send('Input.dispatchTouchEvent', { type: 'touchStart', touchPoints: [{ x: a.x, y: a.y, id: 1 }] });
  for (let k = 1; k <= steps; k++) {
    const p = lerp(a, b, k / steps);
    await cdp.send('Input.dispatchTouchEvent', { type: 'touchMove', touchPoints: [{ x: p.x, y: p.y, id: 1 }] });
    await sleep(8);
  }
  await cdp.send('Input.dispatchTouchEvent', { type: 'touchEnd', touchPoints: [] });
}

/** A tap: one finger down and up at `p`. */
export async function tap(cdp, p) {
  await cdp.send('Input.dispatchTouchEvent', { type: 'touchStart', touchPoints: [{ x: p.x, y: p.y, id: 1 }] });
  await sleep(60);
  await cdp.send('Input.dispatchTouchEvent', { type: 'touchEnd', touchPoints: [] });
}

/** One finger held still at `p` for `ms`, then lifted. */
export async function longPress(cdp, p, ms = 900) {
  await cdp.send('Input.dispatchTouchEvent', { type: 'touchStart', touchPoints: [{ x: p.x, y: p.y, id: 1 }] });
  await sleep(ms);
  await cdp.send('Input.dispatchTouchEvent', { type: 'touchEnd', touchPoints: [] });
}

/** Two fingers on a horizontal line through `centre`, `d0` apart from it each, spreading to `d1`. */
export async function pinch(cdp, centre, d0, d1, steps = 12) {
  const points = (d) => [
    { x: centre.x - d, y: centre.y, id: 1 },
    { x: centre.x + d, y: centre.y, id: 2 },
  ];
  await cdp.send('Input.dispatchTouchEvent', { type: 'touchStart', touchPoints: points(d0).slice(0, 1) });
  await sleep(30);
  await cdp.send('Input.dispatchTouchEvent', { type: 'touchStart', touchPoints: points(d0) });
  await sleep(30);
  for (let k = 1; k <= steps; k++) {
    await cdp.send('Input.dispatchTouchEvent', { type: 'touchMove', touchPoints: points(d0 + ((d1 - d0) * k) / steps) });
    await sleep(16);
  }
  await cdp.send('Input.dispatchTouchEvent', { type: 'touchEnd', touchPoints: [] });
}

/** A pen stroke from `a` to `b` in `steps` moves (pointer events with pointerType "pen"). */
export async function penDrag(cdp, a, b, steps = 20) {
  const pen = { pointerType: 'pen', force: 0.5 };
  await cdp.send('Input.dispatchMouseEvent', { type: 'mouseMoved', x: a.x, y: a.y, ...pen });
  await cdp.send('Input.dispatchMouseEvent', {
    type: 'mousePressed', x: a.x, y: a.y, button: 'left', buttons: 1, clickCount: 1, ...pen,
  });
  for (let k = 1; k <= steps; k++) {
    const p = lerp(a, b, k / steps);
    await cdp.send('Input.dispatchMouseEvent', { type: 'mouseMoved', x: p.x, y: p.y, button: 'left', buttons: 1, ...pen });
    await sleep(8);
  }
  await cdp.send('Input.dispatchMouseEvent', {
    type: 'mouseReleased', x: b.x, y: b.y, button: 'left', buttons: 0, clickCount: 1, ...pen,
  });
}
