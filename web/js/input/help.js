// The help sheet and the first visit's three keys, for the page's
// lifetime. ? (or the hint line's "?" button) opens a sheet of every key and
// mouse action of the current mode and of text boxes, made from the key
// table (ui/keys.js) the handlers match with; Esc or ? closes it. The first
// visit shows the three keys that matter until one is used or the card is
// closed, remembered by the browser.

import { el } from '../ui/fields.js';
import { KEY_TABLE, entriesOf, keyIs } from '../ui/keys.js';
import { isFormField } from './input.js';

const SEEN_KEY = 'roomcast.keysSeen';
// The first visit's keys: move, build, and this sheet.
const FIRST_KEYS = ['move', 'mode', 'help'];
const TITLES = { walk: 'Walking', construct: 'Building', text: 'In a text box' };

function table(mode) {
  const rows = entriesOf(mode).map((b) => el('tr', { dataset: { key: b.id } },
    el('th', { scope: 'row' }, el('kbd', { textContent: b.keys })), el('td', { textContent: b.does })));
  return el('section', { class: 'help-mode' }, el('h3', { textContent: TITLES[mode] }),
    el('table', { class: 'help-keys' }, el('tbody', {}, ...rows)));
}

export class HelpSheet {
  // dialog: the sheet (a <dialog>); first: the first visit's card; mode():
  // 'walk' or 'construct'; storage: localStorage or null.
  constructor({ dialog, first, mode, storage }) {
    this.dialog_ = dialog;
    this.first_ = first;
    this.mode_ = mode;
    this.storage_ = storage;
    window.addEventListener('keydown', (e) => {
      if (isFormField(e.target) || !keyIs('help', e)) return;
      e.preventDefault();
      this.toggle();
    });
    dialog.addEventListener('click', (e) => { if (e.target.closest('[data-action="close"]')) this.close(); });
    // Esc closes a modal dialog by itself; the keyboard goes back to the view.
    dialog.addEventListener('close', () => document.getElementById('view')?.focus({ preventScroll: true }));
    first.addEventListener('click', (e) => { if (e.target.closest('[data-action="close"]')) this.seen_(); });
    window.addEventListener('keydown', (e) => { if (!first.hidden && FIRST_KEYS.some((id) => keyIs(id, e))) this.seen_(); });
    this.showFirst_();
  }

  get open() { return this.dialog_.open; }

  toggle() {
    if (this.dialog_.open) this.close();
    else this.show();
  }

  show() {
    const body = this.dialog_.querySelector('.help-body');
    body.replaceChildren(table(this.mode_()), table('text'));
    this.dialog_.showModal();
    // The sheet itself takes the keyboard, so that ? closes it again.
    this.dialog_.focus({ preventScroll: true });
  }

  close() {
    this.dialog_.close();
  }

  showFirst_() {
    let seen = false;
    try { seen = this.storage_?.getItem(SEEN_KEY) === '1'; } catch (e) { /* storage refused */ }
    if (seen) return;
    const items = FIRST_KEYS.map((id) => KEY_TABLE.find((b) => b.id === id))
      .map((b) => el('li', {}, el('kbd', { textContent: b.keys }), ` ${b.does}`));
    this.first_.querySelector('ul').replaceChildren(...items);
    this.first_.hidden = false;
  }

  seen_() {
    this.first_.hidden = true;
    try { this.storage_?.setItem(SEEN_KEY, '1'); } catch (e) { /* storage refused */ }
  }
}
