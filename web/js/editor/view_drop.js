// An asset tile dragged from the asset browser onto the view, for the page's
// lifetime: while it moves over the picture the server is asked what the
// pixel under the pointer shows (a pick, at most one in flight and one every
// PICK_EVERY_MS), and a marker at the pointer says where the asset would
// stand; the drop adds it there, its base on the surface (one add, undone
// as one).

import { pointAhead } from '../input/picker.js';
import { ASSET_DRAG_TYPE } from './asset_browser.js';

export const PICK_EVERY_MS = 100;
const LEAVE_MS = 150;

const round3 = (v) => Math.round(v * 1000) / 1000 || 0;

// The words of the marker for a pick's answer.
export function landingText(picked) {
  if (!picked || !Array.isArray(picked.position)) return 'no surface here: placed 3 m ahead';
  const where = picked.position.map((v) => round3(v).toFixed(2)).join(', ');
  const on = picked.object?.id ?? picked.object?.kind;
  return on ? `on ${on} at ${where}` : `at ${where}`;
}

export class ViewDrop {
  // stage: the element over the view that takes the drag; picker: the
  // page's Picker; marker: the element shown at the pointer; camera(): the
  // camera as last known; allowed(): whether this page may edit;
  // place(kind, asset, position): adds the asset (a promise).
  constructor({ stage, picker, marker, camera, allowed, place }) {
    this.picker_ = picker;
    this.marker_ = marker;
    this.camera_ = camera;
    this.allowed_ = allowed;
    this.place_ = place;
    this.inFlight_ = false;
    this.lastPick_ = 0;
    this.pending_ = null; // the newest pointer position not yet asked about
    const ours = (e) => [...(e.dataTransfer?.types || [])].includes(ASSET_DRAG_TYPE);
    stage.addEventListener('dragover', (e) => {
      if (!ours(e) || !this.allowed_()) return;
      e.preventDefault();
      e.dataTransfer.dropEffect = 'copy';
      clearTimeout(this.leave_);
      this.follow_(e, stage);
    });
    // A leave between the view's own elements is followed at once by a
    // dragover: the marker goes only when none comes.
    stage.addEventListener('dragleave', (e) => {
      if (!ours(e)) return;
      clearTimeout(this.leave_);
      this.leave_ = setTimeout(() => this.hide_(), LEAVE_MS);
    });
    stage.addEventListener('drop', (e) => {
      if (!ours(e)) return;
      e.preventDefault();
      this.drop_(e);
    });
  }

  // The marker follows the pointer at once; the landing point follows at
  // the pick rate.
  follow_(e, stage) {
    const r = stage.getBoundingClientRect();
    const m = this.marker_;
    m.hidden = false;
    m.style.left = `${e.clientX - r.left}px`;
    m.style.top = `${e.clientY - r.top}px`;
    this.pending_ = this.picker_.pixelAt(e);
    this.pickSoon_();
  }

  pickSoon_() {
    if (this.inFlight_ || !this.pending_) return;
    const wait = this.lastPick_ + PICK_EVERY_MS - performance.now();
    if (wait > 0) {
      clearTimeout(this.timer_);
      this.timer_ = setTimeout(() => this.pickSoon_(), wait);
      return;
    }
    const pixel = this.pending_;
    this.pending_ = null;
    this.inFlight_ = true;
    this.lastPick_ = performance.now();
    this.picker_.pick(pixel, 'add.drop')
      .then((picked) => {
        if (this.marker_.hidden) return;
        this.marker_.dataset.landing = JSON.stringify(picked.position ?? null);
        this.marker_.dataset.pixel = `${pixel.x},${pixel.y}`;
        this.marker_.querySelector('.drop-landing').textContent = landingText(picked);
      })
      .catch(() => {})
      .finally(() => {
        this.inFlight_ = false;
        this.pickSoon_();
      });
  }

  hide_() {
    clearTimeout(this.timer_);
    clearTimeout(this.leave_);
    this.pending_ = null;
    this.marker_.hidden = true;
    delete this.marker_.dataset.landing;
    delete this.marker_.dataset.pixel;
    this.marker_.querySelector('.drop-landing').textContent = '';
  }

  async drop_(e) {
    this.hide_();
    if (!this.allowed_()) return;
    let item;
    try {
      item = JSON.parse(e.dataTransfer.getData(ASSET_DRAG_TYPE));
    } catch (err) {
      return;
    }
    if (!item?.asset) return;
    const pixel = this.picker_.pixelAt(e);
    let position = null;
    if (pixel) {
      try {
        const picked = await this.picker_.pick(pixel, 'add.drop');
        if (Array.isArray(picked.position)) position = picked.position.map(round3);
      } catch (err) {
        // No answer: placed ahead, as over background.
      }
    }
    const camera = this.camera_();
    await this.place_(item.kind === 'model' ? 'model' : 'sprite', item.asset,
      position ?? (camera ? pointAhead(camera) : [0, 0, 0]));
  }
}
