// Shared pieces of the browser tests: the real server binary as a child
// process, Debian's Chromium through playwright-core, and small probes of the
// page's state and pixels.

import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { setTimeout as sleep } from 'node:timers/promises';
import { fileURLToPath } from 'node:url';
import { after, before } from 'node:test';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
export const repoRoot = path.resolve(here, '..', '..');
export const serverBin = process.env.ROOMCAST_BIN
  ? path.resolve(process.env.ROOMCAST_BIN)
  : path.join(repoRoot, 'build', 'release', 'server', 'roomcast');
const chromiumBin = process.env.CHROMIUM || '/usr/bin/chromium';
export const artifactDir = process.env.ROOMCAST_ARTIFACTS || os.tmpdir();

// The machine may have two cores shared with a render pool: be patient.
export const STARTUP_MS = 30000;

export { sleep };

// A copy of the repo's levels folder in a temporary folder, for tests that
// write (uploads, saves). With `still`, the default level's sprites stand
// still, so a frame changes only when the test changes something. remove()
// deletes the copy.
export function copyLevels({ still = false } = {}) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'roomcast-levels-'));
  fs.cpSync(path.join(repoRoot, 'levels'), dir, { recursive: true });
  if (still) {
    const file = path.join(dir, 'default.json');
    const level = JSON.parse(fs.readFileSync(file, 'utf8'));
    for (const s of level.sprites || []) s.target = null;
    fs.writeFileSync(file, JSON.stringify(level, null, 2));
  }
  return { dir, remove: () => fs.rmSync(dir, { recursive: true, force: true }) };
}

// Starts `roomcast --port 0` on the repo's levels (or `levels`, a folder)
// and page and resolves once it has printed its links. stop() ends it
// (SIGTERM, then SIGKILL). Its video frames keep the view's size however
// long they take (`--full-size-under-load`), so that a test machine busy
// with the browser does not halve them (the stream's own tests show that).
export async function startServer(extraArgs = [], { levels = path.join(repoRoot, 'levels') } = {}) {
  if (!fs.existsSync(serverBin)) {
    throw new Error(`no server binary at ${serverBin}: build it, or set ROOMCAST_BIN`);
  }
  // Each server keeps its sessions' journals in a folder of its own.
  const stateDir = fs.mkdtempSync(path.join(os.tmpdir(), 'roomcast-state-'));
  const args = ['--port', '0', '--levels', levels, '--level', 'default',
    '--web', path.join(repoRoot, 'web'), '--state-dir', stateDir, '--full-size-under-load', ...extraArgs];
  const child = spawn(serverBin, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  const killOnExit = () => child.kill('SIGKILL');
  process.on('exit', killOnExit);

  let stdout = '';
  let stderr = '';
  // Keep the tail of the server's log for failure messages, bounded.
  child.stderr.on('data', (d) => { stderr = (stderr + d).slice(-65536); });
  const links = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => fail(new Error('no editor link on stdout in time')), STARTUP_MS);
    function fail(err) {
      clearTimeout(timer);
      child.kill('SIGKILL');
      reject(new Error(`${err.message}\nstdout:\n${stdout}\nstderr:\n${stderr}`));
    }
    child.on('error', fail);
    child.on('exit', (code, signal) => fail(new Error(`server exited (${code ?? signal})`)));
    child.stdout.on('data', (d) => {
      stdout = (stdout + d).slice(-65536);
      const base = /roomcast listening on (https?:\/\/\S+)/.exec(stdout);
      const editor = /editor link: (https?:\/\/\S+)/.exec(stdout);
      const viewer = /viewer link: (https?:\/\/\S+)/.exec(stdout);
      if (base && editor && viewer) {
        clearTimeout(timer);
        child.removeAllListeners('exit');
        resolve({ base: base[1], editor: editor[1], viewer: viewer[1] });
      }
    });
  });

  let exited = false;
  child.on('exit', () => { exited = true; });
  return {
    ...links,
    stderr: () => stderr,
    // What the server printed so far (the admin token's line follows the links).
    stdout: () => stdout,
    async stop() {
      process.off('exit', killOnExit);
      if (!exited) {
        const gone = new Promise((r) => child.once('exit', r));
        child.kill('SIGTERM');
        const t = setTimeout(() => child.kill('SIGKILL'), 5000);
        await gone;
        clearTimeout(t);
      }
      fs.rmSync(stateDir, { recursive: true, force: true });
    },
  };
}

