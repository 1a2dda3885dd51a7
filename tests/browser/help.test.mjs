// The help sheet: every key a handler matches is an entry of the one key
// table (web/js/ui/keys.js) that the sheet and the hint line are made from,
// so a handler added without an entry fails here; and the real page shows
// the sheet of the current mode on ?, and the first visit's three keys.

import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';
import { KEY_TABLE, entriesOf, hintOf, keyIs } from '../../web/js/ui/keys.js';
import { artifactDir, pageState, repoRoot, stillServerAndBrowser, waitFor } from './harness.mjs';

function sources(dir = path.join(repoRoot, 'web', 'js')) {
  return fs.readdirSync(dir, { withFileTypes: true }).flatMap((d) => {
    const p = path.join(dir, d.name);
    return d.isDirectory() ? sources(p) : d.name.endsWith('.js') ? [p] : [];
  });
}

test('no handler reads a key but through the key table, and every id it asks for is there', () => {
  const used = new Set();
  for (const file of sources()) {
    const rel = path.relative(repoRoot, file);
    if (rel === path.join('web', 'js', 'ui', 'keys.js')) continue;
    const text = fs.readFileSync(file, 'utf8');
    // A key event's key or code compared or looked up by name is a
    // handler the table (and so the help sheet) would not know.
    const raw = /\b(e|ev|event)\.(code|key)\s*(===|!==|==|!=)|\[(e|ev|event)\.(code|key)\]|\.(code|key)\s*===\s*'(Key|Arrow|Digit|Escape|Enter|Tab|Delete|Space|F\d)/;
    const hit = text.split('\n').findIndex((line) => raw.test(line));
    assert.equal(hit, -1, `${rel}:${hit + 1} reads a key itself; match it with keyIs() and an entry in web/js/ui/keys.js`);
    for (const m of text.matchAll(/keyIs\(\s*'([a-z0-9-]+)'/g)) used.add(m[1]);
    for (const m of text.matchAll(/codesOf\(([^)]*)\)/g)) for (const id of m[1].matchAll(/'([a-z0-9-]+)'/g)) used.add(id[1]);
  }
  const ids = new Set(KEY_TABLE.map((b) => b.id));
  assert.equal(ids.size, KEY_TABLE.length, 'each entry a distinct id');
  for (const id of used) assert.ok(ids.has(id), `a handler matches "${id}", which web/js/ui/keys.js lacks`);
  for (const b of KEY_TABLE.filter((x) => x.match)) assert.ok(used.has(b.id), `no handler matches the key entry "${b.id}"`);
  // Mouse actions are listed, with no key to match.
  assert.ok(entriesOf('construct').some((b) => b.id === 'orbit' && !b.match));
  assert.throws(() => keyIs('no-such-key', { code: 'KeyQ' }), /no key entry "no-such-key"/);
});

test('the key table matches as the handlers expect', () => {
  const ev = (o) => ({ code: '', key: '', ctrlKey: false, metaKey: false, shiftKey: false, altKey: false, ...o });
  assert.ok(keyIs('undo', ev({ code: 'KeyZ', ctrlKey: true })));
  assert.ok(!keyIs('undo', ev({ code: 'KeyZ', ctrlKey: true, shiftKey: true })));
  assert.ok(keyIs('redo', ev({ code: 'KeyZ', metaKey: true, shiftKey: true })));
  assert.ok(keyIs('redo', ev({ code: 'KeyY', ctrlKey: true })));
  assert.ok(keyIs('frame', ev({ code: 'KeyF' })) && !keyIs('frame', ev({ code: 'KeyF', shiftKey: true })));
  assert.ok(keyIs('fly-shifted', ev({ code: 'KeyF', shiftKey: true })));
  assert.ok(!keyIs('move', ev({ code: 'KeyW', ctrlKey: true })), 'Ctrl+W is the browser\'s');
  assert.match(hintOf('walk', 'fly'), /Space \/ C: up, down/);
  assert.match(hintOf('construct'), /Ctrl\+D: duplicate/);
  assert.match(hintOf('construct'), /F: frame/);
  assert.match(hintOf('construct'), /Del: delete/);
});

const ctx = stillServerAndBrowser();

