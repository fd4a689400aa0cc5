//! Differential-drive chair: geometry, limits, wheel speeds and the velocity
//! ratio `K` of Constrained Mode (section 3.3.2, eqs. 3.1–3.2).

use crate::error::{in_range, positive, ParamError};
use serde::{Deserialize, Serialize};

/// Speed, turn-rate and acceleration limits of the chair.
///
/// Defaults suit an indoor powered wheelchair: 1.0 m/s, 1.0 rad/s, 0.5 m/s²,
/// 1.3 m/s a wheel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChairLimits {
    /// Largest forward (and backward) speed `v_max`, m/s.
    pub v_max_mps: f64,
    /// Largest turn rate `ω_max`, rad/s (section 3.3.1, thesis note 5).
    pub omega_max_radps: f64,
    /// Largest change of speed, m/s² (speeding up and slowing down).
    pub accel_max_mps2: f64,
    /// Largest rim speed of either drive wheel, m/s: a command that would
    /// ask more of a wheel is scaled down, curvature kept.
    pub wheel_max_mps: f64,
}

impl Default for ChairLimits {
    fn default() -> Self {
        Self {
            v_max_mps: 1.0,
            omega_max_radps: 1.0,
            accel_max_mps2: 0.5,
            wheel_max_mps: 1.3,
        }
    }
}

impl ChairLimits {
    /// Rejects non-positive or non-finite limits, naming the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("chair.v_max_mps", self.v_max_mps)?;
        positive("chair.omega_max_radps", self.omega_max_radps)?;
        positive("chair.accel_max_mps2", self.accel_max_mps2)?;
        positive("chair.wheel_max_mps", self.wheel_max_mps)?;
        crate::error::in_range("chair.v_max_mps", self.v_max_mps, 0.0, 10.0)?;
        crate::error::in_range("chair.omega_max_radps", self.omega_max_radps, 0.0, 100.0)?;
        crate::error::in_range("chair.accel_max_mps2", self.accel_max_mps2, 0.0, 1000.0)?;
        crate::error::in_range("chair.wheel_max_mps", self.wheel_max_mps, 0.0, 100.0)?;
        Ok(())
    }
}

/// Wheel geometry of a differential-drive chair (Fig. 3.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChairGeometry {
    /// Distance between the two drive wheels, metres.
    pub track_width_m: f64,
    /// Drive wheel radius, metres.
    pub wheel_radius_m: f64,
    /// Distance `l₂₂` from the wheel axle forward to the chair's reference
    /// point O (Fig. 3.4), metres. The controller guides the axle midpoint
    /// `O₁`; this offset enters the velocity ratio `K` only.
    pub ref_offset_m: f64,
}

impl Default for ChairGeometry {
    fn default() -> Self {
        Self {
            track_width_m: 0.56,
            wheel_radius_m: 0.17,
            ref_offset_m: 0.3,
        }
    }
}

/// Left and right wheel speeds.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WheelSpeeds {
    /// Left wheel rim speed, m/s.
    pub left_mps: f64,
    /// Right wheel rim speed, m/s.
    pub right_mps: f64,
    /// Left wheel rotation rate, rad/s.
    pub left_radps: f64,
    /// Right wheel rotation rate, rad/s.
    pub right_radps: f64,
}

