//! The obstacle force (section 5.4.1): three force–distance curves.

use crate::error::{param, WorldError};
use cwa_path::Vec2;
use serde::{Deserialize, Serialize};

/// Which force–distance curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ForceCurve {
    /// `‖F_ob‖ = a − b d`, `b = a / r_s` (eqs. 5.1–5.2), capped at `F_max`.
    Linear,
    /// The shifted hyperbola with a maximum (eq. 5.4).
    Hyperbola,
    /// Hyperbola near the chair, a straight line further out (eqs. 5.5–5.7,
    /// as corrected in thesis note 1). The thesis's choice.
    Hybrid,
}

/// Parameters of the curves, metres and force units. Defaults: `r_s = 1.5`,
/// `L_w = 0.55` (VCP to the footprint's front), `C_r = 0.1`, `F_max = 2.5`
/// (section 5.3.3), `H_max = 1.0`, `k = −2.0` per metre, linear `a = 5.0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForceCurveParams {
    /// Which curve the simulator uses.
    pub curve: ForceCurve,
    /// Security-region radius `r_s`, m.
    pub r_s_m: f64,
    /// Effective length of the chair `L_w`, m.
    pub lw_m: f64,
    /// Clearance `C_r`, m.
    pub cr_m: f64,
    /// Largest force `F_max`.
    pub f_max: f64,
    /// Junction of hyperbola and line `H_max`, m.
    pub h_max_m: f64,
    /// Slope `k < 0` of the line, force per metre.
    pub k_per_m: f64,
    /// `a` of the linear curve (its value at `d = 0`).
    pub a_linear: f64,
}

impl Default for ForceCurveParams {
    fn default() -> Self {
        Self {
            curve: ForceCurve::Hybrid,
            r_s_m: 1.5,
            lw_m: 0.55,
            cr_m: 0.1,
            f_max: 2.5,
            h_max_m: 1.0,
            k_per_m: -2.0,
            a_linear: 5.0,
        }
    }
}

/// The hybrid curve's derived constants (thesis note 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridDerived {
    /// `a = −k (H_max − L_w − C_r)²`.
    pub a: f64,
    /// `F₀ = k (2 H_max − r_s − L_w − C_r)`.
    pub f0: f64,
    /// `H_min = L_w + C_r + a / (F_max − F₀)`.
    pub h_min_m: f64,
}

impl ForceCurveParams {
    /// The hybrid's `a`, `F₀`, `H_min` (thesis note 1, correcting eqs. 5.5–5.7):
    /// value and slope continuity at `H_max` between `a/(d − L_w − C_r) + F₀`
    /// and `k(d − r_s)`, and `F(H_min) = F_max`.
    pub fn hybrid(&self) -> HybridDerived {
        let c = self.lw_m + self.cr_m;
        let a = -self.k_per_m * (self.h_max_m - c).powi(2);
        let f0 = self.k_per_m * (2.0 * self.h_max_m - self.r_s_m - c);
        HybridDerived {
            a,
            f0,
            h_min_m: c + a / (self.f_max - f0),
        }
    }

    /// The plain hyperbola's `H_min` (eq. 5.4 with the hybrid's `a` and its
    /// own `F₀ = a/(r_s − L_w − C_r)`): `F(H_min) = F_max`.
    pub fn hyperbola_h_min_m(&self) -> f64 {
        let c = self.lw_m + self.cr_m;
        let a = self.hybrid().a;
        c + a / (self.f_max + a / (self.r_s_m - c))
    }

    /// The linear curve's `H_min = (a − F_max)/b` (0 if `a ≤ F_max`).
    pub fn linear_h_min_m(&self) -> f64 {
        ((self.a_linear - self.f_max) * self.r_s_m / self.a_linear).max(0.0)
    }

    /// Rejects parameter sets that cannot make a valid curve (thesis note 1:
    /// `L_w + C_r < H_min < H_max < r_s` and `F(H_max) < F_max`), naming the
    /// field.
    pub fn validate(&self) -> Result<(), WorldError> {
        let fields = [
            ("r_s_m", self.r_s_m),
            ("lw_m", self.lw_m),
            ("cr_m", self.cr_m),
            ("f_max", self.f_max),
            ("h_max_m", self.h_max_m),
            ("k_per_m", self.k_per_m),
            ("a_linear", self.a_linear),
        ];
        for (f, v) in fields {
            if !v.is_finite() {
                return Err(param(
                    &format!("obstacle_force.{f}"),
                    format!("must be finite, got {v}"),
                ));
            }
        }
        if self.r_s_m <= 0.0
            || self.f_max <= 0.0
            || self.a_linear <= 0.0
            || self.lw_m < 0.0
            || self.cr_m < 0.0
        {
            return Err(param(
                "obstacle_force",
                "r_s_m, f_max and a_linear must be > 0; lw_m and cr_m ≥ 0",
            ));
        }
        if self.k_per_m >= 0.0 {
            return Err(param(
                "obstacle_force.k_per_m",
                format!("the line's slope must be negative, got {}", self.k_per_m),
            ));
        }
        let c = self.lw_m + self.cr_m;
        if !(c < self.h_max_m && self.h_max_m < self.r_s_m) {
            return Err(param(
                "obstacle_force.h_max_m",
                format!(
                    "need L_w + C_r = {c} < H_max = {} < r_s = {}",
                    self.h_max_m, self.r_s_m
                ),
            ));
        }
        let at_hmax = self.k_per_m * (self.h_max_m - self.r_s_m);
        if at_hmax >= self.f_max {
            return Err(param("obstacle_force.k_per_m", format!("the line reaches {at_hmax:.3} ≥ F_max = {} at H_max; make k less steep or H_max larger", self.f_max)));
        }
        let h = self.hybrid();
        if !(c < h.h_min_m && h.h_min_m < self.h_max_m) {
            return Err(param(
                "obstacle_force.h_max_m",
                format!(
                    "the derived H_min = {:.4} must lie in (L_w + C_r, H_max) = ({c}, {})",
                    h.h_min_m, self.h_max_m
                ),
            ));
        }
        Ok(())
    }

