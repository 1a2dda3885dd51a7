// The outliner, for the page's lifetime: every object of the scene in
// groups (environment, lights, models, sprites), the selection highlighted,
// others' selections marked with their colour, objects others hold an edit
// lock on marked with a lock and the holder's name. A click selects;
// Shift- or Ctrl-click adds to the selection or takes out. An object shows
// its name when it has one (else its id); a double click on it, or F2 on
// the selection, renames it in place.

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

const GROUPS = [
  { kind: 'light', list: 'lights', title: 'Lights' },
  { kind: 'model', list: 'models', title: 'Models' },
  { kind: 'sprite', list: 'sprites', title: 'Sprites' },
];

export class Outliner {
  // root: the outliner's element; filter: a text input narrowing the list;
  // select(id, add): called when a row is clicked; add for Shift/Ctrl;
  // rename(id, name): gives an object a name ('' takes it off).
  constructor({ root, filter, scene, select, rename }) {
    this.root_ = root;
    this.rename_ = rename;
    this.filter_ = filter;
    this.scene_ = scene;
    this.select_ = select;
    this.selection_ = []; // the highlighted ids, the first scrolled to
    this.rows_ = new Map(); // id -> row element
    this.others_ = new Map(); // id -> [{name, color}]
    this.locks_ = new Map(); // id -> the name of the participant holding it

    scene.addEventListener('reset', () => this.render());
    scene.addEventListener('change', (e) => {
      const { kind, id, action } = e.detail;
      if (action === 'update' && this.rows_.has(id) && kind !== 'sun') this.updateRow_(kind, id);
      else this.render();
    });
    filter.addEventListener('input', () => this.render());
    root.addEventListener('click', (e) => {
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
    for (const g of GROUPS) {
      const all = data[g.list];
      const rows = all.filter((o) => matches(o.id, `${o.name || ''} ${describe(g.kind, o)}`))
        .map((o) => this.row_(o.id, o.name || o.id, detailOf(g.kind, o)));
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

  row_(id, name, detail) {
    const row = el('li', { class: 'row', role: 'option', dataset: { id } },
      el('span', { class: 'row-name', textContent: name }),
      el('span', { class: 'row-detail', textContent: detail }),
      el('span', { class: 'row-lock' }),
      el('span', { class: 'row-others' }));
    row.setAttribute('aria-selected', 'false');
    this.rows_.set(id, row);
    this.markOthers_(row, id);
    return row;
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
