// Box select in constructor mode, for the page's lifetime: a left drag that
// does not start on a handle draws a rectangle over the view, and at release
// everything whose position shows inside it is selected (with Shift, Ctrl or
// Cmd held, added to the selection). Positions are projected through the
// camera the frame on the view was rendered from, as the server projects
// them, so what the box covers in the picture is what it selects.

import { projectToView } from '../people/labels.js';

// A shorter drag is a click.
const MIN_DRAG_PX = 5;

// The ids of `objects` ({id, position}) whose position shows inside the
// rectangle with corners a and b ({x, y}, the frame's pixels) of `frame`
// ({camera, width, height}); in front of the camera only.
export function objectsInBox(objects, frame, a, b) {
  const [x0, x1] = [Math.min(a.x, b.x), Math.max(a.x, b.x)];
  const [y0, y1] = [Math.min(a.y, b.y), Math.max(a.y, b.y)];
  const view = { width: frame.width, height: frame.height, fov: frame.camera.fov };
  const inside = [];
  for (const o of objects) {
    const p = Array.isArray(o.position) ? projectToView(frame.camera, o.position, view) : null;
    if (p && p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1) inside.push(o.id);
  }
  return inside;
}

export class BoxSelect {
  // canvas: the view; picker: maps pointer events to the frame's pixels;
  // frame(): the frame on the view ({camera, width, height}) or null;
  // active(): constructor mode for an editor; tookHandle(): resolves true
  // when the pointerdown took a handle (then no box); objects(): everything
  // that can be selected; select(ids, add): makes the selection.
  constructor({ canvas, picker, frame, active, tookHandle, objects, select }) {
    this.canvas_ = canvas;
    this.picker_ = picker;
    this.active_ = active;
    this.tookHandle_ = tookHandle;
    this.objects_ = objects;
    this.select_ = select;
    this.frame_ = frame;
    this.press_ = null; // {start, startClient, allowed, shown, pointerId}
    this.boxed_ = false; // the last press ended as a box, not a click
    this.el_ = document.createElement('div');
    this.el_.className = 'box-select';
    this.el_.hidden = true;
    canvas.parentElement.append(this.el_);
    canvas.addEventListener('pointerdown', (e) => this.onDown_(e));
    canvas.addEventListener('pointermove', (e) => this.onMove_(e));
    canvas.addEventListener('pointerup', (e) => this.onUp_(e));
    canvas.addEventListener('pointercancel', () => this.end_());
  }

  // For the view's click: whether the press before it drew a box (then the
  // click selects nothing of its own).
  tookClick() {
    return this.boxed_;
  }

  onDown_(e) {
    this.boxed_ = false;
    if (e.button !== 0 || !this.active_()) return;
    const start = this.picker_.framePointAt(e);
    if (!start) return;
    this.canvas_.setPointerCapture(e.pointerId); // a release outside the view still ends the box
    const press = { start, startClient: { x: e.clientX, y: e.clientY }, allowed: false, shown: false,
      pointerId: e.pointerId };
    this.press_ = press;
    Promise.resolve(this.tookHandle_()).then((took) => {
      if (this.press_ === press) press.allowed = !took;
    });
  }

  onMove_(e) {
    const press = this.press_;
    if (!press || e.pointerId !== press.pointerId || !press.allowed) return;
    const dx = e.clientX - press.startClient.x;
    const dy = e.clientY - press.startClient.y;
    if (!press.shown && Math.hypot(dx, dy) < MIN_DRAG_PX) return;
    press.shown = true;
    this.draw_(press.startClient, { x: e.clientX, y: e.clientY });
  }

  onUp_(e) {
    const press = this.press_;
    if (!press || e.pointerId !== press.pointerId) return;
    const end = this.picker_.framePointAt(e);
    this.end_();
    const frame = this.frame_();
    if (!press.shown || !end || !frame) return;
    this.boxed_ = true;
    const ids = objectsInBox(this.objects_(), frame, press.start, end);
    this.select_(ids, e.shiftKey || e.ctrlKey || e.metaKey);
  }

  end_() {
    this.press_ = null;
    this.el_.hidden = true;
  }

  // The rectangle between two client points, in the view's parent's frame.
  draw_(a, b) {
    const r = this.canvas_.parentElement.getBoundingClientRect();
    const s = this.el_.style;
    s.left = `${Math.min(a.x, b.x) - r.left}px`;
    s.top = `${Math.min(a.y, b.y) - r.top}px`;
    s.width = `${Math.abs(a.x - b.x)}px`;
    s.height = `${Math.abs(a.y - b.y)}px`;
    this.el_.hidden = false;
  }
}
