// The force-feedback window (the stick the page holds, the stick the loop
// applied, and the force, as the hand feels them) and the live plots (lateral error, λ, speed, |F_FB| over the last
// PLOT_SECONDS).

import { $, app, PLOT_SECONDS } from './common.js';
import { link } from './link.js';

/** Sizes `canvas` to its box at the device's pixel ratio; the ratio. */
export function resize(canvas) {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
  const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  return dpr;
}

/**
 * The force-feedback window: up is forward (+x), left is +y. The stick the
 * page holds (a ring) and the stick the loop applied (a dot) differ while
 * the chair holds it (switch-on inhibit, stale input) or another drives.
 */
export function drawFfw() {
  const c = $('ffw'), g = c.getContext('2d');
  resize(c);
  const w = c.width, h = c.height, r = Math.min(w, h) / 2 - 6;
  g.clearRect(0, 0, w, h);
  g.strokeStyle = '#d1d5db';
  g.beginPath(); g.arc(w / 2, h / 2, r, 0, 2 * Math.PI); g.moveTo(w / 2 - r, h / 2); g.lineTo(w / 2 + r, h / 2); g.moveTo(w / 2, h / 2 - r); g.lineTo(w / 2, h / 2 + r); g.stroke();
  const st = app.st;
  if (!st) return;
  const dot = (fx, fy, color, ring) => {
    g.fillStyle = color; g.strokeStyle = color; g.lineWidth = 2.5;
    g.beginPath(); g.arc(w / 2 - fy * r, h / 2 - fx * r, ring ? 8 : 6, 0, 2 * Math.PI);
    if (ring) g.stroke(); else g.fill();
  };
  // The page's own stick: what it sends while its user drives.
  const held = app.engaged ? [link.fx, link.fy] : [0, 0];
  app.ffwHeld = held;
  // Each at its own full scale, as the loop holds them.
  dot(held[0] / st.params.fx_max, held[1] / st.params.fy_max, '#0f766e', true);
  dot(st.stick.fx / st.params.fx_max, st.stick.fy / st.params.fy_max, '#1d4ed8');
  dot(st.feedback.fx / st.feedback.f_max, st.feedback.fy / st.feedback.f_max, '#dc2626');
  if (Date.now() - (app.ffwTextAt || 0) < 100) return;
  app.ffwTextAt = Date.now();
  $('ffw-values').innerHTML =
    '<span style="color:#0f766e">○ held ' + held[0].toFixed(2) + ', ' + held[1].toFixed(2) + '</span><br>' +
    '<span style="color:#1d4ed8">● applied ' + st.stick.fx.toFixed(2) + ', ' + st.stick.fy.toFixed(2) + '</span><br>' +
    '<span style="color:#dc2626">● F_FB ' + st.feedback.fx.toFixed(2) + ', ' + st.feedback.fy.toFixed(2) + '</span>' +
    (st.feedback_on ? '' : ' (off)');
}

/** The four strips of the live plots. */
export function drawPlots() {
  const c = $('plots'), g = c.getContext('2d');
  const dpr = resize(c);
  const w = c.width, h = c.height;
  g.clearRect(0, 0, w, h);
  const series = [
    ['lateral error (m)', 1, '#dc2626'],
    ['λ', 2, '#7c3aed'],
    ['speed (m/s)', 3, '#2563eb'],
    ['|F_FB|', 4, '#ea580c'],
  ];
  const data = app.plots;
  const tEnd = data.length ? data[data.length - 1][0] : 0;
  const strip = w / series.length;
  g.font = (11 * dpr) + 'px system-ui, sans-serif';
  series.forEach(([label, k, color], j) => {
    const x0 = j * strip + 8 * dpr, x1 = (j + 1) * strip - 8 * dpr, y0 = 18 * dpr, y1 = h - 8 * dpr;
    let lo = Infinity, hi = -Infinity;
    for (const d of data) { lo = Math.min(lo, d[k]); hi = Math.max(hi, d[k]); }
    if (!isFinite(lo)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-6) { hi += 0.5; lo -= 0.5; }
    g.fillStyle = '#374151';
    g.fillText(label + '  ' + (data.length ? data[data.length - 1][k].toFixed(3) : '—'), x0, 13 * dpr);
    g.strokeStyle = '#e5e7eb';
    g.strokeRect(x0, y0, x1 - x0, y1 - y0);
    g.strokeStyle = color;
    g.lineWidth = 1.5 * dpr;
    g.beginPath();
    data.forEach((d, i) => {
      const x = x1 - (tEnd - d[0]) / PLOT_SECONDS * (x1 - x0);
      const y = y1 - (d[k] - lo) / (hi - lo) * (y1 - y0);
      if (i === 0) g.moveTo(x, y); else g.lineTo(x, y);
    });
    g.stroke();
  });
}
