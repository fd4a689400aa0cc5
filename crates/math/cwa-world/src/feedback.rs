//! The feedback force on the force-feedback joystick (section 5.4, thesis note 13)
//! and the device's units (section 5.3.3, thesis note 12).

use crate::error::WorldError;
use cwa_path::Vec2;

/// Largest feedback (and stick) force, `F_max = 2.5` (section 5.3.3).
pub const F_MAX: f64 = 2.5;
/// The device's full scale, `X_max = Y_max = 1000`.
pub const DEVICE_MAX: f64 = 1000.0;

/// Rotates a world-frame vector into the chair frame (x forward, y left).
pub fn world_to_chair(v: Vec2, heading_rad: f64) -> Vec2 {
    let (s, c) = heading_rad.sin_cos();
    Vec2::new(c * v.x + s * v.y, -s * v.x + c * v.y)
}

/// The path-error force `F_pe` in the chair frame: magnitude `p‖l‖`,
/// pulling the stick back towards the guide path (`−p l`, thesis note 13), with
/// `l = R − R_d` in the world frame.
pub fn path_error_force_in_chair(l_in_world: Vec2, heading_rad: f64, p: f64) -> Vec2 {
    world_to_chair(-l_in_world * p, heading_rad)
}

/// `F_FB = F_pe + F_ob`, its magnitude saturated at `f_max` (thesis note 13). It is
/// only felt: the chair moves by the stick position alone.
pub fn feedback_force(f_pe_in_chair: Vec2, f_ob_in_chair: Vec2, f_max: f64) -> Vec2 {
    let f = f_pe_in_chair + f_ob_in_chair;
    let n = f.norm();
    if !n.is_finite() {
        Vec2::zeros()
    } else if n > f_max {
        f * (f_max / n)
    } else {
        f
    }
}

/// The stick reading in the controller's units from the device's reading
/// (thesis note 12): `X` to the right, `Y` down, each in ±1000;
/// `F_x = −(Y/Y_max)·fx_max`, `F_y = −(X/X_max)·fy_max`.
///
/// This is the one mapping from device units to the stick: every input that
/// reads a device uses it, so the full deflection is the controller's full
/// stick (`±fx_max`, `±fy_max`, the `[controller]` values) and gives full
/// speed. Thesis note 12 writes the same law with `F_max = 2.5`, the device's force
/// scale; the stick is read in the controller's units instead, while the
/// feedback force goes back in the device's ([`device_from_force`]).
/// Out of range or non-finite is an error naming the axis (the caller stops
/// the chair); `fx_max`, `fy_max` must be positive and finite.
pub fn stick_from_device(x: f64, y: f64, fx_max: f64, fy_max: f64) -> Result<Vec2, WorldError> {
    for (axis, v) in [("X", x), ("Y", y)] {
        if !(v.is_finite() && v.abs() <= DEVICE_MAX) {
            return Err(WorldError::Device {
                axis,
                value: v,
                max: DEVICE_MAX,
            });
        }
    }
    for (field, v) in [("controller.fx_max", fx_max), ("controller.fy_max", fy_max)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(crate::error::param(
                field,
                format!("must be positive and finite, got {v}"),
            ));
        }
    }
    Ok(Vec2::new(
        -(y / DEVICE_MAX) * fx_max,
        -(x / DEVICE_MAX) * fy_max,
    ))
}

/// The device's units for a feedback force in the chair frame (thesis note 12):
/// `Y = −(Y_max/F_max)·FF_x`, `X = −(X_max/F_max)·FF_y`, clamped to ±1000.
/// Returns `(X, Y)`.
pub fn device_from_force(ff_in_chair: Vec2) -> (f64, f64) {
    let s = DEVICE_MAX / F_MAX;
    let clamp = |v: f64| {
        if v.is_finite() {
            v.clamp(-DEVICE_MAX, DEVICE_MAX)
        } else {
            0.0
        }
    };
    (clamp(-s * ff_in_chair.y), clamp(-s * ff_in_chair.x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn device_scaling_round_trips_and_matches_note_12() {
        // Handle pushed fully forward (up the screen, Y negative) → full
        // forward stick in the controller's units.
        assert_eq!(
            stick_from_device(0.0, -1000.0, 10.0, 8.0).unwrap(),
            Vec2::new(10.0, 0.0)
        );
        // Handle half to the left (X negative) → half the leftward stick.
        assert_eq!(
            stick_from_device(-500.0, 0.0, 10.0, 8.0).unwrap(),
            Vec2::new(0.0, 4.0)
        );
        // With F_max as the scale it is thesis note 12's law, and the feedback
        // mapping is its inverse.
        for &(x, y) in &[(123.0, -456.0), (-1000.0, 1000.0), (0.0, 0.0)] {
            let f = stick_from_device(x, y, F_MAX, F_MAX).unwrap();
            let (bx, by) = device_from_force(f);
            assert!((bx - x).abs() < 1e-9 && (by - y).abs() < 1e-9);
        }
        assert!(matches!(
            stick_from_device(1000.5, 0.0, 10.0, 10.0),
            Err(WorldError::Device { axis: "X", .. })
        ));
        assert!(matches!(
            stick_from_device(0.0, f64::NAN, 10.0, 10.0),
            Err(WorldError::Device { axis: "Y", .. })
        ));
        assert!(stick_from_device(0.0, 0.0, 0.0, 10.0)
            .unwrap_err()
            .to_string()
            .contains("controller.fx_max"));
        assert_eq!(device_from_force(Vec2::new(100.0, 0.0)), (0.0, -1000.0));
    }

    #[test]
    fn feedback_is_saturated_and_the_path_force_pulls_back() {
        // Chair 0.5 m left of a path along +x, heading +x: pull to the right.
        let pe = path_error_force_in_chair(Vec2::new(0.0, 0.5), 0.0, 2.5);
        assert!((pe - Vec2::new(0.0, -1.25)).norm() < 1e-12);
        // Heading +y, chair 0.5 m along +x of its desired point: the pull is to world −x, the chair's left.
        let pe = path_error_force_in_chair(Vec2::new(0.5, 0.0), std::f64::consts::FRAC_PI_2, 2.0);
        assert!((pe - Vec2::new(0.0, 1.0)).norm() < 1e-12, "{pe:?}");
        let fb = feedback_force(Vec2::new(0.0, -2.0), Vec2::new(-2.0, 0.0), F_MAX);
        assert!((fb.norm() - F_MAX).abs() < 1e-12);
        assert_eq!(
            feedback_force(Vec2::new(0.5, 0.0), Vec2::new(0.5, 0.0), F_MAX),
            Vec2::new(1.0, 0.0)
        );
    }
}
