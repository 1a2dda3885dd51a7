// Shared sessions through the real server (docs/sessions.md): two people on
// one editor link see each other's avatar, name and role, and who changed
// what; "Go to" and "Follow" put one's camera on the other's; the Share
// panel's viewer link lets a third person watch until an editor makes a new
// one; the name is asked once, remembered, and changed by rejoining.

import assert from 'node:assert/strict';
import path from 'node:path';
import { after, before, test } from 'node:test';
import {
  artifactDir, copyLevels, distance, launchBrowser, pageState, projectPoint, sleep, startServer, waitFor,
} from './harness.mjs';

let levels;
let server;
let browser;

before(async () => {
  // Sprites stand still, so a picture changes only when a test moves something.
  levels = copyLevels({ still: true });
  server = await startServer([], { levels: levels.dir });
  browser = await launchBrowser();
});

after(async () => {
  await browser?.close();
  await server?.stop();
  levels?.remove();
});

const withName = (link, name) => `${link}&name=${encodeURIComponent(name)}`;

// A page on `link`, joined and drawing, with its console errors and its
// sockets. routed: the sockets pass through the test, which can then send
// messages as the page (route.upstream.send) without touching the page.
async function openPage(link, { viewport = { width: 900, height: 500 }, routed = false, permissions = [] } = {}) {
  const context = await browser.newContext({ viewport });
  if (permissions.length) await context.grantPermissions(permissions, { origin: new URL(server.base).origin });
  const routes = [];
  if (routed) {
    await context.routeWebSocket(/\/ws(\?|$)/, (ws) => {
      const upstream = ws.connectToServer();
      ws.onMessage((m) => upstream.send(m));
      upstream.onMessage((m) => ws.send(m));
      routes.push({ ws, upstream });
    });
  }
  const page = await context.newPage();
  const consoleErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  let sockets = 0;
  page.on('websocket', () => { sockets += 1; });
  await page.goto(link);
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0, { timeoutMs: 30000, what: 'a first frame' });
  return {
    context, page, consoleErrors, sockets: () => sockets,
    // Sends a message to the server as this page would (routed pages only).
    sendAs: (message) => routes.at(-1).upstream.send(JSON.stringify(message)),
  };
}

const person = (page, id) => page.locator(`#people-list [data-id="${id}"]`);

async function openPeople(page) {
  if (!(await page.locator('#people').isVisible())) await page.locator('#people-toggle').click();
  await waitFor(() => page.locator('#people').isVisible(), { what: 'the People panel' });
}

// Waits until two looks at the canvas a little apart agree.
async function stillCanvas(page) {
  const grab = () => page.evaluate(() => {
    const c = document.getElementById('view');
    return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data.filter((_, i) => i % 97 === 0));
  });
  let last = await grab();
  await waitFor(async () => {
    await sleep(400);
    const now = await grab();
    const same = now.length === last.length && now.every((v, i) => Math.abs(v - last[i]) <= 2);
    last = now;
    return same;
  }, { timeoutMs: 30000, what: 'the picture to hold still' });
}

// The mean colour of a box of the canvas (frame pixels).
const boxColor = (page, box) => page.evaluate(({ x0, y0, x1, y1 }) => {
  const c = document.getElementById('view');
  const x = Math.max(0, Math.floor(x0));
  const y = Math.max(0, Math.floor(y0));
  const w = Math.max(1, Math.min(c.width, Math.ceil(x1)) - x);
  const h = Math.max(1, Math.min(c.height, Math.ceil(y1)) - y);
  const { data } = c.getContext('2d').getImageData(x, y, w, h);
  const sum = [0, 0, 0];
  for (let i = 0; i < data.length; i += 4) for (let k = 0; k < 3; k++) sum[k] += data[i + k];
  return sum.map((v) => v / (data.length / 4));
}, box);

