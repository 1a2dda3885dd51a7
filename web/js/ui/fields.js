// The inspector's input widgets: numbers, vectors, colours, switches and
// choices. A field lives as long as the inspector shows its object. It
// sends what the user is doing while they do it (throttled), and a final
// value when they are done (Enter, leaving the field, letting go of a drag);
// Escape puts back the value it had before the user started. `el`, which
// builds an element, is every panel's (the outliner, People, Add, Level).

import { keyIs } from './keys.js';

// At most one update per field this often while a value is being changed.
export const THROTTLE_MS = 80;

// Calls fn(value) at most once every ms: the first value at once, then the
// newest value at the end of each window.
export class Throttle {
  constructor(fn, ms = THROTTLE_MS) {
    this.fn_ = fn;
    this.ms_ = ms;
    this.last_ = -Infinity;
    this.timer_ = null;
    this.pending_ = undefined;
    this.hasPending_ = false;
  }

  push(value) {
    this.pending_ = value;
    this.hasPending_ = true;
    const wait = this.last_ + this.ms_ - performance.now();
    if (wait <= 0) this.flush();
    else if (!this.timer_) this.timer_ = setTimeout(() => this.flush(), wait);
  }

  flush() {
    clearTimeout(this.timer_);
    this.timer_ = null;
    if (!this.hasPending_) return;
    const value = this.pending_;
    this.hasPending_ = false;
    this.pending_ = undefined;
    this.last_ = performance.now();
    this.fn_(value);
  }

  cancel() {
    clearTimeout(this.timer_);
    this.timer_ = null;
    this.hasPending_ = false;
    this.pending_ = undefined;
  }
}

// A number as a person would type it: at most 4 decimals, no "-0".
export function formatNumber(v) {
  if (!Number.isFinite(v)) return '';
  const r = Math.round(v * 1e4) / 1e4;
  return String(Object.is(r, -0) ? 0 : r);
}

function parseNumber(text) {
  const t = text.trim();
  if (t === '') return undefined;
  const v = Number(t);
  return Number.isFinite(v) ? v : undefined;
}

const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

function el(tag, props = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(props)) {
    if (k === 'class') e.className = v;
    else if (k === 'dataset') Object.assign(e.dataset, v);
    else if (k in e) e[k] = v;
    else e.setAttribute(k, v);
  }
  e.append(...children);
  return e;
}

// What every field shares: its row, its error line, throttled sending and
// the value to go back to on Escape.
class Field {
  // key: the op field ("position"); label: what the row says; hint: its
  // tooltip; send(value): sends an update; report(text): shows a local
  // error ('' clears it).
  constructor({ key, label, send, report, hint = '' }) {
    this.key = key;
    this.send_ = send;
    this.report_ = report || (() => {});
    this.throttle_ = new Throttle((v) => this.sendNow_(v));
    this.value_ = undefined;   // the value last shown from the scene
    this.start_ = undefined;   // the value before the user started changing it
    this.sent_ = undefined;    // the value last sent
    this.scrubbing_ = false;
    this.localError_ = false;
    this.label = el('span', { class: 'field-label', textContent: label, title: hint || label });
    this.inputs = el('div', { class: 'field-inputs' });
    this.error = el('div', { class: 'field-error', role: 'alert', hidden: true });
    this.el = el('div', { class: 'field', dataset: { field: key } }, this.label, this.inputs, this.error);
  }

  // True while the user is working in the field: then the scene's value
  // must not replace what they are typing.
  get busy() {
    return this.scrubbing_ || this.el.contains(document.activeElement);
  }

  // Shows the scene's value.
  set(value) {
    this.value_ = value;
    this.sent_ = value;
    this.show_(value);
  }

  // Takes note of the scene's value without showing it (the user is busy
  // in the field): Escape goes back to it.
  learn(value) {
    this.value_ = value;
  }

  // The user changed the value (v undefined: what they typed is not a
  // value, yet; said so only when they are done).
  changed_(v, { final = false } = {}) {
    if (v === undefined) {
      this.throttle_.cancel();
      if (final) {
        this.localError_ = true;
        this.report_(this.invalidText_());
      }
      return;
    }
    if (this.localError_) {
      this.localError_ = false;
      this.report_('');
    }
    if (this.start_ === undefined) this.start_ = this.value_;
    this.throttle_.push(v);
    if (final) this.commit_();
  }

  // The user is done: send the newest value now.
  commit_() {
    this.throttle_.flush();
    this.start_ = undefined;
  }

  // Escape: back to the value before the user started.
  revert_() {
    this.throttle_.cancel();
    this.localError_ = false;
    this.report_('');
    const start = this.start_ === undefined ? this.value_ : this.start_;
    this.start_ = undefined;
    this.show_(start);
    if (!same(start, this.sent_)) this.sendNow_(start);
  }

