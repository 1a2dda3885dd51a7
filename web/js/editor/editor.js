// Constructor mode, for the page's lifetime: the selection, the panel
// (outliner, inspector, add, level), clicks in the view, the editing
// shortcuts and drag-and-drop uploads. It keeps the page's copy of the scene
// in step with the server's `applied` ops, in both modes and for viewers
// too, so switching to constructor mode shows the level as it is.

import { BoxSelect } from './box_select.js';
import { ChangeLog } from './changes.js';
import { Clipboard } from './clipboard.js';
import { dropUploads } from './drop.js';
import { Groups, regroup } from './groups.js';
import { errorText } from '../ui/feedback.js';
import { FieldLock } from './field_lock.js';
import { Inspector } from './inspector.js';
import { isFormField } from '../input/input.js';
import { Levels } from './levels.js';
import { Library } from './library.js';
import { HandleTool } from './handles.js';
import { History } from './history.js';
import { Outliner } from './outliner.js';
import { keyIs } from '../ui/keys.js';
import { kindOf } from './scene.js';
import { ViewDrop } from './view_drop.js';

const OBJECT_KINDS = new Set(['model', 'light', 'sprite']);
const DEFAULT_SUN = { direction: [-0.3, -1, -0.2], power: 0.5, color: '#ffffff' };
// A sprite given a target while standing (speed 0) starts walking at this.
const DEFAULT_SPEED = 1;

const round3 = (v) => Math.round(v * 1000) / 1000;
const isObject = (id) => OBJECT_KINDS.has(kindOf(id));

// The add op of a copy of `o` (a scene object of `kind`), moved by `offset`.
function copyOp(kind, o, offset) {
  const { id, ...fields } = o;
  const shift = (v) => (Array.isArray(v) ? v.map((x, i) => x + offset[i]) : v);
  fields.position = shift(fields.position);
  if (kind === 'sprite') fields.target = shift(fields.target);
  return { op: `add_${kind}`, ...fields };
}
const $ = (id) => document.getElementById(id);

export class Editor {
  // state: window.roomcast; scene, requests, feedback, picker: the page's
  // SceneStore, Requests, Feedback and Picker; mode: the ModeSwitch; canvas:
  // the view; token(): the editor token of the link, as it is now;
  // nameOf(clientId): a participant's name from presence, or null.
  // looking(): whether the right button turns the view; storage: localStorage or null.
  constructor({ state, scene, requests, feedback, picker, mode, canvas, notices, token, nameOf, looking, storage }) {
    this.state_ = state;
    this.scene_ = scene;
    this.requests_ = requests;
    this.feedback_ = feedback;
    this.picker_ = picker;
    this.mode_ = mode;
    this.canvas_ = canvas;
    this.notices_ = notices;
    this.selection_ = null; // the first selected, which the inspector shows
    this.selected_ = []; // everything selected, selection_ first
    this.sentSelection_ = null;
    this.lockRenew_ = null;
    this.armed_ = null; // id of the sprite whose target the next click sets
    this.participants_ = [];
    this.nameOfParticipant_ = nameOf;
    this.changes_ = new ChangeLog({ nameOf, selfId: () => state.clientId });

    this.groups_ = new Groups({ scene, edit: (op, origin) => this.edit(op, origin),
      send: (m, origin) => requests.send(m, origin), notices });
    this.createPanel_({ scene, requests, feedback });
    this.createSections_({ feedback, token });
    this.bindButtons_(feedback);
    this.followSession_({ scene, requests, mode });
    this.bindView_(canvas);
    dropUploads({
      shade: $('drop'), editor: () => this.editor, notices: this.notices_,
      upload: (files) => { this.mode_.set('construct'); this.library_.upload(files); },
    });
    this.viewDrop_ = new ViewDrop({
      stage: $('stage'), picker, marker: $('drop-marker'), camera: () => state.camera,
      allowed: () => this.editor, place: (kind, asset, position) => this.add(kind, asset, position),
    });
    this.createHandles_({ canvas, picker, scene, storage, state, looking, requests, mode });
    this.createBoxSelect_({ canvas, picker, scene, mode });
    this.clipboard_ = new Clipboard({
      active: () => this.editor && mode.mode === 'construct' && !isFormField(document.activeElement),
      selection: () => this.selected_, scene, picker, canvas, camera: () => state.camera,
      edit: (op, origin) => this.edit(op, origin), groups: this.groups_, select: (ids) => this.setSelection_(ids), notices,
    });
    this.exposeState_(state, feedback);
  }

