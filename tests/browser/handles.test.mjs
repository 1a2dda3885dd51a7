// Dragging the handles through the real server: the X arrow moves x only, by
// the distance under the pointer; a plane square moves its two axes; a ring
// turns one angle; snapping gives exact multiples; one drag is one undo
// step, and two drags right after each other two; a second browser sees the
// model move during the drag, and its edit of the model then is refused as
// locked by the dragger; a drag of a model someone else holds does not start.

import assert from 'node:assert/strict';
import path from 'node:path';
import { test } from 'node:test';
import {
  artifactDir, canvasProbe, dragThrough, handleView, pageState, pictureDifference, recordSentMessages, sleep,
  stillServerAndBrowser, waitFor,
} from './harness.mjs';

const ctx = stillServerAndBrowser();

async function openPage(link) {
  const context = await ctx.browser.newContext({ viewport: { width: 1100, height: 620 } });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  const sent = recordSentMessages(page);
  await page.goto(link);
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0, { timeoutMs: 30000, what: 'a first frame' });
  return { context, page, errors, sent };
}

async function stillPicture(page) {
  let last = await canvasProbe(page);
  return waitFor(async () => {
    await sleep(300);
    const now = await canvasProbe(page);
    const still = now.width === last.width && pictureDifference(now, last) < 0.01;
    last = now;
    return still ? now : null;
  }, { timeoutMs: 30000, what: 'the picture to hold still' });
}

async function enterConstructor(page) {
  await page.locator('#view').focus();
  await page.keyboard.press('Tab');
  await waitFor(() => page.evaluate(() => {
    const c = document.getElementById('view');
    const v = window.roomcast.view;
    return window.roomcast.mode === 'construct' && c.clientWidth < window.innerWidth &&
      v.width === c.clientWidth && c.width === v.width && c.height === v.height;
  }), { timeoutMs: 30000, what: 'constructor mode with frames the size of the canvas' });
}

const model = (state, id) => state.scene.models.find((m) => m.id === id);

// The inspector's x field of the selected object.
const xField = (page) => page.locator('#inspector [data-field="position"] input[type=text]').first();

// Waits for our drag's last update of `id` to be applied and the drag over.
// The page's scene once the drag is over, `id` changed, and the server has
// applied the last edit the page sent: a drag's throttled updates may still
// be on their way when it ends, and one of them is not its final value.
async function settled({ page, sent }, id, changed) {
  return waitFor(async () => {
    const s = await pageState(page);
    const m = model(s, id);
    if (s.handles.dragging || !m || !changed(m)) return null;
    const last = sent.map((e) => e.message).filter((msg) => msg.type === 'edit' && Number.isInteger(msg.seq)).at(-1);
    const done = !last || (s.lastApplied?.by === s.clientId && s.lastApplied.re >= last.seq);
    return done ? s : null;
  }, { timeoutMs: 10000, what: `${id} changed by the drag, and the page's last edit applied` });
}

