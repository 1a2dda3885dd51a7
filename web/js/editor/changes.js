// Who last changed each object, for the page's lifetime: welcome.changes
// (docs/sessions.md), then every applied op, so the inspector can say
// "moved by Ann, 5 s ago".

import { opInfo } from './ops.js';

const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

// What an applied op did to the object it names, in the server's words:
// added, moved, rotated, scaled, changed or removed. An update carries the
// object's full new values, so what changed is read against `before`, the
// object as it was (null if the page did not have it).
export function verbOf(op, before) {
  const info = opInfo(op?.op);
  if (info?.action === 'add') return 'added';
  if (info?.action === 'remove') return 'removed';
  if (info?.target === 'sun') return op.remove ? 'removed' : before ? 'changed' : 'added';
  if (info?.action !== 'update') return 'changed';
  const differs = (key) => key in op && (before ? !same(op[key], before[key]) : true);
  if (differs('position') || differs('target')) return 'moved';
  if (differs('rotation')) return 'rotated';
  if (differs('scale')) return 'scaled';
  return 'changed';
}

// The id an op changes ("m3", "sun", "ambient", "level"), or null.
export function changedId(op) {
  const target = opInfo(op?.op)?.target;
  if (target === 'sun' || target === 'ambient' || target === 'level') return target;
  return target && typeof op.id === 'string' ? op.id : null;
}

// How long ago, as a person says it: "just now", "5 s ago", "3 min ago".
export function agoText(ms) {
  const s = Math.floor(Math.max(0, ms) / 1000);
  if (s < 1) return 'just now';
  if (s < 60) return `${s} s ago`;
  const min = Math.floor(s / 60);
  if (min < 60) return `${min} min ago`;
  const h = Math.floor(min / 60);
  if (h < 24) return `${h} h ago`;
  return `${Math.floor(h / 24)} d ago`;
}

// Events: change [{id}] when the entry of id changed; reset [] when all did.
export class ChangeLog extends EventTarget {
  // nameOf(clientId): a participant's name from presence, or null;
  // selfId(): this connection's id; now(): milliseconds, a monotonic clock.
  constructor({ nameOf, selfId, now = () => performance.now() }) {
    super();
    this.nameOf_ = nameOf;
    this.selfId_ = selfId;
    this.now_ = now;
    this.entries_ = new Map(); // id -> {by, name, verb, at}
  }

  // welcome.changes: {id: {by, name, verb, ago_ms}}.
  reset(changes) {
    this.entries_.clear();
    const now = this.now_();
    for (const [id, c] of Object.entries(changes || {})) {
      if (!c || typeof c.verb !== 'string') continue;
      const ago = Number.isFinite(c.ago_ms) ? Math.max(0, c.ago_ms) : 0;
      this.entries_.set(id, { by: c.by ?? null, name: c.name ?? null, verb: c.verb, at: now - ago });
    }
    this.dispatchEvent(new CustomEvent('reset'));
  }

  // One applied message; before: the object it names as the page had it.
  applied(message, before) {
    const op = message.op || {};
    if (op.op === 'load_level') {
      // A new level: nothing in it has been changed by anyone yet.
      this.reset({});
      return;
    }
    const id = changedId(op);
    if (!id) return;
    const by = message.by ?? null;
    this.entries_.set(id, { by, name: by ? this.nameOf_(by) : null, verb: verbOf(op, before), at: this.now_() });
    this.dispatchEvent(new CustomEvent('change', { detail: { id } }));
  }

  get(id) { return this.entries_.get(id) || null; }

  // "moved by Ann, 5 s ago", "added by you, just now", or '' when the page
  // knows of no change to id.
  describe(id) {
    const e = this.entries_.get(id);
    if (!e) return '';
    const self = e.by && e.by === this.selfId_();
    const who = self ? 'you' : (e.by && this.nameOf_(e.by)) || e.name || e.by || 'someone';
    return `${e.verb} by ${who}, ${agoText(this.now_() - e.at)}`;
  }
}