  // The outliner and the inspector.
  createPanel_({ scene, requests, feedback }) {
    this.outliner_ = new Outliner({
      root: $('outliner'), filter: $('outliner-filter'), scene,
      select: (id, add) => this.select(id, { add }),
      rename: (id, name) => this.edit({ op: `update_${kindOf(id)}`, id, name }, `${id}.name`),
      groups: this.groups_, selectGroup: (name) => this.setSelection_(this.groups_.members(name)),
    });
    this.inspector_ = new Inspector({
      root: $('inspector'), scene, requests, feedback, changes: this.changes_,
      actions: {
        edit: (op, origin) => this.editShared_(op, origin),
        remove: (id) => this.remove(id),
        armTarget: (id) => this.arm(id),
        cameraPosition: () => this.cameraPosition_(),
        addSun: () => this.edit({ op: 'set_sun', ...DEFAULT_SUN }, 'sun.add'),
        spawnHere: () => this.spawnHere_(),
      },
      assets: () => this.library_.assets,
    });
  }

  // The panel's Add and Level sections.
  createSections_({ feedback, token }) {
    this.library_ = new Library({
      token,
      add: (kind, asset) => this.add(kind, asset),
      addLight: () => this.addLight(),
      // The OBJs are also offered as whole levels.
      changed: () => this.levels_.refresh(),
      elements: {
        models: $('asset-models'), textures: $('asset-textures'), addModel: $('add-model'),
        addSprite: $('add-sprite'), addLight: $('add-light'), fileInput: $('upload-files'),
        uploads: $('uploads'), status: $('assets-status'), browser: $('asset-browser'),
      },
    });
    this.levels_ = new Levels({
      token,
      edit: (op, origin) => this.edit(op, origin),
      feedback,
      objAssets: () => this.library_.assets.models,
      scene: this.scene_,
      others: () => this.participants_.filter((p) => p.id !== this.state_.clientId).map((p) => p.name || p.id),
      ask: (text) => window.confirm(text),
      notices: this.notices_,
      elements: {
        select: $('level-select'), load: $('level-load'), save: $('level-save'), newLevel: $('level-new'),
        saveAs: $('level-save-as'), name: $('level-name'), status: $('levels-status'), unsaved: $('unsaved'),
      },
    });
    this.history_ = new History({
      request: (message, origin) => this.requests_.request(message, origin),
      edit: (op, origin) => this.edit(op, origin),
      editor: () => this.editor,
      elements: {
        section: $('history'), list: $('history-list'), more: $('history-more'),
        refresh: $('history-refresh'), status: $('history-status'),
      },
    });
  }

  // The error lines beside the controls, and the panel's own buttons.
  bindButtons_(feedback) {
    for (const line of document.querySelectorAll('[data-error-for]')) {
      feedback.bind(line.dataset.errorFor, line);
    }
    $('undo').addEventListener('click', () => this.undo(false));
    $('redo').addEventListener('click', () => this.undo(true));
    $('delete').addEventListener('click', () => this.removeSelected_());
    $('duplicate').addEventListener('click', () => this.duplicate());
    this.fieldLock_ = new FieldLock({
      root: $('inspector'), ids: () => this.selected_.filter(isObject), allowed: () => this.editor,
      send: (m) => this.requests_.send(m, 'lock'),
    });
  }