  // The server refused what was sent: sending the same again is worth it
  // once the user has fixed something else, so forget it was sent.
  rejected() { this.sent_ = undefined; }

  sendNow_(v) {
    if (same(v, this.sent_)) return;
    this.sent_ = v;
    this.send_(v);
  }

  invalidText_() { return 'enter a number'; }
}

// Text boxes for one or more numbers (a number, [x, y, z], [w, h]).
class NumbersField extends Field {
  // axes: labels of the components, or null for a single number; step: the
  // change per arrow key press and per pixel of dragging the label.
  constructor(opts) {
    super(opts);
    this.axes_ = opts.axes || null;
    this.step_ = opts.step || 0.1;
    this.nullable_ = Boolean(opts.nullable);
    // Bounds for arrows and dragging only; a typed value goes to the
    // server as it is, which says what is wrong with it.
    this.min_ = opts.min ?? -Infinity;
    this.max_ = opts.max ?? Infinity;
    this.boxes_ = [];
    const names = this.axes_ || [''];
    names.forEach((axis, i) => {
      const box = el('input', {
        type: 'text', inputMode: 'decimal', spellcheck: false, autocomplete: 'off',
        dataset: { index: String(i) },
        'aria-label': axis ? `${opts.label} ${axis}` : opts.label,
      });
      if (this.nullable_) box.placeholder = 'none';
      if (axis) {
        const tag = el('span', { class: `axis axis-${axis}`, textContent: axis, title: 'drag to change' });
        this.scrubbable_(tag, i);
        this.inputs.append(tag);
      }
      this.inputs.append(box);
      this.boxes_.push(box);
      box.addEventListener('input', () => this.changed_(this.read_()));
      box.addEventListener('change', () => this.changed_(this.read_(), { final: true }));
      box.addEventListener('blur', () => this.commit_());
      box.addEventListener('focus', () => { if (this.start_ === undefined) this.start_ = this.value_; });
      box.addEventListener('keydown', (e) => this.onKey_(e, i));
    });
    this.inputs.classList.add(`n${names.length}`);
    if (!this.axes_) this.scrubbable_(this.label, 0);
  }

  // The value typed, undefined when it is not one; with `nullable`, empty
  // boxes are null (a sprite with no target).
  read_() {
    if (this.nullable_ && this.boxes_.every((b) => b.value.trim() === '')) return null;
    const values = this.boxes_.map((b) => parseNumber(b.value));
    if (values.some((v) => v === undefined)) return undefined;
    return this.axes_ ? values : values[0];
  }

  show_(v) {
    const values = this.axes_ ? (Array.isArray(v) ? v : []) : [v];
    this.boxes_.forEach((b, i) => { b.value = formatNumber(values[i]); });
  }

  invalidText_() {
    return this.nullable_ ? 'enter three numbers, or none' : super.invalidText_();
  }

  nudge_(i, delta) {
    const box = this.boxes_[i];
    const now = parseNumber(box.value);
    if (now === undefined) return; // nothing to change (a target of none)
    box.value = formatNumber(Math.min(this.max_, Math.max(this.min_, now + delta)));
    this.changed_(this.read_());
  }

  onKey_(e, i) {
    if (keyIs('text-done', e)) {
      this.changed_(this.read_(), { final: true });
    } else if (keyIs('text-revert', e)) {
      e.preventDefault();
      this.revert_();
      e.target.blur();
    } else if (keyIs('number-up', e) || keyIs('number-down', e)) {
      e.preventDefault();
      const factor = e.shiftKey ? 10 : e.altKey ? 0.1 : 1;
      this.nudge_(i, (keyIs('number-up', e) ? 1 : -1) * this.step_ * factor);
    }
  }

  // Dragging a label sideways changes its number: step per pixel, ten
  // times that with Shift, a tenth with Alt.
  scrubbable_(handle, i) {
    handle.classList.add('scrub');
    handle.addEventListener('pointerdown', (e) => {
      if (e.button !== 0) return;
      e.preventDefault();
      handle.setPointerCapture(e.pointerId);
      this.scrubbing_ = true;
      if (this.start_ === undefined) this.start_ = this.value_;
    });
    handle.addEventListener('pointermove', (e) => {
      if (!this.scrubbing_ || !handle.hasPointerCapture(e.pointerId)) return;
      const factor = e.shiftKey ? 10 : e.altKey ? 0.1 : 1;
      if (e.movementX) this.nudge_(i, e.movementX * this.step_ * factor);
    });
    const end = () => {
      if (!this.scrubbing_) return;
      this.scrubbing_ = false;
      this.commit_();
    };
    handle.addEventListener('pointerup', end);
    handle.addEventListener('pointercancel', end);
  }
}

export class NumberField extends NumbersField {
  constructor(opts) { super({ ...opts, axes: null }); }
}

export class VectorField extends NumbersField {
  constructor(opts) { super({ ...opts, axes: opts.axes || ['x', 'y', 'z'] }); }
}

