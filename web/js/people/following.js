// Going to and following another participant's camera: the People panel's
// Go to and Follow, the banner over the view while following, and stopping
// when we move or look ourselves or they leave.

import { Follower, copyCamera } from './people.js';

export class Following {
  // state: window.roomcast (its following and people); people: the
  // PeoplePanel; banner: the #following element; input: its steer event
  // stops following; notices: where "Ann left" goes; send: Connection.send.
  constructor({ state, people, banner, input, notices, send }) {
    this.state_ = state;
    this.people_ = people;
    this.banner_ = banner;
    this.notices_ = notices;
    this.send_ = send;
    this.follower_ = new Follower();
    this.name_ = '';
    people.addEventListener('follow', (e) => this.set(e.detail.id));
    people.addEventListener('goto', (e) => this.goTo(e.detail.id));
    banner.querySelector('[data-action="stop"]').addEventListener('click', () => this.set(null));
    // Moving or looking means the user drives again.
    input.addEventListener('steer', () => { if (state.following) this.set(null); });
  }

  // Follows participant `id`, or stops with null (or an id not present).
  set(id) {
    const p = id ? this.people_.find(id) : null;
    if (p) this.follower_.start(id);
    else this.follower_.stop();
    this.state_.following = p ? id : null;
    this.name_ = p ? p.name || id : '';
    this.people_.setFollowing(this.state_.following);
    this.banner_.hidden = !p;
    if (!p) return;
    this.banner_.querySelector('.swatch').style.background = p.color || 'transparent';
    this.banner_.querySelector('.following-text').textContent = `Following ${this.name_} · move or look to stop`;
    this.presence(this.state_.people);
  }

  goTo(id) {
    const camera = copyCamera(this.people_.find(id)?.camera);
    if (!camera) return;
    if (this.state_.following !== id) this.set(null);
    this.send_({ type: 'set_camera', ...camera });
  }

  // A presence list: where the one we follow is now, or that they left.
  presence(participants) {
    const step = this.follower_.next(participants);
    if (step?.gone) {
      this.notices_.show(`${this.name_} left: no longer following`);
      this.set(null);
    } else if (step?.camera) {
      this.send_({ type: 'set_camera', ...step.camera });
    }
  }
}
