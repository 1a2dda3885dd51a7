// The video stream in Chromium: the page decodes H.264 with WebCodecs and
// shows the level as the JPEG stream does; without VideoDecoder it takes
// JPEG; a frame that does not decode brings a keyframe request and the
// picture recovers.

import assert from 'node:assert/strict';
import { test } from 'node:test';
import {
  canvasProbe, pageState, recordSentMessages, sleep, stillServerAndBrowser, waitFor,
} from './harness.mjs';

// Still sprites: two pages at the spawn see the same picture.
const site = stillServerAndBrowser();

const VIEWPORT = { width: 640, height: 360 };

async function openPage(url, { noVideoDecoder = false } = {}) {
  const context = await site.browser.newContext({ viewport: VIEWPORT });
  if (noVideoDecoder) await context.addInitScript(() => { delete window.VideoDecoder; });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  return { context, page, errors };
}

// Waits for a drawn frame of `format` that is not one colour.
function shownFrame(page, format) {
  return waitFor(async () => {
    const s = await pageState(page);
    if (!s || s.framesDrawn < 1 || s.format !== format) return null;
    const p = await canvasProbe(page);
    return p && !p.uniform ? s : null;
  }, { timeoutMs: 30000, what: `a drawn ${format} frame that is not one colour` });
}

// The canvas's luma (BT.601), one value a pixel.
const canvasLuma = (page) => page.evaluate(() => {
  const c = document.getElementById('view');
  const { data } = c.getContext('2d').getImageData(0, 0, c.width, c.height);
  const out = new Array(c.width * c.height);
  for (let i = 0; i < out.length; i++) {
    out[i] = 0.299 * data[4 * i] + 0.587 * data[4 * i + 1] + 0.114 * data[4 * i + 2];
  }
  return { width: c.width, height: c.height, luma: out };
});

// Mean SSIM over 8x8 windows (the usual constants for 8-bit pictures).
function ssim(a, b) {
  const C1 = (0.01 * 255) ** 2;
  const C2 = (0.03 * 255) ** 2;
  let sum = 0;
  let n = 0;
  for (let y = 0; y + 8 <= a.height; y += 8) {
    for (let x = 0; x + 8 <= a.width; x += 8) {
      let ma = 0; let mb = 0;
      for (let j = 0; j < 8; j++) {
        for (let i = 0; i < 8; i++) {
          const o = (y + j) * a.width + x + i;
          ma += a.luma[o]; mb += b.luma[o];
        }
      }
      ma /= 64; mb /= 64;
      let va = 0; let vb = 0; let cov = 0;
      for (let j = 0; j < 8; j++) {
        for (let i = 0; i < 8; i++) {
          const o = (y + j) * a.width + x + i;
          const da = a.luma[o] - ma; const db = b.luma[o] - mb;
          va += da * da; vb += db * db; cov += da * db;
        }
      }
      va /= 63; vb /= 63; cov /= 63;
      sum += ((2 * ma * mb + C1) * (2 * cov + C2)) / ((ma * ma + mb * mb + C1) * (va + vb + C2));
      n += 1;
    }
  }
  return sum / n;
}

test('the page decodes the video stream and shows what a JPEG frame of the same camera shows',
  { timeout: 120000 }, async () => {
    // `format=h264` keeps the video stream on a machine too busy for it,
    // where the server would switch a loopback page to JPEG.
    const video = await openPage(`${site.server.viewer}&format=h264`);
    const jpeg = await openPage(`${site.server.viewer}&format=jpeg`);
    try {
      const v = await shownFrame(video.page, 'h264');
      assert.deepEqual(v.formats, ['h264', 'jpeg']);
      const j = await shownFrame(jpeg.page, 'jpeg');
      assert.deepEqual(j.formats, ['jpeg']);
      // Both look from the spawn; a walker stands on the floor, so its eye
      // height may differ from the spawn's by float rounding.
      assert.deepEqual({ ...v.camera, position: null }, { ...j.camera, position: null });
      v.camera.position.forEach((x, i) =>
        assert.ok(Math.abs(x - j.camera.position[i]) < 1e-3, 'both pages look from the spawn'));
      // Let the first frames settle (presence may bring one more each).
      await sleep(1000);
      const a = await canvasLuma(video.page);
      const b = await canvasLuma(jpeg.page);
      assert.equal(a.width, b.width);
      assert.equal(a.height, b.height);
      const s = ssim(a, b);
      assert.ok(s >= 0.9, `SSIM of the video picture against the JPEG one: ${s.toFixed(3)}`);
      assert.deepEqual(video.errors, []);
    } finally {
      await video.context.close();
      await jpeg.context.close();
    }
  });

test('without VideoDecoder the page asks for JPEG and shows it', { timeout: 120000 }, async () => {
  const { context, page, errors } = await openPage(site.server.viewer, { noVideoDecoder: true });
  try {
    const s = await shownFrame(page, 'jpeg');
    assert.deepEqual(s.formats, ['jpeg']);
    assert.deepEqual(errors, []);
  } finally {
    await context.close();
  }
});

