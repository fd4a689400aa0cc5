//! Exact integration of the unicycle model.

use cwa_control::{wrap_angle, Command, Pose2};

/// Advances `pose` by `dt_s` under a constant command, exactly:
/// for `ω ≠ 0`, `x += (v/ω)(sin(θ + ωdt) − sin θ)`,
/// `y −= (v/ω)(cos(θ + ωdt) − cos θ)`, `θ += ω dt`; for `ω = 0` a straight
/// line. The heading is wrapped to `(−π, π]`.
pub fn integrate(pose: Pose2, cmd: Command, dt_s: f64) -> Pose2 {
    let (v, w) = (cmd.v_mps, cmd.omega_radps);
    let th = pose.heading_rad;
    let th1 = th + w * dt_s;
    let (dx, dy) = if (w * dt_s).abs() < 1e-9 {
        // Second-order series of the arc, exact to rounding for tiny turns.
        let mid = th + 0.5 * w * dt_s;
        (v * dt_s * mid.cos(), v * dt_s * mid.sin())
    } else {
        let r = v / w;
        (r * (th1.sin() - th.sin()), -r * (th1.cos() - th.cos()))
    };
    Pose2::new(pose.x_m + dx, pose.y_m + dy, wrap_angle(th1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_circle_returns_home() {
        let mut p = Pose2::new(0.0, 0.0, 0.0);
        let cmd = Command {
            v_mps: 1.0,
            omega_radps: 0.5,
        };
        let steps = 1000;
        let dt = 2.0 * std::f64::consts::PI / 0.5 / steps as f64;
        let mut max_y: f64 = 0.0;
        for _ in 0..steps {
            p = integrate(p, cmd, dt);
            max_y = max_y.max(p.y_m);
        }
        assert!(p.x_m.abs() < 1e-9 && p.y_m.abs() < 1e-9, "{p:?}");
        assert!((max_y - 4.0).abs() < 1e-3);
        // One big step is as exact as many small ones.
        let q = integrate(Pose2::default(), cmd, std::f64::consts::PI / 0.5);
        assert!((q.x_m).abs() < 1e-12 && (q.y_m - 4.0).abs() < 1e-12);
    }

    #[test]
    fn straight_and_backward() {
        let p = integrate(
            Pose2::new(1.0, 1.0, std::f64::consts::FRAC_PI_2),
            Command {
                v_mps: -0.5,
                omega_radps: 0.0,
            },
            2.0,
        );
        assert!((p.x_m - 1.0).abs() < 1e-12 && (p.y_m - 0.0).abs() < 1e-12);
    }
}
