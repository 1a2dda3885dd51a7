// Walk mode or constructor mode, for the page's lifetime: the button over
// the view and the Tab key switch between them. Only editors may build; a
// viewer's button stays disabled and says why.

import { isFormField } from './input.js';
import { hintOf, keyIs } from '../ui/keys.js';

// The hint line is the key table's (ui/keys.js), as the help sheet is.
const VIEWER_REASON = 'This link only lets you watch: building needs an editor link.';

// Events: change [{mode}] after the mode changed.
export class ModeSwitch extends EventTarget {
  // button: the switch; panel: shown in constructor mode; hint: the line of
  // key help; canAct(): whether this page may build now (an editor, joined).
  constructor({ button, panel, hint, notices }) {
    super();
    this.button_ = button;
    this.panel_ = panel;
    this.hint_ = hint;
    this.notices_ = notices;
    this.mode = 'walk';
    this.movement_ = 'walk';
    this.role_ = null;
    button.addEventListener('click', () => this.toggle());
    window.addEventListener('keydown', (e) => this.onKey_(e));
    this.render_();
  }

  // 'editor', 'viewer', or null before joining.
  setRole(role) {
    this.role_ = role;
    if (role !== 'editor' && this.mode !== 'walk') this.set('walk');
    this.render_();
  }

  // 'walk' or 'fly': the key hints follow it.
  setMovement(movement) {
    this.movement_ = movement;
    this.render_();
  }

  toggle() { this.set(this.mode === 'walk' ? 'construct' : 'walk'); }

  set(mode) {
    if (mode === this.mode) return;
    if (mode === 'construct' && this.role_ !== 'editor') {
      if (this.role_ === 'viewer') this.notices_.show(VIEWER_REASON);
      return;
    }
    this.mode = mode;
    this.render_();
    this.hint_.classList.remove('hidden');
    this.dispatchEvent(new CustomEvent('change', { detail: { mode } }));
  }

  onKey_(e) {
    if (!keyIs('mode', e)) return;
    // In a text box Tab moves to the next field, as everywhere.
    if (isFormField(e.target)) return;
    e.preventDefault();
    this.toggle();
  }

  render_() {
    const b = this.button_;
    const building = this.mode === 'construct';
    document.body.classList.toggle('constructing', building);
    this.panel_.hidden = !building;
    this.hint_.textContent = hintOf(this.mode, this.movement_);
    if (this.role_ === 'viewer') {
      b.disabled = true;
      b.textContent = 'View only';
      b.title = VIEWER_REASON;
    } else {
      b.disabled = this.role_ !== 'editor';
      b.textContent = building ? 'Walk (Tab)' : 'Constructor (Tab)';
      b.title = building ? 'Back to walking (Tab)' : 'Build: select, move and add things (Tab)';
    }
    b.setAttribute('aria-pressed', String(building));
  }
}
