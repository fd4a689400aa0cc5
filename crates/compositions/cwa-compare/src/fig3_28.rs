//! Fig. 3.28: Brent's original ("old") EPC against the new EPC under a
//! sideways push switching sign while the chair drives along the path.

use crate::comparison::{Claim, Comparison, Figure, Setting, Table};
use crate::error::CompareError;
use crate::figures::{guide_xy, lateral_error_figure, map_figure};
use crate::metrics::{error_vs_distance, heading_oscillations, left_for_good, xy};
use crate::runner::{f, guard_claim, linear_preset, load_preset, Run, RunAudit};
use cwa_control::{DesiredPoint, Law, Pose2};
use cwa_path::GuidePath;
use cwa_sim::RunResult;

/// One run under the switching push, measured.
struct Outcome {
    /// The largest `|l|`.
    max_err: f64,
    /// Heading oscillations (full periods of swings across ±5°).
    osc: f64,
    /// Whether it left the path for good.
    left: bool,
    /// Time in the singular region, s.
    singular_s: f64,
    /// Entries into the singular region.
    entries: u64,
    /// Distance driven.
    distance: f64,
    /// The run itself.
    result: RunResult,
}

/// The push: forward 10 with a sideways `+amp`, `−amp` alternating six
/// times every `half_s`, then released.
fn pattern(amp: f64, half_s: f64) -> Vec<(f64, f64, f64)> {
    let mut keys: Vec<(f64, f64, f64)> = (0..6)
        .map(|k| (k as f64 * half_s, 10.0, if k % 2 == 0 { amp } else { -amp }))
        .collect();
    keys.push((6.0 * half_s, 10.0, 0.0));
    keys
}

/// The preset, path and half-periods of a setting.
struct Setup {
    /// The linear preset (both laws use its gains).
    name: &'static str,
    /// Its `l_max` (eq. 3.24).
    l_max: f64,
    /// Its top speed.
    v: f64,
    /// The gentle S-shaped path.
    path: GuidePath,
    /// The push's half-periods, s.
    halves: [f64; 3],
    /// The half-period of the figures.
    chosen: f64,
    /// 'Left for good': finished further than this off the path.
    far: f64,
    /// The unit of distance.
    unit: &'static str,
}

impl Setup {
    /// The setting's preset, path and grid.
    fn of(setting: Setting) -> Result<Self, CompareError> {
        let name = linear_preset(setting);
        let pre = load_preset("fig3-28", name)?;
        let l_max = pre.epc.l_max_m();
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
        Ok(Self {
            name,
            l_max,
            v: pre.limits.v_max_mps,
            path: path.map_err(CompareError::path("fig3-28"))?,
            halves,
            chosen: halves[1],
            far: 1.5 * l_max,
            unit,
        })
    }

    /// One run of `law` (with or without the exit guard) under the
    /// switching push of amplitude `amp` and half-period `half_s`,
    /// measured.
    fn one(
        &self,
        law: Law,
        guard: bool,
        amp: f64,
        half_s: f64,
        audit: &mut Vec<RunAudit>,
    ) -> Result<Outcome, CompareError> {
        let duration = 6.0 * half_s + 40.0;
        let mut run = Run::new(
            &self.path,
            Pose2::new(0.0, 0.0, 0.0),
            self.name,
            10.0,
            0.0,
            duration,
        );
        run.keys = pattern(amp, half_s);
        run.law = Some(law);
        run.singular_guard = Some(guard);
        if law == Law::Brent {
            // Brent's planner integrates its desired point; the original has no reset.
            run.desired_point = Some(DesiredPoint::Integrated);
            run.reset_angle_deg = Some(None);
        }
        let label = format!(
            "{} ±{amp}, h = {half_s} s",
            match (law, guard) {
                (Law::Brent, _) => "old EPC",
                (_, true) => "new EPC",
                (_, false) => "new EPC, literal",
            }
        );
        let result = run.go(&label, audit)?;
        let planned = (duration / 0.01).round() as usize;
        Ok(Outcome {
            max_err: result.summary.max_abs_lateral_error_m,
            osc: heading_oscillations(&result.trace, 5f64.to_radians()),
            left: left_for_good(&result.trace, planned, self.far),
            singular_s: result.summary.singular_steps as f64 * 0.01,
            entries: result.summary.singular_entries,
            distance: result.summary.distance_m,
            result,
        })
    }
}

/// The chosen half-period's runs: new and old EPC at ±5, then at ±10.
type Chosen = (Outcome, Outcome, Option<(Outcome, Outcome)>);

