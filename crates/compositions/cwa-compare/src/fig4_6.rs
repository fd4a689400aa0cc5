//! Fig. 4.6: the nearest-point reset of section 4.3.3 on a sharp bend.

use crate::comparison::{Claim, Comparison, Figure, Setting, Table};
use crate::error::CompareError;
use crate::figures::{guide_xy, map_figure};
use crate::metrics::{dense_nearest_distance, distance};
use crate::runner::{f, guard_claim, nonlinear_preset, Run, RunAudit};
use cwa_control::Pose2;
use cwa_path::builder::PathBuilder;
use cwa_path::GuidePath;
use cwa_sim::RunResult;
use std::f64::consts::FRAC_PI_2;

/// What one run on the bend shows of the reset.
struct Stats {
    /// Resets fired.
    resets: u64,
    /// The largest `|α − 90°|`, degrees.
    worst_alpha_dev_deg: f64,
    /// The largest gap at a reset between `|R − R_d|` and the nearest
    /// distance by a dense search.
    reset_gap: f64,
    /// The final lateral error.
    final_err: f64,
}

/// α (degrees) between `l` and `T_d` at each row, with the distance driven;
/// only where `‖l‖ ≥ min_l`.
fn alphas(path: &GuidePath, r: &RunResult, min_l: f64) -> Vec<(f64, f64)> {
    let d = distance(&r.trace, 0.01);
    r.trace
        .rows
        .iter()
        .zip(d)
        .filter_map(|(row, s)| {
            let p = path.sample(row.s_d_m);
            let l = cwa_path::Vec2::new(row.x_m, row.y_m) - p.position_in_world;
            (l.norm() >= min_l).then(|| {
                (
                    s,
                    (l.dot(&p.tangent_in_world) / l.norm())
                        .clamp(-1.0, 1.0)
                        .acos()
                        .to_degrees(),
                )
            })
        })
        .collect()
}

/// The reset statistics of run `r` on `path` (α only where `‖l‖ ≥ min_l`).
fn stats(path: &GuidePath, r: &RunResult, min_l: f64) -> Stats {
    let worst = alphas(path, r, min_l)
        .iter()
        .map(|&(_, a)| (a - 90.0).abs())
        .fold(0.0, f64::max);
    // At a reset the desired point must be the globally nearest point,
    // checked against an independent dense search (1 cm samples, refined).
    let mut gap: f64 = 0.0;
    for row in r.trace.rows.iter().filter(|row| row.reset) {
        let at = cwa_path::Vec2::new(row.x_m, row.y_m);
        let dense = dense_nearest_distance(path, at, 0.01);
        gap = gap.max(((at - path.position(row.s_d_m)).norm() - dense).abs());
    }
    Stats {
        resets: r.summary.resets,
        worst_alpha_dev_deg: worst,
        reset_gap: gap,
        final_err: r.summary.final_lateral_error_m,
    }
}

/// The bends, pushes and preset the comparison runs.
struct Setup {
    /// The nonlinear preset.
    name: &'static str,
    /// The straight before the bend (the one after is twice as long).
    leg: f64,
    /// The bends' radii.
    radii: [f64; 3],
    /// The sideways pushes.
    pushes: [f64; 2],
    /// α is measured only where `‖l‖ ≥ min_l` (the law's `ts`).
    min_l: f64,
    /// The unit of distance.
    unit: &'static str,
    /// The bend radius of the claims and figures.
    chosen_r: f64,
    /// The push of the claims and figures.
    chosen_push: f64,
}

impl Setup {
    /// The setting's grid.
    fn of(setting: Setting) -> Self {
        let (leg, radii, pushes, min_l, unit) = match setting {
            Setting::Thesis => (15.0, [1.0, 2.0, 4.0], [7.0, 10.0], 0.25, "units"),
            Setting::Chair => (6.0, [0.8, 1.5, 3.0], [7.0, 10.0], 0.04, "m"),
        };
        Self {
            name: nonlinear_preset(setting),
            leg,
            radii,
            pushes,
            min_l,
            unit,
            chosen_r: radii[1],
            chosen_push: pushes[0],
        }
    }

    /// A straight, a 90° left bend of `radius`, and a straight.
    fn bend(&self, radius: f64) -> Result<GuidePath, cwa_path::PathError> {
        PathBuilder::new()
            .straight(self.leg)
            .left_turn(radius, FRAC_PI_2)
            .straight(2.0 * self.leg)
            .build()
    }

