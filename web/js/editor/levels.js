// The panel's "Level" section, for the page's lifetime: load a level (or
// an OBJ as a whole level) and save the scene, under its name or a new one.

import { listLevels } from '../net/api.js';
import { el } from '../ui/fields.js';

// A level name as save_level, load_level and the level list take it: 1..64 of
// A-Z a-z 0-9 _ -, optionally with ".json". The server's rule is
// level_name_of in level/names.cpp: keep the two in step.
export const LEVEL_NAME = /^[A-Za-z0-9_-]{1,64}(\.json)?$/;

export class Levels {
  // elements: {select, load, save, saveAs, name, status}; edit(op, origin)
  // sends an edit; feedback: the page's Feedback; objAssets(): OBJ paths
  // that can be loaded as a level; token(): the link's token, for the list.
  constructor({ elements, edit, feedback, objAssets, token }) {
    this.e_ = elements;
    this.token_ = token;
    this.objAssets_ = objAssets;
    const { select, load, save, saveAs, name } = elements;
    load.addEventListener('click', () => {
      if (select.value) edit({ op: 'load_level', level: select.value }, 'level.load');
    });
    save.addEventListener('click', () => edit({ op: 'save_level' }, 'level.save'));
    const saveAsNamed = () => {
      const level = name.value.trim();
      if (!LEVEL_NAME.test(level)) {
        feedback.set('level.save-as', 'a level name is 1 to 64 of A-Z, a-z, 0-9, _ and -');
        return;
      }
      feedback.clear('level.save-as');
      edit({ op: 'save_level', level }, 'level.save-as');
    };
    saveAs.addEventListener('click', saveAsNamed);
    name.addEventListener('keydown', (e) => { if (e.key === 'Enter') saveAsNamed(); });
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
