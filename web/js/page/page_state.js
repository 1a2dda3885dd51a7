// window.roomcast is a small read-only view of the page's state, for tests
// and for anyone poking at the console:
//   state         'connecting' | 'connected' | 'reconnecting' | 'error'
//   framesDrawn   frames drawn on the canvas since the page loaded
//   framesSkipped frames dropped unseen because a newer one had arrived
//   formats       the frame formats the hello offered (['h264', 'jpeg'] with
//                 WebCodecs, else ['jpeg']), null before it
//   format        the format of the last frame drawn: 'h264', 'jpeg', 'png'
//   decodeErrors  frames that did not decode (video: each asked for a keyframe)
//   stream        the server's last "stream" message (window, RTT, rates), or null
//   turnAhead     {available, enabled, shown, warpsDrawn, keyToWarpMs}: turning
//                 ahead of the frames (turn_ahead.js): whether WebGL gives it,
//                 the switch, whether a re-projected picture is on the view
//                 now, how many were drawn, and the time from the last turn
//                 key's keydown to the first display frame that drew one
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
//   ended         {code, title, text} of the message shown when the
//                 connection ended for good, or null; code is the end code
//                 ('unauthorized', 'link_regenerated', 'full', 'not_found',
//                 ...: docs/page.md)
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
//                 "share.editor", "share.viewer", "history", "history.restore"
//   history       {entries, restorableFrom, more}: the History section's
//                 page of the session's ops, newest first (editor/history.js)
// (selection, errors, lastApplied, opSeq and history are kept by editor.js.)
// On the landing page (no token: page/landing.js) it is {page: 'landing'}.

// The state before the page connects; `scene` reads the SceneStore's copy.
export function createPageState(scene) {
  const state = {
    state: 'connecting',
    framesDrawn: 0,
    framesSkipped: 0,
    formats: null,
    format: null,
    decodeErrors: 0,
    stream: null,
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
  Object.defineProperty(state, 'scene', { enumerable: true, get: () => scene.data });
  return state;
}
