// The Share panel, editors only, for the page's lifetime: the session's
// editor and viewer links (welcome.links, then every `links` message),
// each with Copy and "New link", which makes the old one stop working
// after the user confirms.

import { tokenInUrl } from '../net/link.js';

const ROLES = ['editor', 'viewer'];
const COPIED_SHOW_MS = 2500;
const NEW_LINK_SHOW_MS = 8000;

// A link as the server gives it ("/?session=...#token=...") made absolute
// for this page's origin; '' for none.
export function absoluteLink(link, origin) {
  if (typeof link !== 'string' || !link) return '';
  try {
    return new URL(link, origin).href;
  } catch (e) {
    return '';
  }
}

// The token of a link (in its fragment, or an old link's query), or ''.
export function tokenOf(link) {
  try {
    return tokenInUrl(new URL(link, 'http://x'));
  } catch (e) {
    return '';
  }
}

export class SharePanel {
  // elements: {toggle (the button over the view), card}; the card holds a
  // [data-role] block per role with an input.link, Copy, New link and a
  // .confirm with its own buttons. regenerate(role) → a promise of the
  // server's `links` answer (errors are shown beside the block by the
  // page's feedback, origin "share.<role>").
  constructor({ toggle, card, regenerate, origin = window.location.origin }) {
    this.toggle_ = toggle;
    this.card_ = card;
    this.regenerate_ = regenerate;
    this.origin_ = origin;
    this.links = null; // {editor, viewer}, absolute
    this.copiedTimers_ = {};

    toggle.addEventListener('click', () => this.setOpen(card.hidden));
    card.querySelector('[data-action="close"]')?.addEventListener('click', () => this.setOpen(false));
    for (const role of ROLES) {
      const block = this.block_(role);
      const act = (name, fn) => block.querySelector(`[data-action="${name}"]`).addEventListener('click', fn);
      act('copy', () => this.copy(role));
      act('regenerate', () => this.confirm_(role, true));
      act('cancel', () => this.confirm_(role, false));
      act('confirm', () => this.regenerate(role));
      // A click in the box selects the whole link, ready to copy by hand.
      block.querySelector('input.link').addEventListener('focus', (e) => e.target.select());
    }
    this.setRole(null);
  }

  // 'editor' shows the Share button; anyone else never sees the links.
  setRole(role) {
    const editor = role === 'editor';
    this.toggle_.hidden = !editor;
    if (!editor) {
      this.setOpen(false);
      this.setLinks(null);
    }
  }

  setOpen(open) {
    this.card_.hidden = !open;
    this.toggle_.setAttribute('aria-expanded', String(open));
    if (!open) for (const role of ROLES) this.confirm_(role, false);
  }

  // links: {editor, viewer} as the server sends them (relative), or null.
  setLinks(links) {
    this.links = links
      ? { editor: absoluteLink(links.editor, this.origin_), viewer: absoluteLink(links.viewer, this.origin_) }
      : null;
    for (const role of ROLES) {
      const input = this.block_(role).querySelector('input.link');
      input.value = this.links?.[role] || '';
      input.placeholder = this.links ? 'none' : 'editors see the links once joined';
    }
  }

  // Copies the role's link: the clipboard where the browser allows it,
  // else the text is selected for Ctrl+C.
  async copy(role) {
    const text = this.links?.[role];
    if (!text) return;
    const input = this.block_(role).querySelector('input.link');
    let copied = false;
    try {
      await navigator.clipboard.writeText(text);
      copied = true;
    } catch (e) {
      // No clipboard here (a page served over plain http from another
      // host, or permission refused).
    }
    if (!copied) {
      input.focus();
      input.select();
    }
    this.status_(role, copied ? 'Copied' : 'Selected: press Ctrl+C (Cmd+C) to copy');
  }

  async regenerate(role) {
    this.confirm_(role, false);
    const button = this.block_(role).querySelector('[data-action="regenerate"]');
    button.disabled = true;
    try {
      await this.regenerate_(role);
      this.status_(role, `New ${role} link made: the old one no longer works`, NEW_LINK_SHOW_MS);
    } catch (e) {
      // Shown beside the block.
    } finally {
      button.disabled = false;
    }
  }

  confirm_(role, show) {
    const block = this.block_(role);
    block.querySelector('.confirm').hidden = !show;
    block.querySelector('[data-action="regenerate"]').hidden = show;
    if (show) block.querySelector('[data-action="cancel"]').focus();
  }

  status_(role, text, ms = COPIED_SHOW_MS) {
    const line = this.block_(role).querySelector('.share-status');
    line.textContent = text;
    clearTimeout(this.copiedTimers_[role]);
    this.copiedTimers_[role] = setTimeout(() => { line.textContent = ''; }, ms);
  }

  block_(role) {
    return this.card_.querySelector(`[data-role="${role}"]`);
  }
}
