// The display zone: the map (the occupancy map's image under everything,
// grid, obstacles, lines, the guide path, a planned path's preview, the
// trail, the chair with its sonar rays and security circle, the desired
// point and the error vector, the editor's points, a scale bar) and the
// frame loop that redraws what changed.

import { $, app } from './common.js';
import { drawFfw, drawPlots, resize } from './plots.js';

const display = $('display');
const ctx = display.getContext('2d');

export const toScreen = (x, y) => {
  const v = app.view, dpr = window.devicePixelRatio || 1;
  return [display.width / 2 + (x - v.cx) * v.scale * dpr, display.height / 2 - (y - v.cy) * v.scale * dpr];
};
export const toWorld = (px, py) => {
  const v = app.view, dpr = window.devicePixelRatio || 1;
  return [v.cx + (px * dpr - display.width / 2) / (v.scale * dpr), v.cy - (py * dpr - display.height / 2) / (v.scale * dpr)];
};

// "fit": the whole scene in view: the path, the obstacles and lines, and
// the chair with its security region, where it stands now and where it
// starts.
export function fitView() {
  const sc = app.scene;
  if (!sc) return;
  let xs = sc.path.samples.map((p) => p[0]), ys = sc.path.samples.map((p) => p[1]);
  for (const o of sc.obstacles) for (const p of o) { xs.push(p[0]); ys.push(p[1]); }
  for (const l of sc.lines) { xs.push(l.a[0], l.b[0]); ys.push(l.a[1], l.b[1]); }
  const poses = [[sc.start.x_m, sc.start.y_m]];
  if (app.st && app.st.pose.x_m !== null) poses.push([app.st.pose.x_m, app.st.pose.y_m]);
  const f = sc.footprint;
  const reach = Math.max(sc.security_radius_m, Math.hypot(Math.abs(f.offset_m) + f.length_m / 2, f.width_m / 2));
  for (const [x, y] of poses) { xs.push(x - reach, x + reach); ys.push(y - reach, y + reach); }
  const x0 = Math.min(...xs), x1 = Math.max(...xs), y0 = Math.min(...ys), y1 = Math.max(...ys);
  app.view.cx = (x0 + x1) / 2;
  app.view.cy = (y0 + y1) / 2;
  app.view.scale = Math.max(5, Math.min(400, 0.85 * Math.min(display.clientWidth / Math.max(1, x1 - x0), display.clientHeight / Math.max(1, y1 - y0))));
  app.view.follow = false;
  $('follow').checked = false;
}

function polyline(points, close) {
  ctx.beginPath();
  points.forEach((p, i) => {
    const [sx, sy] = toScreen(p[0], p[1]);
    if (i === 0) ctx.moveTo(sx, sy); else ctx.lineTo(sx, sy);
  });
  if (close) ctx.closePath();
}

export function drawDisplay() {
  const dpr = resize(display);
  const sc = app.scene, st = app.st;
  ctx.clearRect(0, 0, display.width, display.height);
  if (!sc) return;
  if (app.view.follow && st && st.pose.x_m !== null) { app.view.cx = st.pose.x_m; app.view.cy = st.pose.y_m; }
  if (sc.map && app.mapImage) drawMap(sc.map, app.mapImage, dpr);
  // Grid, 1 m.
  ctx.strokeStyle = '#eef0f3';
  ctx.lineWidth = 1;
  const [wx0, wy1] = toWorld(0, 0), [wx1, wy0] = toWorld(display.clientWidth, display.clientHeight);
  if ((wx1 - wx0) < 400) {
    ctx.beginPath();
    for (let x = Math.floor(wx0); x <= wx1; x++) {
      const [sx] = toScreen(x, 0);
      ctx.moveTo(sx, 0); ctx.lineTo(sx, display.height);
    }
    for (let y = Math.floor(wy0); y <= wy1; y++) {
      const [, sy] = toScreen(0, y);
      ctx.moveTo(0, sy); ctx.lineTo(display.width, sy);
    }
    ctx.stroke();
  }
  // Obstacles and lines; over a map, the obstacles (its occupied cells)
  // are outlined only: the map's image shows them black.
  const filled = !(sc.map && app.mapImage);
  ctx.fillStyle = '#9ca3af';
  ctx.strokeStyle = '#4b5563';
  for (const o of sc.obstacles) { polyline(o, true); if (filled) ctx.fill(); ctx.stroke(); }
  ctx.setLineDash([6 * dpr, 4 * dpr]);
  ctx.strokeStyle = '#7c3aed';
  for (const l of sc.lines) { polyline([l.a, l.b]); ctx.stroke(); }
  ctx.setLineDash([]);
  // The guide path and its control points.
  ctx.strokeStyle = '#2563eb';
  ctx.lineWidth = 2.5 * dpr;
  polyline(sc.path.samples);
  ctx.stroke();
  ctx.strokeStyle = 'rgba(37, 99, 235, 0.35)';
  ctx.lineWidth = 1 * dpr;
  polyline(sc.path.control_points);
  ctx.stroke();
  ctx.fillStyle = '#2563eb';
  for (const p of sc.path.control_points) { const [x, y] = toScreen(p[0], p[1]); ctx.fillRect(x - 3 * dpr, y - 3 * dpr, 6 * dpr, 6 * dpr); }
  if (app.plan) drawPlan(app.plan, dpr);
  // The driven trail.
  ctx.strokeStyle = '#16a34a';
  ctx.lineWidth = 2 * dpr;
  if (app.trail.length > 1) { polyline(app.trail); ctx.stroke(); }
  if (st && st.pose.x_m !== null) drawChair(st, sc, dpr);
  if (app.edit) drawEdit(dpr);
  drawScaleBar(dpr);
}

