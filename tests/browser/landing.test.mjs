// The landing page of the bare address through the real server: it shows
// instead of a refused join; a pasted link opens its session; a wrong admin
// token is told so; with the admin token the sessions show with their people
// and links, and a new session made on a level of the list opens from its
// link. All of it from the keyboard.

import assert from 'node:assert/strict';
import path from 'node:path';
import { test } from 'node:test';
import { artifactDir, pageState, stillServerAndBrowser, waitFor } from './harness.mjs';

const ctx = stillServerAndBrowser();

async function adminToken() {
  return waitFor(() => /admin token: (\S+)/.exec(ctx.server.stdout())?.[1], { timeoutMs: 10000, what: 'the admin token line' });
}

async function openLanding() {
  const context = await ctx.browser.newContext({ viewport: { width: 1000, height: 760 } });
  const page = await context.newPage();
  const consoleErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page.goto(ctx.server.base + '/');
  await page.locator('#landing').waitFor({ state: 'visible', timeout: 10000 });
  return { context, page, consoleErrors };
}

test('the bare address shows the landing page, and a pasted link opens its session', { timeout: 120000 }, async () => {
  const { context, page, consoleErrors } = await openLanding();
  assert.equal((await pageState(page)).page, 'landing');
  assert.match(await page.locator('#landing').textContent(), /console/);
  assert.equal(await page.locator('#stage').isVisible(), false);
  assert.equal(await page.locator('#ended').isVisible(), false);
  // The link field has the focus: typing a link without its token is answered.
  await page.keyboard.type(`${ctx.server.base}/?session=lobby`);
  await page.keyboard.press('Enter');
  assert.match(await page.locator('#landing-join-error').textContent(), /no token/);
  await page.locator('#landing-link').fill(ctx.server.viewer);
  await page.locator('#landing-link').press('Enter');
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0, { timeoutMs: 30000, what: 'the session to show' });
  const st = await pageState(page);
  assert.equal(st.session, 'lobby');
  assert.equal(st.role, 'viewer');
  assert.ok(!page.url().includes('token'), 'the token left the address bar');
  assert.deepEqual(consoleErrors, []);
  await context.close();
});

test('with the admin token the sessions show with their people, and a new session is made and opened', { timeout: 120000 }, async () => {
  const admin = await adminToken();
  // Someone in the lobby, for the list to show.
  const other = await ctx.browser.newContext();
  const ann = await other.newPage();
  await ann.goto(`${ctx.server.editor}&name=Ann`);
  await waitFor(async () => (await pageState(ann))?.framesDrawn > 0, { timeoutMs: 30000, what: 'Ann in the lobby' });

  const { context, page, consoleErrors } = await openLanding();
  // A wrong token first: said so, nothing shown.
  await page.locator('#landing-admin-token').focus();
  await page.keyboard.type('not-the-token');
  await page.keyboard.press('Enter');
  await waitFor(async () => /not accepted/.test(await page.locator('#landing-admin-error').textContent()),
    { timeoutMs: 10000, what: 'the wrong token refused' });
  assert.equal(await page.locator('#landing-sessions').isVisible(), false);
  await page.locator('#landing-admin-token').fill(admin);
  await page.locator('#landing-admin-token').press('Enter');
  const lobby = page.locator('#landing-list [data-session="lobby"]');
  await lobby.waitFor({ state: 'visible', timeout: 10000 });
  assert.match(await lobby.textContent(), /Ann \(editor\)/);
  assert.equal(await page.locator('#landing-admin-error').textContent(), '');
  assert.equal(await page.locator('#landing-admin').isVisible(), false, 'the token field goes once signed in');
  // Kept for the tab, not in the address.
  assert.equal(await page.evaluate(() => sessionStorage.getItem('roomcast.admin')), admin);
  assert.ok(!page.url().includes(admin));

  // A new session on a level of the list, from the keyboard.
  const levels = await page.locator('#landing-level option').allTextContents();
  assert.ok(levels.includes('default'), `levels: ${levels}`);
  await page.locator('#landing-level').selectOption('default');
  await page.locator('#landing-session-name').fill('workshop');
  await page.locator('#landing-session-name').press('Enter');
  const made = page.locator('#landing-list [data-session="workshop"]');
  await made.waitFor({ state: 'visible', timeout: 10000 });
  assert.match(await made.locator('h3').textContent(), /workshop · default/);
  await waitFor(() => page.evaluate(() => document.activeElement?.closest('[data-session]')?.dataset.session === 'workshop'),
    { timeoutMs: 5000, what: 'the new session\'s link to take the focus' });
  await page.screenshot({ path: path.join(artifactDir, 'roomcast-landing.png'), fullPage: true });

  // Reloaded, the tab still knows the admin token.
  await page.reload();
  await page.locator('#landing-list [data-session="workshop"]').waitFor({ state: 'visible', timeout: 10000 });

  // Its editor link opens it.
  await page.locator('#landing-list [data-session="workshop"] a[data-role="editor"]').click();
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0, { timeoutMs: 30000, what: 'the new session to show' });
  const st = await pageState(page);
  assert.equal(st.session, 'workshop');
  assert.equal(st.role, 'editor');
  // The browser's own lines for the two refused requests of the wrong token, and nothing else.
  assert.deepEqual(consoleErrors.filter((e) => !/status of 401/.test(e)), []);
  assert.equal(consoleErrors.length, 2);
  await context.close();
  await other.close();
});
