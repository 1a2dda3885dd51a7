// Constructor mode through the real server: the panel adds a light and the
// view gets brighter, Ctrl+Z takes it away; a click in the view selects; a
// refused value is explained beside its field; a model moved in one
// browser's inspector moves in another's, fields and picture; a model's
// texture override; uploads; a viewer cannot build.

import assert from 'node:assert/strict';
import path from 'node:path';
import { after, before, test } from 'node:test';
import {
  artifactDir, canvasBrightness, canvasProbe, copyLevels, distance, launchBrowser, pageState,
  pictureDifference, projectPoint, recordSentMessages, sleep, startServer, waitFor,
} from './harness.mjs';

let levels;
let server;
let browser;

before(async () => {
  // A copy of the levels (uploads write into it) whose sprites stand
  // still, so the picture changes only when a test changes the scene.
  levels = copyLevels({ still: true });
  server = await startServer([], { levels: levels.dir });
  browser = await launchBrowser();
});

after(async () => {
  await browser?.close();
  await server?.stop();
  levels?.remove();
});

// A page on `link` with its console errors collected, joined and drawing.
async function openPage(link, { width = 1100, height = 620 } = {}) {
  const context = await browser.newContext({ viewport: { width, height } });
  const page = await context.newPage();
  const consoleErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  const sent = recordSentMessages(page);
  await page.goto(link);
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0,
    { timeoutMs: 30000, what: 'a first frame' });
  return { context, page, consoleErrors, sent };
}

// Switches to constructor mode with Tab and waits until the frames have
// the size of the canvas the panel leaves, and the picture holds still.
async function enterConstructor(page) {
  await page.locator('#view').focus();
  await page.keyboard.press('Tab');
  await waitFor(async () => (await pageState(page)).mode === 'construct',
    { timeoutMs: 5000, what: 'constructor mode after Tab' });
  await waitFor(() => page.evaluate(() => {
    const c = document.getElementById('view');
    const v = window.roomcast.view;
    return c.clientWidth < window.innerWidth && v.width === c.clientWidth &&
      c.width === v.width && c.height === v.height;
  }), { timeoutMs: 30000, what: 'frames the size of the canvas beside the panel' });
  return stillPicture(page);
}

// Waits until two probes a little apart agree: no frame is on its way.
async function stillPicture(page) {
  let last = await canvasProbe(page);
  return waitFor(async () => {
    await sleep(400);
    const now = await canvasProbe(page);
    const still = now.width === last.width && pictureDifference(now, last) < 0.01;
    last = now;
    return still ? now : null;
  }, { timeoutMs: 30000, what: 'the picture to hold still' });
}

const field = (page, name) => page.locator(`#inspector [data-field="${name}"]`);
const fieldBox = (page, name, i = 0) => field(page, name).locator('input[type=text]').nth(i);

async function selectInOutliner(page, id) {
  await page.locator(`#outliner [data-id="${id}"]`).click();
  await waitFor(async () => (await pageState(page)).selection === id,
    { timeoutMs: 5000, what: `${id} selected` });
  await waitFor(() => page.locator('#inspector .inspector-title code').textContent()
    .then((t) => t === id), { timeoutMs: 5000, what: `the inspector to show ${id}` });
}

