// This page's camera as the page knows it (window.roomcast.camera): from the
// welcome, then from presence. After a reconnect as a new participant the
// server puts us at the spawn point, so the page sends its camera back with
// set_camera and does not take older presence for it meanwhile.

import { copyCamera } from './people.js';

// Presence sent before the server applied that set_camera still shows the
// spawn point, so for this long it is not taken unless it matches.
const RESTORE_GRACE_MS = 2000;

function near(a, b) {
  return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]) < 0.01;
}

export class OwnCamera {
  // state: window.roomcast (its camera is kept here); send: Connection.send.
  constructor({ state, send }) {
    this.state_ = state;
    this.send_ = send;
    this.restoring_ = null; // {position, until} while a set_camera is on its way
  }

  welcome(message, { reconnected, resumed }) {
    const c = this.state_.camera;
    if (reconnected && c && !resumed) {
      // A resumed participant kept its camera on the server; a new one did not.
      this.send_({ type: 'set_camera', position: c.position, yaw: c.yaw, pitch: c.pitch });
      this.restoring_ = { position: c.position, until: performance.now() + RESTORE_GRACE_MS };
    } else {
      this.state_.camera = copyCamera(message.camera) || c;
      this.restoring_ = null;
    }
  }

  // me: this page's own presence entry, if presence has one.
  presence(me) {
    const cam = me && copyCamera(me.camera);
    if (!cam) return;
    const r = this.restoring_;
    if (r && !near(cam.position, r.position) && performance.now() < r.until) return;
    this.restoring_ = null;
    this.state_.camera = cam;
  }
}
