// Keyboard and mouse input for the page's lifetime: held movement keys as
// key/keys messages, and mouse movement as look messages: pointer-locked in
// walk mode, dragging with the right button in constructor mode (where a
// left click selects instead).

import { codesOf, keyIs } from '../ui/keys.js';

// The codes the server integrates while held (the key table's moving entries).
export const MOVEMENT_KEYS = new Set(codesOf('move', 'turn', 'up-down', 'run'));

// The protocol asks for the held set at least every 250 ms; a little more
// often leaves room for a busy main thread.
const HELD_RESEND_MS = 200;
// Degrees of turn per pixel of mouse movement.
const LOOK_DEG_PER_PX = 0.15;

// True for an element that takes keys itself: a text box, a list, a
// switch, a button. Keys pressed there are its own, not the camera's and not
// the page's shortcuts.
export function isFormField(target) {
  if (!target || !(target instanceof Element)) return false;
  return target.isContentEditable || target.matches('input, textarea, select, button');
}

// Events: steer [] the user moved or looked (a movement key went down, the
// mouse turned the view): they are driving their camera themselves;
// held [{held, at, seq}] the held set changed at `at` (performance.now()),
// sent as input `seq`; look [{dyaw, dpitch}] the mouse turned the view by
// so many degrees, to be sent on the next animation frame; looked [{seq}]
// the looks so far went out as input `seq`.
export class Input extends EventTarget {
  // send(message) sends one message; canvas is the element that takes the
  // pointer lock.
  constructor({ send, canvas }) {
    super();
    this.send_ = send;
    this.canvas_ = canvas;
    this.held_ = new Set();
    this.lookX_ = 0;
    this.lookY_ = 0;
    this.lookQueued_ = false;
    this.mode_ = 'walk';
    this.dragLook_ = false;
  }

  // 'walk': a click takes the pointer lock; 'construct': it does not (the
  // click selects), and the lock is let go.
  setMode(mode) {
    this.mode_ = mode;
    if (mode !== 'walk' && document.pointerLockElement === this.canvas_) document.exitPointerLock();
  }

  get held() { return [...this.held_]; }
  // Whether the right button turns the view (constructor mode).
  get looking() { return this.dragLook_; }

  start() {
    window.addEventListener('keydown', (e) => this.onKeyDown_(e));
    window.addEventListener('keyup', (e) => this.onKeyUp_(e));
    window.addEventListener('blur', () => this.releaseAll());
    document.addEventListener('visibilitychange', () => {
      if (document.hidden) this.releaseAll();
    });
    setInterval(() => {
      if (this.held_.size > 0) this.sendHeld();
    }, HELD_RESEND_MS);

    this.canvas_.addEventListener('click', () => {
      if (this.mode_ === 'walk' && document.pointerLockElement !== this.canvas_) {
        // Chrome returns a promise that rejects when the lock is refused
        // (e.g. right after Esc); other browsers return nothing.
        const p = this.canvas_.requestPointerLock?.();
        if (p && p.catch) p.catch(() => {});
      }
    });
    document.addEventListener('mousemove', (e) => this.onMouseMove_(e));

    // Constructor mode: hold the right button and drag to look around.
    this.canvas_.addEventListener('contextmenu', (e) => {
      if (this.mode_ !== 'walk') e.preventDefault();
    });
    this.canvas_.addEventListener('pointerdown', (e) => {
      if (this.mode_ === 'walk' || e.button !== 2) return;
      this.dragLook_ = true;
      this.canvas_.setPointerCapture(e.pointerId);
    });
    const endDrag = (e) => {
      if (!this.dragLook_) return;
      this.dragLook_ = false;
      if (this.canvas_.hasPointerCapture(e.pointerId)) this.canvas_.releasePointerCapture(e.pointerId);
    };
    this.canvas_.addEventListener('pointerup', endDrag);
    this.canvas_.addEventListener('pointercancel', endDrag);
  }

  // The full held set; after a reconnect this puts the server's set in step.
  sendHeld() {
    this.send_({ type: 'keys', down: [...this.held_] });
  }

  // Forgets every held key and tells the server, so no key stays stuck
  // while the page cannot see the key going up.
  releaseAll() {
    this.held_.clear();
    this.changed_(performance.now(), this.send_({ type: 'keys', down: [] }));
  }

  changed_(at, seq) {
    this.dispatchEvent(new CustomEvent('held', { detail: { held: [...this.held_], at, seq } }));
  }

  onKeyDown_(e) {
    if (!MOVEMENT_KEYS.has(e.code) || isFormField(e.target)) return;
    // In constructor mode W picks the move handles (handles.js) and moves
    // the camera only while the right button looks, as in other editors.
    if (this.mode_ === 'construct' && keyIs('handle-move', e) && !this.dragLook_) return;
    // Leave the browser's own shortcuts (Ctrl+W, Cmd+L...) alone.
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    e.preventDefault();
    if (e.repeat || this.held_.has(e.code)) return;
    this.held_.add(e.code);
    this.dispatchEvent(new CustomEvent('steer'));
    this.changed_(e.timeStamp, this.send_({ type: 'key', code: e.code, down: true }));
  }

  onKeyUp_(e) {
    if (!MOVEMENT_KEYS.has(e.code)) return;
    // A held key is let go wherever focus went, but a form field's own keys
    // (Space on a button) keep their meaning.
    if (!isFormField(e.target)) e.preventDefault();
    if (!this.held_.delete(e.code)) return;
    this.changed_(e.timeStamp, this.send_({ type: 'key', code: e.code, down: false }));
  }

  onMouseMove_(e) {
    if (document.pointerLockElement !== this.canvas_ && !this.dragLook_) return;
    this.lookX_ += e.movementX;
    this.lookY_ += e.movementY;
    this.dispatchEvent(new CustomEvent('look', {
      detail: { dyaw: -e.movementX * LOOK_DEG_PER_PX, dpitch: -e.movementY * LOOK_DEG_PER_PX },
    }));
    // One look message per animation frame at most, however fast the mouse
    // reports.
    if (!this.lookQueued_) {
      this.lookQueued_ = true;
      requestAnimationFrame(() => this.flushLook_());
    }
  }

  flushLook_() {
    this.lookQueued_ = false;
    const dx = this.lookX_;
    const dy = this.lookY_;
    this.lookX_ = 0;
    this.lookY_ = 0;
    if (dx === 0 && dy === 0) return;
    this.dispatchEvent(new CustomEvent('steer'));
    // Positive yaw turns left and positive pitch looks up, so a mouse moving
    // right (dx > 0) or down (dy > 0) gives negative angles.
    const round = (v) => Math.round(v * 1000) / 1000;
    const seq = this.send_({
      type: 'look',
      dyaw: round(-dx * LOOK_DEG_PER_PX),
      dpitch: round(-dy * LOOK_DEG_PER_PX),
    });
    this.dispatchEvent(new CustomEvent('looked', { detail: { seq } }));
  }
}