test('a light added at the camera brightens the view; Ctrl+Z takes it away', { timeout: 120000 }, async (t) => {
  const { context, page, consoleErrors, sent } = await openPage(server.editor);
  await enterConstructor(page);
  const before = await canvasBrightness(page);
  const lightsBefore = (await pageState(page)).scene.lights.length;

  await page.locator('#add-light').click();
  const added = await waitFor(async () => {
    const s = await pageState(page);
    const op = s.lastApplied?.op;
    return op?.op === 'add_light' && s.lastApplied.by === s.clientId && s.selection === op.id ? s : null;
  }, { timeoutMs: 10000, what: 'our add_light applied and the new light selected' });
  const light = added.lastApplied.op;
  assert.ok(distance(light.position, added.camera.position) < 0.01, 'the light is where the camera is');
  assert.equal(added.scene.lights.length, lightsBefore + 1, 'the page\'s scene has the light');
  assert.deepEqual(added.scene.lights.at(-1), { id: light.id, position: light.position, power: light.power, color: light.color });
  assert.ok(await page.locator(`#outliner [data-id="${light.id}"].selected`).isVisible(), 'the outliner highlights it');
  assert.equal(await fieldBox(page, 'power').inputValue(), String(light.power), 'the inspector shows its power');

  const brighter = await waitFor(async () => {
    const b = await canvasBrightness(page);
    return b > before + 8 ? b : null;
  }, { timeoutMs: 20000, what: `the view to get brighter than ${before.toFixed(1)}` });
  t.diagnostic(`mean brightness ${before.toFixed(1)} before the light, ${brighter.toFixed(1)} after`);
  await page.screenshot({ path: path.join(artifactDir, 'roomcast-constructor-light.png') });

  // Focus is back on the view after the click, so Ctrl+Z is the page's undo.
  await page.keyboard.press('Control+z');
  const undone = await waitFor(async () => {
    const s = await pageState(page);
    return s.lastApplied?.op?.op === 'remove_light' && s.lastApplied.op.id === light.id ? s : null;
  }, { timeoutMs: 10000, what: 'the undo to remove the light' });
  assert.equal(undone.scene.lights.length, lightsBefore);
  assert.ok(!undone.scene.lights.some((l) => l.id === light.id));
  assert.equal(undone.selection, null, 'the removed light is no longer selected');
  // Back to the brightness before, within a quarter of what the light added:
  // a lossy stream's frames of one view differ a little with its bitrate,
  // which a loaded machine's rate control lowers and a still view raises.
  const near = Math.max(1, (brighter - before) / 4);
  const dimmer = await waitFor(async () => {
    const b = await canvasBrightness(page);
    return Math.abs(b - before) < near ? b : null;
  }, { timeoutMs: 20000, what: `the view back to ${before.toFixed(1)} ± ${near.toFixed(1)} (was ${brighter.toFixed(1)})` });
  assert.ok(dimmer < brighter);

  // Ctrl+Shift+Z brings it back under its id; Ctrl+Y then has nothing left
  // to redo, and the Redo button says so.
  await page.keyboard.press('Control+Shift+z');
  await waitFor(async () => (await pageState(page)).scene.lights.some((l) => l.id === light.id),
    { timeoutMs: 10000, what: 'the redo to bring the light back' });
  await page.keyboard.press('Control+y');
  const redoError = page.locator('[data-error-for="redo"]');
  await waitFor(() => redoError.isVisible(), { timeoutMs: 10000, what: 'an error beside Redo' });
  assert.match(await redoError.textContent(), /nothing to redo/);
  // The Delete key removes the selection.
  await selectInOutliner(page, light.id);
  await page.locator('#view').focus();
  await page.keyboard.press('Delete');
  await waitFor(async () => !(await pageState(page)).scene.lights.some((l) => l.id === light.id),
    { timeoutMs: 10000, what: 'Delete to remove the light' });

  const edits = sent.map((s) => s.message).filter((m) => m.type === 'edit');
  assert.deepEqual(edits.map((m) => m.op), ['add_light', 'undo', 'redo', 'redo', 'remove_light']);
  assert.deepEqual(consoleErrors, [], 'no errors on the console');
  await context.close();
});

test('a click in the view selects the model under it', { timeout: 90000 }, async () => {
  const { context, page, consoleErrors } = await openPage(server.editor);
  await enterConstructor(page);
  const s = await pageState(page);
  // The column m3 stands in the hall, right of the spawn point's view; aim
  // at the middle of its shaft.
  const column = s.scene.models.find((m) => m.id === 'm3');
  const rect = await page.locator('#view').boundingBox();
  const at = projectPoint(s.camera, [column.position[0], 1.2, column.position[2]],
    { width: rect.width, height: rect.height, fov: s.scene.fov });
  assert.ok(at && at.x > 0 && at.x < rect.width, `m3 is in view (${JSON.stringify(at)})`);
  await page.mouse.click(rect.x + at.x, rect.y + at.y);
  await waitFor(async () => (await pageState(page)).selection === 'm3',
    { timeoutMs: 10000, what: 'm3 selected by clicking it' });
  assert.equal(await page.locator('#inspector .inspector-title code').textContent(), 'm3');
  assert.equal(await fieldBox(page, 'position', 0).inputValue(), String(column.position[0]));
  assert.match(await field(page, 'asset').textContent(), /assets\/column\.obj/);
  assert.ok(await page.locator('#outliner [data-id="m3"].selected').isVisible());
  assert.equal(await page.evaluate(() => document.pointerLockElement), null, 'no pointer lock in constructor mode');

  // Esc clears the selection.
  await page.keyboard.press('Escape');
  await waitFor(async () => (await pageState(page)).selection === null,
    { timeoutMs: 5000, what: 'Esc to clear the selection' });
  assert.deepEqual(consoleErrors, []);
  await context.close();
});

