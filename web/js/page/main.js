// Wires the page together: the connection, the viewer, input, overlay,
// constructor mode (editor.js) and the shared session around them: the
// name, the People and Share panels, names over avatars, following. The
// page's state for tests and the console, window.roomcast, is described in
// page_state.js.

import { Connection, socketUrl } from '../net/connection.js';
import { rememberToken, takeLink } from '../net/link.js';
import { Editor } from '../editor/editor.js';
import { EndedCard, endedMessage } from './ended.js';
import { Landing } from './landing.js';
import { Feedback } from '../ui/feedback.js';
import { Following } from '../people/following.js';
import { Input, MOVEMENT_KEYS } from '../input/input.js';
import { HelpSheet } from '../input/help.js';
import { NameLabels } from '../people/labels.js';
import { Navigator } from '../editor/navigate.js';
import { LatencyMeter } from '../view/latency.js';
import { ModeSwitch } from '../input/mode.js';
import { Movement } from '../input/movement.js';
import { NamePrompt, browserStorage, readName, rememberName } from '../people/name.js';
import { Notices } from '../ui/notice.js';
import { Overlay, describeError } from '../view/overlay.js';
import { OwnCamera } from '../people/own_camera.js';
import { createPageState } from './page_state.js';
import { PeoplePanel } from '../people/people.js';
import { Picker } from '../input/picker.js';
import { Requests } from '../net/requests.js';
import { SceneStore } from '../editor/scene.js';
import { SharePanel, tokenOf } from '../people/share.js';
import { TurnAhead } from '../view/turn_ahead.js';
import { FORMAT_NAMES, videoFormats } from '../view/video.js';
import { Viewer } from '../view/viewer.js';
import { WarpView } from '../view/warp_view.js';

const $ = (id) => document.getElementById(id);

// Changes the page's address in place (no reload), so a reload joins the
// same way. The token is never put back in it (net/link.js).
function replaceLink(changes) {
  const url = new URL(window.location.href);
  for (const [k, v] of Object.entries(changes)) url.searchParams.set(k, v);
  window.history.replaceState(null, '', url.href);
}

// The connection and what shows it: state, viewer, input, overlay.
function createCore(params, address) {
  const scene = new SceneStore();
  const state = createPageState(scene);
  const canvas = $('view');
  const storage = browserStorage();
  const who = readName(params, storage);
  state.name = who.name;
  // The token of this page's link; it changes when we regenerate our own link.
  const link = { token: address.token };
  const { session } = address;
  const conn = new Connection({
    url: socketUrl(window.location, session),
    session,
    token: link.token,
    name: who.name,
    viewSize: () => viewer.viewSize,
  });
  const viewer = new Viewer({
    canvas,
    ack: (frame, generation, heldMs) => {
      const held = Math.min(60000, Math.max(0, Math.round(heldMs)));
      if (generation === conn.generation) conn.send({ type: 'ack', frame, held_ms: held });
    },
    requestKeyframe: () => {
      state.decodeErrors = viewer.decodeErrors;
      conn.send({ type: 'keyframe' });
    },
  });
  state.view = viewer.viewSize;
  const input = new Input({ send: (m) => conn.send(m), canvas });
  const turnAhead = new TurnAhead({
    view: new WarpView({ canvas: $('warp'), source: canvas }), input, state, button: $('turn-ahead'), storage,
    background: () => scene.data.background,
  });
  return {
    params, scene, state, canvas, storage, who, link, conn, viewer, input, turnAhead,
    overlay: new Overlay({ root: $('overlay'), state, socketUrl: socketUrl() }),
    notices: new Notices($('notices')),
    latency: new LatencyMeter((seq) => conn.takeSendTime(seq)),
    ownCamera: new OwnCamera({ state, send: (m) => conn.send(m) }),
    ended: new EndedCard($('ended')),
  };
}

