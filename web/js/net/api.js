// The server's HTTP API (docs/http-api.md): the level and asset lists (with
// the link's token), and asset uploads with the editor token. The token goes
// in the Authorization header, never in a URL.

export class ApiError extends Error {
  constructor(status, code, message) {
    super(message);
    this.status = status;
    this.code = code;
  }
}

async function readJson(response) {
  let body = null;
  try {
    body = await response.json();
  } catch (e) {
    // Not JSON (a proxy's error page...): the status says enough.
  }
  if (!response.ok) {
    const err = body && body.error;
    throw new ApiError(response.status, err?.code || `http_${response.status}`,
      err?.message || `${response.status} ${response.statusText}`);
  }
  return body;
}

async function getJson(path, token) {
  let response;
  try {
    response = await fetch(path, { cache: 'no-store', headers: { Authorization: `Bearer ${token}` } });
  } catch (e) {
    throw new ApiError(0, 'network', 'the server could not be reached');
  }
  return readJson(response);
}

// [{name, file}], sorted by name.
export async function listLevels(token) {
  const body = await getJson('/api/levels', token);
  return Array.isArray(body?.levels) ? body.levels : [];
}

const objectOr = (v) => (v && typeof v === 'object' && !Array.isArray(v) ? v : {});

// {models: [path], textures: [path], textured: [model path],
//  textureImages: {model path: [image path]}, bytes: {path: size},
//  triangles: {model path: count} (those the server knows)}.
export async function listAssets(token) {
  const body = await getJson('/api/assets', token);
  const images = body?.texture_images;
  return {
    models: Array.isArray(body?.models) ? body.models : [],
    textures: Array.isArray(body?.textures) ? body.textures : [],
    textured: Array.isArray(body?.textured) ? body.textured : [],
    textureImages: images && typeof images === 'object' && !Array.isArray(images) ? images : {},
    bytes: objectOr(body?.bytes),
    triangles: objectOr(body?.triangles),
  };
}

// A glTF's buffers (.bin) go with the material libraries: a .gltf is checked against them.
const UPLOAD_RANK = { mtl: 0, bin: 0, png: 1, jpg: 1, jpeg: 1, obj: 2, glb: 2, gltf: 2 };

export function extensionOf(name) {
  const dot = name.lastIndexOf('.');
  return dot < 0 ? '' : name.slice(dot + 1).toLowerCase();
}

// Files in the order the server can check them: an OBJ's material library
// must be there before the OBJ, and its textures before the library is used.
// Files of other types keep their place at the end (the server refuses them
// with a message, which is shown like any other).
export function uploadOrder(files) {
  const rank = (f) => UPLOAD_RANK[extensionOf(f.name)] ?? 3;
  return [...files].map((f, i) => ({ f, i }))
    .sort((a, b) => rank(a.f) - rank(b.f) || a.i - b.i)
    .map(({ f }) => f);
}

// Uploads one file (a File or Blob with a name). Resolves with
// {asset, warnings}; rejects with an ApiError carrying the server's message.
export async function uploadAsset(file, token) {
  let response;
  try {
    response = await fetch(`/api/assets?name=${encodeURIComponent(file.name)}`, {
      method: 'POST',
      headers: { Authorization: `Bearer ${token}`, 'Content-Type': 'application/octet-stream' },
      body: file,
    });
  } catch (e) {
    throw new ApiError(0, 'network', 'the server could not be reached');
  }
  const body = await readJson(response);
  return { asset: body?.asset, warnings: Array.isArray(body?.warnings) ? body.warnings : [] };
}

// The admin's routes (docs/http-api.md "GET and POST /api/sessions"), with
// the server's admin token. [{session, node, level, participants, people,
// editor_link, viewer_link}].
export async function listSessions(adminToken) {
  const body = await getJson('/api/sessions', adminToken);
  return Array.isArray(body?.sessions) ? body.sessions : [];
}

// Makes a session on `level`, named `session` (or after the level when
// empty). Resolves with the new session as the list gives it.
export async function createSession(adminToken, level, session = '') {
  const query = session ? `?session=${encodeURIComponent(session)}` : '';
  let response;
  try {
    response = await fetch(`/api/sessions${query}`, {
      method: 'POST',
      headers: { Authorization: `Bearer ${adminToken}`, 'Content-Type': 'application/json' },
      body: JSON.stringify({ level }),
    });
  } catch (e) {
    throw new ApiError(0, 'network', 'the server could not be reached');
  }
  return readJson(response);
}

// Sends one file as POST (a new upload) or PUT (replacing the upload of the
// same name) through XMLHttpRequest, whose upload events report the bytes
// sent (fetch has none): onProgress(sent, total). Resolves and rejects as
// uploadAsset.
export function sendAsset(file, token, { method = 'POST', onProgress = () => {} } = {}) {
  return new Promise((resolve, reject) => {
    const xhr = new XMLHttpRequest();
    xhr.open(method, `/api/assets?name=${encodeURIComponent(file.name)}`);
    xhr.setRequestHeader('Authorization', `Bearer ${token}`);
    xhr.setRequestHeader('Content-Type', 'application/octet-stream');
    xhr.upload.addEventListener('progress', (e) => onProgress(e.loaded, e.lengthComputable ? e.total : file.size));
    xhr.addEventListener('error', () => reject(new ApiError(0, 'network', 'the server could not be reached')));
    xhr.addEventListener('load', () => {
      let body = null;
      try {
        body = JSON.parse(xhr.responseText);
      } catch (e) {
        // Not JSON: the status says enough.
      }
      if (xhr.status < 200 || xhr.status >= 300) {
        const err = body && body.error;
        reject(new ApiError(xhr.status, err?.code || `http_${xhr.status}`, err?.message || `${xhr.status} ${xhr.statusText}`));
        return;
      }
      onProgress(file.size, file.size);
      resolve({ asset: body?.asset, warnings: Array.isArray(body?.warnings) ? body.warnings : [] });
    });
    xhr.send(file);
  });
}

// Deletes an uploaded file (its name under assets/uploads/). Rejects with
// the server's message, which names the level and session using it.
export async function deleteAsset(name, token) {
  let response;
  try {
    response = await fetch(`/api/assets?name=${encodeURIComponent(name)}`, {
      method: 'DELETE', headers: { Authorization: `Bearer ${token}` },
    });
  } catch (e) {
    throw new ApiError(0, 'network', 'the server could not be reached');
  }
  return readJson(response);
}

// An asset's thumbnail (GET /api/assets/thumbnail): resolves with {blob,
// triangles (a model's, else null)}; rejects with an ApiError. Revalidated
// against the server's ETag each time, so a replaced file shows its new one.
export async function fetchThumbnail(path, token) {
  let response;
  try {
    response = await fetch(`/api/assets/thumbnail?path=${encodeURIComponent(path)}`, {
      cache: 'no-cache', headers: { Authorization: `Bearer ${token}` },
    });
  } catch (e) {
    throw new ApiError(0, 'network', 'the server could not be reached');
  }
  if (!response.ok) await readJson(response);
  const triangles = response.headers.get('X-Triangles');
  return { blob: await response.blob(), triangles: triangles === null ? null : Number(triangles) };
}
