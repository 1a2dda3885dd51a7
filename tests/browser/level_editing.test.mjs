// The level's own fields and names from the page, through the real server:
// the Level entry of the outliner and its inspector (field of view, shadows,
// set spawn here), a model renamed in the outliner and shown in the
// inspector, and "New" making a level of a floor, a light and the sun,
// saved under the name typed, that one undo takes back; the unsaved marker
// on every page, and a load or a save over another level asking first.

import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';
import { openConstructorPage, pageState, settledCamera, stillServerAndBrowser, waitFor } from './harness.mjs';

const ctx = stillServerAndBrowser();
const openConstructor = (link) => openConstructorPage(ctx.browser, link);

const field = (page, name) => page.locator(`#inspector [data-field="${name}"]`);

test('the Level entry sets the field of view, shadows and the spawn for everyone', { timeout: 120000 }, async () => {
  const ann = await openConstructor(ctx.server.editor);
  const bob = await openConstructor(ctx.server.editor);
  await ann.page.locator('#outliner [data-id="level"]').click();
  await waitFor(() => ann.page.locator('#inspector .inspector-title').textContent().then((t) => t.includes('Level')),
    { timeoutMs: 5000, what: 'the inspector to show the level' });
  assert.equal(await field(ann.page, 'name').locator('input').inputValue(), 'default');

  const fov = field(ann.page, 'fov').locator('input[type=text]');
  await fov.fill('72');
  await fov.press('Enter');
  await waitFor(async () => (await pageState(bob.page)).scene.fov === 72, { timeoutMs: 10000, what: 'Bob to see fov 72' });

  await field(ann.page, 'shadows').locator('input[type=checkbox]').check();
  await waitFor(async () => (await pageState(bob.page)).scene.shadows === true, { timeoutMs: 10000, what: 'Bob to see shadows on' });

  // Walk a little, then take the camera as the spawn.
  await ann.page.locator('#view').focus();
  await ann.page.keyboard.down('KeyA');
  await ann.page.waitForTimeout(400);
  await ann.page.keyboard.up('KeyA');
  const cam = await settledCamera(ann.page);
  await ann.page.locator('[data-action="spawn-here"]').click();
  // Until Bob's scene has it: an earlier set_level's "applied" (the shadows
  // above) may be the last Bob saw when the first look comes, on a loaded machine.
  const near = (p) => p && [0, 1, 2].every((i) => Math.abs(p[i] - cam.position[i]) < 0.01);
  await waitFor(async () => {
    const st = await pageState(bob.page);
    return st.lastApplied?.op?.op === 'set_level' && near(st.scene.spawn?.position) ? st : null;
  }, { timeoutMs: 10000, what: `Bob to see the spawn at the camera, ${cam.position}` });
  assert.ok(await field(ann.page, 'spawn').textContent().then((t) => t.includes('yaw')), 'the inspector shows the spawn');

  // Renamed in the outliner, shown in the other page's outliner and inspector.
  await ann.page.locator('#outliner [data-id="m2"]').dblclick();
  const box = ann.page.locator('#outliner .row-rename');
  await box.fill('left column');
  await box.press('Enter');
  await waitFor(async () => (await bob.page.locator('#outliner [data-id="m2"] .row-name').textContent()) === 'left column',
    { timeoutMs: 10000, what: 'Bob\'s outliner to show the name' });
  await bob.page.locator('#outliner [data-id="m2"]').click();
  await waitFor(async () => (await field(bob.page, 'name').locator('input').inputValue()) === 'left column',
    { timeoutMs: 5000, what: 'Bob\'s inspector to show the name' });
  assert.deepEqual([...ann.consoleErrors, ...bob.consoleErrors], []);
  await ann.context.close();
  await bob.context.close();
});