// The panels and constructor mode, on top of the core.
function createPanels(core) {
  const { state, scene, conn, canvas, notices, input, link, turnAhead } = core;
  const requests = new Requests({
    send: (m) => conn.send(m), resend: (m) => conn.resend(m), clientId: () => state.clientId,
  });
  // A click on a turned-ahead view picks what it shows, in the frame's own pixels.
  const picker = new Picker({ requests, canvas, framePoint: (u, v) => turnAhead.framePoint(u, v) });
  const mode = new ModeSwitch({ button: $('mode'), panel: $('panel'), hint: $('hint'), notices });
  const movement = new Movement({
    button: $('movement'), send: (m) => conn.send(m), shifted: () => mode.mode === 'construct',
  });
  const people = new PeoplePanel({ toggle: $('people-toggle'), card: $('people'), list: $('people-list') });
  const labels = new NameLabels({ root: $('labels'), canvas });
  const share = new SharePanel({
    toggle: $('share-toggle'), card: $('share'),
    regenerate: (role) => requests.request({ type: 'regenerate_link', role }, `share.${role}`),
  });
  const namePrompt = new NamePrompt($('name-prompt'));
  const editor = new Editor({
    state, scene, requests, feedback: new Feedback(), picker, mode, canvas, notices, token: () => link.token,
    nameOf: (id) => people.nameOf(id), looking: () => input.looking, storage: core.storage,
  });
  // An editor's "Remove" on someone in the People panel.
  people.addEventListener('remove', (e) => {
    requests.request({ type: 'remove_participant', id: e.detail.id }, 'people.remove')
      .then(() => notices.show(`${people.nameOf(e.detail.id) || e.detail.id} was removed`))
      .catch((err) => notices.show(`Could not remove: ${err.message}`));
  });
  new HelpSheet({ dialog: $('help'), first: $('first-keys'), mode: () => mode.mode, storage: core.storage });
  // Orbit, pan, wheel zoom and F, in constructor mode (editor/navigate.js).
  new Navigator({
    canvas, state, picker, scene, selection: () => state.selections ?? [], send: (m) => conn.send(m),
    active: () => state.role === 'editor' && mode.mode === 'construct',
    fly: () => { if (movement.movement === 'walk') movement.toggle(); },
  });
  const following = new Following({
    state, people, banner: $('following'), input, notices, send: (m) => conn.send(m),
  });
  return { requests, mode, movement, people, labels, share, namePrompt, editor, following };
}

function drawLabels(p) {
  p.labels.update({
    camera: p.state.camera, participants: p.state.people, selfId: p.state.clientId, fov: p.scene.data.fov,
  });
}

// The name: asked once when the link and the browser do not know it, asked
// again from the People panel; a new one rejoins under it.
function wireName(p) {
  const { state, params, storage, who, people, namePrompt, conn } = p;
  if (!who.known) namePrompt.show(who.name);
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
}

// links: a welcome's or a links message. When our own link is the one made
// new (we asked for it), later hellos and uploads use the new token.
function takeLinks(p, links) {
  p.share.setLinks(links);
  p.state.links = p.share.links;
  const own = p.state.role === 'editor' ? tokenOf(links?.editor) : '';
  if (own && own !== p.link.token) {
    p.link.token = own;
    p.conn.setToken(own);
    rememberToken(p.state.session || 'lobby', own);
  }
}

function onConnectionState(p, detail) {
  const { state, viewer, requests, overlay, conn } = p;
  state.state = detail.state;
  if (detail.state !== 'connected') {
    viewer.reset();
    p.turnAhead.reset();
    requests.suspend();
  }
  overlay.connectionState(detail);
  if (detail.state !== 'error') return;
  // The end for good: a refused hello, a regenerated link, a full session.
  requests.reset();
  state.ended = endedMessage(conn.ended, state.role);
  // A refusal came with its own error message, already shown; an end the
  // server gave only in its close reason did not.
  if (!state.lastError) {
    const end = conn.ended === 'removed' || conn.ended === 'replaced' ? { code: conn.ended }
      : { code: 'unauthorized', message: detail.error };
    overlay.showError(describeError(end));
  }
  p.ended.show(state.ended);
  p.following.set(null);
}

function onWelcome(p, { message, reconnected, resumed }) {
  const { state, input, viewer, editor, requests, share, overlay, people } = p;
  state.clientId = message.client_id;
  state.role = message.role;
  state.session = message.session;
  state.resumed = resumed;
  state.people = Array.isArray(message.participants) ? message.participants : [];
  state.participants = state.people.length;
  p.latency.reset();
  if (reconnected) state.reconnects += 1;
  p.ownCamera.welcome(message, { reconnected, resumed });
  p.movement.take(message.mode);
  if (input.held.length > 0) input.sendHeld();
  state.view = viewer.viewSize; // hello carried it
  // `?format=h264` keeps the video stream whatever the server would pick.
  if (p.params.get('format') === 'h264' && state.formats?.includes('h264')) {
    p.conn.send({ type: 'view', format: 'h264' });
  }
  editor.welcome(message);
  // Edits in flight at the drop go again, onto the welcome's scene.
  requests.rejoined(resumed);
  share.setRole(message.role);
  people.setEditor(message.role === 'editor');
  if (message.role === 'editor') takeLinks(p, message.links || null);
  // The server could not keep this session's state on disk: say so at once.
  if (message.role === 'editor' && typeof message.read_only === 'string') overlay.showError(message.read_only);
  editor.presence(state.people);
  people.update(state.people, state.clientId);
  drawLabels(p);
}

