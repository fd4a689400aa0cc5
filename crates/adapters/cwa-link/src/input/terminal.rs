//! The terminal side of `--input keyboard`: no line buffering and no
//! echo while driving (signals stay on, so Ctrl-C still stops the client),
//! a thread that reads the key bytes, and a status line on stderr with the
//! stick and the feedback force.

use super::keyboard::KeyboardStick;
use super::{InputError, Sample, StickScale, StickSource};
use std::io::{Read, Write};
use std::sync::mpsc::{Receiver, TryRecvError};

/// Restores the terminal's settings when dropped.
pub struct RawTerminal {
    saved: libc::termios,
}

impl RawTerminal {
    /// Turns off canonical mode and echo on stdin; refuses when stdin is
    /// not a terminal.
    pub fn enter() -> Result<Self, InputError> {
        // SAFETY: isatty, tcgetattr and tcsetattr on fd 0 with a termios
        // owned here.
        unsafe {
            if libc::isatty(0) != 1 {
                return Err(InputError(
                    "--input keyboard needs a terminal: stdin is not a TTY".into(),
                ));
            }
            let mut t: libc::termios = std::mem::zeroed();
            if libc::tcgetattr(0, &mut t) != 0 {
                return Err(InputError(format!(
                    "stdin: cannot read the terminal's settings: {}",
                    std::io::Error::last_os_error()
                )));
            }
            let saved = t;
            t.c_lflag &= !(libc::ICANON | libc::ECHO);
            t.c_cc[libc::VMIN] = 1;
            t.c_cc[libc::VTIME] = 0;
            if libc::tcsetattr(0, libc::TCSANOW, &t) != 0 {
                return Err(InputError(format!(
                    "stdin: cannot set the terminal's mode: {}",
                    std::io::Error::last_os_error()
                )));
            }
            Ok(Self { saved })
        }
    }
}

impl Drop for RawTerminal {
    fn drop(&mut self) {
        // SAFETY: restores the settings read in `enter`.
        unsafe {
            libc::tcsetattr(0, libc::TCSANOW, &self.saved);
        }
    }
}

/// The keyboard as a stick source: key bytes from a reader thread.
pub struct KeyboardSource {
    stick: KeyboardStick,
    keys: Receiver<Vec<u8>>,
    scale: Option<StickScale>,
    rate_hz: f64,
    last_shown_s: f64,
    now_s: f64,
    shown: (f64, f64),
}

impl KeyboardSource {
    /// Starts reading stdin (which must already be in [`RawTerminal`]
    /// mode) and prints the keys' help on stderr.
    pub fn start(rate_hz: f64) -> Result<Self, InputError> {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::Builder::new()
            .name("cwa-keyboard".into())
            .spawn(move || {
                let mut buf = [0u8; 64];
                let mut stdin = std::io::stdin().lock();
                while let Ok(n @ 1..) = stdin.read(&mut buf) {
                    if tx.send(buf[..n].to_vec()).is_err() {
                        break;
                    }
                }
            })
            .map_err(|e| InputError(format!("cannot start the keyboard reader: {e}")))?;
        eprintln!("keyboard: ↑↓ speed, ←→ steer (held keys repeat; release stops), space neutral, 1–9/0 level, q quit");
        Ok(Self {
            stick: KeyboardStick::default(),
            keys: rx,
            scale: None,
            rate_hz,
            last_shown_s: f64::NEG_INFINITY,
            now_s: 0.0,
            shown: (0.0, 0.0),
        })
    }
}

impl StickSource for KeyboardSource {
    fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    fn welcome(&mut self, scale: StickScale) -> Result<(), InputError> {
        self.scale = Some(scale);
        Ok(())
    }

    fn sample(&mut self, t_s: f64) -> Result<Sample, InputError> {
        self.now_s = t_s;
        loop {
            match self.keys.try_recv() {
                Ok(bytes) => self.stick.on_bytes(&bytes, t_s),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    return Err(InputError("stdin: the terminal closed".into()))
                }
            }
        }
        if self.stick.quit() {
            return Ok(Sample::Disconnect);
        }
        let scale = self
            .scale
            .ok_or_else(|| InputError("keyboard: sampled before the handshake".into()))?;
        let (fx, fy) = self.stick.stick(t_s, scale);
        self.shown = (fx, fy);
        Ok(Sample::Stick(fx, fy))
    }

    fn feel(&mut self, ff: (f64, f64)) -> Result<(), InputError> {
        if self.now_s - self.last_shown_s >= 0.1 {
            self.last_shown_s = self.now_s;
            let mut err = std::io::stderr().lock();
            let _ = write!(
                err,
                "\rstick fx {:+6.2} fy {:+6.2} (level {:3.0} %) | feedback fx {:+5.2} fy {:+5.2}   ",
                self.shown.0,
                self.shown.1,
                self.stick.level() * 100.0,
                ff.0,
                ff.1
            );
            let _ = err.flush();
        }
        Ok(())
    }
}
