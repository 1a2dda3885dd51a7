// The page's link: which session to join and with which token. The token
// travels in the fragment (`#token=`), which a browser never sends, so no
// request, access log or Referer holds it. Old links with `?token=` still
// work. Once read, the token leaves the address bar (history.replaceState)
// and waits in this tab's sessionStorage, so a reload joins again and a
// copied address or a screen share shows no token.

const KEY_PREFIX = 'roomcast.token.';

function tabStorage() {
  try {
    return window.sessionStorage;
  } catch (e) {
    return null; // storage refused (a sandbox): the token lives only in memory
  }
}

// The token in a link's fragment or (an old link) its query, or ''.
export function tokenInUrl(url) {
  const fragment = new URLSearchParams(url.hash.replace(/^#/, ''));
  return fragment.get('token') || url.searchParams.get('token') || '';
}

// The address without a token, in its query or its fragment. What else the
// fragment holds moves to the query (a link with `&name=Ann` appended after
// its token), where the page reads it.
export function withoutToken(url) {
  const clean = new URL(url.href);
  clean.searchParams.delete('token');
  const fragment = new URLSearchParams(clean.hash.replace(/^#/, ''));
  fragment.delete('token');
  for (const [k, v] of fragment) if (!clean.searchParams.has(k)) clean.searchParams.set(k, v);
  clean.hash = '';
  return clean;
}

// Keeps `token` for `session` in this tab (a reload, a regenerated link).
export function rememberToken(session, token, storage = tabStorage()) {
  try {
    storage?.setItem(KEY_PREFIX + session, token);
  } catch (e) {
    // Full or refused: a reload will need the link again.
  }
}

// Reads the session and token from the page's address, takes the token out
// of it, and keeps it for this tab. {session, token}.
export function takeLink(loc = window.location, history = window.history, storage = tabStorage()) {
  const url = new URL(loc.href);
  const session = url.searchParams.get('session') || 'lobby';
  let token = tokenInUrl(url);
  if (token) {
    rememberToken(session, token, storage);
    const clean = withoutToken(url);
    if (clean.href !== url.href) history.replaceState(history.state, '', clean.href);
  } else {
    try {
      token = storage?.getItem(KEY_PREFIX + session) || '';
    } catch (e) {
      token = '';
    }
  }
  return { session, token };
}
