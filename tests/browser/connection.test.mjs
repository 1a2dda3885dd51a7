// The page's connection through the real server: a refused link or an
// unknown session is shown in words; a dropped socket is rejoined as the
// same participant at the same place, and edits that were in flight are
// applied exactly once.

import assert from 'node:assert/strict';
import path from 'node:path';
import { after, before, test } from 'node:test';
import {
  artifactDir, distance, launchBrowser, pageState, sleep, startServer, waitFor,
} from './harness.mjs';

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

test('a wrong token is shown as an error and not retried', { timeout: 60000 }, async () => {
  const context = await browser.newContext({ viewport: { width: 800, height: 450 } });
  const page = await context.newPage();
  let sockets = 0;
  page.on('websocket', () => { sockets += 1; });
  const link = new URL(server.editor);
  link.hash = '#token=not-the-token';
  await page.goto(link.href);

  const s = await waitFor(async () => {
    const st = await pageState(page);
    return st && st.state === 'error' ? st : null;
  }, { timeoutMs: 20000, what: 'the page to show an error' });
  assert.equal(s.lastError?.code, 'unauthorized');
  assert.equal(s.framesDrawn, 0);
  const text = await page.locator('#error').innerText();
  assert.match(text, /token was not accepted/);
  await page.screenshot({ path: path.join(artifactDir, 'roomcast-wrong-token.png') });
  // Trying the same token again cannot help, so the page does not.
  await sleep(1500);
  assert.equal(sockets, 1, 'no reconnect after unauthorized');
  await context.close();
});

test('a session that does not exist is shown as an error', { timeout: 60000 }, async () => {
  const context = await browser.newContext({ viewport: { width: 800, height: 450 } });
  const page = await context.newPage();
  let sockets = 0;
  page.on('websocket', () => { sockets += 1; });
  const link = new URL(server.editor);
  link.searchParams.set('session', 'no-such-session');
  await page.goto(link.href);
  const s = await waitFor(async () => {
    const st = await pageState(page);
    return st && st.state === 'error' ? st : null;
  }, { timeoutMs: 20000, what: 'the page to show an error' });
  assert.equal(s.lastError?.code, 'not_found');
  assert.match(await page.locator('#error').innerText(), /no session of that name/);
  assert.match(await page.locator('#status').innerText(), /error/);
  await sleep(1500);
  assert.equal(sockets, 1, 'no reconnect after the hello was refused');
  await context.close();
});

test('after a dropped socket the page rejoins at its place', { timeout: 120000 }, async () => {
  // A smaller view keeps the frames light: they pass through the route.
  const context = await browser.newContext({ viewport: { width: 640, height: 360 } });
  const routes = [];
  await context.routeWebSocket(/\/ws(\?|$)/, (ws) => {
    const upstream = ws.connectToServer();
    const route = { ws, upstream, sent: [], received: [] };
    ws.onMessage((m) => {
      if (typeof m === 'string') route.sent.push(JSON.parse(m));
      upstream.send(m);
    });
    upstream.onMessage((m) => {
      if (typeof m === 'string') route.received.push(JSON.parse(m));
      ws.send(m);
    });
    routes.push(route);
  });
  const page = await context.newPage();
  await page.goto(server.editor);
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0,
    { timeoutMs: 30000, what: 'a first frame' });

  // Walk away from the spawn point, then stand still.
  await sleep(300);
  const spawn = (await pageState(page)).camera.position;
  await page.keyboard.down('KeyW');
  await sleep(800);
  await page.keyboard.up('KeyW');
  await waitFor(async () => distance((await pageState(page)).camera.position, spawn) > 0.3,
    { timeoutMs: 10000, what: 'the camera to leave the spawn point' });
  await sleep(600);
  const before = await pageState(page);

  // The socket drops (as when a proxy or the network cuts it).
  const seen = new Set();
  const watch = setInterval(async () => {
    const st = await pageState(page).catch(() => null);
    if (st) seen.add(st.state);
  }, 50);
  await routes[0].ws.close({ code: 1001, reason: 'test drops the socket' });
  await routes[0].upstream.close();

  const rejoined = await waitFor(async () => {
    const st = await pageState(page);
    return st.reconnects === 1 && st.state === 'connected' && st.framesDrawn > before.framesDrawn ? st : null;
  }, { timeoutMs: 20000, what: 'the page to rejoin and draw again' });
  clearInterval(watch);
  assert.ok(seen.has('reconnecting'), `went through reconnecting (saw ${[...seen]})`);
  assert.equal(routes.length, 2, 'one new socket');

  // The hello asks to come back as the participant we were, and the server
  // agrees: the same id, and the camera where it was.
  const second = routes[1].sent;
  assert.equal(second[0].type, 'hello');
  const firstWelcome = routes[0].received.find((m) => m.type === 'welcome');
  assert.equal(second[0].resume, firstWelcome.resume, 'hello carries the resume token');
  const welcome = routes[1].received.find((m) => m.type === 'welcome');
  assert.equal(welcome.resumed, true);
  assert.equal(rejoined.resumed, true);
  assert.equal(rejoined.clientId, before.clientId, 'the same participant');
  assert.ok(distance(welcome.camera.position, before.camera.position) < 0.01, 'the server kept the camera');

  // The server's own account of our camera (presence) agrees.
  const mine = (m) => m.type === 'presence' &&
    m.participants.some((p) => p.id === rejoined.clientId &&
      distance(p.camera.position, before.camera.position) < 0.01);
  await waitFor(() => routes[1].received.some(mine),
    { timeoutMs: 10000, what: 'presence showing the camera back at its place' });
  // And the page still has it once its grace period for older presence is over.
  await sleep(2500);
  const settled = await pageState(page);
  assert.ok(distance(settled.camera.position, before.camera.position) < 0.01,
    `back at ${before.camera.position}, not ${settled.camera.position}`);
  await page.screenshot({ path: path.join(artifactDir, 'roomcast-rejoined.png') });
  await context.close();
});

