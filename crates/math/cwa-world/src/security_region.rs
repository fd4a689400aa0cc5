//! The security region of section 5.4.1 (Fig. 5.10).
//!
//! A circle of radius `r_s` centred at the vehicle centre point (VCP). "A
//! wheelchair is considered to be in danger if any obstacle is detected
//! within the security region": here, when the nearest echo of the ring,
//! measured from the VCP (range plus mount radius, as the obstacle force
//! uses it), is closer than `r_s`. At `d = r_s` exactly the chair is "in
//! critical safety", not in danger, and the obstacle force is 0 there.

/// Whether the chair is in danger: `d < r_s`, with `d` the distance from
/// the VCP to the nearest echo in metres (`None`: no echo, not in danger)
/// and `r_s_m > 0` the security-region radius. A non-finite `d` counts as
/// danger (when in doubt, stop).
pub fn in_danger(nearest_echo_m: Option<f64>, r_s_m: f64) -> bool {
    match nearest_echo_m {
        None => false,
        Some(d) => !d.is_finite() || d < r_s_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inside_is_danger_on_the_border_is_not() {
        assert!(!in_danger(None, 1.5));
        assert!(in_danger(Some(1.49), 1.5));
        assert!(!in_danger(Some(1.5), 1.5), "d = r_s is critical safety");
        assert!(!in_danger(Some(2.0), 1.5));
        assert!(in_danger(Some(f64::NAN), 1.5));
    }
}