test('a sprite\'s target is set by a click in the view', { timeout: 90000 }, async () => {
  const { context, page, consoleErrors, sent } = await openPage(server.editor);
  await enterConstructor(page);
  await selectInOutliner(page, 's1');
  assert.equal(await fieldBox(page, 'target', 0).inputValue(), '', 'no target yet: the boxes are empty');
  await page.locator('#inspector [data-action="arm-target"]').click();
  assert.ok(await page.locator('#armed').isVisible(), 'the page says to click in the view');
  // The floor, low on the left of the view.
  const rect = await page.locator('#view').boundingBox();
  await page.mouse.click(rect.x + rect.width * 0.2, rect.y + rect.height * 0.92);
  const sprite = await waitFor(async () => {
    const s = (await pageState(page)).scene.sprites.find((x) => x.id === 's1');
    return s.target ? s : null;
  }, { timeoutMs: 10000, what: 's1 to get a target' });
  assert.ok(Math.abs(sprite.target[1]) < 0.05, `the target is on the floor (${sprite.target})`);
  assert.equal((await pageState(page)).selection, 's1', 'the click set the target and kept the selection');
  assert.equal(await page.locator('#armed').isVisible(), false);
  await waitFor(async () => (await fieldBox(page, 'target', 0).inputValue()) !== '',
    { timeoutMs: 5000, what: 'the target boxes to show it' });
  const update = sent.map((s) => s.message).find((m) => m.type === 'edit' && m.op === 'update_sprite');
  assert.deepEqual(Object.keys(update).sort(), ['id', 'op', 'seq', 'target', 'type']);

  // "None" stops it again (and keeps the other tests' pictures still).
  await page.locator('#inspector button', { hasText: 'None' }).click();
  await waitFor(async () => (await pageState(page)).scene.sprites.find((x) => x.id === 's1').target === null,
    { timeoutMs: 10000, what: 's1 to stand still again' });
  assert.equal(await fieldBox(page, 'target', 0).inputValue(), '');
  assert.deepEqual(consoleErrors, []);
  await context.close();
});

test('a model\'s inspector shows its textures and sets and clears its texture override', { timeout: 90000 }, async () => {
  const { context, page, consoleErrors, sent } = await openPage(server.editor);
  await enterConstructor(page);
  await waitFor(() => page.locator('#asset-textures option').count().then((n) => n > 0),
    { timeoutMs: 10000, what: 'the asset listing' });
  // The house's material library textures its floors, walls and a painting:
  // the inspector names the three images (from GET /api/assets' texture_images).
  await selectInOutliner(page, 'm1');
  const house = await page.locator('#inspector .inspector-textures').textContent();
  assert.match(house, /assets\/tile\.png/);
  assert.match(house, /assets\/plaster\.png/);
  assert.match(house, /assets\/painting\.png/);
  await selectInOutliner(page, 'm3');
  assert.match(await page.locator('#inspector .inspector-textures').textContent(), /none of its own/);
  const select = field(page, 'texture').locator('select');
  assert.equal(await select.inputValue(), '', 'no override to begin with');
  const options = await select.locator('option').allTextContents();
  assert.ok(options.includes('assets/banner.png'), `the listing's images are offered: ${options}`);

  const textureOf = async () => (await pageState(page)).scene.models.find((m) => m.id === 'm3').texture;
  await select.selectOption('assets/banner.png');
  await waitFor(async () => (await textureOf()) === 'assets/banner.png',
    { timeoutMs: 10000, what: 'the override applied' });
  await select.selectOption('');
  await waitFor(async () => (await textureOf()) === null, { timeoutMs: 10000, what: 'the override taken off' });
  const edits = sent.map((x) => x.message).filter((m) => m.type === 'edit' && 'texture' in m);
  assert.deepEqual(edits.map((m) => [m.op, m.id, m.texture]),
    [['update_model', 'm3', 'assets/banner.png'], ['update_model', 'm3', null]]);
  assert.equal(await select.inputValue(), '');
  assert.deepEqual(consoleErrors, []);
  await context.close();
});

