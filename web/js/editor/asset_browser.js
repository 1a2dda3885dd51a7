// The asset browser of the panel's Add section, for the page's lifetime: a
// grid of the levels folder's models and images (GET /api/assets), each
// with its thumbnail (GET /api/assets/thumbnail), name, triangle count and
// size; a search box and the kinds (models, textures, sprite images); the
// chosen asset added at the centre of the view, replaced or deleted; and
// tiles dragged onto the view (view_drop.js places them).

import { fetchThumbnail } from '../net/api.js';
import { el } from '../ui/fields.js';
import { keyIs } from '../ui/keys.js';

// The data type a dragged tile carries: the asset's path and its kind.
export const ASSET_DRAG_TYPE = 'application/x-roomcast-asset';

const KINDS = [
  { id: 'models', label: 'Models' },
  { id: 'textures', label: 'Textures' },
  { id: 'sprites', label: 'Sprite images' },
];

// What `kind` shows of the listing: sprites take PNGs only (add_sprite).
export function assetsOfKind(assets, kind) {
  if (kind === 'models') return assets.models;
  if (kind === 'sprites') return assets.textures.filter((p) => /\.png$/i.test(p));
  return assets.textures;
}

export function formatBytes(n) {
  if (!Number.isFinite(n)) return '';
  if (n < 1024) return `${n} B`;
  if (n < 1024 * 1024) return `${(n / 1024).toFixed(1)} KiB`;
  return `${(n / 1024 / 1024).toFixed(1)} MiB`;
}

const baseName = (p) => p.slice(p.lastIndexOf('/') + 1);
const isUpload = (p) => p.startsWith('assets/uploads/') && !p.slice('assets/uploads/'.length).includes('/');

export class AssetBrowser {
  // elements: {root (the browser's box)}; token(): the link's token;
  // actions: {add(kind, asset), replace(asset, file), remove(asset)}, each
  // resolving when done (remove rejects with the server's refusal).
  constructor({ elements, token, actions }) {
    this.token_ = token;
    this.actions_ = actions;
    this.kind_ = 'models';
    this.chosen_ = null;
    this.assets_ = { models: [], textures: [], bytes: {}, triangles: {} };
    this.thumbs_ = new Map(); // path -> {url, triangles, error}
    this.build_(elements.root);
  }

  build_(root) {
    this.search_ = el('input', { type: 'search', placeholder: 'search assets', 'aria-label': 'search the assets' });
    this.search_.addEventListener('input', () => this.render_());
    this.tabs_ = KINDS.map((k) => {
      const b = el('button', { type: 'button', textContent: k.label, 'aria-pressed': String(k.id === this.kind_) });
      b.dataset.kind = k.id;
      b.addEventListener('click', () => this.setKind(k.id));
      return b;
    });
    this.grid_ = el('div', { class: 'asset-grid', role: 'listbox', 'aria-label': 'assets', tabindex: '0' });
    this.grid_.addEventListener('keydown', (e) => this.onKey_(e));
    this.grid_.addEventListener('focus', () => {
      if (!this.chosen_) this.choose_(this.visible_()[0] ?? null, true);
    });
    this.addButton_ = el('button', { type: 'button', textContent: 'Add', title: 'Add the chosen asset where the centre of the view points (Enter)' });
    this.addButton_.addEventListener('click', () => this.addChosen_());
    this.replaceInput_ = el('input', { type: 'file', accept: '.obj,.glb,.gltf,.png,.jpg,.jpeg', 'aria-label': 'replace the chosen asset with a file' });
    this.replaceInput_.addEventListener('change', () => this.replaceChosen_());
    this.replaceLabel_ = el('label', { class: 'file-button', textContent: 'Replace…', title: 'Replace the chosen upload with a file of the same kind; its users see the new one' });
    this.replaceLabel_.append(this.replaceInput_);
    this.deleteButton_ = el('button', { type: 'button', class: 'danger', textContent: 'Delete', title: 'Delete the chosen upload (Delete)' });
    this.deleteButton_.addEventListener('click', () => this.removeChosen_());
    this.status_ = el('p', { class: 'note asset-status', role: 'status' });
    root.replaceChildren(
      el('div', { class: 'toolbar asset-kinds', role: 'group', 'aria-label': 'asset kinds' }, ...this.tabs_),
      this.search_, this.grid_,
      el('div', { class: 'toolbar' }, this.addButton_, this.replaceLabel_, this.deleteButton_),
      this.status_,
    );
    this.syncButtons_();
  }

