// What every module of the page shares: the element lookup, the page's
// model (also `window.cwa`, for tests and for a look in the console) and
// the page's own error list.

export const $ = (id) => document.getElementById(id);

/** Seconds of history the live plots show. */
export const PLOT_SECONDS = 20;

export const app = {
  scene: null,         // GET /scene: path, world, chair, ring
  st: null,            // latest state from /ws (the server's StateView)
  stReceivedMs: 0,     // when it came, wall clock
  trail: [],           // driven positions [x, y]
  plots: [],           // [t_s, lateral error, lambda, v, |F_FB|]
  view: { cx: 0, cy: 0, scale: 60, follow: true },
  lastDrawnPose: null,
  edit: null,          // { points: [[x, y]], samples, error, errorIndex, selected }
  placing: false,
  mapImage: null,      // the map's image (GET /map.png), once loaded
  planning: false,     // "plan to here" armed
  plan: null,          // POST /api/plan's answer: { to, control_points, samples, length_m, … }
  driving: false,
  engaged: false,
  wtp: false,
  noToken: false,
  stats: { wsMessages: 0, wsRateHz: 0, received: 0, firstMs: 0, lags: [], lagAll: [], drawMsAll: [], lagP50Ms: 0, lagP95Ms: 0, lagMaxMs: 0, frames: 0 },
};
window.cwa = app;

/** Records an error of the page (shown in the status line, read by tests). */
export function showPageError(e) { window.cwaErrors.push(String(e.message || e)); }