test('New makes a level of a floor, a light and the sun, saved by name; one undo brings the old one back', { timeout: 120000 }, async () => {
  const { context, page, consoleErrors } = await openConstructor(ctx.server.editor);
  const before = (await pageState(page)).scene;
  await page.locator('details.section:has(#level-new) summary').click();
  await page.locator('#level-name').fill('blank');
  await page.locator('#level-new').click();
  const made = await waitFor(async () => {
    const st = await pageState(page);
    return st.lastApplied?.op?.op === 'save_level' ? st : null;
  }, { timeoutMs: 20000, what: 'the new level saved' });
  assert.equal(made.scene.models.length, 1);
  assert.equal(made.scene.models[0].name, 'floor');
  assert.equal(made.scene.lights.length, 1);
  assert.equal(made.scene.sprites.length, 0);
  assert.ok(made.scene.sun);
  assert.equal(made.scene.name, 'blank');
  const file = JSON.parse(fs.readFileSync(path.join(ctx.levels.dir, 'blank.json'), 'utf8'));
  assert.equal(file.models.length, 1);
  assert.equal(await page.locator('#outliner [data-id="level"] .row-detail').textContent(), 'blank');

  await page.locator('#view').focus();
  await page.keyboard.press('Control+z');
  const undone = await waitFor(async () => {
    const st = await pageState(page);
    return st.scene.models.length === before.models.length ? st : null;
  }, { timeoutMs: 10000, what: 'the undo to bring the old level back' });
  assert.equal(undone.scene.lights.length, before.lights.length);
  assert.deepEqual(consoleErrors, []);
  await context.close();
});

test('unsaved changes are marked on every page; a load and a save over another level ask first', { timeout: 120000 }, async () => {
  const ann = await openConstructor(`${ctx.server.editor}&name=Ann`);
  const bob = await openConstructor(`${ctx.server.editor}&name=Bob`);
  await ann.page.locator('#outliner [data-id="ambient"]').click();
  const ambient = field(ann.page, 'ambient').locator('input[type=text]');
  await ambient.fill('0.31');
  await ambient.press('Enter');
  for (const p of [ann.page, bob.page]) {
    await waitFor(() => p.locator('#unsaved').isVisible(), { timeoutMs: 10000, what: 'the unsaved marker' });
  }

  // A save as another level's name asks; yes replaces it.
  const dialogs = [];
  let answer = false;
  ann.page.on('dialog', (d) => { dialogs.push(d.message()); if (answer) d.accept(); else d.dismiss(); });
  await ann.page.locator('details.section:has(#level-new) summary').click();
  fs.copyFileSync(path.join(ctx.levels.dir, 'default.json'), path.join(ctx.levels.dir, 'other.json'));
  await ann.page.locator('#level-name').fill('other');
  answer = true;
  await ann.page.locator('#level-save-as').click();
  await waitFor(async () => (await pageState(bob.page)).lastApplied?.op?.op === 'save_level',
    { timeoutMs: 10000, what: 'the save over other' });
  assert.match(dialogs.at(-1), /A level named other exists/);
  await waitFor(async () => !(await bob.page.locator('#unsaved').isVisible()), { timeoutMs: 10000, what: 'the marker gone' });

  // A load with Bob in the session names him; no leaves the level alone.
  answer = false;
  await ann.page.locator('#level-select').selectOption('default');
  await ann.page.locator('#level-load').click();
  await waitFor(() => dialogs.length === 2, { timeoutMs: 5000, what: 'the load to ask' });
  assert.match(dialogs[1], /moved to its spawn: (.*, )?Bob\b/);  // pages of other tests may not be gone yet
  await ann.page.waitForTimeout(500);
  assert.notEqual((await pageState(bob.page)).lastApplied?.op?.op, 'load_level');
  answer = true;
  await ann.page.locator('#level-load').click();
  await waitFor(async () => (await pageState(bob.page)).lastApplied?.op?.op === 'load_level',
    { timeoutMs: 10000, what: 'the load once agreed' });
  await ann.context.close();
  await bob.context.close();
});