  // The listing read again (Library.refresh): the grid shows it, and the
  // thumbnails of files that changed are asked for again.
  show(assets, { changed = [] } = {}) {
    this.assets_ = assets;
    for (const p of changed) this.dropThumb_(p);
    const all = new Set([...assets.models, ...assets.textures]);
    for (const p of [...this.thumbs_.keys()]) if (!all.has(p)) this.dropThumb_(p);
    if (this.chosen_ && !all.has(this.chosen_)) this.chosen_ = null;
    this.render_();
  }

  setKind(kind) {
    this.kind_ = kind;
    for (const b of this.tabs_) b.setAttribute('aria-pressed', String(b.dataset.kind === kind));
    this.render_();
  }

  // Makes `path` the chosen tile, showing its kind (after an upload).
  reveal(path) {
    if (this.assets_.models.includes(path)) this.setKind('models');
    else if (!assetsOfKind(this.assets_, this.kind_).includes(path)) this.setKind('textures');
    this.choose_(path, false);
  }

  visible_() {
    const q = this.search_.value.trim().toLowerCase();
    return assetsOfKind(this.assets_, this.kind_).filter((p) => !q || p.toLowerCase().includes(q));
  }

  render_() {
    const paths = this.visible_();
    this.grid_.replaceChildren(...paths.map((p) => this.tile_(p)));
    if (!paths.length) this.grid_.append(el('p', { class: 'note', textContent: this.search_.value ? 'no asset matches' : 'none yet: upload some' }));
    this.syncButtons_();
  }

  tile_(path) {
    const tile = el('div', { class: 'asset-tile', role: 'option', draggable: 'true', title: path,
      'aria-selected': String(path === this.chosen_) });
    tile.dataset.asset = path;
    const img = el('img', { alt: '', width: '64', height: '64' });
    const meta = el('span', { class: 'asset-meta' });
    tile.append(img, el('span', { class: 'asset-name', textContent: baseName(path) }), meta);
    this.fillTile_(tile, path);
    tile.addEventListener('click', () => this.choose_(path, true));
    tile.addEventListener('dblclick', () => this.addChosen_());
    tile.addEventListener('dragstart', (e) => {
      this.choose_(path, false);
      const kind = this.assets_.models.includes(path) ? 'model' : 'sprite';
      e.dataTransfer.setData(ASSET_DRAG_TYPE, JSON.stringify({ asset: path, kind }));
      e.dataTransfer.setData('text/plain', path);
      e.dataTransfer.effectAllowed = 'copy';
    });
    return tile;
  }

  // The thumbnail and the figures: asked for once per listing of the file.
  async fillTile_(tile, path) {
    const meta = tile.querySelector('.asset-meta');
    const img = tile.querySelector('img');
    const figures = (t) => {
      const tris = t?.triangles ?? this.assets_.triangles[path];
      const parts = [Number.isFinite(tris) ? `${tris.toLocaleString('en')} tris` : null, formatBytes(this.assets_.bytes[path])];
      meta.textContent = parts.filter(Boolean).join(' · ');
      tile.setAttribute('aria-label', `${baseName(path)}, ${meta.textContent}`);
    };
    figures(this.thumbs_.get(path));
    let thumb = this.thumbs_.get(path);
    if (!thumb) {
      thumb = { pending: this.loadThumb_(path) };
      this.thumbs_.set(path, thumb);
    }
    await thumb.pending;
    if (thumb.url) img.src = thumb.url;
    if (thumb.error) {
      tile.classList.add('broken');
      img.alt = 'no thumbnail';
      tile.title = `${path}: ${thumb.error}`;
    }
    figures(thumb);
  }