/// What the grid of half-periods and amplitudes found.
struct Grid {
    /// The table's rows.
    rows: Vec<Vec<String>>,
    /// Whether the new EPC left the path for good anywhere.
    new_ever_left: bool,
    /// The least share of `v_max × duration` the new EPC drove.
    min_cover: f64,
    /// Whether the old EPC oscillates more at ±5, everywhere.
    osc_ok: bool,
    /// Whether at ±10 the old EPC leaves and the new one does not, everywhere.
    left_ok: bool,
    /// The oscillation claim's numbers.
    osc_ev: Vec<String>,
    /// The leaving claim's numbers.
    left_ev: Vec<String>,
    /// The literal law's singular-region entries, per case.
    lit_entries: Vec<String>,
    /// The runs of the chosen half-period.
    chosen: Option<Chosen>,
}

/// Runs new, literal and old EPC at one half-period `h` and amplitude
/// `amp`, records them in `grid` and returns the new and old runs.
fn measure_case(
    setup: &Setup,
    h: f64,
    amp: f64,
    grid: &mut Grid,
    audit: &mut Vec<RunAudit>,
) -> Result<(Outcome, Outcome), CompareError> {
    let new = setup.one(Law::Epc, true, amp, h, audit)?;
    let lit = setup.one(Law::Epc, false, amp, h, audit)?;
    let old = setup.one(Law::Brent, false, amp, h, audit)?;
    grid.new_ever_left |= new.left;
    let allowed_m = (6.0 * h + 40.0) * setup.v;
    grid.min_cover = grid.min_cover.min(new.distance / allowed_m);
    grid.lit_entries
        .push(format!("±{amp}, h = {h}: {}", lit.entries));
    if amp == 5.0 {
        grid.osc_ok &= old.osc > new.osc;
        grid.osc_ev.push(format!(
            "h = {h}: old {}, new {}",
            f(old.osc, 1),
            f(new.osc, 1)
        ));
    } else {
        grid.left_ok &= old.left && !new.left;
        grid.left_ev.push(format!(
            "h = {h}: old left = {}, max |l| {}; new left = {}, max |l| {}",
            old.left,
            f(old.max_err, 2),
            new.left,
            f(new.max_err, 2)
        ));
    }
    grid.rows.push(vec![
        f(h, 0),
        format!("±{amp}"),
        f(new.max_err, 2),
        f(new.osc, 1),
        yes(new.left),
        f(new.singular_s, 2),
        new.entries.to_string(),
        f(new.distance, 1),
        f(lit.singular_s, 2),
        lit.entries.to_string(),
        f(lit.distance, 1),
        f(old.max_err, 2),
        f(old.osc, 1),
        yes(old.left),
        f(old.distance, 1),
    ]);
    Ok((new, old))
}

/// Runs every half-period at ±5 and ±10, keeping the chosen one's runs.
fn run_grid(setup: &Setup, audit: &mut Vec<RunAudit>) -> Result<Grid, CompareError> {
    let mut grid = Grid {
        rows: Vec::new(),
        new_ever_left: false,
        min_cover: f64::INFINITY,
        osc_ok: true,
        left_ok: true,
        osc_ev: Vec::new(),
        left_ev: Vec::new(),
        lit_entries: Vec::new(),
        chosen: None,
    };
    for &h in &setup.halves {
        for amp in [5.0, 10.0] {
            let (new, old) = measure_case(setup, h, amp, &mut grid, audit)?;
            if h == setup.chosen {
                grid.chosen = match grid.chosen.take() {
                    None => Some((new, old, None)),
                    Some((n5, o5, _)) => Some((n5, o5, Some((new, old)))),
                };
            }
        }
    }
    Ok(grid)
}

/// The claims over the whole grid (and the exit guard's).
fn claims(setup: &Setup, grid: &Grid, audit: &[RunAudit]) -> Vec<Claim> {
    let halves = setup.halves;
    vec![
        Claim {
            text: "At ±5 the old EPC oscillates in heading more than the new one, at every half-period".into(),
            holds: grid.osc_ok,
            evidence: format!("heading oscillations (>5° swings): {}", grid.osc_ev.join("; ")),
        },
        Claim {
            text: "At ±10 the old EPC leaves the path for good, the new one does not, at every half-period".into(),
            holds: grid.left_ok,
            evidence: grid.left_ev.join("; "),
        },
        Claim {
            text: "The new EPC never leaves the path for good (whole grid)".into(),
            holds: !grid.new_ever_left,
            evidence: format!("over half-periods {halves:?} s and ±5, ±10"),
        },
        Claim {
            text: "The new EPC keeps driving: it covers at least 95 % of the distance the run allows (whole grid)".into(),
            holds: grid.min_cover >= 0.95,
            evidence: format!(
                "least distance covered {} % of v_max × duration; the literal law (guard off) enters the region {}",
                f(100.0 * grid.min_cover, 1),
                grid.lit_entries.join(", ")
            ),
        },
        guard_claim(audit),
    ]
}

