// What a batch op costs the server: on the default level, batches of N
// add_model members (crates laid out on a grid) and then of N update_model
// members of those crates, each timed from the send to its applied
// (loopback, one client). Run from the checkout, after a Release build:
//   node --experimental-websocket bench/latency/batch_cost.mjs
// (ROOMCAST_BIN picks another server binary.) A batch must fit the 64 KiB
// message limit, hence 600 adds at most.
import { startServer } from '../../tests/browser/harness.mjs';
const server = await startServer();
const token = new URL(server.editor).searchParams.get('token');
const url = server.base.replace(/^http/, 'ws') + '/ws';
const ws = new WebSocket(url);
const waiters = [];
ws.onmessage = (e) => {
  if (typeof e.data !== 'string') return;
  const m = JSON.parse(e.data);
  for (const w of [...waiters]) if (w.want(m)) { waiters.splice(waiters.indexOf(w), 1); w.resolve(m); }
};
const next = (want) => new Promise((resolve) => waiters.push({ want, resolve }));
await new Promise((r) => { ws.onopen = r; });
ws.send(JSON.stringify({ type: 'hello', protocol: 1, session: 'lobby', token, name: 'bench', width: 64, height: 48 }));
const welcome = await next((m) => m.type === 'welcome');
let seq = 1;
async function batch(ops) {
  const t0 = performance.now();
  const s = ++seq;
  ws.send(JSON.stringify({ type: 'edit', seq: s, op: 'batch', ops }));
  const m = await next((x) => x.re === s);
  if (m.type !== 'applied') throw new Error(JSON.stringify(m));
  return [performance.now() - t0, m];
}
const asset = 'assets/crate.obj';
console.log(`default level: ${welcome.scene.models.length} models`);
for (const n of [50, 200, 600]) {
  const [tAdd, added] = await batch(Array.from({ length: n }, (_, i) => ({ op: 'add_model', asset, position: [(i % 40) * 0.6 - 12, 0, -Math.floor(i / 40) * 0.6] })));
  const ids = added.op.ops.map((o) => o.id);
  const times = [];
  for (let k = 0; k < 5; ++k) {
    const [t] = await batch(ids.map((id, i) => ({ op: 'update_model', id, position: [(i % 40) * 0.6 - 12, k * 0.1, -Math.floor(i / 40) * 0.6] })));
    times.push(t);
  }
  times.sort((a, b) => a - b);
  console.log(`${n} adds: ${tAdd.toFixed(0)} ms; ${n} updates: median ${times[2].toFixed(0)} ms of 5`);
}
ws.close();
await server.stop();
process.exit(0);
