// Walls are walls: holding W from the default level's spawn keeps the camera
// inside the house with a picture of it, and F switches to flying and back.

import assert from 'node:assert/strict';
import path from 'node:path';
import { after, before, test } from 'node:test';
import {
  artifactDir, canvasProbe, launchBrowser, pageState, sleep, startServer, waitFor,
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

// The default level's house, inside its outer walls (levels/generate_default.py).
const inside = ([x, y, z]) => x > -8 && x < 7 && z > -7 && z < 8 && y > 1 && y < 3.2;

test('holding W for 7 s from the spawn stays inside the house', { timeout: 120000 }, async () => {
  const context = await browser.newContext({ viewport: { width: 640, height: 360 } });
  const page = await context.newPage();
  await page.goto(server.editor);
  await waitFor(async () => {
    const s = await pageState(page);
    if (!s || s.framesDrawn < 1) return null;
    const p = await canvasProbe(page);
    return p && !p.uniform ? p : null;
  }, { timeoutMs: 30000, what: 'a drawn frame that is not one colour' });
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
