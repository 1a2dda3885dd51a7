// Every key and mouse action of the page, in one table: the handlers match
// key events with keyIs(id, e), the help sheet (input/help.js) and the hint
// line list the entries, so the two cannot drift apart. A handler that
// compares key names itself, or asks for an id the table lacks, fails
// tests/browser/help.test.mjs.
//
// An entry: id; modes it works in ('walk', 'construct', 'text': in a text
// box); keys, as the sheet writes them; does, in words; hint: shown on the
// hint line (or {walk, fly}: its words while walking and flying); match: what keyIs accepts, one spec or a list of them. A spec
// gives `code` (KeyboardEvent.code) or `key` (KeyboardEvent.key), each a
// name or a list, and `ctrl` (Ctrl or Cmd held), `shift`, `alt`: true
// (held), false (not held; the default for ctrl and alt) or null (either;
// the default for shift). Mouse actions have no match: they are listed only.

const BOTH = ['walk', 'construct'];

export const KEY_TABLE = Object.freeze([
  // Moving and looking: the server integrates these codes (docs/protocol.md).
  { id: 'move', modes: BOTH, keys: 'W A S D', does: 'walk or fly forward, left, back, right (in constructor mode W only while right-dragging)', hint: 'WASD: move',
    match: { code: ['KeyW', 'KeyA', 'KeyS', 'KeyD'], shift: null } },
  { id: 'turn', modes: BOTH, keys: 'arrows, I J K L', does: 'look up, left, down, right', hint: 'arrows or IJKL: turn',
    match: { code: ['ArrowUp', 'ArrowDown', 'ArrowLeft', 'ArrowRight', 'KeyI', 'KeyJ', 'KeyK', 'KeyL'], shift: null } },
  { id: 'up-down', modes: BOTH, keys: 'Space, C', does: 'jump (walking); up and down (flying)',
    hint: { walk: 'Space: jump', fly: 'Space / C: up, down' },
    match: { code: ['Space', 'KeyC'], shift: null } },
  { id: 'run', modes: BOTH, keys: 'Shift', does: 'run while held', hint: 'Shift: run',
    match: { code: ['ShiftLeft', 'ShiftRight'], shift: null } },
  { id: 'fly', modes: ['walk'], keys: 'F', does: 'fly through walls, or walk again', hint: { walk: 'F: fly', fly: 'F: walk' },
    match: { code: 'KeyF', shift: false } },
  { id: 'fly-shifted', modes: ['construct'], keys: 'Shift+F', does: 'fly, or walk again (F frames here)',
    match: { code: 'KeyF', shift: true } },
  { id: 'mouse-look', modes: ['walk'], keys: 'click the view', does: 'mouse look (Esc frees the mouse)' },
  // Building.
  { id: 'select', modes: ['construct'], keys: 'click', does: 'select what is under the pointer (Shift, Ctrl: add or take out)', hint: 'click: select' },
  { id: 'box-select', modes: ['construct'], keys: 'drag', does: 'select everything in the rectangle' },
  { id: 'drag-handle', modes: ['construct'], keys: 'drag a handle', does: 'move, rotate or scale (Ctrl: snap)' },
  { id: 'handle-move', modes: ['construct'], keys: 'W', does: 'move handles', hint: 'W/E/R: handles', match: { code: 'KeyW', shift: null } },
  { id: 'handle-rotate', modes: ['construct'], keys: 'E', does: 'rotate handles', match: { code: 'KeyE', shift: null } },
  { id: 'handle-scale', modes: ['construct'], keys: 'R', does: 'scale handles', match: { code: 'KeyR', shift: null } },
  { id: 'drag-cancel', modes: ['construct'], keys: 'Esc while dragging', does: 'put the objects back', match: { key: 'Escape', shift: null } },
  { id: 'right-look', modes: ['construct'], keys: 'right-drag', does: 'look around' },
  { id: 'orbit', modes: ['construct'], keys: 'Alt+drag', does: 'orbit about the selection (or the point under the pointer)', hint: 'Alt+drag: orbit' },
  { id: 'pan', modes: ['construct'], keys: 'middle-drag', does: 'pan' },
  { id: 'zoom', modes: ['construct'], keys: 'wheel', does: 'zoom toward the pointer' },
  { id: 'frame', modes: ['construct'], keys: 'F', does: 'frame the selection (everything when nothing is selected)', hint: 'F: frame',
    match: { code: 'KeyF', shift: false } },
  { id: 'undo', modes: BOTH, keys: 'Ctrl+Z', does: 'undo your last edit', hint: 'Ctrl+Z: undo',
    match: { code: 'KeyZ', ctrl: true, shift: false } },
  { id: 'redo', modes: BOTH, keys: 'Ctrl+Shift+Z, Ctrl+Y', does: 'redo',
    match: [{ code: 'KeyZ', ctrl: true, shift: true }, { code: 'KeyY', ctrl: true }] },
  { id: 'duplicate', modes: ['construct'], keys: 'Ctrl+D', does: 'duplicate the selection one grid step to the right', hint: 'Ctrl+D: duplicate',
    match: { code: 'KeyD', ctrl: true, shift: false } },
  // Copy and paste come as the browser's copy and paste events (the
  // system clipboard's, editor/clipboard.js), not as keys: listed only.
  { id: 'copy', modes: ['construct'], keys: 'Ctrl+C', does: 'copy the selection (to other tabs and sessions too)' },
  { id: 'paste', modes: ['construct'], keys: 'Ctrl+V', does: 'paste at the surface under the pointer (one undo)', hint: 'Ctrl+C / V: copy, paste' },
  { id: 'group', modes: ['construct'], keys: 'Ctrl+G', does: 'group the selection (a click then selects the whole group)',
    match: { code: 'KeyG', ctrl: true, shift: false } },
  { id: 'ungroup', modes: ['construct'], keys: 'Ctrl+Shift+G', does: 'ungroup the selection\'s groups',
    match: { code: 'KeyG', ctrl: true, shift: true } },
  { id: 'hide', modes: ['construct'], keys: 'H', does: 'hide the selection in your view only, or show it again',
    match: { code: 'KeyH', shift: false } },
  { id: 'show-all', modes: ['construct'], keys: 'Alt+H', does: 'show everything you hid', match: { code: 'KeyH', alt: true, shift: false } },
  { id: 'freeze', modes: ['construct'], keys: 'Ctrl+Shift+F', does: 'freeze the selection (clicks in the view pass through it) or unfreeze it',
    match: { code: 'KeyF', ctrl: true, shift: true } },
  { id: 'delete', modes: ['construct'], keys: 'Delete', does: 'delete the selection', hint: 'Del: delete', match: { key: 'Delete', shift: null } },
  { id: 'rename', modes: ['construct'], keys: 'F2, double-click in the outliner', does: 'rename the selected object', match: { key: 'F2' } },
  { id: 'deselect', modes: ['construct'], keys: 'Esc', does: 'cancel Pick in view, else select nothing', hint: 'Esc: deselect',
    match: { key: 'Escape', shift: null } },
  { id: 'mode', modes: BOTH, keys: 'Tab', does: 'switch between walking and building (editors)', hint: 'Tab: walk / build',
    match: { key: 'Tab', shift: null } },
  { id: 'help', modes: BOTH, keys: '?', does: 'this sheet of keys', hint: '?: all keys', match: { key: '?' } },
  // In the asset browser's grid (editor/asset_browser.js), which keeps the keys it is given.
  { id: 'asset-move', modes: ['construct'], keys: 'arrows, Home, End in the asset browser', does: 'choose another asset (up and down by a row, or the first and last)',
    match: { key: ['ArrowLeft', 'ArrowRight', 'ArrowUp', 'ArrowDown', 'Home', 'End'], shift: null } },
  { id: 'asset-add', modes: ['construct'], keys: 'Enter in the asset browser, double-click', does: 'add the chosen asset where the centre of the view points',
    match: { key: 'Enter', shift: null } },
  { id: 'asset-delete', modes: ['construct'], keys: 'Delete in the asset browser', does: 'delete the chosen upload', match: { key: 'Delete', shift: null } },
  { id: 'asset-drop', modes: ['construct'], keys: 'drag an asset onto the view', does: 'place it where the pointer meets the scene (a marker shows where first)' },
  // In a text box the keys are the box's.
  { id: 'text-done', modes: ['text'], keys: 'Enter', does: 'send the value', match: { key: 'Enter', shift: null } },
  { id: 'text-revert', modes: ['text'], keys: 'Esc', does: 'put back the value from before', match: { key: 'Escape', shift: null } },
  { id: 'number-up', modes: ['text'], keys: 'Up (Shift: ×10, Alt: ÷10)', does: 'a number up by its step',
    match: { key: 'ArrowUp', shift: null, alt: null } },
  { id: 'number-down', modes: ['text'], keys: 'Down (Shift: ×10, Alt: ÷10)', does: 'a number down by its step',
    match: { key: 'ArrowDown', shift: null, alt: null } },
  { id: 'scrub', modes: ['text'], keys: 'drag a field\'s label', does: 'change its number (Shift: ×10, Alt: ÷10)' },
]);

