// Which part of the page sent which message, for the page's lifetime: each
// request carries an `origin` (a name such as "add.light" or
// "m3.position"), so the server's answer, a success or an error, can be
// shown beside the control that caused it. Edits in flight when the socket
// drops are kept and sent again, under the same seq, if the page comes back
// as the same participant; the server applies each seq once.

// Requests that never get a reply (a select that succeeds) are forgotten
// oldest first beyond this many.
const MAX_TRACKED = 512;
// A reply this late is not coming: the promise gives up.
const REPLY_TIMEOUT_MS = 20000;

const DROPPED = { code: 'disconnected', message: 'the connection dropped' };

export class RequestError extends Error {
  constructor(reply) {
    super(reply.message || reply.code);
    this.code = reply.code;
    this.reply = reply;
  }
}

// Events (CustomEvent):
//   settled [{origin, ok, reply}] a tracked request was answered: ok is true
//                                 for applied/picked/links/removed/history, false for error
//   pending [{origin}]            the number of requests in flight for origin changed
export class Requests extends EventTarget {
  // send(message) → seq, or -1 when nothing could be sent; resend(message)
  // sends a message again with the seq it has (→ false when it could not);
  // clientId() → this connection's id, to tell our own applied ops from
  // others'.
  constructor({ send, resend = () => false, clientId }) {
    super();
    this.send_ = send;
    this.resend_ = resend;
    this.clientId_ = clientId;
    // seq -> {origin, expectsReply, resolve, reject, timer, message, held}:
    // message is kept for edits, which may be sent again.
    this.entries_ = new Map();
  }

  // Sends a message and tracks its seq under origin, for errors only (the
  // server answers a successful select or view with nothing). Returns the seq.
  send(message, origin) {
    const seq = this.send_(message);
    if (seq > 0) this.track_(seq, { origin, expectsReply: false });
    return seq;
  }

  // Sends a message that the server answers (edit → applied, pick → picked)
  // and resolves with the answer, or rejects with a RequestError. The
  // outcome is also a `settled` event, so a caller that only wants the
  // error shown beside its control may ignore the promise.
  request(message, origin) {
    const p = new Promise((resolve, reject) => {
      const seq = this.send_(message);
      if (seq <= 0) {
        const reply = { code: 'disconnected', message: 'not connected to the server' };
        this.dispatchEvent(new CustomEvent('settled', { detail: { origin, ok: false, reply } }));
        reject(new RequestError(reply));
        return;
      }
      const entry = { origin, expectsReply: true, resolve, reject, timer: null };
      if (message.type === 'edit') entry.message = { ...message, seq };
      this.track_(seq, entry);
      this.startTimer_(seq, entry);
    });
    p.catch(() => {}); // not an unhandled rejection when ignored
    return p;
  }

  // How many answered-type requests from origin are still in flight.
  pendingCount(origin) {
    let n = 0;
    for (const e of this.entries_.values()) if (e.expectsReply && e.origin === origin) n += 1;
    return n;
  }

  // Takes one server message. Returns true when it answered a tracked
  // request (the caller then need not show an error itself).
  handle(message) {
    const re = message.re;
    if (!Number.isInteger(re) || !this.entries_.has(re)) return false;
    switch (message.type) {
      case 'error':
        // A resent edit the server had handled before the drop: it is in
        // the scene of the welcome already. Not an error to show.
        this.finish_(re, false, message, { quiet: message.code === 'duplicate' });
        return true;
      case 'picked':
      case 'links':
      case 'removed':
      case 'history':
        this.finish_(re, true, message);
        return true;
      case 'applied':
        // Everyone sees an applied with the sender's re: only ours is ours.
        if (message.by !== this.clientId_()) return false;
        this.finish_(re, true, message);
        return true;
      default:
        return false;
    }
  }

  // The socket closed: nothing in flight will be answered on it. Edits wait
  // for rejoined(); everything else is given up.
  suspend() {
    for (const [seq, e] of [...this.entries_]) {
      if (e.message) {
        clearTimeout(e.timer);
        e.timer = null;
        e.held = true;
      } else {
        this.finish_(seq, false, DROPPED, { quiet: true });
      }
    }
  }

  // Joined again. resumed: as the same participant, so the waiting edits
  // are sent again under their seq (each is applied once, or answered
  // `duplicate`); otherwise the server would take them for new ones, and
  // they are given up.
  rejoined(resumed) {
    for (const [seq, e] of [...this.entries_]) {
      if (!e.held) continue;
      if (resumed && this.resend_(e.message)) {
        e.held = false;
        this.startTimer_(seq, e);
      } else {
        this.finish_(seq, false, DROPPED, { quiet: true });
      }
    }
  }

  // The socket is gone for good: nothing in flight will be answered.
  reset() {
    for (const seq of [...this.entries_.keys()]) this.finish_(seq, false, DROPPED, { quiet: true });
  }

  startTimer_(seq, entry) {
    entry.timer = setTimeout(() => {
      this.finish_(seq, false, { code: 'timeout', message: 'the server did not answer' });
    }, REPLY_TIMEOUT_MS);
  }

  track_(seq, entry) {
    this.entries_.set(seq, entry);
    if (entry.expectsReply) this.dispatchEvent(new CustomEvent('pending', { detail: { origin: entry.origin } }));
    if (this.entries_.size > MAX_TRACKED) {
      // Oldest first: Map keeps insertion order. Replied-to requests never
      // get here, they time out first.
      for (const [s, e] of this.entries_) {
        if (!e.expectsReply) {
          this.entries_.delete(s);
          break;
        }
      }
    }
  }

  finish_(seq, ok, reply, { quiet = false } = {}) {
    const entry = this.entries_.get(seq);
    if (!entry) return;
    this.entries_.delete(seq);
    clearTimeout(entry.timer);
    if (entry.expectsReply) {
      this.dispatchEvent(new CustomEvent('pending', { detail: { origin: entry.origin } }));
    }
    if (!quiet) {
      this.dispatchEvent(new CustomEvent('settled', { detail: { origin: entry.origin, ok, reply } }));
    }
    if (ok) entry.resolve?.(reply);
    else entry.reject?.(new RequestError(reply));
  }
}
