//! `--input evdev[:DEVICE]`: a Linux force-feedback joystick read through
//! evdev. The stick's `ABS_X`/`ABS_Y` are read at every frame (one
//! `EVIOCGABS` query each, never blocking) and mapped by thesis note 12 so that
//! full deflection is the controller's full stick; one `FF_CONSTANT`
//! effect is uploaded and its direction and level follow the feedback
//! force the server sends back.
//!
//! A device that is missing, unreadable, without the two axes, or that
//! fails while driving is an [`InputError`] naming its path; the client
//! then sends neutral and closes, so the chair stops. A joystick without
//! `FF_CONSTANT` still drives, with a warning, and plays no force.

use super::evdev_map::{effect_from_force, AxisRange, ConstantEffect};
use super::{InputError, Sample, StickScale, StickSource};
use cwa_world::feedback::stick_from_device;
use evdev::{AbsoluteAxisCode, Device, FFEffect, FFEffectCode, FFEffectData, FFEffectKind};
use std::path::{Path, PathBuf};

/// Where joysticks are looked for when no device is named.
pub const DEVICE_DIR: &str = "/dev/input";

/// An open force-feedback joystick.
pub struct EvdevStick {
    path: PathBuf,
    device: Device,
    x: AxisRange,
    y: AxisRange,
    scale: Option<StickScale>,
    rate_hz: f64,
    effect: Option<FFEffect>,
    playing: ConstantEffect,
    /// Why no force is played, if none is.
    pub no_force: Option<String>,
}

fn range_of(device: &Device, code: AbsoluteAxisCode, path: &Path) -> Result<AxisRange, InputError> {
    let name = if code == AbsoluteAxisCode::ABS_X {
        "ABS_X"
    } else {
        "ABS_Y"
    };
    let info = device
        .get_absinfo()
        .map_err(|e| InputError(format!("{}: cannot read the axes: {e}", path.display())))?
        .find(|(c, _)| *c == code)
        .map(|(_, i)| AxisRange {
            minimum: i.minimum(),
            maximum: i.maximum(),
            flat: i.flat(),
        })
        .ok_or_else(|| {
            InputError(format!(
                "{}: the device has no {name} axis: not a joystick",
                path.display()
            ))
        })?;
    info.validate(name)
        .map_err(|e| InputError(format!("{}: {e}", path.display())))?;
    Ok(info)
}

fn has_ff_constant(device: &Device) -> bool {
    device
        .supported_ff()
        .is_some_and(|ff| ff.contains(FFEffectCode::FF_CONSTANT))
}

impl EvdevStick {
    /// Opens `path` (or, with `None`, the first device under
    /// `/dev/input` with both axes and `FF_CONSTANT`, else the first with
    /// both axes), sending at `rate_hz`.
    pub fn open(path: Option<&Path>, rate_hz: f64) -> Result<Self, InputError> {
        let (path, device) = match path {
            Some(p) => {
                if !p.exists() {
                    return Err(InputError(format!(
                        "{}: no such device (is the joystick plugged in? `ls {DEVICE_DIR}` lists the devices)",
                        p.display()
                    )));
                }
                let d = Device::open(p).map_err(|e| {
                    InputError(format!(
                        "{}: cannot open: {e} (reading it needs the `input` group or root)",
                        p.display()
                    ))
                })?;
                (p.to_path_buf(), d)
            }
            None => find_joystick()?,
        };
        let x = range_of(&device, AbsoluteAxisCode::ABS_X, &path)?;
        let y = range_of(&device, AbsoluteAxisCode::ABS_Y, &path)?;
        let no_force = (!has_ff_constant(&device)).then(|| {
            format!(
                "{}: the device has no FF_CONSTANT effect; no force is played",
                path.display()
            )
        });
        Ok(Self {
            path,
            device,
            x,
            y,
            scale: None,
            rate_hz,
            effect: None,
            playing: ConstantEffect {
                direction: 0,
                level: 0,
            },
            no_force,
        })
    }

