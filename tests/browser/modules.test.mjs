// The page's modules that need no browser, run in Node: the scene copy
// following applied ops, the upload order, placement ahead of the camera,
// the seq-to-control bookkeeping (resends after a resume included), the
// throttle, names, who changed what, labels' projection, following, links,
// the frame header, and turning ahead of the frames (the warp's homography,
// the camera estimate and its turn rate against the server's).

import assert from 'node:assert/strict';
import { test } from 'node:test';
import { setTimeout as sleep } from 'node:timers/promises';
import { ApiError, uploadOrder } from '../../web/js/net/api.js';
import { adminError, pastedLink } from '../../web/js/page/landing.js';
import { whenText } from '../../web/js/editor/history.js';
import { objectsInBox } from '../../web/js/editor/box_select.js';
import { ChangeLog, agoText, verbOf } from '../../web/js/editor/changes.js';
import { socketUrl } from '../../web/js/net/connection.js';
import { labelPlacement, projectToView } from '../../web/js/people/labels.js';
import { cleanName, readName } from '../../web/js/people/name.js';
import { Follower } from '../../web/js/people/people.js';
import { absoluteLink, tokenOf } from '../../web/js/people/share.js';
import { takeLink, withoutToken } from '../../web/js/net/link.js';
import { Throttle, formatNumber } from '../../web/js/ui/fields.js';
import {
  alongLine, dragResult, frameRay, framePixel, groupOps, ringStep, snapped,
} from '../../web/js/editor/handle_math.js';
import { DEFAULT_SNAP, readSnap } from '../../web/js/editor/handles.js';
import { pointAhead } from '../../web/js/input/picker.js';
import { Requests } from '../../web/js/net/requests.js';
import { SceneStore, kindOf } from '../../web/js/editor/scene.js';
import { readTurnAhead } from '../../web/js/view/turn_ahead.js';
import { parseHeader } from '../../web/js/view/viewer.js';
import {
  PITCH_LIMIT, TURN_DEG_PER_S, TurnEstimate, angleDelta, applyWarp, turnRates, warpMatrix,
} from '../../web/js/view/warp.js';
import fs from 'node:fs';
import { repoRoot } from './harness.mjs';

const welcomeScene = () => ({
  models: [
    { id: 'm1', asset: 'assets/a.obj', position: [0, 0, 0] },
    { id: 'm2', asset: 'assets/b.obj', position: [1, 0, 0], scale: 2 },
    { id: 'm3', asset: 'assets/c.obj', position: [2, 0, 0] },
  ],
  lights: [{ id: 'l1', position: [0, 2, 0], power: 6, color: '#ffffff' }],
  sprites: [{ id: 's1', texture: 'assets/g.png', position: [0, 0, 1], target: [0, 0, 5], speed: 1 }],
  ambient: 0.15,
});

test('the scene fills in the protocol\'s defaults', () => {
  const scene = new SceneStore();
  scene.reset(welcomeScene());
  const m2 = scene.find('m2');
  assert.deepEqual(m2.scale, [2, 2, 2], 'a number scale is a vec3');
  assert.equal(m2.color, '#c8c8c8');
  assert.equal(m2.pivot, 'base');
  assert.equal(scene.data.sun, null, 'no sun means no sun');
  assert.equal(scene.find('s1').billboard, true);
  assert.equal(scene.data.fov, 60);
});

test('applied ops add, update and remove the object they name', () => {
  const scene = new SceneStore();
  scene.reset(welcomeScene());
  const changes = [];
  scene.addEventListener('change', (e) => changes.push(e.detail));

  scene.apply({ op: 'add_light', id: 'l2', position: [1, 1, 1], power: 5, color: '#ff0000' });
  assert.deepEqual(scene.find('l2'), { id: 'l2', position: [1, 1, 1], power: 5, color: '#ff0000' });
  // An update carries the object's full new values: it replaces it.
  scene.apply({ op: 'update_model', id: 'm1', asset: 'assets/a.obj', position: [5, 0, 0], rotation: [0, 90, 0],
    scale: [1, 1, 1], color: '#123456', pivot: 'center', backface_cull: true });
  assert.deepEqual(scene.find('m1').position, [5, 0, 0]);
  assert.equal(scene.find('m1').pivot, 'center');
  scene.apply({ op: 'update_sprite', id: 's1', texture: 'assets/g.png', position: [0, 0, 1], target: null,
    speed: 1, loop: false, billboard: true, yaw: 0, size: [1, 1] });
  assert.equal(scene.find('s1').target, null, 'target null stops the sprite');

  scene.apply({ op: 'remove_model', id: 'm2' });
  assert.deepEqual(scene.data.models.map((m) => m.id), ['m1', 'm3']);
  // The undo of a remove comes back at its place.
  scene.apply({ op: 'add_model', id: 'm2', index: 1, asset: 'assets/b.obj', position: [1, 0, 0] });
  assert.deepEqual(scene.data.models.map((m) => m.id), ['m1', 'm2', 'm3']);
  assert.equal(scene.find('m2').index, undefined, 'index is not a field of the model');

  assert.deepEqual(changes.map((c) => `${c.action} ${c.id}`),
    ['add l2', 'update m1', 'update s1', 'remove m2', 'add m2']);
});

