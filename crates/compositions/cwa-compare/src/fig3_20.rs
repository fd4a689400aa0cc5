//! Fig. 3.20: the initial angular error against the distance the chair
//! travels before it reaches the path.

use crate::comparison::{Claim, Comparison, Setting, Table};
use crate::error::CompareError;
use crate::figures::{lateral_error_figure, Series};
use crate::metrics::{distance_to_converge, error_vs_distance};
use crate::runner::{f, guard_claim, linear_preset, pose_on, Run, RunAudit};
use cwa_path::builder::straight;
use cwa_path::GuidePath;

/// The initial angular errors of the grid, degrees.
const ANGLES: [f64; 5] = [0.0, 20.0, 40.0, 60.0, 80.0];

/// The starts and tolerance of a setting.
struct Setup {
    /// The linear preset.
    name: &'static str,
    /// The straight path's length.
    len: f64,
    /// The starts' offsets to the left of the path.
    offsets: &'static [f64],
    /// The offset of the figure.
    chosen: f64,
    /// 'Reaches the path': lateral error below `tol`, held for 2.
    tol: f64,
    /// The run's duration, s.
    duration: f64,
    /// The unit of distance.
    unit: &'static str,
}

impl Setup {
    /// The setting's grid.
    fn of(setting: Setting) -> Self {
        let (len, offsets, chosen, tol, duration, unit): (
            f64,
            &'static [f64],
            f64,
            f64,
            f64,
            &'static str,
        ) = match setting {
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
        Self {
            name: linear_preset(setting),
            len,
            offsets,
            chosen,
            tol,
            duration,
            unit,
        }
    }
}

/// One start of the grid, run with the guard and with the literal law.
#[derive(Clone, Copy)]
struct Cell {
    /// Distance driven before reaching the path, with the guard.
    reach: Option<f64>,
    /// Singular steps with the guard.
    singular: u64,
    /// Singular-region entries of the literal law.
    literal_entries: u64,
    /// Singular steps of the literal law.
    literal_singular: u64,
}

/// Runs every start (`[angle][offset]`), with the guard and without it;
/// the figure's series are the guarded runs at the chosen offset.
fn grid(
    setup: &Setup,
    path: &GuidePath,
    audit: &mut Vec<RunAudit>,
) -> Result<(Vec<Vec<Cell>>, Vec<Series>), CompareError> {
    let empty = Cell {
        reach: None,
        singular: 0,
        literal_entries: 0,
        literal_singular: 0,
    };
    let mut cell = vec![vec![empty; setup.offsets.len()]; ANGLES.len()];
    let mut series = Vec::new();
    for (ai, &a) in ANGLES.iter().enumerate() {
        for (oi, &off) in setup.offsets.iter().enumerate() {
            // Chair to the left of the path, turned further left (away).
            let mut r = Run::new(
                path,
                pose_on(path, 1.0, off, f64::to_radians(a)),
                setup.name,
                10.0,
                0.0,
                setup.duration,
            );
            let label = format!("Δθ₀ = {a}°, offset {off}");
            let g = r.go(&label, audit)?;
            r.singular_guard = Some(false);
            let lit = r.go(&format!("{label}, literal"), audit)?;
            cell[ai][oi] = Cell {
                reach: distance_to_converge(&g.trace, 0.01, setup.tol, 2.0),
                singular: g.summary.singular_steps,
                literal_entries: lit.summary.singular_entries,
                literal_singular: lit.summary.singular_steps,
            };
            if off == setup.chosen {
                series.push((
                    format!("Δθ₀ = {a}°"),
                    error_vs_distance(&g.trace, 0.01, 2000),
                ));
            }
        }
    }
    Ok((cell, series))
}

/// A distance to reach the path, or `never`.
fn reach_text(reach: Option<f64>) -> String {
    reach.map_or("never".into(), |v| f(v, 2))
}

/// The claims on the grid: longer routes for larger angles (at offsets
/// where the literal law never enters the singular region), and every
/// start reaching the path.
fn claims(setup: &Setup, cell: &[Vec<Cell>], audit: &[RunAudit]) -> Vec<Claim> {
    let (offsets, unit) = (setup.offsets, setup.unit);
    let increasing = |oi: usize| {
        cell[..4]
            .windows(2)
            .all(|w| matches!((w[0][oi].reach, w[1][oi].reach), (Some(a), Some(b)) if b > a))
    };
    // Offsets where no 0–60° start enters the singular region even with
    // the literal law: the law's own geometry decides the route there.
    let clean: Vec<usize> = (0..offsets.len())
        .filter(|&oi| cell[..4].iter().all(|row| row[oi].literal_singular == 0))
        .collect();
    let chatter: Vec<String> = (0..offsets.len())
        .filter(|oi| !clean.contains(oi))
        .map(|oi| {
            let worst = cell
                .iter()
                .map(|row| row[oi].literal_entries)
                .max()
                .unwrap_or(0);
            format!("{} (literal law: up to {worst} entries)", f(offsets[oi], 1))
        })
        .collect();
    let dist_text = |oi: usize| {
        cell[..4]
            .iter()
            .map(|row| reach_text(row[oi].reach))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let all_reach = cell.iter().all(|row| row.iter().all(|c| c.reach.is_some()));
    vec![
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
                offsets.iter().enumerate().map(|(oi, o)| format!("offset {}: {}", f(*o, 1), cell[4][oi].singular)).collect::<Vec<_>>().join(", ")
            ),
        },
        guard_claim(audit),
    ]
}

