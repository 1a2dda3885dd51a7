// Walking or flying, which the server keeps per participant (docs/protocol.md
// "Walking and flying"): F and the button over the view switch it; the
// welcome and this page's own presence say which one the server has.

import { isFormField } from './input.js';

// Events: change [{movement}] after it changed.
export class Movement extends EventTarget {
  // button: the switch over the view; send(message): Connection.send.
  constructor({ button, send }) {
    super();
    this.button_ = button;
    this.send_ = send;
    this.movement = 'walk';
    button.addEventListener('click', () => this.toggle());
    window.addEventListener('keydown', (e) => {
      if (e.code !== 'KeyF' || e.repeat || e.ctrlKey || e.altKey || e.metaKey) return;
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

  set_(movement) {
    if (movement === this.movement) return;
    this.movement = movement;
    this.render_();
    this.dispatchEvent(new CustomEvent('change', { detail: { movement } }));
  }

  render_() {
    const flying = this.movement === 'fly';
    this.button_.textContent = flying ? 'Walk (F)' : 'Fly (F)';
    this.button_.title = flying ? 'Walk: walls stop you, floors hold you (F)'
      : 'Fly through walls, to place things (F)';
    this.button_.setAttribute('aria-pressed', String(flying));
  }
}