// The project's link emulator (bench/latency/link_proxy.cpp), built beside the
// server: ROOMCAST_LINK, else build/.../bench/roomcast-link next to
// ROOMCAST_BIN's build.
export const linkBin = process.env.ROOMCAST_LINK
  ? path.resolve(process.env.ROOMCAST_LINK)
  : path.join(path.dirname(serverBin), '..', 'bench', 'roomcast-link');

// Starts roomcast-link on a free port in front of `target` (host:port),
// adding `delayMs` of one-way delay each way and `mbps` (0: no limit); resolves
// to {port, stop()} once it listens.
export async function startLink(target, { delayMs = 0, mbps = 0 } = {}) {
  if (!fs.existsSync(linkBin)) {
    throw new Error(`no link emulator at ${linkBin}: build the benchmarks, or set ROOMCAST_LINK`);
  }
  const child = spawn(linkBin, ['--listen', '0', '--target', target, '--delay', String(delayMs),
    '--rate', String(mbps)], { stdio: ['ignore', 'pipe', 'pipe'] });
  const killOnExit = () => child.kill('SIGKILL');
  process.on('exit', killOnExit);
  let out = '';
  const port = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => fail(new Error('roomcast-link printed no port in time')), STARTUP_MS);
    function fail(err) {
      clearTimeout(timer);
      child.kill('SIGKILL');
      reject(new Error(`${err.message}\n${out}`));
    }
    child.on('error', fail);
    child.on('exit', (code, signal) => fail(new Error(`roomcast-link exited (${code ?? signal})`)));
    const take = (d) => {
      out = (out + d).slice(-4096);
      const m = /roomcast-link: 127\.0\.0\.1:(\d+)/.exec(out);
      if (!m) return;
      clearTimeout(timer);
      child.removeAllListeners('exit');
      resolve(Number(m[1]));
    };
    child.stdout.on('data', take);
    child.stderr.on('data', (d) => { out = (out + d).slice(-4096); });
  });
  return {
    port,
    async stop() {
      process.off('exit', killOnExit);
      if (child.exitCode !== null || child.signalCode !== null) return;
      const gone = new Promise((r) => child.once('exit', r));
      child.kill('SIGTERM');
      await gone;
    },
  };
}

// A test file's server on a copy of the levels whose sprites stand still,
// and its browser: before and after hooks that set and clear the returned
// object's levels, server and browser.
export function stillServerAndBrowser(extraArgs = []) {
  const ctx = {};
  before(async () => {
    ctx.levels = copyLevels({ still: true });
    ctx.server = await startServer(extraArgs, { levels: ctx.levels.dir });
    ctx.browser = await launchBrowser();
  });
  after(async () => {
    await ctx.browser?.close();
    await ctx.server?.stop();
    ctx.levels?.remove();
  });
  return ctx;
}

// An editor's page on `link` in constructor mode, in `context` (tabs of one
// context share the clipboard, as tabs of one browser do): its console
// errors and page errors collected, and the messages it sends.
export async function openConstructorTab(context, link) {
  const page = await context.newPage();
  const consoleErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  const sent = recordSentMessages(page);
  await page.goto(link);
  await waitFor(async () => (await pageState(page))?.framesDrawn > 0, { timeoutMs: 30000, what: 'a first frame' });
  await page.locator('#view').focus();
  await page.keyboard.press('Tab');
  await waitFor(async () => (await pageState(page)).mode === 'construct', { timeoutMs: 5000, what: 'constructor mode' });
  return { page, consoleErrors, sent };
}

