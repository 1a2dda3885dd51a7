// Key to warped picture on the page: how long after a turn key's keydown the
// page draws the last frame turned ahead (docs/page.md "Turning ahead of the
// frames"), measured by the page itself (window.roomcast.turnAhead.keyToWarpMs:
// performance.now() from the keydown to the first display frame that drew the
// warp), in headless Chromium through roomcast-link. Also the page's
// key-to-frame latency for the same presses (the frame of the turn).
//
//   cd tests/browser && npm ci && cd ../..
//   ROOMCAST_BIN=build/release/server/roomcast node bench/latency/turn_ahead.mjs \
//       [--delay 50] [--rate 10] [--presses 20] [--size 1280x720] [--still] [--off]
//
// --still: the default level with its sprites standing, so frames come only
// when the camera moves (without it they walk, and frames keep coming).
// --off: with the page's Turn ahead switched off, for its key to frame alone.

import { parseArgs } from 'node:util';
import {
  copyLevels, launchBrowser, pageState, sleep, startLink, startServer, waitFor,
} from '../../tests/browser/harness.mjs';

const { values } = parseArgs({
  options: {
    delay: { type: 'string', default: '50' },
    rate: { type: 'string', default: '10' },
    presses: { type: 'string', default: '20' },
    size: { type: 'string', default: '1280x720' },
    still: { type: 'boolean', default: false },
    off: { type: 'boolean', default: false },
  },
});
const [width, height] = values.size.split('x').map(Number);
const presses = Number(values.presses);

function percentile(sorted, p) {
  return sorted[Math.min(sorted.length - 1, Math.floor((p / 100) * sorted.length))];
}

const levels = values.still ? copyLevels({ still: true }) : null;
const server = await startServer([], levels ? { levels: levels.dir } : {});
const link = await startLink(new URL(server.base).host, { delayMs: Number(values.delay), mbps: Number(values.rate) });
const browser = await launchBrowser();
try {
  const context = await browser.newContext({ viewport: { width, height } });
  if (values.off) await context.addInitScript(() => window.localStorage.setItem('roomcast.turnAhead', 'off'));
  const page = await context.newPage();
  const url = new URL(server.editor);
  url.port = String(link.port);
  await page.goto(url.href);
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0, { timeoutMs: 60000, what: 'frames' });
  await sleep(2000);
  const first = await pageState(page);
  if (!first.turnAhead.available) throw new Error('no WebGL: the page does not turn ahead');
  await page.focus('#view');
  const warp = [];
  const frame = [];
  for (let i = 0; i < presses; i++) {
    const key = i % 2 ? 'ArrowRight' : 'ArrowLeft';
    await page.evaluate(() => { window.roomcast.turnAhead.keyToWarpMs = null; window.roomcast.latencyMs = null; });
    await page.keyboard.down(key);
    // Longer than a round trip, so the frame of the turn is back too.
    await sleep(2 * Number(values.delay) + 300);
    await page.keyboard.up(key);
    const s = await pageState(page);
    if (s.turnAhead.keyToWarpMs !== null) warp.push(s.turnAhead.keyToWarpMs);
    if (s.latencyMs !== null) frame.push(s.latencyMs);
    await sleep(2 * Number(values.delay) + 300);
  }
  const report = (name, xs) => {
    const sorted = [...xs].sort((a, b) => a - b);
    if (sorted.length === 0) return `${name}: none measured`;
    return `${name}: p50 ${percentile(sorted, 50).toFixed(1)} ms, p90 ${percentile(sorted, 90).toFixed(1)} ms, `
      + `max ${sorted[sorted.length - 1].toFixed(1)} ms (${sorted.length} of ${presses} presses)`;
  };
  const s = await pageState(page);
  console.log(`link ${values.delay} ms each way, ${values.rate} Mbit/s (0: no limit), ${width}x${height}, `
    + `${s.format}, window ${s.stream?.window ?? '?'}, turn ahead ${s.turnAhead.enabled ? 'on' : 'off'}`);
  console.log(report('key to warped picture', warp));
  console.log(report('key to frame (the page\'s latency)', frame));
} finally {
  await browser.close();
  await link.stop();
  await server.stop();
  levels?.remove();
}
