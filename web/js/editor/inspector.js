// The inspector, for the page's lifetime: the fields of the selected object
// (or of the sun or the ambient light). Changes go to the server as update
// ops while the user makes them; others' changes show as they are applied,
// except in a field the user is working in or has an edit in flight for.
// Under the title it says who changed the object last, and how long ago.

import {
  CheckField, ChoiceField, ColorField, NumberField, OptionalChoiceField, ReadOnlyField, TextField, VectorField,
  el, formatNumber,
} from '../ui/fields.js';
import { updateOpName } from './ops.js';
import { kindOf } from './scene.js';

// How often "5 s ago" is brought up to date.
const AGO_REFRESH_MS = 1000;

const NAME = { key: 'name', label: 'name', type: TextField, placeholder: 'no name',
  hint: 'what the outliner calls it (at most 64 bytes); empty: its id' };
const GROUP = { key: 'group', label: 'group', type: TextField, placeholder: 'no group',
  hint: 'the outliner folder it is in (at most 64 bytes); empty: none' };
const FROZEN = { key: 'frozen', label: 'frozen', type: CheckField,
  hint: 'clicks in the view pass through it; the outliner still selects it' };
const spawnText = (s) => (s ? `${s.position.map(formatNumber).join(', ')} · yaw ${formatNumber(s.yaw)} · pitch ${formatNumber(s.pitch)}` : '');

// What each kind of object shows, in order. step: change per arrow press
// or per pixel dragged.
const SCHEMAS = {
  model: [
    NAME,
    GROUP,
    FROZEN,
    { key: 'asset', label: 'asset', type: ReadOnlyField },
    { key: 'position', label: 'position', type: VectorField, step: 0.05, hint: 'metres' },
    { key: 'rotation', label: 'rotation', type: VectorField, step: 1, hint: 'degrees about x, y, z' },
    { key: 'scale', label: 'scale', type: VectorField, step: 0.02 },
    { key: 'color', label: 'colour', type: ColorField },
    { key: 'pivot', label: 'pivot', type: ChoiceField, choices: ['base', 'center', 'origin'],
      hint: 'which point of the model sits at its position' },
    { key: 'backface_cull', label: 'backface cull', type: CheckField },
    { key: 'collide', label: 'collide', type: CheckField },
    { key: 'cast_shadows', label: 'casts shadows', type: CheckField,
      hint: 'whether it blocks light in a level with shadows' },
    { key: 'texture', label: 'texture', type: OptionalChoiceField, choicesFrom: 'textures',
      hint: "an image drawn on every triangle with texture coordinates, instead of its materials' own" },
  ],
  light: [
    NAME,
    GROUP,
    FROZEN,
    { key: 'position', label: 'position', type: VectorField, step: 0.05, hint: 'metres' },
    { key: 'power', label: 'power', type: NumberField, step: 0.1, min: 0 },
    { key: 'color', label: 'colour', type: ColorField },
  ],
  sprite: [
    NAME,
    GROUP,
    FROZEN,
    { key: 'texture', label: 'texture', type: ReadOnlyField },
    { key: 'position', label: 'position', type: VectorField, step: 0.05, hint: 'metres' },
    { key: 'size', label: 'size', type: VectorField, axes: ['w', 'h'], step: 0.02, hint: 'width, height in metres' },
    { key: 'target', label: 'target', type: VectorField, step: 0.05, nullable: true,
      hint: 'where the sprite walks to; empty: it stands still' },
    { key: 'speed', label: 'speed', type: NumberField, step: 0.05, min: 0, hint: 'metres per second' },
    { key: 'loop', label: 'loop', type: CheckField, hint: 'walk back and forth' },
    { key: 'billboard', label: 'billboard', type: CheckField, hint: 'always face the camera' },
    { key: 'yaw', label: 'yaw', type: NumberField, step: 1, hint: 'degrees, when not a billboard' },
  ],
  sun: [
    { key: 'direction', label: 'direction', type: VectorField, step: 0.02, hint: 'the way the light travels' },
    { key: 'power', label: 'power', type: NumberField, step: 0.02, min: 0 },
    { key: 'color', label: 'colour', type: ColorField },
  ],
  ambient: [
    { key: 'ambient', label: 'ambient', type: NumberField, step: 0.01, min: 0, max: 1, hint: '0..1' },
  ],
  level: [
    { key: 'name', label: 'name', type: TextField, maxLength: 256, hint: 'the name the session list shows' },
    { key: 'spawn', label: 'spawn', type: ReadOnlyField, format: spawnText,
      hint: 'where people start: position, yaw, pitch ("Set spawn here" takes the camera)' },
    { key: 'fov', label: 'field of view', type: NumberField, step: 1, min: 20, max: 120, hint: 'degrees, vertical' },
    { key: 'background', label: 'background', type: ColorField },
    { key: 'ambient', label: 'ambient', type: NumberField, step: 0.01, min: 0, max: 1, hint: '0..1' },
    { key: 'shadows', label: 'shadows', type: CheckField, hint: 'the sun and the lights cast shadows' },
  ],
};