impl ChairGeometry {
    /// Rejects nonsense, naming the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("chair.track_width_m", self.track_width_m)?;
        positive("chair.wheel_radius_m", self.wheel_radius_m)?;
        in_range("chair.track_width_m", self.track_width_m, 0.0, 5.0)?;
        in_range("chair.wheel_radius_m", self.wheel_radius_m, 0.0, 2.0)?;
        in_range("chair.ref_offset_m", self.ref_offset_m, 0.0, 5.0)?;
        Ok(())
    }

    /// Wheel speeds for a body command: `v_L = v − ω w/2`, `v_R = v + ω w/2`
    /// (w = track width), rates `v/r`.
    pub fn wheel_speeds(&self, v_mps: f64, omega_radps: f64) -> WheelSpeeds {
        let half = 0.5 * self.track_width_m;
        let left = v_mps - omega_radps * half;
        let right = v_mps + omega_radps * half;
        WheelSpeeds {
            left_mps: left,
            right_mps: right,
            left_radps: left / self.wheel_radius_m,
            right_radps: right / self.wheel_radius_m,
        }
    }

    /// Body command from wheel rim speeds (the inverse of [`Self::wheel_speeds`]).
    pub fn body_velocity(&self, left_mps: f64, right_mps: f64) -> (f64, f64) {
        (
            0.5 * (left_mps + right_mps),
            (right_mps - left_mps) / self.track_width_m,
        )
    }

    /// The velocity ratio `K = v₂ / v₁` of eqs. (3.1)–(3.2) that makes the
    /// reference point O move along the path direction when the chair's
    /// direction `α` differs from the path's tangent angle `θ` by
    /// `delta_rad = α − θ`.
    ///
    /// With `l₂₂` = [`Self::ref_offset_m`], the instantaneous centre of
    /// rotation lies on the axle line at `ρ = l₂₂ / tan(α − θ)` from `O₁`
    /// (eq. 3.1: `1/k₁ = ρ − l₁₁`, `1/k₂ = ρ − l₂₁`); taking wheel `P₁` as the
    /// left one at `l₁₁ = +w/2` and `P₂` as the right one at `l₂₁ = −w/2`,
    /// `K = k₁/k₂ = (ρ + w/2)/(ρ − w/2)` (eq. 3.2). `K = 1` when aligned;
    /// `None` when the ICR falls on the right wheel (`ρ = w/2`, `K` infinite).
    pub fn velocity_ratio(&self, delta_rad: f64) -> Option<f64> {
        let half = 0.5 * self.track_width_m;
        let t = delta_rad.tan();
        if !t.is_finite() {
            return Some(-1.0); // ICR at O₁: turn on the spot, wheels opposite
        }
        if t.abs() < 1e-12 {
            return Some(1.0);
        }
        let rho = self.ref_offset_m / t;
        let denom = rho - half;
        if denom.abs() < 1e-12 {
            None
        } else {
            Some((rho + half) / denom)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wheel_speeds_round_trip() {
        let g = ChairGeometry::default();
        let w = g.wheel_speeds(0.8, 0.5);
        assert!((w.right_mps - w.left_mps - 0.5 * g.track_width_m).abs() < 1e-12);
        let (v, om) = g.body_velocity(w.left_mps, w.right_mps);
        assert!((v - 0.8).abs() < 1e-12 && (om - 0.5).abs() < 1e-12);
        assert!((w.left_radps - w.left_mps / g.wheel_radius_m).abs() < 1e-12);
    }

    #[test]
    fn velocity_ratio_is_consistent_with_the_icr() {
        let g = ChairGeometry {
            track_width_m: 0.6,
            wheel_radius_m: 0.2,
            ref_offset_m: 0.4,
        };
        assert_eq!(g.velocity_ratio(0.0), Some(1.0));
        // Turning left: the right wheel runs faster.
        let k = g.velocity_ratio(0.3).unwrap();
        assert!(k > 1.0);
        // Same ratio from wheel speeds about the ICR at rho = l22 / tan.
        let rho = 0.4 / 0.3f64.tan();
        let omega = 1.0;
        let (vl, vr) = ((rho - 0.3) * omega, (rho + 0.3) * omega);
        assert!((k - vr / vl).abs() < 1e-12);
        // Mirror symmetry: K(−δ) = 1/K(δ).
        assert!((g.velocity_ratio(-0.3).unwrap() * k - 1.0).abs() < 1e-12);
    }

    #[test]
    fn limits_validate_by_name() {
        let bad = ChairLimits {
            v_max_mps: -1.0,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "chair.v_max_mps");
        let nan = ChairLimits {
            omega_max_radps: f64::NAN,
            ..Default::default()
        };
        assert_eq!(nan.validate().unwrap_err().field, "chair.omega_max_radps");
        assert!(ChairLimits::default().validate().is_ok());
    }
}
