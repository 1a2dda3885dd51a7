// The asset browser in Chromium against the real server: a .glb uploaded
// with a progress bar shows its server-drawn thumbnail, is dragged onto the
// floor of the default level and stands there under the pointer, and a
// second page sees it; the kinds, search and keyboard; a refused delete.

import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';
import {
  artifactDir, openConstructorPage, pageState, projectPoint, repoRoot, stillServerAndBrowser, waitFor,
} from './harness.mjs';

const ctx = stillServerAndBrowser();
// Written by tests/models/gltf/make_models.py: a textured crate, 1 m, its base at y = 0.
const GLB = fs.readFileSync(path.join(repoRoot, 'tests', 'models', 'gltf', 'crate.glb'));
const ASSET = 'assets/uploads/crate.glb';

const tile = (page, asset) => page.locator(`.asset-tile[data-asset="${asset}"]`);

async function thumbnailShown(page, asset) {
  return tile(page, asset).locator('img').evaluate((img) => img.complete && img.naturalWidth === 128
    && img.naturalHeight === 128 && img.src.startsWith('blob:'));
}

test('an uploaded glb shows its thumbnail, is dropped onto the floor under the pointer, and a second page sees it', { timeout: 180000 }, async () => {
  const a = await openConstructorPage(ctx.browser, ctx.server.editor);
  const b = await openConstructorPage(ctx.browser, ctx.server.editor);
  const { page } = a;

  await page.locator('#upload-files').setInputFiles([{ name: 'crate.glb', mimeType: 'model/gltf-binary', buffer: GLB }]);
  const line = page.locator('#uploads li', { hasText: 'crate.glb' });
  await waitFor(async () => (await line.getAttribute('class'))?.includes('ok'), { timeoutMs: 30000, what: 'the upload stored' });
  // Its bar counted the bytes sent: all of them.
  const bar = await line.locator('progress').evaluate((p) => ({ value: p.value, max: p.max }));
  assert.deepEqual(bar, { value: GLB.length, max: GLB.length });
  assert.match(await line.textContent(), /crate\.glb: stored as assets\/uploads\/crate\.glb/);

  // The browser chose it and shows the server's 128x128 thumbnail with its figures.
  await waitFor(() => thumbnailShown(page, ASSET), { timeoutMs: 30000, what: 'the thumbnail' });
  assert.equal(await tile(page, ASSET).getAttribute('aria-selected'), 'true');
  const meta = await tile(page, ASSET).locator('.asset-meta').textContent();
  assert.match(meta, /^\d[\d,]* tris · \d+(\.\d)? KiB$/);
  fs.mkdirSync(artifactDir, { recursive: true });
  await page.locator('#asset-browser').screenshot({ path: path.join(artifactDir, 'asset_browser.png') });

  // Drag it over the view until the marker says the floor (y = 0) is under the pointer.
  const view = await page.locator('#view').boundingBox();
  const marker = page.locator('#drop-marker');
  const frame = await page.locator('#view').evaluate((c) => ({ width: c.width, height: c.height }));
  // The landing point the marker shows for the frame pixel under p (null over background).
  const landingAt = async (p) => {
    const pixel = `${Math.floor(((p.x - view.x) / view.width) * frame.width)},${Math.floor(((p.y - view.y) / view.height) * frame.height)}`;
    await page.mouse.move(p.x, p.y, { steps: 3 });
    return waitFor(async () => {
      await page.mouse.move(p.x, p.y);
      if ((await marker.getAttribute('data-pixel')) !== pixel) return false;
      return { at: JSON.parse(await marker.getAttribute('data-landing')) };
    }, { timeoutMs: 20000, what: `the landing point of pixel ${pixel} shown while dragging` }).then((r) => r.at);
  };
  await tile(page, ASSET).hover();
  await page.mouse.down();
  let target = null;
  let landing = null;
  for (const [u, v] of [[0.45, 0.8], [0.3, 0.9], [0.6, 0.9], [0.5, 0.95], [0.2, 0.95], [0.8, 0.95]]) {
    const p = { x: view.x + view.width * u, y: view.y + view.height * v };
    const l = await landingAt(p);
    if (l && Math.abs(l[1]) < 0.01) {
      target = p;
      landing = l;
      break;
    }
  }
  assert.ok(target, 'some point low in the view shows the floor');
  // Before the drop the marker says where it will stand: on the house's floor.
  assert.equal(await marker.locator('.drop-landing').isVisible(), true);
  await page.screenshot({ path: path.join(artifactDir, 'asset_drop_marker.png') });
  assert.match(await marker.textContent(), /^on m\d+ at -?\d+\.\d\d, -?0\.00, -?\d+\.\d\d$/);
  await page.mouse.up();

  const s = await waitFor(async () => {
    const st = await pageState(page);
    return st.lastApplied?.op?.op === 'add_model' && st.lastApplied.op.asset === ASSET ? st : null;
  }, { timeoutMs: 20000, what: 'the dropped model added' });
  const op = s.lastApplied.op;
  assert.equal(await marker.locator('.drop-landing').isVisible(), false, 'the marker is gone after the drop');
  // The applied op stands the model (pivot base: its bottom) on the picked point.
  op.position.forEach((v, i) => assert.ok(Math.abs(v - landing[i]) < 0.002, `${op.position} vs ${landing}`));
  assert.ok(op.pivot === undefined || op.pivot === 'base', `pivot ${op.pivot}`);
  // And that point is under the pointer: projected through the frame's camera.
  const size = frame;
  const at = projectPoint(s.camera, op.position, { ...size, fov: 60 });
  const pointer = { x: ((target.x - view.x) / view.width) * size.width, y: ((target.y - view.y) / view.height) * size.height };
  assert.ok(Math.hypot(at.x - pointer.x, at.y - pointer.y) < 3, `${JSON.stringify(at)} vs ${JSON.stringify(pointer)}`);
  assert.equal(s.selection, op.id);

  // The second page has it, where the first put it.
  const seen = await waitFor(async () => (await pageState(b.page)).scene?.models?.find((m) => m.id === op.id),
    { timeoutMs: 20000, what: 'the second page to see the model' });
  assert.equal(seen.asset, ASSET);
  assert.deepEqual(seen.position, op.position);

  // Deleting it now is refused, naming the level and the session.
  await tile(page, ASSET).click();
  await page.keyboard.press('Delete');
  const status = page.locator('#asset-browser .asset-status');
  await waitFor(async () => /in use by the level "[^"]+" of the session "[^"]+"/.test(await status.textContent()),
    { timeoutMs: 10000, what: 'the refused delete in words' });
  // The Delete key stayed in the grid: the model is still there and selected.
  assert.ok((await pageState(page)).scene.models.some((m) => m.id === op.id));

  const unexpected = [...a.consoleErrors, ...b.consoleErrors].filter((e) => !/Failed to load resource.*409/.test(e));
  assert.deepEqual(unexpected, []);
  await a.context.close();
  await b.context.close();
});