test('a refused value is explained beside its field and cleared by a good one', { timeout: 90000 }, async () => {
  const { context, page, consoleErrors } = await openPage(server.editor);
  await enterConstructor(page);
  await selectInOutliner(page, 'l1');
  const power = fieldBox(page, 'power');
  const error = field(page, 'power').locator('.field-error');

  await power.fill('-1');
  await power.press('Enter');
  await waitFor(() => error.isVisible(), { timeoutMs: 10000, what: 'an error line under power' });
  assert.match(await error.textContent(), /power: must be a finite number >= 0/);
  assert.match((await pageState(page)).errors['l1.power'], /power/);
  assert.equal(await power.inputValue(), '-1', 'the field keeps what was typed, to fix it');
  assert.equal(await page.locator('#error').isVisible(), false, 'not in the overlay: it is beside the field');

  // Not a number at all: the page says so without asking the server, once
  // the user is done typing.
  await power.fill('bright');
  await power.press('Enter');
  assert.equal(await error.textContent(), 'enter a number');

  await power.fill('9');
  await power.press('Enter');
  await waitFor(async () => (await pageState(page)).scene.lights.find((l) => l.id === 'l1').power === 9,
    { timeoutMs: 10000, what: 'l1 power 9 applied' });
  await waitFor(async () => !(await error.isVisible()), { timeoutMs: 5000, what: 'the error line to go' });
  assert.equal((await pageState(page)).errors['l1.power'], undefined);

  // Typing in a field is typing, not walking.
  const cameraBefore = (await pageState(page)).camera.position;
  await power.fill('');
  await power.press('KeyW');
  await power.press('KeyW');
  await sleep(600);
  assert.equal(await power.inputValue(), 'ww');
  assert.ok(distance((await pageState(page)).camera.position, cameraBefore) < 1e-6, 'the camera stayed');
  await power.press('Escape');
  await waitFor(async () => (await power.inputValue()) === '9', { timeoutMs: 5000, what: 'Esc to put 9 back' });
  assert.deepEqual(consoleErrors, []);
  await context.close();
});

test('a model moved in one browser moves in the other\'s inspector and picture', { timeout: 150000 }, async () => {
  const a = await openPage(server.editor);
  const b = await openPage(server.editor);
  await enterConstructor(a.page);
  await enterConstructor(b.page);
  // Both joined at the spawn point, each inside the other's avatar: A steps
  // back, behind B's view, so B sees the hall. The spawn is 1 m from the
  // south wall, so A flies (F) to go through it.
  await a.page.locator('#view').focus();
  await a.page.keyboard.press('KeyF');
  await a.page.keyboard.down('KeyS');
  await waitFor(async () => distance((await pageState(a.page)).camera.position, (await pageState(b.page)).camera.position) > 1,
    { timeoutMs: 10000, what: 'A to step back' });
  await a.page.keyboard.up('KeyS');
  await selectInOutliner(a.page, 'm3');
  await selectInOutliner(b.page, 'm3');
  const start = (await pageState(a.page)).scene.models.find((m) => m.id === 'm3').position;
  // B is in the middle of typing a colour; that must not be overwritten.
  const bColor = field(b.page, 'color').locator('input[type=text]');
  await bColor.fill('#ff00');
  const bBefore = await stillPicture(b.page);

  // A types a new x, as a person would: the value goes out while typing.
  const newX = Math.round((start[0] - 1.5) * 100) / 100;
  const ax = fieldBox(a.page, 'position', 0);
  await ax.click();
  await ax.fill('');
  await ax.pressSequentially(String(newX), { delay: 60 });
  await ax.press('Tab'); // to the next box, as in any form; the value is final

  await waitFor(async () => (await fieldBox(b.page, 'position', 0).inputValue()) === String(newX),
    { timeoutMs: 15000, what: `B's position x field to follow to ${newX}` });
  const bScene = (await pageState(b.page)).scene.models.find((m) => m.id === 'm3');
  assert.deepEqual(bScene.position, [newX, start[1], start[2]]);
  const bAfter = await stillPicture(b.page);
  assert.ok(pictureDifference(bBefore, bAfter) > 1, 'B\'s picture changed');
  assert.equal(await bColor.inputValue(), '#ff00', 'B\'s half-typed colour is still there');
  await b.page.screenshot({ path: path.join(artifactDir, 'roomcast-constructor-follow.png') });

  // Both stay in step with the server's own count of ops.
  const sa = await pageState(a.page);
  const sb = await pageState(b.page);
  assert.equal(sa.opSeq, sb.opSeq);
  assert.deepEqual(sa.scene.models, sb.scene.models);
  assert.deepEqual(a.consoleErrors, []);
  assert.deepEqual(b.consoleErrors, []);
  await a.context.close();
  await b.context.close();
});

