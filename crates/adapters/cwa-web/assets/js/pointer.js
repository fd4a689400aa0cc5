// The pointer on the display: panning, zooming, placing the initial pose,
// setting a goal to plan to, and editing the control points.

import { $, app } from './common.js';
import { toScreen, toWorld } from './display.js';
import { changed, deleteSelected } from './editor.js';
import { armPlan, planTo } from './planner.js';

const display = $('display');

// Pointer on the display: panning, placing the initial pose, editing.
export function setupDisplayPointer() {
  let drag = null;
  const hit = (px, py) => {
    const ed = app.edit;
    if (!ed) return null;
    const dpr = window.devicePixelRatio || 1;
    for (let i = ed.points.length - 1; i >= 0; i--) {
      const [x, y] = toScreen(ed.points[i][0], ed.points[i][1]);
      if (Math.hypot(x - px * dpr, y - py * dpr) < 10 * dpr) return i;
    }
    return null;
  };
  const segment = (px, py) => {
    const ed = app.edit, dpr = window.devicePixelRatio || 1;
    let best = null, bestD = 8 * dpr;
    for (let i = 0; i + 1 < ed.points.length; i++) {
      const [ax, ay] = toScreen(ed.points[i][0], ed.points[i][1]);
      const [bx, by] = toScreen(ed.points[i + 1][0], ed.points[i + 1][1]);
      const qx = px * dpr, qy = py * dpr, vx = bx - ax, vy = by - ay;
      const t = Math.max(0, Math.min(1, ((qx - ax) * vx + (qy - ay) * vy) / Math.max(1e-9, vx * vx + vy * vy)));
      const d = Math.hypot(ax + t * vx - qx, ay + t * vy - qy);
      if (t > 0 && t < 1 && d < bestD) { bestD = d; best = i + 1; }
    }
    return best;
  };
  const local = (ev) => { const r = display.getBoundingClientRect(); return [ev.clientX - r.left, ev.clientY - r.top]; };
  display.addEventListener('pointerdown', (ev) => {
    display.setPointerCapture(ev.pointerId);
    const [px, py] = local(ev);
    const w = toWorld(px, py);
    if (app.placing) { drag = { kind: 'place', at: w }; return; }
    if (app.planning) { drag = { kind: 'goal', at: w, heading: null }; return; }
    if (app.edit) {
      const i = hit(px, py);
      if (i !== null) { app.edit.selected = i; drag = { kind: 'point', i }; return; }
      const at = segment(px, py);
      const p = [Number(w[0].toFixed(3)), Number(w[1].toFixed(3))];
      if (at !== null) app.edit.points.splice(at, 0, p); else app.edit.points.push(p);
      app.edit.selected = at !== null ? at : app.edit.points.length - 1;
      changed();
      drag = { kind: 'point', i: app.edit.selected };
      return;
    }
    drag = { kind: 'pan', px, py, cx: app.view.cx, cy: app.view.cy };
    app.view.follow = false;
    $('follow').checked = false;
  });
  display.addEventListener('pointermove', (ev) => {
    if (!drag) return;
    const [px, py] = local(ev);
    if (drag.kind === 'pan') {
      app.view.cx = drag.cx - (px - drag.px) / app.view.scale;
      app.view.cy = drag.cy + (py - drag.py) / app.view.scale;
    } else if (drag.kind === 'point') {
      const w = toWorld(px, py);
      app.edit.points[drag.i] = [Number(w[0].toFixed(3)), Number(w[1].toFixed(3))];
      changed();
    } else if (drag.kind === 'place') {
      const w = toWorld(px, py);
      const h = Math.atan2(w[1] - drag.at[1], w[0] - drag.at[0]);
      if (Math.hypot(w[0] - drag.at[0], w[1] - drag.at[1]) > 0.05) $('init-heading').value = (h * 180 / Math.PI).toFixed(0);
    } else if (drag.kind === 'goal') {
      // A drag of more than 5 cm sets the goal's heading.
      const w = toWorld(px, py);
      if (Math.hypot(w[0] - drag.at[0], w[1] - drag.at[1]) > 0.05) drag.heading = Math.atan2(w[1] - drag.at[1], w[0] - drag.at[0]) * 180 / Math.PI;
    }
  });
  display.addEventListener('pointerup', () => {
    if (drag && drag.kind === 'place') {
      $('init-x').value = drag.at[0].toFixed(2);
      $('init-y').value = drag.at[1].toFixed(2);
      app.placing = false;
      $('init-pick').classList.remove('active');
      $('map-hint').textContent = 'press Reset to place the chair there';
    }
    if (drag && drag.kind === 'goal') {
      armPlan(false);
      planTo(drag.at[0], drag.at[1], drag.heading);
    }
    drag = null;
  });
  display.addEventListener('dblclick', (ev) => {
    const [px, py] = local(ev);
    const i = hit(px, py);
    if (i !== null) { app.edit.selected = i; deleteSelected(); }
  });
  display.addEventListener('wheel', (ev) => {
    ev.preventDefault();
    app.view.scale = Math.max(2, Math.min(800, app.view.scale * (ev.deltaY < 0 ? 1.15 : 1 / 1.15)));
  }, { passive: false });
}
