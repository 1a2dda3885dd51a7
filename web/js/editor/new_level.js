// What "New level" sends: one batch that empties the level and puts in a
// floor, a light and the sun, with the level's own fields at their
// defaults, so that one undo brings the old level back. Pure functions.

// The floor is a 1 m model of the levels folder stretched into a slab: one
// named like a floor if there is one, else the crate or the podium.
const FLOOR_NAMES = [/floor|ground|slab|plane/i, /crate/i, /podium/i];
const FLOOR_SIZE = 20;
const FLOOR_THICKNESS = 0.1;

// A batch holds at most this many ops (level/edit_ops.hpp max_batch_ops).
export const MAX_BATCH_OPS = 1000;

// The model to stretch into a floor, from the asset list's OBJ paths, or null.
export function floorAsset(models) {
  for (const rule of FLOOR_NAMES) {
    const hit = (models || []).find((p) => rule.test(p.split('/').pop()));
    if (hit) return hit;
  }
  return null;
}

// The batch's ops for a new level named `name` on top of `scene` (the
// page's SceneStore data); floor: an OBJ path or null (no floor).
export function newLevelOps(scene, { name, floor }) {
  const ops = [
    ...scene.models.map((m) => ({ op: 'remove_model', id: m.id })),
    ...scene.sprites.map((s) => ({ op: 'remove_sprite', id: s.id })),
    ...scene.lights.map((l) => ({ op: 'remove_light', id: l.id })),
  ];
  if (floor) {
    ops.push({ op: 'add_model', name: 'floor', asset: floor, pivot: 'base', color: '#8a8f96',
      position: [0, -FLOOR_THICKNESS, 0], scale: [FLOOR_SIZE, FLOOR_THICKNESS, FLOOR_SIZE] });
  }
  ops.push({ op: 'add_light', name: 'light', position: [0, 3, 0], power: 8 });
  ops.push({ op: 'set_sun', direction: [-0.3, -1, -0.2], power: 0.5, color: '#ffffff' });
  ops.push({ op: 'set_level', name, ambient: 0.2, fov: 60, background: '#202428', shadows: false,
    spawn: { position: [0, 1.7, 6], yaw: 0, pitch: -10 } });
  return ops;
}