// A unit cube with a material library, and one OBJ that does not load.
const MTL = 'newmtl paint\nKd 0.9 0.2 0.2\n';
const OBJ = ['mtllib box.mtl', 'usemtl paint',
  'v 0 0 0', 'v 1 0 0', 'v 1 1 0', 'v 0 1 0', 'v 0 0 1', 'v 1 0 1', 'v 1 1 1', 'v 0 1 1',
  'f 1 4 3 2', 'f 5 6 7 8', 'f 1 2 6 5', 'f 2 3 7 6', 'f 3 4 8 7', 'f 4 1 5 8', ''].join('\n');
const BAD_OBJ = 'v 0 0 0\nf 1 2 3\n';

test('uploaded files are listed with their results, and a model is placed from them', { timeout: 120000 }, async () => {
  const { context, page, consoleErrors } = await openPage(server.editor);
  await enterConstructor(page);
  const files = [
    { name: 'box.obj', mimeType: 'text/plain', buffer: Buffer.from(OBJ) },
    { name: 'box.mtl', mimeType: 'text/plain', buffer: Buffer.from(MTL) },
    { name: 'broken.obj', mimeType: 'text/plain', buffer: Buffer.from(BAD_OBJ) },
  ];
  await page.locator('#upload-files').setInputFiles(files);
  const lines = page.locator('#uploads li');
  await waitFor(async () => (await lines.count()) === 3 && (await page.locator('#uploads li.pending').count()) === 0,
    { timeoutMs: 20000, what: 'three upload results' });
  const texts = await lines.allTextContents();
  // The material library went first, so the OBJ found it.
  assert.match(texts[0], /^box\.mtl: stored as assets\/uploads\/box\.mtl/);
  assert.match(texts[1], /^box\.obj: stored as assets\/uploads\/box\.obj/);
  assert.match(texts[2], /^broken\.obj: .*\S/);
  assert.ok(await page.locator('#uploads li.failed').count() === 1, 'the broken OBJ failed');
  // The list was read again and offers the new model.
  await waitFor(() => page.locator('#asset-models').inputValue().then((v) => v === 'assets/uploads/box.obj'),
    { timeoutMs: 10000, what: 'the model list to offer the upload' });

  await page.locator('#add-model').click();
  const s = await waitFor(async () => {
    const st = await pageState(page);
    return st.lastApplied?.op?.op === 'add_model' && st.selection === st.lastApplied.op.id ? st : null;
  }, { timeoutMs: 20000, what: 'the uploaded model added and selected' });
  assert.equal(s.lastApplied.op.asset, 'assets/uploads/box.obj');
  assert.ok(s.lastApplied.op.position.every(Number.isFinite));

  // The same files dropped on the page: stored already, and it says so.
  await page.evaluate(({ obj }) => {
    const dt = new DataTransfer();
    dt.items.add(new File([obj], 'box.obj', { type: 'text/plain' }));
    const target = document.getElementById('view');
    for (const type of ['dragenter', 'dragover', 'drop']) {
      target.dispatchEvent(new DragEvent(type, { bubbles: true, cancelable: true, dataTransfer: dt }));
    }
  }, { obj: OBJ });
  await waitFor(async () => /box\.obj: .*(exist|conflict)/i.test((await lines.allTextContents()).join('\n')),
    { timeoutMs: 20000, what: 'the dropped duplicate to be refused in words' });
  assert.equal(await page.locator('#drop').isVisible(), false, 'the drop shade is gone');

  // The browser reports the refused uploads' HTTP statuses; nothing else.
  const unexpected = consoleErrors.filter((e) => !/Failed to load resource.*(409|422)/.test(e));
  assert.deepEqual(unexpected, []);
  await context.close();
});

