// Turning ahead of the frames: behind a link that holds every frame back for
// more than a second (roomcast-link, 700 ms each way), a tap of a turn key
// turns the picture on the page long before the frame of the turn can come
// back, the way the key turns (the picture moves right for a left turn);
// with the switch off the picture stays as it came, and the switch is
// remembered.

import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import {
  launchBrowser, copyLevels, pageState, sleep, startLink, startServer, waitFor,
} from './harness.mjs';

const DELAY_MS = 700;
const VIEWPORT = { width: 640, height: 360 };
// How long the turn key is held: 90°/s makes it about 10°; the page's
// estimate then stays there until the frame of the turn comes back.
const HOLD_MS = 100;
// What floats over the view and does not turn with it: left out of the pictures.
const HIDE_OVERLAYS = '#overlay, #hint, #name-prompt, #labels { visibility: hidden !important; }';

const site = {};
before(async () => {
  site.levels = copyLevels({ still: true });
  site.server = await startServer([], { levels: site.levels.dir });
  site.link = await startLink(new URL(site.server.base).host, { delayMs: DELAY_MS });
  site.browser = await launchBrowser();
});
after(async () => {
  await site.browser?.close();
  await site.link?.stop();
  await site.server?.stop();
  site.levels?.remove();
});

// The view as shown on the page (a screenshot: the warp's canvas included),
// as luma on a grid of 160x90.
async function shownPicture(page) {
  const box = await page.locator('#view').boundingBox();
  const png = await page.screenshot({ clip: box });
  return page.evaluate(async (b64) => {
    const blob = await (await fetch(`data:image/png;base64,${b64}`)).blob();
    const bitmap = await createImageBitmap(blob, { resizeWidth: 160, resizeHeight: 90, resizeQuality: 'medium' });
    const c = new OffscreenCanvas(160, 90);
    const ctx = c.getContext('2d');
    ctx.drawImage(bitmap, 0, 0);
    const { data } = ctx.getImageData(0, 0, 160, 90);
    const luma = [];
    for (let i = 0; i < data.length; i += 4) luma.push(0.299 * data[i] + 0.587 * data[i + 1] + 0.114 * data[i + 2]);
    return { width: 160, height: 90, luma };
  }, png.toString('base64'));
}

// Mean absolute difference of b against a moved right by `shift` columns,
// over the middle rows (a turn about the vertical moves them most evenly).
function differenceAt(a, b, shift) {
  let sum = 0;
  let n = 0;
  for (let y = Math.floor(a.height / 4); y < Math.floor((3 * a.height) / 4); y++) {
    for (let x = Math.max(0, -shift); x < Math.min(a.width, a.width - shift); x++) {
      sum += Math.abs(a.luma[y * a.width + x] - b.luma[y * a.width + x + shift]);
      n += 1;
    }
  }
  return sum / n;
}

// The shift (columns, positive: to the right) that best lays a over b.
function bestShift(a, b) {
  let best = { shift: 0, difference: Infinity };
  for (let s = -60; s <= 60; s++) {
    const d = differenceAt(a, b, s);
    if (d < best.difference) best = { shift: s, difference: d };
  }
  return best;
}

// Waits until no frame has come for longer than the round trip: the camera
// is still, and the next frame is one the test's own input brings.
async function settled(page) {
  let last = -1;
  let since = Date.now();
  await waitFor(async () => {
    const s = await pageState(page);
    if (s.framesDrawn !== last) {
      last = s.framesDrawn;
      since = Date.now();
    }
    return s.framesDrawn > 0 && Date.now() - since > 2 * DELAY_MS + 800;
  }, { timeoutMs: 30000, what: 'frames to stop coming' });
  return last;
}

// Taps ArrowLeft (HOLD_MS) and returns the picture shown after it, the
// picture before, the frames drawn before and the page's state after the
// picture was taken, when the frame of the turn has not come yet.
async function turnLeft(page) {
  const framesBefore = await settled(page);
  const before = await shownPicture(page);
  await page.keyboard.down('ArrowLeft');
  await sleep(HOLD_MS);
  await page.keyboard.up('ArrowLeft');
  const during = await shownPicture(page);
  const s = await pageState(page);
  return { before, during, framesBefore, state: s };
}

test('a turn key turns the picture before the frame comes back, and not with the switch off', async () => {
  // bypassCSP: the test's own style tag (HIDE_OVERLAYS) is inline, which the
  // page's Content-Security-Policy refuses, as it should.
  const context = await site.browser.newContext({ viewport: VIEWPORT, bypassCSP: true });
  // The page's scripts and styles come straight from the server (as from a
  // cache); the page itself and its WebSocket (which routes do not see) go
  // through the slow link. (Chromium lets a page it did not fetch from a
  // local address open no socket to one.)
  const direct = new URL(site.server.base);
  await context.route(`http://127.0.0.1:${site.link.port}/**`, async (route) => {
    if (route.request().resourceType() === 'document') return route.continue();
    const url = new URL(route.request().url());
    url.host = direct.host;
    await route.fulfill({ response: await route.fetch({ url: url.href }) });
  });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  const link = new URL(site.server.editor);
  link.port = String(site.link.port);
  await page.goto(link.href);
  await page.addStyleTag({ content: HIDE_OVERLAYS });
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0,
    { timeoutMs: 60000, what: 'a first frame through the link' });
  let s = await pageState(page);
  assert.equal(s.turnAhead.available, true, 'WebGL in headless Chromium');
  assert.equal(s.turnAhead.enabled, true, 'on by default');
  await page.focus('#view');

  const on = await turnLeft(page);
  assert.equal(on.state.framesDrawn, on.framesBefore, 'no frame came back while the key was held');
  assert.equal(on.state.turnAhead.shown, true);
  const moved = bestShift(on.before, on.during);
  assert.ok(moved.shift >= 8, `the picture moved right for a left turn: ${JSON.stringify(moved)}`);
  assert.ok(differenceAt(on.before, on.during, 0) > moved.difference + 2, 'moved, not just changed');
  assert.ok(on.state.turnAhead.keyToWarpMs >= 0, `a warp drawn after the key: ${on.state.turnAhead.keyToWarpMs}`);
  console.log(`key to warped picture: ${on.state.turnAhead.keyToWarpMs.toFixed(1)} ms`);

  await page.click('#turn-ahead');
  await page.focus('#view');
  s = await pageState(page);
  assert.equal(s.turnAhead.enabled, false);
  assert.equal(await page.getAttribute('#turn-ahead', 'aria-pressed'), 'false');
  const off = await turnLeft(page);
  assert.equal(off.state.framesDrawn, off.framesBefore, 'no frame came back while the key was held');
  assert.equal(off.state.turnAhead.shown, false);
  assert.ok(differenceAt(off.before, off.during, 0) < 1,
    `the picture stayed as it came: ${differenceAt(off.before, off.during, 0)}`);
  // The frame of the turn does come, and turns the picture.
  await waitFor(async () => (await pageState(page)).framesDrawn > off.framesBefore,
    { timeoutMs: 20000, what: 'the frame of the turn' });

  // Remembered: a reload starts with it off.
  await page.reload();
  await waitFor(async () => (await pageState(page))?.turnAhead, { timeoutMs: 60000, what: 'the page again' });
  s = await pageState(page);
  assert.equal(s.turnAhead.enabled, false, 'remembered off');
  assert.equal(await page.getAttribute('#turn-ahead', 'aria-pressed'), 'false');
  assert.deepEqual(errors, []);
  await context.close();
});
