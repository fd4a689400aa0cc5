//! The joystick computer's input back ends (`cwa joystick --input KIND`):
//! each is a [`StickSource`] that the client samples at its rate and that
//! is told the feedback force the server sends back.
//!
//! - [`script`]: a TOML script of keyframes (`script:FILE`);
//! - [`evdev_device`]: a Linux force-feedback joystick (`evdev[:DEVICE]`),
//!   with its pure scaling in [`evdev_map`];
//! - [`keyboard`]: the terminal's arrow keys (`keyboard`), with the
//!   terminal's raw mode in [`terminal`].

pub mod evdev_device;
pub mod evdev_map;
pub mod keyboard;
pub mod script;
pub mod terminal;

use thiserror::Error;

/// What a source gives for one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sample {
    /// Send this stick, controller units, x forward, y left.
    Stick(f64, f64),
    /// Send nothing this time (the server then finds the input stale).
    Silent,
    /// Close the connection and end.
    Disconnect,
}

/// An input that failed: what and where. The client then sends neutral
/// and closes, so the chair stops.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// The stick's full scale, from the server's welcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StickScale {
    /// Full forward stick.
    pub fx_max: f64,
    /// Full sideways stick.
    pub fy_max: f64,
}

/// A stick, sampled by the client at [`StickSource::rate_hz`].
pub trait StickSource: Send {
    /// Frames a second to send (50 or more).
    fn rate_hz(&self) -> f64;

    /// Told once, after the handshake, the controller's full stick.
    fn welcome(&mut self, _scale: StickScale) -> Result<(), InputError> {
        Ok(())
    }

    /// The stick at `t_s` seconds after the handshake. Must not block.
    fn sample(&mut self, t_s: f64) -> Result<Sample, InputError>;

    /// The latest feedback force `F_FB` in the chair frame (x forward,
    /// y left, `|F| ≤ 2.5`, thesis note 13), to be played or shown. Must not
    /// block.
    fn feel(&mut self, _ff_in_chair: (f64, f64)) -> Result<(), InputError> {
        Ok(())
    }
}

/// The `--input` kinds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum InputKind {
    /// `script:FILE`.
    Script(String),
    /// `evdev` (the first force-feedback joystick) or `evdev:DEVICE`.
    Evdev(Option<String>),
    /// `keyboard`.
    Keyboard,
}

impl InputKind {
    /// Parses `--input KIND`; the error lists the kinds.
    pub fn parse(s: &str) -> Result<Self, InputError> {
        match s.split_once(':') {
            Some(("script", f)) if !f.is_empty() => Ok(Self::Script(f.into())),
            Some(("evdev", d)) if !d.is_empty() => Ok(Self::Evdev(Some(d.into()))),
            None if s == "evdev" => Ok(Self::Evdev(None)),
            None if s == "keyboard" => Ok(Self::Keyboard),
            _ => Err(InputError(format!(
                "--input {s}: expected evdev, evdev:DEVICE, keyboard or script:FILE"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_parse_and_bad_ones_are_named() {
        assert_eq!(
            InputKind::parse("script:a.toml").unwrap(),
            InputKind::Script("a.toml".into())
        );
        assert_eq!(InputKind::parse("evdev").unwrap(), InputKind::Evdev(None));
        assert_eq!(
            InputKind::parse("evdev:/dev/input/event3").unwrap(),
            InputKind::Evdev(Some("/dev/input/event3".into()))
        );
        assert_eq!(InputKind::parse("keyboard").unwrap(), InputKind::Keyboard);
        for bad in ["script:", "mouse", "evdev:", "keyboard:x"] {
            let e = InputKind::parse(bad).unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains("script:FILE"), "{e}");
        }
    }
}
