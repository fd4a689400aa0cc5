// The control zones: mode, β, force feedback, the initial pose, the view,
// the editor's buttons, "plan to here" and walk-through programming.

import { $, app, showPageError } from './common.js';
import { api } from './api.js';
import { fitView } from './display.js';
import { deleteSelected, saveEdit, startEdit } from './editor.js';
import { armPlan, clearPlan, savePlan } from './planner.js';

export function setupControls() {
  for (const btn of document.querySelectorAll('[data-mode]')) {
    btn.addEventListener('click', () => api('POST', '/api/mode', { mode: btn.dataset.mode }).catch(showPageError));
  }
  $('beta').addEventListener('input', () => { $('beta-value').textContent = Number($('beta').value).toFixed(2); });
  $('beta').addEventListener('change', () => {
    api('POST', '/api/beta', { beta: Number($('beta').value) })
      .then((r) => { $('beta-value').textContent = r.beta.toFixed(2) + ' (l_max ' + r.l_max_m.toFixed(2) + ' m)'; })
      // Refused by the loop: its reason, next to the slider.
      .catch((e) => { $('beta-value').textContent = e.message; });
  });
  $('feedback').addEventListener('change', () => api('POST', '/api/feedback', { on: $('feedback').checked }).catch(showPageError));
  $('reset').addEventListener('click', async () => {
    try {
      await api('POST', '/api/reset', {
        x_m: Number($('init-x').value),
        y_m: Number($('init-y').value),
        heading_rad: Number($('init-heading').value) * Math.PI / 180,
      });
      app.trail = [];
      $('init-error').textContent = '';
    } catch (e) {
      $('init-error').textContent = e.message;
    }
  });
  $('init-pick').addEventListener('click', () => {
    app.placing = !app.placing;
    if (app.placing) armPlan(false);
    $('init-pick').classList.toggle('active', app.placing);
    $('map-hint').textContent = app.placing ? 'press at the chair\'s place, drag towards its heading' : '';
  });
  $('follow').addEventListener('change', () => { app.view.follow = $('follow').checked; });
  $('zoom-in').addEventListener('click', () => { app.view.scale *= 1.25; });
  $('zoom-out').addEventListener('click', () => { app.view.scale /= 1.25; });
  $('fit').addEventListener('click', fitView);
  // Editor.
  $('edit-new').addEventListener('click', () => startEdit([]));
  $('edit-load').addEventListener('click', () => startEdit(app.scene ? app.scene.path.control_points.map((p) => p.slice()) : []));
  $('edit-delete').addEventListener('click', deleteSelected);
  $('edit-cancel').addEventListener('click', () => { app.edit = null; $('edit-error').textContent = ''; });
  $('edit-save').addEventListener('click', saveEdit);
  // Plan to here.
  $('plan-pick').addEventListener('click', () => {
    if (!app.planning) { app.placing = false; $('init-pick').classList.remove('active'); }
    armPlan(!app.planning);
  });
  $('plan-save').addEventListener('click', savePlan);
  $('plan-clear').addEventListener('click', clearPlan);
  // Walk-through programming.
  $('wtp-record').addEventListener('click', async () => {
    try {
      const r = await api('POST', '/api/wtp/start');
      app.wtp = true;
      $('wtp-record').disabled = true;
      $('wtp-stop').disabled = false;
      $('wtp-status').textContent = 'recording in ' + r.mode + ' mode…';
    } catch (e) { $('wtp-status').textContent = e.message; }
  });
  $('wtp-stop').addEventListener('click', async () => {
    try {
      const body = { every_m: Number($('wtp-every').value) };
      const fit = $('wtp-fit').value.trim();
      if (fit) body.fit = Math.max(2, Math.round(Number(fit)));
      const r = await api('POST', '/api/wtp/stop', body);
      app.wtp = false;
      $('wtp-record').disabled = false;
      $('wtp-stop').disabled = true;
      $('wtp-status').textContent = (r.renewed ? 'path renewed from the deviation: ' : 'recorded: ') +
        r.control_points.length + ' control points from ' + r.recorded_points + ' samples; edit and save';
      startEdit(r.control_points);
    } catch (e) {
      app.wtp = false;
      $('wtp-record').disabled = false;
      $('wtp-stop').disabled = true;
      $('wtp-status').textContent = e.message;
    }
  });
}
