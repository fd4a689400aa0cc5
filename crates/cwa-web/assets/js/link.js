// The page as one more link client on /link (docs/PROTOCOL.md): the
// link's rules hold for it unchanged. It sends what its inputs show,
// nothing else: the server counts the neutral frames, so a touch that
// lands at neutral and drags at once passes the switch-on inhibit however
// fast the drag follows.

import { $, app } from './common.js';
import { openSocket } from './api.js';
import { currentStick, nothingHeld } from './inputs.js';

export const link = { ws: null, seq: 0, welcome: null, fx: 0, fy: 0, feedback: [0, 0] };

// After this long at neutral with no input held, the page gives the
// driver's seat back (a joystick may then drive) and stops sending.
const IDLE_RELEASE_MS = 2000;
let neutralSince = 0;

/** Opens the link (again a second after it closes). */
export function connectLink() {
  if (app.noToken) return;
  const ws = openSocket('/link');
  link.ws = ws;
  ws.onopen = () => {
    // The upgrade showed the token; the hello over the WebSocket may
    // leave it out.
    ws.send(JSON.stringify({ type: 'hello', version: 2, role: 'drive-if-free', client: 'cwa-gui' }));
  };
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === 'welcome') link.welcome = m;
    else if (m.type === 'feedback') {
      app.driving = m.driving;
      link.feedback = [m.ffx, m.ffy];
    } else if (m.type === 'error' || m.type === 'refused') {
      $('drive-hint').textContent = 'link: ' + m.reason;
    }
  };
  ws.onclose = () => {
    link.ws = null;
    link.welcome = null;
    app.driving = false;
    setTimeout(connectLink, 1000);
  };
}

// Leaving the page (closing, reloading, navigating away, or being put in
// the back-forward cache) ends the link at once, so the server frees the
// driver's place and stops the chair.
window.addEventListener('pagehide', () => {
  if (link.ws && link.ws.readyState === 1) {
    link.ws.send(JSON.stringify({ type: 'bye' }));
    link.ws.close();
  }
});

/**
 * One stick frame, the inputs as they are. After IDLE_RELEASE_MS at
 * neutral with nothing held, the seat is given back and frames stop.
 */
function sendFrame() {
  if (!link.ws || link.ws.readyState !== 1 || !link.welcome || !app.engaged) return;
  const w = link.welcome;
  const [fx, fy] = currentStick(w.fx_max, w.fy_max);
  const now = performance.now();
  const idle = fx === 0 && fy === 0 && nothingHeld();
  if (!idle) neutralSince = 0;
  else if (!neutralSince) neutralSince = now;
  else if (now - neutralSince > IDLE_RELEASE_MS) {
    app.engaged = false;
    neutralSince = 0;
    link.ws.send(JSON.stringify({ type: 'release', seq: link.seq++ }));
    return;
  }
  link.fx = fx;
  link.fy = fy;
  link.ws.send(JSON.stringify({ type: 'stick', seq: link.seq++, fx, fy }));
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
