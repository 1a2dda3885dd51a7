// What flushing every op before its `applied` costs (docs/durability.md
// "When things are written"): for each server binary given, on the default
// level with its state folder on the disk measured, three editors keep 16
// edits in flight each (ops a second for the session), then 1 in flight each
// (send to `applied`, p50 and p99); and the disk's own fdatasync of a small
// append, p50 and p99. Run from the checkout, after a Release build:
//   node --experimental-websocket bench/latency/journal_commit.mjs \
//       [--bin build/release/server/roomcast] [--baseline OTHER_BINARY] \
//       [--seconds 5] [--state-root build/bench/journal]
// (--baseline: another build to compare in the same run, e.g. one whose
// journal is flushed on a timer.)
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const args = process.argv.slice(2);
const opt = (name, fallback) => {
  const i = args.indexOf(name);
  return i >= 0 && i + 1 < args.length ? args[i + 1] : fallback;
};
const seconds = Number(opt('--seconds', '5'));
const stateRoot = path.resolve(opt('--state-root', path.join(repo, 'build/bench/journal')));
const bins = [['this build', path.resolve(opt('--bin', path.join(repo, 'build/release/server/roomcast')))]];
if (opt('--baseline', '')) bins.push(['baseline', path.resolve(opt('--baseline', ''))]);

const percentile = (sorted, p) => sorted[Math.min(sorted.length - 1, Math.floor(p * sorted.length))];

// The disk's own flush: a 200-byte append and fdatasync, as the journal does.
function fdatasyncTimes(dir, n = 300) {
  const file = path.join(dir, 'fdatasync-probe');
  const fd = fs.openSync(file, 'a');
  const line = Buffer.alloc(200, 'x');
  const times = [];
  for (let i = 0; i < n; ++i) {
    fs.writeSync(fd, line);
    const t0 = performance.now();
    fs.fdatasyncSync(fd);
    times.push(performance.now() - t0);
  }
  fs.closeSync(fd);
  fs.rmSync(file);
  return times.sort((a, b) => a - b);
}

async function startServer(bin, stateDir) {
  const child = spawn(bin, ['--port', '0', '--levels', path.join(repo, 'levels'), '--level', 'default',
    '--web', path.join(repo, 'web'), '--state-dir', stateDir, '--max-messages-per-second', '100000',
    '--log-level', 'warn'], { stdio: ['ignore', 'pipe', 'pipe'] });
  let out = '';
  const links = await new Promise((resolve, reject) => {
    child.on('exit', (code) => reject(new Error(`${bin} exited (${code})`)));
    child.stdout.on('data', (d) => {
      out += d;
      const base = /roomcast listening on (http:\/\/\S+)/.exec(out);
      const editor = /editor link: (http:\/\/\S+)/.exec(out);
      // The token is in the link's fragment (older builds put it in the query).
      const link = editor && new URL(editor[1]);
      const token = link && (new URLSearchParams(link.hash.slice(1)).get('token') ?? link.searchParams.get('token'));
      if (base && token) resolve({ base: base[1], token });
    });
  });
  child.removeAllListeners('exit');
  return { ...links, child };
}

// One editor: a socket, its light, and the times from each send to its applied.
async function editor(server, name) {
  const ws = new WebSocket(server.base.replace(/^http/, 'ws') + '/ws');
  const sent = new Map();
  const e = { ws, seq: 1, done: 0, times: [], inFlight: 0, onAck: null };
  ws.onmessage = (m) => {
    if (typeof m.data !== 'string') return;
    const msg = JSON.parse(m.data);
    if (msg.type === 'welcome') e.welcome?.(msg);
    if (msg.re === undefined || !sent.has(msg.re)) return;
    if (msg.type !== 'applied') throw new Error(`${name}: ${m.data}`);
    e.times.push(performance.now() - sent.get(msg.re));
    sent.delete(msg.re);
    ++e.done;
    --e.inFlight;
    e.onAck?.();
  };
  await new Promise((r) => { ws.onopen = r; });
  const welcome = await new Promise((r, reject) => {
    e.welcome = r;
    const late = setTimeout(() => reject(new Error(`${name}: no welcome within 10 s`)), 10000);
    e.welcome = (msg) => { clearTimeout(late); r(msg); };
    ws.send(JSON.stringify({ type: 'hello', protocol: 1, session: 'lobby', token: server.token, name, width: 64, height: 48 }));
  });
  e.send = (op) => {
    const s = ++e.seq;
    sent.set(s, performance.now());
    ++e.inFlight;
    ws.send(JSON.stringify({ type: 'edit', seq: s, ...op }));
  };
  e.welcome = null;
  return { e, welcome };
}

// Each editor keeps `depth` edits in flight for `seconds`: ops a second for
// the session, and the send-to-applied times.
async function load(editors, lights, depth) {
  let power = 0;
  let stop = false;
  for (const e of editors) { e.times = []; e.done = 0; }
  const t0 = performance.now();
  const finished = editors.map((e, i) => new Promise((resolve) => {
    const top = () => {
      if (stop) { if (e.inFlight === 0) resolve(); return; }
      while (e.inFlight < depth) e.send({ op: 'update_light', id: lights[i % lights.length], power: 1 + (++power % 100) / 100 });
    };
    e.onAck = top;
    top();
  }));
  await new Promise((r) => setTimeout(r, seconds * 1000));
  stop = true;
  const elapsed = (performance.now() - t0) / 1000;
  await Promise.all(finished);
  const done = editors.reduce((n, e) => n + e.done, 0);
  const times = editors.flatMap((e) => e.times).sort((a, b) => a - b);
  return { opsPerSecond: done / elapsed, p50: percentile(times, 0.5), p99: percentile(times, 0.99), n: times.length };
}

fs.mkdirSync(stateRoot, { recursive: true });
const rows = [];
for (const [label, bin] of bins) {
  const stateDir = fs.mkdtempSync(path.join(stateRoot, 'state-'));
  const server = await startServer(bin, stateDir);
  const joined = [];
  for (let i = 0; i < 3; ++i) joined.push(await editor(server, `bench${i}`));
  const lights = joined[0].welcome.scene.lights.map((l) => l.id);
  if (lights.length === 0) throw new Error('the default level has no lights to edit');
  const editors = joined.map((j) => j.e);
  const deep = await load(editors, lights, 16);
  const one = await load(editors, lights, 1);
  for (const e of editors) e.ws.close();
  server.child.kill('SIGTERM');
  await new Promise((r) => server.child.on('exit', r));
  fs.rmSync(stateDir, { recursive: true, force: true });
  rows.push({ label, bin, deep, one });
}
const sync = fdatasyncTimes(stateRoot);
console.log(`fdatasync of a 200-byte append in ${stateRoot}: p50 ${percentile(sync, 0.5).toFixed(2)} ms, p99 ${percentile(sync, 0.99).toFixed(2)} ms (${sync.length})`);
console.log(`${seconds} s a phase, 3 editors, update_light ops`);
console.log('server       | 16 in flight each: ops/s | p50 ms | p99 ms | 1 in flight each: ops/s | p50 ms | p99 ms');
for (const r of rows) {
  const f = (x) => x.toFixed(2).padStart(6);
  console.log(`${r.label.padEnd(12)} | ${r.deep.opsPerSecond.toFixed(0).padStart(24)} | ${f(r.deep.p50)} | ${f(r.deep.p99)} | ${r.one.opsPerSecond.toFixed(0).padStart(23)} | ${f(r.one.p50)} | ${f(r.one.p99)}`);
}
process.exit(0);