  // Answers to our requests, the scene's changes and resets, and the mode.
  followSession_({ scene, requests, mode }) {
    requests.addEventListener('settled', (e) => this.onSettled_(e.detail));
    scene.addEventListener('change', (e) => {
      if (e.detail.action === 'remove' && this.selected_.includes(e.detail.id)) {
        this.setSelection_(this.selected_.filter((id) => id !== e.detail.id));
      }
    });
    scene.addEventListener('reset', (e) => {
      // A loaded level is a new scene: nothing in it is selected. After a
      // reconnect the same objects are still there.
      const keep = e.detail.reason === 'welcome' ? this.selected_.filter((id) => scene.has(id)) : [];
      this.sentSelection_ = null;
      this.setSelection_(keep, { rebuild: true });
    });
    mode.addEventListener('change', (e) => this.onMode_(e.detail.mode));
  }

  // Clicks in the view, the editing shortcuts, and the keyboard's way back
  // to the view.
  bindView_(canvas) {
    canvas.addEventListener('click', (e) => this.onViewClick_(e));
    window.addEventListener('keydown', (e) => this.onKey_(e));
    // A button clicked with the mouse gives the keyboard back to the view,
    // so WASD, Tab and Delete keep working right after it.
    // (Unless the click put the keyboard somewhere on purpose: Rename
    // focuses the name box.)
    document.addEventListener('click', (e) => {
      const control = e.detail > 0 && e.target.closest?.('button, input[type=checkbox]');
      if (!control) return;
      const moved = document.activeElement !== control && isFormField(document.activeElement);
      if (!moved) canvas.focus({ preventScroll: true });
    });
  }

  // The handles at the selection, and dragging them (handles.js).
  createHandles_({ canvas, picker, scene, storage, state, looking, requests, mode }) {
    this.handles_ = new HandleTool({
      canvas, picker, scene, storage, state, looking,
      send: (m, origin = 'handles') => requests.send(m, origin),
      edit: (op, origin) => this.edit(op, origin),
      selection: () => this.selected_.filter(isObject),
      holder: (id) => this.holderOf_(id),
      refused: (text) => {
        this.notices_.show(text);
        this.feedback_.set('handles', text);
      },
      active: () => this.editor && mode.mode === 'construct',
      elements: {
        kinds: { translate: $('handle-translate'), rotate: $('handle-rotate'), scale: $('handle-scale') },
        snap: $('snap'), grid: $('snap-grid'), angle: $('snap-angle'), scale: $('snap-scale'),
        label: $('drag-value'),
      },
    });
  }

  // Box select over the view (box_select.js).
  createBoxSelect_({ canvas, picker, scene, mode }) {
    this.box_ = new BoxSelect({
      canvas, picker,
      frame: () => this.handles_.frame,
      active: () => this.editor && mode.mode === 'construct',
      tookHandle: () => this.handles_.tookClick(),
      // What a click may take: neither hidden nor frozen; a group whole.
      objects: () => [...scene.data.models, ...scene.data.lights, ...scene.data.sprites]
        .filter((o) => this.groups_.pickable(o.id)),
      select: (ids, add) => this.selectMany_(this.groups_.expand(ids), add),
    });
  }

  // What window.roomcast shows of constructor mode (page_state.js).
  exposeState_(state, feedback) {
    Object.defineProperty(state, 'selection', { enumerable: true, get: () => this.selection_ });
    Object.defineProperty(state, 'selections', { enumerable: true, get: () => [...this.selected_] });
    Object.defineProperty(state, 'errors', { enumerable: true, get: () => feedback.toJSON() });
    Object.defineProperty(state, 'unsaved', { enumerable: true, get: () => this.levels_.unsaved });
    Object.defineProperty(state, 'history', {
      enumerable: true,
      get: () => ({ entries: [...this.history_.entries], restorableFrom: this.history_.restorableFrom, more: this.history_.more }),
    });
  }

  get editor() { return this.state_.role === 'editor'; }

  // --- server messages -----------------------------------------------------

  welcome(message) {
    this.state_.opSeq = message.op_seq ?? null;
    this.changes_.reset(message.changes);
    this.scene_.reset(message.scene, 'welcome', message.level);
    this.levels_.follow(message);
    this.mode_.setRole(message.role);
    this.handles_.sync(true);
    if (this.groups_.hidden.length) this.groups_.sendHidden();
  }

