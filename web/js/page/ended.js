// The card over the view when the connection ended for good, worded for the
// code it ended with (Connection.ended: the server's end code, or the code of
// the error that refused the hello; docs/page.md, "Drops, resumes and the end
// of a link").

// {code, title, text} for an end. role: this page's role when it was joined
// (a regenerated link is the one of that role), or null.
export function endedMessage(code, role = null) {
  switch (code) {
    case 'link_regenerated': {
      const which = role === 'viewer' || role === 'editor' ? `${role} ` : '';
      return {
        code,
        title: 'This link no longer works',
        text: `An editor made a new ${which}link for this session, so the one you joined with stopped ` +
          'working. Ask an editor for the new link.',
      };
    }
    case 'removed':
      return {
        code,
        title: 'You were removed from this session',
        text: 'An editor removed you. Opening the link again joins again, unless they made a new one.',
      };
    case 'replaced':
      return {
        code,
        title: 'You are connected elsewhere',
        text: 'This page\'s place in the session was taken by a newer connection of yours. ' +
          'Reload to join again here.',
      };
    case 'not_found':
      return { code, title: 'No such session', text: 'This server has no session of that name. Check the link.' };
    case 'full':
      return {
        code,
        title: 'This session is full',
        text: 'It holds as many people as this server allows. Try again later.',
      };
    default:
      return { code, title: 'This link was not accepted', text: 'The server refused the link. Ask for a fresh one.' };
  }
}

export class EndedCard {
  // root: the card's element, with an <h2> and a <p>.
  constructor(root) {
    this.root_ = root;
  }

  show({ title, text }) {
    this.root_.querySelector('h2').textContent = title;
    this.root_.querySelector('p').textContent = text;
    this.root_.hidden = false;
  }
}
