// The edit lock an edit made in the inspector takes (a value typed, a label
// dragged) on the selection, held until the keyboard leaves the inspector or
// the pointer lets go, so nobody else's edit fights it and all of it is one
// undo step. A field merely focused holds nothing (docs/editing.md "Edit
// locks").

const RENEW_MS = 2000; // the server lets a lock go after 5 s without a renewal

export class FieldLock {
  // root: the inspector's element; ids(): the objects to hold now;
  // allowed(): whether this page may edit; send(message): to the server.
  constructor({ root, ids, allowed, send }) {
    this.ids_ = ids;
    this.allowed_ = allowed;
    this.send_ = send;
    this.held_ = null; // the ids held, or null
    root.addEventListener('focusout', (e) => { if (!root.contains(e.relatedTarget)) this.release(); });
    window.addEventListener('pointerup', () => { if (!root.contains(document.activeElement)) this.release(); });
  }

  get held() { return this.held_; }

  take() {
    const ids = this.ids_();
    if (!this.allowed_() || !ids.length || this.held_?.join(' ') === ids.join(' ')) return;
    this.release();
    this.held_ = ids;
    const send = () => this.send_({ type: 'lock', ids });
    send();
    this.renew_ = setInterval(send, RENEW_MS);
  }

  release() {
    if (!this.held_) return;
    clearInterval(this.renew_);
    this.send_({ type: 'unlock', ids: this.held_ });
    this.held_ = null;
  }
}