test('save as: everyone is told, or the server says it cannot yet', { timeout: 90000 }, async (t) => {
  const a = await openPage(server.editor);
  const b = await openPage(server.editor);
  await enterConstructor(a.page);
  await a.page.locator('#panel summary', { hasText: 'Level' }).click();
  await a.page.locator('#level-name').fill('saved-by-test');
  await a.page.locator('#level-save-as').click();
  const outcome = await waitFor(async () => {
    const s = await pageState(a.page);
    if (s.lastApplied?.op?.op === 'save_level') return 'saved';
    if (s.errors['level.save-as']) return 'refused';
    return null;
  }, { timeoutMs: 15000, what: 'the save to be applied or refused' });
  if (outcome === 'refused') {
    const text = await a.page.locator('[data-error-for="level.save-as"]').textContent();
    assert.ok(await a.page.locator('[data-error-for="level.save-as"]').isVisible());
    t.skip(`this server cannot save yet: "${text}" (shown beside Save as)`);
  } else {
    for (const p of [a.page, b.page]) {
      await waitFor(() => p.locator('#notices').textContent().then((x) => /saved as saved-by-test/.test(x)),
        { timeoutMs: 10000, what: 'the "saved as" notice' });
    }
    const token = new URLSearchParams(new URL(server.editor).hash.slice(1)).get('token');
    const levelsList = await a.page.evaluate((t) => fetch('/api/levels', { headers: { Authorization: `Bearer ${t}` } })
      .then((r) => r.json()), token);
    assert.ok(levelsList.levels.some((l) => l.name === 'saved-by-test'));

    // Loading a level replaces the scene for everyone and clears selections.
    await enterConstructor(b.page);
    await selectInOutliner(b.page, 'm3');
    const opSeq = (await pageState(b.page)).opSeq;
    await waitFor(() => a.page.locator('#level-select option[value="default"]').count().then((n) => n === 1),
      { timeoutMs: 10000, what: 'the level list to offer default' });
    await a.page.locator('#level-select').selectOption('default');
    // With someone else in the session the page asks first (docs/page.md "Level").
    const asked = new Promise((resolve) => a.page.once('dialog', (d) => { resolve(d.message()); d.accept(); }));
    await a.page.locator('#level-load').click();
    assert.match(await asked, /moved to its spawn/);
    for (const p of [a.page, b.page]) {
      const s = await waitFor(async () => {
        const st = await pageState(p);
        return st.lastApplied?.op?.op === 'load_level' ? st : null;
      }, { timeoutMs: 20000, what: 'the load to be applied' });
      assert.equal(s.selection, null);
      assert.ok(s.opSeq > opSeq);
      assert.deepEqual(s.scene.models.map((m) => m.id), s.lastApplied.op.scene.models.map((m) => m.id));
      await waitFor(() => p.locator('#notices').textContent().then((x) => /loaded default/.test(x)),
        { timeoutMs: 10000, what: 'the "loaded" notice' });
    }
    assert.match(await b.page.locator('#inspector').textContent(), /Nothing selected/);
  }
  // A bad name never reaches the server.
  await a.page.locator('#level-name').fill('no spaces');
  await a.page.locator('#level-save-as').click();
  assert.match(await a.page.locator('[data-error-for="level.save-as"]').textContent(), /A-Z/);
  assert.deepEqual(a.consoleErrors, []);
  await a.context.close();
  await b.context.close();
});

test('a viewer cannot switch to constructor mode and is told why', { timeout: 60000 }, async () => {
  const { context, page, consoleErrors } = await openPage(server.viewer);
  const button = page.locator('#mode');
  await waitFor(async () => (await pageState(page)).role === 'viewer', { what: 'the viewer role' });
  assert.equal(await button.isDisabled(), true);
  assert.equal(await button.textContent(), 'View only');
  assert.match(await button.getAttribute('title'), /only lets you watch/);
  await page.locator('#view').focus();
  await page.keyboard.press('Tab');
  await waitFor(() => page.locator('#notices').textContent().then((x) => /only lets you watch/.test(x)),
    { timeoutMs: 5000, what: 'a notice saying why' });
  const s = await pageState(page);
  assert.equal(s.mode, 'walk');
  assert.equal(await page.locator('#panel').isVisible(), false);
  assert.ok(s.scene.models.length > 0, 'a viewer keeps the scene too');
  assert.deepEqual(consoleErrors, []);
  await context.close();
});