test('the sun and the ambient light follow set_sun and set_ambient', () => {
  const scene = new SceneStore();
  scene.reset(welcomeScene());
  scene.apply({ op: 'set_sun', direction: [0, -1, 0], power: 0.5, color: '#ffeedd' });
  assert.deepEqual(scene.data.sun, { direction: [0, -1, 0], power: 0.5, color: '#ffeedd' });
  scene.apply({ op: 'set_sun', remove: true });
  assert.equal(scene.data.sun, null, 'undoing the sun\'s creation removes it');
  scene.apply({ op: 'set_ambient', ambient: 0.4 });
  assert.equal(scene.data.ambient, 0.4);
  assert.deepEqual(scene.find('ambient'), { ambient: 0.4 });
});

test('load_level replaces the whole scene; save_level changes nothing', () => {
  const scene = new SceneStore();
  scene.reset(welcomeScene());
  const resets = [];
  scene.addEventListener('reset', (e) => resets.push(e.detail.reason));
  assert.equal(scene.apply({ op: 'save_level', level: 'x' }), null);
  assert.equal(scene.data.models.length, 3);
  scene.apply({ op: 'load_level', level: 'other', scene: { models: [{ id: 'm9', asset: 'assets/z.obj', position: [0, 0, 0] }] } });
  assert.deepEqual(scene.data.models.map((m) => m.id), ['m9']);
  assert.deepEqual(scene.data.lights, []);
  assert.deepEqual(resets, ['load_level']);
});

test('ids tell their kind', () => {
  assert.equal(kindOf('m12'), 'model');
  assert.equal(kindOf('l1'), 'light');
  assert.equal(kindOf('s3'), 'sprite');
  assert.equal(kindOf('sun'), 'sun');
  assert.equal(kindOf('c1'), null);
  assert.equal(kindOf(null), null);
});

test('uploads go material libraries first, then textures, then OBJs', () => {
  const names = uploadOrder(['a.obj', 'b.png', 'c.MTL', 'd.txt', 'e.mtl', 'f.obj'].map((name) => ({ name })))
    .map((f) => f.name);
  assert.deepEqual(names, ['c.MTL', 'e.mtl', 'b.png', 'a.obj', 'f.obj', 'd.txt']);
  // JPEG textures go with the PNGs, before the OBJ whose MTL names them.
  const withJpeg = uploadOrder(['m.obj', 'w.JPG', 'm.mtl', 'f.jpeg'].map((name) => ({ name }))).map((f) => f.name);
  assert.deepEqual(withJpeg, ['m.mtl', 'w.JPG', 'f.jpeg', 'm.obj']);
  // A glTF's buffer and images go before it; a .glb is a model like an OBJ.
  const gltf = uploadOrder(['t.gltf', 'c.glb', 't.png', 't.bin'].map((name) => ({ name }))).map((f) => f.name);
  assert.deepEqual(gltf, ['t.bin', 't.png', 't.gltf', 'c.glb']);
});

test('over background, things go 3 m ahead of the camera at its feet', () => {
  assert.deepEqual(pointAhead({ position: [0, 1.7, 4], yaw: 0, pitch: -30 }), [0, 0, 1]);
  // Yaw 90 looks toward -X.
  assert.deepEqual(pointAhead({ position: [0, 2.7, 0], yaw: 90, pitch: 0 }), [-3, 1, 0]);
});

test('an error answers the request that caused it, and only ours are ours', async () => {
  let seq = 0;
  const sent = [];
  const requests = new Requests({ send: (m) => { sent.push(m); return ++seq; }, clientId: () => 'c1' });
  const settled = [];
  requests.addEventListener('settled', (e) => settled.push(e.detail));

  const refused = requests.request({ type: 'edit', op: 'update_light', id: 'l1', power: -1 }, 'l1.power');
  const accepted = requests.request({ type: 'edit', op: 'add_light', position: [0, 0, 0] }, 'add.light');
  assert.equal(requests.pendingCount('l1.power'), 1);
  assert.equal(requests.handle({ type: 'error', re: 1, code: 'invalid_argument', message: 'power: bad' }), true);
  await assert.rejects(refused, (e) => e.code === 'invalid_argument');
  // Someone else's applied echoes their own seq: not an answer to ours.
  assert.equal(requests.handle({ type: 'applied', by: 'c2', re: 2, op: {} }), false);
  assert.equal(requests.handle({ type: 'applied', by: 'c1', re: 2, op: { op: 'add_light', id: 'l9' } }), true);
  assert.equal((await accepted).op.id, 'l9');
  assert.equal(requests.handle({ type: 'error', re: 99, code: 'x' }), false, 'an untracked error is left to the page');
  assert.deepEqual(settled.map((s) => [s.origin, s.ok]), [['l1.power', false], ['add.light', true]]);
  assert.equal(requests.pendingCount('l1.power'), 0);

  // A dropped socket ends what is in flight without blaming a control.
  const lost = requests.request({ type: 'pick', x: 1, y: 1 }, 'select');
  requests.reset();
  await assert.rejects(lost, (e) => e.code === 'disconnected');
  assert.equal(settled.length, 2);
});

