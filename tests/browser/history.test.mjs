// The History section of constructor mode through the real server: a few
// edits made on the page are listed newest first with who made them; "Restore
// to here" on an earlier one brings the level back to how it was right after
// it, as one op, and one Ctrl+Z takes the restore away again.

import assert from 'node:assert/strict';
import path from 'node:path';
import { test } from 'node:test';
import { artifactDir, openConstructorPage, pageState, stillServerAndBrowser, waitFor } from './harness.mjs';

const ctx = stillServerAndBrowser();

test('History lists the edits; Restore to here brings an earlier state back and one Ctrl+Z takes it away', { timeout: 120000 }, async () => {
  const { context, page, consoleErrors } = await openConstructorPage(ctx.browser, `${ctx.server.editor}&name=Ann`);
  await page.locator('#outliner [data-id="ambient"]').click();
  const ambient = page.locator('#inspector [data-field="ambient"] input[type=text]');
  const seqs = [];
  for (const value of [0.31, 0.42, 0.53]) {
    await ambient.fill(String(value));
    await ambient.press('Enter');
    const st = await waitFor(async () => {
      const s = await pageState(page);
      return s.scene.ambient === value && s.lastApplied?.by === s.clientId ? s : null;
    }, { timeoutMs: 10000, what: `ambient ${value}` });
    seqs.push(st.opSeq);
  }

  await page.locator('#history summary').click();
  const listed = await waitFor(async () => {
    const h = (await pageState(page)).history;
    return h.entries.length >= 3 && h.entries[0].op_seq === seqs[2] ? h : null;
  }, { timeoutMs: 10000, what: 'the history to list the three edits' });
  // Newest first, with who and what.
  assert.deepEqual(listed.entries.slice(0, 3).map((e) => e.op_seq), [seqs[2], seqs[1], seqs[0]]);
  for (const e of listed.entries.slice(0, 3)) {
    assert.equal(e.name, 'Ann');
    assert.equal(e.what, 'set_ambient');
    assert.ok(Number.isFinite(e.at), 'a time');
  }
  const rows = page.locator('#history-list .history-entry');
  assert.equal(await rows.first().locator('.history-seq').textContent(), `#${seqs[2]}`);
  assert.match(await rows.first().locator('.history-who').textContent(), /^Ann · /);

  // Restore to the first of the three, from the keyboard.
  const restore = page.locator(`#history-list [data-op-seq="${seqs[0]}"] .history-restore`);
  await restore.focus();
  await page.keyboard.press('Enter');
  const restored = await waitFor(async () => {
    const s = await pageState(page);
    return s.scene.ambient === 0.31 && s.lastApplied?.op?.restore_to === seqs[0] ? s : null;
  }, { timeoutMs: 10000, what: 'the level back at the first edit' });
  assert.equal(restored.opSeq, seqs[2] + 1, 'one new op');
  assert.equal(restored.lastApplied.op.op, 'batch');
  const top = await waitFor(async () => {
    const h = (await pageState(page)).history;
    return h.entries[0]?.op_seq === restored.opSeq ? h.entries[0] : null;
  }, { timeoutMs: 10000, what: 'the restore at the top of the history' });
  assert.equal(top.what, `restore to op ${seqs[0]} (1 change)`);
  await page.locator('#history').screenshot({ path: path.join(artifactDir, 'roomcast-history-panel.png') });

  // One undo takes the restore away: the level is as it was before it.
  await page.locator('#view').focus();
  await page.keyboard.press('Control+z');
  await waitFor(async () => {
    const s = await pageState(page);
    return s.scene.ambient === 0.53 && s.opSeq === restored.opSeq + 1 ? s : null;
  }, { timeoutMs: 10000, what: 'one undo to take the restore away' });
  assert.deepEqual(consoleErrors, []);
  await context.close();
});