function onPresence(p, participants) {
  const { state } = p;
  state.participants = participants.length;
  state.people = participants;
  p.editor.presence(participants);
  p.people.update(participants, state.clientId);
  p.following.presence(participants);
  const me = participants.find((x) => x && x.id === state.clientId);
  p.ownCamera.presence(me);
  if (me) p.movement.take(me.mode);
  drawLabels(p);
}

function onError(p, m) {
  p.state.lastError = m;
  // A refused edit or pick is shown beside the control that sent it;
  // anything else goes to the overlay.
  if (p.requests.handle(m)) return;
  // A retry of an edit the server had handled before a drop: it is in the
  // scene, nothing went wrong.
  if (m.code === 'duplicate') return;
  console.warn('roomcast: server error', m);
  p.overlay.showError(describeError(m));
}

function onServerMessage(p, m) {
  switch (m.type) {
    case 'presence':
      if (Array.isArray(m.participants)) onPresence(p, m.participants);
      break;
    case 'applied':
      p.editor.applied(m);
      break;
    case 'picked':
    case 'removed':
    case 'history':
      p.requests.handle(m);
      break;
    case 'links':
      p.requests.handle(m);
      if (p.state.role === 'editor') takeLinks(p, m);
      break;
    case 'error':
      onError(p, m);
      break;
    case 'stream':
      p.state.stream = m;
      p.overlay.stream(m);
      break;
    default:
      break;
  }
}

function wireConnection(p) {
  const { conn, overlay, viewer } = p;
  conn.addEventListener('state', (e) => onConnectionState(p, e.detail));
  conn.addEventListener('bytes', (e) => overlay.bytesReceived(e.detail));
  conn.addEventListener('frame', (e) => viewer.receive(e.detail.buffer, e.detail.generation));
  conn.addEventListener('welcome', (e) => onWelcome(p, e.detail));
  conn.addEventListener('message', (e) => onServerMessage(p, e.detail));
}

// Frames drawn (figures, latency, labels) and the view's size.
function wireViewer(p) {
  const { state, viewer, overlay, conn } = p;
  let drawnSize = { width: 0, height: 0 };
  viewer.addEventListener('drawn', (e) => {
    const { header } = e.detail;
    p.turnAhead.frameDrawn(header);
    p.editor.frameDrawn(header);
    const latency = p.latency.measure(header.seq);
    if (latency !== undefined) state.latencyMs = Math.round(latency);
    state.framesDrawn = viewer.framesDrawn;
    state.framesSkipped = viewer.framesSkipped;
    state.decodeErrors = viewer.decodeErrors;
    state.format = FORMAT_NAMES[header.format] || null;
    overlay.frameDrawn(header, latency);
    // A frame of another size moves every label.
    if (header.width !== drawnSize.width || header.height !== drawnSize.height) {
      drawnSize = { width: header.width, height: header.height };
      drawLabels(p);
    }
  });
  viewer.addEventListener('resized', (e) => {
    state.view = e.detail;
    conn.send({ type: 'view', width: e.detail.width, height: e.detail.height });
  });
  new ResizeObserver(() => drawLabels(p)).observe(p.canvas);
}

function wireMode(p) {
  p.state.movement = p.movement.movement;
  p.movement.addEventListener('change', (e) => {
    p.state.movement = e.detail.movement;
    p.mode.setMovement(e.detail.movement);
  });
  p.mode.addEventListener('change', (e) => {
    p.state.mode = e.detail.mode;
    p.input.setMode(e.detail.mode);
    p.movement.refresh();
  });
}

// The hint over the view goes once the user walks or locks the pointer.
function wireHint(canvas) {
  const hint = $('hint');
  const hideHint = () => hint.classList.add('hidden');
  window.addEventListener('keydown', (e) => { if (MOVEMENT_KEYS.has(e.code)) hideHint(); });
  document.addEventListener('pointerlockchange', () => {
    if (document.pointerLockElement === canvas) hideHint();
  });
}

function main() {
  // Before anything else reads the address: the token leaves it here.
  const address = takeLink();
  // No token in the link, none kept for this tab: the landing page, not a
  // refused hello.
  if (!address.token) {
    window.roomcast = { page: 'landing' };
    new Landing().show();
    return;
  }
  const core = createCore(new URLSearchParams(window.location.search), address);
  window.roomcast = core.state;
  const p = { ...core, ...createPanels(core) };
  wireName(p);
  wireMode(p);
  wireConnection(p);
  wireViewer(p);
  wireHint(p.canvas);
  p.viewer.start();
  p.input.start();
  p.turnAhead.start();
  p.overlay.start();
  // The hello says which frame formats this browser decodes.
  videoFormats(p.params).then((formats) => {
    p.conn.formats = formats;
    p.state.formats = formats;
    p.conn.start();
  });
  p.canvas.focus();
}

main();
