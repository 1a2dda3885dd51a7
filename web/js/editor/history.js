// The panel's "History" section, for the page's lifetime: the session's ops
// newest first, a page at a time (docs/protocol.md "History"), each with who
// made it, when and what it was, and "Restore to here" on those the server
// can still restore to. A restore is one new op (a batch) that one undo
// takes away again, so nothing is lost. The list is read again when the
// section opens, on Refresh, and after each op while it is open.

import { el } from '../ui/fields.js';

export const HISTORY_PAGE = 20;

// "12:03:45" today, else the date and time; '' when not known.
export function whenText(at, now = new Date()) {
  if (!Number.isFinite(at)) return '';
  const d = new Date(at);
  const time = d.toLocaleTimeString([], { hour: '2-digit', minute: '2-digit', second: '2-digit' });
  return d.toDateString() === now.toDateString() ? time : `${d.toLocaleDateString()} ${time}`;
}

export class History {
  // elements: {section (the <details>), list, more, refresh, status};
  // request(message, origin) sends a request and resolves with its answer;
  // edit(op, origin) sends an edit; editor(): whether this page may restore.
  constructor({ elements, request, edit, editor }) {
    this.e_ = elements;
    this.request_ = request;
    this.edit_ = edit;
    this.editor_ = editor;
    this.entries = []; // as the server sent them, newest first
    this.restorableFrom = 0;
    this.more = false;
    this.loading_ = false;
    elements.section.addEventListener('toggle', () => { if (elements.section.open) this.refresh(); });
    elements.refresh.addEventListener('click', () => this.refresh());
    elements.more.addEventListener('click', () => this.loadMore());
  }

  get open() { return this.e_.section.open && !this.e_.section.closest('[hidden]'); }

  // An op was applied: the newest page is read again while the section shows.
  applied() {
    if (this.open) this.refresh();
  }

  refresh() { return this.load_(null); }

  loadMore() {
    const last = this.entries[this.entries.length - 1];
    if (last) return this.load_(last.op_seq);
    return Promise.resolve();
  }

  async load_(before) {
    if (this.loading_) { this.again_ = true; return; }
    this.loading_ = true;
    const message = { type: 'history', limit: HISTORY_PAGE };
    if (before !== null) message.before = before;
    try {
      const page = await this.request_(message, 'history');
      this.restorableFrom = page.restorable_from ?? 0;
      this.more = Boolean(page.more);
      const entries = Array.isArray(page.entries) ? page.entries : [];
      this.entries = before === null ? entries : [...this.entries, ...entries];
      this.e_.status.textContent = '';
    } catch (err) {
      this.e_.status.textContent = `history: ${err.message}`;
    } finally {
      this.loading_ = false;
    }
    this.render_();
    if (this.again_) { this.again_ = false; this.refresh(); }
  }

  restore(opSeq) {
    return this.edit_({ op: 'restore', to: opSeq }, 'history.restore');
  }

  render_() {
    const { list, more } = this.e_;
    list.replaceChildren();
    for (const e of this.entries) list.append(this.row_(e));
    if (!this.entries.length) list.append(el('li', { className: 'note' }, 'No ops yet.'));
    const oldest = this.entries[this.entries.length - 1];
    if (oldest && !oldest.restorable) {
      list.append(el('li', { className: 'note' },
        `Ops before op ${this.restorableFrom} cannot be restored to: the journal was compacted into a snapshot there (or a level was loaded, or the server restarted).`));
    }
    more.hidden = !this.more;
  }

  row_(e) {
    const who = e.name || e.by || 'someone';
    const li = el('li', { className: 'history-entry' });
    li.dataset.opSeq = String(e.op_seq);
    li.append(
      el('span', { className: 'history-seq' }, `#${e.op_seq}`),
      el('span', { className: 'history-what', title: e.what }, e.what),
      el('span', { className: 'history-who' }, `${who}${e.at ? ` · ${whenText(e.at)}` : ''}`),
    );
    if (this.editor_() && e.restorable) {
      const button = el('button', { type: 'button', className: 'history-restore',
        title: `Bring the level back to how it was right after op ${e.op_seq}, as one new op (one undo takes it away)` },
      'Restore to here');
      button.setAttribute('aria-label', `Restore to op ${e.op_seq}: ${e.what}`);
      button.addEventListener('click', () => this.restore(e.op_seq));
      li.append(button);
    } else if (!e.restorable) {
      li.classList.add('compacted');
      li.title = `Before op ${this.restorableFrom}: cannot be restored to`;
    }
    return li;
  }
}
