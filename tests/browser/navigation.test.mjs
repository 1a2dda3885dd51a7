// Navigation in constructor mode through the real server: F frames the
// selection, Alt+drag orbits about it at the same distance, the wheel
// zooms toward the pointer, a middle drag pans; each moves the server's
// camera, so another page sees the avatar where it went. Navigating flies;
// Shift+F walks again.

import assert from 'node:assert/strict';
import { test } from 'node:test';
import { altDragAcross, distance, openConstructorPage, pageState, settledCamera, stillServerAndBrowser, waitFor } from './harness.mjs';

const ctx = stillServerAndBrowser();

test('F frames, Alt+drag orbits, the wheel zooms and a middle drag pans the server\'s camera', { timeout: 150000 }, async () => {
  const ann = await openConstructorPage(ctx.browser, `${ctx.server.editor}&name=Ann`);
  const bob = await openConstructorPage(ctx.browser, `${ctx.server.editor}&name=Bob`);
  const { page } = ann;
  assert.match(await page.locator('#movement').textContent(), /Shift\+F/, 'the fly button names Shift+F');
  await page.locator('#outliner [data-id="m2"]').click();
  const model = (await pageState(page)).scene.models.find((m) => m.id === 'm2');
  const start = (await pageState(page)).camera;

  await page.locator('#view').focus();
  await page.keyboard.press('f');
  const framed = await settledCamera(page, start);
  const d = distance(framed.position, model.position);
  assert.ok(d < distance(start.position, model.position) || d < 6, `framed at ${d.toFixed(2)} m`);
  assert.equal((await pageState(page)).movement, 'fly', 'navigating flies');

  // Alt+drag: about the model, at the same distance.
  const { cx, cy } = await altDragAcross(page, 10, 20);
  const orbited = await settledCamera(page, framed);
  assert.ok(Math.abs(distance(orbited.position, model.position) - d) < 0.1, 'the same distance from the pivot');
  assert.ok(Math.abs(orbited.yaw - framed.yaw) > 20, `turned (yaw ${framed.yaw} → ${orbited.yaw})`);
  assert.equal((await pageState(page)).selection, 'm2', 'the orbit selected nothing else');

  // The wheel: closer to what is under the pointer.
  await page.mouse.move(cx, cy);
  await page.mouse.wheel(0, -300);
  const zoomed = await settledCamera(page, orbited);
  assert.ok(distance(zoomed.position, model.position) < distance(orbited.position, model.position) - 0.1, 'closer');

  // A middle drag: moved sideways, not turned.
  await page.mouse.move(cx, cy);
  await page.mouse.down({ button: 'middle' });
  for (let i = 1; i <= 5; i++) await page.mouse.move(cx + i * 20, cy);
  await page.mouse.up({ button: 'middle' });
  const panned = await settledCamera(page, zoomed);
  assert.ok(Math.abs(panned.yaw - zoomed.yaw) < 0.01, 'a pan does not turn');
  assert.ok(distance(panned.position, zoomed.position) > 0.1, 'a pan moves');

  // Bob sees Ann's avatar where her camera went.
  await waitFor(async () => {
    const me = (await pageState(bob.page)).people.find((p) => p.name === 'Ann');
    return me && distance(me.camera.position, panned.position) < 0.05;
  }, { timeoutMs: 10000, what: 'Bob to see Ann where she went' });

  await page.keyboard.press('Shift+F');
  await waitFor(async () => (await pageState(page)).movement === 'walk', { timeoutMs: 5000, what: 'Shift+F to walk' });
  assert.deepEqual([...ann.consoleErrors, ...bob.consoleErrors], []);
  await ann.context.close();
  await bob.context.close();
});