const BY_ID = new Map(KEY_TABLE.map((b) => [b.id, b]));

const listed = (want, have) => (Array.isArray(want) ? want.includes(have) : want === have);
const held = (want, is) => want === null || want === undefined ? true : want === is;

function specMatches(spec, e) {
  if (spec.code !== undefined && !listed(spec.code, e.code)) return false;
  if (spec.key !== undefined && !listed(spec.key, e.key)) return false;
  const ctrl = Boolean(e.ctrlKey || e.metaKey);
  if (ctrl !== Boolean(spec.ctrl)) return false;
  if (spec.alt !== null && Boolean(e.altKey) !== Boolean(spec.alt)) return false;
  return held(spec.shift, Boolean(e.shiftKey));
}

// Whether the key event `e` is the table's entry `id`; an id the table
// lacks is a mistake in the page, so it throws.
export function keyIs(id, e) {
  const entry = BY_ID.get(id);
  if (!entry?.match) throw new Error(`ui/keys.js has no key entry "${id}"`);
  const specs = Array.isArray(entry.match) ? entry.match : [entry.match];
  return specs.some((s) => specMatches(s, e));
}

// The KeyboardEvent.codes of entries (the movement keys the server integrates).
export function codesOf(...ids) {
  return ids.flatMap((id) => [BY_ID.get(id).match].flat().flatMap((s) => [s.code].flat()));
}

// The entries of a mode, in the table's order.
export function entriesOf(mode) {
  return KEY_TABLE.filter((b) => b.modes.includes(mode));
}

// The hint line of a mode, walking or flying: its entries marked for it.
export function hintOf(mode, movement = 'walk') {
  return entriesOf(mode).filter((b) => b.hint)
    .map((b) => (typeof b.hint === 'string' ? b.hint : b.hint[movement])).join(' · ');
}
