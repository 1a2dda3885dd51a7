// The panel's "Add" section, for the page's lifetime: the models and
// textures of the levels folder (GET /api/assets) to place in the view, in
// the asset browser (asset_browser.js) and the plain lists, a light at the
// camera, and uploads of OBJ, glTF, MTL, PNG and JPEG files (picked or
// dropped, several at once), each file's progress and result shown.

import { deleteAsset, listAssets, sendAsset, uploadOrder } from '../net/api.js';
import { el } from '../ui/fields.js';
import { AssetBrowser } from './asset_browser.js';

export class Library {
  // elements: {models, textures (selects), addModel, addSprite, addLight,
  // fileInput, uploads (the result list), status, browser (the asset
  // browser's box)}; token(): the editor token;
  // add(kind, asset): places a model or sprite; addLight(); changed():
  // called after the lists were read again.
  constructor({ elements, token, add, addLight, changed }) {
    this.e_ = elements;
    this.token_ = token;
    this.changed_ = changed || (() => {});
    this.queue_ = Promise.resolve(); // uploads run one after the other, in the order dropped
    this.assets = { models: [], textures: [], textured: [], textureImages: {}, bytes: {}, triangles: {} };
    this.browser = new AssetBrowser({
      elements: { root: elements.browser },
      token,
      actions: {
        add: (kind, asset) => add(kind, asset),
        replace: (asset, file) => this.replace(asset, file),
        remove: (asset) => this.remove(asset),
      },
    });
    elements.addModel.addEventListener('click', () => add('model', elements.models.value));
    elements.addSprite.addEventListener('click', () => add('sprite', elements.textures.value));
    elements.addLight.addEventListener('click', () => addLight());
    elements.fileInput.addEventListener('change', () => {
      const files = [...elements.fileInput.files];
      elements.fileInput.value = '';
      if (files.length) this.upload(files);
    });
  }

  // Reads the asset lists again, keeping the chosen entries where they
  // still exist (or choosing `prefer`, a path just uploaded).
  async refresh(prefer = {}, changed = []) {
    const { models, textures, status } = this.e_;
    try {
      this.assets = await listAssets(this.token_());
      status.textContent = '';
    } catch (e) {
      status.textContent = `Could not read the asset list: ${e.message}`;
      this.changed_();
      return;
    }
    // Models whose materials have textures are marked, so one can tell them apart.
    const textured = new Set(this.assets.textured);
    fill(models, this.assets.models, prefer.model, (p) => (textured.has(p) ? `${p} (textured)` : p));
    fill(textures, this.assets.textures, prefer.texture);
    this.e_.addModel.disabled = this.assets.models.length === 0;
    this.e_.addSprite.disabled = this.assets.textures.length === 0;
    this.browser.show(this.assets, { changed });
    if (prefer.model || prefer.texture) this.browser.reveal(prefer.model || prefer.texture);
    this.changed_();
  }

  // Replaces an uploaded file with `file` (of the same name); the browser
  // shows its new thumbnail and the sessions using it the new file.
  async replace(asset, file) {
    await sendAsset(file, this.token_(), { method: 'PUT' });
    await this.refresh({}, [asset]);
  }

  // Deletes an uploaded file; rejects with the server's refusal (which names
  // the level and session using it).
  async remove(asset) {
    await deleteAsset(asset.slice(asset.lastIndexOf('/') + 1), this.token_());
    await this.refresh();
  }

  // Uploads files one after the other, material libraries first, then
  // textures, then models (an OBJ is checked against its MTL, a .gltf
  // against its .bin and images, which must be there already). Every file
  // gets a line with a bar of the bytes sent, then how it went. Files
  // dropped while others are being sent wait for them.
  upload(files) {
    const ordered = uploadOrder(files);
    for (const li of [...this.e_.uploads.children]) if (!li.classList.contains('pending')) li.remove();
    const lines = ordered.map((file) => this.uploadLine_(file));
    const run = () => this.sendAll_(ordered, lines);
    this.queue_ = this.queue_.then(run, run);
    return this.queue_;
  }

  uploadLine_(file) {
    const bar = el('progress', { max: file.size || 1, value: 0, 'aria-label': `${file.name} sent` });
    const text = el('span', { textContent: `${file.name}: waiting` });
    const line = el('li', { class: 'upload pending' }, text, bar);
    this.e_.uploads.append(line);
    return { line, bar, text };
  }

  async sendAll_(files, lines) {
    const prefer = {};
    for (const [i, file] of files.entries()) {
      const { line, bar, text } = lines[i];
      text.textContent = `${file.name}: uploading…`;
      try {
        const { asset, warnings } = await sendAsset(file, this.token_(), {
          onProgress: (sent, total) => {
            bar.max = total || 1;
            bar.value = sent;
            text.textContent = `${file.name}: ${Math.round((100 * sent) / (total || 1))}% sent`;
          },
        });
        line.className = 'upload ok';
        text.textContent = `${file.name}: stored as ${asset}`;
        for (const w of warnings) line.append(el('div', { class: 'upload-warning', textContent: `warning: ${w}` }));
        if (/\.(obj|glb|gltf)$/i.test(asset ?? '')) prefer.model = asset;
        if (asset?.endsWith('.png')) prefer.texture = asset;
      } catch (e) {
        line.className = 'upload failed';
        // The server's message usually names the file already.
        text.textContent = e.message.startsWith(`${file.name}:`) ? e.message : `${file.name}: ${e.message}`;
        line.title = e.code || '';
      }
    }
    await this.refresh(prefer);
  }
}

function fill(select, paths, prefer, label = (p) => p) {
  const keep = prefer || select.value;
  select.replaceChildren(...paths.map((p) => el('option', { value: p, textContent: label(p) })));
  if (paths.includes(keep)) select.value = keep;
  select.disabled = paths.length === 0;
}
