// Everyone else's name over their avatar, for the page's lifetime: a label
// in their colour a little above their head, placed by projecting their
// camera (presence) through this page's own camera, as the server does.

// How far above the eye the label sits, metres: the avatar's head is
// around the eye, and the name should not cover it.
export const LABEL_LIFT_M = 0.35;
// Closer than this (someone standing where we stand, as after "go to") a
// label would fly about the screen: it is hidden.
const NEAR_M = 0.25;
// Labels a little past the edge still show their part that is on screen.
const EDGE_PX = 40;

const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];

// Where world point `point` shows in a frame of width x height pixels seen
// from camera ({position, yaw, pitch}, degrees) with a vertical field of
// view of fov degrees: {x, y, depth} in pixels (y down) and metres, or null
// when it is behind the camera. The protocol's conventions: yaw 0 looks
// toward -Z, positive yaw turns left, positive pitch looks up, +Y is up.
export function projectToView(camera, point, { width, height, fov = 60 }) {
  const yaw = (camera.yaw * Math.PI) / 180;
  const pitch = (camera.pitch * Math.PI) / 180;
  const d = point.map((v, i) => v - camera.position[i]);
  const forward = [-Math.sin(yaw) * Math.cos(pitch), Math.sin(pitch), -Math.cos(yaw) * Math.cos(pitch)];
  const right = [Math.cos(yaw), 0, -Math.sin(yaw)];
  const up = [Math.sin(yaw) * Math.sin(pitch), Math.cos(pitch), Math.cos(yaw) * Math.sin(pitch)];
  const depth = dot(d, forward);
  if (!(depth > 1e-3)) return null;
  const t = Math.tan((fov * Math.PI) / 360);
  const aspect = width / height;
  return {
    x: width / 2 + (dot(d, right) / (depth * t * aspect)) * (width / 2),
    y: height / 2 - (dot(d, up) / (depth * t)) * (height / 2),
    depth,
  };
}

// Where the label of `other` goes in a frame of width x height seen from
// `camera`, in the frame's pixels, or null when it is not to be shown
// (behind us, off the frame, or where we stand).
export function labelPlacement(camera, other, { width, height, fov }) {
  const p = other?.position;
  if (!camera || !Array.isArray(p) || p.length !== 3 || !(width > 0) || !(height > 0)) return null;
  const at = projectToView(camera, [p[0], p[1] + LABEL_LIFT_M, p[2]], { width, height, fov });
  if (!at || at.depth < NEAR_M) return null;
  if (at.x < -EDGE_PX || at.x > width + EDGE_PX || at.y < -EDGE_PX || at.y > height + EDGE_PX) return null;
  return at;
}

export class NameLabels {
  // root: an element laid over the canvas, the same size; canvas: the view,
  // whose backing store has the size of the last frame.
  constructor({ root, canvas }) {
    this.root_ = root;
    this.canvas_ = canvas;
    this.labels_ = new Map(); // participant id -> element
  }

  // camera: ours; participants: presence; selfId: ours, not labelled;
  // fov: the scene's.
  update({ camera, participants, selfId, fov }) {
    const c = this.canvas_;
    const size = { width: c.width, height: c.height, fov };
    // Frame pixels to the canvas's CSS pixels (the frame fills the canvas).
    const sx = c.clientWidth / (c.width || 1);
    const sy = c.clientHeight / (c.height || 1);
    const seen = new Set();
    for (const p of participants) {
      if (!p || p.id === selfId) continue;
      seen.add(p.id);
      const label = this.label_(p);
      const at = labelPlacement(camera, p.camera, size);
      label.hidden = !at;
      if (!at) continue;
      label.style.transform = `translate(${(at.x * sx).toFixed(1)}px, ${(at.y * sy).toFixed(1)}px) translate(-50%, -100%)`;
      // Nearer is a little larger, so depth reads at a glance.
      label.style.fontSize = `${Math.round(Math.min(15, Math.max(11, 11 + 8 / at.depth)))}px`;
    }
    for (const [id, label] of this.labels_) {
      if (seen.has(id)) continue;
      label.remove();
      this.labels_.delete(id);
    }
  }

  label_(p) {
    let label = this.labels_.get(p.id);
    if (!label) {
      label = document.createElement('span');
      label.className = 'name-label';
      label.dataset.id = p.id;
      this.root_.append(label);
      this.labels_.set(p.id, label);
    }
    const name = String(p.name || p.id);
    if (label.textContent !== name) label.textContent = name;
    if (label.dataset.color !== p.color) {
      label.dataset.color = p.color || '';
      label.style.setProperty('--who', p.color || '#ffffff');
    }
    return label;
  }
}