  async loadThumb_(path) {
    try {
      const { blob, triangles } = await fetchThumbnail(path, this.token_());
      const t = this.thumbs_.get(path);
      if (!t) return;
      t.url = URL.createObjectURL(blob);
      t.triangles = triangles;
    } catch (e) {
      const t = this.thumbs_.get(path);
      if (t) t.error = e.message;
    }
  }

  dropThumb_(path) {
    const t = this.thumbs_.get(path);
    if (t?.url) URL.revokeObjectURL(t.url);
    this.thumbs_.delete(path);
  }

  choose_(path, focus) {
    this.chosen_ = path;
    for (const t of this.grid_.querySelectorAll('.asset-tile')) {
      const on = t.dataset.asset === path;
      t.setAttribute('aria-selected', String(on));
      if (on) t.scrollIntoView({ block: 'nearest' });
    }
    if (focus) this.grid_.focus({ preventScroll: true });
    this.syncButtons_();
  }

  syncButtons_() {
    const p = this.chosen_;
    const upload = p && isUpload(p);
    this.addButton_.disabled = !p || (this.kind_ !== 'models' && !/\.png$/i.test(p) && !this.assets_.models.includes(p));
    this.deleteButton_.disabled = !upload;
    this.replaceInput_.disabled = !upload;
    this.replaceLabel_.classList.toggle('disabled', !upload);
    if (p && !upload) this.deleteButton_.title = 'Only uploads (assets/uploads/) can be replaced or deleted';
    else this.deleteButton_.title = 'Delete the chosen upload (Delete)';
  }

  // Arrows move through the grid, Enter adds, Delete deletes, Home and End
  // go to the ends. The grid keeps every key it is given (none reaches the
  // camera or the page's shortcuts while it has the focus), except Escape.
  onKey_(e) {
    if (keyIs('deselect', e)) return;
    e.stopPropagation();
    const paths = this.visible_();
    if (!paths.length) return;
    const i = Math.max(0, paths.indexOf(this.chosen_));
    if (keyIs('asset-move', e)) {
      e.preventDefault();
      const { key } = e;
      const columns = this.columns_();
      const to = { ArrowLeft: i - 1, ArrowRight: i + 1, ArrowUp: i - columns, ArrowDown: i + columns, Home: 0, End: paths.length - 1 }[key];
      this.choose_(paths[Math.min(paths.length - 1, Math.max(0, to))], true);
    } else if (keyIs('asset-add', e)) {
      e.preventDefault();
      this.addChosen_();
    } else if (keyIs('asset-delete', e)) {
      e.preventDefault();
      this.removeChosen_();
    }
  }

  columns_() {
    const tiles = [...this.grid_.querySelectorAll('.asset-tile')];
    if (tiles.length < 2) return 1;
    const top = tiles[0].offsetTop;
    const n = tiles.findIndex((t) => t.offsetTop !== top);
    return n < 0 ? tiles.length : n;
  }

  async addChosen_() {
    const p = this.chosen_;
    if (!p || this.addButton_.disabled) return;
    await this.actions_.add(this.assets_.models.includes(p) ? 'model' : 'sprite', p);
  }

  async replaceChosen_() {
    const file = this.replaceInput_.files[0];
    this.replaceInput_.value = '';
    const p = this.chosen_;
    if (!file || !p) return;
    // The upload keeps its name: the file is sent as the asset's own.
    const renamed = new File([file], baseName(p), { type: file.type });
    this.status_.textContent = `replacing ${baseName(p)}…`;
    try {
      await this.actions_.replace(p, renamed);
      this.status_.textContent = `${baseName(p)} replaced`;
    } catch (e) {
      this.status_.textContent = e.message;
    }
  }

  async removeChosen_() {
    const p = this.chosen_;
    if (!p || this.deleteButton_.disabled) return;
    this.status_.textContent = `deleting ${baseName(p)}…`;
    try {
      await this.actions_.remove(p);
      this.status_.textContent = `${baseName(p)} deleted`;
    } catch (e) {
      this.status_.textContent = e.message;
      this.status_.classList.add('bad');
      return;
    }
    this.status_.classList.remove('bad');
  }
}
