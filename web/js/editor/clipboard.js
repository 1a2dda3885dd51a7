// Copy and paste of the selection, for the page's lifetime: Ctrl+C puts the
// selected objects on the system clipboard as JSON (their fields, assets and
// textures by their path in the levels folder, no ids), Ctrl+V adds them to
// this session, whichever tab or session they came from, at the surface
// under the pointer, their layout relative to each other kept, as one batch
// (one undo). It uses the `copy` and `paste` events' clipboardData, which
// the browser hands to the page for the key press itself, so no permission
// is asked for; a paste the server refuses (an asset this levels folder
// lacks) is shown naming the asset.

import { kindOf } from './scene.js';
import { pointAhead } from '../input/picker.js';
import { regroup } from './groups.js';

// What the clipboard's text starts as, so that a paste of other text is
// passed over.
export const CLIPBOARD_FORMAT = 'roomcast-objects';
const KINDS = new Set(['model', 'light', 'sprite']);
const round3 = (v) => Math.round(v * 1000) / 1000 || 0;

// The clipboard's JSON of `objects` ([kind, object]).
export function clipboardText(objects) {
  const items = objects.map(([kind, o]) => {
    const { id: _id, ...fields } = o;
    return { kind, ...fields };
  });
  return JSON.stringify({ format: CLIPBOARD_FORMAT, version: 1, objects: items });
}

// The objects of a clipboard text ([{kind, ...fields}]), or null when the
// text is not ours.
export function readClipboard(text) {
  let data;
  try {
    data = JSON.parse(text);
  } catch (e) {
    return null;
  }
  if (data?.format !== CLIPBOARD_FORMAT || !Array.isArray(data.objects)) return null;
  const objects = data.objects.filter((o) => o && KINDS.has(o.kind) && Array.isArray(o.position));
  return objects.length ? objects : null;
}

// Where the copied layout is anchored: the middle of their positions across,
// the lowest of them up, so a pile lands standing on the surface.
export function anchorOf(objects) {
  const ps = objects.map((o) => o.position);
  const mid = (i) => (Math.min(...ps.map((p) => p[i])) + Math.max(...ps.map((p) => p[i]))) / 2;
  return [mid(0), Math.min(...ps.map((p) => p[1])), mid(2)];
}

// The add ops of `objects` moved so that their anchor is at `at`.
export function pasteOps(objects, at, takenGroups) {
  const anchor = anchorOf(objects);
  const offset = at.map((v, i) => v - anchor[i]);
  const shift = (p) => (Array.isArray(p) ? p.map((v, i) => round3(v + offset[i])) : p);
  const ops = objects.map(({ kind, ...fields }) => {
    const op = { op: `add_${kind}`, ...fields, position: shift(fields.position) };
    if (kind === 'sprite' && Array.isArray(fields.target)) op.target = shift(fields.target);
    return op;
  });
  return regroup(ops, takenGroups);
}

export class Clipboard {
  // active(): an editor in constructor mode, the keyboard not in a text
  // box; selection(): the selected object ids; scene: the SceneStore;
  // picker: the page's Picker; canvas: the view; camera(): the camera;
  // edit(op, origin): sends an edit; groups: Groups; select(ids): selects;
  // notices: the page's.
  constructor({ active, selection, scene, picker, canvas, camera, edit, groups, select, notices }) {
    Object.assign(this, { active_: active, selection_: selection, scene_: scene, picker_: picker,
      camera_: camera, edit_: edit, groups_: groups, select_: select, notices_: notices });
    this.pointer_ = null; // the last pointer event over the view
    canvas.addEventListener('pointermove', (e) => { this.pointer_ = e; });
    canvas.addEventListener('pointerleave', () => { this.pointer_ = null; });
    document.addEventListener('copy', (e) => this.onCopy_(e));
    document.addEventListener('paste', (e) => this.onPaste_(e));
  }

  onCopy_(e) {
    if (!this.active_()) return;
    const objects = this.selection_().map((id) => [kindOf(id), this.scene_.find(id)])
      .filter(([kind, o]) => KINDS.has(kind) && o);
    if (!objects.length) return;
    e.preventDefault();
    e.clipboardData.setData('text/plain', clipboardText(objects));
    this.notices_.show(`Copied ${objects.length} object${objects.length > 1 ? 's' : ''}.`);
  }

  onPaste_(e) {
    if (!this.active_()) return;
    const objects = readClipboard(e.clipboardData?.getData('text/plain') ?? '');
    if (!objects) return;
    e.preventDefault();
    this.paste(objects);
  }

  // Adds `objects` (the clipboard's) at the surface under the pointer (the
  // centre of the view when the pointer is not over it; a point ahead of
  // the camera over background), then selects them.
  async paste(objects) {
    try {
      const at = await this.landing_();
      const ops = pasteOps(objects, at, this.groups_.names());
      const applied = await this.edit_({ op: 'batch', ops }, 'paste');
      this.select_(applied.op.ops.map((m) => m.id));
    } catch (err) {
      // The refusal (it names the asset) is shown by the editor's onSettled_.
    }
  }

  async landing_() {
    const pixel = (this.pointer_ && this.picker_.pixelAt(this.pointer_)) || this.picker_.centre();
    if (pixel) {
      const picked = await this.picker_.pick(pixel, 'paste');
      if (Array.isArray(picked.position)) return picked.position.map(round3);
    }
    const camera = this.camera_();
    return camera ? pointAhead(camera) : [0, 0, 0];
  }
}