    /// One run on the bend `path`: pushed to the right (outside the left
    /// bend) with `push` from 2 s until past the bend, then let go; with
    /// or without the reset.
    fn go(
        &self,
        path: &GuidePath,
        push: f64,
        reset: bool,
        radius: f64,
        audit: &mut Vec<RunAudit>,
    ) -> Result<RunResult, CompareError> {
        let t_off = 2.0 + self.leg + self.chosen_r * FRAC_PI_2;
        let mut r = Run::new(
            path,
            Pose2::new(0.0, 0.0, 0.0),
            self.name,
            10.0,
            0.0,
            t_off + 2.0 * self.leg + 10.0,
        );
        r.keys = vec![(0.0, 10.0, 0.0), (2.0, 10.0, -push), (t_off, 10.0, 0.0)];
        if !reset {
            r.reset_angle_deg = Some(None);
        }
        r.go(
            &format!("bend r = {radius}, push {push}, reset {reset}"),
            audit,
        )
    }
}

/// The chosen bend's path and runs (with and without the reset) and
/// their statistics.
struct Chosen {
    /// The bend.
    path: GuidePath,
    /// The run with the reset.
    with: RunResult,
    /// The run without it.
    without: RunResult,
    /// Statistics of `with`.
    sw: Stats,
    /// Statistics of `without`.
    so: Stats,
}

/// Runs every bend and push with and without the reset: the table's rows
/// and the chosen bend's runs.
fn grid(
    setup: &Setup,
    audit: &mut Vec<RunAudit>,
) -> Result<(Vec<Vec<String>>, Option<Chosen>), CompareError> {
    let min_l = setup.min_l;
    let mut rows = Vec::new();
    let mut chosen = None;
    for &radius in &setup.radii {
        let Ok(path) = setup.bend(radius) else {
            continue;
        };
        for &push in &setup.pushes {
            let with = setup.go(&path, push, true, radius, audit)?;
            let without = setup.go(&path, push, false, radius, audit)?;
            let (sw, so) = (stats(&path, &with, min_l), stats(&path, &without, min_l));
            rows.push(vec![
                f(radius, 1),
                f(push, 0),
                sw.resets.to_string(),
                f(sw.worst_alpha_dev_deg, 1),
                format!("{:.1e}", sw.reset_gap),
                f(sw.final_err, 3),
                f(so.worst_alpha_dev_deg, 1),
                f(so.final_err, 3),
            ]);
            if radius == setup.chosen_r && push == setup.chosen_push {
                chosen = Some(Chosen {
                    path: path.clone(),
                    with,
                    without,
                    sw,
                    so,
                });
            }
        }
    }
    Ok((rows, chosen))
}

/// The reset's claims on the chosen bend (and the exit guard's).
fn claims(setup: &Setup, c: &Chosen, audit: &[RunAudit]) -> Vec<Claim> {
    let (sw, so, unit, chosen_push) = (&c.sw, &c.so, setup.unit, setup.chosen_push);
    vec![
        Claim {
            text: "On the bend α leaves [80°, 100°] and the reset fires".into(),
            holds: sw.resets >= 1 && so.worst_alpha_dev_deg > 10.0,
            evidence: format!("{} resets; without reset |α − 90°| reaches {}°", sw.resets, f(so.worst_alpha_dev_deg, 1)),
        },
        Claim {
            text: "At each reset the desired point jumps to the nearest path point".into(),
            holds: sw.resets >= 1 && sw.reset_gap < 1e-6,
            evidence: format!("largest gap between |R − R_d| and the nearest distance by an independent dense search at a reset: {:.1e} {unit}", sw.reset_gap),
        },
        Claim {
            text: "With the reset α stays closer to 90° than without".into(),
            holds: sw.worst_alpha_dev_deg < so.worst_alpha_dev_deg,
            evidence: format!("max |α − 90°|: {}° with, {}° without (only where ‖l‖ ≥ ts)", f(sw.worst_alpha_dev_deg, 1), f(so.worst_alpha_dev_deg, 1)),
        },
        Claim {
            text: "After the push the chair returns to the path".into(),
            holds: sw.final_err.abs() < 0.05 * (chosen_push * 0.1).max(0.2),
            evidence: format!("final lateral error {} {unit}", f(sw.final_err, 3)),
        },
        guard_claim(audit),
    ]
}

