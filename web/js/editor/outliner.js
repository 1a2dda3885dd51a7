// The outliner, for the page's lifetime: every object of the scene in
// groups (environment, lights, models, sprites), the selection highlighted,
// others' selections marked with their colour, objects others hold an edit
// lock on marked with a lock and the holder's name. A click selects;
// Shift- or Ctrl-click adds to the selection or takes out. An object shows
// its name when it has one (else its id); a double click on it, or F2 on
// the selection, renames it in place. Objects in a group are listed in the
// group's folder (its head selects every member); each object's row has a
// hide toggle (this view only) and a freeze toggle (a click in the view
// passes through it), both buttons, so Tab and Enter reach them.

import { el } from '../ui/fields.js';
import { keyIs } from '../ui/keys.js';

const basename = (path) => String(path || '').split('/').pop().replace(/\.[^.]+$/, '');

function describe(kind, o) {
  switch (kind) {
    case 'model': return basename(o.asset);
    case 'sprite': return basename(o.texture) + (o.target ? ' (walks)' : '');
    case 'light': return `power ${o.power}`;
    default: return '';
  }
}

const OBJECT_KINDS = new Set(['model', 'light', 'sprite']);

const GROUPS = [
  { kind: 'light', list: 'lights', title: 'Lights' },
  { kind: 'model', list: 'models', title: 'Models' },
  { kind: 'sprite', list: 'sprites', title: 'Sprites' },
];

export class Outliner {
  // root: the outliner's element; filter: a text input narrowing the list;
  // select(id, add): called when a row is clicked; add for Shift/Ctrl;
  // rename(id, name): gives an object a name ('' takes it off);
  // groups: the page's Groups (groups.js); selectGroup(name): selects its members.
  constructor({ root, filter, scene, select, rename, groups, selectGroup }) {
    this.root_ = root;
    this.groups_ = groups;
    this.selectGroup_ = selectGroup;
    this.rename_ = rename;
    this.filter_ = filter;
    this.scene_ = scene;
    this.select_ = select;
    this.selection_ = []; // the highlighted ids, the first scrolled to
    this.rows_ = new Map(); // id -> row element
    this.others_ = new Map(); // id -> [{name, color}]
    this.locks_ = new Map(); // id -> the name of the participant holding it

    scene.addEventListener('reset', () => this.render());
    scene.addEventListener('view', (e) => {
      for (const id of e.detail.ids) this.markToggles_(id);
    });
    scene.addEventListener('change', (e) => {
      const { kind, id, action } = e.detail;
      // An object that changed group moves to another folder: all again.
      const moved = (this.rows_.get(id)?.dataset.folder ?? '') !== (this.scene_.find(id)?.group || '');
      if (action === 'update' && this.rows_.has(id) && kind !== 'sun' && !(OBJECT_KINDS.has(kind) && moved)) {
        this.updateRow_(kind, id);
      } else this.render();
    });
    filter.addEventListener('input', () => this.render());
    root.addEventListener('click', (e) => {
      const toggle = e.target.closest('button[data-toggle]');
      const folder = e.target.closest('button[data-group]');
      if (toggle) {
        const id = toggle.closest('[data-id]').dataset.id;
        if (toggle.dataset.toggle === 'hide') this.groups_.toggleHidden([id]);
        else this.groups_.toggleFrozen([id]);
        return;
      }
      if (folder) {
        this.selectGroup_(folder.dataset.group);
        return;
      }
      const row = e.target.closest('[data-id]');
      if (row) this.select_(row.dataset.id, e.shiftKey || e.ctrlKey || e.metaKey);
    });
    root.addEventListener('dblclick', (e) => {
      const row = e.target.closest('[data-id]');
      if (row) this.startRename(row.dataset.id);
    });
  }