  // A frame on the view: its camera is the one a handle drag projects with.
  frameDrawn(header) {
    this.handles_.frameDrawn(header);
  }

  // One applied op, ours or anyone's.
  applied(m) {
    this.state_.lastApplied = m;
    this.levels_.follow(m);
    if (Number.isFinite(m.op_seq)) this.state_.opSeq = m.op_seq;
    const op = m.op || {};
    // A batch is its members, applied in order, each as if it came alone.
    const ops = op.op === 'batch' && Array.isArray(op.ops) ? op.ops : [op];
    for (const member of ops) this.applyOne_(m, member || {});
    // After the scene, so a field waiting for this answer reads the new value.
    this.requests_.handle(m);
    const who = m.by && m.by !== this.state_.clientId ? ` by ${this.nameOf_(m.by)}` : '';
    this.levels_.announce(op, who, this.mode_.mode === 'construct');
    this.history_.applied();
  }

  applyOne_(m, op) {
    // Who changed what is read against the object as it was.
    const before = typeof op.id === 'string' || op.op === 'set_sun' ? structuredClone(this.scene_.find(op.id ?? 'sun')) : null;
    this.scene_.apply(op);
    this.changes_.applied({ ...m, op }, before);
  }

  presence(participants) {
    this.participants_ = participants;
    this.outliner_.setOthers(participants, this.state_.clientId);
  }

  // --- actions ----------------------------------------------------------------

  // Sends one edit op; resolves with its applied message. A refusal is
  // shown beside the control named by origin (see onSettled_).
  edit(op, origin) {
    return this.requests_.request({ type: 'edit', ...op }, origin);
  }

  // Selects id alone, or with add (Shift/Ctrl-click) adds it to the
  // selection or takes it out.
  select(id, { rebuild = false, add = false } = {}) {
    if (id && !this.scene_.has(id)) id = null;
    if (!add || !isObject(id) || !this.selected_.every(isObject)) {
      this.setSelection_(id ? [id] : [], { rebuild });
      return;
    }
    const has = this.selected_.includes(id);
    this.setSelection_(has ? this.selected_.filter((x) => x !== id) : [...this.selected_, id], { rebuild });
  }

  // Selects the objects `ids` (a box), or with add adds them to the objects
  // already selected.
  selectMany_(ids, add) {
    const kept = add ? this.selected_.filter(isObject) : [];
    this.setSelection_([...kept, ...ids.filter((id) => !kept.includes(id))]);
  }

  setSelection_(ids, { rebuild = false } = {}) {
    const id = ids[0] ?? null;
    const changed = id !== this.selection_;
    this.fieldLock_.release();
    this.selection_ = id;
    this.selected_ = ids;
    if (this.armed_ && this.armed_ !== id) this.disarm_();
    this.outliner_.setSelection(ids);
    if (changed || rebuild) this.inspector_.show(id);
    $('delete').disabled = !isObject(id);
    $('duplicate').disabled = !ids.some(isObject);
    // The server knows objects only; the sun and the ambient light are the
    // page's own entries.
    const objects = ids.filter(isObject);
    const key = objects.length ? objects.join(' ') : null;
    if (key !== this.sentSelection_ && this.editor) {
      this.sentSelection_ = key;
      const message = objects.length > 1 ? { type: 'select', ids: objects } : { type: 'select', id: objects[0] ?? null };
      this.requests_.send(message, 'select');
    }
  }

  // An inspector field changed on the shown object: the same field of every
  // other selected object of its kind changes with it, as one batch op. Of
  // a vector only the components that changed are shared (typing x = 3
  // lines the selection up at x = 3 and leaves each one's y and z).
  editShared_(op, origin) {
    this.fieldLock_.take();
    const kind = kindOf(op.id);
    const others = this.selected_.filter((id) => id !== op.id && kindOf(id) === kind);
    if (!String(op.op).startsWith('update_') || op.id !== this.selection_ || !others.length) {
      return this.edit(op, origin);
    }
    const shown = this.scene_.find(op.id);
    const shared = (id) => {
      const member = { ...op, id };
      for (const [key, value] of Object.entries(op)) {
        const was = shown?.[key];
        const theirs = this.scene_.find(id)?.[key];
        if (!Array.isArray(value) || !Array.isArray(was) || !Array.isArray(theirs)) continue;
        member[key] = theirs.map((v, i) => (value[i] !== was[i] ? value[i] : v));
      }
      return member;
    };
    return this.edit({ op: 'batch', ops: [op, ...others.map(shared)] }, origin);
  }

