// Wires the page together: the connection, the viewer, input, overlay and
// constructor mode (editor.js).
//
// window.roomcast is a small read-only view of the page's state, for tests
// and for anyone poking at the console:
//   state         'connecting' | 'connected' | 'reconnecting' | 'error'
//   framesDrawn   frames drawn on the canvas since the page loaded
//   framesSkipped frames dropped unseen because a newer one had arrived
//   camera        {position: [x, y, z], yaw, pitch} of this client, or null
//   lastError     the last {"type":"error"} message from the server, or null
//   clientId      this connection's id ("c7"), role ("editor" | "viewer"),
//   role, session session name, participants (how many are in it)
//   latencyMs     the last input-to-frame latency measured
//   reconnects    how many times the page joined again after a drop
//   view          {width, height} the page asks the server to render
//   mode          'walk' | 'construct'
//   scene         the page's copy of the scene: welcome.scene with every
//                 applied op since (models, sprites, lights, sun or null,
//                 ambient, spawn, fov, background)
//   selection     the selected id ("m3", "l2", "s1", "sun", "ambient") or null
//   lastApplied   the last {"type":"applied"} message, anyone's, or null
//   opSeq         the op_seq of the scene the page shows (welcome, then applied)
//   errors        {origin: text} of the errors shown beside controls now;
//                 origins are "<id>.<field>" ("l6.power"), "add.light",
//                 "add.model", "add.sprite", "undo", "redo", "delete",
//                 "level.load", "level.save", "level.save-as", "sun.add"

import { Connection, socketUrl } from './connection.js';
import { Editor } from './editor.js';
import { Feedback } from './feedback.js';
import { Input, MOVEMENT_KEYS } from './input.js';
import { ModeSwitch } from './mode.js';
import { Notices } from './notice.js';
import { Overlay, describeError } from './overlay.js';
import { Picker } from './picker.js';
import { Requests } from './requests.js';
import { SceneStore } from './scene.js';
import { Viewer } from './viewer.js';

// After a reconnect the page puts its camera back with set_camera; presence
// sent before the server applied that still shows the spawn point, so it is
// not taken as the camera for this long unless it matches.
const RESTORE_GRACE_MS = 2000;

// The name others see: from the link (?name=, then remembered), else the
// remembered one, else "guest". Short, as the server limits it to 64 bytes.
function readName(params) {
  const fromLink = (params.get('name') || '').trim().slice(0, 32);
  let name = fromLink;
  try {
    if (fromLink) localStorage.setItem('roomcast.name', fromLink);
    else name = (localStorage.getItem('roomcast.name') || '').slice(0, 32);
  } catch (e) {
    // Storage can be disabled; the link's name or "guest" will do.
  }
  return name || 'guest';
}

function copyCamera(c) {
  if (!c || !Array.isArray(c.position) || c.position.length !== 3) return null;
  return { position: c.position.map(Number), yaw: Number(c.yaw) || 0, pitch: Number(c.pitch) || 0 };
}

function near(a, b) {
  return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]) < 0.01;
}

