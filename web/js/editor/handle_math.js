// The geometry of dragging a handle, as an editor does it: the pointer's ray
// through the frame (from the camera the frame was rendered from) met with
// the handle's axis line, plane or ring. Pure functions, so tests and the
// page share them. Vectors are [x, y, z] arrays in world metres.

import { rotation } from '../view/warp.js';

const RAD = Math.PI / 180;

const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scaled = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
export const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const normalized = (a) => scaled(a, 1 / Math.hypot(...a));

// The ray through point (x, y) of a width x height frame (pixels, from the
// top left; a pixel's centre is at +0.5) seen from `camera` ({position, yaw,
// pitch, fov}), as the server's projection (renderer/transform.cpp) makes it.
export function frameRay(camera, width, height, x, y) {
  const t = Math.tan((camera.fov * RAD) / 2);
  const local = [(2 * x / width - 1) * t * (width / height), (1 - 2 * y / height) * t, -1];
  const r = rotation(camera.yaw, camera.pitch);
  return { origin: camera.position, dir: normalized(r.map((row) => dot(row, local))) };
}

// Where `p` shows in that frame ({x, y} pixels), null behind the camera.
export function framePixel(camera, width, height, p) {
  const r = rotation(camera.yaw, camera.pitch);
  const d = sub(p, camera.position);
  const local = [0, 1, 2].map((j) => r[0][j] * d[0] + r[1][j] * d[1] + r[2][j] * d[2]);
  if (local[2] >= 0) return null;
  const t = Math.tan((camera.fov * RAD) / 2);
  const nx = local[0] / (-local[2] * t * (width / height));
  const ny = local[1] / (-local[2] * t);
  return { x: (nx + 1) / 2 * width, y: (1 - ny) / 2 * height };
}

// How far along the line through `at` with unit direction `dir` its point
// nearest the ray lies; null when the ray runs along the line.
export function alongLine(ray, at, dir) {
  const w = sub(at, ray.origin);
  const b = dot(ray.dir, dir);
  const denom = 1 - b * b;
  if (denom < 1e-9) return null;
  return (b * dot(w, ray.dir) - dot(w, dir)) / denom;
}

// Where the ray meets the plane through `at` with normal `n`; null when it
// runs along it or the plane is behind.
export function onPlane(ray, at, n) {
  const denom = dot(ray.dir, n);
  if (Math.abs(denom) < 1e-9) return null;
  const t = dot(sub(at, ray.origin), n) / denom;
  return t > 0 ? add(ray.origin, scaled(ray.dir, t)) : null;
}

// The angle (degrees, right-handed about `n`) from point a to point b about `centre`.
export function sweptAngle(centre, n, a, b) {
  const u = sub(a, centre);
  const v = sub(b, centre);
  return Math.atan2(dot(cross(u, v), n), dot(u, v)) / RAD;
}

// `value` rounded to a multiple of `step` (the result, not the change), with
// the float noise of the multiplication taken off.
export function snapped(value, step) {
  if (!(step > 0)) return value;
  return Number((Math.round(value / step) * step).toFixed(10));
}

const PLANES = { xy: [0, 1], yz: [1, 2], xz: [0, 2] };
const AXES = { x: 0, y: 1, z: 2 };
const UNIFORM_PX = 200;

// The fields a drag sets, from the object's values when it started
// (`start`: {position, rotation, scale}) and the rays at the pointerdown
// and now. `handle` is the picked handle ({handle, axis, centre, axes}); the
// rays are in world space; `snap` {grid, angle, scale} or null. Rotation
// takes `swept`, the angle turned so far (sweeps of more than half a turn
// are summed by the caller); the uniform scale `pointer`, how far the
// pointer moved ({dx, dy} pixels). Only the dragged components change: the others
// are copied from `start` as they are. Null when the rays miss the handle.
export function dragResult(handle, start, startRay, ray, snap, { swept = 0, pointer = { dx: 0, dy: 0 } } = {}) {
  const { centre, axes } = handle;
  const i = AXES[handle.axis];
  if (handle.handle === 'translate' && i !== undefined) {
    const s0 = alongLine(startRay, centre, axes[i]);
    const s1 = alongLine(ray, centre, axes[i]);
    if (s0 === null || s1 === null) return null;
    const position = [...start.position];
    position[i] = maybeSnap(start.position[i] + (s1 - s0), snap?.grid);
    return { position };
  }
  if (handle.handle === 'translate') {
    const [a, b] = PLANES[handle.axis];
    const n = cross(axes[a], axes[b]);
    const p0 = onPlane(startRay, centre, n);
    const p1 = onPlane(ray, centre, n);
    if (!p0 || !p1) return null;
    const position = [...start.position];
    position[a] = maybeSnap(start.position[a] + (p1[a] - p0[a]), snap?.grid);
    position[b] = maybeSnap(start.position[b] + (p1[b] - p0[b]), snap?.grid);
    return { position };
  }
  if (handle.handle === 'rotate') {
    const rot = [...start.rotation];
    rot[i] = maybeSnap(start.rotation[i] + swept, snap?.angle);
    return { rotation: rot };
  }
  return scaleResult(handle, start, startRay, ray, snap, pointer);
}