  // A text box in place of the row's name: Enter or leaving it renames,
  // Escape leaves the name as it was.
  startRename(id) {
    const row = this.rows_.get(id);
    const object = this.scene_.find(id);
    if (!row || !object || !['m', 'l', 's'].includes(id[0])) return;
    const label = row.querySelector('.row-name');
    const box = el('input', { type: 'text', class: 'row-rename', value: object.name || '', maxLength: 64,
      placeholder: id, 'aria-label': `name of ${id}` });
    let done = false;
    const finish = (keep) => {
      if (done) return;
      done = true;
      const name = box.value.trim();
      box.replaceWith(label);
      if (keep && name !== (object.name || '')) this.rename_(id, name);
    };
    box.addEventListener('keydown', (e) => {
      e.stopPropagation();
      if (keyIs('text-done', e)) finish(true);
      if (keyIs('text-revert', e)) finish(false);
    });
    box.addEventListener('blur', () => finish(true));
    label.replaceWith(box);
    box.focus();
    box.select();
  }

  // Highlights the rows of ids (an id or an array), the first scrolled into
  // view when the selection moved (not when the list was only drawn again).
  setSelection(ids, { scroll = true } = {}) {
    for (const id of this.selection_) {
      this.rows_.get(id)?.classList.remove('selected');
      this.rows_.get(id)?.setAttribute('aria-selected', 'false');
    }
    this.selection_ = Array.isArray(ids) ? [...ids] : ids ? [ids] : [];
    this.selection_.forEach((id, i) => {
      const row = this.rows_.get(id);
      if (!row) return;
      row.classList.add('selected');
      row.setAttribute('aria-selected', 'true');
      if (scroll && i === 0) row.scrollIntoView({ block: 'nearest' });
    });
  }

  // participants: presence entries; marks what others have selected and
  // the edit locks they hold.
  setOthers(participants, selfId) {
    this.others_.clear();
    this.locks_.clear();
    for (const p of participants) {
      if (!p || p.id === selfId) continue;
      for (const id of p.selections ?? (p.selection ? [p.selection] : [])) {
        if (!this.others_.has(id)) this.others_.set(id, []);
        this.others_.get(id).push({ name: p.name, color: p.color });
      }
      for (const id of p.locks ?? []) this.locks_.set(id, p.name);
    }
    for (const [id, row] of this.rows_) this.markOthers_(row, id);
  }

  render() {
    const data = this.scene_.data;
    const words = this.filter_.value.trim().toLowerCase();
    const matches = (id, text) => !words || `${id} ${text}`.toLowerCase().includes(words);
    const detailOf = (kind, o) => (o.name ? `${o.id} · ${describe(kind, o)}` : describe(kind, o));
    this.rows_.clear();
    const frag = document.createDocumentFragment();

    const env = [];
    if (matches('level', `level ${data.name}`)) env.push(this.row_('level', 'Level', data.name || 'untitled'));
    if (matches('sun', 'sun')) env.push(this.row_('sun', 'Sun', data.sun ? `power ${data.sun.power}` : 'none'));
    if (matches('ambient', 'ambient')) env.push(this.row_('ambient', 'Ambient', String(data.ambient)));
    frag.append(this.group_('Environment', env, 3));
    const shown = (kind, o) => matches(o.id, `${o.name || ''} ${o.group || ''} ${describe(kind, o)}`);
    const objectRow = (kind, o) => this.row_(o.id, o.name || o.id, detailOf(kind, o), true);
    for (const name of this.groups_.names()) {
      const members = GROUPS.flatMap((g) => data[g.list].filter((o) => o.group === name).map((o) => [g.kind, o]));
      const rows = members.filter(([kind, o]) => shown(kind, o)).map(([kind, o]) => objectRow(kind, o));
      if (rows.length) frag.append(this.folder_(name, rows, members.length));
    }
    for (const g of GROUPS) {
      const all = data[g.list].filter((o) => !o.group);
      const rows = all.filter((o) => shown(g.kind, o)).map((o) => objectRow(g.kind, o));
      frag.append(this.group_(g.title, rows, all.length));
    }
    const scrollTop = this.root_.scrollTop;
    this.root_.replaceChildren(frag);
    this.root_.scrollTop = scrollTop;
    this.setSelection(this.selection_, { scroll: false });
  }