test('handles: axis, plane and ring drags, snapping, one undo step, seen live by another browser',
  { timeout: 120000 }, async (t) => {
    const a = await openPage(ctx.server.editor);
    const b = await openPage(ctx.server.editor);
    await enterConstructor(a.page);
    await enterConstructor(b.page);
    // A model under the view's centre, selected.
    await waitFor(() => a.page.locator('#asset-models').inputValue().then((v) => v !== ''),
      { timeoutMs: 10000, what: 'the model list' });
    await a.page.locator('#add-model').click();
    const added = await waitFor(async () => {
      const s = await pageState(a.page);
      return s.lastApplied?.op?.op === 'add_model' && s.selection === s.lastApplied.op.id ? s : null;
    }, { timeoutMs: 10000, what: 'a model added and selected' });
    const id = added.selection;
    // The other page has it selected too, to type in its fields.
    await b.page.locator(`#outliner [data-id="${id}"]`).click();
    await waitFor(async () => (await pageState(b.page)).selection === id, { timeoutMs: 5000, what: 'b selects it' });
    const names = Object.fromEntries((await pageState(b.page)).people.map((p) => [p.id, p.name]));
    const [annId, bobId] = [(await pageState(a.page)).clientId, (await pageState(b.page)).clientId];
    await a.page.locator('#view').focus();
    await stillPicture(a.page);
    await a.page.screenshot({ path: path.join(artifactDir, 'roomcast-handles-translate.png') });

    // The X arrow, dragged 1 m along x while the other browser watches.
    let start = model(await pageState(a.page), id);
    let view = await handleView(a.page, start.position);
    const [x, y, z] = start.position;
    const L = view.length;
    const seenByB = new Set();
    const watch = setInterval(async () => {
      const m = model(await pageState(b.page).catch(() => null) ?? { scene: { models: [] } }, id);
      if (m) seenByB.add(m.position[0]);
    }, 40);
    const route = [1, 2, 3, 4, 5, 6, 7, 8].map((k) => [x + L / 3 + k / 8, y, z]);
    // Halfway, the other page types an x: refused, the model is being dragged.
    const bobTypes = async () => {
      await xField(b.page).fill(String(x + 3));
      await xField(b.page).press('Enter');
      const refusal = await waitFor(async () => (await pageState(b.page)).errors[`${id}.position`],
        { timeoutMs: 10000, what: "b's edit refused" });
      t.diagnostic(`b's edit during the drag: ${refusal}`);
      assert.match(refusal, new RegExp(`being edited by ${names[annId]}`));
    };
    await dragThrough(a.page, view, [x + L / 3, y, z], route, { pauseMs: 60, during: bobTypes });
    clearInterval(watch);
    await b.page.locator('#view').focus();
    let s = await settled(a, id, (m) => m.position[0] !== x);
    let m = model(s, id);
    t.diagnostic(`x arrow: ${x} -> ${m.position[0]}; the other browser saw ${seenByB.size} values of x`);
    assert.ok(Math.abs(m.position[0] - x - 1) < 0.02, `x moved by ${m.position[0] - x}, not 1 m within 2%`);
    assert.ok(Object.is(m.position[1], y) && Object.is(m.position[2], z), 'y and z are bit-identical');
    assert.deepEqual(m.rotation, start.rotation);
    const between = [...seenByB].filter((v) => v > x + 0.05 && v < m.position[0] - 0.05);
    assert.ok(between.length >= 2, `the other browser saw the model on its way (${[...seenByB]})`);
    await waitFor(async () => model(await pageState(b.page), id).position[0] === m.position[0],
      { timeoutMs: 10000, what: 'the other browser to have the final x' });

    // Right after it, the xz plane square: x and z change, y does not.
    const moved = m;
    const [mx, , mz] = moved.position;
    view = await handleView(a.page, moved.position);
    const mid = 0.32 * L;
    await dragThrough(a.page, view, [mx + mid, y, mz + mid], [[mx + mid + 0.5, y, mz + mid + 0.3]]);
    s = await settled(a, id, (mm) => mm.position[0] !== mx);
    m = model(s, id);
    t.diagnostic(`xz square: ${moved.position} -> ${m.position}`);
    assert.ok(Math.abs(m.position[0] - mx - 0.5) < 0.02 && Math.abs(m.position[2] - mz - 0.3) < 0.02);
    assert.ok(Object.is(m.position[1], y), 'y is bit-identical');

    // Each drag held a lock of its own, so each is one undo step: Ctrl+Z
    // puts back the square's drag, a second one the arrow's.
    await a.page.keyboard.press('Control+z');
    s = await settled(a, id, (mm) => mm.position[0] === mx);
    assert.deepEqual(model(s, id).position, moved.position);
    await a.page.keyboard.press('Control+z');
    s = await settled(a, id, (mm) => mm.position[0] === x);
    assert.deepEqual(model(s, id).position, start.position);
    m = model(s, id);
    await stillPicture(a.page);

    // Snap on: the X arrow lands on a multiple of the 0.25 m grid.
    await a.page.locator('#snap').click();
    await a.page.locator('#view').focus();
    start = m;
    view = await handleView(a.page, start.position);
    const [x2, y2, z2] = start.position;
    await dragThrough(a.page, view, [x2 + L / 3, y2, z2], [[x2 + L / 3 + 0.6, y2, z2]]);
    s = await settled(a, id, (mm) => mm.position[0] !== x2);
    m = model(s, id);
    t.diagnostic(`snapped x: ${x2} -> ${m.position[0]}`);
    assert.ok(Number.isInteger(m.position[0] / 0.25), `${m.position[0]} is a multiple of 0.25`);
    assert.ok(Object.is(m.position[1], y2) && Object.is(m.position[2], z2));
    await stillPicture(a.page);

    // E: the rings. The y ring, dragged from -45 to -10 degrees about +y (a
    // point of it no other ring passes), snapped to 15: one angle, a multiple.
    await a.page.keyboard.press('KeyE');
    await waitFor(async () => (await pageState(a.page)).handles.kind === 'rotate', { what: 'rotate handles' });
    await stillPicture(a.page);
    start = m;
    view = await handleView(a.page, start.position);
    const ring = (deg) => {
      const r = (deg * Math.PI) / 180;
      return [start.position[0] + L * Math.cos(r), start.position[1], start.position[2] - L * Math.sin(r)];
    };
    await a.page.screenshot({ path: path.join(artifactDir, 'roomcast-handles-rotate.png') });
    await dragThrough(a.page, view, ring(-45), [ring(-35), ring(-25), ring(-15), ring(-10)]);
    s = await settled(a, id, (mm) => mm.rotation[1] !== start.rotation[1]);
    m = model(s, id);
    t.diagnostic(`y ring: ${start.rotation} -> ${m.rotation}`);
    assert.equal(m.rotation[1], start.rotation[1] + 30, 'turned by 35 degrees, snapped to 30');
    assert.ok(Object.is(m.rotation[0], start.rotation[0]) && Object.is(m.rotation[2], start.rotation[2]));
    assert.deepEqual(m.position, start.position);
    await stillPicture(a.page);

    // While the other page works in a field of the model (and so holds its
    // lock), a drag of its ring does not start and says who holds it.
    await xField(b.page).fill(String(m.position[0] + 0.5));
    await waitFor(async () => (await pageState(a.page)).people.find((p) => p.id === bobId)?.locks?.includes(id),
      { timeoutMs: 10000, what: "b's lock in presence" });
    const turned = await waitFor(async () => {
      const mm = model(await pageState(a.page), id);
      return mm?.position[0] === m.position[0] + 0.5 ? mm : null;
    }, { timeoutMs: 10000, what: "b's x on a's page" });
    await stillPicture(a.page);
    view = await handleView(a.page, turned.position);
    const ring2 = (deg) => {
      const r = (deg * Math.PI) / 180;
      return [turned.position[0] + L * Math.cos(r), turned.position[1], turned.position[2] - L * Math.sin(r)];
    };
    await dragThrough(a.page, view, ring2(-45), [ring2(-35), ring2(-25)]);
    const held = await waitFor(async () => (await pageState(a.page)).errors.handles, { timeoutMs: 5000, what: 'refusal' });
    t.diagnostic(`a's drag of a locked model: ${held}`);
    assert.match(held, new RegExp(`being edited by ${names[bobId]}`));
    await sleep(300);
    assert.deepEqual(model(await pageState(a.page), id).rotation, turned.rotation, 'the drag changed nothing');
    await b.page.locator('#view').focus();

    assert.deepEqual(a.errors, []);
    assert.deepEqual(b.errors, []);
    await a.context.close();
    await b.context.close();
  });

