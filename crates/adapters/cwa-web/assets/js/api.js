// The server: the run's token, JSON requests and WebSockets that show it.

import { $, app } from './common.js';

// The run's token: from the address `cwa serve` printed (?token=…), kept
// in this tab's session storage (this origin's only, port included: a
// cookie would go to every program listening on this host), and dropped
// from the address bar and the history at once.
const TOKEN_KEY = 'cwa-token';
export const token = (() => {
  const given = new URLSearchParams(location.search).get('token');
  if (given !== null) {
    sessionStorage.setItem(TOKEN_KEY, given);
    history.replaceState(null, '', location.pathname);
    return given;
  }
  return sessionStorage.getItem(TOKEN_KEY) || '';
})();

/**
 * A request with the token; every change is sent as JSON (the server
 * refuses anything else). Resolves to the reply's JSON; rejects with the
 * server's `error` (and `index`, the control point at fault).
 */
export async function api(method, url, body) {
  const changes = method !== 'GET';
  const headers = { authorization: 'Bearer ' + token };
  if (changes) headers['content-type'] = 'application/json';
  const r = await fetch(url, {
    method,
    headers,
    body: changes ? JSON.stringify(body === undefined ? {} : body) : undefined,
  });
  let data = null;
  try { data = await r.json(); } catch (_) { data = { error: 'HTTP ' + r.status }; }
  if (r.status === 401) showNoToken();
  if (!r.ok) {
    const e = new Error((data && data.error) || ('HTTP ' + r.status));
    e.index = data && data.index;
    throw e;
  }
  return data;
}

function wsUrl(path) {
  return (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + path;
}

/**
 * A WebSocket to `path`: it shows the token as its subprotocol (a browser
 * cannot set the header); the server echoes it when it accepts.
 */
export const openSocket = (path) => new WebSocket(wsUrl(path), ['cwa.token.' + token]);

/**
 * Without the run's token (the page opened without ?token=…), nothing but
 * the page itself loads: say what to do.
 */
export function showNoToken() {
  app.noToken = true;
  $('safety').textContent = 'no token';
  $('safety').className = 'badge fault';
  $('drive-state').textContent = token
    ? 'This page\'s token is not this server\'s: open the address that cwa serve printed (http://…/?token=…).'
    : 'This page has not got the run\'s token: open the address that cwa serve printed (http://…/?token=…).';
  $('drive-state').className = 'drive-state fault';
}
