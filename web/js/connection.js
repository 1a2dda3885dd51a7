// The page's one WebSocket to the server, kept open for the page's lifetime:
// it joins with hello, reconnects by itself with exponential back-off, and
// numbers every input message with an increasing seq so frames can be timed.

const BACKOFF_FIRST_MS = 500;
const BACKOFF_MAX_MS = 8000;
// Send times of inputs not yet seen in a frame header; bounded so a server
// that never reports a seq cannot make the map grow without end.
const MAX_PENDING_SEQS = 2048;

// Messages that do not change what the server shows carry no seq: an ack is
// flow control, and hello's answer is the welcome, not a frame.
const UNNUMBERED = new Set(['hello', 'ack']);

export function socketUrl(loc = window.location) {
  const scheme = loc.protocol === 'https:' ? 'wss:' : 'ws:';
  return `${scheme}//${loc.host}/ws`;
}

// Events (all CustomEvent, details in brackets):
//   state    [{state, retryAt, error}] whenever the connection state changes
//   welcome  [message, reconnected]    joined; reconnected is true after a drop
//   message  [message]                 every other JSON message
//   frame    [{buffer, generation}]    one binary message
//   bytes    [n]                       bytes received (text and binary)
export class Connection extends EventTarget {
  constructor({ url, session, token, name, viewSize }) {
    super();
    this.url_ = url;
    this.session_ = session;
    this.token_ = token;
    this.name_ = name;
    this.viewSize_ = viewSize; // () => {width, height}
    this.ws_ = null;
    this.joined_ = false;
    this.everJoined_ = false;
    this.backoff_ = BACKOFF_FIRST_MS;
    this.retryTimer_ = null;
    this.fatal_ = null;
    this.seq_ = 0;
    this.sendTimes_ = new Map(); // seq -> performance.now() when sent
    // A new generation starts with every socket, so frames of an old socket
    // are never acked on a new one (frame numbers restart per connection).
    this.generation = 0;
    this.state = 'connecting';
    this.retryAt = 0;
  }

  get joined() { return this.joined_; }

  start() {
    this.open_();
  }

  // Sends one message if the socket is joined (or it is the hello). Returns
  // the seq given to it, 0 for unnumbered ones, or -1 when nothing was sent.
  send(message) {
    const ws = this.ws_;
    if (!ws || ws.readyState !== WebSocket.OPEN) return -1;
    if (!this.joined_ && message.type !== 'hello') return -1;
    let seq = 0;
    if (!UNNUMBERED.has(message.type)) {
      seq = ++this.seq_;
      message = { ...message, seq };
      this.sendTimes_.set(seq, performance.now());
      if (this.sendTimes_.size > MAX_PENDING_SEQS) {
        this.sendTimes_.delete(this.sendTimes_.keys().next().value);
      }
    }
    ws.send(JSON.stringify(message));
    return seq;
  }

  // The send time of input `seq`, forgetting it and every older one: a frame
  // that reports seq N has applied everything before N too.
  takeSendTime(seq) {
    const t = this.sendTimes_.get(seq);
    for (const s of this.sendTimes_.keys()) {
      if (s > seq) break;
      this.sendTimes_.delete(s);
    }
    return t;
  }

  setState_(state, error = null) {
    this.state = state;
    this.dispatchEvent(new CustomEvent('state', {
      detail: { state, retryAt: this.retryAt, error },
    }));
  }

  open_() {
    this.retryTimer_ = null;
    this.generation += 1;
    this.setState_('connecting');
    let ws;
    try {
      ws = new WebSocket(this.url_);
    } catch (e) {
      this.scheduleRetry_();
      return;
    }
    ws.binaryType = 'arraybuffer';
    this.ws_ = ws;
    ws.onopen = () => this.onOpen_(ws);
    ws.onmessage = (ev) => this.onMessage_(ws, ev);
    ws.onclose = (ev) => this.onClose_(ws, ev);
    // onerror is always followed by onclose, which does the work.
  }

  onOpen_(ws) {
    if (ws !== this.ws_) return;
    const { width, height } = this.viewSize_();
    this.send({
      type: 'hello', protocol: 1, session: this.session_, token: this.token_,
      name: this.name_, width, height,
    });
  }

  onMessage_(ws, ev) {
    if (ws !== this.ws_) return;
    if (typeof ev.data !== 'string') {
      this.dispatchEvent(new CustomEvent('bytes', { detail: ev.data.byteLength }));
      this.dispatchEvent(new CustomEvent('frame', {
        detail: { buffer: ev.data, generation: this.generation },
      }));
      return;
    }
    this.dispatchEvent(new CustomEvent('bytes', { detail: ev.data.length }));
    let message;
    try {
      message = JSON.parse(ev.data);
    } catch (e) {
      console.warn('roomcast: server sent text that is not JSON', ev.data.slice(0, 200));
      return;
    }
    if (!message || typeof message !== 'object') return;
    if (message.type === 'welcome') {
      const reconnected = this.everJoined_;
      this.joined_ = true;
      this.everJoined_ = true;
      this.backoff_ = BACKOFF_FIRST_MS;
      this.setState_('connected');
      this.dispatchEvent(new CustomEvent('welcome', { detail: { message, reconnected } }));
      return;
    }
    const refused = message.type === 'error' && (!this.joined_ || message.code === 'unauthorized');
    if (refused) {
      // The server refused the hello (a wrong token, no such session...).
      // Sending the same hello again cannot succeed, so stop and say why.
      this.fatal_ = message;
    }
    this.dispatchEvent(new CustomEvent('message', { detail: message }));
    // After most errors the server keeps the socket open; close it ourselves.
    if (refused) ws.close(1000, 'hello refused');
  }

  onClose_(ws, ev) {
    if (ws !== this.ws_) return;
    this.ws_ = null;
    this.joined_ = false;
    if (this.fatal_ || ev.code === 1008) {
      const reason = this.fatal_?.message || ev.reason || 'the server refused the link';
      this.setState_('error', reason);
      return;
    }
    this.scheduleRetry_();
  }

  scheduleRetry_() {
    const delay = this.backoff_;
    this.backoff_ = Math.min(this.backoff_ * 2, BACKOFF_MAX_MS);
    this.retryAt = performance.now() + delay;
    this.setState_('reconnecting');
    this.retryTimer_ = setTimeout(() => this.open_(), delay);
  }
}
