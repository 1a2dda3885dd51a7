// Moving about through the real server: the page shows a picture, the
// picture and camera move while W is held, and stop when the page loses focus;
// walls stop a walker, and F flies.

import assert from 'node:assert/strict';
import path from 'node:path';
import { after, before, test } from 'node:test';
import {
  artifactDir, canvasProbe, distance, launchBrowser, pageState, pictureDifference,
  recordSentMessages, sleep, startServer, waitFor,
} from './harness.mjs';

let server;
let browser;

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

// The first frame that is a picture, not a blank canvas.
const firstPicture = (page) => waitFor(async () => {
  const s = await pageState(page);
  if (!s || s.framesDrawn < 1) return null;
  const p = await canvasProbe(page);
  return p && !p.uniform ? p : null;
}, { timeoutMs: 30000, what: 'a drawn frame that is not one colour' });

test('W walks the camera forward and blur stops it', { timeout: 120000 }, async () => {
  const context = await browser.newContext({ viewport: { width: 1280, height: 720 } });
  const page = await context.newPage();
  const sent = recordSentMessages(page);
  const consoleErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));

  await page.goto(server.editor);

  const first = await firstPicture(page);
  const joined = await pageState(page);
  assert.equal(joined.state, 'connected');
  assert.equal(joined.role, 'editor');
  assert.ok(joined.camera, 'the page knows its camera after welcome');
  assert.equal(first.width, 1280, 'the view follows the window');
  assert.equal(first.height, 720);
  await page.screenshot({ path: path.join(artifactDir, 'roomcast-walk-start.png') });

  // Let the camera settle (presence may still be arriving) before walking.
  await sleep(500);
  const start = await pageState(page);

  // A second down() of a held key is an auto-repeat and must not be sent.
  await page.keyboard.down('KeyW');
  await page.keyboard.down('KeyW');
  await sleep(1000);

  const moved = await waitFor(async () => {
    const s = await pageState(page);
    return distance(s.camera.position, start.camera.position) > 0.3 ? s : null;
  }, { timeoutMs: 10000, what: 'the camera to move forward while W is held' });
  const walked = await canvasProbe(page);
  assert.ok(pictureDifference(first, walked) > 2, 'the picture changed while walking');
  assert.ok(moved.framesDrawn > start.framesDrawn, 'frames kept coming');
  // Yaw 0 looks toward -Z, so walking forward lowers z (any yaw: forward
  // has a horizontal part, so x or z changed; check the direction for yaw 0).
  if (Math.abs(start.camera.yaw) < 1 && Math.abs(start.camera.pitch) < 45) {
    assert.ok(moved.camera.position[2] < start.camera.position[2], 'W moves toward -Z at yaw 0');
  }
  await page.screenshot({ path: path.join(artifactDir, 'roomcast-walk-moved.png') });

  // Still holding W as far as the browser knows, the page loses focus.
  await page.evaluate(() => window.dispatchEvent(new Event('blur')));
  await sleep(500); // frames and presence already on their way
  const p1 = (await pageState(page)).camera.position;
  await sleep(700);
  const p2 = (await pageState(page)).camera.position;
  assert.ok(distance(p1, p2) < 1e-3, `camera stopped after blur: ${p1} then ${p2}`);
  await page.keyboard.up('KeyW');

  // What went over the wire: one key down (the repeat was dropped), the held
  // set at least every 250 ms while W was down, and an empty set on blur.
  const messages = sent.map((s) => s.message);
  const downs = messages.filter((m) => m.type === 'key' && m.code === 'KeyW' && m.down);
  assert.equal(downs.length, 1, 'KeyW down sent once');
  const hello = messages.find((m) => m.type === 'hello');
  assert.equal(hello.width, 1280);
  assert.equal(hello.height, 720);
  const downAt = sent.find((s) => s.message === downs[0]).at;
  const blurAt = sent.findLast((s) => s.message.type === 'keys' && s.message.down.length === 0).at;
  assert.ok(blurAt > downAt, 'an empty keys message followed the blur');
  const beats = sent.filter((s) => s.message.type === 'keys' && s.at > downAt && s.at < blurAt &&
    s.message.down.includes('KeyW'));
  assert.ok(beats.length >= 3, `held set repeated while W was down (${beats.length} times)`);
  const gaps = [downAt, ...beats.map((b) => b.at), blurAt].map((t, i, a) => (i ? t - a[i - 1] : 0));
  // 250 ms by the protocol; a loaded two-core machine may delay a timer a little.
  assert.ok(Math.max(...gaps) < 400, `largest gap between held-set messages ${Math.max(...gaps)} ms`);
  const seqs = messages.filter((m) => m.seq !== undefined).map((m) => m.seq);
  assert.deepEqual(seqs, [...seqs].sort((a, b) => a - b), 'seq increases');
  assert.ok(messages.some((m) => m.type === 'ack'), 'frames are acked');

  // The overlay says so in words a person can read.
  const overlay = await page.locator('#overlay').innerText();
  assert.match(overlay, /connected/);
  assert.match(overlay, /fps/);
  assert.match(overlay, /camera/);
  assert.deepEqual(consoleErrors, [], 'no errors on the console');
  await context.close();
});

