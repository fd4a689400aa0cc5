// What is driven: the scene (path, world, chair, ring) and the path files.

import { $, app } from './common.js';
import { api, token } from './api.js';

/** Loads the scene and puts its start pose in the initialisation zone. */
export async function loadScene() {
  app.scene = await api('GET', '/scene');
  $('plan-pick').disabled = !app.scene.map;
  $('plan-hint').textContent = app.scene.map ? 'Press the button, then press at the goal on the map and drag towards its heading.' : 'The scenario has no map to plan on.';
  if (app.scene.map && !app.mapImage) loadMapImage().catch((e) => { $('plan-error').textContent = 'the map image: ' + e.message; });
  const s = app.scene.start;
  $('init-x').value = s.x_m.toFixed(2);
  $('init-y').value = s.y_m.toFixed(2);
  $('init-heading').value = (s.heading_rad * 180 / Math.PI).toFixed(0);
}

/** Lists the path files, the one driven marked. */
export async function loadPaths() {
  const list = $('path-list');
  try {
    const r = await api('GET', '/api/paths');
    list.innerHTML = '';
    const names = r.paths.slice();
    if (names.indexOf(r.current) < 0) names.unshift(r.current);
    for (const name of names) {
      const li = document.createElement('li');
      const b = document.createElement('button');
      b.textContent = name;
      b.dataset.path = name;
      if (name === r.current) b.classList.add('current');
      const isFile = r.paths.indexOf(name) >= 0;
      // The scenario's own path (not a file) is shown, not chosen.
      b.disabled = !isFile;
      b.addEventListener('click', () => selectPath(name, isFile));
      li.appendChild(b);
      list.appendChild(li);
    }
    $('guide-error').textContent = '';
  } catch (e) {
    $('guide-error').textContent = e.message;
  }
}

async function selectPath(name, isFile) {
  if (!isFile) return;
  try {
    await api('POST', '/api/paths/' + encodeURIComponent(name) + '/select');
    await loadScene();
    app.trail = [];
    await loadPaths();
  } catch (e) {
    $('guide-error').textContent = e.message;
  }
}

// The map's image, fetched with the token (an <img> could not show it) and
// decoded once; drawn under everything (display.js).
async function loadMapImage() {
  const r = await fetch(app.scene.map.image, { headers: { authorization: 'Bearer ' + token } });
  if (!r.ok) throw new Error('HTTP ' + r.status);
  const url = URL.createObjectURL(await r.blob());
  const img = new Image();
  await new Promise((ok, fail) => { img.onload = ok; img.onerror = () => fail(new Error('not an image')); img.src = url; });
  app.mapImage = img;
}