// The map's image in world coordinates: pixel (u, v) of the image (top row
// first, the grid's last row) is the grid point g = (r·u, r·(H − v)), at
// o + R(yaw)·g in the world; that affine map composed with the view's.
function drawMap(m, img, dpr) {
  const k = app.view.scale * dpr, r = m.resolution_m, c = Math.cos(m.origin.yaw_rad), s = Math.sin(m.origin.yaw_rad);
  const [ex, ey] = toScreen(m.origin.x_m - s * r * m.height, m.origin.y_m + c * r * m.height);
  ctx.save();
  ctx.imageSmoothingEnabled = false;
  ctx.setTransform(k * c * r, -k * s * r, k * s * r, k * c * r, ex, ey);
  ctx.drawImage(img, 0, 0);
  ctx.restore();
}

// A planned path's preview: dashed, orange, with its goal and heading.
function drawPlan(p, dpr) {
  ctx.strokeStyle = '#ea580c';
  ctx.lineWidth = 3 * dpr;
  ctx.setLineDash([8 * dpr, 5 * dpr]);
  if (p.samples && p.samples.length > 1) { polyline(p.samples); ctx.stroke(); }
  ctx.setLineDash([]);
  if (!p.to) return;
  const h = p.to.heading_deg * Math.PI / 180;
  const [gx, gy] = toScreen(p.to.x_m, p.to.y_m);
  ctx.fillStyle = p.error ? '#dc2626' : '#ea580c';
  ctx.beginPath(); ctx.arc(gx, gy, 5 * dpr, 0, 2 * Math.PI); ctx.fill();
  ctx.lineWidth = 2 * dpr;
  polyline([[p.to.x_m, p.to.y_m], [p.to.x_m + 0.4 * Math.cos(h), p.to.y_m + 0.4 * Math.sin(h)]]);
  ctx.stroke();
}

// A scale bar in metres, bottom right: 1, 2 or 5 × 10^k m, about 120 px.
function drawScaleBar(dpr) {
  const want = 120 / app.view.scale;
  const p = Math.pow(10, Math.floor(Math.log10(want)));
  const m = [5, 2, 1].map((k) => k * p).find((v) => v <= want) || p;
  const px = m * app.view.scale * dpr;
  const x1 = display.width - 14 * dpr, x0 = x1 - px, y = display.height - 16 * dpr;
  ctx.strokeStyle = '#111827';
  ctx.lineWidth = 2 * dpr;
  ctx.beginPath();
  ctx.moveTo(x0, y - 5 * dpr); ctx.lineTo(x0, y); ctx.lineTo(x1, y); ctx.lineTo(x1, y - 5 * dpr);
  ctx.stroke();
  ctx.fillStyle = '#111827';
  ctx.font = (12 * dpr) + 'px system-ui, sans-serif';
  ctx.textAlign = 'center';
  ctx.fillText((m >= 1 ? m.toFixed(0) : m.toPrecision(1)) + ' m', (x0 + x1) / 2, y - 6 * dpr);
  ctx.textAlign = 'start';
  app.scaleBar = { metres: m, pixels: px / dpr };
}

