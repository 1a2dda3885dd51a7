// The page's one WebSocket to the server, kept open for the page's lifetime:
// it joins with hello, reconnects by itself with exponential back-off (as
// the same participant, with welcome's resume token), and numbers every
// input message with a seq that keeps growing across reconnects, so frames
// can be timed and a resent edit is known for what it is.
//
// When the server ends a connection it names why in the close reason, one of
// END_CODES (docs/sessions.md, "How a connection ends"); the page reads that
// code and never the server's words.

const BACKOFF_FIRST_MS = 500;
const BACKOFF_MAX_MS = 8000;
// Send times of inputs not yet seen in a frame header; bounded so a server
// that never reports a seq cannot make the map grow without end.
const MAX_PENDING_SEQS = 2048;

// Messages that do not change what the server shows carry no seq: an ack is
// flow control, and hello's answer is the welcome, not a frame.
const UNNUMBERED = new Set(['hello', 'ack', 'keyframe']);

// The close reasons the server ends a connection with.
export const END_CODES = new Set(['unauthorized', 'link_regenerated', 'full', 'too_large', 'stopping',
  'removed', 'replaced']);
// The ends after which the page does not connect again, since the same hello
// cannot succeed (or, replaced, another connection is this participant now);
// after the others (too_large, stopping, a drop) it does.
const FINAL_ENDS = new Set(['unauthorized', 'link_regenerated', 'full', 'removed', 'replaced']);

// Why a socket ended: the server's end code, else the code of the error that
// refused it (`refusal`), else 'unauthorized' for a bare policy close (1008);
// null for a drop.
export function endOf(closeEvent, refusal) {
  if (END_CODES.has(closeEvent.reason)) return closeEvent.reason;
  if (refusal) return refusal.code || 'unauthorized';
  return closeEvent.code === 1008 ? 'unauthorized' : null;
}

// The socket's address: the page's own host and scheme (wss:// over HTTPS),
// and the session in the query, so that a proxy in front of several servers
// can route by it (nginx's `hash $arg_session`); the server itself reads the
// session from `hello`.
export function socketUrl(loc = window.location, session = null) {
  const scheme = loc.protocol === 'https:' ? 'wss:' : 'ws:';
  const query = session ? `?session=${encodeURIComponent(session)}` : '';
  return `${scheme}//${loc.host}/ws${query}`;
}

// Events (all CustomEvent, details in brackets):
//   state    [{state, retryAt, error}] whenever the connection state changes
//   welcome  [message, reconnected, resumed]
//                                      joined; reconnected: after a drop;
//                                      resumed: as the participant we were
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
    this.formats = []; // the frame formats this page decodes, for hello (video.js)
    this.ws_ = null;
    this.joined_ = false;
    this.everJoined_ = false;
    this.backoff_ = BACKOFF_FIRST_MS;
    this.retryTimer_ = null;
    this.refusal_ = null; // the error that refused our hello or revoked our link
    this.ended_ = null;
    this.resume_ = null; // welcome's resume token, sent in the next hello
    this.rejoining_ = false;
    this.seq_ = 0;
    this.sendTimes_ = new Map(); // seq -> performance.now() when sent
    // A new generation starts with every socket, so frames of an old socket
    // are never acked on a new one (frame numbers restart per connection).
    this.generation = 0;
    this.state = 'connecting';
    this.retryAt = 0;
  }

  get joined() { return this.joined_; }

  // The error that refused the hello or revoked the link, or null.
  get refusal() { return this.refusal_; }

  // Why the connection ended for good (endOf: 'unauthorized',
  // 'link_regenerated', 'full', 'not_found', ...), or null while it has not.
  get ended() { return this.ended_; }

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

  // Sends again a message that already has its seq (an edit that was not
  // answered before a drop), keeping that seq: the server then knows it
  // for a retry. Returns false when nothing was sent.
  resend(message) {
    const ws = this.ws_;
    if (!ws || ws.readyState !== WebSocket.OPEN || !this.joined_) return false;
    ws.send(JSON.stringify(message));
    return true;
  }

  // The name for the next hello. While joined, the page joins again at
  // once as the same participant (resume), since hello is where the
  // server learns the name.
  setName(name) {
    if (name === this.name_) return;
    this.name_ = name;
    if (!this.joined_ || !this.ws_) return;
    // Open the new socket once the old one is closed, so the server has
    // let go of the participant before we ask for it back.
    this.rejoining_ = true;
    this.ws_.close(1000, 'rejoining with a new name');
  }

  // The token for the next hello (this page's link was regenerated by us).
  setToken(token) {
    this.token_ = token;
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
    const hello = {
      type: 'hello', protocol: 1, session: this.session_, token: this.token_,
      name: this.name_, width, height, frame_header: 2,
    };
    if (this.resume_) hello.resume = this.resume_;
    if (this.formats.length > 0) hello.formats = this.formats;
    this.send(hello);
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
      const resumed = reconnected && message.resumed === true;
      this.joined_ = true;
      this.everJoined_ = true;
      this.resume_ = typeof message.resume === 'string' && message.resume ? message.resume : null;
      this.backoff_ = BACKOFF_FIRST_MS;
      this.setState_('connected');
      this.dispatchEvent(new CustomEvent('welcome', { detail: { message, reconnected, resumed } }));
      return;
    }
    const refused = message.type === 'error' && (!this.joined_ || message.code === 'unauthorized');
    if (refused) {
      // The server refused the hello (a wrong token, no such session...)
      // or revoked the link we joined with (regenerated). Sending the same
      // hello again cannot succeed, so stop and say why.
      this.refusal_ = message;
      this.resume_ = null;
    }
    this.dispatchEvent(new CustomEvent('message', { detail: message }));
    // An error whose code is an end code comes just before the server's close,
    // whose reason is wanted; after the others the server keeps the socket
    // open, so close it ourselves.
    if (refused && !END_CODES.has(message.code)) ws.close(1000, 'hello refused');
  }

  onClose_(ws, ev) {
    if (ws !== this.ws_) return;
    this.ws_ = null;
    this.joined_ = false;
    const end = endOf(ev, this.refusal_);
    if (this.refusal_ || FINAL_ENDS.has(end)) {
      this.ended_ = end;
      this.setState_('error', this.refusal_?.message || end);
      return;
    }
    if (this.rejoining_) {
      this.rejoining_ = false;
      this.open_();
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
