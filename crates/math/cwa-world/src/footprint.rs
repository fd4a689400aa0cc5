//! The chair's footprint: a rectangle about the vehicle centre point.

use crate::error::{param, WorldError};
use cwa_path::Vec2;
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::shape::Cuboid;
use serde::{Deserialize, Serialize};

/// A rectangle `length_m × width_m` centred on the VCP (the point the
/// sensors ring round and the obstacle force acts on, Fig. 5.9), optionally
/// shifted forward by `offset_m`. Defaults: 1.1 m × 0.65 m, a typical
/// powered wheelchair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Footprint {
    /// Length along the chair's x axis, m.
    pub length_m: f64,
    /// Width along its y axis, m.
    pub width_m: f64,
    /// Forward shift of the rectangle's centre from the VCP, m.
    pub offset_m: f64,
}

impl Default for Footprint {
    fn default() -> Self {
        Self {
            length_m: 1.1,
            width_m: 0.65,
            offset_m: 0.0,
        }
    }
}

impl Footprint {
    /// Rejects non-positive sizes, naming the field.
    pub fn validate(&self) -> Result<(), WorldError> {
        for (f, v) in [
            ("footprint.length_m", self.length_m),
            ("footprint.width_m", self.width_m),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 10.0) {
                return Err(param(f, format!("must be in (0, 10) m, got {v}")));
            }
        }
        if !(self.offset_m.is_finite() && self.offset_m.abs() < self.length_m) {
            return Err(param(
                "footprint.offset_m",
                format!(
                    "must be finite and shorter than the length, got {}",
                    self.offset_m
                ),
            ));
        }
        Ok(())
    }

    pub(crate) fn shape(&self) -> Cuboid {
        Cuboid::new(Vector::new(0.5 * self.length_m, 0.5 * self.width_m))
    }

    /// The rectangle's pose in the world for parry2d: its centre (the VCP
    /// shifted forward by `offset_m`) and the heading.
    pub(crate) fn pose_in_world(&self, vcp: Vec2, heading_rad: f64) -> Pose {
        let h = Vec2::new(heading_rad.cos(), heading_rad.sin());
        let centre = vcp + h * self.offset_m;
        Pose::new(Vector::new(centre.x, centre.y), heading_rad)
    }

    /// The bounding circle of the footprint in the world: its centre (the
    /// VCP moved `offset_m` along the heading) and half its diagonal, m.
    pub fn bounding_circle(&self, vcp: Vec2, heading_rad: f64) -> (Vec2, f64) {
        let h = Vec2::new(heading_rad.cos(), heading_rad.sin());
        (
            vcp + h * self.offset_m,
            0.5 * self.length_m.hypot(self.width_m) * (1.0 + 1e-9) + 1e-9,
        )
    }

    /// Front-left and front-right corners in the world, m.
    pub fn front_corners(&self, vcp: Vec2, heading_rad: f64) -> (Vec2, Vec2) {
        let h = Vec2::new(heading_rad.cos(), heading_rad.sin());
        let left = cwa_path::rot90(h);
        let front = vcp + h * (self.offset_m + 0.5 * self.length_m);
        (
            front + left * (0.5 * self.width_m),
            front - left * (0.5 * self.width_m),
        )
    }

    /// The distance from the VCP to the footprint's boundary along the unit
    /// direction `dir_in_chair` (for the obstacle-force curves' `L_w`).
    pub fn boundary_distance(&self, dir_in_chair: Vec2) -> f64 {
        let (hx, hy) = (0.5 * self.length_m, 0.5 * self.width_m);
        let tx = if dir_in_chair.x > 0.0 {
            (hx + self.offset_m) / dir_in_chair.x
        } else if dir_in_chair.x < 0.0 {
            (hx - self.offset_m) / -dir_in_chair.x
        } else {
            f64::INFINITY
        };
        let ty = if dir_in_chair.y != 0.0 {
            hy / dir_in_chair.y.abs()
        } else {
            f64::INFINITY
        };
        tx.min(ty)
    }
}
