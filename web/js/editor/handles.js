// The handles in constructor mode, for the page's lifetime: which kind the
// server draws at our selection (W/E/R and the panel's buttons), dragging
// one (the pick under the pointerdown says which), the value shown while
// dragging, and snapping. A drag holds an edit lock on what it moves (so
// nobody else's edit fights it, and the server makes all of it one undo
// step), sends update ops at most every SEND_MS and its exact final value at
// pointerup. With several objects selected the handles stand at their common
// centre and every update is one batch op of all of them (groupOps).
// Geometry in handle_math.js.

import { dragResult, frameRay, groupOps, ringStep } from './handle_math.js';
import { keyIs } from '../ui/keys.js';
import { isFormField } from '../input/input.js';
import { holdLock } from './held_lock.js';
import { kindOf } from './scene.js';

export const HANDLE_KINDS = ['translate', 'rotate', 'scale'];
const SEND_MS = 50;
const STORAGE_KEY = 'roomcast.snap';
export const DEFAULT_SNAP = { on: false, grid: 0.25, angle: 15, scale: 0.1 };

// The snap settings this browser remembers, or the defaults.
export function readSnap(storage) {
  try {
    const saved = JSON.parse(storage?.getItem(STORAGE_KEY) || 'null') || {};
    const step = (k) => (Number.isFinite(saved[k]) && saved[k] > 0 ? saved[k] : DEFAULT_SNAP[k]);
    return { on: saved.on === true, grid: step('grid'), angle: step('angle'), scale: step('scale') };
  } catch (e) {
    return { ...DEFAULT_SNAP };
  }
}

function rememberSnap(snap, storage) {
  try {
    storage?.setItem(STORAGE_KEY, JSON.stringify(snap));
  } catch (e) {
    // A browser that refuses storage forgets the steps on reload.
  }
}

const FIELD_LABELS = { position: ['x', 'y', 'z'], rotation: ['rx', 'ry', 'rz'], scale: ['sx', 'sy', 'sz'] };

// "x 1.250  y 0.500" for the fields a drag changed.
function valueText(result, start) {
  const parts = [];
  for (const [key, values] of Object.entries(result)) {
    values.forEach((v, i) => {
      if (v !== start[key][i] || values.length === 1) parts.push(`${FIELD_LABELS[key][i]} ${v.toFixed(3)}`);
    });
  }
  return parts.join('  ') || 'unchanged';
}

export class HandleTool {
  // canvas: the view; picker: the page's Picker; scene: the SceneStore;
  // send(message, origin): to the server; edit(op, origin): an edit request;
  // selection(): the selected objects' ids (the inspector's first);
  // holder(id): the name of someone else holding id's edit lock, or null;
  // refused(text): says why a drag did not start; active(): constructor mode as an editor;
  // looking(): the right button turns the view; elements: {kinds: {translate,
  // rotate, scale} buttons, snap button, grid, angle, scale inputs, label}.
  constructor({ canvas, picker, scene, send, edit, selection, holder, refused, active, looking, storage, elements, state }) {
    Object.assign(this, { canvas_: canvas, picker_: picker, scene_: scene, send_: send, edit_: edit });
    Object.assign(this, { selection_: selection, active_: active, looking_: looking, storage_: storage });
    Object.assign(this, { holder_: holder, refused_: refused });
    this.el_ = elements;
    this.kind_ = 'translate';
    this.sentKind_ = null;
    this.snap_ = readSnap(storage);
    this.frame_ = null; // the frame on the view: {camera, width, height}
    this.drag_ = null;
    this.pressed_ = null; // the pointerdown's pick: resolves true when it took a handle
    this.state_ = state;
    state.handles = { kind: this.kind_, dragging: null, snap: this.snap_ };
    this.wire_();
  }

  wire_() {
    for (const kind of HANDLE_KINDS) this.el_.kinds[kind].addEventListener('click', () => this.setKind(kind));
    this.el_.snap.addEventListener('click', () => this.setSnap({ on: !this.snap_.on }));
    for (const key of ['grid', 'angle', 'scale']) {
      this.el_[key].addEventListener('change', () => {
        const v = Number(this.el_[key].value);
        if (Number.isFinite(v) && v > 0) this.setSnap({ [key]: v });
        else this.el_[key].value = String(this.snap_[key]);
      });
    }
    window.addEventListener('keydown', (e) => this.onKey_(e));
    this.canvas_.addEventListener('pointerdown', (e) => this.onDown_(e));
    this.canvas_.addEventListener('pointermove', (e) => this.onMove_(e));
    this.canvas_.addEventListener('pointerup', (e) => this.onUp_(e));
    this.canvas_.addEventListener('pointercancel', (e) => this.onUp_(e));
    // A page that loses the focus mid-drag gets no pointerup: the drag ends there.
    window.addEventListener('blur', () => {
      const drag = this.drag_;
      if (drag?.handle) this.finish_(drag);
      else if (drag) this.cancel_(drag);
    });
    this.showKind_();
    this.showSnap_();
  }

