// Locked by default: the page's link keeps its token in the fragment, so no
// HTTP request the browser makes (the browser's own request log, Referer
// included) carries it; an old `?token=` link still joins and the address
// bar loses the token; the headers on the page, an asset, the API and an
// error; the page works under its Content-Security-Policy; an editor removes
// a viewer from the People panel.

import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { launchBrowser, pageState, startServer, waitFor } from './harness.mjs';

let server;
let browser;

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

const tokenOf = (link) => new URLSearchParams(new URL(link).hash.slice(1)).get('token');

// A page on `link` in a new context, with every request the browser made,
// every WebSocket it opened and its console errors (a CSP refusal is one).
async function openRecorded(link) {
  const context = await browser.newContext({ viewport: { width: 900, height: 560 } });
  const requests = [];
  const sockets = [];
  const consoleErrors = [];
  context.on('request', (r) => requests.push({ url: r.url(), headers: r.headers() }));
  const page = await context.newPage();
  page.on('websocket', (ws) => sockets.push(ws.url()));
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page.goto(link);
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0, { timeoutMs: 30000, what: 'a first frame' });
  return { context, page, requests, sockets, consoleErrors };
}

// Where `token` shows in what the browser sent: URLs and every header but
// the API's Authorization, which is where it belongs.
function leaks(recorded, token) {
  const found = [];
  for (const r of recorded.requests) {
    if (r.url.includes(token)) found.push(`url ${r.url}`);
    for (const [name, value] of Object.entries(r.headers)) {
      const api = new URL(r.url).pathname.startsWith('/api/');
      if (name === 'authorization' && api) continue;
      if (value.includes(token)) found.push(`${name} of ${r.url}`);
    }
  }
  for (const url of recorded.sockets) if (url.includes(token)) found.push(`socket ${url}`);
  return found;
}

test('the links carry the token in the fragment and no request carries it', async () => {
  assert.match(server.editor, /\/\?session=lobby#token=[0-9a-f]{32}$/);
  const token = tokenOf(server.editor);
  const r = await openRecorded(server.editor);
  try {
    assert.equal((await pageState(r.page)).role, 'editor');
    // The address bar no longer shows it; a reload joins again from the tab's storage.
    assert.ok(!r.page.url().includes(token), r.page.url());
    // Constructor mode reads the level and asset lists with the token in a header.
    await r.page.locator('#view').focus();
    await r.page.keyboard.press('Tab');
    await waitFor(() => r.requests.some((q) => q.url.endsWith('/api/levels')), { what: 'GET /api/levels' });
    await waitFor(() => r.requests.some((q) => q.url.endsWith('/api/assets')), { what: 'GET /api/assets' });
    const listing = r.requests.find((q) => q.url.endsWith('/api/levels'));
    assert.equal(listing.headers.authorization, `Bearer ${token}`);
    await waitFor(async () => !/Could not read/.test(await r.page.locator('#levels-status').textContent()),
      { what: 'the level list read' });
    await r.page.reload();
    await waitFor(async () => (await pageState(r.page))?.role === 'editor', { what: 'joined again after a reload' });
    assert.ok(r.requests.length > 5, `only ${r.requests.length} requests recorded`);
    assert.deepEqual(leaks(r, token), []);
    assert.deepEqual(r.consoleErrors, [], 'the page runs under its Content-Security-Policy');
  } finally {
    await r.context.close();
  }
});

test('an old ?token= link joins and the token leaves the address bar', async () => {
  const token = tokenOf(server.viewer);
  const old = `${server.base}/?session=lobby&token=${token}`;
  const r = await openRecorded(old);
  try {
    assert.equal((await pageState(r.page)).role, 'viewer');
    assert.equal(r.page.url(), `${server.base}/?session=lobby`);
    // Only the first request (the one the old link itself made) held it.
    assert.deepEqual(leaks(r, token), [`url ${old}`]);
  } finally {
    await r.context.close();
  }
});

test('the page, an asset, the API and an error carry the security headers', async () => {
  const token = tokenOf(server.editor);
  const get = (path, headers = {}) => fetch(`${server.base}${path}`, { headers });
  const page = await get('/?session=lobby');
  const asset = await get('/js/page/main.js');
  const api = await get('/api/levels', { Authorization: `Bearer ${token}` });
  const refused = await get('/api/assets');
  const missing = await get('/no-such-file');
  assert.deepEqual([page.status, asset.status, api.status, refused.status, missing.status], [200, 200, 200, 401, 404]);
  for (const r of [page, asset, api, refused, missing]) {
    assert.equal(r.headers.get('x-content-type-options'), 'nosniff', r.url);
    assert.equal(r.headers.get('referrer-policy'), 'no-referrer', r.url);
    assert.equal(r.headers.get('strict-transport-security'), null, 'HSTS only over HTTPS');
  }
  const csp = page.headers.get('content-security-policy');
  assert.match(csp, /default-src 'none'/);
  assert.match(csp, /script-src 'self'/);
  assert.match(csp, /img-src 'self' blob:/);
  assert.match(csp, /connect-src 'self'/);
  assert.match(csp, /frame-ancestors 'none'/);
  assert.equal(page.headers.get('cache-control'), 'no-store');
});

test('an editor removes a viewer from the People panel', async () => {
  const editor = await openRecorded(server.editor);
  const viewer = await openRecorded(server.viewer);
  try {
    const vic = (await pageState(viewer.page)).clientId;
    const ann = (await pageState(editor.page)).clientId;
    // A viewer sees no Remove button; the editor sees one on others' rows only.
    await viewer.page.locator('#people-toggle').click();
    await waitFor(() => viewer.page.locator(`#people-list [data-id="${ann}"]`).isVisible(), { what: 'Ann listed' });
    assert.equal(await viewer.page.locator('#people-list button[data-action="remove"]:visible').count(), 0);
    await editor.page.locator('#people-toggle').click();
    const row = editor.page.locator(`#people-list [data-id="${vic}"]`);
    await waitFor(() => row.isVisible(), { what: 'the viewer listed' });
    assert.equal(await editor.page.locator(`#people-list [data-id="${ann}"] button[data-action="remove"]`).count(), 0);
    await row.locator('button[data-action="remove"]').click();
    await waitFor(async () => (await pageState(viewer.page)).ended?.code === 'removed', { what: 'the viewer removed' });
    assert.match(await viewer.page.locator('#ended').textContent(), /removed/);
    await waitFor(() => row.count().then((n) => n === 0), { what: 'the row gone' });
    await waitFor(() => editor.page.locator('#notices').textContent().then((t) => /was removed/.test(t)),
      { what: 'the notice' });
  } finally {
    await editor.context.close();
    await viewer.context.close();
  }
});