  group_(title, rows, total) {
    const head = el('li', { class: 'group', textContent: `${title} (${total})` });
    return el('ul', { class: 'outliner-group', role: 'group' }, head, ...rows);
  }

  // A group's folder: its head, a button that selects every member, then
  // the members' rows.
  folder_(name, rows, total) {
    const head = el('li', { class: 'group folder' },
      el('button', { type: 'button', class: 'folder-select', dataset: { group: name },
        textContent: `\u{1F4C1} ${name} (${total})`, title: `select the ${total} objects of ${name}` }));
    return el('ul', { class: 'outliner-group outliner-folder', role: 'group' }, head, ...rows);
  }

  row_(id, name, detail, object = false) {
    const row = el('li', { class: 'row', role: 'option', dataset: { id } },
      el('span', { class: 'row-name', textContent: name }),
      el('span', { class: 'row-detail', textContent: detail }),
      el('span', { class: 'row-lock' }),
      el('span', { class: 'row-others' }));
    if (object) {
      row.dataset.folder = this.scene_.find(id)?.group || '';
      row.append(
        el('button', { type: 'button', class: 'row-toggle row-hide', dataset: { toggle: 'hide' } }),
        el('button', { type: 'button', class: 'row-toggle row-freeze', dataset: { toggle: 'freeze' } }));
    }
    row.setAttribute('aria-selected', 'false');
    this.rows_.set(id, row);
    this.markOthers_(row, id);
    this.markToggles_(id);
    return row;
  }

  // The hide and freeze buttons of id's row as they now are.
  markToggles_(id) {
    const row = this.rows_.get(id);
    const hide = row?.querySelector('.row-hide');
    const freeze = row?.querySelector('.row-freeze');
    if (!hide || !freeze) return;
    const hidden = this.groups_.isHidden(id);
    const frozen = this.groups_.isFrozen(id);
    hide.textContent = hidden ? '\u{1F648}' : '\u{1F441}';
    hide.setAttribute('aria-pressed', String(hidden));
    hide.setAttribute('aria-label', `${hidden ? 'show' : 'hide'} ${id} in this view`);
    hide.title = hidden ? 'hidden in this view: show it' : 'hide in this view (others still see it)';
    freeze.textContent = frozen ? '\u2744' : '\u25CB';
    freeze.setAttribute('aria-pressed', String(frozen));
    freeze.setAttribute('aria-label', `${frozen ? 'unfreeze' : 'freeze'} ${id}`);
    freeze.title = frozen ? 'frozen: clicks in the view pass through it; unfreeze' : 'freeze: clicks in the view pass through it';
    row.classList.toggle('hidden-object', hidden);
    row.classList.toggle('frozen-object', frozen);
  }

  updateRow_(kind, id) {
    const row = this.rows_.get(id);
    const data = this.scene_.data;
    if (kind === 'ambient' || kind === 'level') {
      row.querySelector('.row-detail').textContent = kind === 'ambient' ? String(data.ambient) : data.name || 'untitled';
      return;
    }
    const o = this.scene_.find(id);
    row.querySelector('.row-detail').textContent = o.name ? `${o.id} · ${describe(kind, o)}` : describe(kind, o);
    const label = row.querySelector('.row-name');
    if (label) label.textContent = o.name || o.id;
    this.markToggles_(id);
  }

  markOthers_(row, id) {
    const dots = (this.others_.get(id) || []).map((o) => {
      const dot = el('span', { class: 'dot', title: `selected by ${o.name}` });
      dot.style.background = o.color;
      return dot;
    });
    row.querySelector('.row-others').replaceChildren(...dots);
    const holder = this.locks_.get(id);
    const lock = row.querySelector('.row-lock');
    lock.textContent = holder ? `\u{1F512} ${holder}` : '';
    lock.title = holder ? `being edited by ${holder}` : '';
  }
}
