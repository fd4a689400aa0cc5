//! `--input keyboard`: the terminal's arrow keys as a stick (pure: bytes
//! and times in, stick out; the terminal itself is in [`super::terminal`]).
//!
//! A terminal reports key presses, never releases. So each axis holds an
//! arrow's deflection while its key repeats and returns to neutral
//! [`RELEASE_S`] after the last repeat, longer than a keyboard's repeat
//! delay (250–600 ms), so that holding a key is a steady push and letting
//! go is a stop: a dead-man, as the stick's spring is on a joystick.
//!
//! | key | stick |
//! |---|---|
//! | ↑ / ↓ | forward / back, `±level·fx_max` |
//! | ← / → | left / right normal force, `±level·fy_max` |
//! | space | neutral at once |
//! | `1`…`9`, `0` | level 10 %…90 %, 100 % (default 50 %) |
//! | `q` | leave (sends neutral, then bye) |

use super::StickScale;

/// How long an axis holds after its key's last press or repeat, s.
pub const RELEASE_S: f64 = 0.6;

/// The keyboard's stick: per axis the sign and the time of its last key.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyboardStick {
    level: f64,
    forward: Option<(f64, f64)>,
    sideways: Option<(f64, f64)>,
    pending: Vec<u8>,
    quit: bool,
}

impl Default for KeyboardStick {
    fn default() -> Self {
        Self {
            level: 0.5,
            forward: None,
            sideways: None,
            pending: Vec::new(),
            quit: false,
        }
    }
}

impl KeyboardStick {
    /// The deflection used by the arrows, a fraction of full stick.
    pub fn level(&self) -> f64 {
        self.level
    }

    /// Whether `q` was pressed.
    pub fn quit(&self) -> bool {
        self.quit
    }

    /// Takes the bytes the terminal sent at `t_s`: arrows as `ESC [ A…D`
    /// or `ESC O A…D`; anything unknown is ignored.
    pub fn on_bytes(&mut self, bytes: &[u8], t_s: f64) {
        for &b in bytes {
            self.pending.push(b);
            match self.pending.as_slice() {
                [0x1b] | [0x1b, b'[' | b'O'] => continue,
                [0x1b, b'[' | b'O', k] => match k {
                    b'A' => self.forward = Some((1.0, t_s)),
                    b'B' => self.forward = Some((-1.0, t_s)),
                    b'C' => self.sideways = Some((-1.0, t_s)),
                    b'D' => self.sideways = Some((1.0, t_s)),
                    _ => {}
                },
                [0x1b, ..] => {}
                [b' '] => {
                    self.forward = None;
                    self.sideways = None;
                }
                [b'q' | b'Q'] => self.quit = true,
                [d @ b'1'..=b'9'] => self.level = f64::from(d - b'0') / 10.0,
                [b'0'] => self.level = 1.0,
                _ => {}
            }
            self.pending.clear();
        }
    }

    /// The stick at `t_s`: `(sign·level·fx_max, sign·level·fy_max)`, each
    /// axis neutral once [`RELEASE_S`] has passed since its last key.
    pub fn stick(&mut self, t_s: f64, scale: StickScale) -> (f64, f64) {
        let axis = |a: &mut Option<(f64, f64)>, full: f64| match *a {
            Some((sign, t)) if t_s - t <= RELEASE_S => sign * self.level * full,
            _ => {
                *a = None;
                0.0
            }
        };
        let fx = axis(&mut self.forward, scale.fx_max);
        let fy = axis(&mut self.sideways, scale.fy_max);
        (fx, fy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: StickScale = StickScale {
        fx_max: 10.0,
        fy_max: 8.0,
    };

    #[test]
    fn arrows_hold_while_repeating_and_release_to_neutral() {
        let mut k = KeyboardStick::default();
        assert_eq!(k.stick(0.0, S), (0.0, 0.0));
        k.on_bytes(b"\x1b[A", 0.0);
        assert_eq!(k.stick(0.1, S), (5.0, 0.0));
        // Repeats (every 33 ms) keep it up; a left arrow adds the other axis.
        for i in 1..30 {
            k.on_bytes(b"\x1b[A", f64::from(i) * 0.033);
        }
        k.on_bytes(b"\x1bOD", 1.0);
        assert_eq!(k.stick(1.0, S), (5.0, 4.0));
        // Released: neutral RELEASE_S after each axis's last key.
        assert_eq!(k.stick(29.0 * 0.033 + RELEASE_S + 0.01, S), (0.0, 4.0));
        assert_eq!(k.stick(1.0 + RELEASE_S + 0.01, S), (0.0, 0.0));
        // Right, back, then space: neutral at once.
        k.on_bytes(b"\x1b[C\x1b[B", 2.0);
        assert_eq!(k.stick(2.0, S), (-5.0, -4.0));
        k.on_bytes(b" ", 2.1);
        assert_eq!(k.stick(2.1, S), (0.0, 0.0));
    }

    #[test]
    fn levels_split_sequences_and_quit() {
        let mut k = KeyboardStick::default();
        k.on_bytes(b"0", 0.0);
        // An arrow split across two reads still counts.
        k.on_bytes(b"\x1b", 0.0);
        k.on_bytes(b"[A", 0.0);
        assert_eq!(k.stick(0.0, S), (10.0, 0.0));
        k.on_bytes(b"3\x1b[Zx", 0.1);
        assert!((k.stick(0.1, S).0 - 3.0).abs() < 1e-12);
        assert!(!k.quit());
        k.on_bytes(b"q", 0.2);
        assert!(k.quit());
    }
}