// A page on the editor link whose sockets pass through the test, which can
// swallow the page's edits (hold) or the server's answers (deaf), and drop
// the socket.
async function routedPage(viewport = { width: 640, height: 360 }) {
  const context = await browser.newContext({ viewport });
  const routes = [];
  await context.routeWebSocket(/\/ws(\?|$)/, (ws) => {
    const upstream = ws.connectToServer();
    const route = { ws, upstream, sent: [], received: [], mode: 'pass' };
    ws.onMessage((m) => {
      const message = typeof m === 'string' ? JSON.parse(m) : null;
      if (message) route.sent.push(message);
      if (route.mode === 'hold' && message?.type === 'edit') return;
      upstream.send(m);
    });
    upstream.onMessage((m) => {
      if (typeof m === 'string') route.received.push(JSON.parse(m));
      if (route.mode !== 'deaf') ws.send(m);
    });
    routes.push(route);
  });
  const page = await context.newPage();
  const consoleErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page.goto(`${server.editor}&name=Resumer`);
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0, { timeoutMs: 30000, what: 'a first frame' });
  const drop = async (route) => {
    await route.ws.close({ code: 1001, reason: 'test drops the socket' });
    await route.upstream.close();
  };
  return { context, page, routes, consoleErrors, drop };
}

test('edits in flight at a drop are sent again and applied exactly once', { timeout: 150000 }, async () => {
  const { context, page, routes, consoleErrors, drop } = await routedPage();
  await page.locator('#view').focus();
  await page.keyboard.press('Tab');
  await waitFor(async () => (await pageState(page)).mode === 'construct', { what: 'constructor mode' });
  await page.locator('#outliner [data-id="l1"]').click();
  const power = page.locator('#inspector [data-field="power"] input[type=text]');
  await waitFor(() => power.isVisible(), { what: 'the power field of l1' });
  const editsOn = (route) => route.sent.filter((m) => m.type === 'edit' && m.op === 'update_light');

  // 1. The server applies the edit, but its answer is lost with the socket.
  routes[0].mode = 'deaf';
  await power.fill('4');
  await power.press('Enter');
  const [lost] = await waitFor(() => editsOn(routes[0]).length > 0 && editsOn(routes[0]),
    { what: 'the edit to go out' }).catch((e) => {
    throw new Error(`${e.message}; sent: ${JSON.stringify(routes.map((r) => r.sent.map((m) => m.type + (m.op ? `:${m.op}` : ''))))}`);
  });
  await waitFor(() => routes[0].received.some((m) => m.type === 'applied' && m.re === lost.seq),
    { what: 'the server to apply it' });
  await drop(routes[0]);
  await waitFor(() => routes.length === 2 && routes[1].received.some((m) => m.type === 'error' && m.re === lost.seq),
    { timeoutMs: 30000, what: 'the resent edit to be answered' });
  const again = editsOn(routes[1]).find((m) => m.seq === lost.seq);
  assert.deepEqual(again, lost, 'the same edit under the same seq');
  assert.equal(routes[1].sent[0].resume, routes[0].received.find((m) => m.type === 'welcome').resume);
  assert.equal(routes[1].received.find((m) => m.type === 'welcome').resumed, true);
  const duplicate = routes[1].received.find((m) => m.type === 'error' && m.re === lost.seq);
  assert.equal(duplicate.code, 'duplicate');
  await waitFor(async () => (await power.inputValue()) === '4', { what: 'the field to show 4' });
  let s = await pageState(page);
  assert.equal(s.scene.lights.find((l) => l.id === 'l1').power, 4);
  assert.equal(s.errors['l1.power'], undefined, 'a duplicate is not an error beside the field');
  assert.equal(await page.locator('#error').isVisible(), false, 'nor in the overlay');

  // 2. The edit itself is lost: the resend is what applies it, once.
  routes[1].mode = 'hold';
  await power.fill('5');
  await power.press('Enter');
  const [held] = await waitFor(() => editsOn(routes[1]).filter((m) => m.seq > lost.seq).length > 0 &&
    editsOn(routes[1]).filter((m) => m.seq > lost.seq), { what: 'the second edit to go out' });
  await drop(routes[1]);
  await waitFor(async () => (await pageState(page)).scene.lights.find((l) => l.id === 'l1').power === 5,
    { timeoutMs: 30000, what: 'the resent edit to be applied' });
  assert.equal(routes.length, 3);
  const applied = routes[2].received.filter((m) => m.type === 'applied' && m.op?.op === 'update_light');
  assert.equal(applied.length, 1, 'applied once');
  assert.equal(applied[0].re, held.seq);
  assert.ok(routes[2].sent.filter((m) => Number.isInteger(m.seq)).every((m) => m.seq >= held.seq),
    'the seq counter goes on across reconnects');
  s = await pageState(page);
  assert.equal(s.errors['l1.power'], undefined);
  assert.equal(s.reconnects, 2);
  assert.deepEqual(consoleErrors, []);
  await context.close();
});
