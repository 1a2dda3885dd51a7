// Navigation in constructor mode, for the page's lifetime, as editors do
// it: Alt+drag orbits about the selection (or the point under the pointer),
// a middle-button drag pans, the wheel zooms toward the pointer, and F
// frames the selection (all of the level when nothing is selected).
//
// The page integrates these and sends the result as set_camera: the camera
// stays the server's (everyone sees the avatar where it is, walking and the
// keys go on from there), while the pivot, the pointer and the selection
// are the page's to know, and a new kind of held input for the server to
// integrate would buy nothing a teleport does not. Sends are at most one
// an animation frame. Navigating flies the camera first (a walker would fall
// to the floor or stop at walls mid-orbit); Shift+F walks again.

import { isFormField } from '../input/input.js';
import { keyIs } from '../ui/keys.js';
import { kindOf } from './scene.js';

const RAD = Math.PI / 180;
// Degrees of orbit per pixel dragged.
const ORBIT_DEG_PER_PX = 0.3;
// A wheel notch moves this share of the distance to the pivot, at least MIN_ZOOM_M.
const ZOOM_SHARE = 0.15;
const MIN_ZOOM_M = 0.2;
// Where the pivot is when nothing is selected and the pointer is over background.
const DEFAULT_PIVOT_M = 5;

const add = (a, b, s = 1) => a.map((v, i) => v + b[i] * s);
const sub = (a, b) => a.map((v, i) => v - b[i]);
const len = (a) => Math.hypot(...a);
const clampPitch = (p) => Math.max(-89, Math.min(89, p));
const round3 = (v) => Math.round(v * 1000) / 1000;

// The camera's axes for a yaw and pitch in degrees (docs/protocol.md "Camera and input").
export function cameraAxes(yaw, pitch) {
  const y = yaw * RAD, p = pitch * RAD;
  const forward = [-Math.sin(y) * Math.cos(p), Math.sin(p), -Math.cos(y) * Math.cos(p)];
  const right = [Math.cos(y), 0, -Math.sin(y)];
  const up = [
    right[1] * forward[2] - right[2] * forward[1],
    right[2] * forward[0] - right[0] * forward[2],
    right[0] * forward[1] - right[1] * forward[0],
  ];
  return { forward, right, up };
}

// The camera `dx`, `dy` pixels of orbit about `pivot` from `camera`: it
// stays as far from the pivot and looks at it.
export function orbit(camera, pivot, dx, dy) {
  const v = sub(camera.position, pivot);
  const d = Math.max(len(v), 1e-3);
  const yaw = Math.atan2(v[0], v[2]) / RAD - dx * ORBIT_DEG_PER_PX;
  const pitch = clampPitch(-Math.asin(Math.max(-1, Math.min(1, v[1] / d))) / RAD - dy * ORBIT_DEG_PER_PX);
  const { forward } = cameraAxes(yaw, pitch);
  return { position: add(pivot, forward, -d), yaw, pitch };
}

// Where a selection (objects of the scene) is and how big, roughly: the
// mean of the positions, and a radius that holds them all.
export function extent(objects) {
  if (!objects.length) return null;
  const centre = [0, 1, 2].map((i) => objects.reduce((s, o) => s + o.position[i], 0) / objects.length);
  const size = (o) => (Array.isArray(o.scale) ? Math.max(...o.scale.map(Math.abs))
    : Array.isArray(o.size) ? Math.max(...o.size) : 0.5);
  const radius = Math.max(0.5, ...objects.map((o) => len(sub(o.position, centre)) + size(o)));
  return { centre, radius };
}

// The camera that shows all of `ext` with the same yaw and pitch.
export function frame(camera, ext, fovDeg) {
  const { forward } = cameraAxes(camera.yaw, camera.pitch);
  const d = ext.radius / Math.sin((fovDeg * RAD) / 2);
  return { position: add(ext.centre, forward, -d), yaw: camera.yaw, pitch: camera.pitch };
}

export class Navigator {
  // canvas: the view; state: window.roomcast (its camera); picker: the
  // page's Picker; scene: the SceneStore; selection(): the selected ids;
  // send(message): Connection.send; active(): whether constructor mode is
  // on; fly(): makes the camera fly, if it walks.
  constructor({ canvas, state, picker, scene, selection, send, active, fly }) {
    Object.assign(this, { canvas_: canvas, state_: state, picker_: picker, scene_: scene,
      selection_: selection, send_: send, active_: active, fly_: fly });
    this.drag_ = null; // {kind: 'orbit'|'pan', pointerId, last: {x, y}, pivot}
    this.pose_ = null; // the camera as this page last moved it, while it moves it
    this.poseAt_ = 0;
    this.pending_ = false;
    this.navigated_ = false; // the press was a navigation: its click selects nothing
    // Capture, on the window: a navigation's press never reaches the box
    // select, the handles or the click that selects.
    window.addEventListener('pointerdown', (e) => this.onDown_(e), true);
    window.addEventListener('pointermove', (e) => this.onMove_(e), true);
    window.addEventListener('pointerup', (e) => this.onUp_(e), true);
    window.addEventListener('click', (e) => {
      if (e.target === canvas && this.navigated_) e.stopPropagation();
      this.navigated_ = false;
    }, true);
    canvas.addEventListener('wheel', (e) => this.onWheel_(e), { passive: false });
    window.addEventListener('keydown', (e) => {
      if (!keyIs('frame', e) || e.repeat) return;
      if (!this.active_() || isFormField(e.target)) return;
      e.preventDefault();
      this.frameSelection();
    });
    // The middle button's auto-scroll would fight a pan.
    canvas.addEventListener('mousedown', (e) => { if (e.button === 1 && this.active_()) e.preventDefault(); });
  }

