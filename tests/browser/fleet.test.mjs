// Fleet mode in the browser: two nodes sharing one redis-server serve one
// session; a light added on the page of one node shows on the page of the
// other, and its undo there too, each page rendering from its own node.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import {
  startServer, launchBrowser, openConstructorPage, waitFor, pageState, canvasBrightness, copyLevels,
} from './harness.mjs';

const redisBin = '/usr/bin/redis-server';

// A port nobody listens on now.
function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.on('error', reject);
    s.listen(0, '127.0.0.1', () => { const { port } = s.address(); s.close(() => resolve(port)); });
  });
}

// redis-server on loopback until stopped; resolves once it accepts connections.
async function startRedis() {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'roomcast-redis-'));
  const port = await freePort();
  const child = spawn(redisBin, ['--port', String(port), '--bind', '127.0.0.1', '--dir', dir, '--save', '',
    '--appendonly', 'yes', '--appendfsync', 'always'], { stdio: 'ignore' });
  process.on('exit', () => child.kill('SIGKILL'));
  await waitFor(() => new Promise((resolve) => {
    const c = net.connect(port, '127.0.0.1', () => { c.end(); resolve(true); });
    c.on('error', () => resolve(false));
  }), { timeoutMs: 20000, what: 'redis-server accepting connections' });
  return {
    url: `redis://127.0.0.1:${port}`,
    stop() { child.kill('SIGKILL'); fs.rmSync(dir, { recursive: true, force: true }); },
  };
}

const ctx = {};
before(async () => {
  if (!fs.existsSync(redisBin)) return;
  ctx.levels = copyLevels({ still: true });
  ctx.redis = await startRedis();
  ctx.rc1 = await startServer(['--redis', ctx.redis.url, '--node-id', 'rc1'], { levels: ctx.levels.dir });
  ctx.rc2 = await startServer(['--redis', ctx.redis.url, '--node-id', 'rc2'], { levels: ctx.levels.dir });
  ctx.browser = await launchBrowser();
});
after(async () => {
  await ctx.browser?.close();
  await ctx.rc2?.stop();
  await ctx.rc1?.stop();
  ctx.redis?.stop();
  ctx.levels?.remove();
});

test('a light added on one node\'s page shows on the other node\'s page, and so does its undo', { timeout: 120000 }, async (t) => {
  if (!ctx.rc1) return t.skip('redis-server is not installed');
  // The same session, its link from rc1, opened once on each node.
  const token = new URLSearchParams(new URL(ctx.rc1.editor).hash.slice(1)).get('token');
  const on = (server) => `${server.base}/?session=lobby#token=${token}`;
  const ann = await openConstructorPage(ctx.browser, on(ctx.rc1));
  const bob = await openConstructorPage(ctx.browser, on(ctx.rc2));
  const lightsBefore = (await pageState(bob.page)).scene.lights.length;
  const before = await canvasBrightness(bob.page);

  // rc1 made the session and took its lease when it started, long before.
  await ann.page.locator('#add-light').click();
  const added = await waitFor(async () => {
    const s = await pageState(bob.page);
    return s.lastApplied?.op?.op === 'add_light' ? s : null;
  }, { timeoutMs: 10000, what: 'the light on the other node\'s page' });
  const light = added.lastApplied.op;
  assert.equal(added.scene.lights.length, lightsBefore + 1);
  assert.match(added.lastApplied.by, /^rc1-/, 'made by Ann, a participant of rc1');
  const brighter = await waitFor(async () => {
    const b = await canvasBrightness(bob.page);
    return b > before + 2 ? b : null;
  }, { timeoutMs: 10000, what: 'rc2 rendering the light' });
  t.diagnostic(`rc2's view: mean brightness ${before.toFixed(1)} before, ${brighter.toFixed(1)} after`);

  // Ann's undo, kept by the session's owner, takes it away on both pages.
  await ann.page.locator('#view').focus();
  await ann.page.keyboard.press('Control+z');
  await waitFor(async () => {
    const s = await pageState(bob.page);
    return s.lastApplied?.op?.op === 'remove_light' && s.lastApplied.op.id === light.id ? s : null;
  }, { timeoutMs: 10000, what: 'the undo on rc2\'s page' });
  assert.deepEqual(ann.consoleErrors, []);
  assert.deepEqual(bob.consoleErrors, []);
});