function main() {
  const params = new URLSearchParams(window.location.search);
  const state = {
    state: 'connecting',
    framesDrawn: 0,
    framesSkipped: 0,
    camera: null,
    lastError: null,
    clientId: null,
    role: null,
    session: null,
    participants: 0,
    latencyMs: null,
    reconnects: 0,
    view: null,
    mode: 'walk',
    lastApplied: null,
    opSeq: null,
  };
  window.roomcast = state;

  const canvas = document.getElementById('view');
  const hint = document.getElementById('hint');
  const overlay = new Overlay({ root: document.getElementById('overlay'), state });
  const notices = new Notices(document.getElementById('notices'));
  const conn = new Connection({
    url: socketUrl(),
    session: params.get('session') || 'lobby',
    token: params.get('token') || '',
    name: readName(params),
    viewSize: () => viewer.viewSize,
  });
  const viewer = new Viewer({
    canvas,
    ack: (frame, generation) => {
      if (generation === conn.generation) conn.send({ type: 'ack', frame });
    },
  });
  state.view = viewer.viewSize;
  const input = new Input({ send: (m) => conn.send(m), canvas });

  const scene = new SceneStore();
  Object.defineProperty(state, 'scene', { enumerable: true, get: () => scene.data });
  const requests = new Requests({ send: (m) => conn.send(m), clientId: () => state.clientId });
  const feedback = new Feedback();
  const picker = new Picker({ requests, canvas });
  const mode = new ModeSwitch({
    button: document.getElementById('mode'), panel: document.getElementById('panel'), hint, notices,
  });
  const editor = new Editor({
    state, scene, requests, feedback, picker, mode, canvas, notices, token: params.get('token') || '',
  });
  mode.addEventListener('change', (e) => {
    state.mode = e.detail.mode;
    input.setMode(e.detail.mode);
  });

  let restoring = null; // {position, until} while a set_camera is on its way
  let lastSeqSeen = 0;

  conn.addEventListener('state', (e) => {
    state.state = e.detail.state;
    if (e.detail.state !== 'connected') {
      viewer.reset();
      requests.reset();
    }
    overlay.connectionState(e.detail);
    // A refused hello came with its own error message, already shown; a bare
    // policy close (1008) did not.
    if (e.detail.state === 'error' && !state.lastError) {
      overlay.showError(describeError({ code: 'unauthorized', message: e.detail.error }));
    }
  });

  conn.addEventListener('bytes', (e) => overlay.bytesReceived(e.detail));
  conn.addEventListener('frame', (e) => viewer.receive(e.detail.buffer, e.detail.generation));

  conn.addEventListener('welcome', (e) => {
    const { message, reconnected } = e.detail;
    state.clientId = message.client_id;
    state.role = message.role;
    state.session = message.session;
    state.participants = Array.isArray(message.participants) ? message.participants.length : 0;
    lastSeqSeen = 0;
    if (reconnected && state.camera) {
      // Keep our place: the server put this new connection at the spawn point.
      state.reconnects += 1;
      const c = state.camera;
      conn.send({ type: 'set_camera', position: c.position, yaw: c.yaw, pitch: c.pitch });
      restoring = { position: c.position, until: performance.now() + RESTORE_GRACE_MS };
    } else {
      state.camera = copyCamera(message.camera);
    }
    if (input.held.length > 0) input.sendHeld();
    state.view = viewer.viewSize; // hello carried it
    editor.welcome(message);
  });

  conn.addEventListener('message', (e) => {
    const m = e.detail;
    switch (m.type) {
      case 'presence': {
        if (!Array.isArray(m.participants)) break;
        state.participants = m.participants.length;
        editor.presence(m.participants);
        const me = m.participants.find((p) => p && p.id === state.clientId);
        const cam = me && copyCamera(me.camera);
        if (!cam) break;
        if (restoring) {
          if (!near(cam.position, restoring.position) && performance.now() < restoring.until) break;
          restoring = null;
        }
        state.camera = cam;
        break;
      }
      case 'applied':
        editor.applied(m);
        break;
      case 'picked':
        requests.handle(m);
        break;
      case 'error':
        state.lastError = m;
        // A refused edit or pick is shown beside the control that sent it;
        // anything else goes to the overlay.
        if (requests.handle(m)) break;
        console.warn('roomcast: server error', m);
        overlay.showError(describeError(m));
        break;
      default:
        break;
    }
  });

  viewer.addEventListener('drawn', (e) => {
    const { header } = e.detail;
    let latency;
    if (header.seq > lastSeqSeen) {
      lastSeqSeen = header.seq;
      const sentAt = conn.takeSendTime(header.seq);
      if (sentAt !== undefined) {
        latency = performance.now() - sentAt;
        state.latencyMs = Math.round(latency);
      }
    }
    state.framesDrawn = viewer.framesDrawn;
    state.framesSkipped = viewer.framesSkipped;
    overlay.frameDrawn(header, latency);
  });

  viewer.addEventListener('resized', (e) => {
    state.view = e.detail;
    conn.send({ type: 'view', width: e.detail.width, height: e.detail.height });
  });

  const hideHint = () => hint.classList.add('hidden');
  window.addEventListener('keydown', (e) => { if (MOVEMENT_KEYS.has(e.code)) hideHint(); });
  document.addEventListener('pointerlockchange', () => {
    if (document.pointerLockElement === canvas) hideHint();
  });

  viewer.start();
  input.start();
  overlay.start();
  conn.start();
  canvas.focus();
}

main();