  get kind() { return this.kind_; }

  // The snap steps ({on, grid, angle, scale}).
  get snap() { return this.snap_; }

  // Whether a handle is being dragged (Esc then puts it back, not the selection).
  get dragging() { return Boolean(this.drag_); }

  setKind(kind) {
    this.kind_ = kind;
    this.showKind_();
    this.sync();
  }

  setSnap(change) {
    this.snap_ = { ...this.snap_, ...change };
    rememberSnap(this.snap_, this.storage_);
    this.state_.handles.snap = this.snap_;
    this.showSnap_();
  }

  // Tells the server the handles to draw: ours in constructor mode, none
  // otherwise. Again after a reconnect (`force`): a new connection starts without.
  sync(force = false) {
    const kind = this.active_() ? this.kind_ : 'none';
    if (kind === this.sentKind_ && !force) return;
    this.sentKind_ = kind;
    this.send_({ type: 'handles', kind });
  }

  // The frame on the view, {camera, width, height}, or null before one with a camera.
  get frame() {
    return this.frame_;
  }

  frameDrawn(header) {
    if (header.camera) this.frame_ = { camera: header.camera, width: header.width, height: header.height };
  }

  // For the view's click: whether the pointerdown before it took a handle
  // (then the click selects nothing).
  async tookClick() {
    return this.pressed_ ? this.pressed_ : false;
  }

  showKind_() {
    this.state_.handles.kind = this.kind_;
    for (const kind of HANDLE_KINDS) this.el_.kinds[kind].setAttribute('aria-pressed', String(kind === this.kind_));
  }

  showSnap_() {
    this.el_.snap.setAttribute('aria-pressed', String(this.snap_.on));
    this.el_.snap.textContent = `Snap: ${this.snap_.on ? 'on' : 'off'}`;
    for (const key of ['grid', 'angle', 'scale']) {
      if (document.activeElement !== this.el_[key]) this.el_[key].value = String(this.snap_[key]);
    }
  }

  onKey_(e) {
    if (keyIs('drag-cancel', e) && this.drag_) {
      e.preventDefault();
      this.putBack_(this.drag_);
      return;
    }
    const kind = keyIs('handle-move', e) ? 'translate' : keyIs('handle-rotate', e) ? 'rotate'
      : keyIs('handle-scale', e) ? 'scale' : null;
    if (!kind || !this.active_() || isFormField(e.target)) return;
    if (this.looking_()) return; // W moves the camera while the right button looks
    e.preventDefault();
    this.setKind(kind);
  }

  // The pointer's point in the frame's pixels (continuous), or null.
  pointOf_(e) {
    return this.picker_.framePointAt(e);
  }

  onDown_(e) {
    if (!this.drag_) this.pressed_ = null;
    if (e.button !== 0 || !this.active_() || !this.frame_ || this.drag_) return;
    const pixel = this.picker_.pixelAt(e);
    const point = this.pointOf_(e);
    const ids = this.selection_();
    if (!pixel || !point || !ids.length) return;
    this.canvas_.setPointerCapture(e.pointerId);
    const frame = this.frame_;
    const drag = {
      ids, frame, point, latest: point, up: false, pointerId: e.pointerId, handle: null, ctrl: e.ctrlKey,
    };
    this.drag_ = drag;
    this.pressed_ = this.picker_.pick(pixel, 'handles').then((picked) => {
      const o = picked.object;
      if (o?.kind !== 'handle' || this.drag_ !== drag) return this.cancel_(drag);
      return this.begin_(drag, o);
    }, () => this.cancel_(drag));
  }

  cancel_(drag) {
    if (this.drag_ === drag) this.drag_ = null;
    if (this.canvas_.hasPointerCapture(drag.pointerId)) this.canvas_.releasePointerCapture(drag.pointerId);
    return false;
  }

  begin_(drag, handle) {
    const objects = drag.ids.map((id) => this.scene_.find(id));
    if (objects.some((o) => !o)) return this.cancel_(drag);
    // Someone else's lock (as presence has it) stops the drag before it starts.
    const held = drag.ids.find((id) => this.holder_(id));
    if (held) {
      this.refused_(`${held} is being edited by ${this.holder_(held)}`);
      this.cancel_(drag);
      return true;
    }
    drag.handle = handle;
    drag.members = objects.map((o) => ({
      id: o.id, position: o.position, rotation: o.rotation || [0, 0, 0],
      scale: Array.isArray(o.scale) ? o.scale : [1, 1, 1],
    }));
    // One object: its own values. A group: its centre, unturned and unscaled;
    // groupOps carries the change over to every member.
    drag.start = drag.members.length === 1 ? drag.members[0]
      : { position: handle.centre, rotation: [0, 0, 0], scale: [1, 1, 1] };
    this.lock_(drag);
    drag.startRay = this.rayAt_(drag, drag.point);
    drag.lastRay = drag.startRay;
    drag.swept = 0;
    drag.result = null;
    drag.sentAt = -Infinity;
    drag.sent = null;
    this.state_.handles.dragging = { handle: handle.handle, axis: handle.axis, ids: drag.ids };
    this.update_(drag, drag.latest);
    if (drag.up) this.finish_(drag);
    return true;
  }