    /// `‖F_ob‖` at distance `d_m` from the VCP for `curve`: `F_max` for
    /// `d ≤ H_min` (the chair's own body included), decreasing to 0 at `r_s`,
    /// 0 beyond. NaN gives 0 (no obstacle).
    pub fn magnitude(&self, curve: ForceCurve, d_m: f64) -> f64 {
        if d_m.is_nan() || d_m >= self.r_s_m {
            return 0.0;
        }
        let c = self.lw_m + self.cr_m;
        match curve {
            ForceCurve::Linear => {
                (self.a_linear - self.a_linear / self.r_s_m * d_m).min(self.f_max)
            }
            ForceCurve::Hyperbola => {
                if d_m <= self.hyperbola_h_min_m() {
                    self.f_max
                } else {
                    let a = self.hybrid().a;
                    a / (d_m - c) - a / (self.r_s_m - c)
                }
            }
            ForceCurve::Hybrid => {
                let h = self.hybrid();
                if d_m <= h.h_min_m {
                    self.f_max
                } else if d_m <= self.h_max_m {
                    h.a / (d_m - c) + h.f0
                } else {
                    self.k_per_m * (d_m - self.r_s_m)
                }
            }
        }
    }
}

/// The obstacle force in the chair frame: magnitude from the nearest
/// reading's distance `d` (from the VCP), pointing away from the obstacle
/// (`−direction`). `None` (no echo) gives zero.
pub fn obstacle_force_in_chair(nearest: Option<(f64, Vec2)>, params: &ForceCurveParams) -> Vec2 {
    match nearest {
        Some((d, dir)) => -dir * params.magnitude(params.curve, d),
        None => Vec2::zeros(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_curve_is_decreasing_zero_beyond_r_s_and_f_max_below_h_min() {
        let p = ForceCurveParams::default();
        p.validate().unwrap();
        for (curve, hmin) in [
            (ForceCurve::Linear, p.linear_h_min_m()),
            (ForceCurve::Hyperbola, p.hyperbola_h_min_m()),
            (ForceCurve::Hybrid, p.hybrid().h_min_m),
        ] {
            let mut last = f64::INFINITY;
            for i in 0..=3000 {
                let d = i as f64 * 0.001;
                let f = p.magnitude(curve, d);
                assert!(f <= last + 1e-12, "{curve:?} increases at {d}");
                assert!(f >= 0.0 && f <= p.f_max);
                if d <= hmin {
                    assert_eq!(f, p.f_max, "{curve:?} at {d}");
                }
                if d >= p.r_s_m {
                    assert_eq!(f, 0.0, "{curve:?} at {d}");
                }
                last = f;
            }
            assert!(
                p.magnitude(curve, p.r_s_m - 1e-9) < 1e-6,
                "{curve:?} continuous at r_s"
            );
        }
    }

    #[test]
    fn hybrid_is_continuous_in_value_and_slope_at_h_max() {
        let p = ForceCurveParams::default();
        let h = p.h_max_m;
        let e = 1e-6;
        let f = |d| p.magnitude(ForceCurve::Hybrid, d);
        assert!((f(h - 1e-12) - f(h + 1e-12)).abs() < 1e-9);
        // One-sided numerical derivatives, each side in its own piece.
        let left = (f(h) - f(h - e)) / e;
        let right = (f(h + e) - f(h)) / e;
        assert!(((left - right) / right).abs() < 1e-5, "{left} vs {right}");
        assert!(((right - p.k_per_m) / p.k_per_m).abs() < 1e-6);
        // And the derived constants of thesis note 1.
        let d = p.hybrid();
        let c = p.lw_m + p.cr_m;
        assert!((d.a - 2.0 * 0.35f64.powi(2)).abs() < 1e-12 && d.a > 0.0);
        assert!((d.f0 - (-2.0) * (2.0 - 1.5 - c)).abs() < 1e-12);
        assert!((f(d.h_min_m + 1e-12) - p.f_max).abs() < 1e-6);
    }

    #[test]
    fn impossible_parameter_sets_are_rejected_by_name() {
        let ok = ForceCurveParams::default();
        let cases = [
            (ForceCurveParams { k_per_m: 1.0, ..ok }, "k_per_m"),
            (ForceCurveParams { h_max_m: 2.0, ..ok }, "h_max_m"),
            (ForceCurveParams { h_max_m: 0.6, ..ok }, "h_max_m"),
            (
                ForceCurveParams {
                    k_per_m: -10.0,
                    ..ok
                },
                "k_per_m",
            ),
            (
                ForceCurveParams {
                    r_s_m: f64::NAN,
                    ..ok
                },
                "r_s_m",
            ),
            (ForceCurveParams { f_max: 0.0, ..ok }, "obstacle_force"),
        ];
        for (p, field) in cases {
            let e = p.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
    }

    #[test]
    fn the_force_pushes_away_from_the_nearest_obstacle() {
        let p = ForceCurveParams::default();
        let f = obstacle_force_in_chair(Some((0.9, Vec2::new(1.0, 0.0))), &p);
        assert!(f.x < 0.0 && f.y == 0.0);
        assert_eq!(obstacle_force_in_chair(None, &p), Vec2::zeros());
    }
}