/// The chosen bend's map (guide path, chair and desired point with the
/// reset) and its α with and without the reset.
fn figures(setting: Setting, setup: &Setup, c: &Chosen) -> Vec<Figure> {
    let (path, unit) = (&c.path, setup.unit);
    let desired: Vec<(f64, f64)> = c
        .with
        .trace
        .rows
        .iter()
        .step_by(5)
        .map(|r| path.position(r.s_d_m))
        .map(|p| (p.x, p.y))
        .collect();
    let chair: Vec<(f64, f64)> = c
        .with
        .trace
        .rows
        .iter()
        .step_by(5)
        .map(|r| (r.x_m, r.y_m))
        .collect();
    vec![
        map_figure(
            format!("fig4-6-{}-paths.png", setting.as_str()),
            format!(
                "Chair and desired point with the reset ({})",
                setting.as_str()
            ),
            unit,
            vec![
                ("guide path".into(), guide_xy(path, 400)),
                ("chair".into(), chair),
                ("desired point".into(), desired),
            ],
        ),
        Figure {
            file: format!("fig4-6-{}-alpha.png", setting.as_str()),
            title: format!(
                "Normal angle α with and without the reset ({})",
                setting.as_str()
            ),
            x_label: format!("distance driven ({unit})"),
            y_label: "α (degrees)".into(),
            series: vec![
                ("with reset".into(), alphas(path, &c.with, setup.min_l)),
                (
                    "without reset".into(),
                    alphas(path, &c.without, setup.min_l),
                ),
            ],
            equal_aspect: false,
        },
    ]
}

/// Runs the comparison.
pub fn run(setting: Setting) -> Result<Comparison, CompareError> {
    let setup = Setup::of(setting);
    let Setup {
        name,
        leg,
        radii,
        pushes,
        min_l,
        unit,
        chosen_r,
        chosen_push,
    } = setup;
    let mut audit: Vec<RunAudit> = Vec::new();
    let (rows, chosen) = grid(&setup, &mut audit)?;
    let Some(chosen) = chosen else {
        return Err(CompareError::NotInGrid {
            comparison: "fig4-6",
            what: "bend",
        });
    };
    Ok(Comparison {
        name: "fig4-6".into(),
        setting,
        title: "Fig. 4.6: nearest-point reset on a sharp bend".into(),
        reconstruction: format!(
            "The thesis gives the threshold (80°) but not the path or push. Here a straight of {leg} {unit}, a 90° left bend of radius {chosen_r} {unit}, and a straight; the `{name}` preset (nonlinear EPC, desired point integrated from s_d'' as in Brent's planner); the chair is pushed to the right (outside the bend) with {chosen_push} from 2 s until past the bend, then released. The push stays below F_m (section 4.3.2: above it the chair breaks away for good), because Fig. 4.6 shows the chair coming back to the path's end E; the grid's push of 10 breaks away, comes back to the first straight heading against the path, and follows it backwards (the direction of travel decides the path direction, thesis note 7). α is measured only where ‖l‖ ≥ ts = {min_l} {unit}, below which its direction is noise. Grid: bend radius {radii:?} {unit} × push {pushes:?}; each with and without the reset."
        ),
        claims: claims(&setup, &chosen, &audit),
        tables: vec![Table {
            caption: "Grid: with reset (resets, max |α − 90°|, gap to the nearest point at resets, final error) | without reset (max |α − 90°|, final error)".into(),
            header: ["radius", "push", "resets", "max |α−90°|", "reset gap", "final l", "no reset: max |α−90°|", "no reset: final l"].map(String::from).to_vec(),
            rows,
        }],
        figures: figures(setting, &setup, &chosen),
        how: "The reset fires: at least one reset, and without it |α − 90°| exceeds 10°. The jump goes to the nearest point: at every reset, |R − R_d| equals the distance to the path found by a dense search of its own (1 cm samples and a golden-section refinement, using only the path's position function) to 1e-6. α closer to 90°: the largest |α − 90°| with the reset below the one without. The return: the final |l| below 5 % of the push's offset scale.".into(),
        audit,
    })
}
