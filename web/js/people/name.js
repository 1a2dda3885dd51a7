// The name others see this page as, for the page's lifetime: read from the
// link (?name=) or remembered by the browser, asked for once when neither
// says, and changed later from the People panel.

import { keyIs } from '../ui/keys.js';

// The server takes up to 64 bytes; a name this short fits in any script.
export const NAME_MAX = 32;
const STORAGE_KEY = 'roomcast.name';

// A name as typed, made fit to send: trimmed, inner runs of spaces made one,
// at most NAME_MAX characters ('' when nothing is left).
export function cleanName(text) {
  return [...String(text ?? '').trim().replace(/\s+/g, ' ')].slice(0, NAME_MAX).join('').trim();
}

// The browser's localStorage, or null where it is disabled (the name is
// then not remembered).
export function browserStorage() {
  try {
    return window.localStorage;
  } catch (e) {
    return null;
  }
}

// {name, known}: the link's name (remembered from now on), else the
// remembered one, else '' with known false: the page asks, and until then
// the server names it ("Guest 3").
// storage: localStorage, or null where the browser refuses it.
export function readName(params, storage) {
  const fromLink = cleanName(params.get('name'));
  try {
    if (fromLink) {
      storage?.setItem(STORAGE_KEY, fromLink);
      return { name: fromLink, known: true };
    }
    const remembered = cleanName(storage?.getItem(STORAGE_KEY));
    if (remembered) return { name: remembered, known: true };
  } catch (e) {
    // Storage can be disabled; the link's name or "guest" will do.
    if (fromLink) return { name: fromLink, known: true };
  }
  return { name: '', known: false };
}

export function rememberName(name, storage) {
  try {
    storage?.setItem(STORAGE_KEY, name);
  } catch (e) {
    // Not remembered: the page asks again next time.
  }
}

// Events: submit [{name}] when the user gave a name (a new one or the same).
export class NamePrompt extends EventTarget {
  // form: the prompt's <form> (an input and OK / Later buttons).
  constructor(form) {
    super();
    this.form_ = form;
    this.input_ = form.querySelector('input');
    this.input_.maxLength = NAME_MAX;
    form.addEventListener('submit', (e) => {
      e.preventDefault();
      const name = cleanName(this.input_.value);
      if (!name) {
        this.input_.focus();
        return;
      }
      this.hide();
      this.dispatchEvent(new CustomEvent('submit', { detail: { name } }));
    });
    form.querySelector('[data-action="later"]').addEventListener('click', () => this.hide());
    form.addEventListener('keydown', (e) => {
      if (keyIs('text-revert', e)) this.hide();
    });
  }

  get shown() { return !this.form_.hidden; }

  // Shows the prompt with `current` filled in ('' for none yet; then
  // `placeholder`, the name the server gave, shows greyed). focus: take the
  // keyboard (when the user asked to rename); on the first visit it does
  // not, so WASD walks at once and the prompt waits for a click.
  show(current, { focus = false, placeholder = 'your name' } = {}) {
    this.input_.value = current || '';
    this.input_.placeholder = placeholder;
    this.form_.hidden = false;
    if (focus) {
      this.input_.focus();
      this.input_.select();
    }
  }

  hide() {
    const hadFocus = this.form_.contains(document.activeElement);
    this.form_.hidden = true;
    if (hadFocus) document.getElementById('view')?.focus({ preventScroll: true });
  }
}
