// The page's own copy of the session's scene, for the page's lifetime: it
// starts from welcome.scene and follows every `applied` op, so the outliner
// and the inspector can show the level without asking the server.

// Lists of the scene object, and the kind of thing each holds.
const LISTS = { model: 'models', sprite: 'sprites', light: 'lights' };
const KIND_OF_LETTER = { m: 'model', s: 'sprite', l: 'light' };

export const KINDS = Object.keys(LISTS);

// The entries of the outliner's Environment group that are not objects.
const ENVIRONMENT = new Set(['sun', 'ambient', 'level']);

// The kind of an object id ("m3" → "model"), "sun", "ambient" and "level"
// (the level's own fields) for the environment entries, or null.
export function kindOf(id) {
  if (ENVIRONMENT.has(id)) return id;
  if (typeof id !== 'string' || id.length < 2) return null;
  return KIND_OF_LETTER[id[0]] || null;
}

import { opInfo } from './ops.js';

const copy = (v) => (v === undefined ? undefined : JSON.parse(JSON.stringify(v)));

// A scene object with the protocol's defaults filled in, so readers never
// meet an absent field.
export function normalizeScene(scene) {
  const s = copy(scene) || {};
  const out = {
    models: Array.isArray(s.models) ? s.models : [],
    sprites: Array.isArray(s.sprites) ? s.sprites : [],
    lights: Array.isArray(s.lights) ? s.lights : [],
    sun: s.sun ? { direction: [0, -1, 0], power: 0, color: '#ffffff', ...s.sun } : null,
    ambient: Number.isFinite(s.ambient) ? s.ambient : 0,
    spawn: s.spawn || { position: [0, 1.7, 4], yaw: 0, pitch: 0 },
    fov: Number.isFinite(s.fov) ? s.fov : 60,
    background: s.background || '#202428',
    shadows: s.shadows === true,
    name: typeof s.name === 'string' ? s.name : '',
  };
  for (const m of out.models) {
    const scale = typeof m.scale === 'number' ? [m.scale, m.scale, m.scale] : m.scale;
    Object.assign(m, {
      rotation: m.rotation || [0, 0, 0], scale: scale || [1, 1, 1], color: m.color || '#c8c8c8',
      pivot: m.pivot || 'base', backface_cull: Boolean(m.backface_cull),
      collide: m.collide !== false, cast_shadows: m.cast_shadows !== false, texture: m.texture || null,
    });
  }
  for (const l of out.lights) {
    if (!Number.isFinite(l.power)) l.power = 5;
    if (!l.color) l.color = '#ffffff';
  }
  for (const sp of out.sprites) {
    Object.assign(sp, {
      size: sp.size || [1, 1], target: sp.target || null, speed: Number.isFinite(sp.speed) ? sp.speed : 0,
      loop: Boolean(sp.loop), billboard: sp.billboard !== false, yaw: Number.isFinite(sp.yaw) ? sp.yaw : 0,
    });
  }
  return out;
}

// The op's fields without the op's own bookkeeping: what the object becomes.
function objectOf(op) {
  const { op: _name, index: _index, ...fields } = op;
  return fields;
}

// The level's own fields, as set_level carries them.
const LEVEL_FIELDS = ['name', 'ambient', 'spawn', 'fov', 'background', 'shadows'];

// Events (CustomEvent):
//   reset   [{reason}]            the whole scene was replaced (welcome, load_level)
//   change  [{kind, id, action}]  one object was added, updated or removed;
//                                 action is 'add' | 'update' | 'remove'
//                                 (a group op: kind 'group', id null, ids)
//   view    [{ids}]               objects were hidden or shown in this view
export class SceneStore extends EventTarget {
  constructor() {
    super();
    this.data = normalizeScene({});
  }

  // name: the level's name (welcome's and load_level's "level"; the scene
  // object leaves it out).
  reset(scene, reason = 'welcome', name = undefined) {
    this.data = normalizeScene(name === undefined ? scene : { ...scene, name });
    this.dispatchEvent(new CustomEvent('reset', { detail: { reason } }));
  }

  // The object with this id ("sun" and "ambient" included), or null.
  find(id) {
    const kind = kindOf(id);
    if (kind === 'sun') return this.data.sun;
    if (kind === 'ambient') return { ambient: this.data.ambient };
    if (kind === 'level') return Object.fromEntries(LEVEL_FIELDS.map((k) => [k, this.data[k]]));
    if (!kind) return null;
    return this.data[LISTS[kind]].find((o) => o.id === id) || null;
  }

  has(id) {
    const kind = kindOf(id);
    return ENVIRONMENT.has(kind) || this.find(id) !== null;
  }

  // Applies one op as the server broadcast it. Returns the change made, or
  // null for ops that change no object (save_level, unknown ops).
  apply(op) {
    if (!op || typeof op.op !== 'string') return null;
    const name = op.op;
    if (name === 'load_level') {
      if (op.scene) this.reset(op.scene, 'load_level', op.level);
      return null;
    }
    // Save as names the level after its new file.
    if (name === 'save_level') {
      if (typeof op.name === 'string') this.data.name = op.name;
      return null;
    }
    const info = opInfo(name);
    let change = null;
    if (info?.target === 'sun') {
      this.data.sun = op.remove ? null : normalizeScene({ sun: objectOf(op) }).sun;
      change = { kind: 'sun', id: 'sun', action: op.remove ? 'remove' : 'update' };
    } else if (info?.target === 'ambient') {
      if (Number.isFinite(op.ambient)) this.data.ambient = op.ambient;
      change = { kind: 'ambient', id: 'ambient', action: 'update' };
    } else if (info?.target === 'group') {
      const ids = new Set(Array.isArray(op.ids) ? op.ids : []);
      for (const list of Object.values(LISTS)) {
        for (const o of this.data[list]) if (ids.has(o.id)) o.group = op.group || undefined;
      }
      change = { kind: 'group', id: null, action: 'update', ids: [...ids] };
    } else if (info?.target === 'level') {
      const fields = normalizeScene(objectOf(op));
      for (const k of LEVEL_FIELDS) if (op[k] !== undefined) this.data[k] = fields[k];
      change = { kind: 'level', id: 'level', action: 'update' };
    } else {
      if (!info?.target || typeof op.id !== 'string') return null;
      change = this.applyToList_(info.action, info.target, op);
    }
    this.dispatchEvent(new CustomEvent('change', { detail: change }));
    return change;
  }

  applyToList_(action, kind, op) {
    const list = this.data[LISTS[kind]];
    const at = list.findIndex((o) => o.id === op.id);
    if (action === 'remove') {
      if (at >= 0) list.splice(at, 1);
      return { kind, id: op.id, action };
    }
    // One object through the defaults, as the welcome's would be.
    const object = normalizeScene({ [LISTS[kind]]: [objectOf(op)] })[LISTS[kind]][0];
    if (at >= 0) {
      list[at] = object;
    } else if (Number.isInteger(op.index) && op.index >= 0 && op.index < list.length) {
      // An undone remove comes back at its old place.
      list.splice(op.index, 0, object);
    } else {
      list.push(object);
    }
    return { kind, id: op.id, action: at >= 0 ? 'update' : 'add' };
  }
}
