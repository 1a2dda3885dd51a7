// The small status overlay, for the page's lifetime: it keeps running
// figures (frames per second, input-to-frame latency, bandwidth, the
// server's render and encode times, the codec) and redraws its text a few
// times a second.

import { FORMAT_NAMES } from './video.js';

const WINDOW_MS = 1000;
const REDRAW_MS = 250;
const ERROR_SHOW_MS = 10000;

// What each protocol error code means to the person at the page.
const ERROR_WORDS = {
  unauthorized: 'The link\'s token was not accepted. Ask for a fresh link.',
  not_found: 'There is no session of that name on this server.',
  not_joined: 'The page spoke before joining the session.',
  forbidden: 'This link only lets you watch, not edit.',
  invalid_argument: 'The server rejected a value the page sent.',
  bad_json: 'The server could not read a message from the page.',
  unknown_type: 'The server does not know a message the page sent.',
  too_large: 'A message from the page was too large.',
  rate_limited: 'Too many messages; the server is slowing the page down.',
  asset_error: 'An asset could not be loaded.',
  conflict: 'Someone else changed that in the meantime.',
  removed: 'An editor removed you from this session.',
  replaced: 'A newer connection of yours took this page\'s place in the session.',
};

export function describeError(message) {
  const words = ERROR_WORDS[message.code] || 'The server reported an error.';
  const detail = message.message ? ` (${message.message})` : '';
  return `${words}${detail}`;
}

// Counts events in the last second, with optional sizes.
class RollingWindow {
  constructor() { this.items_ = []; }
  add(value = 1, now = performance.now()) { this.items_.push([now, value]); }
  sum(now = performance.now()) {
    while (this.items_.length && now - this.items_[0][0] > WINDOW_MS) this.items_.shift();
    let s = 0;
    for (const [, v] of this.items_) s += v;
    return s;
  }
}

// Whether the page's socket is encrypted, in words, from its URL: wss://
// (the page came over HTTPS) is TLS all the way to the server or its proxy.
export function encryptionText(socketUrl) {
  return String(socketUrl).startsWith('wss:') ? 'encrypted (TLS)' : 'not encrypted';
}

const fmt = (v, digits, unit = '') => (Number.isFinite(v) ? `${v.toFixed(digits)}${unit}` : '–');

export class Overlay {
  constructor({ root, state, socketUrl = '' }) {
    this.state_ = state; // the page's window.roomcast object
    this.encryption_ = encryptionText(socketUrl);
    this.status_ = root.querySelector('#status');
    this.stats_ = root.querySelector('#stats');
    this.error_ = root.querySelector('#error');
    this.frames_ = new RollingWindow();
    this.bytes_ = new RollingWindow();
    this.latencyMs = NaN;
    this.renderMs = NaN;
    this.encodeMs = NaN;
    this.frameSize = '';
    this.codec = '';
    this.stream_ = null;
    this.connection_ = { state: 'connecting', retryAt: 0, error: null };
    this.errorAt_ = 0;
    this.errorText_ = '';
  }

  start() {
    setInterval(() => this.redraw(), REDRAW_MS);
    this.redraw();
  }

  frameDrawn(header, latencyMs) {
    this.frames_.add();
    this.renderMs = header.renderUs / 1000;
    this.encodeMs = header.encodeUs / 1000;
    this.frameSize = `${header.width}×${header.height}`;
    this.codec = FORMAT_NAMES[header.format] || '–';
    if (latencyMs !== undefined) this.latencyMs = latencyMs;
  }

  bytesReceived(n) { this.bytes_.add(n); }

  // The server's figures of this client's stream (a "stream" message).
  stream(m) { this.stream_ = m; }

  streamText_() {
    const m = this.stream_;
    if (!m) return '–';
    const parts = [`RTT ${fmt(m.rtt_ms, 0, ' ms')}`, `window ${m.window}`];
    if (Number.isFinite(m.bitrate_kbps)) parts.push(`${fmt(m.bitrate_kbps, 0, ' kbit/s')} target`);
    // Under the floor bitrate the server lowers the frame rate.
    if (Number.isFinite(m.max_fps)) parts.push(`≤ ${fmt(m.max_fps, 0, ' fps')}`);
    // And under half the floor, or while it cannot keep up, it renders at
    // half the view's size.
    if (Array.isArray(m.size) && m.size.length === 2) {
      const why = { link: ' (half: slow link)', load: ' (half: server busy)' }[m.half_for] ?? '';
      parts.push(`${m.size[0]}×${m.size[1]}${why}`);
    }
    // The server picks the format for this client: say why.
    if (typeof m.format_why === 'string') parts.push(m.format_why);
    return parts.join(' · ');
  }

  connectionState(detail) {
    this.connection_ = detail;
    this.redraw();
  }

  // Shows a server error in words; it fades after a while unless it ended
  // the connection.
  showError(text) {
    this.errorText_ = text;
    this.errorAt_ = performance.now();
    this.redraw();
  }

  statusText_(now) {
    const c = this.connection_;
    switch (c.state) {
      case 'connected': return 'connected';
      case 'reconnecting': {
        const s = Math.max(0, Math.ceil((c.retryAt - now) / 1000));
        return `reconnecting in ${s}s`;
      }
      case 'error': return 'error: not connected';
      default: return 'connecting';
    }
  }

  redraw() {
    const now = performance.now();
    const c = this.connection_;
    this.status_.textContent = this.statusText_(now);
    this.status_.className = `status ${c.state}`;

    const st = this.state_;
    const cam = st.camera;
    const rows = [
      ['fps', fmt(this.frames_.sum(now), 0)],
      ['latency', fmt(this.latencyMs, 0, ' ms')],
      ['rate', fmt((this.bytes_.sum(now) * 8) / 1000, 0, ' kbit/s')],
      ['server', Number.isFinite(this.renderMs)
        ? `render ${fmt(this.renderMs, 1)} · encode ${fmt(this.encodeMs, 1)} ms` : '–'],
      ['view', this.frameSize || '–'],
      ['codec', this.codec || '–'],
      ['stream', this.streamText_()],
      ['camera', cam
        ? `${cam.position.map((v) => fmt(v, 2)).join(', ')}`
        : '–'],
      ['moving', st.movement || 'walk'],
      ['facing', cam ? `yaw ${fmt(cam.yaw, 0)}° · pitch ${fmt(cam.pitch, 0)}°` : '–'],
      ['session', st.session ? `${st.session} as ${st.role || '…'} (${st.participants} here)` : '–'],
      ['security', this.encryption_],
    ];
    const frag = document.createDocumentFragment();
    for (const [k, v] of rows) {
      const dt = document.createElement('dt');
      dt.textContent = k;
      const dd = document.createElement('dd');
      dd.textContent = v;
      // A long value wraps inside the panel, so all of it shows; the title
      // holds it too, for a tool that reads titles.
      dd.title = v;
      frag.append(dt, dd);
    }
    this.stats_.replaceChildren(frag);

    const showError = this.errorText_ &&
      (c.state === 'error' || now - this.errorAt_ < ERROR_SHOW_MS);
    this.error_.hidden = !showError;
    this.error_.textContent = showError ? this.errorText_ : '';
  }
}