test('a video frame that does not decode brings a keyframe request and the picture recovers',
  { timeout: 120000 }, async () => {
    const context = await site.browser.newContext({ viewport: VIEWPORT });
    const page = await context.newPage();
    const sent = recordSentMessages(page);
    const log = [];
    page.on('console', (m) => log.push(m.text()));
    // Between the page and the server: the second delta frame loses its picture.
    let deltas = 0;
    let spoiled = 0;
    await page.routeWebSocket(/\/ws/, (ws) => {
      const srv = ws.connectToServer();
      ws.onMessage((m) => srv.send(m));
      srv.onMessage((m) => {
        if (typeof m !== 'string' && m[16] === 3 && (m[17] & 1) === 0 && ++deltas === 2) {
          spoiled += 1;
          const broken = Buffer.from(m);
          broken.fill(0xff, 28);
          ws.send(broken);
          return;
        }
        ws.send(m);
      });
    });
    try {
      await page.goto(`${site.server.editor}&format=h264`);
      await shownFrame(page, 'h264');
      assert.ok(sent.some((e) => e.message.type === 'view' && e.message.format === 'h264'),
        'the page asked to keep the video stream');
      // Walk, so delta frames come.
      await page.keyboard.down('KeyW');
      await waitFor(async () => spoiled > 0, { what: 'a spoiled delta frame' });
      await page.keyboard.up('KeyW');
      const failed = await waitFor(async () => {
        const s = await pageState(page);
        return s.decodeErrors > 0 ? s : null;
      }, { what: 'the page to see the decode error' });
      await waitFor(async () => sent.some((e) => e.message.type === 'keyframe'),
        { what: 'a keyframe request' });
      // A keyframe came and frames are drawn again.
      await waitFor(async () => {
        const s = await pageState(page);
        const p = await canvasProbe(page);
        return s.framesDrawn > failed.framesDrawn && s.format === 'h264' && p && !p.uniform;
      }, { what: 'frames drawn again after the keyframe' }).catch(async (e) => {
        throw new Error(`${e.message}\nstate: ${JSON.stringify(await pageState(page))}\nconsole: ${log.join('\n')}`);
      });
    } finally {
      await context.close();
    }
  });

// (The return to the view's size as the link recovers is the e2e test
// SlowLinkVideo's: through this relay the acks' round trip varies by tens of
// milliseconds, which the rate control takes for a queue.)
test('on a link under half the floor the frames come at half the view size and still fill the view',
  { timeout: 120000 }, async () => {
    const context = await site.browser.newContext({ viewport: { width: 1280, height: 720 } });
    const page = await context.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    // Between the page and the server, a 100 kbit/s link as the server's
    // send window sees it: each ack goes once the bytes of its frame would
    // have crossed the link. Frames themselves pass at once.
    let linkFree = 0;
    let releaser = null;
    const frameDue = new Map(); // frame number -> when its bytes are across
    await page.routeWebSocket(/\/ws/, (ws) => {
      const srv = ws.connectToServer();
      srv.onMessage((m) => {
        if (typeof m !== 'string' && m.length >= 12) {
          linkFree = Math.max(linkFree, Date.now()) + (m.length * 8) / 100;
          frameDue.set(m.readUInt32LE(4), linkFree);
        }
        ws.send(m);
      });
      // Messages to the server go in order, each once its time came (an ack's).
      const queue = [];
      const release = () => {
        while (queue.length && queue[0].due <= Date.now()) srv.send(queue.shift().m);
      };
      releaser = setInterval(release, 5);
      ws.onMessage((m) => {
        const ack = typeof m === 'string' && m.includes('"ack"') ? JSON.parse(m) : null;
        queue.push({ m, due: ack ? (frameDue.get(ack.frame) ?? 0) : 0 });
        release();
      });
    });
    // The frame's size on the canvas, and the canvas's size on the page.
    const sizes = () => page.evaluate(() => {
      const c = document.getElementById('view');
      const s = window.roomcast;
      return { frame: [c.width, c.height], shown: [c.clientWidth, c.clientHeight], view: s.view, stream: s.stream };
    });
    try {
      await page.goto(`${site.server.viewer}&format=h264`);
      const first = await shownFrame(page, 'h264');
      const view = first.view;
      assert.ok(view.width >= 640 && view.height >= 360, `a view that may halve: ${JSON.stringify(view)}`);
      const half = [Math.floor(view.width / 2) & ~1, Math.floor(view.height / 2) & ~1];
      const before = await sizes();
      assert.deepEqual(before.frame, [view.width & ~1, view.height & ~1]);
      await page.focus('#view');
      await page.keyboard.down('KeyL'); // turning keeps frames coming
      const halved = await waitFor(async () => {
        const s = await sizes();
        const p = await canvasProbe(page);
        // The stream message (once a second) says so too.
        const said = s.stream?.size?.[0] === half[0] && s.stream.size[1] === half[1];
        return s.frame[0] === half[0] && s.frame[1] === half[1] && said && p && !p.uniform ? s : null;
      }, { timeoutMs: 60000, what: `frames of ${half.join('x')} on the canvas` });
      assert.deepEqual(halved.shown, before.shown, 'the half-size picture fills the view as before');
      await page.keyboard.up('KeyL');
      assert.deepEqual(errors, []);
    } finally {
      clearInterval(releaser);
      await context.close();
    }
  });