test('the throttle sends the first value at once and the newest at the end of the window', async () => {
  const out = [];
  const t = new Throttle((v) => out.push(v), 50);
  t.push(1);
  t.push(2);
  t.push(3);
  assert.deepEqual(out, [1]);
  await sleep(90);
  assert.deepEqual(out, [1, 3]);
  t.push(4);
  t.flush();
  assert.deepEqual(out, [1, 3, 4], 'flush sends what is waiting now');
  t.flush();
  assert.deepEqual(out, [1, 3, 4], 'and nothing twice');
});

test('numbers are shown as a person would type them', () => {
  assert.equal(formatNumber(0.1 + 0.2), '0.3');
  assert.equal(formatNumber(-0.00001), '0');
  assert.equal(formatNumber(-3.1), '-3.1');
  assert.equal(formatNumber(NaN), '');
});

// A localStorage stand-in.
function memoryStorage(items = {}) {
  const m = new Map(Object.entries(items));
  return { getItem: (k) => (m.has(k) ? m.get(k) : null), setItem: (k, v) => m.set(k, String(v)), map: m };
}

test('the name comes from the link, else the browser remembers it, else the page asks', () => {
  const storage = memoryStorage();
  assert.deepEqual(readName(new URLSearchParams(''), storage), { name: '', known: false });
  assert.deepEqual(readName(new URLSearchParams('name=%20Ann%20%20Lee%20'), storage), { name: 'Ann Lee', known: true });
  assert.equal(storage.map.get('roomcast.name'), 'Ann Lee', 'a link\'s name is remembered');
  assert.deepEqual(readName(new URLSearchParams(''), storage), { name: 'Ann Lee', known: true });
  const refusing = { getItem() { throw new Error('denied'); }, setItem() { throw new Error('denied'); } };
  assert.deepEqual(readName(new URLSearchParams('name=Bo'), refusing), { name: 'Bo', known: true });
  assert.deepEqual(readName(new URLSearchParams(''), null), { name: '', known: false });
  assert.equal(cleanName('x'.repeat(40)).length, 32);
  assert.equal(cleanName('   '), '');
});

test('what an op did is read against the object before it', () => {
  const before = { id: 'm3', position: [0, 0, 0], rotation: [0, 0, 0], scale: [1, 1, 1], color: '#c8c8c8' };
  const update = (changes) => ({ op: 'update_model', ...before, ...changes });
  assert.equal(verbOf(update({ position: [1, 0, 0] }), before), 'moved');
  assert.equal(verbOf(update({ rotation: [0, 90, 0] }), before), 'rotated');
  assert.equal(verbOf(update({ scale: [2, 2, 2] }), before), 'scaled');
  assert.equal(verbOf(update({ color: '#ff0000' }), before), 'changed');
  assert.equal(verbOf({ op: 'update_sprite', id: 's1', target: [1, 0, 1] }, { id: 's1', target: null }), 'moved');
  assert.equal(verbOf({ op: 'add_light', id: 'l2', position: [0, 0, 0] }, null), 'added');
  assert.equal(verbOf({ op: 'remove_model', id: 'm3' }, before), 'removed');
  assert.equal(verbOf({ op: 'set_sun', power: 1 }, null), 'added');
  assert.equal(verbOf({ op: 'set_sun', power: 1 }, { power: 0.5 }), 'changed');
  assert.equal(verbOf({ op: 'set_ambient', ambient: 0.2 }, null), 'changed');
  // Without the object, the fields the op carries say it.
  assert.equal(verbOf({ op: 'update_light', id: 'l9', position: [1, 1, 1] }, null), 'moved');
});

test('the change log starts from welcome.changes and follows applied ops', () => {
  let now = 100000;
  const names = { c2: 'Ann', c7: 'Me' };
  const log = new ChangeLog({ nameOf: (id) => names[id] ?? null, selfId: () => 'c7', now: () => now });
  log.reset({ m3: { by: 'c2', name: 'Ann', verb: 'moved', ago_ms: 5230 }, sun: { by: 'c9', name: 'Gone', verb: 'changed', ago_ms: 0 } });
  assert.equal(log.describe('m3'), 'moved by Ann, 5 s ago');
  assert.equal(log.describe('sun'), 'changed by Gone, just now', 'someone who left keeps the name of the welcome');
  assert.equal(log.describe('m1'), '');
  now += 60000;
  assert.equal(log.describe('m3'), 'moved by Ann, 1 min ago');
  const changed = [];
  log.addEventListener('change', (e) => changed.push(e.detail.id));
  log.applied({ by: 'c7', op: { op: 'update_model', id: 'm3', position: [0, 0, 0], rotation: [0, 45, 0] } },
    { id: 'm3', position: [0, 0, 0], rotation: [0, 0, 0] });
  assert.equal(log.describe('m3'), 'rotated by you, just now');
  log.applied({ by: 'c2', op: { op: 'set_ambient', ambient: 0.3 } }, null);
  assert.equal(log.describe('ambient'), 'changed by Ann, just now');
  assert.deepEqual(changed, ['m3', 'ambient']);
  log.applied({ by: 'c2', op: { op: 'load_level', level: 'lab', scene: {} } }, null);
  assert.equal(log.describe('m3'), '', 'a loaded level starts with no changes');
  assert.equal(agoText(3 * 3600 * 1000 + 5), '3 h ago');
});

