// The page's modules that need no browser, run in Node: the scene copy
// following applied ops, the upload order, placement ahead of the camera,
// the seq-to-control bookkeeping and the throttle.

import assert from 'node:assert/strict';
import { test } from 'node:test';
import { setTimeout as sleep } from 'node:timers/promises';
import { uploadOrder } from '../../web/js/api.js';
import { Throttle, formatNumber } from '../../web/js/fields.js';
import { pointAhead } from '../../web/js/picker.js';
import { Requests } from '../../web/js/requests.js';
import { SceneStore, kindOf } from '../../web/js/scene.js';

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