// The same in a new context of `browser`.
export async function openConstructorPage(browser, link) {
  const context = await browser.newContext({ viewport: { width: 1100, height: 620 } });
  return { context, ...(await openConstructorTab(context, link)) };
}

// The view as the handles are drawn in it: project a world point to page
// coordinates, and the arrow length the server uses at the centre
// (renderer/handles.cpp: 16% of the view's height).
export async function handleView(page, centre) {
  const s = await pageState(page);
  const box = await page.locator('#view').boundingBox();
  const size = { width: s.view.width, height: s.view.height, fov: s.scene.fov ?? 60 };
  const cam = s.camera;
  const yaw = (cam.yaw * Math.PI) / 180;
  const pitch = (cam.pitch * Math.PI) / 180;
  const forward = [-Math.sin(yaw) * Math.cos(pitch), Math.sin(pitch), -Math.cos(yaw) * Math.cos(pitch)];
  const depth = forward.reduce((sum, f, i) => sum + f * (centre[i] - cam.position[i]), 0);
  const length = 0.16 * 2 * depth * Math.tan((size.fov * Math.PI) / 360);
  const at = (p) => {
    const q = projectPoint(cam, p, size);
    return { x: box.x + (q.x * box.width) / size.width, y: box.y + (q.y * box.height) / size.height };
  };
  return { at, length };
}

// Presses at world point `from`, moves through `path` (world points) and lets
// go; `during()` runs, the button held, once half of the path is done.
export async function dragThrough(page, view, from, path, { pauseMs = 0, during = null } = {}) {
  const a = view.at(from);
  await page.mouse.move(a.x, a.y);
  await page.mouse.down();
  for (const [k, p] of path.entries()) {
    const q = view.at(p);
    await page.mouse.move(q.x, q.y, { steps: 4 });
    if (pauseMs) await sleep(pauseMs);
    if (during && k === Math.floor(path.length / 2)) await during();
  }
  await page.mouse.up();
}

// An Alt+drag (constructor mode's orbit) from the view's centre, `steps`
// moves of `stepPx` to the right.
export async function altDragAcross(page, steps, stepPx) {
  const box = await page.locator('#view').boundingBox();
  const [cx, cy] = [box.x + box.width / 2, box.y + box.height / 2];
  await page.keyboard.down('Alt');
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  for (let i = 1; i <= steps; i++) await page.mouse.move(cx + i * stepPx, cy);
  await page.mouse.up();
  await page.keyboard.up('Alt');
  return { cx, cy };
}

// The page's camera once it has held still for a while (the server's, from
// the frames and presence), and moved from `changedFrom` when that is given.
export async function settledCamera(page, changedFrom = null) {
  let last = null;
  return waitFor(async () => {
    const c = (await pageState(page)).camera;
    const same = last && distance(c.position, last.position) < 1e-4 && Math.abs(c.yaw - last.yaw) < 1e-3;
    const moved = !changedFrom || distance(c.position, changedFrom.position) > 0.05 ||
      Math.abs(c.yaw - changedFrom.yaw) > 0.5;
    last = c;
    await sleep(250);
    return same && moved ? c : null;
  }, { timeoutMs: 15000, what: 'the camera to move and settle' });
}

// extraArgs: more Chromium switches (a host resolver rule, certificate errors).
export function launchBrowser(extraArgs = []) {
  return chromium.launch({
    executablePath: chromiumBin,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync', ...extraArgs],
    timeout: STARTUP_MS,
  });
}

// Polls fn until it returns a truthy value, which it resolves to; throws
// with `what` (and the last value seen) after timeoutMs.
export async function waitFor(fn, { timeoutMs = 20000, everyMs = 50, what = 'condition' } = {}) {
  const end = Date.now() + timeoutMs;
  let last;
  for (;;) {
    last = await fn();
    if (last) return last;
    if (Date.now() > end) {
      throw new Error(`timed out after ${timeoutMs} ms waiting for ${what}; last: ${JSON.stringify(last)}`);
    }
    await sleep(everyMs);
  }
}

