// Turning ahead of the frames (docs/page.md "Turning"): the page's own
// estimate of where its camera looks now, and the homography that shows the
// last frame from that direction. A frame says the camera it was rendered
// from (docs/protocol.md "Frames", header version 2); while the page turns
// faster than frames can come back, the last picture is re-projected for the
// current yaw and pitch. For a pure rotation the re-projection is exact: a
// camera that only turns sees the same rays, in other pixels.
//
// No DOM here: the maths and the estimate are tested in Node
// (tests/browser/modules.test.mjs); warp_view.js draws.

// The look keys' turn rate in degrees a second, and the pitch limit: the
// server's own (turn_speed in server/session/camera_rig.hpp, docs/protocol.md
// "Camera and input"); modules.test.mjs reads that header and checks these.
export const TURN_DEG_PER_S = 90;
export const PITCH_LIMIT = 89;

// Each look key's direction: [yaw, pitch], positive turning left and up.
const TURN_KEYS = {
  KeyJ: [1, 0], ArrowLeft: [1, 0], KeyL: [-1, 0], ArrowRight: [-1, 0],
  KeyI: [0, 1], ArrowUp: [0, 1], KeyK: [0, -1], ArrowDown: [0, -1],
};

// Below this (degrees) two cameras look the same way: no warp.
export const SAME_DIRECTION_DEG = 0.01;

const RAD = Math.PI / 180;

export function isTurnKey(code) {
  return Object.hasOwn(TURN_KEYS, code);
}

// The turn rates (degrees a second) that holding `codes` gives, as the
// server sums them: opposite keys cancel.
export function turnRates(codes) {
  let yaw = 0;
  let pitch = 0;
  for (const code of new Set(codes)) {
    const k = TURN_KEYS[code];
    if (!k) continue;
    yaw += k[0];
    pitch += k[1];
  }
  return { yaw: Math.sign(yaw) * TURN_DEG_PER_S, pitch: Math.sign(pitch) * TURN_DEG_PER_S };
}

// a - b in degrees, wrapped into [-180, 180).
export function angleDelta(a, b) {
  const d = (((a - b + 180) % 360) + 360) % 360;
  return d - 180;
}

export function clampPitch(p) {
  return Math.min(PITCH_LIMIT, Math.max(-PITCH_LIMIT, p));
}

// Camera to world for yaw and pitch in degrees: Ry(yaw) * Rx(pitch), rows.
// Its columns are the camera's right, up and back (-forward) in the world.
export function rotation(yaw, pitch) {
  const cy = Math.cos(yaw * RAD);
  const sy = Math.sin(yaw * RAD);
  const cp = Math.cos(pitch * RAD);
  const sp = Math.sin(pitch * RAD);
  return [
    [cy, sy * sp, sy * cp],
    [0, cp, -sp],
    [-sy, cy * sp, cy * cp],
  ];
}

function multiply(a, b) {
  return a.map((row) => [0, 1, 2].map((j) => row[0] * b[0][j] + row[1] * b[1][j] + row[2] * b[2][j]));
}

function transpose(a) {
  return [0, 1, 2].map((i) => [a[0][i], a[1][i], a[2][i]]);
}

function diagonal(x, y, z) {
  return [[x, 0, 0], [0, y, 0], [0, 0, z]];
}

// The homography from the current view to the frame's: a point (x, y) of
// the current view in normalised device coordinates (-1..1, y up), as
// [x, y, 1], maps to H * [x, y, 1] in the frame's, to divide by its third
// component (which is not above 0 for a ray behind the frame's camera).
// `from` is the frame's camera, `to` the current one ({yaw, pitch}); fovDeg
// the vertical field of view and aspect width / height of both, as the
// server's projection (renderer/transform.cpp) has them.
export function warpMatrix(from, to, fovDeg, aspect) {
  const t = Math.tan((fovDeg * RAD) / 2);
  // NDC with w = -z to camera space, and back.
  const unproject = diagonal(t * aspect, t, -1);
  const project = diagonal(1 / (t * aspect), 1 / t, -1);
  const turn = multiply(transpose(rotation(from.yaw, from.pitch)), rotation(to.yaw, to.pitch));
  return multiply(project, multiply(turn, unproject));
}

// H applied to one point: {x, y} in the frame's NDC, or null when the ray is
// behind the frame's camera.
export function applyWarp(h, x, y) {
  const w = h[2][0] * x + h[2][1] * y + h[2][2];
  if (w <= 1e-9) return null;
  return { x: (h[0][0] * x + h[0][1] * y + h[0][2]) / w, y: (h[1][0] * x + h[1][1] * y + h[1][2]) / w };
}

// Whether two cameras ({yaw, pitch}) look the same way.
export function sameDirection(a, b) {
  return Math.abs(angleDelta(a.yaw, b.yaw)) < SAME_DIRECTION_DEG
    && Math.abs(a.pitch - b.pitch) < SAME_DIRECTION_DEG;
}

// The page's estimate of its camera's yaw and pitch now. It turns as the
// server does from the keys the page holds and the mouse looks it sends,
// from the moment the page sends them, so it runs ahead of the frames by
// their round trip. It takes a frame's camera whenever nothing turns and the
// frame has applied the last input that turned (the server has caught up);
// then anything else that moved the camera (following, a teleport) is taken.
export class TurnEstimate {
  constructor() {
    this.yaw = null; // null until the first frame with a camera
    this.pitch = null;
    this.rates_ = { yaw: 0, pitch: 0 };
    this.at_ = 0; // performance.now() the estimate is for
    this.lookPending_ = false; // a look turned it that is not yet sent
    this.turnSeq_ = 0; // seq of the last input message that turned
  }

  get known() { return this.yaw !== null; }

  get turning() {
    return this.rates_.yaw !== 0 || this.rates_.pitch !== 0 || this.lookPending_;
  }

  // Turns on with the rates held until `now` (ms).
  advance(now) {
    const dt = Math.max(0, now - this.at_) / 1000;
    this.at_ = Math.max(this.at_, now);
    if (!this.known) return;
    this.yaw = angleDelta(this.yaw + this.rates_.yaw * dt, 0);
    this.pitch = clampPitch(this.pitch + this.rates_.pitch * dt);
  }

  // The held key set changed at `at` (ms), sent as input `seq`.
  held(codes, at, seq) {
    this.advance(at);
    const next = turnRates(codes);
    if (next.yaw !== this.rates_.yaw || next.pitch !== this.rates_.pitch) this.turnSeq_ = Math.max(this.turnSeq_, seq);
    this.rates_ = next;
  }

  // A mouse look of dyaw, dpitch degrees, turned at once; sent() follows.
  look(dyaw, dpitch) {
    if (!this.known) return;
    this.yaw = angleDelta(this.yaw + dyaw, 0);
    this.pitch = clampPitch(this.pitch + dpitch);
    this.lookPending_ = true;
  }

  // The looks so far went out as input `seq`.
  sent(seq) {
    this.lookPending_ = false;
    this.turnSeq_ = Math.max(this.turnSeq_, seq);
  }

  // A frame rendered from `camera` ({yaw, pitch}) having applied input `seq`.
  frame(camera, seq) {
    if (!this.known || (!this.turning && seq >= this.turnSeq_)) {
      this.yaw = camera.yaw;
      this.pitch = camera.pitch;
    }
  }

  // A new connection: its frames report the seq of input sent on it only,
  // and its camera may be the spawn's: take the next frame's.
  reset() {
    this.yaw = null;
    this.pitch = null;
    this.lookPending_ = false;
    this.turnSeq_ = 0;
  }
}