/// The grid as a table: distance to reach the path (singular steps with
/// the guard; entries of the literal law) by angle and offset.
fn table(setup: &Setup, cell: &[Vec<Cell>]) -> Table {
    let unit = setup.unit;
    let mut header = vec!["Δθ₀".to_string()];
    header.extend(
        setup
            .offsets
            .iter()
            .map(|o| format!("offset {} {unit}", f(*o, 1))),
    );
    let rows = ANGLES
        .iter()
        .zip(cell)
        .map(|(a, row)| {
            let mut r = vec![format!("{a}°")];
            r.extend(row.iter().map(|c| {
                format!(
                    "{} ({}; {})",
                    reach_text(c.reach),
                    c.singular,
                    c.literal_entries
                )
            }));
            r
        })
        .collect();
    Table {
        caption: format!("Distance driven before reaching the path ({unit}), with the guard (its singular steps; entries of the literal law)"),
        header,
        rows,
    }
}

/// Runs the comparison.
pub fn run(setting: Setting) -> Result<Comparison, CompareError> {
    let setup = Setup::of(setting);
    let Setup {
        name,
        offsets,
        chosen,
        tol,
        unit,
        ..
    } = setup;
    let path = straight(setup.len).map_err(CompareError::path("fig3-20"))?;
    let mut audit = Vec::new();
    let (cell, series) = grid(&setup, &path, &mut audit)?;
    Ok(Comparison {
        name: "fig3-20".into(),
        setting,
        title: "Fig. 3.20: initial angular error vs distance to reach the path".into(),
        reconstruction: format!(
            "The thesis does not give the start. The chair starts beside a straight path, to its left, turned away from it by Δθ₀, and drives at full speed with no sideways push (`{name}` preset, with the exit guard; every start is run again with the literal law, guard off). Grid: offsets {offsets:?} {unit}; the figure shows offset {chosen} {unit}. At large offsets the literal law turns the chair square to the path and re-enters the singular region again and again (chatter): the table's last number counts those entries."
        ),
        how: format!("'Reaches the path' is the distance driven before the lateral error first drops below {tol} {unit} and stays there for 2 {unit}. The first claim is checked at every offset where no 0–60° start of the literal law has a singular step (the offsets where the route is the law's own, not the region's handling); it needs strictly increasing distances. The second needs every start of the grid, guarded, to reach the path."),
        claims: claims(&setup, &cell, &audit),
        tables: vec![table(&setup, &cell)],
        figures: vec![lateral_error_figure(
            format!("fig3-20-{}.png", setting.as_str()),
            format!("Lateral error from an offset of {chosen} {unit} ({})", setting.as_str()),
            unit,
            series,
        )],
        audit,
    })
}