export const pageState = (page) => page.evaluate(() => {
  const s = window.roomcast;
  return s ? JSON.parse(JSON.stringify(s)) : null;
});

// The canvas in numbers: its size, whether it holds more than one colour,
// and a 16x16 grid of RGB samples to compare two moments with.
export const canvasProbe = (page) => page.evaluate(() => {
  const c = document.getElementById('view');
  if (!c || !c.width || !c.height) return null;
  const { data } = c.getContext('2d').getImageData(0, 0, c.width, c.height);
  let uniform = true;
  for (let i = 4; i < data.length; i += 4) {
    if (data[i] !== data[0] || data[i + 1] !== data[1] || data[i + 2] !== data[2]) {
      uniform = false;
      break;
    }
  }
  const samples = [];
  for (let j = 0; j < 16; j++) {
    for (let i = 0; i < 16; i++) {
      const x = Math.floor(((i + 0.5) * c.width) / 16);
      const y = Math.floor(((j + 0.5) * c.height) / 16);
      const o = (y * c.width + x) * 4;
      samples.push(data[o], data[o + 1], data[o + 2]);
    }
  }
  return { width: c.width, height: c.height, uniform, samples };
});

// Mean absolute difference of two probes' samples, 0..255.
export function pictureDifference(a, b) {
  let sum = 0;
  for (let i = 0; i < a.samples.length; i++) sum += Math.abs(a.samples[i] - b.samples[i]);
  return sum / a.samples.length;
}

export function distance(a, b) {
  return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

// Records the JSON text messages the page sends on its WebSockets, with the
// time each was seen, without touching the traffic.
export function recordSentMessages(page) {
  const sent = [];
  page.on('websocket', (ws) => {
    ws.on('framesent', ({ payload }) => {
      if (typeof payload !== 'string') return;
      try {
        sent.push({ at: Date.now(), message: JSON.parse(payload) });
      } catch {
        sent.push({ at: Date.now(), message: { type: '(not json)', payload } });
      }
    });
  });
  return sent;
}

// The mean brightness of the canvas, 0..255: (r + g + b) / 3 over every
// other pixel of every other row.
export const canvasBrightness = (page) => page.evaluate(() => {
  const c = document.getElementById('view');
  if (!c || !c.width || !c.height) return null;
  const { data } = c.getContext('2d').getImageData(0, 0, c.width, c.height);
  let sum = 0;
  let n = 0;
  for (let y = 0; y < c.height; y += 2) {
    for (let x = 0; x < c.width; x += 2) {
      const o = (y * c.width + x) * 4;
      sum += data[o] + data[o + 1] + data[o + 2];
      n += 1;
    }
  }
  return sum / (3 * n);
});

// Where a world point shows in a frame of width x height seen from camera
// ({position, yaw, pitch}, degrees) with a vertical field of view fov: pixel
// coordinates, or null behind the camera. The protocol's conventions: yaw 0
// looks toward -Z, positive yaw turns left, positive pitch looks up.
export function projectPoint(camera, point, { width, height, fov = 60 }) {
  const yaw = (camera.yaw * Math.PI) / 180;
  const pitch = (camera.pitch * Math.PI) / 180;
  const d = point.map((v, i) => v - camera.position[i]);
  const forward = [-Math.sin(yaw) * Math.cos(pitch), Math.sin(pitch), -Math.cos(yaw) * Math.cos(pitch)];
  const right = [Math.cos(yaw), 0, -Math.sin(yaw)];
  const up = [Math.sin(yaw) * Math.sin(pitch), Math.cos(pitch), Math.cos(yaw) * Math.sin(pitch)];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const depth = dot(d, forward);
  if (depth <= 0.01) return null;
  const t = Math.tan((fov * Math.PI) / 360);
  const aspect = width / height;
  return {
    x: width / 2 + (dot(d, right) / depth / (t * aspect)) * (width / 2),
    y: height / 2 - (dot(d, up) / depth / t) * (height / 2),
  };
}