test('labels go where the protocol\'s camera puts a point, and not behind or off screen', () => {
  const size = { width: 800, height: 400, fov: 60 };
  const camera = { position: [0, 1.7, 4], yaw: 0, pitch: 0 };
  const ahead = projectToView(camera, [0, 1.7, 0], size);
  assert.ok(Math.abs(ahead.x - 400) < 1e-9 && Math.abs(ahead.y - 200) < 1e-9 && Math.abs(ahead.depth - 4) < 1e-9);
  // At the top edge of a 60° view: tan(30°) * depth above the eye.
  const top = projectToView(camera, [0, 1.7 + Math.tan(Math.PI / 6) * 4, 0], size);
  assert.ok(Math.abs(top.y) < 1e-9);
  // Positive yaw turns left: a point to the left (-X) is then straight ahead.
  const left = projectToView({ ...camera, yaw: 90 }, [-4, 1.7, 4], size);
  assert.ok(Math.abs(left.x - 400) < 1e-9, JSON.stringify(left));
  // Looking up, a point level with the eye shows below the centre.
  assert.ok(projectToView({ ...camera, pitch: 20 }, [0, 1.7, 0], size).y > 200);
  assert.equal(projectToView(camera, [0, 1.7, 8], size), null, 'behind');

  const label = labelPlacement(camera, { position: [0, 1.7, 0], yaw: 180, pitch: 0 }, size);
  assert.ok(label.y < 200, 'the label is above the eye');
  assert.equal(labelPlacement(camera, { position: [0, 1.7, 8] }, size), null, 'behind us: hidden');
  assert.equal(labelPlacement(camera, { position: [50, 1.7, 3] }, size), null, 'far off to the side: hidden');
  assert.equal(labelPlacement(camera, { position: [0, 1.7, 4] }, size), null, 'where we stand: hidden');
  assert.equal(labelPlacement(camera, { position: [0, 1.7, 0] }, { width: 0, height: 0, fov: 60 }), null);
});

test('following sends their camera when it changes, and notices they left', () => {
  const f = new Follower();
  const them = (x) => [{ id: 'c1' }, { id: 'c2', camera: { position: [x, 1.7, 0], yaw: 10, pitch: -5 } }];
  assert.equal(f.next(them(0)), null, 'following no one');
  f.start('c2');
  assert.deepEqual(f.next(them(0)), { camera: { position: [0, 1.7, 0], yaw: 10, pitch: -5 } });
  assert.equal(f.next(them(0)), null, 'they did not move: nothing to send');
  assert.deepEqual(f.next(them(1)).camera.position, [1, 1.7, 0]);
  assert.deepEqual(f.next([{ id: 'c1' }]), { gone: true });
  f.stop();
  assert.equal(f.next(them(2)), null);
});

test('the socket takes the page\'s scheme and host, and names the session for a proxy to route by', () => {
  assert.equal(socketUrl({ protocol: 'http:', host: '127.0.0.1:8080' }, 'lobby'), 'ws://127.0.0.1:8080/ws?session=lobby');
  assert.equal(socketUrl({ protocol: 'https:', host: 'levels.example.org' }, 'a b&c'),
    'wss://levels.example.org/ws?session=a%20b%26c');
  assert.equal(socketUrl({ protocol: 'https:', host: 'h:8443' }), 'wss://h:8443/ws');
});

test('a box selects what shows inside it, in front of the camera only', () => {
  const frame = { camera: { position: [0, 0, 0], yaw: 0, pitch: 0, fov: 90 }, width: 200, height: 100 };
  const objects = [
    { id: 'm1', position: [0, 0, -5] }, // the centre: (100, 50)
    { id: 'm2', position: [-4, 0, -5] }, // left of centre: x = 100 - 0.8 * 50 = 60
    { id: 'l1', position: [0, 0, 5] }, // behind the camera
    { id: 's1', position: [0, 4, -5] }, // above: y = 50 - 0.8 * 50 = 10
  ];
  assert.deepEqual(objectsInBox(objects, frame, { x: 50, y: 40 }, { x: 110, y: 60 }), ['m1', 'm2']);
  assert.deepEqual(objectsInBox(objects, frame, { x: 110, y: 60 }, { x: 50, y: 40 }), ['m1', 'm2'], 'corners either way');
  assert.deepEqual(objectsInBox(objects, frame, { x: 90, y: 0 }, { x: 110, y: 20 }), ['s1']);
  assert.deepEqual(objectsInBox(objects, frame, { x: 0, y: 0 }, { x: 40, y: 100 }), []);
});