test('? shows every key of the current mode; a first visit shows three', { timeout: 90000 }, async () => {
  const context = await ctx.browser.newContext({ viewport: { width: 1280, height: 720 } });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(ctx.server.editor);
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0, { timeoutMs: 30000, what: 'a first frame' });
  const first = page.locator('#first-keys');
  assert.ok(await first.isVisible(), 'the first visit shows the keys to start with');
  assert.equal(await first.locator('li').count(), 3);
  assert.match(await first.textContent(), /W A S D[\s\S]*Tab[\s\S]*\?/);

  await page.locator('#view').focus();
  await page.keyboard.press('?');
  const sheet = page.locator('#help');
  await waitFor(() => sheet.isVisible(), { timeoutMs: 5000, what: 'the sheet' });
  const rows = async () => page.locator('#help .help-mode').first().locator('tr').evaluateAll((r) => r.map((x) => x.dataset.key));
  assert.deepEqual(await rows(), entriesOf('walk').map((b) => b.id));
  await page.keyboard.press('Escape');
  await waitFor(async () => !(await sheet.isVisible()), { timeoutMs: 5000, what: 'Esc to close it' });
  assert.ok(!(await first.isVisible()), 'a key of the three hides the card for good');

  await page.locator('#view').focus();
  await page.keyboard.press('Tab');
  await waitFor(async () => (await pageState(page)).mode === 'construct', { timeoutMs: 5000, what: 'constructor mode' });
  assert.match(await page.textContent('#hint'), /F: frame.*Ctrl\+D: duplicate.*Del: delete.*\?: all keys/);
  await page.keyboard.press('?');
  await waitFor(() => sheet.isVisible(), { timeoutMs: 5000, what: 'the sheet again' });
  assert.deepEqual(await rows(), entriesOf('construct').map((b) => b.id));
  assert.match(await sheet.textContent(), /Alt\+drag.*orbit/);
  assert.match(await sheet.textContent(), /In a text box/);
  await page.screenshot({ path: path.join(artifactDir, 'roomcast-help-sheet.png') });
  await page.keyboard.press('?');
  await waitFor(async () => !(await sheet.isVisible()), { timeoutMs: 5000, what: '? to close it' });

  await page.reload();
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0, { timeoutMs: 30000, what: 'a frame after reload' });
  assert.ok(!(await first.isVisible()), 'seen once, the card stays away');
  assert.deepEqual(errors, []);
  await context.close();
});

test('the overlay fits its panel at every size, each row a distinct name, every value whole', { timeout: 90000 }, async () => {
  const context = await ctx.browser.newContext({ viewport: { width: 1280, height: 720 } });
  const page = await context.newPage();
  await page.goto(ctx.server.editor);
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0, { timeoutMs: 30000, what: 'a first frame' });
  for (const [width, height] of [[1280, 720], [800, 600], [480, 640]]) {
    await page.setViewportSize({ width, height });
    // The longest value the stream row says (docs/protocol.md "Video").
    await page.evaluate(() => {
      const dd = [...document.querySelectorAll('#stats dd')].find((d) => d.previousSibling.textContent === 'stream');
      dd.textContent = 'RTT 1 ms · window 2 · 2790 kbit/s target · ≤ 60 fps · 940×720 · video: near link, render workers keep up';
    });
    const fit = await page.evaluate(() => {
      const box = document.getElementById('overlay').getBoundingClientRect();
      const names = [...document.querySelectorAll('#stats dt')].map((d) => d.textContent);
      const over = [...document.querySelectorAll('#stats dd')].filter((d) => d.getBoundingClientRect().right > box.right + 0.5 || d.scrollWidth > d.clientWidth + 1);
      return { names, over: over.map((d) => d.textContent), inView: box.right <= window.innerWidth };
    });
    assert.equal(new Set(fit.names).size, fit.names.length, `distinct names: ${fit.names}`);
    assert.deepEqual(fit.over, [], `${width}x${height}: values past the panel`);
    assert.ok(fit.inView, `${width}x${height}: the panel inside the window`);
  }
  // Drawn again, each value carries its whole text as its title.
  await waitFor(() => page.evaluate(() => [...document.querySelectorAll('#stats dd')].every((d) => d.title === d.textContent)),
    { timeoutMs: 5000, what: 'titles on the values' });
  await context.close();
});
