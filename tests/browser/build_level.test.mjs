// A small level built from an empty one with the page alone, as a new user
// would: New, three models from the asset list, named, two of them grouped
// and the group moved as one by its handles, the group framed and orbited,
// a copy of it pasted into a second session in another tab, the spawn set
// here, shadows on, saved; a reload shows the same level, "Restore to here"
// in the history brings back the level as it was before the group, and one
// undo takes the restore away again.

import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';
import {
  altDragAcross, distance, dragThrough, handleView, openConstructorTab, pageState, settledCamera, stillServerAndBrowser, waitFor,
} from './harness.mjs';

const ADMIN = 'build-level-test-admin-token';
const ctx = stillServerAndBrowser(['--admin-token', ADMIN]);

const row = (page, id) => page.locator(`#outliner [data-id="${id}"]`);
const field = (page, name) => page.locator(`#inspector [data-field="${name}"]`);
const model = (state, id) => state.scene.models.find((m) => m.id === id);

// The page's state once its last applied op is one of its own that `is` accepts.
const appliedMine = (page, is, what) => waitFor(async () => {
  const s = await pageState(page);
  return s.lastApplied && s.lastApplied.by === s.clientId && is(s.lastApplied.op, s) ? s : null;
}, { timeoutMs: 20000, what });

async function addModel(page, asset, x) {
  await page.locator('#asset-models').selectOption(asset);
  await page.locator('#add-model').click();
  const added = await appliedMine(page, (op, s) => op.op === 'add_model' && op.asset === asset && s.selection === op.id,
    `${asset} added and selected`);
  const id = added.selection;
  const xField = field(page, 'position').locator('input[type=text]').first();
  await xField.fill(String(x));
  await xField.press('Enter');
  await appliedMine(page, (op) => op.op === 'update_model' && op.id === id && op.position[0] === x, `${id} at x ${x}`);
  return id;
}

async function rename(page, id, name) {
  await row(page, id).dblclick();
  const box = page.locator('#outliner .row-rename');
  await box.fill(name);
  await box.press('Enter');
  await appliedMine(page, (op) => op.id === id && op.name === name, `${id} named ${name}`);
}

const centreOf = (models) => [0, 1, 2].map((k) => models.reduce((sum, m) => sum + m.position[k], 0) / models.length);

