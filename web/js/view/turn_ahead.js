// Turning ahead of the frames, for the page's lifetime (docs/page.md
// "Turning ahead of the frames"): on every display frame, while the page's
// estimate of its camera (warp.js TurnEstimate) looks another way than the
// camera of the frame on the view, the frame is shown re-projected for the
// estimate (warp_view.js), so turn keys and mouse look answer at once
// whatever the round trip. A switch over the view turns it off; the choice
// is remembered.
//
// Copying a frame into the warp's texture can take milliseconds (tens in a
// browser without a GPU), so the first warp of a turn must not wait for it:
// while nothing turns, the newest frame is copied when the page is idle (at
// most every IDLE_UPLOAD_MS), and a turn starts from the copy there is,
// re-projected from that copy's own camera; while it turns, the newest frame
// is copied at most every TURN_UPLOAD_MS (each copy is re-projected from its
// own camera, so an older one is still turned right; only what moves in it
// is a little behind).

import { TurnEstimate, applyWarp, isTurnKey, sameDirection, warpMatrix } from './warp.js';
import { rgbOf } from './warp_view.js';

export const STORAGE_KEY = 'roomcast.turnAhead';
const IDLE_UPLOAD_MS = 200;
const TURN_UPLOAD_MS = 100;

// Whether turning ahead is on: on unless the browser remembers it off.
export function readTurnAhead(storage) {
  try {
    return storage?.getItem(STORAGE_KEY) !== 'off';
  } catch (e) {
    return true;
  }
}

function rememberTurnAhead(on, storage) {
  try {
    storage?.setItem(STORAGE_KEY, on ? 'on' : 'off');
  } catch (e) {
    // A browser that refuses storage forgets the choice on reload.
  }
}

export class TurnAhead {
  // view: a WarpView; input: the page's Input (held, look, looked events);
  // state: window.roomcast (its `turnAhead` is kept here); button: the
  // switch; storage: localStorage or null; background(): the scene's
  // background colour, '#rrggbb', shown where the frame holds no picture.
  constructor({ view, input, state, button, storage, background }) {
    this.view_ = view;
    this.state_ = state;
    this.button_ = button;
    this.storage_ = storage;
    this.background_ = background;
    this.estimate_ = new TurnEstimate();
    this.frame_ = null; // the frame on the view: {camera: {yaw, pitch, fov, ...}, width, height}
    this.inTexture_ = false; // whether the warp's texture holds that frame
    this.idleUpload_ = null; // a timer for the next copy while nothing turns
    this.lastUpload_ = -Infinity;
    this.drawn_ = null; // {yaw, pitch, picture} of the warp on screen
    this.keyAt_ = null; // when a turn key went down that no warp has shown yet
    this.heldTurns_ = new Set();
    this.enabled_ = view.available && readTurnAhead(storage);
    state.turnAhead = {
      available: view.available, enabled: this.enabled_, shown: false, warpsDrawn: 0, keyToWarpMs: null,
    };
    input.addEventListener('held', (e) => this.held_(e.detail));
    input.addEventListener('look', (e) => this.estimate_.look(e.detail.dyaw, e.detail.dpitch));
    input.addEventListener('looked', (e) => this.estimate_.sent(e.detail.seq));
    button.addEventListener('click', () => this.setEnabled(!this.enabled_));
    this.render_();
  }

  get enabled() { return this.enabled_; }

