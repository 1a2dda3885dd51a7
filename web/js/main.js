// Wires the page together: the connection, the viewer, input, overlay,
// constructor mode (editor.js) and the shared session around them: the
// name, the People and Share panels, names over avatars, following.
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
//   people        the last presence entries ({id, name, role, color,
//                 camera, selection}), this page's included
//   name          the name this page joins with ('' until the user gives
//                 one: the server then names it "Guest 3")
//   resumed       whether the last welcome took the page back as the
//                 participant it was (after a drop or a rename)
//   following     the id of the participant whose camera ours follows, or null
//   links         {editor, viewer}: the session's links, absolute (editors
//                 only), or null
//   ended         {title, text} of the message shown when the server ended
//                 the connection for good (a refused or regenerated link), or null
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
//                 "level.load", "level.save", "level.save-as", "sun.add",
//                 "share.editor", "share.viewer"

import { Connection, socketUrl } from './connection.js';
import { Editor } from './editor.js';
import { Feedback } from './feedback.js';
import { Input, MOVEMENT_KEYS } from './input.js';
import { NameLabels } from './labels.js';
import { ModeSwitch } from './mode.js';
import { NamePrompt, readName, rememberName } from './name.js';
import { Notices } from './notice.js';
import { Overlay, describeError } from './overlay.js';
import { Follower, PeoplePanel, copyCamera } from './people.js';
import { Picker } from './picker.js';
import { Requests } from './requests.js';
import { SceneStore } from './scene.js';
import { SharePanel, tokenOf } from './share.js';
import { Viewer } from './viewer.js';

// After a reconnect as a new participant the page puts its camera back with
// set_camera; presence sent before the server applied that still shows the
// spawn point, so it is not taken as the camera for this long unless it
// matches.
const RESTORE_GRACE_MS = 2000;

const $ = (id) => document.getElementById(id);

function near(a, b) {
  return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]) < 0.01;
}

function browserStorage() {
  try {
    return window.localStorage;
  } catch (e) {
    return null; // storage is disabled: the name is not remembered
  }
}

// What the page says when the server ended the connection for good.
function endedMessage(error) {
  const message = error?.message || '';
  if (error?.code === 'unauthorized' && /regenerat/i.test(message)) {
    const role = /viewer/i.test(message) ? 'viewer ' : /editor/i.test(message) ? 'editor ' : '';
    return {
      title: 'This link no longer works',
      text: `An editor made a new ${role}link for this session, so the one you joined with stopped ` +
        'working. Ask an editor for the new link.',
    };
  }
  if (error?.code === 'not_found') {
    return { title: 'No such session', text: 'This server has no session of that name. Check the link.' };
  }
  return { title: 'This link was not accepted', text: 'The server refused the link. Ask for a fresh one.' };
}

