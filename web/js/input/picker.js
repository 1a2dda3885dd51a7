// Asks the server what lies under a pixel of the last frame, for the page's
// lifetime. The server answers one pick at a time per client (a second one
// in flight is `rate_limited`), so picks wait for each other here.

// How far ahead of the camera something is placed when the centre of the
// view shows only background, and how far below the eyes the feet are.
export const PLACE_AHEAD_M = 3;
export const EYE_HEIGHT_M = 1.7;

// The point PLACE_AHEAD_M in front of the camera, level with its feet.
export function pointAhead(camera) {
  const yaw = (camera.yaw * Math.PI) / 180;
  const [x, y, z] = camera.position;
  const round = (v) => Math.round(v * 1000) / 1000 || 0; // no -0
  return [round(x - Math.sin(yaw) * PLACE_AHEAD_M), round(Math.max(0, y - EYE_HEIGHT_M)),
    round(z - Math.cos(yaw) * PLACE_AHEAD_M)];
}

export class Picker {
  // requests: the page's Requests; canvas: the element showing the frames
  // (its backing store has the last frame's size); framePoint(u, v): where a
  // point of the view as shown (0..1 from the top left) is in that frame,
  // null where the frame does not show it (the view may be turned ahead of
  // the frame, turn_ahead.js).
  constructor({ requests, canvas, framePoint = (u, v) => ({ u, v }) }) {
    this.requests_ = requests;
    this.canvas_ = canvas;
    this.framePoint_ = framePoint;
    this.queue_ = Promise.resolve();
  }

  // The frame pixel under a mouse event, or null before the first frame.
  pixelAt(event) {
    const p = this.framePointAt(event);
    if (!p) return null;
    const c = this.canvas_;
    const x = Math.floor(p.x);
    const y = Math.floor(p.y);
    return { x: Math.min(c.width - 1, Math.max(0, x)), y: Math.min(c.height - 1, Math.max(0, y)) };
  }

  // The point of the frame under a mouse event, in pixels but not rounded
  // (a drag follows the pointer finer than pixels), or null.
  framePointAt(event) {
    const c = this.canvas_;
    const r = c.getBoundingClientRect();
    if (!c.width || !c.height || r.width <= 0 || r.height <= 0) return null;
    const p = this.framePoint_((event.clientX - r.left) / r.width, (event.clientY - r.top) / r.height);
    return p ? { x: p.u * c.width, y: p.v * c.height } : null;
  }

  centre() {
    const c = this.canvas_;
    return c.width && c.height ? { x: Math.floor(c.width / 2), y: Math.floor(c.height / 2) } : null;
  }

  // Resolves with the server's picked message ({object, position}, either
  // null over background); rejects with a RequestError.
  pick({ x, y }, origin) {
    const run = () => this.requests_.request({ type: 'pick', x, y }, origin);
    const result = this.queue_.then(run, run);
    this.queue_ = result.catch(() => {});
    return result;
  }

  // Where to put a new object: the surface under the centre of the view, or
  // a point ahead of the camera when the centre shows background.
  async placement(camera, origin) {
    const centre = this.centre();
    if (centre) {
      const picked = await this.pick(centre, origin);
      if (Array.isArray(picked.position)) {
        return picked.position.map((v) => Math.round(v * 1000) / 1000);
      }
    }
    return camera ? pointAhead(camera) : [0, 0, 0];
  }
}
