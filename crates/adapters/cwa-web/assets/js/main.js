// The CWA's GUI: one page, no build step, as ES modules (docs/GUI.md). It
// reads the loop's state from /ws, draws the display zone, and is one
// more link client on /link (docs/PROTOCOL.md).
//
// common   the page's model, shared by all
// api      the token, requests, WebSockets
// scene    the scene and the path files
// stream   the state stream and the status line
// link     the link: the stick frames
// inputs   on-screen stick, keys, gamepad
// display  the map, and redrawing what changed
// pointer  the pointer on the map
// editor   the guide-path editor
// planner  "plan to here": a path planned on the map, previewed, saved
// plots    force-feedback window and live plots
// controls the control zones' buttons

import { app, showPageError } from './common.js';
import { showNoToken, token } from './api.js';
import { loadPaths, loadScene } from './scene.js';
import { connectState } from './stream.js';
import { connectLink, engage } from './link.js';
import { pollGamepad, setupKeys, setupStick } from './inputs.js';
import { render } from './display.js';
import { setupDisplayPointer } from './pointer.js';
import { deleteSelected } from './editor.js';
import { setupControls } from './controls.js';

function frame() {
  pollGamepad(engage);
  render();
  requestAnimationFrame(frame);
}

async function start() {
  setupStick(engage);
  setupKeys(engage, () => { if (app.edit) deleteSelected(); });
  setupControls();
  setupDisplayPointer();
  if (!token) { showNoToken(); return; }
  await loadScene();
  await loadPaths();
  connectState();
  connectLink();
  requestAnimationFrame(frame);
  window.cwaReady = true;
}

// A refused token is said on the page (showNoToken), not an error.
start().catch((e) => { if (!app.noToken) showPageError(e); });