test('handles of three selected models move all three as one batch per update, one undo step',
  { timeout: 120000 }, async (t) => {
    const a = await openPage(ctx.server.editor);
    await enterConstructor(a.page);
    const { sent } = a;
    await waitFor(() => a.page.locator('#asset-models').inputValue().then((v) => v !== ''),
      { timeoutMs: 10000, what: 'the model list' });
    await a.page.locator('#add-model').click();
    const first = await waitFor(async () => {
      const s = await pageState(a.page);
      return s.lastApplied?.op?.op === 'add_model' && s.selection === s.lastApplied.op.id ? s.selection : null;
    }, { timeoutMs: 10000, what: 'a model added and selected' });
    // Two copies, each of the one before.
    const ids = [first];
    for (let k = 0; k < 2; k += 1) {
      await a.page.locator('#view').focus();
      await a.page.keyboard.press('Control+d');
      ids.push(await waitFor(async () => {
        const s = await pageState(a.page);
        return s.selection && !ids.includes(s.selection) ? s.selection : null;
      }, { timeoutMs: 10000, what: 'a copy selected' }));
    }
    const row = (id) => a.page.locator(`#outliner [data-id="${id}"]`);
    await row(ids[0]).click();
    await row(ids[1]).click({ modifiers: ['Shift'] });
    await row(ids[2]).click({ modifiers: ['Shift'] });
    let s = await waitFor(async () => {
      const st = await pageState(a.page);
      return st.selections.length === 3 ? st : null;
    }, { timeoutMs: 5000, what: 'three selected' });
    const starts = ids.map((id) => model(s, id));
    const centre = [0, 1, 2].map((k) => starts.reduce((sum, m) => sum + m.position[k], 0) / 3);
    await a.page.locator('#view').focus();
    await stillPicture(a.page);

    const view = await handleView(a.page, centre);
    const L = view.length;
    const [x, y, z] = centre;
    const from = sent.length;
    await dragThrough(a.page, view, [x + L / 3, y, z], [1, 2, 3, 4].map((k) => [x + L / 3 + k / 8, y, z]), { pauseMs: 60 });
    s = await waitFor(async () => {
      const st = await pageState(a.page);
      return !st.handles.dragging && ids.every((id, i) => model(st, id).position[0] !== starts[i].position[0]) &&
        st.lastApplied?.by === st.clientId ? st : null;
    }, { timeoutMs: 10000, what: 'the three moved' });
    const dx = ids.map((id, i) => model(s, id).position[0] - starts[i].position[0]);
    t.diagnostic(`group x arrow: dx ${dx}`);
    for (const d of dx) assert.ok(Math.abs(d - dx[0]) < 1e-6, `every member moved by the same dx (${dx})`);
    assert.ok(Math.abs(dx[0] - 0.5) < 0.01, `moved by ${dx[0]}, not 0.5 m within 2%`);
    ids.forEach((id, i) => {
      const m = model(s, id);
      assert.ok(Object.is(m.position[1], starts[i].position[1]) && Object.is(m.position[2], starts[i].position[2]),
        `${id}'s y and z are bit-identical`);
    });
    // Each throttled update was one batch of the three, under one lock of all three.
    const edits = sent.slice(from).map((e) => e.message).filter((msg) => msg.type === 'edit');
    t.diagnostic(`${edits.length} batches sent`);
    assert.ok(edits.length >= 2, 'updates during the drag, not only at its end');
    for (const e of edits) {
      assert.equal(e.op, 'batch');
      assert.deepEqual(e.ops.map((o) => [o.op, o.id]), ids.map((id) => ['update_model', id]));
    }
    const locks = sent.slice(from).map((e) => e.message).filter((msg) => msg.type === 'lock');
    assert.ok(locks.length >= 1 && locks.every((l) => l.ids.join() === ids.join()), 'one lock of all three');
    assert.equal(s.lastApplied.op.op, 'batch');

    // One Ctrl+Z puts all three back.
    await a.page.keyboard.press('Control+z');
    s = await waitFor(async () => {
      const st = await pageState(a.page);
      return ids.every((id, i) => model(st, id).position[0] === starts[i].position[0]) ? st : null;
    }, { timeoutMs: 10000, what: 'one undo to restore all three' });
    ids.forEach((id, i) => assert.deepEqual(model(s, id).position, starts[i].position));
    assert.deepEqual(a.errors, []);
    await a.context.close();
  });