test('the view follows the window when it is resized', { timeout: 60000 }, async () => {
  const context = await browser.newContext({ viewport: { width: 800, height: 450 }, deviceScaleFactor: 2 });
  const page = await context.newPage();
  const sent = recordSentMessages(page);
  await page.goto(server.editor);
  // Device pixels, capped at 1920x1080 with the window's aspect.
  await waitFor(async () => {
    const p = await canvasProbe(page);
    return p && p.width === 1600 && p.height === 900;
  }, { timeoutMs: 30000, what: 'a 1600x900 frame for an 800x450 window at 2x' });
  await page.setViewportSize({ width: 1200, height: 600 });
  const p = await waitFor(async () => {
    const q = await canvasProbe(page);
    return q && q.width === 1920 && q.height === 960 ? q : null;
  }, { timeoutMs: 30000, what: 'a 1920x960 frame after resizing to 1200x600 at 2x' });
  assert.ok(!p.uniform);
  const views = sent.map((s) => s.message).filter((m) => m.type === 'view');
  assert.equal(views.length, 1, 'one view message for one resize (debounced)');
  assert.deepEqual([views[0].width, views[0].height], [1920, 960]);
  await context.close();
});

test('with the pointer locked, the mouse turns the camera', { timeout: 60000 }, async () => {
  const context = await browser.newContext({ viewport: { width: 640, height: 360 } });
  const page = await context.newPage();
  const sent = recordSentMessages(page);
  await page.goto(server.editor);
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0,
    { timeoutMs: 30000, what: 'a first frame' });
  await sleep(300);
  const start = (await pageState(page)).camera;
  await page.mouse.click(320, 180);
  await waitFor(() => page.evaluate(() => document.pointerLockElement?.id === 'view'),
    { timeoutMs: 5000, what: 'the canvas to take the pointer lock' });
  // 100 px right and 40 px up, in small steps as a hand would.
  for (let i = 1; i <= 10; i++) {
    await page.mouse.move(320 + i * 10, 180 - i * 4);
    await sleep(20);
  }
  // 0.15 degrees a pixel: 15 right and 6 up, less what Chromium keeps of the
  // first move after locking (its movementX/Y can be 0).
  await sleep(300);
  const looks = sent.map((s) => s.message).filter((m) => m.type === 'look');
  assert.ok(looks.length >= 1 && looks.length <= 10, `${looks.length} look messages`);
  assert.ok(looks.every((m) => m.dyaw < 0 && m.dpitch > 0), 'right is negative yaw, up positive pitch');
  const dyaw = looks.reduce((a, m) => a + m.dyaw, 0);
  const dpitch = looks.reduce((a, m) => a + m.dpitch, 0);
  assert.ok(dyaw <= -12 && dyaw >= -15.001, `sent ${dyaw} degrees of yaw for 100 px`);
  assert.ok(dpitch >= 4.8 && dpitch <= 6.001, `sent ${dpitch} degrees of pitch for 40 px`);
  // The server applied all of it.
  await waitFor(async () => {
    const c = (await pageState(page)).camera;
    return Math.abs(c.yaw - (start.yaw + dyaw)) < 0.01 && Math.abs(c.pitch - (start.pitch + dpitch)) < 0.01;
  }, { timeoutMs: 10000, what: `the camera to turn by ${dyaw} and ${dpitch} degrees` });
  await context.close();
});

// Walls are walls: holding W from the default level's spawn keeps the camera
// inside the house with a picture of it, and F switches to flying and back.
// The default level's house, inside its outer walls (levels/generate_default.py).
const inside = ([x, y, z]) => x > -8 && x < 7 && z > -7 && z < 8 && y > 1 && y < 3.2;

test('holding W for 7 s from the spawn stays inside the house', { timeout: 120000 }, async () => {
  const context = await browser.newContext({ viewport: { width: 640, height: 360 } });
  const page = await context.newPage();
  await page.goto(server.editor);
  await firstPicture(page);
  const start = await pageState(page);
  assert.equal(start.movement, 'walk', 'everyone starts walking');
  assert.ok(inside(start.camera.position), `the spawn is inside: ${start.camera.position}`);

  await page.keyboard.down('KeyW');
  await sleep(7000);
  await page.keyboard.up('KeyW');
  const end = await waitFor(async () => {
    const s = await pageState(page);
    return s && s.camera ? s : null;
  }, { what: 'the camera after walking' });
  await sleep(800); // the last presence on its way
  const settled = await pageState(page);
  await page.screenshot({ path: path.join(artifactDir, 'roomcast-walls-after-w.png') });
  assert.ok(inside(settled.camera.position), `still inside after 7 s of W: ${settled.camera.position}`);
  // Straight on toward -z, through the doorway into the gallery and up to
  // what stands before its north wall (z = -6.9): still facing that way.
  assert.ok(settled.camera.position[2] < 0, `walked through to the gallery: ${settled.camera.position}`);
  assert.ok(Math.abs(settled.camera.yaw - start.camera.yaw) < 1e-6, 'facing the way it walked');
  assert.ok(end.framesDrawn > start.framesDrawn, 'frames kept coming');
  const picture = await canvasProbe(page);
  assert.ok(!picture.uniform, 'the frame shows the house, not the empty background');

  // F flies, and the key hints say Space and C go up and down; F again walks.
  await page.keyboard.press('KeyF');
  await waitFor(async () => ((await pageState(page)).movement === 'fly' ? true : null), { what: 'flying' });
  assert.match(await page.textContent('#movement'), /Walk/);
  assert.match(await page.textContent('#hint'), /Space \/ C: up, down/);
  await page.keyboard.press('KeyF');
  await waitFor(async () => ((await pageState(page)).movement === 'walk' ? true : null), { what: 'walking' });
  assert.match(await page.textContent('#hint'), /Space: jump/);
  await context.close();
});
