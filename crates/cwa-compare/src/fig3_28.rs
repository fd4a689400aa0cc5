//! Fig. 3.28: Brent's original ("old") EPC against the new EPC under a
//! sideways push switching sign while the chair drives along the path.

use crate::metrics::{error_vs_distance, heading_oscillations, left_for_good, xy};
use crate::report::{Claim, Comparison, Figure, Setting, Table};
use crate::runner::{f, linear_preset, Run};
use cwa_control::{preset, DesiredPoint, Law, Pose2};
use cwa_path::GuidePath;
use cwa_sim::RunResult;

struct Outcome {
    max_err: f64,
    osc: f64,
    left: bool,
    singular: u64,
    result: RunResult,
}

fn pattern(amp: f64, half_s: f64) -> Vec<(f64, f64, f64)> {
    let mut keys: Vec<(f64, f64, f64)> = (0..6)
        .map(|k| (k as f64 * half_s, 10.0, if k % 2 == 0 { amp } else { -amp }))
        .collect();
    keys.push((6.0 * half_s, 10.0, 0.0));
    keys
}

fn one(path: &GuidePath, preset_name: &str, law: Law, amp: f64, half_s: f64, far: f64) -> Outcome {
    let duration = 6.0 * half_s + 40.0;
    let mut run = Run::new(
        path,
        Pose2::new(0.0, 0.0, 0.0),
        preset_name,
        10.0,
        0.0,
        duration,
    );
    run.keys = pattern(amp, half_s);
    run.law = Some(law);
    if law == Law::Brent {
        // Brent's planner integrates its desired point; the original has no reset.
        run.desired_point = Some(DesiredPoint::Integrated);
        run.reset_angle_deg = Some(None);
    }
    let result = run.go();
    let planned = (duration / 0.01).round() as usize;
    Outcome {
        max_err: result.summary.max_abs_lateral_error_m,
        osc: heading_oscillations(&result.trace, 5f64.to_radians()),
        left: left_for_good(&result.trace, planned, far),
        singular: result.summary.singular_steps,
        result,
    }
}