test('links are made absolute, and their token read', () => {
  assert.equal(absoluteLink('/?session=lobby&token=abc', 'http://host:8080'), 'http://host:8080/?session=lobby&token=abc');
  assert.equal(absoluteLink(undefined, 'http://host:8080'), '');
  assert.equal(tokenOf('/?session=lobby&token=abc'), 'abc');
  assert.equal(tokenOf('/?session=lobby#token=def'), 'def');
  assert.equal(tokenOf(null), '');
});

test('the token is read from the fragment or an old query, and leaves the address', () => {
  const strip = (href) => withoutToken(new URL(href)).href;
  assert.equal(strip('http://h/?session=lobby#token=abc'), 'http://h/?session=lobby');
  assert.equal(strip('http://h/?session=lobby&token=abc'), 'http://h/?session=lobby');
  assert.equal(strip('http://h/?session=lobby#token=abc&name=Ann'), 'http://h/?session=lobby&name=Ann');
  const stored = new Map();
  const storage = { getItem: (k) => stored.get(k) ?? null, setItem: (k, v) => stored.set(k, v) };
  const replaced = [];
  const history = { state: null, replaceState: (_s, _t, href) => replaced.push(href) };
  assert.deepEqual(takeLink({ href: 'http://h/?session=lab#token=abc' }, history, storage), { session: 'lab', token: 'abc' });
  assert.deepEqual(replaced, ['http://h/?session=lab']);
  // A reload: the address holds no token, the tab does.
  assert.deepEqual(takeLink({ href: 'http://h/?session=lab' }, history, storage), { session: 'lab', token: 'abc' });
  assert.equal(replaced.length, 1, 'nothing to take out');
  assert.deepEqual(takeLink({ href: 'http://h/?session=other' }, history, storage), { session: 'other', token: '' });
});

test('edits in flight at a drop are sent again under their seq after a resume', async () => {
  let seq = 40;
  const sent = [];
  const resent = [];
  let joined = true;
  const requests = new Requests({
    send: (m) => { if (!joined) return -1; sent.push(m); return ++seq; },
    resend: (m) => { resent.push(m); return true; },
    clientId: () => 'c1',
  });
  const settled = [];
  requests.addEventListener('settled', (e) => settled.push(e.detail));
  const a = requests.request({ type: 'edit', op: 'update_light', id: 'l1', power: 2 }, 'l1.power');
  const b = requests.request({ type: 'edit', op: 'add_light', position: [0, 0, 0] }, 'add.light');
  const pick = requests.request({ type: 'pick', x: 1, y: 1 }, 'select');
  joined = false;
  requests.suspend();
  await assert.rejects(pick, (e) => e.code === 'disconnected', 'a pick is not sent again');
  assert.equal(requests.pendingCount('l1.power'), 1, 'the edit is still in flight');
  joined = true;
  requests.rejoined(true);
  assert.deepEqual(resent.map((m) => [m.seq, m.op]), [[41, 'update_light'], [42, 'add_light']]);
  assert.deepEqual(resent[0], { type: 'edit', op: 'update_light', id: 'l1', power: 2, seq: 41 });
  // The server had handled the first before the drop; the second it applies now.
  assert.equal(requests.handle({ type: 'error', re: 41, code: 'duplicate', message: 'edit seq 41 was already handled' }), true);
  await assert.rejects(a, (e) => e.code === 'duplicate');
  assert.equal(requests.handle({ type: 'applied', by: 'c1', re: 42, op: { op: 'add_light', id: 'l5' } }), true);
  assert.equal((await b).op.id, 'l5');
  assert.deepEqual(settled.map((s) => [s.origin, s.ok]), [['add.light', true]], 'a duplicate is not an error to show');

  // Back as someone new, a resend would be a new edit: they are given up.
  const c = requests.request({ type: 'edit', op: 'remove_light', id: 'l5' }, 'delete');
  requests.suspend();
  requests.rejoined(false);
  await assert.rejects(c, (e) => e.code === 'disconnected');
  assert.equal(resent.length, 2);
  assert.equal(requests.pendingCount('delete'), 0);
});

test('a regenerate_link is answered by the links message that carries its re', async () => {
  const requests = new Requests({ send: () => 7, clientId: () => 'c1' });
  const p = requests.request({ type: 'regenerate_link', role: 'viewer' }, 'share.viewer');
  assert.equal(requests.handle({ type: 'links', editor: '/?a', viewer: '/?b' }), false, 'a broadcast copy has no re');
  assert.equal(requests.handle({ type: 'links', re: 7, editor: '/?a', viewer: '/?c' }), true);
  assert.equal((await p).viewer, '/?c');
});

