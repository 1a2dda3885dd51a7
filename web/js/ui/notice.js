// Short notices over the view for everyone in the session ("saved as
// lab"), for the page's lifetime: each fades after a few seconds.

const SHOW_MS = 4000;
const MAX_SHOWN = 3;

export class Notices {
  constructor(root) {
    this.root_ = root;
  }

  show(text) {
    const item = document.createElement('div');
    item.className = 'notice';
    item.textContent = text;
    this.root_.append(item);
    while (this.root_.children.length > MAX_SHOWN) this.root_.firstElementChild.remove();
    setTimeout(() => {
      item.classList.add('fading');
      setTimeout(() => item.remove(), 500);
    }, SHOW_MS);
  }
}
