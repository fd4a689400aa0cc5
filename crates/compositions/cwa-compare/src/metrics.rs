//! Measures taken from traces.

use cwa_sim::Trace;

/// Cumulative distance driven at each row, m (`Σ |v| dt`).
pub fn distance(trace: &Trace, dt_s: f64) -> Vec<f64> {
    let mut acc = 0.0;
    trace
        .rows
        .iter()
        .map(|r| {
            let d = acc;
            acc += r.v_mps.abs() * dt_s;
            d
        })
        .collect()
}

/// The distance from `point` to the nearest point of `path` by a dense
/// search that uses only [`cwa_path::GuidePath::position`]: samples every
/// `step_m` of arc length, then a golden-section refinement round the best
/// sample (to 1e-10 of arc). Independent of the controller's nearest-point
/// functions, so that it can check them.
pub fn dense_nearest_distance(
    path: &cwa_path::GuidePath,
    point: cwa_path::Vec2,
    step_m: f64,
) -> f64 {
    let len = path.length_m();
    let n = ((len / step_m).ceil() as usize).max(2);
    let at = |s: f64| (path.position(s.clamp(0.0, len)) - point).norm();
    let (mut best_s, mut best) = (0.0, f64::INFINITY);
    for i in 0..=n {
        let s = len * i as f64 / n as f64;
        let d = at(s);
        if d < best {
            best = d;
            best_s = s;
        }
    }
    let h = len / n as f64;
    let (mut a, mut b) = ((best_s - h).max(0.0), (best_s + h).min(len));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    while b - a > 1e-10 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if at(c) < at(d) {
            b = d;
        } else {
            a = c;
        }
    }
    best.min(at(0.5 * (a + b)))
}

/// `(distance, lateral error)` pairs, thinned to at most `max_points`.
pub fn error_vs_distance(trace: &Trace, dt_s: f64, max_points: usize) -> Vec<(f64, f64)> {
    let d = distance(trace, dt_s);
    let stride = (trace.rows.len() / max_points.max(1)).max(1);
    trace
        .rows
        .iter()
        .zip(&d)
        .step_by(stride)
        .map(|(r, &s)| (s, r.lateral_error_m))
        .collect()
}

/// `(x, y)` of the chair, thinned.
pub fn xy(trace: &Trace, max_points: usize) -> Vec<(f64, f64)> {
    let stride = (trace.rows.len() / max_points.max(1)).max(1);
    trace
        .rows
        .iter()
        .step_by(stride)
        .map(|r| (r.x_m, r.y_m))
        .collect()
}

/// Distance driven before `|lateral error|` first drops below `tol` (and
/// stays below it for the next `hold_m` metres), or `None`.
pub fn distance_to_converge(trace: &Trace, dt_s: f64, tol: f64, hold_m: f64) -> Option<f64> {
    let d = distance(trace, dt_s);
    let rows = &trace.rows;
    let mut i = 0;
    while i < rows.len() {
        if rows[i].lateral_error_m.abs() < tol {
            let start = d[i];
            let mut j = i;
            while j < rows.len() && d[j] - start < hold_m {
                if rows[j].lateral_error_m.abs() >= tol {
                    break;
                }
                j += 1;
            }
            if j == rows.len() || d[j] - start >= hold_m {
                return Some(start);
            }
            i = j + 1;
        } else {
            i += 1;
        }
    }
    None
}

/// Heading oscillations: swings of `Δθ` from above `+threshold` to below
/// `−threshold` or back, counted in full periods (two swings).
pub fn heading_oscillations(trace: &Trace, threshold_rad: f64) -> f64 {
    let mut side = 0i8;
    let mut swings = 0u32;
    for r in &trace.rows {
        let s = if r.delta_theta_rad > threshold_rad {
            1
        } else if r.delta_theta_rad < -threshold_rad {
            -1
        } else {
            0
        };
        if s != 0 && s != side {
            if side != 0 {
                swings += 1;
            }
            side = s;
        }
    }
    f64::from(swings) / 2.0
}