test('kinds, search and the keyboard choose assets in the browser', { timeout: 90000 }, async () => {
  const { context, page, consoleErrors } = await openConstructorPage(ctx.browser, ctx.server.editor);
  const grid = page.locator('#asset-browser .asset-grid');
  await waitFor(async () => (await grid.locator('.asset-tile').count()) > 2, { timeoutMs: 20000, what: 'the models listed' });
  const models = await grid.locator('.asset-tile').evaluateAll((ts) => ts.map((t) => t.dataset.asset));
  assert.ok(models.every((p) => /\.(obj|glb|gltf)$/i.test(p)), models.join());
  // Thumbnails of the default level's models arrive.
  await waitFor(() => thumbnailShown(page, models[0]), { timeoutMs: 60000, what: 'a model thumbnail' });

  await page.locator('#asset-browser input[type=search]').fill('crate');
  const found = await grid.locator('.asset-tile').evaluateAll((ts) => ts.map((t) => t.dataset.asset));
  assert.ok(found.length > 0 && found.every((p) => p.includes('crate')), found.join());

  await page.locator('#asset-browser input[type=search]').fill('');
  await page.locator('#asset-browser button', { hasText: 'Sprite images' }).click();
  const sprites = await grid.locator('.asset-tile').evaluateAll((ts) => ts.map((t) => t.dataset.asset));
  assert.ok(sprites.length > 0 && sprites.every((p) => /\.png$/i.test(p)), sprites.join());
  await waitFor(() => thumbnailShown(page, sprites[0]), { timeoutMs: 30000, what: 'an image thumbnail' });

  // Keyboard: focus the grid, arrows move the choice, WASD does not move the camera.
  await page.locator('#asset-browser button', { hasText: 'Models' }).click();
  await grid.focus();
  const chosen = () => grid.locator('.asset-tile[aria-selected=true]').getAttribute('data-asset');
  const first = await chosen();
  await page.keyboard.press('ArrowRight');
  assert.notEqual(await chosen(), first);
  await page.keyboard.press('Home');
  assert.equal(await chosen(), first);
  const before = (await pageState(page)).camera;
  await page.keyboard.down('w');
  await page.waitForTimeout(300);
  await page.keyboard.up('w');
  assert.deepEqual((await pageState(page)).camera.position, before.position);
  // Enter adds the chosen model at the centre of the view.
  await page.keyboard.press('Enter');
  const s = await waitFor(async () => {
    const st = await pageState(page);
    return st.lastApplied?.op?.op === 'add_model' && st.lastApplied.op.asset === first ? st : null;
  }, { timeoutMs: 20000, what: 'Enter to add the chosen model' });
  assert.ok(s.lastApplied.op.position.every(Number.isFinite));
  assert.deepEqual(consoleErrors, []);
  await context.close();
});
