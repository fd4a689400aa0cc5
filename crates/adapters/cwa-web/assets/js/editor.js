// The guide-path editor: control points placed, moved and deleted on the
// display, the curve previewed by the server, the path saved as a file.

import { $, app } from './common.js';
import { api } from './api.js';
import { loadPaths } from './scene.js';

/** Starts editing `points` (`[[x, y]]`, world frame, m). */
export function startEdit(points) {
  app.edit = { points, samples: [], error: '', errorIndex: null, selected: null, pending: false, dirty: true, version: 0 };
  $('edit-error').textContent = '';
  app.view.follow = false;
  $('follow').checked = false;
  preview();
}

// One preview at a time; a change made meanwhile asks again when it ends.
async function preview() {
  const ed = app.edit;
  if (!ed || ed.pending) return;
  ed.pending = true;
  ed.dirty = false;
  const sent = ed.points.map((p) => p.slice());
  try {
    if (sent.length < 2) {
      ed.samples = [];
      ed.error = sent.length ? 'place at least 2 control points' : '';
      ed.errorIndex = null;
    } else {
      const r = await api('POST', '/api/paths/preview', { control_points: sent });
      ed.samples = r.samples;
      ed.error = '';
      ed.errorIndex = null;
    }
  } catch (e) {
    ed.samples = [];
    ed.error = e.message;
    ed.errorIndex = e.index === undefined ? null : e.index;
  }
  ed.pending = false;
  ed.version += 1;
  $('edit-error').textContent = ed.error;
  if (ed.dirty) preview();
}

/** The points changed: redraw and preview. */
export function changed() {
  if (!app.edit) return;
  app.edit.dirty = true;
  app.edit.version += 1;
  preview();
}

/** Deletes the selected control point, if any. */
export function deleteSelected() {
  const ed = app.edit;
  if (!ed || ed.selected === null) return;
  ed.points.splice(ed.selected, 1);
  ed.selected = null;
  changed();
}

/** Saves the points under the name typed (the server checks both). */
export async function saveEdit() {
  const ed = app.edit;
  const name = $('edit-name').value.trim();
  if (!ed) { $('edit-error').textContent = 'nothing to save: press New, Edit current, or record a walk-through'; return; }
  try {
    await api('PUT', '/api/paths/' + encodeURIComponent(name), { control_points: ed.points });
    ed.error = '';
    ed.errorIndex = null;
    $('edit-error').textContent = '';
    $('edit-hint').textContent = 'saved as ' + name;
    await loadPaths();
  } catch (e) {
    ed.error = e.message;
    ed.errorIndex = e.index === undefined ? null : e.index;
    $('edit-error').textContent = e.message;
  }
}