// A frame header as the server writes it (docs/protocol.md "Frames").
function frameBytes({ size = 0, camera = null, image = [0xff, 0xd8] } = {}) {
  const head = size || 28;
  const buf = new ArrayBuffer(Math.max(head, camera ? 52 : 28) + image.length);
  const v = new DataView(buf);
  [0x52, 0x43, 0x46, 0x31].forEach((b, i) => v.setUint8(i, b));
  v.setUint32(4, 7, true);
  v.setUint32(8, 3, true);
  v.setUint16(12, 640, true);
  v.setUint16(14, 360, true);
  v.setUint8(16, 1);
  v.setUint16(18, size, true);
  if (camera) {
    [...camera.position, camera.yaw, camera.pitch, camera.fov].forEach((x, i) => v.setFloat32(28 + 4 * i, x, true));
  }
  new Uint8Array(buf, head).set(image);
  return buf;
}

test('a version-2 frame header gives the camera and where the image starts; version 1 has none', () => {
  const camera = { position: [1.5, 1.75, -2], yaw: -30, pitch: 12.5, fov: 60 };
  const h = parseHeader(frameBytes({ size: 52, camera }));
  assert.equal(h.size, 52);
  assert.deepEqual(h.camera, camera);
  assert.equal(h.frame, 7);
  assert.equal(h.width, 640);
  const old = parseHeader(frameBytes());
  assert.equal(old.size, 28);
  assert.equal(old.camera, null);
  // A later, longer header is read for what this page knows of it.
  assert.deepEqual(parseHeader(frameBytes({ size: 60, camera })).camera, camera);
  assert.equal(parseHeader(frameBytes({ size: 40, camera })), null, 'no version is 40 bytes');
  assert.equal(parseHeader(frameBytes({ size: 52, camera }).slice(0, 50)), null, 'shorter than it says');
  assert.equal(parseHeader(frameBytes({ size: 52, camera: { ...camera, yaw: NaN } })).camera, null,
    'a camera that is no camera is not used');
});

test('the warp maps each ray of the current view onto the same ray of the frame (exact for turning)', () => {
  const size = { width: 1280, height: 720, fov: 60 };
  const ndc = (p) => ({ x: (p.x / size.width) * 2 - 1, y: 1 - (p.y / size.height) * 2 });
  const cases = [
    [{ yaw: 0, pitch: 0 }, { yaw: 20, pitch: 0 }],
    [{ yaw: 170, pitch: -10 }, { yaw: -175, pitch: 15 }],
    [{ yaw: -40, pitch: 60 }, { yaw: -55, pitch: 45 }],
  ];
  const position = [0.5, 1.7, 2];
  let checked = 0;
  for (const [from, to] of cases) {
    const h = warpMatrix(from, to, size.fov, size.width / size.height);
    // World points in front of both cameras, projected by labels.js.
    for (const dir of [[-0.2, 0.05, -1], [0.3, -0.1, -1], [0.05, 0.2, -1], [-0.4, -0.3, -1]]) {
      const r = rotationOf(to);
      const d = [0, 1, 2].map((i) => r[i][0] * dir[0] + r[i][1] * dir[1] + r[i][2] * dir[2]);
      const point = position.map((v, i) => v + 5 * d[i]);
      const inFrame = projectToView({ position, ...from }, point, size);
      const inView = projectToView({ position, ...to }, point, size);
      if (!inFrame || !inView) continue;
      const got = applyWarp(h, ndc(inView).x, ndc(inView).y);
      assert.ok(got, 'a point in front of both cameras');
      assert.ok(Math.abs(got.x - ndc(inFrame).x) < 1e-9 && Math.abs(got.y - ndc(inFrame).y) < 1e-9,
        `${JSON.stringify({ from, to, point })}: ${JSON.stringify(got)} vs ${JSON.stringify(ndc(inFrame))}`);
      checked += 1;
    }
  }
  assert.ok(checked >= 10, `${checked} points checked`);
  // The same camera: the identity. Turning left: what was ahead moves right.
  const same = warpMatrix({ yaw: 12, pitch: 5 }, { yaw: 12, pitch: 5 }, 60, 16 / 9);
  const p = applyWarp(same, 0.3, -0.4);
  assert.ok(Math.abs(p.x - 0.3) < 1e-12 && Math.abs(p.y + 0.4) < 1e-12);
  const left = warpMatrix({ yaw: 0, pitch: 0 }, { yaw: 10, pitch: 0 }, 60, 16 / 9);
  assert.ok(applyWarp(left, 0, 0).x < 0, 'the view\'s centre shows what was left of the frame\'s');
  // Half a turn: the frame holds nothing of the view's centre.
  assert.equal(applyWarp(warpMatrix({ yaw: 0, pitch: 0 }, { yaw: 180, pitch: 0 }, 60, 1), 0, 0), null);
});

// Camera to world for the test's points, from the protocol's forward, right
// and up (as labels.js has them), independent of warp.js.
function rotationOf({ yaw, pitch }) {
  const y = (yaw * Math.PI) / 180;
  const p = (pitch * Math.PI) / 180;
  const right = [Math.cos(y), 0, -Math.sin(y)];
  const up = [Math.sin(y) * Math.sin(p), Math.cos(p), Math.cos(y) * Math.sin(p)];
  const back = [Math.sin(y) * Math.cos(p), -Math.sin(p), Math.cos(y) * Math.cos(p)];
  return [0, 1, 2].map((i) => [right[i], up[i], back[i]]);
}

