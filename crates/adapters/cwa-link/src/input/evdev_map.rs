//! The evdev joystick's pure parts: a raw axis reading to the device's
//! ±1000 units, and the feedback force to one `FF_CONSTANT` effect's
//! direction and level (section 5.3.3, thesis notes 12–13). No device here.

use cwa_path::Vec2;
use cwa_world::feedback::{device_from_force, DEVICE_MAX};

/// The range the kernel reports for one absolute axis (`input_absinfo`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AxisRange {
    /// Smallest value.
    pub minimum: i32,
    /// Largest value.
    pub maximum: i32,
    /// The dead band round the centre, raw units (`flat`).
    pub flat: i32,
}

impl AxisRange {
    /// Checks the range: `maximum > minimum`, `flat ≥ 0`.
    pub fn validate(&self, axis: &str) -> Result<(), String> {
        if self.maximum <= self.minimum {
            return Err(format!(
                "axis {axis}: the device reports an empty range [{}, {}]",
                self.minimum, self.maximum
            ));
        }
        if self.flat < 0 {
            return Err(format!("axis {axis}: negative dead band {}", self.flat));
        }
        Ok(())
    }

    /// The reading `raw` in the device's units of thesis note 12, `[−1000, 1000]`
    /// with 0 at the centre: `u = (2 (raw − min)/(max − min) − 1)·1000`,
    /// 0 within the dead band `|raw − c| ≤ flat` round the centre
    /// `c = (min + max)/2`, and clamped to ±1000 (drivers may overshoot
    /// their range by a count or two).
    pub fn to_device_units(&self, raw: i32) -> f64 {
        let (lo, hi) = (f64::from(self.minimum), f64::from(self.maximum));
        let v = f64::from(raw);
        let centre = 0.5 * (lo + hi);
        if (v - centre).abs() <= f64::from(self.flat) {
            return 0.0;
        }
        ((2.0 * (v - lo) / (hi - lo) - 1.0) * DEVICE_MAX).clamp(-DEVICE_MAX, DEVICE_MAX)
    }
}

/// One `FF_CONSTANT` effect: the kernel's direction word and level.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConstantEffect {
    /// Direction, `0x0000` = the force comes from below and pushes the
    /// stick up (forward), `0x4000` pushes it right, `0x8000` back,
    /// `0xC000` left (`linux/input.h`: 0° down, 90° left, … of the
    /// source).
    pub direction: u16,
    /// Strength, `0..=0x7fff` for `0..=1000` device units.
    pub level: i16,
}

/// The effect that plays the feedback force `ff_in_chair` (x forward,
/// y left, `|F| ≤ F_max = 2.5`) on the stick.
///
/// The force goes to device units by thesis note 12 (`Y = −(Y_max/F_max)·FF_x`,
/// `X = −(X_max/F_max)·FF_y`, [`device_from_force`]), a vector `(X, Y)` with
/// `X` right and `Y` down. The kernel plays a constant effect of direction
/// `θ` as the force `level·(sin θ, −cos θ)` in those axes (`ff-memless`),
/// so `θ = atan2(X, −Y)` and `level = 0x7fff·√(X² + Y²)/1000`, clamped.
/// A non-finite force plays nothing.
pub fn effect_from_force(ff_in_chair: (f64, f64)) -> ConstantEffect {
    let (x, y) = device_from_force(Vec2::new(ff_in_chair.0, ff_in_chair.1));
    let magnitude = (x * x + y * y).sqrt().min(DEVICE_MAX);
    if !(magnitude.is_finite() && magnitude > 0.0) {
        return ConstantEffect {
            direction: 0,
            level: 0,
        };
    }
    let theta = x.atan2(-y).rem_euclid(std::f64::consts::TAU);
    let word = (theta / std::f64::consts::TAU * 65536.0).round() as u32 % 65536;
    ConstantEffect {
        direction: word as u16,
        level: (magnitude / DEVICE_MAX * f64::from(i16::MAX)).round() as i16,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_map_to_device_units_with_the_dead_band() {
        let a = AxisRange {
            minimum: 0,
            maximum: 1023,
            flat: 15,
        };
        assert_eq!(a.to_device_units(0), -1000.0);
        assert_eq!(a.to_device_units(1023), 1000.0);
        assert_eq!(a.to_device_units(511), 0.0); // centre 511.5, in the band
        assert_eq!(a.to_device_units(520), 0.0);
        assert!((a.to_device_units(767) - 499.5112).abs() < 1e-3);
        assert_eq!(a.to_device_units(2000), 1000.0); // overshoot clamped
        let sym = AxisRange {
            minimum: -32768,
            maximum: 32767,
            flat: 0,
        };
        assert!((sym.to_device_units(-32768) + 1000.0).abs() < 1e-12);
        assert!((sym.to_device_units(32767) - 1000.0).abs() < 1e-12);
        assert!(AxisRange {
            minimum: 5,
            maximum: 5,
            flat: 0
        }
        .validate("ABS_X")
        .unwrap_err()
        .contains("ABS_X"));
    }

    /// The kernel's own reading of an effect (ff-memless: force
    /// `level·(sin θ, −cos θ)` in device axes) must give back the device
    /// vector of thesis note 12, computed here by hand.
    #[test]
    fn effects_point_where_note_12_says() {
        let play = |e: ConstantEffect| {
            let th = f64::from(e.direction) / 65536.0 * std::f64::consts::TAU;
            let l = f64::from(e.level) / f64::from(i16::MAX) * 1000.0;
            (l * th.sin(), -l * th.cos())
        };
        // (force in chair, expected device (X, Y), by thesis note 12 by hand)
        let cases = [
            ((2.5, 0.0), (0.0, -1000.0)), // forward: stick pushed up
            ((-1.25, 0.0), (0.0, 500.0)), // back: down
            ((0.0, 2.5), (-1000.0, 0.0)), // left: X negative
            ((0.0, -1.0), (400.0, 0.0)),  // right
            ((1.0, 1.0), (-400.0, -400.0)),
        ];
        for (f, (wx, wy)) in cases {
            let e = effect_from_force(f);
            let (x, y) = play(e);
            assert!(
                (x - wx).abs() < 0.1 && (y - wy).abs() < 0.1,
                "{f:?} → {e:?} plays ({x}, {y})"
            );
        }
        assert_eq!(effect_from_force((2.5, 0.0)).direction, 0x0000);
        assert_eq!(effect_from_force((0.0, -2.5)).direction, 0x4000);
        assert_eq!(effect_from_force((-2.5, 0.0)).direction, 0x8000);
        assert_eq!(effect_from_force((0.0, 2.5)).direction, 0xC000);
        assert_eq!(effect_from_force((9.0, 0.0)).level, i16::MAX);
        assert_eq!(effect_from_force((f64::NAN, 0.0)).level, 0);
        assert_eq!(effect_from_force((0.0, 0.0)).level, 0);
    }
}
