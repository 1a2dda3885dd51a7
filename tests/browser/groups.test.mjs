// Groups, hiding, freezing, copy and paste on the real page and server:
// two models grouped with Ctrl+G show as one folder whose head selects both;
// H sends this page's hidden set; a freeze toggle pressed from the keyboard
// freezes the object for everyone; two models copied with Ctrl+C in one
// session's page are pasted with Ctrl+V in another session's page (another
// tab) at the surface under the pointer, their offset kept, as one batch; a
// paste naming an asset the levels folder lacks is refused naming it.

import assert from 'node:assert/strict';
import { test } from 'node:test';
import {
  openConstructorTab, pageState, projectPoint, stillServerAndBrowser, waitFor,
} from './harness.mjs';

const ADMIN = 'groups-test-admin-token';
const ctx = stillServerAndBrowser(['--admin-token', ADMIN]);

const row = (page, id) => page.locator(`#outliner [data-id="${id}"]`);

const openTab = openConstructorTab;

async function selectTwo(page, a, b) {
  await row(page, a).click();
  await row(page, b).click({ modifiers: ['Shift'] });
  await waitFor(async () => (await pageState(page)).selections.length === 2, { timeoutMs: 5000, what: 'two selected' });
}

// Moves the mouse over the view at (u, v) of it (0..1) and gives it the
// keyboard; the frame pixel there.
async function pointAt(page, u, v) {
  const box = await page.locator('#view').boundingBox();
  await page.mouse.move(box.x + u * box.width, box.y + v * box.height);
  await page.locator('#view').focus();
  const size = await page.evaluate(() => ({ width: document.getElementById('view').width, height: document.getElementById('view').height }));
  return { x: u * size.width, y: v * size.height, ...size };
}

async function newSession() {
  const res = await fetch(new URL('/api/sessions', ctx.server.base), {
    method: 'POST', headers: { Authorization: `Bearer ${ADMIN}` }, body: JSON.stringify({ level: 'default' }),
  });
  assert.equal(res.status, 201);
  return (await res.json()).editor_link;
}

test('Ctrl+G groups two models into one folder, H hides them here only, a freeze toggle freezes', { timeout: 120000 }, async () => {
  const context = await ctx.browser.newContext({ viewport: { width: 1100, height: 620 } });
  const { page, consoleErrors, sent } = await openTab(context, ctx.server.editor);
  const scene = (await pageState(page)).scene;
  const [a, b] = [scene.models[0].id, scene.models[1].id];
  await selectTwo(page, a, b);
  await page.locator('#view').focus();
  await page.keyboard.press('Control+g');
  const grouped = await waitFor(async () => {
    const s = await pageState(page);
    return s.lastApplied?.op?.op === 'group' ? s : null;
  }, { timeoutMs: 10000, what: 'the group op applied' });
  const name = grouped.lastApplied.op.group;
  assert.match(name, /^Group \d+$/);
  assert.deepEqual(grouped.lastApplied.op.ids, [a, b]);
  const folder = page.locator(`#outliner button[data-group="${name}"]`);
  assert.equal(await folder.count(), 1);
  assert.match(await folder.textContent(), /\(2\)/);
  // A member alone, then the folder's head for the whole group.
  await row(page, b).click();
  await waitFor(async () => (await pageState(page)).selections.join() === b, { timeoutMs: 5000, what: `${b} alone` });
  await folder.focus();
  await page.keyboard.press('Enter');
  await waitFor(async () => (await pageState(page)).selections.join() === [a, b].join(), { timeoutMs: 5000, what: 'the group selected' });

  await page.locator('#view').focus();
  await page.keyboard.press('h');
  const hide = await waitFor(() => sent.map((m) => m.message).find((m) => m.type === 'hide'), { timeoutMs: 5000, what: 'a hide message' });
  assert.deepEqual(hide.ids, [a, b]);
  assert.equal(await row(page, a).locator('.row-hide').getAttribute('aria-pressed'), 'true');
  assert.equal((await pageState(page)).lastApplied.op.op, 'group', 'hiding is no edit');

  // The freeze toggle from the keyboard: focused, Enter.
  await row(page, a).locator('.row-freeze').focus();
  await page.keyboard.press('Enter');
  const frozen = await waitFor(async () => {
    const s = await pageState(page);
    return s.lastApplied?.op?.op === 'update_model' && s.lastApplied.op.frozen === true ? s : null;
  }, { timeoutMs: 10000, what: 'the model frozen' });
  assert.equal(frozen.lastApplied.op.id, a);
  assert.equal(await row(page, a).locator('.row-freeze').getAttribute('aria-pressed'), 'true');
  // The inspector shows the group and the freeze, and its group field regroups.
  await row(page, a).click();
  const fieldOf = (key) => page.locator(`#inspector [data-field="${key}"]`);
  await waitFor(() => fieldOf('frozen').locator('input[type=checkbox]').isChecked(), { timeoutMs: 5000, what: 'frozen in the inspector' });
  assert.equal(await fieldOf('group').locator('input').inputValue(), name);
  await fieldOf('group').locator('input').fill('Shelf');
  await fieldOf('group').locator('input').press('Enter');
  await waitFor(async () => (await pageState(page)).scene.models.find((m) => m.id === a)?.group === 'Shelf',
    { timeoutMs: 10000, what: 'the group typed in the inspector' });
  await page.locator('#view').focus();
  await page.keyboard.press('Control+z');
  await waitFor(async () => (await pageState(page)).scene.models.find((m) => m.id === a)?.group === name,
    { timeoutMs: 10000, what: 'the inspector\'s regroup undone' });
  await page.locator('#view').focus();
  await page.keyboard.press('Control+z');
  await waitFor(async () => !(await pageState(page)).scene.models[0].frozen, { timeoutMs: 10000, what: 'the freeze undone' });
  assert.deepEqual(consoleErrors, []);
  await context.close();
});

