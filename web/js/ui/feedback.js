// The errors the page shows beside its controls, for the page's lifetime:
// one message per origin (the name a control sends its requests under),
// set by a refused request and cleared by that control's next success.

// Words for codes whose server message alone would not say enough.
const PREFIX = {
  forbidden: 'Not allowed: ',
  conflict: 'Refused: ',
  rate_limited: 'Too fast: ',
  asset_error: 'Asset did not load: ',
  too_large: 'Too large: ',
  unauthorized: 'Not authorised: ',
  disconnected: 'Not sent: ',
  timeout: 'No answer: ',
};

// A server error (or a RequestError's reply) in words for a field's error line.
export function errorText(reply) {
  const message = reply.message || reply.code || 'error';
  return `${PREFIX[reply.code] || ''}${message}`;
}

// Events: change [{origin, text}] (text is '' when the error was cleared).
export class Feedback extends EventTarget {
  constructor() {
    super();
    this.errors_ = new Map();
  }

  get(origin) { return this.errors_.get(origin) || ''; }

  set(origin, text) {
    if (!origin || this.get(origin) === text) return;
    if (text) this.errors_.set(origin, text);
    else this.errors_.delete(origin);
    this.dispatchEvent(new CustomEvent('change', { detail: { origin, text } }));
  }

  clear(origin) { this.set(origin, ''); }

  // Clears every origin that starts with prefix ("m3." for one object's fields).
  clearPrefix(prefix) {
    for (const origin of [...this.errors_.keys()]) {
      if (origin.startsWith(prefix)) this.clear(origin);
    }
  }

  // Keeps element's text (and its hidden flag) in step with origin's error
  // until signal aborts.
  bind(origin, element, signal) {
    const show = () => {
      const text = this.get(origin);
      element.textContent = text;
      element.hidden = !text;
    };
    show();
    this.addEventListener('change', (e) => { if (e.detail.origin === origin) show(); }, { signal });
  }

  // Every error as {origin: text}, for window.roomcast.
  toJSON() { return Object.fromEntries(this.errors_); }
}