function scaleResult(handle, start, startRay, ray, snap, pointer) {
  const { centre, axes } = handle;
  const scale = [...start.scale];
  const i = AXES[handle.axis];
  if (i !== undefined) {
    const s0 = alongLine(startRay, centre, axes[i]);
    const s1 = alongLine(ray, centre, axes[i]);
    if (s0 === null || s1 === null || Math.abs(s0) < 1e-6) return null;
    scale[i] = maybeSnap(start.scale[i] * (s1 / s0), snap?.scale);
    return { scale };
  }
  // The centre box sits on the centre, so no distance from it is a measure:
  // right or up doubles the size every UNIFORM_PX pixels, left or down halves it.
  const ratio = 2 ** ((pointer.dx - pointer.dy) / UNIFORM_PX);
  return { scale: start.scale.map((s) => maybeSnap(s * ratio, snap?.scale)) };
}

function maybeSnap(value, step) {
  return step ? snapped(value, step) : value;
}

// The angle swept about the ring's axis from ray a to ray b; null when
// either misses the ring's plane.
export function ringStep(handle, a, b) {
  const n = handle.axes[AXES[handle.axis]];
  const p = onPlane(a, handle.centre, n);
  const q = onPlane(b, handle.centre, n);
  return p && q ? sweptAngle(handle.centre, n, p, q) : null;
}

// x' and y' of (x, y) turned by `deg` degrees, counter-clockwise.
function turned(x, y, deg) {
  const c = Math.cos(deg * RAD);
  const s = Math.sin(deg * RAD);
  return [x * c - y * s, x * s + y * c];
}
// The two other axes of a turn about axis i, in the order that makes it right-handed.
const TURN_PLANES = [[1, 2], [2, 0], [0, 1]];

// The members' update ops for a group drag: `result` is dragResult's for the
// group's start ({position: the handles' centre, rotation [0, 0, 0], scale
// [1, 1, 1]}), so it says how far the centre moved, the angle turned about
// the ring's world axis or the ratio scaled. Members are {id, position,
// rotation, scale} as the drag began; kindOf(id) names their update op.
// A move adds the centre's change to every position; a turn turns each
// position about the centre and adds the angle to a model's own angle of
// that axis; a scale scales each position's offset from the centre and a
// model's own scale. Components the drag does not change are copied as
// they are. Lights and sprites have only a position.
export function groupOps(handle, members, result, kindOf) {
  const { centre } = handle;
  return members.map((m) => {
    const kind = kindOf(m.id);
    const op = { op: `update_${kind}`, id: m.id };
    if (result.position) {
      op.position = m.position.map((v, k) => {
        const d = result.position[k] - centre[k];
        return d === 0 ? v : v + d;
      });
    } else if (result.rotation) {
      const i = AXES[handle.axis];
      const angle = result.rotation[i];
      const [a, b] = TURN_PLANES[i];
      const [u, v] = turned(m.position[a] - centre[a], m.position[b] - centre[b], angle);
      op.position = [...m.position];
      if (angle !== 0) [op.position[a], op.position[b]] = [centre[a] + u, centre[b] + v];
      if (kind === 'model') op.rotation = m.rotation.map((r, k) => (k === i ? r + angle : r));
    } else {
      const ratio = result.scale;
      op.position = m.position.map((v, k) => (ratio[k] === 1 ? v : centre[k] + (v - centre[k]) * ratio[k]));
      if (kind === 'model') op.scale = m.scale.map((s, k) => (ratio[k] === 1 ? s : s * ratio[k]));
    }
    return op;
  });
}
