// The CWA's GUI: one page, no build step. It reads the loop's state from
// /ws, draws the display zone, and is one more link client on /link
// (docs/PROTOCOL.md): the link's rules hold for it unchanged.
'use strict';

(function () {
  const $ = (id) => document.getElementById(id);
  const F_MAX = 2.5; // feedback force scale (note 12)
  const PLOT_SECONDS = 20;

  // ---------------------------------------------------------------- state
  const app = {
    scene: null,
    st: null,            // latest state from /ws
    trail: [],           // driven positions [x, y]
    plots: [],           // [t_s, lateral error, lambda, v, |F_FB|]
    view: { cx: 0, cy: 0, scale: 60, follow: true },
    lastDrawnPose: null,
    edit: null,          // { points: [[x, y]], samples, error, errorIndex, selected }
    placing: false,
    driving: false,
    engaged: false,
    wtp: false,
    stats: { wsMessages: 0, wsRateHz: 0, received: 0, firstMs: 0, lags: [], lagAll: [], drawMsAll: [], lagP50Ms: 0, lagP95Ms: 0, lagMaxMs: 0, frames: 0 },
  };
  window.cwa = app;

  // The run's token: from the address `cwa serve` printed (?token=…), kept
  // in this tab's session storage (this origin's only, port included: a
  // cookie would go to every program listening on this host), and dropped
  // from the address bar and the history at once.
  const TOKEN_KEY = 'cwa-token';
  const token = (() => {
    const given = new URLSearchParams(location.search).get('token');
    if (given !== null) {
      sessionStorage.setItem(TOKEN_KEY, given);
      history.replaceState(null, '', location.pathname);
      return given;
    }
    return sessionStorage.getItem(TOKEN_KEY) || '';
  })();

  // Every request shows the token; every change is sent as JSON (the
  // server refuses anything else).
  const api = async (method, url, body) => {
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
  };

  // Without the run's token (the page opened without ?token=…), nothing
  // but the page itself loads: say what to do.
  function showNoToken() {
    app.noToken = true;
    $('safety').textContent = 'no token';
    $('safety').className = 'badge fault';
    $('drive-state').textContent = token
      ? 'This page\'s token is not this server\'s: open the address that cwa serve printed (http://…/?token=…).'
      : 'This page has not got the run\'s token: open the address that cwa serve printed (http://…/?token=…).';
    $('drive-state').className = 'drive-state fault';
  }

  // ---------------------------------------------------------------- scene
  async function loadScene() {
    app.scene = await api('GET', '/scene');
    const s = app.scene.start;
    $('init-x').value = s.x_m.toFixed(2);
    $('init-y').value = s.y_m.toFixed(2);
    $('init-heading').value = (s.heading_rad * 180 / Math.PI).toFixed(0);
    $('beta').value = app.scene.beta;
    $('beta-value').textContent = Number(app.scene.beta).toFixed(2);
  }

  async function loadPaths() {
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

  // ---------------------------------------------------------------- state stream
  // A WebSocket shows the token as its subprotocol (a browser cannot set
  // the header); the server echoes it when it accepts.
  const openSocket = (path) => new WebSocket(wsUrl(path), ['cwa.token.' + token]);

  function connectState() {
    if (app.noToken) return;
    const ws = openSocket('/ws');
    ws.onmessage = (ev) => {
      const st = JSON.parse(ev.data);
      if (st.error) return;
      st.received_ms = Date.now();
      app.st = st;
      app.stats.wsMessages += 1;
      if (!app.stats.received) app.stats.firstMs = st.received_ms;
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
      if (st.received_ms - (app.statusAt || 0) >= 100) { app.statusAt = st.received_ms; showStatus(st); }
      render();
    };
    ws.onclose = () => {
      $('safety').textContent = 'disconnected';
      $('safety').className = 'badge fault';
      setTimeout(connectState, 1000);
    };
  }

  function wsUrl(path) {
    return (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + path;
  }

  setInterval(() => {
    app.stats.wsRateHz = app.stats.wsMessages;
    app.stats.wsMessages = 0;
  }, 1000);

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
  }

  // What the safety state means for the person at the stick, and what to
  // do about it, next to the stick.
  const DRIVE_STATE = {
    inhibited: 'Let the stick return to the centre: the chair moves only after the stick has been at neutral (switch-on inhibit).',
    stale: 'The stick\'s input is late or lost: the chair stops. Hold the stick again, or check the joystick\'s connection.',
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

  // ---------------------------------------------------------------- the link
  // The page sends what its inputs show, nothing else: the server counts
  // the neutral frames, so a touch that lands at neutral and drags at once
  // passes the switch-on inhibit however fast the drag follows.
  const link = { ws: null, seq: 0, welcome: null, fx: 0, fy: 0, feedback: [0, 0] };

  // After this long at neutral with no input held, the page gives the
  // driver's seat back (a joystick may then drive) and stops sending.
  const IDLE_RELEASE_MS = 2000;

  function connectLink() {
    if (app.noToken) return;
    const ws = openSocket('/link');
    link.ws = ws;
    ws.onopen = () => {
      // The upgrade showed the token; the hello over the WebSocket may
      // leave it out.
      ws.send(JSON.stringify({ type: 'hello', version: 2, role: 'drive-if-free', client: 'cwa-gui' }));
    };
    ws.onmessage = (ev) => {
      const m = JSON.parse(ev.data);
      if (m.type === 'welcome') link.welcome = m;
      else if (m.type === 'feedback') {
        app.driving = m.driving;
        link.feedback = [m.ffx, m.ffy];
      } else if (m.type === 'error' || m.type === 'refused') {
        $('drive-hint').textContent = 'link: ' + m.reason;
      }
    };
    ws.onclose = () => {
      link.ws = null;
      link.welcome = null;
      app.driving = false;
      setTimeout(connectLink, 1000);
    };
  }

  // Leaving the page (closing, reloading, navigating away, or being put in
  // the back-forward cache) ends the link at once, so the server frees the
  // driver's place and stops the chair.
  window.addEventListener('pagehide', () => {
    if (link.ws && link.ws.readyState === 1) {
      link.ws.send(JSON.stringify({ type: 'bye' }));
      link.ws.close();
    }
  });

  // The stick from the three inputs: the on-screen stick while it is
  // held, else the arrow keys, else a gamepad. Full deflection is the
  // controller's full stick (note 12's axes: up is forward, left is +y).
  // An input takes over from a higher one only from neutral: when the
  // finger lets go while a key or the gamepad is deflected, that input is
  // muted until it has come back to neutral (`armed`), so the chair stops
  // rather than jump to it.
  const input = { pointer: null, keys: new Set(), pad: [0, 0], level: 0.5, keysArmed: true, padArmed: true };

  function currentStick() {
    const w = link.welcome;
    const fxMax = w ? w.fx_max : 1, fyMax = w ? w.fy_max : 1;
    if (input.pointer) {
      input.keysArmed = input.keysArmed && input.keys.size === 0;
      input.padArmed = false;
      return [input.pointer[0] * fxMax, input.pointer[1] * fyMax];
    }
    if (input.keys.size === 0) input.keysArmed = true;
    if (input.keys.size) {
      input.padArmed = false;
      if (!input.keysArmed) return [0, 0];
      const k = input.keys;
      const fwd = (k.has('ArrowUp') ? 1 : 0) - (k.has('ArrowDown') ? 1 : 0);
      const left = (k.has('ArrowLeft') ? 1 : 0) - (k.has('ArrowRight') ? 1 : 0);
      return [fwd * input.level * fxMax, left * input.level * fyMax];
    }
    if (input.pad[0] === 0 && input.pad[1] === 0) input.padArmed = true;
    if (!input.padArmed) return [0, 0];
    return [input.pad[0] * fxMax, input.pad[1] * fyMax];
  }

  // One stick frame, the inputs as they are. After IDLE_RELEASE_MS at
  // neutral with nothing held, the seat is given back and frames stop.
  function sendFrame() {
    if (!link.ws || link.ws.readyState !== 1 || !link.welcome || !app.engaged) return;
    const [fx, fy] = currentStick();
    const now = performance.now();
    const idle = fx === 0 && fy === 0 && !input.pointer && input.keys.size === 0;
    if (!idle) app.neutralSince = 0;
    else if (!app.neutralSince) app.neutralSince = now;
    else if (now - app.neutralSince > IDLE_RELEASE_MS) {
      app.engaged = false;
      app.neutralSince = 0;
      link.ws.send(JSON.stringify({ type: 'release', seq: link.seq++ }));
      return;
    }
    link.fx = fx;
    link.fy = fy;
    link.ws.send(JSON.stringify({ type: 'stick', seq: link.seq++, fx, fy }));
  }

  // Frames at 50 Hz once the user has touched an input; a page that has
  // not only watches. (A hidden tab's timers slow down: the server then
  // finds the input stale and stops the chair.)
  setInterval(sendFrame, 20);

  // A gesture begins: frames flow from now on, the first one at once (not
  // on the next tick).
  function engage() {
    app.engaged = true;
    sendFrame();
  }

  function setupStick() {
    const el = $('stick');
    const knob = el.querySelector('.knob');
    const place = (dx, dy) => {
      const r = el.clientWidth / 2;
      knob.style.left = (r - 27 + dx * (r - 27)) + 'px';
      knob.style.top = (r - 27 + dy * (r - 27)) + 'px';
    };
    // A finger put down on the knob grabs it where it lands: the stick is
    // at neutral there (the dead zone round the knob), and the drag moves
    // it from there. Put down on the ring, it is deflected at once (and
    // the switch-on inhibit holds the chair until it comes back).
    let grab = [0, 0];
    const read = (ev) => {
      const rect = el.getBoundingClientRect();
      const r = rect.width / 2;
      let dx = (ev.clientX - rect.left - r - grab[0]) / (r - 27);
      let dy = (ev.clientY - rect.top - r - grab[1]) / (r - 27);
      const n = Math.hypot(dx, dy);
      if (n > 1) { dx /= n; dy /= n; }
      place(dx, dy);
      // A small dead zone round the centre: a finger put down there is
      // neutral (the switch-on inhibit waits for neutral).
      if (n < 0.08) { dx = 0; dy = 0; }
      // Screen up (−dy) is forward; screen left (−dx) is +y.
      input.pointer = [-dy, -dx];
    };
    el.addEventListener('pointerdown', (ev) => {
      const rect = el.getBoundingClientRect();
      const r = rect.width / 2;
      const at = [ev.clientX - rect.left - r, ev.clientY - rect.top - r];
      const onKnob = Math.hypot(at[0], at[1]) <= 27;
      grab = onKnob ? at : [0, 0];
      el.setPointerCapture(ev.pointerId);
      el.classList.add('engaged');
      read(ev);
      engage();
      ev.preventDefault();
    });
    el.addEventListener('pointermove', (ev) => { if (input.pointer) read(ev); });
    const release = () => {
      input.pointer = null;
      el.classList.remove('engaged');
      place(0, 0);
    };
    el.addEventListener('pointerup', release);
    el.addEventListener('pointercancel', release);
    el.addEventListener('lostpointercapture', release);
  }

  function setupKeys() {
    const arrows = ['ArrowUp', 'ArrowDown', 'ArrowLeft', 'ArrowRight'];
    window.addEventListener('keydown', (ev) => {
      if (ev.target && (ev.target.tagName === 'INPUT' || ev.target.tagName === 'TEXTAREA')) return;
      if (arrows.indexOf(ev.key) >= 0) {
        // The frame before the press shows the inputs as they were (at
        // neutral, unless another input is deflected), then the press.
        if (!ev.repeat && input.keys.size === 0 && !input.pointer) engage();
        input.keys.add(ev.key);
        if (!ev.repeat) engage();
        ev.preventDefault();
      } else if (ev.key === ' ') {
        input.keys.clear();
      } else if (ev.key >= '1' && ev.key <= '9') {
        input.level = Number(ev.key) / 10;
      } else if (ev.key === '0') {
        input.level = 1;
      } else if ((ev.key === 'Delete' || ev.key === 'Backspace') && app.edit) {
        deleteSelected();
      }
    });
    window.addEventListener('keyup', (ev) => input.keys.delete(ev.key));
    window.addEventListener('blur', () => input.keys.clear());
  }

  function pollGamepad() {
    const pads = navigator.getGamepads ? navigator.getGamepads() : [];
    let pad = null;
    for (const p of pads) if (p && p.connected) { pad = p; break; }
    if (!pad) { input.pad = [0, 0]; return; }
    const dz = (v) => (Math.abs(v) < 0.1 ? 0 : v);
    const x = dz(pad.axes[0] || 0), y = dz(pad.axes[1] || 0);
    input.pad = [-y, -x];
    if ((x !== 0 || y !== 0) && !app.engaged) engage();
  }

  // ---------------------------------------------------------------- controls
  function setupControls() {
    for (const btn of document.querySelectorAll('[data-mode]')) {
      btn.addEventListener('click', () => api('POST', '/api/mode', { mode: btn.dataset.mode }).catch(showPageError));
    }
    $('beta').addEventListener('input', () => { $('beta-value').textContent = Number($('beta').value).toFixed(2); });
    $('beta').addEventListener('change', () => {
      api('POST', '/api/beta', { beta: Number($('beta').value) })
        .then((r) => { $('beta-value').textContent = r.beta.toFixed(2) + ' (l_max ' + r.l_max_m.toFixed(2) + ' m)'; })
        .catch(showPageError);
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

  function showPageError(e) { window.cwaErrors.push(String(e.message || e)); }

  // ---------------------------------------------------------------- editor
  function startEdit(points) {
    app.edit = { points, samples: [], error: '', errorIndex: null, selected: null, pending: false, dirty: true, version: 0 };
    $('edit-error').textContent = '';
    app.view.follow = false;
    $('follow').checked = false;
    preview();
  }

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

  function changed() {
    if (!app.edit) return;
    app.edit.dirty = true;
    app.edit.version += 1;
    preview();
  }

  function deleteSelected() {
    const ed = app.edit;
    if (!ed || ed.selected === null) return;
    ed.points.splice(ed.selected, 1);
    ed.selected = null;
    changed();
  }

  async function saveEdit() {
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

  // ---------------------------------------------------------------- display
  const display = $('display');
  const ctx = display.getContext('2d');

  function resize(canvas) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    return dpr;
  }

  const toScreen = (x, y) => {
    const v = app.view, dpr = window.devicePixelRatio || 1;
    return [display.width / 2 + (x - v.cx) * v.scale * dpr, display.height / 2 - (y - v.cy) * v.scale * dpr];
  };
  const toWorld = (px, py) => {
    const v = app.view, dpr = window.devicePixelRatio || 1;
    return [v.cx + (px * dpr - display.width / 2) / (v.scale * dpr), v.cy - (py * dpr - display.height / 2) / (v.scale * dpr)];
  };

  // "fit": the whole scene in view: the path, the obstacles and lines, and
  // the chair with its security region, where it stands now and where it
  // starts.
  function fitView() {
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

  function desiredPoint(s) {
    const smp = app.scene.path.samples;
    if (!smp.length) return null;
    let lo = 0, hi = smp.length - 1;
    if (s <= smp[0][2]) return smp[0];
    if (s >= smp[hi][2]) return smp[hi];
    while (hi - lo > 1) { const m = (lo + hi) >> 1; if (smp[m][2] <= s) lo = m; else hi = m; }
    const a = smp[lo], b = smp[hi], t = (s - a[2]) / Math.max(1e-9, b[2] - a[2]);
    return [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
  }

  function drawDisplay() {
    const dpr = resize(display);
    const sc = app.scene, st = app.st;
    ctx.clearRect(0, 0, display.width, display.height);
    if (!sc) return;
    if (app.view.follow && st && st.pose.x_m !== null) { app.view.cx = st.pose.x_m; app.view.cy = st.pose.y_m; }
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
    // Obstacles and lines.
    ctx.fillStyle = '#9ca3af';
    ctx.strokeStyle = '#4b5563';
    for (const o of sc.obstacles) { polyline(o, true); ctx.fill(); ctx.stroke(); }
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
    // The driven trail.
    ctx.strokeStyle = '#16a34a';
    ctx.lineWidth = 2 * dpr;
    if (app.trail.length > 1) { polyline(app.trail); ctx.stroke(); }
    if (st && st.pose.x_m !== null) drawChair(st, sc, dpr);
    if (app.edit) drawEdit(dpr);
    drawScaleBar(dpr);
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
    // The desired point and the error vector l = R − R_d.
    const d = desiredPoint(st.s_d_m);
    if (d) {
      const [dx, dy] = toScreen(d[0], d[1]);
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

  // Pointer on the display: panning, placing the initial pose, editing.
  function setupDisplayPointer() {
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

  // ---------------------------------------------------------------- force-feedback window
  function drawFfw() {
    const c = $('ffw'), g = c.getContext('2d');
    resize(c);
    const w = c.width, h = c.height, r = Math.min(w, h) / 2 - 6;
    g.clearRect(0, 0, w, h);
    g.strokeStyle = '#d1d5db';
    g.beginPath(); g.arc(w / 2, h / 2, r, 0, 2 * Math.PI); g.moveTo(w / 2 - r, h / 2); g.lineTo(w / 2 + r, h / 2); g.moveTo(w / 2, h / 2 - r); g.lineTo(w / 2, h / 2 + r); g.stroke();
    const st = app.st;
    if (!st || !app.scene) return;
    // Up the window is forward (+x), left is +y: as the stick is held.
    const dot = (fx, fy, color) => {
      g.fillStyle = color;
      g.beginPath(); g.arc(w / 2 - fy * r, h / 2 - fx * r, 6, 0, 2 * Math.PI); g.fill();
    };
    dot(st.stick.fx / app.scene.fx_max, st.stick.fy / app.scene.fy_max, '#1d4ed8');
    dot(st.feedback.fx / F_MAX, st.feedback.fy / F_MAX, '#dc2626');
    if (Date.now() - (app.ffwTextAt || 0) < 100) return;
    app.ffwTextAt = Date.now();
    $('ffw-values').innerHTML =
      '<span style="color:#1d4ed8">● stick ' + st.stick.fx.toFixed(2) + ', ' + st.stick.fy.toFixed(2) + '</span><br>' +
      '<span style="color:#dc2626">● F_FB ' + st.feedback.fx.toFixed(2) + ', ' + st.feedback.fy.toFixed(2) + '</span>' +
      (st.feedback_on ? '' : ' (off)');
  }

  // ---------------------------------------------------------------- live plots
  function drawPlots() {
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

  // ---------------------------------------------------------------- frame loop
  // Frames are drawn only when something changed (a new state, the view,
  // the editor): a tablet's battery and a test machine's cores are spared.
  let drawn = { st: null, view: '', edit: 0, w: 0, h: 0 };
  function frame() {
    pollGamepad();
    render();
    requestAnimationFrame(frame);
  }

  // Draws what changed. Called at each animation frame, and as soon as a
  // state arrives, so that a state is on the canvas without waiting for
  // the next frame (browsers without a display run frames irregularly).
  function render() {
    const viewKey = [app.view.cx, app.view.cy, app.view.scale, app.view.follow, app.placing].join(',');
    const editKey = app.edit ? app.edit.version : -1;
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
      s.recvLagMs = st.received_ms - st.server_ms;
    }
  }

  // ---------------------------------------------------------------- start
  async function start() {
    setupStick();
    setupKeys();
    setupControls();
    setupDisplayPointer();
    if (!token) { showNoToken(); return; }
    await loadScene();
    await loadPaths();
    connectState();
    connectLink();
    requestAnimationFrame(frame);
    window.cwaReady = true;
  }
  // A refused token is said on the page (showNoToken), not an error.
  start().catch((e) => { if (!app.noToken) showPageError(e); });
})();
