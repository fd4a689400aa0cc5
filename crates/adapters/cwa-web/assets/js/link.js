// The page as one more link client on /link (docs/PROTOCOL.md): the
// link's rules hold for it unchanged. It makes the same handshake as a
// joystick (both ends prove the run's token over fresh nonces) and seals
// every later frame to the session (HMAC-SHA256, hmac.js), so that nothing
// between the page and the server can change a frame unnoticed. It sends what its inputs show,
// nothing else: the server counts the neutral frames, so a touch that
// lands at neutral and drags at once passes the switch-on inhibit however
// fast the drag follows.

import { $, app } from './common.js';
import { openSocket, token } from './api.js';
import { currentStick, nothingHeld } from './inputs.js';
import { hmacSha256, hex } from './hmac.js';

export const link = { ws: null, seq: 0, welcome: null, fx: 0, fy: 0, feedback: [0, 0] };

const VERSION = 3;
const enc = new TextEncoder();
const tag = (key, text) => hex(hmacSha256(key, enc.encode(text)));

// After this long at neutral with no input held, the page gives the
// driver's seat back (a joystick may then drive) and stops sending.
const IDLE_RELEASE_MS = 2000;
let neutralSince = 0;

/**
 * One link session over one WebSocket: the handshake, then the seal.
 * The HMAC is computed here, synchronously (hmac.js), so that each frame
 * leaves the moment it is made, in order, however busy the machine.
 */
class LinkSession {
  constructor(ws) {
    this.ws = ws;
    this.nonce = hex(crypto.getRandomValues(new Uint8Array(16)));
    this.tokenKey = enc.encode(token);
    this.key = null; // the session's key, after the challenge
    this.out = 0; // the last frame number sent
    this.last = 0; // the last frame number received
  }

  hello() {
    this.ws.send(JSON.stringify({ type: 'hello', version: VERSION, role: 'drive-if-free', nonce: this.nonce, client: 'cwa-gui' }));
  }

  /** The server's challenge: its proof checked, ours sent, the key made. */
  challenge(m) {
    const proof = tag(this.tokenKey, 'cwa link v3 server\n' + this.nonce + '\n' + m.nonce);
    if (proof !== m.proof) throw new Error('the server does not prove that it knows the run\'s token; nothing was sent to it');
    const auth = tag(this.tokenKey, 'cwa link v3 client\n' + m.nonce + '\n' + this.nonce);
    this.key = hmacSha256(this.tokenKey, enc.encode('cwa link v3 session\n' + this.nonce + '\n' + m.nonce));
    this.ws.send(JSON.stringify({ type: 'auth', proof: auth }));
  }

  /** A frame from the server: the message, once its seal checks out. */
  open(text) {
    if (!this.key || text.startsWith('{')) {
      const m = JSON.parse(text);
      if (m.type === 'challenge' && !this.key) this.challenge(m);
      else if (m.type !== 'refused' && m.type !== 'error') throw new Error('an unsealed ' + m.type + ' frame from the server');
      return m;
    }
    const a = text.indexOf(' ');
    const b = text.indexOf(' ', a + 1);
    const n = Number(text.slice(0, a));
    const json = text.slice(b + 1);
    if (a < 1 || b < 0 || !Number.isSafeInteger(n) || tag(this.key, 'cwa link v3 to-client\n' + n + '\n' + json) !== text.slice(a + 1, b)) {
      throw new Error('a frame from the server failed its check: it was changed on its way');
    }
    if (n <= this.last) throw new Error('a frame from the server came again or out of order');
    this.last = n;
    return JSON.parse(json);
  }

  /** Sends `msg` sealed (nothing before the key). */
  send(msg) {
    if (!this.key || this.ws.readyState !== 1) return;
    const json = JSON.stringify(msg);
    const n = ++this.out;
    this.ws.send(n + ' ' + tag(this.key, 'cwa link v3 to-server\n' + n + '\n' + json) + ' ' + json);
  }
}

// Once at start, where the browser offers its own HMAC: this page's
// HMAC-SHA256 against it (a mismatch is a page error, and the server
// would refuse every frame).
if (window.crypto && crypto.subtle) {
  const key = enc.encode('cwa self-check key');
  const msg = enc.encode('cwa link v3 to-server\n1\n{"type":"bye"}');
  crypto.subtle.importKey('raw', key, { name: 'HMAC', hash: 'SHA-256' }, false, ['sign'])
    .then((k) => crypto.subtle.sign('HMAC', k, msg))
    .then((want) => {
      if (hex(new Uint8Array(want)) !== hex(hmacSha256(key, msg))) throw new Error('the page\'s HMAC-SHA256 disagrees with the browser\'s');
    })
    .catch((e) => { (window.cwaErrors || []).push(String(e)); });
}

let session = null;

function onMessage(m) {
  if (m.type === 'welcome') link.welcome = m;
  else if (m.type === 'feedback') {
    app.driving = m.driving;
    link.feedback = [m.ffx, m.ffy];
  } else if (m.type === 'error' || m.type === 'refused') {
    $('drive-hint').textContent = 'link: ' + m.reason;
  }
}

/** Opens the link (again a second after it closes). */
export function connectLink() {
  if (app.noToken) return;
  const ws = openSocket('/link');
  const s = new LinkSession(ws);
  link.ws = ws;
  session = s;
  ws.onopen = () => { s.hello(); };
  ws.onmessage = (ev) => {
    try {
      onMessage(s.open(ev.data));
    } catch (e) {
      $('drive-hint').textContent = 'link: ' + e.message + '; connecting again';
      ws.close();
    }
  };
  ws.onclose = () => {
    if (link.ws === ws) {
      link.ws = null;
      link.welcome = null;
      session = null;
    }
    app.driving = false;
    setTimeout(connectLink, 1000);
  };
}

// Leaving the page (closing, reloading, navigating away, or being put in
// the back-forward cache) ends the link at once, so the server frees the
// driver's place and stops the chair.
window.addEventListener('pagehide', () => {
  if (link.ws && link.ws.readyState === 1) {
    if (session) session.send({ type: 'bye' });
    link.ws.close();
  }
});

/**
 * One stick frame, the inputs as they are. After IDLE_RELEASE_MS at
 * neutral with nothing held, the seat is given back and frames stop.
 */
function sendFrame() {
  if (!link.ws || link.ws.readyState !== 1 || !link.welcome || !app.engaged || !session) return;
  const w = link.welcome;
  const [fx, fy] = currentStick(w.fx_max, w.fy_max);
  const now = performance.now();
  const idle = fx === 0 && fy === 0 && nothingHeld();
  if (!idle) neutralSince = 0;
  else if (!neutralSince) neutralSince = now;
  else if (now - neutralSince > IDLE_RELEASE_MS) {
    app.engaged = false;
    neutralSince = 0;
    session.send({ type: 'release', seq: link.seq++ });
    return;
  }
  link.fx = fx;
  link.fy = fy;
  session.send({ type: 'stick', seq: link.seq++, fx, fy });
}

// Frames at 50 Hz once the user has touched an input; a page that has
// not only watches. (A hidden tab's timers slow down: the server then
// finds the input stale and stops the chair.)
setInterval(sendFrame, 20);

/**
 * A gesture begins: frames flow from now on, the first one at once (not
 * on the next tick).
 */
export function engage() {
  app.engaged = true;
  sendFrame();
}