// Changes the page's address in place (no reload), so a reload joins the
// same way.
function replaceLink(changes) {
  const url = new URL(window.location.href);
  for (const [k, v] of Object.entries(changes)) url.searchParams.set(k, v);
  window.history.replaceState(null, '', url.href);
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
    people: [],
    name: null,
    resumed: false,
    following: null,
    links: null,
    ended: null,
    latencyMs: null,
    reconnects: 0,
    view: null,
    mode: 'walk',
    lastApplied: null,
    opSeq: null,
  };
  window.roomcast = state;

  const canvas = $('view');
  const hint = $('hint');
  const overlay = new Overlay({ root: $('overlay'), state });
  const notices = new Notices($('notices'));
  const storage = browserStorage();
  const who = readName(params, storage);
  state.name = who.name;
  let token = params.get('token') || '';
  const conn = new Connection({
    url: socketUrl(),
    session: params.get('session') || 'lobby',
    token,
    name: who.name,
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
  const requests = new Requests({
    send: (m) => conn.send(m), resend: (m) => conn.resend(m), clientId: () => state.clientId,
  });
  const feedback = new Feedback();
  const picker = new Picker({ requests, canvas });
  const mode = new ModeSwitch({ button: $('mode'), panel: $('panel'), hint, notices });
  const people = new PeoplePanel({ toggle: $('people-toggle'), card: $('people'), list: $('people-list') });
  const labels = new NameLabels({ root: $('labels'), canvas });
  const share = new SharePanel({
    toggle: $('share-toggle'), card: $('share'),
    regenerate: (role) => requests.request({ type: 'regenerate_link', role }, `share.${role}`),
  });
  const namePrompt = new NamePrompt($('name-prompt'));
  if (!who.known) namePrompt.show(who.name);
  const editor = new Editor({
    state, scene, requests, feedback, picker, mode, canvas, notices, token: () => token,
    nameOf: (id) => people.nameOf(id),
  });
  mode.addEventListener('change', (e) => {
    state.mode = e.detail.mode;
    input.setMode(e.detail.mode);
  });

  let restoring = null; // {position, until} while a set_camera is on its way
  let lastSeqSeen = 0;
  let drawnSize = { width: 0, height: 0 };

  // --- names over avatars, going to and following others -------------------

  const drawLabels = () => labels.update({
    camera: state.camera, participants: state.people, selfId: state.clientId, fov: scene.data.fov,
  });
  new ResizeObserver(drawLabels).observe(canvas);

  const follower = new Follower();
  const banner = $('following');
  let followingName = '';
  const follow = (participants) => {
    const step = follower.next(participants);
    if (step?.gone) {
      notices.show(`${followingName} left: no longer following`);
      setFollowing(null);
    } else if (step?.camera) {
      conn.send({ type: 'set_camera', ...step.camera });
    }
  };
  function setFollowing(id) {
    const p = id ? people.find(id) : null;
    if (p) follower.start(id);
    else follower.stop();
    state.following = p ? id : null;
    followingName = p ? p.name || id : '';
    people.setFollowing(state.following);
    banner.hidden = !p;
    if (!p) return;
    banner.querySelector('.swatch').style.background = p.color || 'transparent';
    banner.querySelector('.following-text').textContent = `Following ${followingName} · move or look to stop`;
    follow(state.people);
  }
  people.addEventListener('follow', (e) => setFollowing(e.detail.id));
  people.addEventListener('goto', (e) => {
    const camera = copyCamera(people.find(e.detail.id)?.camera);
    if (!camera) return;
    if (state.following !== e.detail.id) setFollowing(null);
    conn.send({ type: 'set_camera', ...camera });
  });
  banner.querySelector('[data-action="stop"]').addEventListener('click', () => setFollowing(null));
  // Moving or looking means the user drives again.
  input.addEventListener('steer', () => { if (state.following) setFollowing(null); });

  // --- the name --------------------------------------------------------------

  people.addEventListener('rename', () => namePrompt.show(state.name, {
    focus: true, placeholder: people.nameOf(state.clientId) || 'your name',
  }));
  namePrompt.addEventListener('submit', (e) => {
    const { name } = e.detail;
    rememberName(name, storage);
    if (name === state.name) return;
    state.name = name;
    // A link's ?name= wins over the remembered name: make it say the new one.
    if (params.has('name')) replaceLink({ name });
    conn.setName(name);
  });

  // --- links -------------------------------------------------------------------

  // links: a welcome's or a links message. When our own link is the one
  // made new (we asked for it), later hellos and uploads use the new token.
  function takeLinks(links) {
    share.setLinks(links);
    state.links = share.links;
    const own = state.role === 'editor' ? tokenOf(links?.editor) : '';
    if (own && own !== token) {
      token = own;
      conn.setToken(own);
      replaceLink({ token: own });
    }
  }

  const ended = $('ended');
  function showEnded(error) {
    state.ended = endedMessage(error);
    ended.querySelector('h2').textContent = state.ended.title;
    ended.querySelector('p').textContent = state.ended.text;
    ended.hidden = false;
    setFollowing(null);
  }

  // --- the connection ------------------------------------------------------------

  conn.addEventListener('state', (e) => {
    state.state = e.detail.state;
    if (e.detail.state !== 'connected') {
      viewer.reset();
      requests.suspend();
    }
    overlay.connectionState(e.detail);
    if (e.detail.state === 'error') {
      requests.reset();
      // A refused hello came with its own error message, already shown; a
      // bare policy close (1008) did not.
      if (!state.lastError) overlay.showError(describeError({ code: 'unauthorized', message: e.detail.error }));
      showEnded(conn.fatal || { code: 'unauthorized', message: e.detail.error });
    }
  });

  conn.addEventListener('bytes', (e) => overlay.bytesReceived(e.detail));
  conn.addEventListener('frame', (e) => viewer.receive(e.detail.buffer, e.detail.generation));

  conn.addEventListener('welcome', (e) => {
    const { message, reconnected, resumed } = e.detail;
    state.clientId = message.client_id;
    state.role = message.role;
    state.session = message.session;
    state.resumed = resumed;
    state.people = Array.isArray(message.participants) ? message.participants : [];
    state.participants = state.people.length;
    lastSeqSeen = 0;
    if (reconnected) state.reconnects += 1;
    if (reconnected && state.camera && !resumed) {
      // Keep our place: the server put this new participant at the spawn
      // point. (A resumed one kept its camera on the server.)
      const c = state.camera;
      conn.send({ type: 'set_camera', position: c.position, yaw: c.yaw, pitch: c.pitch });
      restoring = { position: c.position, until: performance.now() + RESTORE_GRACE_MS };
    } else {
      state.camera = copyCamera(message.camera) || state.camera;
      restoring = null;
    }
    if (input.held.length > 0) input.sendHeld();
    state.view = viewer.viewSize; // hello carried it
    editor.welcome(message);
    // Edits in flight at the drop go again, onto the welcome's scene.
    requests.rejoined(resumed);
    share.setRole(message.role);
    if (message.role === 'editor') takeLinks(message.links || null);
    // The server could not keep this session's state on disk: say so at once.
    if (message.role === 'editor' && typeof message.read_only === 'string') overlay.showError(message.read_only);
    editor.presence(state.people);
    people.update(state.people, state.clientId);
    drawLabels();
  });

  conn.addEventListener('message', (e) => {
    const m = e.detail;
    switch (m.type) {
      case 'presence': {
        if (!Array.isArray(m.participants)) break;
        state.participants = m.participants.length;
        state.people = m.participants;
        editor.presence(m.participants);
        people.update(m.participants, state.clientId);
        follow(m.participants);
        const me = m.participants.find((p) => p && p.id === state.clientId);
        const cam = me && copyCamera(me.camera);
        const stale = cam && restoring && !near(cam.position, restoring.position) &&
          performance.now() < restoring.until;
        if (cam && !stale) {
          restoring = null;
          state.camera = cam;
        }
        drawLabels();
        break;
      }
      case 'applied':
        editor.applied(m);
        break;
      case 'picked':
        requests.handle(m);
        break;
      case 'links':
        requests.handle(m);
        if (state.role === 'editor') takeLinks(m);
        break;
      case 'error':
        state.lastError = m;
        // A refused edit or pick is shown beside the control that sent it;
        // anything else goes to the overlay.
        if (requests.handle(m)) break;
        // A retry of an edit the server had handled before a drop: it is in
        // the scene, nothing went wrong.
        if (m.code === 'duplicate') break;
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
    // A frame of another size moves every label.
    if (header.width !== drawnSize.width || header.height !== drawnSize.height) {
      drawnSize = { width: header.width, height: header.height };
      drawLabels();
    }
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
