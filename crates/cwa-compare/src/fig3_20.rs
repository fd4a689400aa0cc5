//! Fig. 3.20: the initial angular error against the distance the chair
//! travels before it reaches the path.

use crate::metrics::{distance_to_converge, error_vs_distance};
use crate::report::{Claim, Comparison, Figure, Setting, Table};
use crate::runner::{f, linear_preset, pose_on, Run};
use cwa_path::builder::straight;

/// Runs the comparison.
pub fn run(setting: Setting) -> Comparison {
    let name = linear_preset(setting);
    let (len, offsets, tol, duration, unit) = match setting {
        Setting::Thesis => (200.0, [2.0, 5.0, 10.0], 0.01, 150.0, "units"),
        Setting::Chair => (80.0, [0.3, 0.6, 1.0], 0.01, 70.0, "m"),
    };
    let Ok(path) = straight(len) else {
        unreachable!("fixed path is valid")
    };
    let angles = [0.0, 20.0, 40.0, 60.0, 80.0];
    let chosen = offsets[1];
    let mut dist = vec![vec![None; offsets.len()]; angles.len()];
    let mut series = Vec::new();
    let mut singular_at_80 = 0;
    for (ai, &a) in angles.iter().enumerate() {
        for (oi, &off) in offsets.iter().enumerate() {
            // Chair to the left of the path, turned further left (away).
            let r = Run::new(
                &path,
                pose_on(&path, 1.0, off, f64::to_radians(a)),
                name,
                10.0,
                0.0,
                duration,
            )
            .go();
            dist[ai][oi] = distance_to_converge(&r.trace, 0.01, tol, 2.0);
            if off == chosen {
                series.push((
                    format!("Δθ₀ = {a}°"),
                    error_vs_distance(&r.trace, 0.01, 2000),
                ));
                if a == 80.0 {
                    singular_at_80 = r.summary.singular_steps;
                }
            }
        }
    }
    let oi = 1;
    let d: Vec<Option<f64>> = dist.iter().map(|row| row[oi]).collect();
    let monotonic = d[..4]
        .windows(2)
        .all(|w| matches!((w[0], w[1]), (Some(a), Some(b)) if b > a));
    let all_reach = dist.iter().all(|row| row.iter().all(Option::is_some));
    let grid_monotonic: Vec<String> = offsets
        .iter()
        .enumerate()
        .filter(|&(i, _)| {
            !dist[..4]
                .windows(2)
                .all(|w| matches!((w[0][i], w[1][i]), (Some(a), Some(b)) if b > a))
        })
        .map(|(_, o)| f(*o, 1))
        .collect();
    let claims = vec![
        Claim {
            text: "The larger the initial angular error (0° to 60°), the longer the route to the path".into(),
            holds: monotonic,
            evidence: format!(
                "offset {chosen} {unit}: distances {} {unit}{}",
                d.iter().take(4).map(|x| x.map_or("never".into(), |v| f(v, 2))).collect::<Vec<_>>().join(", "),
                if grid_monotonic.is_empty() { String::new() } else { format!("; not monotonic at offsets {}", grid_monotonic.join(", ")) }
            ),
        },
        Claim {
            text: "From every start, 80° included (inside the singular region), the chair reaches the path".into(),
            holds: all_reach,
            evidence: format!("80° start: {} singular steps (turning on the spot) at offset {chosen} {unit}", singular_at_80),
        },
    ];
    let mut header = vec!["Δθ₀".to_string()];
    header.extend(
        offsets
            .iter()
            .map(|o| format!("offset {} {unit}", f(*o, 1))),
    );
    let rows = angles
        .iter()
        .zip(&dist)
        .map(|(a, row)| {
            let mut r = vec![format!("{a}°")];
            r.extend(row.iter().map(|x| x.map_or("never".into(), |v| f(v, 2))));
            r
        })
        .collect();
    Comparison {
        name: "fig3-20".into(),
        setting,
        title: "Fig. 3.20: initial angular error vs distance to reach the path".into(),
        reconstruction: format!(
            "The thesis does not give the start. The chair starts beside a straight path, to its left, turned away from it by Δθ₀, and drives at full speed with no sideways push (`{name}` preset). 'Reaches the path' is the distance driven before the lateral error first drops below {tol} {unit} and stays there for 2 {unit}. Grid: offsets {offsets:?} {unit}."
        ),
        claims,
        tables: vec![Table { caption: format!("Distance driven before reaching the path ({unit})"), header, rows }],
        figures: vec![Figure {
            file: format!("fig3-20-{}.png", setting.as_str()),
            title: format!("Lateral error from an offset of {chosen} {unit} ({})", setting.as_str()),
            x_label: format!("distance driven ({unit})"),
            y_label: format!("lateral error ({unit})"),
            series,
            equal_aspect: false,
        }],
    }
}