test('a level built from an empty one with the page alone, saved, reloaded, restored from the history', { timeout: 300000 }, async () => {
  const context = await ctx.browser.newContext({ viewport: { width: 1100, height: 620 } });
  const ann = await openConstructorTab(context, `${ctx.server.editor}&name=Ann`);
  const { page } = ann;

  // New: a floor, a light and the sun, saved as "workshop".
  await page.locator('details.section:has(#level-new) summary').click();
  await page.locator('#level-name').fill('workshop');
  await page.locator('#level-new').click();
  const fresh = await appliedMine(page, (op) => op.op === 'save_level', 'the new level saved');
  assert.equal(fresh.scene.models.length, 1);

  // Three models from the asset list, spread along x, each named.
  const crate = await addModel(page, 'assets/crate.obj', -1.5);
  const barrel = await addModel(page, 'assets/barrel.obj', 0);
  const table = await addModel(page, 'assets/table.obj', 1.5);
  await rename(page, crate, 'crate');
  await rename(page, barrel, 'barrel');
  await rename(page, table, 'table');
  const beforeGroup = await pageState(page);

  // The crate and the barrel as one group, selected whole from its folder.
  await row(page, crate).click();
  await row(page, barrel).click({ modifiers: ['Shift'] });
  await page.locator('#view').focus();
  await page.keyboard.press('Control+g');
  const grouped = await appliedMine(page, (op) => op.op === 'group', 'the group op');
  const group = grouped.lastApplied.op.group;
  await page.locator(`#outliner button[data-group="${group}"]`).focus();
  await page.keyboard.press('Enter');
  await waitFor(async () => (await pageState(page)).selections.join() === [crate, barrel].join(),
    { timeoutMs: 5000, what: 'the group selected' });

  // Framed (F), then orbited about it at the same distance (Alt+drag).
  await page.locator('#view').focus();
  const start = (await pageState(page)).camera;
  await page.keyboard.press('f');
  const framed = await settledCamera(page, start);
  const centre = centreOf([model(grouped, crate), model(grouped, barrel)]);
  await altDragAcross(page, 8, 15);
  const orbited = await settledCamera(page, framed);
  assert.ok(Math.abs(distance(orbited.position, centre) - distance(framed.position, centre)) < 0.15,
    'the orbit keeps its distance from the group');

  // The group moved as one: its X arrow dragged half a metre.
  const view = await handleView(page, centre);
  const [x, y, z] = centre;
  const L = view.length;
  await dragThrough(page, view, [x + L / 3, y, z], [1, 2, 3, 4].map((k) => [x + L / 3 + k / 8, y, z]), { pauseMs: 60 });
  const moved = await waitFor(async () => {
    const s = await pageState(page);
    return !s.handles.dragging && [crate, barrel].every((id) => model(s, id).position[0] !== model(grouped, id).position[0]) &&
      s.lastApplied?.by === s.clientId ? s : null;
  }, { timeoutMs: 15000, what: 'the group moved' });
  const dx = [crate, barrel].map((id) => model(moved, id).position[0] - model(grouped, id).position[0]);
  assert.ok(Math.abs(dx[0] - dx[1]) < 1e-6 && dx[0] > 0.1, `both moved by one dx (${dx})`);
  assert.equal(model(moved, table).position[0], 1.5, 'the table, not in the group, stayed');

  // A copy of the group pasted into a second session in another tab.
  await page.locator('#view').focus();
  await page.keyboard.press('Control+c');
  const made = await fetch(new URL('/api/sessions', ctx.server.base), {
    method: 'POST', headers: { Authorization: `Bearer ${ADMIN}` }, body: JSON.stringify({ level: 'default' }),
  });
  assert.equal(made.status, 201);
  const other = await openConstructorTab(context, (await made.json()).editor_link);
  const otherBox = await other.page.locator('#view').boundingBox();
  await other.page.mouse.move(otherBox.x + otherBox.width / 2, otherBox.y + otherBox.height * 0.75);
  await other.page.locator('#view').focus();
  await other.page.keyboard.press('Control+v');
  const pasted = await appliedMine(other.page, (op) => op.op === 'batch', 'the paste in the second session');
  const copies = pasted.lastApplied.op.ops;
  assert.deepEqual(copies.map((o) => o.asset), ['assets/crate.obj', 'assets/barrel.obj']);
  assert.deepEqual(copies.map((o) => o.name), ['crate', 'barrel']);
  assert.ok(Math.abs((copies[1].position[0] - copies[0].position[0]) -
    (model(moved, barrel).position[0] - model(moved, crate).position[0])) < 0.002, 'the copies keep their offset');

  // The spawn here and shadows on, from the Level entry; then saved.
  await row(page, 'level').click();
  const cam = await settledCamera(page);
  await page.locator('[data-action="spawn-here"]').click();
  const spawned = await appliedMine(page, (op) => op.op === 'set_level' && op.spawn, 'the spawn set');
  for (let i = 0; i < 3; i++) assert.ok(Math.abs(spawned.scene.spawn.position[i] - cam.position[i]) < 0.01, 'the spawn is the camera');
  await field(page, 'shadows').locator('input[type=checkbox]').check();
  await appliedMine(page, (op) => op.op === 'set_level' && op.shadows === true, 'shadows on');
  await page.locator('#level-save').click();
  const saved = await appliedMine(page, (op) => op.op === 'save_level', 'the level saved');
  const file = JSON.parse(fs.readFileSync(path.join(ctx.levels.dir, 'workshop.json'), 'utf8'));
  assert.equal(file.shadows, true);
  assert.deepEqual(file.models.slice(1).map((m) => m.name), ['crate', 'barrel', 'table']);
  assert.deepEqual(file.models.filter((m) => m.group === group).map((m) => m.name), ['crate', 'barrel']);

  // A reload shows the same level.
  const shape = (s) => ({
    name: s.scene.name, shadows: s.scene.shadows, spawn: s.scene.spawn,
    models: s.scene.models.map((m) => [m.asset, m.name || '', m.group || '', m.position]),
  });
  await page.reload();
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0, { timeoutMs: 30000, what: 'a frame after the reload' });
  assert.deepEqual(shape(await pageState(page)), shape(saved));
  await page.locator('#view').focus();
  await page.keyboard.press('Tab');
  await waitFor(async () => (await pageState(page)).mode === 'construct', { timeoutMs: 5000, what: 'constructor mode again' });

  // Restore to the op before the group: no group, the crate and barrel
  // where they stood, no shadows; one undo takes the restore away.
  await page.locator('#history summary').click();
  const target = page.locator(`#history-list [data-op-seq="${beforeGroup.opSeq}"] .history-restore`);
  await waitFor(async () => {
    if (await target.count()) return true;
    const more = page.locator('#history-more');
    if (await more.isVisible()) await more.click();
    return false;
  }, { timeoutMs: 20000, what: 'the entry before the group in the history' });
  await target.focus();
  await page.keyboard.press('Enter');
  const restored = await appliedMine(page, (op) => op.restore_to === beforeGroup.opSeq, 'the restore');
  assert.deepEqual(shape(restored).models, shape(beforeGroup).models);
  assert.ok(!restored.scene.shadows, 'shadows off again, as they were');
  await page.locator('#view').focus();
  await page.keyboard.press('Control+z');
  await waitFor(async () => {
    const s = await pageState(page);
    return s.scene.shadows === true && s.scene.models.filter((m) => m.group === group).length === 2 ? s : null;
  }, { timeoutMs: 15000, what: 'one undo to take the restore away' });

  assert.deepEqual([...ann.consoleErrors, ...other.consoleErrors], []);
  await context.close();
});