  removeSelected_() {
    const objects = this.selected_.filter(isObject);
    if (objects.length < 2) {
      this.remove(this.selection_);
      return;
    }
    this.edit({ op: 'batch', ops: objects.map((id) => ({ op: `remove_${kindOf(id)}`, id })) }, 'delete');
  }

  // Copies of the selected objects one snap grid step along the view's
  // right (the step set beside Snap, whether snapping is on or not), as one
  // batch op (one undo removes them all), then selected.
  async duplicate() {
    const step = this.handles_.snap.grid;
    const yaw = ((this.state_.camera?.yaw ?? 0) * Math.PI) / 180;
    const offset = [Math.cos(yaw) * step, 0, -Math.sin(yaw) * step];
    const ops = regroup(this.selected_.filter(isObject).map((id) => [kindOf(id), this.scene_.find(id)])
      .filter(([, o]) => o).map(([kind, o]) => copyOp(kind, o, offset)), this.groups_.names());
    if (!ops.length) return;
    try {
      const applied = await this.edit({ op: 'batch', ops }, 'duplicate');
      this.setSelection_(applied.op.ops.map((m) => m.id));
    } catch (e) {
      // Shown beside the button by onSettled_.
    }
  }

  remove(id) {
    const kind = kindOf(id);
    if (!OBJECT_KINDS.has(kind)) return;
    this.edit({ op: `remove_${kind}`, id }, 'delete');
  }

  undo(redo) {
    this.edit({ op: redo ? 'redo' : 'undo' }, redo ? 'redo' : 'undo');
  }

  // A model or sprite at `position`, or where the centre of the view
  // points, then selected.
  async add(kind, asset, at = null) {
    const origin = `add.${kind}`;
    if (!asset) {
      this.feedback_.set(origin, `there is no ${kind === 'model' ? 'model' : 'texture'} to add; upload one`);
      return;
    }
    const button = $(kind === 'model' ? 'add-model' : 'add-sprite');
    button.disabled = true;
    try {
      const position = at ?? await this.picker_.placement(this.state_.camera, origin);
      const op = kind === 'model'
        ? { op: 'add_model', asset, position }
        : { op: 'add_sprite', texture: asset, position };
      const applied = await this.edit(op, origin);
      this.select(applied.op.id);
    } catch (e) {
      // Shown beside the button by onSettled_.
    } finally {
      button.disabled = false;
    }
  }

  async addLight() {
    const position = this.cameraPosition_();
    if (!position) {
      this.feedback_.set('add.light', 'the camera is not known yet');
      return;
    }
    try {
      const applied = await this.edit({ op: 'add_light', position }, 'add.light');
      this.select(applied.op.id);
    } catch (e) {
      // Shown beside the button.
    }
  }

  // The next click in the view sets this sprite's target.
  arm(id) {
    this.armed_ = id;
    const banner = $('armed');
    banner.textContent = `Click where ${id} should walk to · Esc cancels`;
    banner.hidden = false;
    document.body.classList.add('arming');
    this.canvas_.focus({ preventScroll: true });
  }

  disarm_() {
    this.armed_ = null;
    $('armed').hidden = true;
    document.body.classList.remove('arming');
  }

  // --- events -----------------------------------------------------------------

  onMode_(mode) {
    this.canvas_.focus({ preventScroll: true });
    this.handles_.sync();
    if (mode !== 'construct') {
      this.disarm_();
      return;
    }
    this.library_.refresh();
  }