// A colour: the browser's picker and the "#rrggbb" text beside it.
export class ColorField extends Field {
  constructor(opts) {
    super(opts);
    this.picker_ = el('input', { type: 'color', 'aria-label': `${opts.label} picker` });
    this.text_ = el('input', {
      type: 'text', spellcheck: false, autocomplete: 'off', maxLength: 7, 'aria-label': opts.label,
    });
    this.inputs.append(this.picker_, this.text_);
    this.inputs.classList.add('color');
    this.picker_.addEventListener('input', () => {
      this.text_.value = this.picker_.value;
      this.changed_(this.picker_.value);
    });
    this.picker_.addEventListener('change', () => this.changed_(this.picker_.value, { final: true }));
    this.text_.addEventListener('input', () => this.changed_(this.readText_()));
    this.text_.addEventListener('change', () => this.changed_(this.readText_(), { final: true }));
    this.text_.addEventListener('blur', () => this.commit_());
    this.text_.addEventListener('keydown', (e) => {
      if (keyIs('text-done', e)) this.changed_(this.readText_(), { final: true });
      if (keyIs('text-revert', e)) {
        e.preventDefault();
        this.revert_();
        this.text_.blur();
      }
    });
  }

  readText_() {
    const t = this.text_.value.trim().toLowerCase();
    const m = /^#?([0-9a-f]{6})$/.exec(t);
    return m ? `#${m[1]}` : undefined;
  }

  show_(v) {
    this.picker_.value = typeof v === 'string' ? v : '#000000';
    this.text_.value = typeof v === 'string' ? v : '';
  }

  invalidText_() { return 'a colour is #rrggbb'; }
}

// A true/false switch; each click is one update.
export class CheckField extends Field {
  constructor(opts) {
    super(opts);
    this.box_ = el('input', { type: 'checkbox', 'aria-label': opts.label });
    this.inputs.append(this.box_);
    this.box_.addEventListener('change', () => this.changed_(this.box_.checked, { final: true }));
  }

  // Nothing half-typed to protect: others' changes show at once.
  get busy() { return false; }

  show_(v) { this.box_.checked = Boolean(v); }
}

// One of a few words.
export class ChoiceField extends Field {
  constructor(opts) {
    super(opts);
    this.select_ = el('select', { 'aria-label': opts.label });
    for (const choice of opts.choices) this.select_.append(el('option', { value: choice, textContent: choice }));
    this.inputs.append(this.select_);
    this.select_.addEventListener('change', () => this.changed_(this.select_.value, { final: true }));
  }

  get busy() { return false; }

  show_(v) { this.select_.value = v; }
}

// One of a list of paths, or none (null): a model's texture override. The
// list is what it was when the field was made; a value not in it (a file
// listed since, or gone) is offered too, so that the field can show it.
export class OptionalChoiceField extends Field {
  constructor(opts) {
    super(opts);
    this.select_ = el('select', { 'aria-label': opts.label });
    this.select_.append(el('option', { value: '', textContent: 'none' }));
    for (const choice of opts.choices) this.select_.append(el('option', { value: choice, textContent: choice }));
    this.inputs.append(this.select_);
    this.select_.addEventListener('change', () => this.changed_(this.select_.value || null, { final: true }));
  }

  get busy() { return false; }

  show_(v) {
    const value = v ?? '';
    if (![...this.select_.options].some((o) => o.value === value))
      this.select_.append(el('option', { value, textContent: value }));
    this.select_.value = value;
  }
}

// A line of text (a name), sent when the user is done: Enter or leaving
// the box; Escape puts back what it was.
export class TextField extends Field {
  constructor(opts) {
    super(opts);
    this.text_ = el('input', {
      type: 'text', spellcheck: false, autocomplete: 'off', maxLength: opts.maxLength || 64,
      placeholder: opts.placeholder || '', 'aria-label': opts.label,
    });
    this.inputs.append(this.text_);
    this.text_.addEventListener('change', () => this.changed_(this.text_.value.trim(), { final: true }));
    this.text_.addEventListener('keydown', (e) => {
      if (keyIs('text-done', e)) this.changed_(this.text_.value.trim(), { final: true });
      if (keyIs('text-revert', e)) {
        e.preventDefault();
        this.revert_();
        this.text_.blur();
      }
    });
  }

  show_(v) { this.text_.value = v ?? ''; }
}

// A value the inspector shows but cannot change (an asset path); format(v)
// gives its words when it is not a string.
export class ReadOnlyField extends Field {
  constructor(opts) {
    super(opts);
    this.format_ = opts.format || ((v) => v ?? '');
    this.text_ = el('output', { class: 'read-only' });
    this.inputs.append(this.text_);
  }

  get busy() { return false; }

  show_(v) {
    this.text_.textContent = this.format_(v);
    this.text_.title = this.format_(v);
  }
}

export { el };