/// The driven paths at ±5 (with the guide path clipped to where the chairs
/// drove, so the figure shows them) and the lateral error at ±10.
fn figures(
    setting: Setting,
    setup: &Setup,
    (n5, o5): (&Outcome, &Outcome),
    (n10, o10): (&Outcome, &Outcome),
) -> Vec<Figure> {
    let (chosen, unit) = (setup.chosen, setup.unit);
    let (new_xy, old_xy) = (xy(&n5.result.trace, 3000), xy(&o5.result.trace, 3000));
    let x_hi = new_xy
        .iter()
        .chain(&old_xy)
        .map(|p| p.0)
        .fold(f64::NEG_INFINITY, f64::max)
        + 2.0 * setup.l_max;
    let guide: Vec<(f64, f64)> = guide_xy(&setup.path, 2000)
        .into_iter()
        .filter(|p| p.0 <= x_hi)
        .collect();
    let file = |s: &str| format!("fig3-28-{}-{s}.png", setting.as_str());
    vec![
        map_figure(
            file("paths"),
            format!("Driven paths at ±5, h = {chosen} s ({})", setting.as_str()),
            unit,
            vec![
                ("guide path".into(), guide),
                ("new EPC".into(), new_xy),
                ("old EPC".into(), old_xy),
            ],
        ),
        lateral_error_figure(
            file("error"),
            format!(
                "Lateral error at ±10, h = {chosen} s ({})",
                setting.as_str()
            ),
            unit,
            vec![
                (
                    "new EPC".into(),
                    error_vs_distance(&n10.result.trace, 0.01, 3000),
                ),
                (
                    "old EPC".into(),
                    error_vs_distance(&o10.result.trace, 0.01, 3000),
                ),
            ],
        ),
    ]
}

/// Runs the comparison.
pub fn run(setting: Setting) -> Result<Comparison, CompareError> {
    let setup = Setup::of(setting)?;
    let (name, far, unit) = (setup.name, setup.far, setup.unit);
    let mut audit = Vec::new();
    let mut grid = run_grid(&setup, &mut audit)?;
    let Some((n5, o5, Some((n10, o10)))) = grid.chosen.take() else {
        return Err(CompareError::NotInGrid {
            comparison: "fig3-28",
            what: "half-period",
        });
    };
    let claims = claims(&setup, &grid, &audit);
    Ok(Comparison {
        name: "fig3-28".into(),
        setting,
        title: "Fig. 3.28: old (Brent's original) vs new EPC under a switching push".into(),
        reconstruction: format!(
            "The thesis gives neither gains, speed nor switching period. Both laws use the `{name}` gains (P, D, β, λ of eq. 3.23); the chair drives at full speed (1 {unit}/s) along a gentle S-shaped path; the sideways stick alternates +A, −A six times with a half-period h, then is released. The old EPC uses its own reference (F⊥ = βF_y M_r T, integrated desired point with l(0) ⟂ T, no reset, no singularity handling); the new one the preset's desired point, with the exit guard (the `new` columns) and without it (the literal law, `literal` columns). 'Leaves the path for good' means the run ended early (the chair turned round and stopped at a path end) or it finished more than 1.5 l_max = {} {unit} off the path.",
            f(far, 2)
        ),
        how: "Each claim is taken over every half-period of the grid, not one. Heading oscillations count swings of Δθ across ±5° (full periods); because that cannot see chatter on the singular region's edge (near ±80°), the table adds the time spent turning on the spot, the region's entries and the distance covered, and the fourth claim requires ≥ 95 % of v_max × duration driven. The guard claim counts entries per run against 1 + the push's sign reversals.".into(),
        claims,
        tables: vec![Table {
            caption: format!("Grid (h = half-period in s). new = EPC with the exit guard, literal = EPC without it, old = Brent's original: max |l| ({unit}), heading oscillations, left for good, time in the singular region (s), its entries, distance covered ({unit})"),
            header: ["h", "push", "new max |l|", "new osc.", "new left", "new singular s", "new entries", "new distance", "literal singular s", "literal entries", "literal distance", "old max |l|", "old osc.", "old left", "old distance"].map(String::from).to_vec(),
            rows: grid.rows,
        }],
        figures: figures(setting, &setup, (&n5, &o5), (&n10, &o10)),
        audit,
    })
}

/// `yes` or `no`.
fn yes(b: bool) -> String {
    if b { "yes" } else { "no" }.into()
}