  onSettled_({ origin, ok, reply }) {
    if (ok) {
      this.feedback_.clear(origin);
      return;
    }
    const text = errorText(reply);
    // A drag's lock refused: the drag ends, and the handles' line says who has it.
    if (origin === 'handles.lock') {
      this.handles_.lockRefused();
      this.notices_.show(text);
      this.feedback_.set('handles', text);
      return;
    }
    // A refused select or lock has no control of its own.
    // Nor do paste, group and freeze: a notice, and their line in the errors.
    if (['paste', 'group', 'freeze'].includes(origin)) this.notices_.show(text);
    if (origin === 'select' || origin === 'lock') this.notices_.show(text);
    else this.feedback_.set(origin, text);
  }

  async onViewClick_(e) {
    if (this.mode_.mode !== 'construct' || e.button !== 0) return;
    const pixel = this.picker_.pixelAt(e);
    if (!pixel) return;
    // A press on a handle was a drag, not a click on what lies under it;
    // so was a box drawn.
    if (this.box_.tookClick() || await this.handles_.tookClick()) return;
    const armed = this.armed_;
    if (armed) {
      await this.setTarget_(armed, pixel);
      return;
    }
    try {
      const picked = await this.picker_.pick(pixel, 'select');
      // Shift, Ctrl or Cmd adds to the selection or takes out; on nothing it
      // keeps the selection.
      const add = e.shiftKey || e.ctrlKey || e.metaKey;
      const id = picked.object?.id ?? null;
      if (add && !id) return;
      // A click on one of a group selects the group.
      const group = this.scene_.find(id)?.group;
      if (group && !add) this.setSelection_(this.groups_.expand([id]));
      else this.select(id, { add });
    } catch (err) {
      // A pick refused (e.g. the view was just resized): shown as a notice.
    }
  }

  async setTarget_(id, pixel) {
    const origin = `${id}.target`;
    let picked;
    try {
      picked = await this.picker_.pick(pixel, origin);
    } catch (err) {
      return;
    }
    if (!Array.isArray(picked.position)) {
      $('armed').textContent = `Nothing there: click on a floor or a wall for ${id}'s target · Esc cancels`;
      return;
    }
    this.disarm_();
    const sprite = this.scene_.find(id);
    const op = { op: 'update_sprite', id, target: picked.position.map(round3) };
    if (sprite && !(sprite.speed > 0)) op.speed = DEFAULT_SPEED;
    this.edit(op, origin);
  }

  onKey_(e) {
    if (!this.editor || isFormField(e.target)) return;
    const redo = keyIs('redo', e);
    if (redo || keyIs('undo', e)) {
      e.preventDefault();
      if (!e.repeat) this.undo(redo);
      return;
    }
    if (this.mode_.mode !== 'construct') return;
    if (this.groups_.onKey(e, this.selected_)) return;
    if (keyIs('duplicate', e)) {
      e.preventDefault();
      if (!e.repeat) this.duplicate();
    } else if (keyIs('delete', e)) {
      e.preventDefault();
      this.removeSelected_();
    } else if (keyIs('rename', e) && isObject(this.selection_)) {
      e.preventDefault();
      this.outliner_.startRename(this.selection_);
    } else if (keyIs('deselect', e)) {
      if (this.handles_.dragging) return; // the drag's Esc puts the objects back
      if (this.armed_) this.disarm_();
      else this.select(null);
    }
  }

  // The level's spawn where the camera is, looking where it looks.
  spawnHere_() {
    const c = this.state_.camera;
    if (!c) return;
    const spawn = { position: c.position.map(round3), yaw: round3(c.yaw), pitch: round3(Math.max(-89, Math.min(89, c.pitch))) };
    this.edit({ op: 'set_level', spawn }, 'level.spawn');
  }

  cameraPosition_() {
    const c = this.state_.camera;
    return c ? c.position.map(round3) : null;
  }

  // The name of the other participant holding an edit lock on id, or null.
  holderOf_(id) {
    const p = this.participants_.find((x) => x.id !== this.state_.clientId && (x.locks ?? []).includes(id));
    return p ? p.name || p.id : null;
  }

  nameOf_(clientId) {
    const name = this.nameOfParticipant_(clientId);
    return name ? `${name} (${clientId})` : clientId;
  }
}