const TITLES = {
  model: 'Model', light: 'Light', sprite: 'Sprite', sun: 'Sun', ambient: 'Ambient light', level: 'Level',
};
const ENVIRONMENT = new Set(['sun', 'ambient', 'level']);

// The edit that sets one field of an object.
export function updateOp(id, key, value) {
  const kind = kindOf(id);
  const op = updateOpName(kind);
  if (kind === 'sun' || kind === 'level') return { op, [key]: value };
  if (kind === 'ambient') return { op, ambient: value };
  return { op, id, [key]: value };
}

export class Inspector {
  // actions: {edit(op, origin), remove(id), armTarget(id), cameraPosition(),
  // addSun(), spawnHere()} from the constructor panel; changes: the page's ChangeLog;
  // assets(): the asset listing ({models, textures, textured, textureImages}) as last read.
  constructor({ root, scene, requests, feedback, changes, actions, assets }) {
    this.root_ = root;
    this.assets_ = assets || (() => ({ models: [], textures: [], textured: [], textureImages: {} }));
    this.changes_ = changes;
    this.changed_ = null; // the "moved by Ann, 5 s ago" line of the shown object
    this.scene_ = scene;
    this.requests_ = requests;
    this.feedback_ = feedback;
    this.actions_ = actions;
    this.id_ = null;
    this.fields_ = [];
    this.built_ = null; // signal of what the shown fields listen to
    this.hadSun_ = false;

    scene.addEventListener('change', (e) => {
      if (e.detail.id !== this.id_) return;
      // The sun coming or going changes what there is to show.
      if (e.detail.kind === 'sun' && Boolean(scene.data.sun) !== this.hadSun_) this.show(this.id_);
      else this.refresh_();
    });
    requests.addEventListener('pending', (e) => {
      const f = this.fields_.find((x) => this.origin_(x.key) === e.detail.origin);
      if (f) this.refreshField_(f);
    });
    requests.addEventListener('settled', (e) => {
      if (e.detail.ok) return;
      const f = this.fields_.find((x) => this.origin_(x.key) === e.detail.origin);
      if (f) f.rejected();
    });
    changes.addEventListener('change', (e) => { if (e.detail.id === this.id_) this.showChanged_(); });
    changes.addEventListener('reset', () => this.showChanged_());
    setInterval(() => this.showChanged_(), AGO_REFRESH_MS);
  }

  get shownId() { return this.id_; }