test('the page turns at the server\'s rate: turn_speed in camera_rig.hpp', () => {
  const header = fs.readFileSync(`${repoRoot}/server/session/camera_rig.hpp`, 'utf8');
  const m = /constexpr double turn_speed = ([0-9.]+);/.exec(header);
  assert.ok(m, 'camera_rig.hpp declares turn_speed');
  assert.equal(TURN_DEG_PER_S, Number(m[1]));
  const rig = fs.readFileSync(`${repoRoot}/server/session/camera_rig.cpp`, 'utf8');
  assert.match(rig, new RegExp(`std::clamp\\(cam\\.pitch, -${PITCH_LIMIT}\\.0, ${PITCH_LIMIT}\\.0\\)`));
  assert.deepEqual(turnRates(['ArrowLeft', 'KeyW']), { yaw: 90, pitch: 0 });
  assert.deepEqual(turnRates(['KeyJ', 'ArrowLeft', 'KeyK']), { yaw: 90, pitch: -90 }, 'two keys, one rate');
  assert.deepEqual(turnRates(['KeyJ', 'KeyL', 'ArrowUp']), { yaw: 0, pitch: 90 }, 'opposite keys cancel');
});

test('the camera estimate runs ahead of the frames while turning and takes theirs once caught up', () => {
  const e = new TurnEstimate();
  e.advance(0);
  assert.equal(e.known, false);
  e.frame({ yaw: 170, pitch: 0 }, 0);
  e.held(['ArrowLeft'], 100, 5);
  e.advance(300);
  assert.ok(Math.abs(angleDelta(e.yaw, -172)) < 1e-9, `wrapped past 180: ${e.yaw}`);
  // A frame from before the key, or while it is held, does not pull it back.
  e.frame({ yaw: 171, pitch: 0 }, 5);
  assert.ok(Math.abs(angleDelta(e.yaw, -172)) < 1e-9);
  e.held([], 400, 6);
  e.advance(1000);
  assert.ok(Math.abs(angleDelta(e.yaw, -163)) < 1e-9, 'stopped with the key');
  e.frame({ yaw: -164, pitch: 0 }, 5);
  assert.ok(Math.abs(angleDelta(e.yaw, -163)) < 1e-9, 'the key-up not applied yet');
  e.frame({ yaw: -163.2, pitch: 0 }, 6);
  assert.equal(e.yaw, -163.2, 'caught up: the server\'s camera');
  // Mouse look turns at once; pitch stops at the limit.
  e.look(1, 200);
  assert.equal(e.pitch, PITCH_LIMIT);
  e.frame({ yaw: -163.2, pitch: 0 }, 6);
  assert.equal(e.pitch, PITCH_LIMIT, 'the look is not sent yet');
  e.sent(7);
  e.frame({ yaw: -162.2, pitch: 89 }, 7);
  assert.equal(e.yaw, -162.2);
  e.reset();
  assert.equal(e.known, false);
});

test('turning ahead is on unless the browser remembers it off', () => {
  const store = (v) => ({ getItem: () => v });
  assert.equal(readTurnAhead(null), true);
  assert.equal(readTurnAhead(store(null)), true);
  assert.equal(readTurnAhead(store('on')), true);
  assert.equal(readTurnAhead(store('off')), false);
  assert.equal(readTurnAhead({ getItem: () => { throw new Error('denied'); } }), true);
});

test('handle drags: the ray through a projected point meets its axis there; only dragged parts change', () => {
  const cam = { position: [0.3, 1.7, 4], yaw: 20, pitch: -15, fov: 60 };
  const size = [640, 360];
  const centre = [0.5, 0.2, -1];
  const axes = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  const rayTo = (p) => {
    const q = framePixel(cam, ...size, p);
    return frameRay(cam, ...size, q.x, q.y);
  };
  assert.ok(Math.abs(alongLine(rayTo([1.3, 0.2, -1]), centre, axes[0]) - 0.8) < 1e-9);
  const start = { position: [0.1, 0.2 + 1e-13, -0.7], rotation: [10, 20, 30], scale: [1, 2, 3] };
  const x = { handle: 'translate', axis: 'x', centre, axes };
  const moved = dragResult(x, start, rayTo([0.7, 0.2, -1]), rayTo([1.45, 0.2, -1]), null);
  assert.ok(Math.abs(moved.position[0] - 0.85) < 1e-9);
  assert.ok(Object.is(moved.position[1], start.position[1]) && Object.is(moved.position[2], start.position[2]));
  assert.deepEqual(Object.keys(moved), ['position']);
  const grid = dragResult(x, start, rayTo([0.7, 0.2, -1]), rayTo([1.45, 0.2, -1]), { grid: 0.25 });
  assert.equal(grid.position[0], 0.75);
  const ring = { handle: 'rotate', axis: 'y', centre, axes };
  const at = (deg) => [centre[0] + Math.cos(deg * Math.PI / 180), centre[1], centre[2] - Math.sin(deg * Math.PI / 180)];
  assert.ok(Math.abs(ringStep(ring, rayTo(at(-40)), rayTo(at(-10))) - 30) < 1e-6);
  assert.deepEqual(dragResult(ring, start, null, null, { angle: 15 }, { swept: 31 }).rotation, [10, 45, 30]);
  // Scale: the ratio of the distances along the axis; the centre box by the pointer's travel.
  const sx = { handle: 'scale', axis: 'x', centre, axes };
  const wider = dragResult(sx, start, rayTo([0.9, 0.2, -1]), rayTo([1.7, 0.2, -1]), null);
  assert.ok(Math.abs(wider.scale[0] - 3) < 1e-9);
  assert.deepEqual(wider.scale.slice(1), [2, 3]);
  const all = { handle: 'scale', axis: 'xyz', centre, axes };
  assert.deepEqual(dragResult(all, start, null, null, null, { pointer: { dx: 100, dy: -100 } }).scale, [2, 4, 6]);
  assert.equal(snapped(0.1 * 3, 0.1), 0.3);
  assert.ok(Object.is(snapped(-7.4, 15), 0), 'no -0 on the wire');
});

