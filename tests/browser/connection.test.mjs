// The page's connection through the real server: a refused link or an
// unknown session is shown in words, and a dropped socket is rejoined at the
// same place.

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
  link.searchParams.set('token', 'not-the-token');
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
  await context.routeWebSocket(/\/ws$/, (ws) => {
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
  assert.notEqual(rejoined.clientId, before.clientId, 'a new connection gets a new id');

  const second = routes[1].sent;
  assert.equal(second[0].type, 'hello');
  const restore = second.find((m) => m.type === 'set_camera');
  assert.ok(restore, 'set_camera sent after rejoining');
  assert.ok(distance(restore.position, before.camera.position) < 1e-6, 'with the last known camera');
  assert.equal(restore.yaw, before.camera.yaw);
  assert.equal(restore.pitch, before.camera.pitch);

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
