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
// do about it, next to the stick.
const DRIVE_STATE = {
  inhibited: 'Let the stick return to the centre: the chair moves only after the stick has been at neutral (switch-on inhibit).',
  stale: 'The stick\'s input (or the chair\'s odometry) is late or lost: the chair stops. Hold the stick again, or check the joystick\'s connection.',
  'no-client': 'Nobody drives: the chair is held at rest. Touch the stick to drive.',
  fault: 'Fault: the chair made an emergency stop. Let the stick return to the centre to clear it.',
};

function showDriveState(st) {
  if (app.noToken) return;
  const el = $('drive-state');
  let text = '', kind = st.safety;
  if (st.client && !app.driving) {
    text = 'Watching: ' + st.client + ' drives. The stick here drives once they leave.';
    kind = 'watching';
  } else if (st.safety !== 'ok') {
    text = DRIVE_STATE[st.safety] || st.safety;
  }
  el.textContent = text;
  el.className = 'drive-state ' + kind;
}
