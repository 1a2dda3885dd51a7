// The edit ops the server knows, as its op table (level/op_table.cpp) lists
// them: a unit test there fails when this list and the table disagree.
// `target` is what an op changes: an object of that kind (the one its "id"
// names), "sun", "ambient" or "level" (the level's own fields), "group" (the
// group of the objects its "ids" name); null for the ops that change no one object.

export const OPS = Object.freeze([
  { name: 'add_model', batchable: true, target: 'model', action: 'add' },
  { name: 'update_model', batchable: true, target: 'model', action: 'update' },
  { name: 'remove_model', batchable: true, target: 'model', action: 'remove' },
  { name: 'add_light', batchable: true, target: 'light', action: 'add' },
  { name: 'update_light', batchable: true, target: 'light', action: 'update' },
  { name: 'remove_light', batchable: true, target: 'light', action: 'remove' },
  { name: 'set_sun', batchable: true, target: 'sun', action: 'set' },
  { name: 'set_ambient', batchable: true, target: 'ambient', action: 'set' },
  { name: 'set_level', batchable: true, target: 'level', action: 'set' },
  { name: 'add_sprite', batchable: true, target: 'sprite', action: 'add' },
  { name: 'update_sprite', batchable: true, target: 'sprite', action: 'update' },
  { name: 'remove_sprite', batchable: true, target: 'sprite', action: 'remove' },
  { name: 'group', batchable: true, target: 'group', action: 'set' },
  { name: 'load_level', batchable: false, target: null, action: null },
  { name: 'save_level', batchable: false, target: null, action: null },
  { name: 'undo', batchable: false, target: null, action: null },
  { name: 'redo', batchable: false, target: null, action: null },
  { name: 'restore', batchable: false, target: null, action: null },
  { name: 'batch', batchable: false, target: null, action: null },
]);

const BY_NAME = new Map(OPS.map((o) => [o.name, o]));

// The entry of the op `name`, or null for a name the server does not know.
export function opInfo(name) {
  return BY_NAME.get(name) || null;
}

// The op that sets fields of `target` ("model", "sun", ...): an update, or
// set_sun and set_ambient.
export function updateOpName(target) {
  return OPS.find((o) => o.target === target && (o.action === 'update' || o.action === 'set'))?.name || null;
}