/// Lateral error after `at_m` metres driven (the last row before), or the
/// last row's if the run is shorter.
pub fn error_at_distance(trace: &Trace, dt_s: f64, at_m: f64) -> f64 {
    let d = distance(trace, dt_s);
    let idx = d.partition_point(|&x| x <= at_m).saturating_sub(1);
    trace.rows.get(idx).map_or(f64::NAN, |r| r.lateral_error_m)
}

/// Distance driven until `|lateral error|` first reaches `level`.
pub fn distance_to_reach(trace: &Trace, dt_s: f64, level: f64) -> Option<f64> {
    let d = distance(trace, dt_s);
    trace
        .rows
        .iter()
        .zip(&d)
        .find(|(r, _)| r.lateral_error_m.abs() >= level)
        .map(|(_, &s)| s)
}

/// Whether the chair left the path for good: the run ended early (it
/// turned round and stopped at a path end), or it finished more than
/// `far` from the path.
pub fn left_for_good(trace: &Trace, planned_steps: usize, far: f64) -> bool {
    let ended_early = trace.rows.len() + 1 < planned_steps;
    let last_far = trace
        .rows
        .last()
        .is_none_or(|r| r.lateral_error_m.abs() > far);
    ended_early || last_far
}

#[cfg(test)]
mod tests {
    use super::*;
    use cwa_control::Mode;
    use cwa_sim::TraceRow;

    fn row(lat: f64, dth: f64) -> TraceRow {
        TraceRow {
            t_s: 0.0,
            x_m: 0.0,
            y_m: 0.0,
            heading_rad: 0.0,
            v_mps: 1.0,
            omega_radps: 0.0,
            s_d_m: 0.0,
            lateral_error_m: lat,
            error_norm_m: lat.abs(),
            lambda: 0.5,
            fx: 0.0,
            fy: 0.0,
            mode: Mode::Elastic,
            singular: false,
            saturated: false,
            limited: false,
            delta_theta_rad: dth,
            curvature_per_m: 0.0,
            status: cwa_control::Status::Ok,
            left_mps: 0.0,
            right_mps: 0.0,
            velocity_ratio: 1.0,
            wheel_limited: false,
            reset: false,
            min_clearance_m: f64::NAN,
            collided: false,
            f_ob_in_chair: [0.0; 2],
            f_fb_in_chair: [0.0; 2],
            front_to_target_m: f64::NAN,
            singular_case: 0,
            danger: false,
        }
    }

    #[test]
    fn dense_search_finds_the_distance_to_a_straight_path() {
        // A straight path from (0, 0) to (10, 0): beside it the distance is
        // |y|, beyond its end the distance to the end point.
        let path = cwa_path::builder::straight(10.0).unwrap();
        for (x, y, want) in [
            (3.3, 0.7, 0.7),
            (7.01, -2.5, 2.5),
            (13.0, 4.0, 5.0),
            (-3.0, 0.0, 3.0),
        ] {
            let d = dense_nearest_distance(&path, cwa_path::Vec2::new(x, y), 0.01);
            assert!((d - want).abs() < 1e-9, "({x}, {y}): {d} vs {want}");
        }
    }

    #[test]
    fn oscillations_and_convergence() {
        let t = Trace {
            rows: [0.2, -0.2, 0.2, -0.2, 0.0]
                .iter()
                .map(|&d| row(0.0, d))
                .collect(),
        };
        assert_eq!(heading_oscillations(&t, 0.1), 1.5);
        let t = Trace {
            rows: [1.0, 0.5, 0.005, 0.02, 0.005, 0.004, 0.003]
                .iter()
                .map(|&l| row(l, 0.0))
                .collect(),
        };
        // dt = 1 s at 1 m/s: first below 1 cm at 2 m, but it comes back; held from 4 m.
        assert_eq!(distance_to_converge(&t, 1.0, 0.01, 2.0), Some(4.0));
        assert_eq!(distance_to_reach(&t, 1.0, 0.5), Some(0.0));
        assert!((error_at_distance(&t, 1.0, 3.5) - 0.02).abs() < 1e-12);
    }
}