  rayAt_(drag, point) {
    const { camera, width, height } = drag.frame;
    return frameRay(camera, width, height, point.x, point.y);
  }

  onMove_(e) {
    const drag = this.drag_;
    if (!drag || e.pointerId !== drag.pointerId) return;
    const point = this.pointOf_(e);
    if (!point) return;
    drag.latest = point;
    drag.ctrl = e.ctrlKey;
    if (drag.handle) this.update_(drag, point);
  }

  onUp_(e) {
    const drag = this.drag_;
    if (!drag || e.pointerId !== drag.pointerId) return;
    drag.up = true;
    const point = this.pointOf_(e);
    if (point) drag.latest = point;
    if (!drag.handle) return;
    if (point) this.update_(drag, point);
    this.finish_(drag);
  }

  update_(drag, point) {
    const ray = this.rayAt_(drag, point);
    if (drag.handle.handle === 'rotate') {
      // Summed step by step, so a sweep past half a turn keeps counting.
      const step = ringStep(drag.handle, drag.lastRay, ray);
      if (step !== null) drag.swept += step;
    }
    drag.lastRay = ray;
    const snap = this.snap_.on || drag.ctrl ? this.snap_ : null;
    const pointer = { dx: point.x - drag.point.x, dy: point.y - drag.point.y };
    const result = dragResult(drag.handle, drag.start, drag.startRay, ray, snap, { swept: drag.swept, pointer });
    if (!result) return;
    drag.result = result;
    this.showLabel_(valueText(result, drag.start), point, drag.frame);
    this.scheduleSend_(drag);
  }

  scheduleSend_(drag) {
    const wait = drag.sentAt + SEND_MS - performance.now();
    if (wait <= 0) return this.sendUpdate_(drag);
    if (!drag.timer) drag.timer = setTimeout(() => { drag.timer = null; this.sendUpdate_(drag); }, wait);
  }

  sendUpdate_(drag) {
    if (!drag.result || drag.refused) return;
    drag.sentAt = performance.now();
    drag.sent = drag.result;
    if (drag.members.length === 1) {
      this.edit_({ op: `update_${kindOf(drag.ids[0])}`, id: drag.ids[0], ...drag.result }, 'handles');
      return;
    }
    const ops = groupOps(drag.handle, drag.members, drag.result, kindOf);
    this.edit_({ op: 'batch', ops }, 'handles');
  }

  // The lock of everything the drag moves, taken at its start and renewed
  // while it lasts. The server answers only a refusal (lockRefused).
  lock_(drag) {
    drag.lock = holdLock(this.send_, drag.ids, 'handles.lock');
  }

  // Someone else took the object first: the drag stops sending (the
  // updates already sent are refused as `locked` too) and ends.
  lockRefused() {
    const drag = this.drag_;
    if (!drag?.handle) return;
    drag.refused = true;
    this.end_(drag);
  }

  finish_(drag) {
    clearTimeout(drag.timer);
    drag.timer = null;
    if (drag.result && drag.result !== drag.sent) this.sendUpdate_(drag);
    this.end_(drag);
  }

  // Esc: the objects go back to where the drag found them.
  putBack_(drag) {
    if (!drag.handle) return this.cancel_(drag);
    clearTimeout(drag.timer);
    drag.timer = null;
    if (drag.sent) {
      drag.result = Object.fromEntries(Object.keys(drag.sent).map((key) => [key, drag.start[key]]));
      this.sendUpdate_(drag);
    }
    this.end_(drag);
  }

  end_(drag) {
    clearTimeout(drag.timer);
    drag.timer = null;
    if (drag.lock) {
      drag.lock.release();
      drag.lock = null;
    }
    this.el_.label.hidden = true;
    this.state_.handles.dragging = null;
    this.cancel_(drag);
  }

  showLabel_(text, point, frame) {
    const label = this.el_.label;
    const r = this.canvas_.getBoundingClientRect();
    label.textContent = text;
    label.style.left = `${r.left + (point.x / frame.width) * r.width + 16}px`;
    label.style.top = `${r.top + (point.y / frame.height) * r.height + 16}px`;
    label.hidden = false;
  }
}
