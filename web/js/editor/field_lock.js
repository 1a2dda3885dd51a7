// The edit lock an edit made in the inspector takes (a value typed, a label
// dragged) on the selection, held until the keyboard leaves the inspector or
// the pointer lets go, so nobody else's edit fights it and all of it is one
// undo step. A field merely focused holds nothing (docs/editing.md "Edit
// locks").

import { holdLock } from './held_lock.js';

export class FieldLock {
  // root: the inspector's element; ids(): the objects to hold now;
  // allowed(): whether this page may edit; send(message): to the server.
  constructor({ root, ids, allowed, send }) {
    this.ids_ = ids;
    this.allowed_ = allowed;
    this.send_ = send;
    this.held_ = null; // the lock held (holdLock), or null
    root.addEventListener('focusout', (e) => { if (!root.contains(e.relatedTarget)) this.release(); });
    window.addEventListener('pointerup', () => { if (!root.contains(document.activeElement)) this.release(); });
  }

  get held() { return this.held_?.ids ?? null; }

  take() {
    const ids = this.ids_();
    if (!this.allowed_() || !ids.length || this.held?.join(' ') === ids.join(' ')) return;
    this.release();
    this.held_ = holdLock(this.send_, ids);
  }

  release() {
    if (!this.held_) return;
    this.held_.release();
    this.held_ = null;
  }
}
