// Walking or flying, which the server keeps per participant (docs/protocol.md
// "Walking and flying"): F (Shift+F in constructor mode, where F frames the
// selection) and the button over the view switch it; the welcome and this
// page's own presence say which one the server has.

import { isFormField } from './input.js';
import { keyIs } from '../ui/keys.js';

// Events: change [{movement}] after it changed.
export class Movement extends EventTarget {
  // button: the switch over the view; send(message): Connection.send;
  // shifted(): whether the key is Shift+F now (constructor mode).
  constructor({ button, send, shifted = () => false }) {
    super();
    this.button_ = button;
    this.send_ = send;
    this.shifted_ = shifted;
    this.movement = 'walk';
    button.addEventListener('click', () => this.toggle());
    window.addEventListener('keydown', (e) => {
      if (!(this.shifted_() ? keyIs('fly-shifted', e) : keyIs('fly', e)) || e.repeat) return;
      if (isFormField(e.target)) return;
      e.preventDefault();
      this.toggle();
    });
    this.render_();
  }

  toggle() {
    const next = this.movement === 'walk' ? 'fly' : 'walk';
    this.send_({ type: 'mode', mode: next });
    this.set_(next);
  }

  // What the server says: a welcome's or our presence entry's mode.
  take(movement) {
    if (movement === 'walk' || movement === 'fly') this.set_(movement);
  }

  // The mode changed: the button names the key of the new one.
  refresh() { this.render_(); }

  set_(movement) {
    if (movement === this.movement) return;
    this.movement = movement;
    this.render_();
    this.dispatchEvent(new CustomEvent('change', { detail: { movement } }));
  }

  // The key's name, which the button says, follows the mode.
  get key() { return this.shifted_() ? 'Shift+F' : 'F'; }

  render_() {
    const flying = this.movement === 'fly';
    const key = this.key;
    this.button_.textContent = flying ? `Walk (${key})` : `Fly (${key})`;
    this.button_.title = flying ? `Walk: walls stop you, floors hold you (${key})`
      : `Fly through walls, to place things (${key})`;
    this.button_.setAttribute('aria-pressed', String(flying));
  }
}