/// Runs the comparison.
pub fn run(setting: Setting) -> Comparison {
    let name = linear_preset(setting);
    let l_max = preset(name).map(|p| p.epc.l_max_m()).unwrap_or(1.0);
    let (path, halves, unit) = match setting {
        Setting::Thesis => (
            GuidePath::from_xy(&[
                [0.0, 0.0],
                [100.0, 0.0],
                [200.0, 10.0],
                [300.0, 10.0],
                [400.0, 0.0],
            ]),
            [10.0, 20.0, 40.0],
            "units",
        ),
        Setting::Chair => (
            GuidePath::from_xy(&[
                [0.0, 0.0],
                [30.0, 0.0],
                [60.0, 3.0],
                [90.0, 3.0],
                [120.0, 0.0],
            ]),
            [3.0, 6.0, 12.0],
            "m",
        ),
    };
    let Ok(path) = path else {
        unreachable!("fixed path is valid")
    };
    let chosen = halves[1];
    let far = 1.5 * l_max;
    let mut rows = Vec::new();
    let mut new_ever_left = false;
    let mut at = std::collections::HashMap::new();
    for &h in &halves {
        for amp in [5.0, 10.0] {
            let new = one(&path, name, Law::Epc, amp, h, far);
            let old = one(&path, name, Law::Brent, amp, h, far);
            new_ever_left |= new.left;
            rows.push(vec![
                f(h, 0),
                format!("±{amp}"),
                f(new.max_err, 2),
                f(new.osc, 1),
                yes(new.left),
                new.singular.to_string(),
                f(old.max_err, 2),
                f(old.osc, 1),
                yes(old.left),
            ]);
            if h == chosen {
                at.insert(amp as i32, (new, old));
            }
        }
    }
    let (n5, o5) = &at[&5];
    let (n10, o10) = &at[&10];
    let claims = vec![
        Claim {
            text: "At ±5 the old EPC oscillates in heading more than the new one".into(),
            holds: o5.osc > n5.osc,
            evidence: format!(
                "heading oscillations (>5° swings): old {}, new {} (half-period {chosen} s)",
                f(o5.osc, 1),
                f(n5.osc, 1)
            ),
        },
        Claim {
            text: "At ±10 the old EPC leaves the path for good, the new one does not".into(),
            holds: o10.left && !n10.left,
            evidence: format!(
                "old: left = {}, max |l| = {} {unit}; new: left = {}, max |l| = {} {unit}",
                o10.left,
                f(o10.max_err, 2),
                n10.left,
                f(n10.max_err, 2)
            ),
        },
        Claim {
            text: "The new EPC never leaves the path for good (whole grid)".into(),
            holds: !new_ever_left,
            evidence: format!("over half-periods {halves:?} s and ±5, ±10"),
        },
    ];
    // Guide path clipped to where the chairs drove, so the figure shows them.
    let (new_xy, old_xy) = (xy(&n5.result.trace, 3000), xy(&o5.result.trace, 3000));
    let x_hi = new_xy
        .iter()
        .chain(&old_xy)
        .map(|p| p.0)
        .fold(f64::NEG_INFINITY, f64::max)
        + 2.0 * l_max;
    let guide: Vec<(f64, f64)> = (0..=2000)
        .map(|i| path.position(path.length_m() * i as f64 / 2000.0))
        .map(|p| (p.x, p.y))
        .filter(|p| p.0 <= x_hi)
        .collect();
    let file = |s: &str| format!("fig3-28-{}-{s}.png", setting.as_str());
    Comparison {
        name: "fig3-28".into(),
        setting,
        title: "Fig. 3.28: old (Brent's original) vs new EPC under a switching push".into(),
        reconstruction: format!(
            "The thesis gives neither gains, speed nor switching period. Both laws use the `{name}` gains (P, D, β, λ of eq. 3.23); the chair drives at full speed (1 {unit}/s) along a gentle S-shaped path; the sideways stick alternates +A, −A six times with a half-period h, then is released. h = {chosen} s is chosen so that the chair travels about {chosen} {unit} per swing, several times the swing itself ({} {unit} at ±5): at h much shorter than that no controller can follow without turning square to the path. The old EPC uses its own reference (F⊥ = βF_y M_r T, integrated desired point with l(0) ⟂ T, no reset, no singularity handling); the new one the perpendicular projection. 'Leaves the path for good' means the run ended early (the chair turned round and stopped at a path end) or it finished more than 1.5 l_max = {} {unit} off the path.",
            f(2.0 * l_max * 0.5, 1),
            f(far, 2)
        ),
        claims,
        tables: vec![Table {
            caption: format!("Grid (h = half-period in s; new | old): max |l| in {unit}, heading oscillations, left for good, singular steps"),
            header: ["h", "push", "new max |l|", "new osc.", "new left", "new singular", "old max |l|", "old osc.", "old left"].map(String::from).to_vec(),
            rows,
        }],
        figures: vec![
            Figure {
                file: file("paths"),
                title: format!("Driven paths at ±5, h = {chosen} s ({})", setting.as_str()),
                x_label: format!("x ({unit})"),
                y_label: format!("y ({unit})"),
                series: vec![("guide path".into(), guide), ("new EPC".into(), new_xy), ("old EPC".into(), old_xy)],
                equal_aspect: true,
            },
            Figure {
                file: file("error"),
                title: format!("Lateral error at ±10, h = {chosen} s ({})", setting.as_str()),
                x_label: format!("distance driven ({unit})"),
                y_label: format!("lateral error ({unit})"),
                series: vec![("new EPC".into(), error_vs_distance(&n10.result.trace, 0.01, 3000)), ("old EPC".into(), error_vs_distance(&o10.result.trace, 0.01, 3000))],
                equal_aspect: false,
            },
        ],
    }
}

fn yes(b: bool) -> String {
    if b { "yes" } else { "no" }.into()
}
