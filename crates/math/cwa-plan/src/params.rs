//! The planner's parameters.

use crate::error::{param, PlanError};
use serde::{Deserialize, Serialize};

/// How to plan.
///
/// The margin's default, 0.05 m, lets the 0.65 m chair through a 0.8 m
/// door: 0.075 m a side, of which the margin takes 0.05 and the search's
/// slack 0.01.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanParams {
    /// The least distance kept between the footprint and every occupied or
    /// unknown cell (and the map's outside), m, 0…1.
    pub margin_m: f64,
    /// The largest curvature of the path, 1/m, 0.05…20. Default
    /// `ω_max / v_max` of the default chair limits (1.0 / 1.0).
    pub kappa_max_per_m: f64,
    /// Heading bins of the search (each arc turns by one bin, `2π / N`),
    /// 16…360.
    pub heading_bins: usize,
    /// The search's budget: poses expanded before it gives up, 1…10⁸.
    pub max_expansions: usize,
    /// Added to the margin in the search (it checks against the distance
    /// field, an approximation, and the fit may stray by millimetres), m,
    /// 0…0.1. The fitted path is checked against the margin alone.
    pub search_slack_m: f64,
}

impl Default for PlanParams {
    fn default() -> Self {
        Self {
            margin_m: 0.05,
            kappa_max_per_m: 1.0,
            heading_bins: 72,
            max_expansions: 400_000,
            search_slack_m: 0.01,
        }
    }
}

impl PlanParams {
    /// The parameters with the curvature bound of a chair's limits:
    /// `κ_max = ω_max / v_max` (1/m; a forward arc at full speed and full
    /// turn rate).
    pub fn for_chair(omega_max_radps: f64, v_max_mps: f64) -> Self {
        Self {
            kappa_max_per_m: omega_max_radps / v_max_mps,
            ..Self::default()
        }
    }

    /// Rejects a field out of range, naming it.
    pub fn validate(&self) -> Result<(), PlanError> {
        let within = |f: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(param(f, format!("must be within {lo}…{hi}, got {v}")))
            }
        };
        within("margin_m", self.margin_m, 0.0, 1.0)?;
        within("kappa_max_per_m", self.kappa_max_per_m, 0.05, 20.0)?;
        within("search_slack_m", self.search_slack_m, 0.0, 0.1)?;
        if !(16..=360).contains(&self.heading_bins) {
            return Err(param(
                "heading_bins",
                format!("must be within 16…360, got {}", self.heading_bins),
            ));
        }
        if !(1..=100_000_000).contains(&self.max_expansions) {
            return Err(param(
                "max_expansions",
                format!("must be within 1…10⁸, got {}", self.max_expansions),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_bad_field_is_named() {
        let d = PlanParams::default();
        assert!(d.validate().is_ok());
        for (p, f) in [
            (
                PlanParams {
                    margin_m: -0.1,
                    ..d
                },
                "margin_m",
            ),
            (
                PlanParams {
                    kappa_max_per_m: f64::NAN,
                    ..d
                },
                "kappa_max_per_m",
            ),
            (
                PlanParams {
                    heading_bins: 3,
                    ..d
                },
                "heading_bins",
            ),
            (
                PlanParams {
                    max_expansions: 0,
                    ..d
                },
                "max_expansions",
            ),
            (
                PlanParams {
                    search_slack_m: 1.0,
                    ..d
                },
                "search_slack_m",
            ),
        ] {
            let e = p.validate().unwrap_err().to_string();
            assert!(e.starts_with(f), "{f}: {e}");
        }
    }

    #[test]
    fn unknown_fields_are_refused_and_defaults_fill_in() {
        let p: PlanParams = toml::from_str("margin_m = 0.1").unwrap();
        assert_eq!(p.margin_m, 0.1);
        assert_eq!(p.heading_bins, 72);
        assert!(toml::from_str::<PlanParams>("margin = 0.1").is_err());
    }

    #[test]
    fn the_chair_limits_give_the_curvature_bound() {
        assert_eq!(PlanParams::for_chair(0.8, 0.5).kappa_max_per_m, 1.6);
    }
}
