// Several objects at once through the real server: Shift-click in the
// outliner selects three, Duplicate copies them one snap grid step along x
// (the step set beside Snap) as one batch (the copies selected), one Ctrl+Z removes all three copies; x typed
// in the inspector lines two selected models up at that x in one batch; a
// value typed in a field holds an edit lock that a second page's outliner
// shows.

import assert from 'node:assert/strict';
import { test } from 'node:test';
import { openConstructorPage, pageState, stillServerAndBrowser, waitFor } from './harness.mjs';

const ctx = stillServerAndBrowser();

const openConstructor = (link) => openConstructorPage(ctx.browser, link);

const row = (page, id) => page.locator(`#outliner [data-id="${id}"]`);

test('three selected objects are duplicated as one batch and one undo removes the copies', { timeout: 120000 }, async () => {
  const { context, page, consoleErrors } = await openConstructor(ctx.server.editor);
  const scene = (await pageState(page)).scene;
  const picks = [scene.models[0].id, scene.models[1].id, scene.lights[0].id];
  await row(page, picks[0]).click();
  await row(page, picks[1]).click({ modifiers: ['Shift'] });
  await row(page, picks[2]).click({ modifiers: ['Control'] });
  const chosen = await waitFor(async () => {
    const s = await pageState(page);
    return s.selections.length === 3 ? s : null;
  }, { timeoutMs: 5000, what: 'three objects selected' });
  assert.deepEqual(chosen.selections, picks);
  assert.equal(chosen.selection, picks[0]);
  for (const id of picks) assert.ok(await row(page, id).evaluate((r) => r.classList.contains('selected')));
  const counts = { models: scene.models.length, lights: scene.lights.length };
  // The default grid is 0.25 m; set to 0.5, it is the copies' step.
  assert.equal((await pageState(page)).handles.snap.grid, 0.25);
  await page.locator('#snap-grid').fill('0.5');
  await page.locator('#snap-grid').press('Enter');
  await waitFor(async () => (await pageState(page)).handles.snap.grid === 0.5, { timeoutMs: 5000, what: 'grid 0.5' });

  await page.locator('#view').focus();
  await page.keyboard.press('Control+d');
  const copied = await waitFor(async () => {
    const s = await pageState(page);
    return s.lastApplied?.op?.op === 'batch' && s.lastApplied.by === s.clientId &&
      s.selections.length === 3 && !s.selections.includes(picks[0]) ? s : null;
  }, { timeoutMs: 10000, what: 'the duplicate applied and the copies selected' });
  assert.equal(copied.scene.models.length, counts.models + 2);
  assert.equal(copied.scene.lights.length, counts.lights + 1);
  const members = copied.lastApplied.op.ops;
  assert.deepEqual(members.map((m) => m.id), copied.selections);
  const find = (s, id) => [...s.models, ...s.lights].find((o) => o.id === id);
  picks.forEach((id, i) => {
    const original = find(scene, id);
    const copy = find(copied.scene, members[i].id);
    assert.deepEqual(copy.position, [original.position[0] + 0.5, original.position[1], original.position[2]],
      `the copy of ${id} is one grid step along x`);
  });

  await page.keyboard.press('Control+z');
  const undone = await waitFor(async () => {
    const s = await pageState(page);
    return s.scene.models.length === counts.models && s.scene.lights.length === counts.lights ? s : null;
  }, { timeoutMs: 10000, what: 'one undo to remove all three copies' });
  assert.equal(undone.lastApplied.op.op, 'batch');
  assert.deepEqual(undone.selections, [], 'the removed copies are no longer selected');
  assert.deepEqual(consoleErrors, []);
  await context.close();
});

test('a value typed in a field locks the object, and a second page shows who holds it', { timeout: 120000 }, async () => {
  const ann = await openConstructor(ctx.server.editor);
  const bob = await openConstructor(ctx.server.editor);
  const annState = await pageState(ann.page);
  const id = annState.scene.models[0].id;
  await row(ann.page, id).click();
  await waitFor(async () => (await pageState(ann.page)).selection === id, { timeoutMs: 5000, what: `${id} selected` });
  const x = ann.page.locator('#inspector [data-field="position"] input[type=text]').first();
  await x.click();
  await x.fill(String(annState.scene.models[0].position[0] + 0.5));
  const lock = row(bob.page, id).locator('.row-lock');
  await waitFor(async () => /\S/.test(await lock.textContent()), { timeoutMs: 10000, what: 'the lock in the second outliner' });
  const shown = await lock.textContent();
  const people = (await pageState(bob.page)).people;
  const name = people.find((p) => p.id === annState.clientId)?.name;
  assert.ok(name && shown.includes(name), `"${shown}" names ${name}`);
  // Leaving the field releases it.
  await ann.page.locator('#view').focus();
  await waitFor(async () => (await lock.textContent()) === '', { timeoutMs: 10000, what: 'the lock released' });
  assert.deepEqual(ann.consoleErrors, []);
  assert.deepEqual(bob.consoleErrors, []);
  await ann.context.close();
  await bob.context.close();
});

test('x typed in the inspector moves every selected model to that x and leaves their y and z', { timeout: 120000 }, async () => {
  const { context, page, consoleErrors } = await openConstructor(ctx.server.editor);
  const scene = (await pageState(page)).scene;
  const [a, b] = [scene.models[2], scene.models[3]];
  await row(page, a.id).click();
  await row(page, b.id).click({ modifiers: ['Shift'] });
  await waitFor(async () => (await pageState(page)).selections.length === 2, { timeoutMs: 5000, what: 'two selected' });
  const x = page.locator('#inspector [data-field="position"] input[type=text]').first();
  const newX = Math.round((a.position[0] + 0.75) * 100) / 100;
  await x.click();
  await x.fill(String(newX));
  await x.press('Enter');
  const moved = await waitFor(async () => {
    const s = await pageState(page);
    const [ma, mb] = [a.id, b.id].map((id) => s.scene.models.find((m) => m.id === id));
    return ma.position[0] === newX && mb.position[0] === newX ? { s, ma, mb } : null;
  }, { timeoutMs: 10000, what: `both models at x = ${newX}` });
  assert.deepEqual(moved.ma.position.slice(1), a.position.slice(1));
  assert.deepEqual(moved.mb.position.slice(1), b.position.slice(1), 'the second keeps its own y and z');
  assert.equal(moved.s.lastApplied.op.op, 'batch');
  assert.deepEqual(consoleErrors, []);
  await context.close();
});
