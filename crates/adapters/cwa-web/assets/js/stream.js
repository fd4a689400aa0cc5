// The state stream (/ws): the loop's state 40 times a second, the trail
// and the plots' history kept from it, and the status line.

import { $, app, PLOT_SECONDS } from './common.js';
import { openSocket } from './api.js';
import { render } from './display.js';

/** Opens the state stream (again a second after it closes). */
export function connectState() {
  if (app.noToken) return;
  const ws = openSocket('/ws');
  ws.onmessage = (ev) => {
    const msg = JSON.parse(ev.data);
    if (msg.error) return;
    const st = msg;
    app.st = st;
    app.stReceivedMs = Date.now();
    app.stats.wsMessages += 1;
    if (!app.stats.received) app.stats.firstMs = app.stReceivedMs;
    app.stats.received += 1;
    const p = st.pose;
    if (p.x_m !== null) {
      const last = app.trail[app.trail.length - 1];
      if (!last || Math.hypot(p.x_m - last[0], p.y_m - last[1]) > 0.02) {
        app.trail.push([p.x_m, p.y_m]);
        if (app.trail.length > 20000) app.trail.splice(0, 5000);
      }
    }
    const ff = Math.hypot(st.feedback.fx, st.feedback.fy);
    app.plots.push([st.t_s, st.lateral_error_m, st.lambda, st.v_mps, ff]);
    while (app.plots.length && app.plots[0][0] < st.t_s - PLOT_SECONDS) app.plots.shift();
    // Text changes cost a layout: ten a second are enough to read.
    if (app.stReceivedMs - (app.statusAt || 0) >= 100) { app.statusAt = app.stReceivedMs; showStatus(st); }
    render();
  };
  ws.onclose = () => {
    $('safety').textContent = 'disconnected';
    $('safety').className = 'badge fault';
    setTimeout(connectState, 1000);
  };
}

setInterval(() => {
  app.stats.wsRateHz = app.stats.wsMessages;
  app.stats.wsMessages = 0;
}, 1000);

let betaShown = null;

function showStatus(st) {
  const b = $('safety');
  b.textContent = st.safety + (st.danger ? ' · DANGER' : '');
  b.className = 'badge ' + st.safety;
  showDriveState(st);
  $('mode-now').textContent = 'mode ' + st.mode;
  $('speed').textContent = 'v ' + st.v_mps.toFixed(2) + ' m/s · l ' + st.lateral_error_m.toFixed(3) + ' m';
  $('loop').textContent = 'loop ' + st.loop.rate_hz.toFixed(0) + ' Hz · p99 ' + st.loop.period_p99_us.toFixed(0) + ' µs · ' + st.loop.overruns + ' overruns';
  // A recording that stopped (the disk full): said once it has, in the
  // server's words; the chair goes on as before.
  $('recording').textContent = st.recording_stopped ? 'Not recording: ' + st.recording_stopped : '';
  const s = app.stats;
  $('stream').textContent = 'stream ' + s.wsRateHz + ' Hz · lag ' + s.lagP50Ms.toFixed(0) + ' ms';
  let who;
  if (app.driving) who = 'you drive';
  else if (st.client) who = 'watching: ' + st.client + ' drives';
  else who = 'watching (touch the stick to drive)';
  $('driver').textContent = who;
  $('errors').textContent = window.cwaErrors.length ? window.cwaErrors.length + ' page errors' : '';
  for (const btn of document.querySelectorAll('[data-mode]')) {
    btn.classList.toggle('active', btn.dataset.mode === st.mode);
  }
  $('feedback').checked = st.feedback_on;
  // β as the loop holds it (unless the slider is being moved).
  const beta = st.params.beta;
  if (beta !== betaShown && document.activeElement !== $('beta')) {
    betaShown = beta;
    $('beta').value = beta;
    $('beta-value').textContent = beta.toFixed(2) + ' (l_max ' + st.params.l_max_m.toFixed(2) + ' m)';
  }
}

// What the safety state means for the person at the stick, and what to
// do about it, next to the stick. What the machine did is said as the
// machine's: a link that lost frames is the link's doing, not the hand's.
const DRIVE_STATE = {
  inhibited: 'Let the stick return to the centre: the chair moves only after the stick has been at neutral (switch-on inhibit).',
  stale: 'The stick\'s input (or the chair\'s odometry) is late or lost: the chair stops. Hold the stick again, or check the joystick\'s connection.',
  'no-client': 'Nobody drives: the chair is held at rest. Touch the stick to drive.',
  fault: 'Fault: the chair made an emergency stop. Let the stick return to the centre to clear it.',
};

// Why the inhibit holds the chair, by what armed it (`/state`'s
// `inhibit`), where no gap in the frames says it.
const INHIBIT = {
  'new-session': 'Let the stick return to the centre: a new session with the chair begins at neutral (switch-on inhibit). If the chair was driving, its frames came too unevenly to keep the driver\'s seat (a busy machine or a poor link).',
  odometry: 'The chair\'s odometry was late or lost, so the chair stopped: let the stick return to the centre to drive again.',
};

// A gap the chair drove on after is said for this long, ms.
const GAP_SAID_MS = 4000;
const gapSeen = { count: 0, at: 0 };

/** A duration, ms, in words: "230 ms" or "1.2 s". */
const lasting = (ms) => (ms < 1000 ? Math.round(ms) + ' ms' : (ms / 1000).toFixed(1) + ' s');

/**
 * What the last gap in the driver's frames did, in words ('' when there is
 * nothing to say): while the input is stale, how long the link has been
 * silent; after a short gap, that the chair drove on (for a few seconds);
 * after a long one, while the chair waits for neutral, why it waits.
 */
function gapText(st) {
  if (st.link_gap && st.link_gap.count !== gapSeen.count) {
    gapSeen.count = st.link_gap.count;
    gapSeen.at = Date.now();
  }
  const age = st.stick.age_ms;
  if (st.safety === 'stale' && age !== null && age > 100) {
    return 'The link has brought no frame from the stick for ' + lasting(age) + ': the chair slows down, and drives on if the frames come back soon.';
  }
  if (st.safety === 'inhibited' && st.inhibit && st.inhibit !== 'link-gap') {
    return INHIBIT[st.inhibit] || '';
  }
  if (!st.link_gap) return '';
  const ms = st.link_gap.ms, resumed = st.link_gap.resumed;
  if (st.safety === 'inhibited' && !resumed) {
    return 'The link was lost for ' + lasting(ms) + ': let the stick return to the centre to drive again.';
  }
  if (st.safety === 'ok' && resumed && Date.now() - gapSeen.at < GAP_SAID_MS) {
    return 'The link lost ' + lasting(ms) + ' of frames; driving on.';
  }
  return '';
}

function showDriveState(st) {
  if (app.noToken) return;
  const el = $('drive-state');
  let text = '', kind = st.safety;
  const gap = gapText(st);
  if (st.client && !app.driving) {
    text = 'Watching: ' + st.client + ' drives. The stick here drives once they leave.';
    kind = 'watching';
  } else if (gap) {
    text = gap;
    kind = st.safety === 'ok' ? 'gap' : st.safety;
  } else if (st.safety !== 'ok') {
    text = DRIVE_STATE[st.safety] || st.safety;
  }
  el.textContent = text;
  el.className = 'drive-state ' + kind;
}
