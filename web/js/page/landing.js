// The landing page of the bare address (no token in the link, none kept for
// the tab): what roomcast is, where links come from, a field to paste one
// into; and with the server's admin token (typed once, kept in this tab's
// sessionStorage, never in the address) the sessions with their people, a
// new session on a level of the levels list, and each session's editor and
// viewer links to copy or open (docs/page.md "The landing page").

import { ApiError, createSession, listLevels, listSessions } from '../net/api.js';
import { el } from '../ui/fields.js';

const ADMIN_KEY = 'roomcast.admin';
const $ = (id) => document.getElementById(id);

function tabStorage() {
  try {
    return window.sessionStorage;
  } catch (e) {
    return null;
  }
}

// The address a pasted link opens, or {error}: a link of any roomcast
// server, absolute or relative to this one, with a session in its query and
// a token in its fragment (or an old link's query).
export function pastedLink(text, base) {
  const trimmed = String(text || '').trim();
  if (!trimmed) return { error: 'Paste a link first.' };
  let url;
  try {
    url = new URL(trimmed, base);
  } catch (e) {
    return { error: 'That is not a link.' };
  }
  if (url.protocol !== 'http:' && url.protocol !== 'https:') return { error: 'That is not a web link.' };
  const fragment = new URLSearchParams(url.hash.replace(/^#/, ''));
  if (!fragment.get('token') && !url.searchParams.get('token')) {
    return { error: 'That link has no token (#token=…): copy the whole editor or viewer link.' };
  }
  return { href: url.href };
}

// What a refused admin request says to a person.
export function adminError(err) {
  if (err instanceof ApiError && err.status === 401) {
    return 'That admin token was not accepted. The server prints it when it starts ("admin token: …").';
  }
  if (err instanceof ApiError && err.status === 403) {
    return 'That is a session\'s token, not the admin token.';
  }
  return err?.message || String(err);
}

export class Landing {
  // storage: sessionStorage or null; go(href): opens an address (location.assign).
  constructor({ storage = tabStorage(), go = (href) => window.location.assign(href) } = {}) {
    this.storage_ = storage;
    this.go_ = go;
    this.sessions = [];
    this.levels = [];
    this.signedIn = false;
  }

  show() {
    document.body.classList.add('landing-page');
    $('landing').hidden = false;
    $('landing-join').addEventListener('submit', (e) => { e.preventDefault(); this.join(); });
    $('landing-admin').addEventListener('submit', (e) => { e.preventDefault(); this.signIn($('landing-admin-token').value.trim()); });
    $('landing-refresh').addEventListener('click', () => this.refresh());
    $('landing-sign-out').addEventListener('click', () => this.signOut());
    $('landing-new').addEventListener('submit', (e) => { e.preventDefault(); this.create(); });
    const kept = this.kept_();
    if (kept) this.signIn(kept);
    $('landing-link').focus();
  }

  join() {
    const target = pastedLink($('landing-link').value, window.location.href);
    $('landing-join-error').textContent = target.error || '';
    if (!target.href) return;
    const here = new URL(window.location.href);
    const there = new URL(target.href);
    this.go_(target.href);
    // Only the fragment differs: the browser does not load the page again by itself.
    if (here.origin === there.origin && here.pathname === there.pathname && here.search === there.search) {
      window.location.reload();
    }
  }

  kept_() {
    try {
      return this.storage_?.getItem(ADMIN_KEY) || '';
    } catch (e) {
      return '';
    }
  }

  async signIn(token) {
    const error = $('landing-admin-error');
    if (!token) { error.textContent = 'Type the admin token first.'; return; }
    try {
      const [sessions, levels] = await Promise.all([listSessions(token), listLevels(token)]);
      this.token_ = token;
      this.signedIn = true;
      try { this.storage_?.setItem(ADMIN_KEY, token); } catch (e) { /* kept in memory only */ }
      error.textContent = '';
      $('landing-admin-token').value = '';
      $('landing-admin').hidden = true;
      this.levels = levels;
      this.renderLevels_();
      this.render_(sessions);
      $('landing-sessions').hidden = false;
    } catch (err) {
      this.signOut();
      error.textContent = adminError(err);
    }
  }

  signOut() {
    this.token_ = '';
    this.signedIn = false;
    try { this.storage_?.removeItem(ADMIN_KEY); } catch (e) { /* nothing kept */ }
    $('landing-sessions').hidden = true;
    $('landing-admin').hidden = false;
    $('landing-admin-token').focus();
  }

  async refresh() {
    try {
      this.render_(await listSessions(this.token_));
      $('landing-new-error').textContent = '';
    } catch (err) {
      $('landing-new-error').textContent = adminError(err);
    }
  }

  async create() {
    const level = $('landing-level').value;
    const name = $('landing-session-name').value.trim();
    const error = $('landing-new-error');
    if (!level) { error.textContent = 'Choose a level.'; return; }
    try {
      const made = await createSession(this.token_, level, name);
      error.textContent = '';
      $('landing-session-name').value = '';
      this.render_(await listSessions(this.token_));
      this.list_().querySelector(`[data-session="${CSS.escape(made.session)}"] a`)?.focus();
    } catch (err) {
      error.textContent = adminError(err);
    }
  }

  list_() { return $('landing-list'); }

  renderLevels_() {
    const select = $('landing-level');
    select.replaceChildren(...this.levels.map((l) => el('option', { value: l.name, textContent: l.name })));
  }

  render_(sessions) {
    this.sessions = sessions;
    const list = this.list_();
    list.replaceChildren(...sessions.map((s) => this.sessionRow_(s)));
    if (!sessions.length) list.append(el('li', { class: 'note', textContent: 'No sessions.' }));
  }

  sessionRow_(s) {
    const people = Array.isArray(s.people) && s.people.length
      ? s.people.map((p) => `${p.name || p.id} (${p.role})`).join(', ')
      : 'nobody';
    const links = el('div', { class: 'landing-links' });
    for (const [role, href] of [['editor', s.editor_link], ['viewer', s.viewer_link]]) {
      if (!href) continue;
      const copy = el('button', { type: 'button', textContent: 'Copy', 'aria-label': `Copy the ${role} link of ${s.session}` });
      copy.addEventListener('click', () => this.copy_(href, copy));
      links.append(
        el('span', { textContent: role }),
        el('code', { textContent: href.replace(/#token=.*/, '#token=…'), title: `the ${role} link` }),
        copy,
        el('a', { href, textContent: 'Open', 'aria-label': `Open ${s.session} as ${role}`, dataset: { role } }),
      );
    }
    return el('li', { class: 'landing-session', dataset: { session: s.session } },
      el('h3', { textContent: `${s.session} · ${s.level}` }),
      el('p', { class: 'note', textContent: `${s.participants ?? 0} in it: ${people}` }),
      links);
  }

  async copy_(href, button) {
    try {
      await navigator.clipboard.writeText(href);
      button.textContent = 'Copied';
    } catch (e) {
      button.textContent = 'Copy failed: select the link';
    }
    setTimeout(() => { button.textContent = 'Copy'; }, 1500);
  }
}