  // Shows the object with this id (null: nothing selected).
  show(id) {
    if (this.id_ !== id && this.id_) this.feedback_.clearPrefix(`${this.id_}.`);
    this.built_?.abort();
    this.built_ = new AbortController();
    this.id_ = id;
    this.fields_ = [];
    this.changed_ = null;
    const object = id ? this.scene_.find(id) : null;
    const kind = kindOf(id);
    this.hadSun_ = Boolean(this.scene_.data.sun);
    if (!id || (!object && kind !== 'sun')) {
      this.root_.replaceChildren(el('p', { class: 'empty', textContent:
        'Nothing selected. Click something in the view, or pick it in the outliner.' }));
      return;
    }
    const title = el('h3', { class: 'inspector-title' },
      el('span', { textContent: TITLES[kind] }),
      ENVIRONMENT.has(kind) ? '' : el('code', { textContent: id }));
    this.changed_ = el('p', { class: 'inspector-changed' });
    this.showChanged_();
    if (kind === 'sun' && !object) {
      const add = el('button', { type: 'button', textContent: 'Add a sun' });
      add.addEventListener('click', () => this.actions_.addSun());
      const error = el('div', { class: 'field-error', hidden: true });
      this.feedback_.bind('sun.add', error, this.built_.signal);
      this.root_.replaceChildren(title, this.changed_,
        el('p', { class: 'empty', textContent: 'This level has no sun.' }), add, error);
      return;
    }
    const form = el('div', { class: 'fields' });
    for (const spec of SCHEMAS[kind]) {
      const origin = this.origin_(spec.key);
      const field = new spec.type({
        ...spec,
        ...(spec.choicesFrom ? { choices: this.assets_()[spec.choicesFrom] || [] } : {}),
        send: (value) => this.actions_.edit(updateOp(id, spec.key, value), origin),
        report: (text) => this.feedback_.set(origin, text),
      });
      field.set(object[spec.key]);
      this.feedback_.bind(origin, field.error, this.built_.signal);
      this.fields_.push(field);
      form.append(field.el);
      if (kind === 'sprite' && spec.key === 'target') form.append(this.targetButtons_(id));
      if (kind === 'model' && spec.key === 'asset') form.append(this.ownTextures_(object));
    }
    this.root_.replaceChildren(title, this.changed_, form, this.buttons_(id, kind));
  }

  showChanged_() {
    const line = this.changed_;
    if (!line) return;
    const text = this.changes_.describe(this.id_);
    if (line.textContent !== text) line.textContent = text;
    line.hidden = !text;
  }

  origin_(key) { return `${this.id_}.${key}`; }

  // Puts the scene's values in every field the user is not working in.
  refresh_() {
    for (const f of this.fields_) this.refreshField_(f);
  }

  refreshField_(f) {
    const object = this.scene_.find(this.id_);
    if (!object) return;
    const origin = this.origin_(f.key);
    // A field with an error keeps what the user typed, so they can fix it.
    if (f.busy || this.requests_.pendingCount(origin) > 0 || this.feedback_.get(origin)) f.learn(object[f.key]);
    else f.set(object[f.key]);
  }

  // What the model's OBJ brings of textures, as the asset listing says: the
  // images its material library names (map_Kd).
  ownTextures_(model) {
    const assets = this.assets_();
    const textured = (assets.textured || []).includes(model.asset);
    const images = (assets.textureImages || {})[model.asset];
    const names = Array.isArray(images) && images.length ? `: ${images.join(', ')}` : '';
    return el('p', { class: 'inspector-textures', dataset: { textured: String(textured) },
      textContent: textured ? `Textures from its material library (map_Kd)${names}` : 'Textures: none of its own' });
  }

  targetButtons_(id) {
    const pick = el('button', { type: 'button', textContent: 'Pick in view',
      title: 'Set the target: click this, then the spot in the view the sprite should walk to' });
    pick.dataset.action = 'arm-target';
    pick.addEventListener('click', () => this.actions_.armTarget(id));
    const none = el('button', { type: 'button', textContent: 'None', title: 'No target: the sprite stands still' });
    none.addEventListener('click', () => this.actions_.edit(updateOp(id, 'target', null), this.origin_('target')));
    return el('div', { class: 'field-actions' }, pick, none);
  }

  buttons_(id, kind) {
    const row = el('div', { class: 'field-actions inspector-actions' });
    if (kind === 'light') {
      const here = el('button', { type: 'button', textContent: 'Move to camera' });
      here.addEventListener('click', () => {
        const p = this.actions_.cameraPosition();
        if (p) this.actions_.edit(updateOp(id, 'position', p), this.origin_('position'));
      });
      row.append(here);
    }
    if (kind === 'level') {
      const here = el('button', { type: 'button', textContent: 'Set spawn here',
        title: 'People start where your camera is now, looking where it looks' });
      here.dataset.action = 'spawn-here';
      here.addEventListener('click', () => this.actions_.spawnHere());
      row.append(here);
    }
    if (kind === 'model' || kind === 'light' || kind === 'sprite') {
      const del = el('button', { type: 'button', class: 'danger', textContent: 'Delete',
        title: 'Delete key' });
      del.addEventListener('click', () => this.actions_.remove(id));
      row.append(del);
    }
    return row;
  }
}
