// Groups, hiding and freezing, for the page's lifetime (docs/protocol.md
// "Groups, hiding and freezing"). A group is the `group` name objects share:
// a click in the view on one selects them all, the handles then move them as
// one, and a copy (duplicate, paste) is a new group. Hiding is this page's
// view only: the set of hidden ids goes to the server with `hide`, and again
// after each welcome. Freezing is the level's `frozen` field: a click in the
// view and a box pass through a frozen object; the outliner still selects it.

import { keyIs } from '../ui/keys.js';
import { kindOf } from './scene.js';

const OBJECT_KINDS = new Set(['model', 'light', 'sprite']);
const isObject = (id) => OBJECT_KINDS.has(kindOf(id));

// The first of "Group 1", "Group 2", ... (or `base 2`, ...) not in `taken`.
export function freshGroupName(taken, base = 'Group') {
  const used = new Set(taken);
  if (base !== 'Group' && !used.has(base)) return base;
  for (let n = 1; ; n += 1) {
    const name = base === 'Group' ? `Group ${n}` : `${base} ${n + 1}`;
    if (!used.has(name)) return name;
  }
}

// Add ops given new groups: the copies of one group are a group of their
// own, named after it, so a copy never joins the group it was copied from.
export function regroup(ops, taken) {
  const names = new Map();
  const used = new Set(taken);
  return ops.map((op) => {
    if (!op.group) return op;
    if (!names.has(op.group)) {
      const name = freshGroupName(used, op.group.slice(0, 60));
      names.set(op.group, name);
      used.add(name);
    }
    return { ...op, group: names.get(op.group) };
  });
}

export class Groups {
  // scene: the page's SceneStore; edit(op, origin): sends an edit;
  // send(message, origin): sends a message with no answer; notices: the page's.
  constructor({ scene, edit, send, notices }) {
    this.scene_ = scene;
    this.edit_ = edit;
    this.send_ = send;
    this.notices_ = notices;
    this.hidden_ = new Set();
  }

  objects_() {
    const d = this.scene_.data;
    return [...d.models, ...d.lights, ...d.sprites];
  }

  // Every group name in the level.
  names() {
    return [...new Set(this.objects_().map((o) => o.group).filter(Boolean))];
  }

  // The ids of the objects in `group`, in the outliner's order.
  members(group) {
    return group ? this.objects_().filter((o) => o.group === group).map((o) => o.id) : [];
  }

  // `ids` with every other member of their groups after them.
  expand(ids) {
    const out = [...ids];
    for (const id of ids) {
      for (const m of this.members(this.scene_.find(id)?.group)) if (!out.includes(m)) out.push(m);
    }
    return out;
  }

  isHidden(id) { return this.hidden_.has(id); }
  isFrozen(id) { return Boolean(this.scene_.find(id)?.frozen); }
  get hidden() { return [...this.hidden_]; }

  // Whether a click or a box in the view may take the object.
  pickable(id) { return !this.isHidden(id) && !this.isFrozen(id); }

  // The selected objects in one new group (from two objects up).
  group(ids) {
    const objects = ids.filter(isObject);
    if (objects.length < 2) {
      this.notices_.show('Select two or more objects to group them.');
      return null;
    }
    return this.edit_({ op: 'group', ids: objects, group: freshGroupName(this.names()) }, 'group');
  }

  // The groups of the selected objects undone: every member of them leaves.
  ungroup(ids) {
    const objects = this.expand(ids.filter(isObject)).filter((id) => this.scene_.find(id)?.group);
    if (!objects.length) {
      this.notices_.show('Nothing selected is in a group.');
      return null;
    }
    return this.edit_({ op: 'group', ids: objects, group: '' }, 'group');
  }

  // Hides the objects of `ids`, or shows them when all are hidden already.
  toggleHidden(ids) {
    const objects = ids.filter(isObject);
    if (!objects.length) return;
    const show = objects.every((id) => this.hidden_.has(id));
    for (const id of objects) {
      if (show) this.hidden_.delete(id);
      else this.hidden_.add(id);
    }
    this.sendHidden();
    this.scene_.dispatchEvent(new CustomEvent('view', { detail: { ids: objects } }));
  }

  showAll() {
    const ids = this.hidden;
    this.hidden_.clear();
    this.sendHidden();
    this.scene_.dispatchEvent(new CustomEvent('view', { detail: { ids } }));
  }

  // The hidden set to the server (after a welcome too: a new connection
  // starts with nothing hidden).
  sendHidden() {
    this.send_({ type: 'hide', ids: this.hidden }, 'hide');
  }

  // The group, ungroup, hide, show-all and freeze keys on the selection
  // `ids`; whether `e` was one of them.
  onKey(e, ids) {
    const act = keyIs('group', e) ? () => this.group(ids)
      : keyIs('ungroup', e) ? () => this.ungroup(ids)
        : keyIs('hide', e) ? () => this.toggleHidden(ids)
          : keyIs('show-all', e) ? () => this.showAll()
            : keyIs('freeze', e) ? () => this.toggleFrozen(ids) : null;
    if (!act) return false;
    e.preventDefault();
    if (!e.repeat) act();
    return true;
  }

  // Freezes the objects of `ids`, or unfreezes them when all are frozen, as
  // one batch (one undo).
  toggleFrozen(ids) {
    const objects = ids.filter(isObject);
    if (!objects.length) return null;
    const frozen = !objects.every((id) => this.isFrozen(id));
    const ops = objects.map((id) => ({ op: `update_${kindOf(id)}`, id, frozen }));
    return this.edit_(ops.length === 1 ? ops[0] : { op: 'batch', ops }, 'freeze');
  }
}
