//! A pose of the chair's VCP.

/// A pose: position (m) and heading (rad, counter-clockwise from x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanPose {
    /// x, m.
    pub x_m: f64,
    /// y, m.
    pub y_m: f64,
    /// Heading, rad.
    pub yaw_rad: f64,
}

impl PlanPose {
    /// A pose from x, y (m) and a heading in degrees.
    pub fn from_deg(x_m: f64, y_m: f64, yaw_deg: f64) -> Self {
        Self {
            x_m,
            y_m,
            yaw_rad: yaw_deg.to_radians(),
        }
    }

    pub(crate) fn is_finite(&self) -> bool {
        self.x_m.is_finite() && self.y_m.is_finite() && self.yaw_rad.is_finite()
    }
}

/// `a` wrapped into `(−π, π]`, rad.
pub(crate) fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let w = a - t * (a / t).round();
    if w <= -std::f64::consts::PI {
        w + t
    } else {
        w
    }
}
