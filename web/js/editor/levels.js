// The panel's "Level" section, for the page's lifetime: load a level (or
// an OBJ as a whole level), save the scene, under its name or a new one,
// start a new level (new_level.js) saved under the name typed, and the
// marker of changes not saved to the level file, which every page shows.
// Nothing is lost without asking: a load asks first when others are in the
// session (naming who will be moved) or the level has unsaved changes, and
// a save as the name of another level asks before replacing it.

import { listLevels } from '../net/api.js';
import { el } from '../ui/fields.js';
import { keyIs } from '../ui/keys.js';
import { MAX_BATCH_OPS, floorAsset, newLevelOps } from './new_level.js';

// A level name as save_level, load_level and the level list take it: 1..64 of
// A-Z a-z 0-9 _ -, optionally with ".json". The server's rule is
// level_name_of in level/names.cpp: keep the two in step.
export const LEVEL_NAME = /^[A-Za-z0-9_-]{1,64}(\.json)?$/;

// What a load would cost, in words, or '' when it costs nothing: who is
// moved to the new level's spawn, and whether unsaved changes are lost.
export function loadWarning(level, others, unsaved) {
  const parts = [];
  if (others.length) parts.push(`everyone in the session is moved to its spawn: ${others.join(', ')}`);
  if (unsaved) parts.push('the changes not saved to the level file are lost');
  if (!parts.length) return '';
  return `Load ${level}? It replaces the level for everyone; ${parts.join(', and ')}. Every undo history is cleared.`;
}

export class Levels {
  // elements: {select, load, save, saveAs, name, status, newLevel, unsaved
  // (the marker)}; edit(op, origin) sends an edit; feedback: the page's
  // Feedback; objAssets(): OBJ paths that can be loaded as a level; token():
  // the link's token, for the list; scene: the page's SceneStore; others():
  // the names of the other participants; ask(text): whether the user agrees
  // (window.confirm); notices: the page's Notices.
  constructor({ elements, edit, feedback, objAssets, token, scene, others, ask, notices }) {
    this.notices_ = notices;
    this.e_ = elements;
    this.token_ = token;
    this.objAssets_ = objAssets;
    this.edit_ = edit;
    this.feedback_ = feedback;
    this.scene_ = scene;
    this.others_ = others;
    this.ask_ = ask;
    this.unsaved = false;
    const { select, load, save, saveAs, name } = elements;
    elements.newLevel.addEventListener('click', () => this.newLevel());
    load.addEventListener('click', () => { if (select.value) this.load(select.value); });
    save.addEventListener('click', () => edit({ op: 'save_level' }, 'level.save'));
    saveAs.addEventListener('click', () => this.saveAs());
    name.addEventListener('keydown', (e) => { if (keyIs('text-done', e)) this.saveAs(); });
  }

  // welcome and every applied message say whether the level differs from its file.
  follow(message) {
    if (typeof message.unsaved !== 'boolean') return;
    this.unsaved = message.unsaved;
    this.e_.unsaved.hidden = !this.unsaved;
  }

  // Everyone is told of a save or a load; who: " by Ann (c2)" or ''.
  announce(op, who, constructing) {
    if (op.op === 'save_level') {
      this.notices_.show(`saved as ${op.level ?? 'the level'}${who}`);
      if (constructing) this.refresh();
    } else if (op.op === 'load_level') {
      this.notices_.show(`loaded ${op.level ?? 'a level'}${who}`);
    }
  }

  load(level) {
    const warning = loadWarning(level, this.others_(), this.unsaved);
    if (warning && !this.ask_(warning)) return;
    this.edit_({ op: 'load_level', level }, 'level.load');
  }

  // Save as the name typed; a name another level has is replaced only when
  // the user says so.
  async saveAs() {
    const origin = 'level.save-as';
    const level = this.e_.name.value.trim();
    if (!LEVEL_NAME.test(level)) {
      this.feedback_.set(origin, 'a level name is 1 to 64 of A-Z, a-z, 0-9, _ and -');
      return;
    }
    this.feedback_.clear(origin);
    await this.saveNamed_(level, origin);
  }

  async saveNamed_(level, origin) {
    try {
      await this.edit_({ op: 'save_level', level }, origin);
    } catch (err) {
      if (err.code !== 'exists' || !this.ask_(`A level named ${level} exists. Replace it with this one?`)) return;
      await this.edit_({ op: 'save_level', level, overwrite: true }, origin).catch(() => {});
    }
  }

  // Empties the level for a floor, a light and the sun (one undoable
  // batch), then saves it as the name typed, so that Save never writes the
  // new level over the file the old one came from.
  async newLevel() {
    const origin = 'level.new';
    const level = this.e_.name.value.trim();
    if (!LEVEL_NAME.test(level)) {
      this.feedback_.set(origin, 'type the new level\'s name first (1 to 64 of A-Z, a-z, 0-9, _ and -)');
      this.e_.name.focus();
      return;
    }
    const name = level.replace(/\.json$/, '');
    const ops = newLevelOps(this.scene_.data, { name, floor: floorAsset(this.objAssets_()) });
    if (ops.length > MAX_BATCH_OPS) {
      this.feedback_.set(origin, `this level has too many objects to empty in one step (${ops.length} ops)`);
      return;
    }
    this.feedback_.clear(origin);
    try {
      await this.edit_({ op: 'batch', ops }, origin);
    } catch (e) {
      return; // shown beside the button
    }
    await this.saveNamed_(level, origin);
  }

  async refresh() {
    const { select, status } = this.e_;
    let levels;
    try {
      levels = await listLevels(this.token_());
    } catch (e) {
      status.textContent = `Could not read the level list: ${e.message}`;
      return;
    }
    status.textContent = '';
    const keep = select.value;
    const named = el('optgroup', { label: 'Levels' },
      ...levels.map((l) => el('option', { value: l.name, textContent: l.name })));
    const objs = this.objAssets_();
    const whole = el('optgroup', { label: 'An OBJ as the whole level' },
      ...objs.map((p) => el('option', { value: p, textContent: p })));
    select.replaceChildren(named, ...(objs.length ? [whole] : []));
    if ([...select.options].some((o) => o.value === keep)) select.value = keep;
    this.e_.load.disabled = select.options.length === 0;
  }
}
