// The People panel, for the page's lifetime: everyone in the session from
// presence, with their role and colour, this page marked; "Go to" puts our
// camera on someone's, "Follow" keeps it there as they move, until we move
// or look ourselves.

import { el } from '../ui/fields.js';

export function copyCamera(c) {
  if (!c || !Array.isArray(c.position) || c.position.length !== 3) return null;
  return { position: c.position.map(Number), yaw: Number(c.yaw) || 0, pitch: Number(c.pitch) || 0 };
}

const sameCamera = (a, b) => Boolean(a && b) && a.yaw === b.yaw && a.pitch === b.pitch &&
  a.position.every((v, i) => v === b.position[i]);

// Whom this page follows and the camera it last asked for, so a presence
// update that shows no move of theirs sends nothing.
export class Follower {
  constructor() {
    this.id = null;
    this.sent_ = null;
  }

  start(id) {
    this.id = id;
    this.sent_ = null;
  }

  stop() {
    this.id = null;
    this.sent_ = null;
  }

  // From one presence list: {camera} to send, {gone: true} when the one we
  // follow has left, or null for nothing to do.
  next(participants) {
    if (!this.id) return null;
    const p = participants.find((x) => x && x.id === this.id);
    if (!p) return { gone: true };
    const camera = copyCamera(p.camera);
    if (!camera || sameCamera(camera, this.sent_)) return null;
    this.sent_ = camera;
    return { camera };
  }
}

// Events (CustomEvent):
//   goto     [{id}] "Go to" was pressed for id
//   follow   [{id}] "Follow" was pressed for id (null: stop following)
//   rename   []     our own "Rename" was pressed
//   remove   [{id}] an editor's "Remove" was pressed for id
export class PeoplePanel extends EventTarget {
  // elements: {toggle (the button over the view), card, list}.
  constructor({ toggle, card, list }) {
    super();
    this.toggle_ = toggle;
    this.card_ = card;
    this.list_ = list;
    this.rows_ = new Map(); // id -> {row, swatch, name, role, follow}
    this.selfId_ = null;
    this.following_ = null;
    this.participants_ = [];
    this.editor_ = false; // editors see a Remove button on the others' rows

    toggle.addEventListener('click', () => this.setOpen(card.hidden));
    card.querySelector('[data-action="close"]')?.addEventListener('click', () => this.setOpen(false));
    list.addEventListener('click', (e) => {
      const button = e.target.closest('button[data-action]');
      const row = e.target.closest('[data-id]');
      if (!button || !row) return;
      const { id } = row.dataset;
      const action = button.dataset.action;
      if (action === 'rename') this.dispatchEvent(new CustomEvent('rename'));
      else if (action === 'remove') this.dispatchEvent(new CustomEvent('remove', { detail: { id } }));
      else if (action === 'goto') this.dispatchEvent(new CustomEvent('goto', { detail: { id } }));
      else if (action === 'follow') {
        this.dispatchEvent(new CustomEvent('follow', { detail: { id: this.following_ === id ? null : id } }));
      }
    });
    this.renderToggle_();
  }

  get open() { return !this.card_.hidden; }

  // Whether this page is an editor's, who may remove others.
  setEditor(editor) {
    this.editor_ = editor;
    for (const r of this.rows_.values()) if (r.remove) r.remove.hidden = !editor;
  }

  setOpen(open) {
    this.card_.hidden = !open;
    this.toggle_.setAttribute('aria-expanded', String(open));
  }

  // participants: presence entries; selfId: ours.
  update(participants, selfId) {
    this.participants_ = participants.filter((p) => p && typeof p.id === 'string');
    this.selfId_ = selfId;
    // Ourselves first, then the others in the server's order. Rows are kept
    // and changed in place: presence comes ten times a second, and a row
    // built again under the mouse would swallow the click.
    const ordered = [...this.participants_].sort((a, b) => (b.id === selfId) - (a.id === selfId));
    const seen = new Set();
    let previous = null;
    for (const p of ordered) {
      seen.add(p.id);
      const r = this.row_(p);
      this.fill_(r, p);
      const want = previous ? previous.nextSibling : this.list_.firstChild;
      if (r.row !== want) this.list_.insertBefore(r.row, want);
      previous = r.row;
    }
    for (const [id, r] of this.rows_) {
      if (seen.has(id)) continue;
      r.row.remove();
      this.rows_.delete(id);
    }
    this.renderToggle_();
  }

  // id: whom we follow now, or null.
  setFollowing(id) {
    this.following_ = id;
    for (const [rid, r] of this.rows_) {
      if (!r.follow) continue;
      const on = rid === id;
      r.row.classList.toggle('following', on);
      r.follow.setAttribute('aria-pressed', String(on));
      r.follow.textContent = on ? 'Stop' : 'Follow';
      r.follow.title = on ? 'Stop following' : 'Keep your view on theirs as they move (move or look to stop)';
    }
  }

  nameOf(id) {
    return this.participants_.find((p) => p.id === id)?.name ?? null;
  }

  find(id) {
    return this.participants_.find((p) => p.id === id) || null;
  }

  row_(p) {
    let r = this.rows_.get(p.id);
    if (r) return r;
    const self = p.id === this.selfId_;
    r = {
      swatch: el('span', { class: 'swatch' }),
      name: el('span', { class: 'person-name' }),
      role: el('span', { class: 'person-role' }),
      follow: null,
      remove: null,
    };
    const actions = el('span', { class: 'person-actions' });
    if (self) {
      actions.append(el('span', { class: 'you', textContent: 'you' }),
        el('button', { type: 'button', textContent: 'Rename', title: 'Change the name others see',
          dataset: { action: 'rename' } }));
    } else {
      r.follow = el('button', { type: 'button', dataset: { action: 'follow' } });
      r.remove = el('button', { type: 'button', textContent: 'Remove', hidden: !this.editor_,
        title: 'End their connection (their link still works unless you make a new one)',
        dataset: { action: 'remove' } });
      actions.append(
        el('button', { type: 'button', textContent: 'Go to', title: 'Put your view where theirs is',
          dataset: { action: 'goto' } }),
        r.follow, r.remove);
    }
    r.row = el('li', { class: self ? 'person self' : 'person', dataset: { id: p.id } },
      r.swatch, r.name, r.role, actions);
    this.rows_.set(p.id, r);
    this.setFollowing(this.following_);
    return r;
  }

  fill_(r, p) {
    const name = String(p.name || p.id);
    if (r.name.textContent !== name) {
      r.name.textContent = name;
      r.name.title = `${name} (${p.id})`;
    }
    const role = p.role === 'editor' ? 'editor' : 'viewer';
    if (r.role.textContent !== role) r.role.textContent = role;
    if (r.swatch.dataset.color !== p.color) {
      r.swatch.dataset.color = p.color || '';
      r.swatch.style.background = p.color || 'transparent';
    }
  }

  // The button over the view: how many are here, and their colours.
  renderToggle_() {
    const n = this.participants_.length;
    const dots = this.participants_.slice(0, 6).map((p) => {
      const d = el('span', { class: 'dot' });
      d.style.background = p.color || 'transparent';
      return d;
    });
    this.toggle_.replaceChildren(el('span', { textContent: `People ${n || ''}`.trim() }),
      el('span', { class: 'dots' }, ...dots));
    this.toggle_.title = n === 1 ? 'Only you are here' : `${n} people are here: see who, go to them, follow them`;
  }
}