function drawChair(st, sc, dpr) {
  const p = st.pose, th = p.heading_rad, c = Math.cos(th), s = Math.sin(th);
  const body = (x, y) => [p.x_m + c * x - s * y, p.y_m + s * x + c * y];
  // Sonar rays.
  const ring = sc.ring;
  ctx.lineWidth = 1 * dpr;
  ring.angles_rad.forEach((a, i) => {
    const r = st.sonar_m[i];
    const m = body(ring.mount_radius_m * Math.cos(a), ring.mount_radius_m * Math.sin(a));
    const reach = r === null || r === undefined ? ring.max_range_m : r;
    const e = [m[0] + Math.cos(th + a) * reach, m[1] + Math.sin(th + a) * reach];
    ctx.strokeStyle = r === null || r === undefined ? 'rgba(107, 114, 128, 0.15)' : 'rgba(234, 88, 12, 0.8)';
    polyline([m, e]);
    ctx.stroke();
  });
  // The security circle, red while in danger.
  const [cx, cy] = toScreen(p.x_m, p.y_m);
  ctx.beginPath();
  ctx.arc(cx, cy, sc.security_radius_m * app.view.scale * dpr, 0, 2 * Math.PI);
  if (st.danger) { ctx.fillStyle = 'rgba(220, 38, 38, 0.25)'; ctx.fill(); ctx.strokeStyle = '#dc2626'; }
  else ctx.strokeStyle = 'rgba(220, 38, 38, 0.5)';
  ctx.lineWidth = 1.5 * dpr;
  ctx.stroke();
  // Footprint and heading.
  const f = sc.footprint, hl = f.length_m / 2, hw = f.width_m / 2, o = f.offset_m;
  ctx.fillStyle = 'rgba(29, 35, 48, 0.85)';
  polyline([body(o + hl, hw), body(o + hl, -hw), body(o - hl, -hw), body(o - hl, hw)], true);
  ctx.fill();
  ctx.strokeStyle = '#fbbf24';
  ctx.lineWidth = 2.5 * dpr;
  polyline([body(0, 0), body(o + hl + 0.3, 0)]);
  ctx.stroke();
  // The desired point (as the loop computed it) and the error vector
  // l = R − R_d.
  if (st.desired.x_m !== null) {
    const [dx, dy] = toScreen(st.desired.x_m, st.desired.y_m);
    ctx.strokeStyle = '#dc2626';
    ctx.lineWidth = 2 * dpr;
    ctx.beginPath(); ctx.moveTo(dx, dy); ctx.lineTo(cx, cy); ctx.stroke();
    ctx.fillStyle = '#dc2626';
    ctx.beginPath(); ctx.arc(dx, dy, 4 * dpr, 0, 2 * Math.PI); ctx.fill();
  }
  app.lastDrawnPose = { x_m: p.x_m, y_m: p.y_m, heading_rad: th, view_cx: app.view.cx, view_cy: app.view.cy };
}

function drawEdit(dpr) {
  const ed = app.edit;
  ctx.strokeStyle = '#db2777';
  ctx.lineWidth = 1 * dpr;
  if (ed.points.length > 1) { ctx.setLineDash([4 * dpr, 3 * dpr]); polyline(ed.points); ctx.stroke(); ctx.setLineDash([]); }
  if (ed.samples.length > 1) { ctx.lineWidth = 3 * dpr; polyline(ed.samples); ctx.stroke(); }
  ed.points.forEach((p, i) => {
    const [x, y] = toScreen(p[0], p[1]);
    ctx.fillStyle = i === ed.errorIndex ? '#dc2626' : (i === ed.selected ? '#f59e0b' : '#db2777');
    ctx.beginPath(); ctx.arc(x, y, 6 * dpr, 0, 2 * Math.PI); ctx.fill();
    if (i === ed.errorIndex && ed.error) {
      ctx.font = (12 * dpr) + 'px system-ui, sans-serif';
      ctx.fillStyle = '#b91c1c';
      ctx.fillText(ed.error, x + 9 * dpr, y - 9 * dpr);
    }
  });
}

// Frames are drawn only when something changed (a new state, the view,
// the editor): a tablet's battery and a test machine's cores are spared.
let drawn = { st: null, view: '', edit: 0, w: 0, h: 0 };

// Draws what changed. Called at each animation frame, and as soon as a
// state arrives, so that a state is on the canvas without waiting for
// the next frame (browsers without a display run frames irregularly).
export function render() {
  const viewKey = [app.view.cx, app.view.cy, app.view.scale, app.view.follow, app.placing, !!app.mapImage].join(',');
  const editKey = (app.edit ? app.edit.version : -1) + '/' + (app.plan ? app.plan.version : -1);
  const size = display.clientWidth * 10000 + display.clientHeight;
  if (app.st !== drawn.st || viewKey !== drawn.view || editKey !== drawn.edit || size !== drawn.w) {
    const t0 = performance.now();
    drawDisplay();
    if (app.st !== drawn.st) {
      drawFfw();
      // The plots move slowly (20 s wide): 10 redraws a second suffice.
      if (t0 - (drawn.plotsAt || 0) > 100) { drawPlots(); drawn.plotsAt = t0; }
    }
    drawn = { st: app.st, view: viewKey, edit: editKey, w: size, plotsAt: drawn.plotsAt };
    if (app.stats.drawMsAll.length < 20000) app.stats.drawMsAll.push(performance.now() - t0);
  }
  const st = app.st;
  if (st && st.server_ms && st.server_ms !== app.stats.drawnServerMs) {
    // Display lag: from the server's time of a state to the end of the
    // first frame that draws it.
    const s = app.stats;
    s.drawnServerMs = st.server_ms;
    const lag = Date.now() - st.server_ms;
    s.lags.push(lag);
    if (s.lagAll.length < 20000) s.lagAll.push(lag);
    if (s.lags.length > 400) s.lags.shift();
    const sorted = s.lags.slice().sort((a, b) => a - b);
    s.lagP50Ms = sorted[Math.floor(sorted.length * 0.5)];
    s.lagP95Ms = sorted[Math.min(sorted.length - 1, Math.floor(sorted.length * 0.95))];
    s.lagMaxMs = sorted[sorted.length - 1];
    s.frames += 1;
    s.recvLagMs = app.stReceivedMs - st.server_ms;
  }
}
