// The three inputs that make the stick: the on-screen stick while it is
// held, else the arrow keys, else a gamepad. Full deflection is the
// controller's full stick (up is forward, left is +y, as on the chair).
// An input takes over from a higher one only from neutral: when the
// finger lets go while a key or the gamepad is deflected, that input is
// muted until it has come back to neutral (`armed`), so the chair stops
// rather than jump to it.

import { $, app } from './common.js';

export const input = { pointer: null, keys: new Set(), pad: [0, 0], level: 0.5, keysArmed: true, padArmed: true };

/** The stick `[fx, fy]` the inputs show, at full scales `fxMax`, `fyMax`. */
export function currentStick(fxMax, fyMax) {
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

/** Whether no input is held (the stick may still read neutral while held). */
export const nothingHeld = () => !input.pointer && input.keys.size === 0;

/** The on-screen stick; `engage()` is called when a finger lands. */
export function setupStick(engage) {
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

/**
 * The arrow keys (the digits set the level, space lets go);
 * `engage()` on a press, `onDelete()` on Delete or Backspace.
 */
export function setupKeys(engage, onDelete) {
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
    } else if (ev.key === 'Delete' || ev.key === 'Backspace') {
      onDelete();
    }
  });
  window.addEventListener('keyup', (ev) => input.keys.delete(ev.key));
  window.addEventListener('blur', () => input.keys.clear());
}

/** Reads the first connected gamepad; `engage()` when it is first deflected. */
export function pollGamepad(engage) {
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  let pad = null;
  for (const p of pads) if (p && p.connected) { pad = p; break; }
  if (!pad) { input.pad = [0, 0]; return; }
  const dz = (v) => (Math.abs(v) < 0.1 ? 0 : v);
  const x = dz(pad.axes[0] || 0), y = dz(pad.axes[1] || 0);
  input.pad = [-y, -x];
  if ((x !== 0 || y !== 0) && !app.engaged) engage();
}
