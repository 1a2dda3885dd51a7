// How the page ends a connection: the Connection's decision from the end
// code (with a stand-in WebSocket, in Node), the words for each code, and
// through the real server a full session and a refused token, each read
// from the code the page ended with.

import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { Connection, endOf } from '../../web/js/net/connection.js';
import { endedMessage } from '../../web/js/page/ended.js';
import { launchBrowser, pageState, startServer, waitFor } from './harness.mjs';

// A stand-in for the browser's WebSocket: the test opens it, speaks as the
// server and closes it; what the page sends and whether it closed are kept.
class FakeSocket {
  static OPEN = 1;
  static made = [];

  constructor(url) {
    this.url = url;
    this.readyState = 0;
    this.sent = [];
    this.closedByPage = null;
    FakeSocket.made.push(this);
  }

  send(text) { this.sent.push(JSON.parse(text)); }
  close(code, reason) { this.closedByPage = { code, reason }; }

  open() {
    this.readyState = FakeSocket.OPEN;
    this.onopen();
  }

  receive(message) { this.onmessage({ data: JSON.stringify(message) }); }

  serverClose(code, reason = '') {
    this.readyState = 3;
    this.onclose({ code, reason });
  }
}

// A Connection on a FakeSocket, opened; welcomed unless `joined` is false.
function connected({ joined = true } = {}) {
  FakeSocket.made = [];
  globalThis.WebSocket = FakeSocket;
  const conn = new Connection({
    url: 'ws://test/ws', session: 'lobby', token: 't', name: 'Ann', viewSize: () => ({ width: 64, height: 48 }),
  });
  conn.start();
  const ws = FakeSocket.made[0];
  ws.open();
  assert.equal(ws.sent[0].type, 'hello');
  if (joined) ws.receive({ type: 'welcome', client_id: 'c1', role: 'viewer', session: 'lobby', resume: 'r' });
  return { conn, ws };
}

// Cancels the reconnect the page scheduled, so the test leaves no timer behind.
function stopRetrying(conn) {
  clearTimeout(conn.retryTimer_);
}

test('the end code is the close reason, else the refusing error\'s code', () => {
  assert.equal(endOf({ code: 1013, reason: 'full' }, null), 'full');
  assert.equal(endOf({ code: 1008, reason: 'link_regenerated' }, { code: 'unauthorized' }), 'link_regenerated');
  assert.equal(endOf({ code: 1000, reason: '' }, { code: 'not_found' }), 'not_found');
  assert.equal(endOf({ code: 1008, reason: '' }, null), 'unauthorized', 'a bare policy close');
  assert.equal(endOf({ code: 1006, reason: '' }, null), null, 'a drop');
  assert.equal(endOf({ code: 1000, reason: 'some words' }, null), null, 'words are not a code');
});

test('a full session ends for good with the code full', () => {
  const { conn, ws } = connected({ joined: false });
  ws.receive({ type: 'error', code: 'full', message: 'session lobby is full: 1 participants' });
  assert.equal(ws.closedByPage, null, 'the server closes: its reason is wanted');
  ws.serverClose(1013, 'full');
  assert.equal(conn.state, 'error');
  assert.equal(conn.ended, 'full');
  assert.equal(FakeSocket.made.length, 1);
});

test('a regenerated link ends for good with the code link_regenerated', () => {
  const { conn, ws } = connected();
  ws.receive({ type: 'error', code: 'unauthorized', message: 'the viewer link of this session was regenerated' });
  ws.serverClose(1008, 'link_regenerated');
  assert.equal(conn.state, 'error');
  assert.equal(conn.ended, 'link_regenerated');
});

test('the close reason alone ends it too', () => {
  const { conn, ws } = connected();
  ws.serverClose(1008, 'link_regenerated');
  assert.equal(conn.ended, 'link_regenerated');
  assert.equal(conn.refusal, null);
});

test('an unknown session is refused and the page closes the socket itself', () => {
  const { conn, ws } = connected({ joined: false });
  ws.receive({ type: 'error', code: 'not_found', message: 'hello.session: no session "x"' });
  assert.deepEqual(ws.closedByPage, { code: 1000, reason: 'hello refused' });
  ws.serverClose(1000);
  assert.equal(conn.ended, 'not_found');
});

test('after stopping or too_large the page connects again', () => {
  for (const [code, reason] of [[1001, 'stopping'], [1009, 'too_large'], [1006, '']]) {
    const { conn, ws } = connected();
    if (reason === 'too_large') ws.receive({ type: 'error', code: 'too_large', message: 'a message over 65536 bytes' });
    ws.serverClose(code, reason);
    assert.equal(conn.state, 'reconnecting', reason || 'a drop');
    assert.equal(conn.ended, null);
    stopRetrying(conn);
  }
});

test('each end has its own words', () => {
  assert.match(endedMessage('link_regenerated', 'viewer').text, /new viewer link.*Ask an editor/);
  assert.equal(endedMessage('link_regenerated', 'viewer').title, 'This link no longer works');
  assert.equal(endedMessage('full').title, 'This session is full');
  assert.equal(endedMessage('not_found').title, 'No such session');
  assert.equal(endedMessage('unauthorized').title, 'This link was not accepted');
  assert.equal(endedMessage('unauthorized').code, 'unauthorized');
});

// Through the real server, a session that takes one participant.
let server;
let browser;

before(async () => {
  server = await startServer(['--max-clients-per-session', '1']);
  browser = await launchBrowser();
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

async function openPage(link) {
  const context = await browser.newContext({ viewport: { width: 640, height: 360 } });
  const page = await context.newPage();
  await page.goto(link);
  return { context, page };
}

const ended = (page) => waitFor(async () => {
  const s = await pageState(page);
  return s && s.state === 'error' ? s : null;
}, { timeoutMs: 20000, what: 'the page to end the connection' });

test('the page says a full session is full', { timeout: 60000 }, async () => {
  const inside = await openPage(server.editor);
  await waitFor(async () => (await pageState(inside.page))?.state === 'connected', { what: 'the first page in' });
  const outside = await openPage(server.editor);
  const s = await ended(outside.page);
  assert.equal(s.ended.code, 'full');
  assert.equal(s.lastError.code, 'full');
  assert.equal(await outside.page.locator('#ended h2').textContent(), 'This session is full');
  assert.equal((await pageState(inside.page)).state, 'connected', 'the one inside stays');
  await Promise.all([inside.context.close(), outside.context.close()]);
});

test('the page says a refused token was not accepted', { timeout: 60000 }, async () => {
  const link = new URL(server.editor);
  link.hash = '#token=not-the-token';
  const refused = await openPage(link.href);
  const s = await ended(refused.page);
  assert.equal(s.ended.code, 'unauthorized');
  assert.equal(await refused.page.locator('#ended h2').textContent(), 'This link was not accepted');
  assert.match(await refused.page.locator('#error').innerText(), /token was not accepted/);
  await refused.context.close();
});
