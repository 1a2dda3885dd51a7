// An edit lock this page holds on some objects (docs/editing.md "Edit
// locks"): taken at once and renewed every RENEW_MS while held, since the
// server lets a lock go after 5 s without a renewal; release() lets it go.
// The inspector's field lock and the handles' drag both hold theirs so.

export const RENEW_MS = 2000;

// send(message, tag): to the server; tag names the sender where it asks one.
export function holdLock(send, ids, tag) {
  const lock = () => send({ type: 'lock', ids }, tag);
  lock();
  const timer = setInterval(lock, RENEW_MS);
  return {
    ids,
    release() {
      clearInterval(timer);
      send({ type: 'unlock', ids }, tag);
    },
  };
}
