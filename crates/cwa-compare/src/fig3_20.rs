//! Fig. 3.20: the initial angular error against the distance the chair
//! travels before it reaches the path.

use crate::metrics::{distance_to_converge, error_vs_distance};
use crate::report::{Claim, CompareError, Comparison, Figure, Setting, Table};
use crate::runner::{f, guard_claim, linear_preset, pose_on, Run};
use cwa_path::builder::straight;

/// Runs the comparison.
pub fn run(setting: Setting) -> Result<Comparison, CompareError> {
    let name = linear_preset(setting);
    let (len, offsets, chosen, tol, duration, unit): (f64, &[f64], f64, f64, f64, &str) =
        match setting {
            Setting::Thesis => (
                200.0,
                &[0.5, 1.0, 2.0, 5.0, 10.0],
                1.0,
                0.01,
                150.0,
                "units",
            ),
            Setting::Chair => (80.0, &[0.1, 0.3, 0.6, 1.0], 0.3, 0.01, 70.0, "m"),
        };
    let path = straight(len).map_err(|e| CompareError::Run(format!("fig3-20 path: {e}")))?;
    let angles = [0.0, 20.0, 40.0, 60.0, 80.0];
    let mut audit = Vec::new();
    // [angle][offset]: (distance with the guard, singular steps with it,
    // literal entries, literal singular steps)
    let mut cell = vec![vec![(None, 0u64, 0u64, 0u64); offsets.len()]; angles.len()];
    let mut series = Vec::new();
    for (ai, &a) in angles.iter().enumerate() {
        for (oi, &off) in offsets.iter().enumerate() {
            // Chair to the left of the path, turned further left (away).
            let mut r = Run::new(
                &path,
                pose_on(&path, 1.0, off, f64::to_radians(a)),
                name,
                10.0,
                0.0,
                duration,
            );
            let label = format!("Δθ₀ = {a}°, offset {off}");
            let g = r.go(&label, &mut audit)?;
            r.singular_guard = Some(false);
            let lit = r.go(&format!("{label}, literal"), &mut audit)?;
            cell[ai][oi] = (
                distance_to_converge(&g.trace, 0.01, tol, 2.0),
                g.summary.singular_steps,
                lit.summary.singular_entries,
                lit.summary.singular_steps,
            );
            if off == chosen {
                series.push((
                    format!("Δθ₀ = {a}°"),
                    error_vs_distance(&g.trace, 0.01, 2000),
                ));
            }
        }
    }
    let increasing = |oi: usize| {
        cell[..4]
            .windows(2)
            .all(|w| matches!((w[0][oi].0, w[1][oi].0), (Some(a), Some(b)) if b > a))
    };
    // Offsets where no 0–60° start enters the singular region even with
    // the literal law: the law's own geometry decides the route there.
    let clean: Vec<usize> = (0..offsets.len())
        .filter(|&oi| cell[..4].iter().all(|row| row[oi].3 == 0))
        .collect();
    let chatter: Vec<String> = (0..offsets.len())
        .filter(|oi| !clean.contains(oi))
        .map(|oi| {
            let worst = cell.iter().map(|row| row[oi].2).max().unwrap_or(0);
            format!("{} (literal law: up to {worst} entries)", f(offsets[oi], 1))
        })
        .collect();
    let dist_text = |oi: usize| {
        cell[..4]
            .iter()
            .map(|row| row[oi].0.map_or("never".into(), |v| f(v, 2)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let all_reach = cell.iter().all(|row| row.iter().all(|c| c.0.is_some()));
    let claims = vec![
        Claim {
            text: "The larger the initial angular error (0° to 60°), the longer the route to the path, at every offset where no such start enters the singular region".into(),
            holds: !clean.is_empty() && clean.iter().all(|&oi| increasing(oi)),
            evidence: format!(
                "{}{}",
                clean
                    .iter()
                    .map(|&oi| format!("offset {} {unit}: {} {unit}{}", f(offsets[oi], 1), dist_text(oi), if increasing(oi) { "" } else { " (not increasing)" }))
                    .collect::<Vec<_>>()
                    .join("; "),
                if chatter.is_empty() { String::new() } else { format!("; offsets where the literal law turns square to the path and chatters on the region's edge: {}", chatter.join(", ")) }
            ),
        },
        Claim {
            text: "From every start, 80° included (inside the singular region), the chair reaches the path".into(),
            holds: all_reach,
            evidence: format!(
                "80° starts: {} singular steps (turning on the spot) with the guard",
                offsets.iter().enumerate().map(|(oi, o)| format!("offset {}: {}", f(*o, 1), cell[4][oi].1)).collect::<Vec<_>>().join(", ")
            ),
        },
        guard_claim(&audit),
    ];
    let mut header = vec!["Δθ₀".to_string()];
    header.extend(
        offsets
            .iter()
            .map(|o| format!("offset {} {unit}", f(*o, 1))),
    );
    let rows = angles
        .iter()
        .zip(&cell)
        .map(|(a, row)| {
            let mut r = vec![format!("{a}°")];
            r.extend(row.iter().map(|c| {
                format!(
                    "{} ({}; {})",
                    c.0.map_or("never".into(), |v| f(v, 2)),
                    c.1,
                    c.2
                )
            }));
            r
        })
        .collect();
    Ok(Comparison {
        name: "fig3-20".into(),
        setting,
        title: "Fig. 3.20: initial angular error vs distance to reach the path".into(),
        reconstruction: format!(
            "The thesis does not give the start. The chair starts beside a straight path, to its left, turned away from it by Δθ₀, and drives at full speed with no sideways push (`{name}` preset, with the exit guard; every start is run again with the literal law, guard off). Grid: offsets {offsets:?} {unit}; the figure shows offset {chosen} {unit}. At large offsets the literal law turns the chair square to the path and re-enters the singular region again and again (chatter): the table's last number counts those entries."
        ),
        how: format!("'Reaches the path' is the distance driven before the lateral error first drops below {tol} {unit} and stays there for 2 {unit}. The first claim is checked at every offset where no 0–60° start of the literal law has a singular step (the offsets where the route is the law's own, not the region's handling); it needs strictly increasing distances. The second needs every start of the grid, guarded, to reach the path."),
        claims,
        tables: vec![Table {
            caption: format!("Distance driven before reaching the path ({unit}), with the guard (its singular steps; entries of the literal law)"),
            header,
            rows,
        }],
        figures: vec![Figure {
            file: format!("fig3-20-{}.png", setting.as_str()),
            title: format!("Lateral error from an offset of {chosen} {unit} ({})", setting.as_str()),
            x_label: format!("distance driven ({unit})"),
            y_label: format!("lateral error ({unit})"),
            series,
            equal_aspect: false,
        }],
        audit,
    })
}