  start() {
    const tick = () => {
      this.update_(performance.now());
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }

  setEnabled(on) {
    if (!this.view_.available) return;
    this.enabled_ = on;
    rememberTurnAhead(on, this.storage_);
    this.state_.turnAhead.enabled = on;
    this.render_();
    this.update_(performance.now());
  }

  // A frame is on the view (header: docs/protocol.md "Frames"); a frame
  // without a camera (an older server) is never warped.
  frameDrawn(header) {
    this.frame_ = header.camera ? { camera: header.camera, width: header.width, height: header.height } : null;
    this.inTexture_ = false;
    if (this.frame_) this.estimate_.frame(this.frame_.camera, header.seq);
    // A frame that caught up takes the warp off at once; warping it waits for
    // the next display frame, so its ack does not wait for the copy.
    if (!this.frame_ || sameDirection(this.frame_.camera, this.estimate_)) this.update_(performance.now());
    if (!this.view_.shown) this.uploadWhenIdle_();
  }

  // The socket closed: the next connection's frames set the estimate anew.
  reset() {
    this.estimate_.reset();
    this.frame_ = null;
    this.update_(performance.now());
  }

  // Where a point of the view as shown (u, v in 0..1 from the top left) is
  // in the frame on the view, which has the frame's camera: the same point
  // unless the view is warped; null for a point the frame does not show.
  framePoint(u, v) {
    const f = this.frame_;
    if (!this.view_.shown || !f) return { u, v };
    const h = warpMatrix(f.camera, this.estimate_, f.camera.fov, f.width / f.height);
    const p = applyWarp(h, 2 * u - 1, 1 - 2 * v);
    if (!p) return null;
    return { u: (p.x + 1) / 2, v: (1 - p.y) / 2 };
  }

  upload_() {
    this.view_.upload(this.frame_);
    this.inTexture_ = true;
    this.lastUpload_ = performance.now();
  }

  uploadWhenIdle_() {
    if (this.idleUpload_ !== null || !this.enabled_ || !this.view_.available) return;
    const idle = window.requestIdleCallback || ((f) => setTimeout(f, 0));
    const wait = Math.max(0, this.lastUpload_ + IDLE_UPLOAD_MS - performance.now());
    this.idleUpload_ = setTimeout(() => idle(() => {
      this.idleUpload_ = null;
      if (this.frame_ && !this.inTexture_ && !this.view_.shown) this.upload_();
    }), wait);
  }

  held_({ held, at, seq }) {
    const turns = new Set(held.filter(isTurnKey));
    for (const code of turns) {
      if (!this.heldTurns_.has(code) && this.keyAt_ === null) this.keyAt_ = at;
    }
    this.heldTurns_ = turns;
    this.estimate_.held(held, at, seq);
  }

  // Draws the warp for `now`, or takes it off.
  update_(now) {
    const est = this.estimate_;
    est.advance(now);
    const f = this.frame_;
    if (!this.enabled_ || !f || !est.known || sameDirection(f.camera, est)) {
      this.drawn_ = null;
      this.view_.hide();
      this.state_.turnAhead.shown = false;
      if (!est.turning) this.keyAt_ = null;
      return;
    }
    // A turn starts from the copy there is; then new frames are copied.
    const due = this.view_.shown && now - this.lastUpload_ >= TURN_UPLOAD_MS;
    if (!this.inTexture_ && (due || !this.view_.picture)) this.upload_();
    const pic = this.view_.picture;
    if (!pic) return;
    const d = this.drawn_;
    if (d && d.yaw === est.yaw && d.pitch === est.pitch && d.picture === pic) return;
    const h = warpMatrix(pic.camera, est, pic.camera.fov, pic.width / pic.height);
    if (!this.view_.draw(h, rgbOf(this.background_()))) return;
    this.drawn_ = { yaw: est.yaw, pitch: est.pitch, picture: pic };
    const s = this.state_.turnAhead;
    s.shown = true;
    s.warpsDrawn += 1;
    if (this.keyAt_ !== null) {
      s.keyToWarpMs = performance.now() - this.keyAt_;
      this.keyAt_ = null;
    }
  }

  render_() {
    const b = this.button_;
    const on = this.enabled_;
    b.setAttribute('aria-pressed', String(on));
    b.disabled = !this.view_.available;
    b.textContent = on ? 'Turn ahead: on' : 'Turn ahead: off';
    b.title = this.view_.available
      ? 'Show the last picture turned at once while the next frame is on its way'
      : 'Turning ahead needs WebGL, which this browser does not give';
  }
}
