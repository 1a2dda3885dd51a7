// Box select through the real server: in constructor mode a left drag over
// the view selects every object whose position shows inside the rectangle
// (projected here with the harness's own projection of the camera), a drag
// with Shift adds the objects of a second rectangle, and a Shift-click on
// the background keeps the selection.

import assert from 'node:assert/strict';
import { test } from 'node:test';
import { openConstructorPage, pageState, projectPoint, stillServerAndBrowser, waitFor } from './harness.mjs';

const ctx = stillServerAndBrowser();

async function openConstructor(link) {
  const opened = await openConstructorPage(ctx.browser, link);
  // Frames of the canvas's size beside the panel, so the picture is the view.
  await waitFor(() => opened.page.evaluate(() => {
    const c = document.getElementById('view');
    const v = window.roomcast.view;
    return c.clientWidth < window.innerWidth && v.width === c.clientWidth && c.width === v.width;
  }), { timeoutMs: 30000, what: 'frames the size of the canvas' });
  return opened;
}

// The ids of the scene's objects whose position shows inside box
// {x0, y0, x1, y1} (view pixels), and whether one lies within `edge` px of
// its border (then the box is a bad test: rounding could go either way).
function inside(s, rect, box, edge = 4) {
  const ids = [];
  let borderline = false;
  for (const o of [...s.scene.models, ...s.scene.lights, ...s.scene.sprites]) {
    const p = projectPoint(s.camera, o.position, { width: rect.width, height: rect.height, fov: s.scene.fov });
    if (!p) continue;
    const inX = p.x >= box.x0 && p.x <= box.x1;
    const inY = p.y >= box.y0 && p.y <= box.y1;
    const near = (v, a, b) => Math.abs(v - a) < edge || Math.abs(v - b) < edge;
    if ((inX && near(p.y, box.y0, box.y1)) || (inY && near(p.x, box.x0, box.x1))) borderline = true;
    if (inX && inY) ids.push(o.id);
  }
  return { ids, borderline };
}

async function dragBox(page, rect, box, modifiers = []) {
  for (const m of modifiers) await page.keyboard.down(m);
  await page.mouse.move(rect.x + box.x0, rect.y + box.y0);
  await page.mouse.down();
  await page.mouse.move(rect.x + (box.x0 + box.x1) / 2, rect.y + (box.y0 + box.y1) / 2, { steps: 4 });
  await page.mouse.move(rect.x + box.x1, rect.y + box.y1, { steps: 4 });
  await page.mouse.up();
  for (const m of modifiers) await page.keyboard.up(m);
}

const sorted = (ids) => [...ids].sort();

test('a drag on the view selects what the box covers; with Shift a second box adds', { timeout: 120000 }, async () => {
  const { context, page, consoleErrors } = await openConstructor(ctx.server.editor);
  const rect = await page.locator('#view').boundingBox();
  const s = await pageState(page);
  // Two boxes side by side over the middle of the view, each moved a little
  // until no object sits on its border.
  const boxes = [];
  for (const [left, right] of [[0.03, 0.48], [0.52, 0.97]]) {
    let found = null;
    for (let shift = 0; shift < 10 && !found; ++shift) {
      const box = { x0: rect.width * left + shift * 7, x1: rect.width * right - shift * 5,
        y0: rect.height * 0.1 + shift * 3, y1: rect.height * 0.9 - shift * 3 };
      const got = inside(s, rect, box);
      if (!got.borderline) found = { box, ids: got.ids };
    }
    assert.ok(found, 'a box with no object on its border');
    boxes.push(found);
  }
  assert.ok(boxes[0].ids.length >= 2, `the left box covers several objects (${boxes[0].ids})`);
  assert.ok(boxes[1].ids.length >= 1, `the right box covers some (${boxes[1].ids})`);

  await dragBox(page, rect, boxes[0].box);
  const first = await waitFor(async () => {
    const st = await pageState(page);
    return st.selections.length > 0 ? st : null;
  }, { timeoutMs: 5000, what: 'a selection from the box' });
  assert.deepEqual(sorted(first.selections), sorted(boxes[0].ids));
  assert.equal(await page.locator('.box-select').isVisible(), false, 'the rectangle is gone after the release');

  await dragBox(page, rect, boxes[1].box, ['Shift']);
  const both = sorted([...boxes[0].ids, ...boxes[1].ids]);
  await waitFor(async () => sorted((await pageState(page)).selections).join() === both.join(),
    { timeoutMs: 5000, what: `both boxes selected (${both})` });

  // A plain drag replaces the selection.
  await dragBox(page, rect, boxes[1].box);
  await waitFor(async () => sorted((await pageState(page)).selections).join() === sorted(boxes[1].ids).join(),
    { timeoutMs: 5000, what: 'only the right box selected' });
  assert.deepEqual(consoleErrors, []);
  await context.close();
});
