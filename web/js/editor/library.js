// The panel's "Add" section, for the page's lifetime: the models and
// textures of the levels folder (GET /api/assets) to place in the view, a
// light at the camera, and uploads of OBJ, MTL, PNG and JPEG files (picked or
// dropped), each file's result shown in words.

import { listAssets, uploadAsset, uploadOrder } from '../net/api.js';
import { el } from '../ui/fields.js';

export class Library {
  // elements: {models, textures (selects), addModel, addSprite, addLight,
  // fileInput, uploads (the result list), status}; token(): the editor token;
  // add(kind, asset): places a model or sprite; addLight(); changed():
  // called after the lists were read again.
  constructor({ elements, token, add, addLight, changed }) {
    this.e_ = elements;
    this.token_ = token;
    this.changed_ = changed || (() => {});
    this.uploading_ = false;
    this.assets = { models: [], textures: [], textured: [], textureImages: {} };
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
  async refresh(prefer = {}) {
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
    this.changed_();
  }

  // Uploads files one after the other, material libraries first, then
  // textures, then models (an OBJ is checked against its MTL, a .gltf
  // against its .bin and images, which must be there already). Every file gets a line saying how it went.
  async upload(files) {
    if (this.uploading_) {
      this.e_.status.textContent = 'An upload is still running; drop the files again when it is done.';
      return;
    }
    this.uploading_ = true;
    const list = this.e_.uploads;
    list.replaceChildren();
    const prefer = {};
    try {
      for (const file of uploadOrder(files)) {
        const line = el('li', { class: 'upload pending', textContent: `${file.name}: uploading…` });
        list.append(line);
        try {
          const { asset, warnings } = await uploadAsset(file, this.token_());
          line.className = 'upload ok';
          line.textContent = `${file.name}: stored as ${asset}`;
          for (const w of warnings) line.append(el('div', { class: 'upload-warning', textContent: `warning: ${w}` }));
          if (/\.(obj|glb|gltf)$/i.test(asset ?? '')) prefer.model = asset;
          if (asset?.endsWith('.png')) prefer.texture = asset;
        } catch (e) {
          line.className = 'upload failed';
          // The server's message usually names the file already.
          line.textContent = e.message.startsWith(`${file.name}:`) ? e.message : `${file.name}: ${e.message}`;
          line.title = e.code || '';
        }
      }
    } finally {
      this.uploading_ = false;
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