test('snap settings: defaults without storage or with broken values, kept when valid', () => {
  const throwing = { getItem() { throw new Error('denied'); } };
  assert.deepEqual(readSnap(throwing), DEFAULT_SNAP);
  assert.deepEqual(readSnap(null), DEFAULT_SNAP);
  const saved = { getItem: () => JSON.stringify({ on: true, grid: 0.5, angle: -3, scale: 'x' }) };
  assert.deepEqual(readSnap(saved), { on: true, grid: 0.5, angle: 15, scale: 0.1 });
  assert.deepEqual(readSnap({ getItem: () => '{not json' }), DEFAULT_SNAP);
});

test('group drags: members move, turn and scale about the centre; a light only moves', () => {
  const kind = (id) => (id.startsWith('l') ? 'light' : 'model');
  const members = [
    { id: 'm1', position: [1, 0.5, 0], rotation: [10, 20, 0], scale: [1, 2, 1] },
    { id: 'l1', position: [-1, 2, 0], rotation: [0, 0, 0], scale: [1, 1, 1] },
  ];
  const at = (axis, handle) => ({ handle, axis, centre: [0, 1.25, 0] });
  const moved = groupOps(at('x', 'translate'), members, { position: [0.5, 1.25, 0] }, kind);
  assert.deepEqual(moved, [
    { op: 'update_model', id: 'm1', position: [1.5, 0.5, 0] },
    { op: 'update_light', id: 'l1', position: [-0.5, 2, 0] },
  ]);
  // A quarter turn about +y takes +x to -z; the model's own y angle grows by 90.
  const [m, l] = groupOps(at('y', 'rotate'), members, { rotation: [0, 90, 0] }, kind);
  assert.ok(Math.abs(m.position[0]) < 1e-12 && Math.abs(m.position[2] + 1) < 1e-12);
  assert.equal(m.position[1], 0.5);
  assert.deepEqual(m.rotation, [10, 110, 0]);
  assert.ok(Math.abs(l.position[2] - 1) < 1e-12 && !('rotation' in l));
  // Scale 2 along y: offsets from the centre along y double, and the model's sy.
  const [ms, ls] = groupOps(at('y', 'scale'), members, { scale: [1, 2, 1] }, kind);
  assert.deepEqual(ms, { op: 'update_model', id: 'm1', position: [1, -0.25, 0], scale: [1, 4, 1] });
  assert.deepEqual(ls, { op: 'update_light', id: 'l1', position: [-1, 2.75, 0] });
});

test('the landing page: a pasted link needs its token; admin refusals in words; history times', () => {
  const base = 'http://127.0.0.1:8080/';
  assert.deepEqual(pastedLink('  http://127.0.0.1:8080/?session=lab#token=abc ', base),
    { href: 'http://127.0.0.1:8080/?session=lab#token=abc' });
  assert.equal(pastedLink('/?session=lab#token=abc', base).href, 'http://127.0.0.1:8080/?session=lab#token=abc');
  assert.equal(pastedLink('/?session=lab&token=old', base).href, 'http://127.0.0.1:8080/?session=lab&token=old');
  assert.match(pastedLink('', base).error, /Paste a link/);
  assert.match(pastedLink('http://127.0.0.1:8080/?session=lab', base).error, /no token/);
  assert.match(pastedLink('javascript:alert(1)#token=x', base).error, /not a web link/);
  assert.match(adminError(new ApiError(401, 'unauthorized', 'x')), /not accepted/);
  assert.match(adminError(new ApiError(403, 'forbidden', 'x')), /not the admin token/);
  assert.equal(adminError(new ApiError(0, 'network', 'the server could not be reached')), 'the server could not be reached');
  assert.equal(whenText(null), '');
  const now = new Date(2026, 11, 25, 12, 0, 0);
  assert.ok(!whenText(now.getTime() - 60000, now).includes('2026'), 'today: the time only');
  assert.ok(whenText(now.getTime() - 3 * 86400000, now).length > whenText(now.getTime(), now).length, 'another day: with its date');
});