test('two models copied in one session are pasted in another tab\'s session at the pointer, offset kept', { timeout: 120000 }, async () => {
  const context = await ctx.browser.newContext({ viewport: { width: 1100, height: 620 } });
  const from = await openTab(context, ctx.server.editor);
  const to = await openTab(context, await newSession());
  const scene = (await pageState(from.page)).scene;
  const [a, b] = [scene.models[2], scene.models[3]];
  await selectTwo(from.page, a.id, b.id);
  await from.page.locator('#view').focus();
  await from.page.keyboard.press('Control+c');

  const before = (await pageState(to.page)).scene.models.length;
  const pointer = await pointAt(to.page, 0.5, 0.75);
  await to.page.keyboard.press('Control+v');
  const pasted = await waitFor(async () => {
    const s = await pageState(to.page);
    return s.lastApplied?.op?.op === 'batch' && s.lastApplied.by === s.clientId ? s : null;
  }, { timeoutMs: 15000, what: 'the paste applied in the second session' });
  assert.equal(pasted.scene.models.length, before + 2);
  const [pa, pb] = pasted.lastApplied.op.ops;
  assert.deepEqual([pa.op, pb.op], ['add_model', 'add_model']);
  assert.deepEqual([pa.asset, pb.asset], [a.asset, b.asset]);
  assert.deepEqual(pasted.selections, [pa.id, pb.id], 'the pasted models are selected');
  // Their offset from each other is the copied one.
  for (let i = 0; i < 3; i++) {
    assert.ok(Math.abs((pb.position[i] - pa.position[i]) - (b.position[i] - a.position[i])) < 0.002, `offset[${i}] kept`);
  }
  // Their anchor (middle across, lowest up) is on the surface under the pointer.
  const anchor = [(Math.min(pa.position[0], pb.position[0]) + Math.max(pa.position[0], pb.position[0])) / 2,
    Math.min(pa.position[1], pb.position[1]),
    (Math.min(pa.position[2], pb.position[2]) + Math.max(pa.position[2], pb.position[2])) / 2];
  const shown = projectPoint(pasted.camera, anchor, { width: pointer.width, height: pointer.height, fov: pasted.scene.fov });
  assert.ok(shown && Math.hypot(shown.x - pointer.x, shown.y - pointer.y) < 3,
    `the anchor ${JSON.stringify(anchor)} shows at ${JSON.stringify(shown)}, under the pointer ${JSON.stringify(pointer)}`);
  // One undo takes both away.
  await to.page.keyboard.press('Control+z');
  await waitFor(async () => (await pageState(to.page)).scene.models.length === before, { timeoutMs: 10000, what: 'one undo' });

  // A paste naming an asset the levels folder lacks: refused, naming it.
  const json = JSON.stringify({ format: 'roomcast-objects', version: 1,
    objects: [{ kind: 'model', asset: 'assets/not-here.obj', position: [0, 0, 0] }] });
  await to.page.evaluate((text) => {
    const box = document.createElement('textarea');
    box.id = 'clip-source';
    box.value = text;
    document.body.append(box);
    box.focus();
    box.select();
  }, json);
  await to.page.keyboard.press('Control+c');
  await to.page.evaluate(() => document.getElementById('clip-source').remove());
  await pointAt(to.page, 0.5, 0.75);
  await to.page.keyboard.press('Control+v');
  const refused = await waitFor(async () => (await pageState(to.page)).errors?.paste, { timeoutMs: 10000, what: 'the refusal' });
  assert.match(refused, /assets\/not-here\.obj/);
  assert.equal((await pageState(to.page)).scene.models.length, before, 'nothing was added');
  assert.deepEqual(from.consoleErrors, []);
  assert.deepEqual(to.consoleErrors, []);
  await context.close();
});
