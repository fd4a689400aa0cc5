//! Samson's controller against the new EPC on a curved path (sections 3.5.1
//! and 3.5.3), from the same off-path starts, one near the path's centre of
//! curvature.

use crate::metrics::{distance_to_converge, error_vs_distance};
use crate::report::{Claim, Comparison, Figure, Setting, Table};
use crate::runner::{f, linear_preset, pose_on, Run};
use cwa_control::Law;
use cwa_path::builder::PathBuilder;

/// Runs the comparison.
pub fn run(setting: Setting) -> Comparison {
    let name = linear_preset(setting);
    let (radius, unit) = match setting {
        Setting::Thesis => (5.0, "units"),
        Setting::Chair => (3.0, "m"),
    };
    let Ok(path) = PathBuilder::new()
        .straight(2.0)
        .left_turn(radius, 1.5 * std::f64::consts::PI)
        .straight(10.0)
        .build()
    else {
        unreachable!("fixed path is valid")
    };
    // Offsets to the left (towards the centre of the left arc) are positive.
    let offsets = [
        -0.4 * radius,
        0.2 * radius,
        0.5 * radius,
        0.9 * radius,
        0.98 * radius,
    ];
    let s0 = 2.0 + 0.5 * radius;
    let duration = path.length_m() + 10.0;
    let tol = 0.01;
    let mut rows = Vec::new();
    let mut series = Vec::new();
    let mut conv = Vec::new();
    for &off in &offsets {
        let start = pose_on(&path, s0, off, 0.0);
        let epc = Run::new(&path, start, name, 10.0, 0.0, duration).go();
        let mut sam_run = Run::new(&path, start, name, 10.0, 0.0, duration);
        sam_run.law = Some(Law::Samson);
        let sam = sam_run.go();
        let de = distance_to_converge(&epc.trace, 0.01, tol, 2.0);
        let ds = distance_to_converge(&sam.trace, 0.01, tol, 2.0);
        let stopped = sam.summary.singular_steps > 0;
        rows.push(vec![
            f(off, 2),
            f(1.0 - off / radius, 2),
            de.map_or("never".into(), |v| f(v, 2)),
            epc.summary.saturated_steps.to_string(),
            ds.map_or("never".into(), |v| f(v, 2)),
            sam.summary.saturated_steps.to_string(),
            if stopped {
                format!(
                    "stopped ({} steps at the centre)",
                    sam.summary.singular_steps
                )
            } else {
                "no".into()
            },
            f(sam.summary.distance_m, 1),
        ]);
        conv.push((off, de, ds, stopped));
        series.push((
            format!("EPC, l₀ = {}", f(off, 2)),
            error_vs_distance(&epc.trace, 0.01, 1500),
        ));
        series.push((
            format!("Samson, l₀ = {}", f(off, 2)),
            error_vs_distance(&sam.trace, 0.01, 1500),
        ));
    }
    let ordinary = &conv[..3];
    let near = conv[4];
    let claims = vec![
        Claim {
            text: "Both controllers reach the path from ordinary off-path starts".into(),
            holds: ordinary.iter().all(|c| c.1.is_some() && c.2.is_some()),
            evidence: ordinary
                .iter()
                .map(|c| {
                    format!(
                        "l₀ = {}: EPC {}, Samson {}",
                        f(c.0, 2),
                        c.1.map_or("never".into(), |v| f(v, 2)),
                        c.2.map_or("never".into(), |v| f(v, 2))
                    )
                })
                .collect::<Vec<_>>()
                .join("; "),
        },
        Claim {
            text: "Near the centre of curvature Samson's law breaks down, the EPC does not".into(),
            holds: near.3 && near.1.is_some(),
            evidence: format!(
                "l₀ = {} (1 − c_c l = {}): Samson {}; EPC reaches the path after {} {unit}",
                f(near.0, 2),
                f(1.0 - near.0 / radius, 2),
                if near.3 {
                    "stops (eq. 3.9 divides by 1 − c_c l → 0)"
                } else {
                    "keeps going"
                },
                near.1.map_or("never".into(), |v| f(v, 2))
            ),
        },
    ];
    Comparison {
        name: "samson".into(),
        setting,
        title: "Samson's controller vs the new EPC on a curve".into(),
        reconstruction: format!(
            "A left arc of radius {radius} {unit} (270°) between two straights; both controllers use the `{name}` gains (Samson's P_l = P, D_l = D, eq. 3.8) and drive at full speed with no push, from starts on the arc offset towards (+) or away from (−) its centre, heading along the path. Samson's law is undefined where 1 − c_c l = 0 (the chair at the centre of curvature); CWA's answer is to stop the chair within |1 − c_c l| < 0.05 and report it. 'Reaches the path' = lateral error below {tol} {unit}, held for 2 {unit}."
        ),
        claims,
        tables: vec![Table {
            caption: format!("Starts and outcomes (distances in {unit})"),
            header: ["l₀", "1 − c_c l₀", "EPC reaches", "EPC saturated", "Samson reaches", "Samson saturated", "Samson blow-up", "Samson driven"].map(String::from).to_vec(),
            rows,
        }],
        figures: vec![Figure {
            file: format!("samson-{}.png", setting.as_str()),
            title: format!("Lateral error from off-path starts on a curve ({})", setting.as_str()),
            x_label: format!("distance driven ({unit})"),
            y_label: format!("lateral error ({unit})"),
            series,
            equal_aspect: false,
        }],
    }
}