    /// The device's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn fault(&self, what: &str, e: std::io::Error) -> InputError {
        InputError(format!("{}: {what}: {e}", self.path.display()))
    }

    fn data(e: ConstantEffect) -> FFEffectData {
        FFEffectData {
            direction: e.direction,
            trigger: evdev::FFTrigger::default(),
            // Length 0: played until stopped or updated.
            replay: evdev::FFReplay {
                length: 0,
                delay: 0,
            },
            kind: FFEffectKind::Constant {
                level: e.level,
                envelope: evdev::FFEnvelope {
                    attack_length: 0,
                    attack_level: 0,
                    fade_length: 0,
                    fade_level: 0,
                },
            },
        }
    }
}

/// The first joystick under `/dev/input`, preferring one with
/// `FF_CONSTANT`; the error says what was looked at.
fn find_joystick() -> Result<(PathBuf, Device), InputError> {
    let mut fallback = None;
    let mut seen = 0;
    for (path, d) in evdev::enumerate() {
        seen += 1;
        let axes = d.supported_absolute_axes().is_some_and(|a| {
            a.contains(AbsoluteAxisCode::ABS_X) && a.contains(AbsoluteAxisCode::ABS_Y)
        });
        if !axes {
            continue;
        }
        if has_ff_constant(&d) {
            return Ok((path, d));
        }
        if fallback.is_none() {
            fallback = Some((path, d));
        }
    }
    fallback.ok_or_else(|| {
        InputError(format!(
            "no joystick found under {DEVICE_DIR} ({seen} readable devices, none with ABS_X and ABS_Y); name one with --input evdev:/dev/input/eventN"
        ))
    })
}

impl StickSource for EvdevStick {
    fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    fn welcome(&mut self, scale: StickScale) -> Result<(), InputError> {
        self.scale = Some(scale);
        if self.no_force.is_some() {
            return Ok(());
        }
        let mut effect = self
            .device
            .upload_ff_effect(Self::data(self.playing))
            .map_err(|e| self.fault("cannot upload the FF_CONSTANT effect", e))?;
        effect
            .play(1)
            .map_err(|e| self.fault("cannot play the effect", e))?;
        self.effect = Some(effect);
        Ok(())
    }

    fn sample(&mut self, _t_s: f64) -> Result<Sample, InputError> {
        let scale = self
            .scale
            .ok_or_else(|| InputError("evdev: sampled before the handshake".into()))?;
        let abs = self
            .device
            .get_abs_state()
            .map_err(|e| self.fault("cannot read the stick (unplugged?)", e))?;
        let raw_x = abs[AbsoluteAxisCode::ABS_X.0 as usize].value;
        let raw_y = abs[AbsoluteAxisCode::ABS_Y.0 as usize].value;
        let stick = stick_from_device(
            self.x.to_device_units(raw_x),
            self.y.to_device_units(raw_y),
            scale.fx_max,
            scale.fy_max,
        )
        .map_err(|e| InputError(format!("{}: {e}", self.path.display())))?;
        Ok(Sample::Stick(stick.x, stick.y))
    }

    fn feel(&mut self, ff_in_chair: (f64, f64)) -> Result<(), InputError> {
        let wanted = effect_from_force(ff_in_chair);
        if wanted == self.playing {
            return Ok(());
        }
        if let Some(effect) = self.effect.as_mut() {
            if let Err(e) = effect.update(Self::data(wanted)) {
                return Err(InputError(format!(
                    "{}: cannot update the force: {e}",
                    self.path.display()
                )));
            }
        }
        self.playing = wanted;
        Ok(())
    }
}

