// "Plan to here": a goal pose set on the display (press at the goal, drag
// towards its heading; a click keeps the chair's heading), a path planned
// by the server on the map from where the chair stands (POST /api/plan),
// shown as a preview with its figures, and saved to the path library.

import { $, app } from './common.js';
import { api } from './api.js';
import { loadPaths } from './scene.js';

/** Arms or disarms the tool (the next press on the display sets the goal). */
export function armPlan(on) {
  app.planning = on;
  $('plan-pick').classList.toggle('active', on);
  $('map-hint').textContent = on ? 'press at the goal, drag towards its heading (a click keeps the chair\'s heading)' : '';
}

/** Plans to `(x, y)` heading `headingDeg` (null: the chair's heading now). */
export async function planTo(x, y, headingDeg) {
  let h = headingDeg;
  if (h === null) h = app.st && app.st.pose.heading_rad !== null ? app.st.pose.heading_rad * 180 / Math.PI : 0;
  // Wrapped into (−180, 180]: the server takes −360…360.
  h = ((h % 360) + 540) % 360 - 180;
  const to = { x_m: Number(x.toFixed(3)), y_m: Number(y.toFixed(3)), heading_deg: Number(h.toFixed(1)) };
  app.plan = { pending: true, to, samples: [], version: (app.plan ? app.plan.version : 0) + 1 };
  $('plan-error').textContent = '';
  $('plan-figures').textContent = 'planning…';
  try {
    const r = await api('POST', '/api/plan', { to });
    app.plan = { ...r, pending: false, version: app.plan.version + 1 };
    $('plan-figures').textContent = 'length ' + r.length_m.toFixed(2) + ' m · least clearance ' +
      r.min_clearance_m.toFixed(3) + ' m · largest curvature ' + r.max_kappa_per_m.toFixed(2) + ' /m';
    $('plan-save').disabled = false;
  } catch (e) {
    app.plan = { pending: false, to, samples: [], error: e.message, version: app.plan.version + 1 };
    $('plan-figures').textContent = '';
    $('plan-error').textContent = e.message;
    $('plan-save').disabled = true;
  }
}

/** Saves the previewed path under the name typed (PUT /api/paths/NAME). */
export async function savePlan() {
  const p = app.plan;
  if (!p || !p.control_points) { $('plan-error').textContent = 'nothing to save: plan a path first'; return; }
  const name = $('plan-name').value.trim();
  try {
    await api('PUT', '/api/paths/' + encodeURIComponent(name), { control_points: p.control_points });
    $('plan-error').textContent = '';
    $('plan-figures').textContent = 'saved as ' + name + ': choose it under Guide paths to follow it';
    await loadPaths();
  } catch (e) {
    $('plan-error').textContent = e.message;
  }
}

/** Clears the preview. */
export function clearPlan() {
  app.plan = null;
  $('plan-figures').textContent = '';
  $('plan-error').textContent = '';
  $('plan-save').disabled = true;
}