const hexColor = (hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
// How far apart two colours' hues are, ignoring brightness (lighting).
function chromaDistance(a, b) {
  const norm = (c) => { const s = c[0] + c[1] + c[2] || 1; return c.map((v) => v / s); };
  const [p, q] = [norm(a), norm(b)];
  return Math.hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
}

const forwardOf = (yawDeg) => {
  const yaw = (yawDeg * Math.PI) / 180;
  return [-Math.sin(yaw), 0, -Math.cos(yaw)];
};

test('two people on one link see each other, go to and follow each other, and who changed what', { timeout: 240000 }, async () => {
  const a = await openPage(withName(server.editor, 'Ann'));
  const b = await openPage(withName(server.editor, 'Bea'), { viewport: { width: 800, height: 450 }, routed: true });
  const idB = (await pageState(b.page)).clientId;
  const idA = (await pageState(a.page)).clientId;

  // The People panel lists both, with their roles; A is marked as herself.
  await openPeople(a.page);
  await waitFor(async () => (await person(a.page, idB).textContent())?.includes('Bea'),
    { what: 'Bea in Ann\'s People panel' });
  assert.match(await person(a.page, idB).textContent(), /Bea.*editor/);
  assert.match(await person(a.page, idA).textContent(), /Ann.*editor.*you/);
  assert.match(await a.page.locator('#people-toggle').textContent(), /People 2/);
  const bColor = (await pageState(a.page)).people.find((p) => p.id === idB).color;
  assert.match(await person(a.page, idB).locator('.swatch').getAttribute('style'), /background/);

  // Both joined at the spawn point, inside each other's avatar. B steps
  // behind A, then in front of her, facing her: A's picture shows B's avatar
  // there, in B's colour, and her name over it.
  await a.page.locator('#people [data-action="close"]').click();
  const sa = await pageState(a.page);
  const cam = sa.camera;
  const f = forwardOf(cam.yaw);
  const behind = [cam.position[0] - 2 * f[0], cam.position[1], cam.position[2] - 2 * f[2]];
  const presenceOfB = (at) => waitFor(async () => {
    const p = (await pageState(a.page)).people.find((x) => x.id === idB);
    return p && distance(p.camera.position, at) < 0.01;
  }, { timeoutMs: 15000, what: `presence to put Bea at ${at}` });
  b.sendAs({ type: 'set_camera', position: behind, yaw: cam.yaw, pitch: 0 });
  await presenceOfB(behind);
  await stillCanvas(a.page);
  // Near: the default level's ghost stands a few metres ahead.
  const spot = [cam.position[0] + 1.5 * f[0], cam.position[1], cam.position[2] + 1.5 * f[2]];
  const size = await a.page.evaluate(() => ({ width: document.getElementById('view').width, height: document.getElementById('view').height }));
  const proj = (p) => projectPoint(cam, p, { ...size, fov: sa.scene.fov });
  const right = [Math.cos((cam.yaw * Math.PI) / 180), 0, -Math.sin((cam.yaw * Math.PI) / 180)];
  const corner = (side, drop) => proj([spot[0] + side * 0.15 * right[0], spot[1] - drop, spot[2] + side * 0.15 * right[2]]);
  // The middle of the body, well below the eye.
  const box = { x0: corner(-1, 0.4).x, y0: corner(-1, 0.4).y, x1: corner(1, 0.8).x, y1: corner(1, 0.8).y };
  const colorBefore = await boxColor(a.page, box);

  b.sendAs({ type: 'set_camera', position: spot, yaw: cam.yaw + 180, pitch: 0 });
  await presenceOfB(spot);
  let seen = null;
  const colorAfter = await waitFor(async () => {
    seen = await boxColor(a.page, box);
    return chromaDistance(seen, hexColor(bColor)) < chromaDistance(colorBefore, hexColor(bColor)) - 0.05 ? seen : null;
  }, { timeoutMs: 20000, what: `the avatar's colour ${bColor} where Bea stands` }).catch((e) => {
    throw new Error(`${e.message}: box ${JSON.stringify(box)}, ${colorBefore} before, ${seen} now`);
  });
  assert.ok(Math.hypot(...colorAfter.map((v, i) => v - colorBefore[i])) > 20, 'the picture changed there');

  const label = a.page.locator(`#labels .name-label[data-id="${idB}"]`);
  await waitFor(() => label.isVisible(), { timeoutMs: 10000, what: 'Bea\'s name over her avatar' });
  assert.equal(await label.textContent(), 'Bea');
  const lb = await label.boundingBox();
  const eye = proj(spot);
  const rect = await a.page.locator('#view').boundingBox();
  assert.ok(Math.abs(lb.x + lb.width / 2 - (rect.x + eye.x)) < 20, `the label is over her (${lb.x + lb.width / 2} vs ${rect.x + eye.x})`);
  assert.ok(lb.y + lb.height <= rect.y + eye.y, 'above her eye');
  assert.equal(await a.page.locator(`#labels [data-id="${idA}"]`).count(), 0, 'no label for oneself');
  await a.page.screenshot({ path: path.join(artifactDir, 'roomcast-sessions-avatar.png') });

  // B turns round: A is behind her, so B's page hides Ann's label.
  b.sendAs({ type: 'set_camera', position: spot, yaw: cam.yaw, pitch: 0 });
  await waitFor(async () => b.page.locator(`#labels .name-label[data-id="${idA}"]`).isHidden(),
    { timeoutMs: 10000, what: 'Ann\'s label hidden behind Bea' });

  // Go to: A's camera becomes B's.
  await openPeople(a.page);
  await person(a.page, idB).locator('[data-action="goto"]').click();
  const went = await waitFor(async () => {
    const s = await pageState(a.page);
    const p = s.people.find((x) => x.id === idB);
    return distance(s.camera.position, p.camera.position) < 0.01 ? { s, p } : null;
  }, { timeoutMs: 15000, what: 'Ann\'s camera on Bea\'s' });
  assert.ok(Math.abs(went.s.camera.yaw - went.p.camera.yaw) < 0.01);
  assert.ok(Math.abs(went.s.camera.pitch - went.p.camera.pitch) < 0.01);

  // Follow: as B moves, A's camera goes along, until A moves herself.
  await person(a.page, idB).locator('[data-action="follow"]').click();
  await waitFor(() => a.page.locator('#following').isVisible(), { what: 'the following banner' });
  assert.match(await a.page.locator('#following').textContent(), /Following Bea/);
  assert.equal((await pageState(a.page)).following, idB);
  const elsewhere = [spot[0] + 1.5, spot[1], spot[2] - 1];
  b.sendAs({ type: 'set_camera', position: elsewhere, yaw: 30, pitch: -10 });
  await waitFor(async () => {
    const s = await pageState(a.page);
    return distance(s.camera.position, elsewhere) < 0.01 && Math.abs(s.camera.yaw - 30) < 0.01 ? s : null;
  }, { timeoutMs: 15000, what: 'Ann\'s camera to follow Bea' });
  await a.page.locator('#view').focus();
  await a.page.keyboard.down('KeyW');
  await waitFor(async () => (await pageState(a.page)).following === null, { timeoutMs: 5000, what: 'W to stop following' });
  await a.page.keyboard.up('KeyW');
  assert.equal(await a.page.locator('#following').isVisible(), false);
  assert.equal(await person(a.page, idB).locator('[data-action="follow"]').textContent(), 'Follow');

  // An edit by A: B's inspector says who moved it, and the time goes on.
  await a.page.keyboard.press('Tab');
  await b.page.locator('#view').focus();
  await b.page.keyboard.press('Tab');
  for (const p of [a.page, b.page]) {
    await waitFor(async () => (await pageState(p)).mode === 'construct', { what: 'constructor mode' });
    await p.locator('#outliner [data-id="m3"]').click();
    await waitFor(() => p.locator('#inspector .inspector-title code').textContent().then((t) => t === 'm3'),
      { what: 'the inspector on m3' });
  }
  const x = a.page.locator('#inspector [data-field="position"] input[type=text]').first();
  const newX = Math.round((Number(await x.inputValue()) + 0.5) * 100) / 100;
  await x.fill(String(newX));
  await x.press('Enter');
  const changed = b.page.locator('#inspector .inspector-changed');
  await waitFor(async () => /^moved by Ann, (just now|\d+ s ago)$/.test(await changed.textContent()),
    { timeoutMs: 15000, what: 'Bea\'s inspector to say Ann moved m3' });
  assert.equal((await pageState(b.page)).scene.models.find((m) => m.id === 'm3').position[0], newX);
  await waitFor(async () => /^moved by you/.test(await a.page.locator('#inspector .inspector-changed').textContent()),
    { what: 'Ann\'s inspector to say she moved it' });
  await waitFor(async () => /^moved by Ann, [1-9]\d* s ago$/.test(await changed.textContent()),
    { timeoutMs: 5000, what: '"s ago" to count up' });
  // Each marks the other's selection in the outliner, in the other's colour.
  await waitFor(() => b.page.locator('#outliner [data-id="m3"] .dot').count().then((n) => n === 1),
    { what: 'Ann\'s selection marked in Bea\'s outliner' });

  // Someone who joins now learns it from the welcome.
  const c = await openPage(withName(server.editor, 'Cy'), { viewport: { width: 1000, height: 450 } });
  await c.page.locator('#view').focus();
  await c.page.keyboard.press('Tab');
  await c.page.locator('#outliner [data-id="m3"]').click();
  await waitFor(async () => /^moved by Ann, (just now|\d+ s ago)$/.test(
    await c.page.locator('#inspector .inspector-changed').textContent()), { what: 'the newcomer\'s inspector' });

  for (const p of [a, b, c]) assert.deepEqual(p.consoleErrors, []);
  await Promise.all([a.context.close(), b.context.close(), c.context.close()]);
});

test('the Share panel\'s viewer link lets someone watch; a new link shuts it', { timeout: 180000 }, async () => {
  const a = await openPage(withName(server.editor, 'Ann'), { permissions: ['clipboard-read', 'clipboard-write'] });
  await a.page.locator('#share-toggle').click();
  const viewerBox = a.page.locator('#share [data-role="viewer"] input.link');
  await waitFor(async () => (await viewerBox.inputValue()) !== '', { what: 'the viewer link in the Share panel' });
  const viewerLink = await viewerBox.inputValue();
  assert.equal(new URL(viewerLink).origin, new URL(server.base).origin, 'absolute, on this server');
  assert.equal(viewerLink, server.viewer);
  assert.equal(await a.page.locator('#share [data-role="editor"] input.link').inputValue(), server.editor);

  await a.page.locator('#share [data-role="viewer"] [data-action="copy"]').click();
  await waitFor(() => a.page.locator('#share [data-role="viewer"] .share-status').textContent()
    .then((t) => /Copied|Selected/.test(t)), { what: 'the copy to be confirmed' });
  if (/Copied/.test(await a.page.locator('#share [data-role="viewer"] .share-status').textContent())) {
    assert.equal(await a.page.evaluate(() => navigator.clipboard.readText()), viewerLink);
  }

  // A third person opens the viewer link: a viewer, with no Share button.
  const v = await openPage(withName(viewerLink, 'Vic'));
  assert.equal((await pageState(v.page)).role, 'viewer');
  assert.equal(await v.page.locator('#share-toggle').isVisible(), false);
  await openPeople(a.page);
  await waitFor(async () => /Vic.*viewer/.test(await a.page.locator('#people-list').textContent()),
    { what: 'Vic as a viewer in Ann\'s People panel' });

  // A makes a new viewer link (after confirming): Vic is shut out and told so.
  const block = a.page.locator('#share [data-role="viewer"]');
  await block.locator('[data-action="regenerate"]').click();
  assert.ok(await block.locator('.confirm').isVisible(), 'asks first');
  await block.locator('[data-action="cancel"]').click();
  assert.equal(await block.locator('.confirm').isVisible(), false);
  assert.equal(await viewerBox.inputValue(), viewerLink, 'cancel changes nothing');
  await block.locator('[data-action="regenerate"]').click();
  await block.locator('[data-action="confirm"]').click();
  const newLink = await waitFor(async () => {
    const value = await viewerBox.inputValue();
    return value !== viewerLink ? value : null;
  }, { timeoutMs: 15000, what: 'a new viewer link' });
  assert.equal((await pageState(a.page)).links.viewer, newLink);
  assert.equal(await a.page.locator('#share [data-role="editor"] input.link').inputValue(), server.editor,
    'the editor link stays');
  assert.match(await block.locator('.share-status').textContent(), /old one no longer works/);

  const ended = await waitFor(async () => {
    const s = await pageState(v.page);
    return s.state === 'error' ? s : null;
  }, { timeoutMs: 15000, what: 'the viewer to be disconnected' });
  assert.equal(ended.lastError.code, 'unauthorized');
  assert.equal(ended.ended.code, 'link_regenerated');
  await waitFor(() => v.page.locator('#ended').isVisible(), { what: 'the message over the view' });
  assert.match(await v.page.locator('#ended').textContent(), /no longer works.*new viewer link.*Ask an editor/s);
  await v.page.screenshot({ path: path.join(artifactDir, 'roomcast-sessions-regenerated.png') });
  await sleep(1500);
  assert.equal(v.sockets(), 1, 'no reconnecting with the dead link');

  // Ann stays, and the new link works.
  assert.equal((await pageState(a.page)).state, 'connected');
  const w = await openPage(newLink);
  assert.equal((await pageState(w.page)).role, 'viewer');
  for (const p of [a, v, w]) assert.deepEqual(p.consoleErrors, []);
  await Promise.all([a.context.close(), v.context.close(), w.context.close()]);
});

test('the name is asked once, remembered, and changed by rejoining as the same person', { timeout: 120000 }, async () => {
  const n = await openPage(server.editor);
  const prompt = n.page.locator('#name-prompt');
  assert.ok(await prompt.isVisible(), 'a first visit asks for a name');
  const first = await pageState(n.page);
  assert.equal(first.name, '');
  const given = first.people.find((p) => p.id === first.clientId).name;
  assert.ok(given, `the server named us meanwhile (${given})`);
  // The prompt does not take the keyboard: W still walks.
  assert.equal(await n.page.evaluate(() => document.activeElement?.id), 'view');

  await n.page.locator('#name-input').fill('Dee');
  await n.page.locator('#name-input').press('Enter');
  const renamed = await waitFor(async () => {
    const s = await pageState(n.page);
    return s.state === 'connected' && s.people.find((p) => p.id === s.clientId)?.name === 'Dee' ? s : null;
  }, { timeoutMs: 20000, what: 'presence to call us Dee' });
  assert.equal(renamed.clientId, first.clientId, 'the same participant');
  assert.equal(renamed.resumed, true);
  assert.equal(await prompt.isVisible(), false);

  // Remembered: a reload does not ask again.
  await n.page.reload();
  await waitFor(async () => (await pageState(n.page))?.state === 'connected', { what: 'joined again' });
  assert.equal((await pageState(n.page)).name, 'Dee');
  assert.equal(await prompt.isVisible(), false);

  // Changed later from the People panel.
  await openPeople(n.page);
  const self = (await pageState(n.page)).clientId;
  await person(n.page, self).locator('[data-action="rename"]').click();
  assert.ok(await prompt.isVisible());
  assert.equal(await n.page.evaluate(() => document.activeElement?.id), 'name-input', 'asked to rename, it takes the keyboard');
  await n.page.keyboard.press('Control+a');
  await n.page.keyboard.type('Dee Two');
  await n.page.keyboard.press('Enter');
  await waitFor(async () => (await person(n.page, self).textContent())?.includes('Dee Two'),
    { timeoutMs: 20000, what: 'the panel to show the new name' });
  assert.deepEqual(n.consoleErrors, []);
  await n.context.close();
});