impl Drop for EvdevStick {
    fn drop(&mut self) {
        if let Some(e) = self.effect.as_mut() {
            let _ = e.stop();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_device_names_its_path() {
        let e = EvdevStick::open(Some(Path::new("/dev/input/event-cwa-none")), 50.0)
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("/dev/input/event-cwa-none") && e.contains("no such device"),
            "{e}"
        );
        // A file that is not a device is refused, naming it.
        let dir_guard = tempfile::Builder::new()
            .prefix("cwa-evdev-")
            .tempdir()
            .unwrap();
        let dir = dir_guard.path().to_path_buf();
        let f = dir.join("not-a-device");
        std::fs::write(&f, b"hello").unwrap();
        let e = EvdevStick::open(Some(&f), 50.0).err().unwrap().to_string();
        assert!(e.contains("not-a-device"), "{e}");
    }

    /// Where `/dev/uinput` exists (and may be written), a virtual
    /// force-feedback joystick is created: its axes are set, read through
    /// [`EvdevStick`], and the effects the stick uploads are checked
    /// against thesis note 12's scaling worked by hand. Elsewhere the test says
    /// why it is skipped.
    #[test]
    fn a_virtual_ff_joystick_reads_its_axes_and_receives_the_effects() {
        use evdev::uinput::VirtualDevice;
        use evdev::{
            AbsInfo, AttributeSet, EventSummary, EventType, InputEvent, UInputCode, UinputAbsSetup,
        };
        let uinput = Path::new("/dev/uinput");
        if !uinput.exists() {
            eprintln!(
                "skipped: {} does not exist on this machine (no virtual input devices)",
                uinput.display()
            );
            return;
        }
        let axis = |code| UinputAbsSetup::new(code, AbsInfo::new(0, -1000, 1000, 0, 0, 0));
        let built = VirtualDevice::builder().and_then(|b| {
            b.name("cwa test force-feedback stick")
                .with_absolute_axis(&axis(AbsoluteAxisCode::ABS_X))?
                .with_absolute_axis(&axis(AbsoluteAxisCode::ABS_Y))?
                .with_ff(&AttributeSet::from_iter([FFEffectCode::FF_CONSTANT]))
                .map(|b| b.with_ff_effects_max(4))?
                .build()
        });
        let mut vdev = match built {
            Ok(d) => d,
            Err(e) => {
                eprintln!("skipped: cannot create a virtual device through /dev/uinput: {e}");
                return;
            }
        };
        let path = vdev
            .enumerate_dev_nodes_blocking()
            .unwrap()
            .filter_map(Result::ok)
            .next()
            .expect("the virtual device's node");
        // Handle pushed half forward (Y = −500) and a quarter right (X = 250).
        vdev.emit(&[
            InputEvent::new(EventType::ABSOLUTE.0, AbsoluteAxisCode::ABS_X.0, 250),
            InputEvent::new(EventType::ABSOLUTE.0, AbsoluteAxisCode::ABS_Y.0, -500),
        ])
        .unwrap();
        // The device side: answer two uploads (the effect, its update) and
        // the erase, recording what was uploaded and played.
        let handler = std::thread::spawn(move || {
            let (mut uploads, mut played, mut erased) = (Vec::new(), 0, false);
            while uploads.len() < 2 || !erased {
                let events: Vec<InputEvent> = vdev.fetch_events().unwrap().collect();
                for ev in events {
                    match ev.destructure() {
                        EventSummary::UInput(u, UInputCode::UI_FF_UPLOAD, ..) => {
                            let mut up = vdev.process_ff_upload(u).unwrap();
                            if up.effect_id() < 0 {
                                up.set_effect_id(0);
                            }
                            up.set_retval(0);
                            uploads.push(up.effect());
                        }
                        EventSummary::UInput(u, UInputCode::UI_FF_ERASE, ..) => {
                            let _ = vdev.process_ff_erase(u).unwrap();
                            erased = true;
                        }
                        EventSummary::ForceFeedback(_, _, v) if v > 0 => played += 1,
                        _ => {}
                    }
                }
            }
            (uploads, played)
        });
        let mut stick = EvdevStick::open(Some(&path), 50.0).unwrap();
        assert!(stick.no_force.is_none());
        stick
            .welcome(StickScale {
                fx_max: 10.0,
                fy_max: 8.0,
            })
            .unwrap();
        // Thesis note 12 by hand: F_x = −(−500/1000)·10 = 5, F_y = −(250/1000)·8 = −2.
        match stick.sample(0.0).unwrap() {
            Sample::Stick(fx, fy) => assert!((fx - 5.0).abs() < 1e-9 && (fy + 2.0).abs() < 1e-9),
            other => panic!("{other:?}"),
        }
        // Full feedback to the right: X = −400·(−2.5) = 1000 → 0x4000, full level.
        stick.feel((0.0, -2.5)).unwrap();
        drop(stick);
        let (uploads, played) = handler.join().unwrap();
        let level = |d: &FFEffectData| match d.kind {
            FFEffectKind::Constant { level, .. } => level,
            _ => panic!("not a constant effect: {d:?}"),
        };
        assert_eq!(level(&uploads[0]), 0);
        assert_eq!(uploads[0].replay.length, 0);
        assert_eq!(uploads[1].direction, 0x4000);
        assert_eq!(level(&uploads[1]), i16::MAX);
        assert!(played >= 1);
    }
}