  // F: the camera moves back until the selection fills the view; with
  // nothing selected, the whole level.
  frameSelection() {
    const camera = this.camera_();
    if (!camera) return;
    const ext = extent(this.selectedObjects_()) || extent(this.allObjects_());
    if (!ext) return;
    this.moveTo_(frame(camera, ext, this.scene_.data.fov));
  }

  selectedObjects_() {
    return this.selection_().filter((id) => ['model', 'light', 'sprite'].includes(kindOf(id)))
      .map((id) => this.scene_.find(id)).filter((o) => o && Array.isArray(o.position));
  }

  allObjects_() {
    const d = this.scene_.data;
    return [...d.models, ...d.lights, ...d.sprites];
  }

  // The camera to move from: this page's own while it keeps moving it (the
  // server's frames lag behind), else the server's.
  camera_() {
    if (this.pose_ && performance.now() - this.poseAt_ < 1000) return this.pose_;
    const c = this.state_.camera;
    return c ? { position: [...c.position], yaw: c.yaw, pitch: c.pitch } : null;
  }

  moveTo_(pose) {
    this.fly_();
    this.pose_ = { ...pose, pitch: clampPitch(pose.pitch) };
    this.poseAt_ = performance.now();
    if (this.pending_) return;
    this.pending_ = true;
    requestAnimationFrame(() => {
      this.pending_ = false;
      const p = this.pose_;
      const yaw = ((((p.yaw + 180) % 360) + 360) % 360) - 180;
      this.send_({ type: 'set_camera', position: p.position.map(round3), yaw: round3(yaw), pitch: round3(p.pitch) });
    });
  }

  // What an orbit turns about: the selection, else the point under the
  // pointer, else a point ahead of the camera.
  async pivot_(e, camera) {
    const ext = extent(this.selectedObjects_());
    if (ext) return ext.centre;
    const pixel = this.picker_.pixelAt(e);
    try {
      const picked = pixel ? await this.picker_.pick(pixel, 'orbit') : null;
      if (Array.isArray(picked?.position)) return picked.position;
    } catch (err) {
      // A refused pick: orbit about the point ahead.
    }
    return add(camera.position, cameraAxes(camera.yaw, camera.pitch).forward, DEFAULT_PIVOT_M);
  }

  onDown_(e) {
    if (e.target !== this.canvas_ || !this.active_()) return;
    const kind = e.button === 0 && e.altKey ? 'orbit' : e.button === 1 ? 'pan' : null;
    if (!kind) return;
    e.stopPropagation();
    e.preventDefault();
    const camera = this.camera_();
    if (!camera) return;
    this.canvas_.setPointerCapture(e.pointerId);
    this.navigated_ = true;
    const drag = { kind, pointerId: e.pointerId, last: { x: e.clientX, y: e.clientY }, moved: { x: 0, y: 0 },
      pivot: null, camera };
    this.drag_ = drag;
    const ext = extent(this.selectedObjects_());
    drag.distance = ext ? len(sub(camera.position, ext.centre)) : DEFAULT_PIVOT_M;
    if (kind === 'orbit') this.pivot_(e, camera).then((pivot) => { drag.pivot = pivot; this.apply_(drag); });
  }

  onMove_(e) {
    const drag = this.drag_;
    if (!drag || e.pointerId !== drag.pointerId) return;
    e.stopPropagation();
    drag.moved.x += e.clientX - drag.last.x;
    drag.moved.y += e.clientY - drag.last.y;
    drag.last = { x: e.clientX, y: e.clientY };
    this.apply_(drag);
  }

  // The camera for everything dragged since the press, from the camera then.
  apply_(drag) {
    const { x, y } = drag.moved;
    if (drag.kind === 'orbit') {
      if (drag.pivot) this.moveTo_(orbit(drag.camera, drag.pivot, x, y));
      return;
    }
    const { right, up } = cameraAxes(drag.camera.yaw, drag.camera.pitch);
    const metresPerPx = (2 * drag.distance * Math.tan((this.scene_.data.fov * RAD) / 2)) / this.canvas_.clientHeight;
    const position = add(add(drag.camera.position, right, -x * metresPerPx), up, y * metresPerPx);
    this.moveTo_({ ...drag.camera, position });
  }

  onUp_(e) {
    const drag = this.drag_;
    if (!drag || e.pointerId !== drag.pointerId) return;
    e.stopPropagation();
    this.drag_ = null;
    if (this.canvas_.hasPointerCapture(e.pointerId)) this.canvas_.releasePointerCapture(e.pointerId);
  }

  // A notch of the wheel moves the camera along the ray under the pointer.
  onWheel_(e) {
    if (!this.active_()) return;
    e.preventDefault();
    const camera = this.camera_();
    if (!camera || e.deltaY === 0) return;
    const rect = this.canvas_.getBoundingClientRect();
    const t = Math.tan((this.scene_.data.fov * RAD) / 2);
    const x = ((2 * (e.clientX - rect.left)) / rect.width - 1) * t * (rect.width / rect.height);
    const y = (1 - (2 * (e.clientY - rect.top)) / rect.height) * t;
    const { forward, right, up } = cameraAxes(camera.yaw, camera.pitch);
    const ray = add(add(forward, right, x), up, y);
    const dir = ray.map((v) => v / len(ray));
    const ext = extent(this.selectedObjects_());
    const distance = ext ? len(sub(camera.position, ext.centre)) : DEFAULT_PIVOT_M;
    const step = Math.max(MIN_ZOOM_M, distance * ZOOM_SHARE) * (e.deltaY < 0 ? 1 : -1);
    this.moveTo_({ ...camera, position: add(camera.position, dir, step) });
  }
}
