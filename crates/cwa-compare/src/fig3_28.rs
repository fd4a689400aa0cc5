//! Fig. 3.28: Brent's original ("old") EPC against the new EPC under a
//! sideways push switching sign while the chair drives along the path.

use crate::metrics::{error_vs_distance, heading_oscillations, left_for_good, xy};
use crate::report::{Claim, CompareError, Comparison, Figure, Setting, Table};
use crate::runner::{f, guard_claim, linear_preset, Run, RunAudit};
use cwa_control::{preset, DesiredPoint, Law, Pose2};
use cwa_path::GuidePath;
use cwa_sim::RunResult;

struct Outcome {
    max_err: f64,
    osc: f64,
    left: bool,
    singular_s: f64,
    entries: u64,
    distance: f64,
    result: RunResult,
}

fn pattern(amp: f64, half_s: f64) -> Vec<(f64, f64, f64)> {
    let mut keys: Vec<(f64, f64, f64)> = (0..6)
        .map(|k| (k as f64 * half_s, 10.0, if k % 2 == 0 { amp } else { -amp }))
        .collect();
    keys.push((6.0 * half_s, 10.0, 0.0));
    keys
}

#[allow(clippy::too_many_arguments)]
fn one(
    path: &GuidePath,
    preset_name: &str,
    law: Law,
    guard: bool,
    amp: f64,
    half_s: f64,
    far: f64,
    audit: &mut Vec<RunAudit>,
) -> Result<Outcome, CompareError> {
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
        left: left_for_good(&result.trace, planned, far),
        singular_s: result.summary.singular_steps as f64 * 0.01,
        entries: result.summary.singular_entries,
        distance: result.summary.distance_m,
        result,
    })
}

/// Runs the comparison.
pub fn run(setting: Setting) -> Result<Comparison, CompareError> {
    let name = linear_preset(setting);
    let pre = preset(name).map_err(|e| CompareError::Run(e.to_string()))?;
    let l_max = pre.epc.l_max_m();
    let v = pre.limits.v_max_mps;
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
    let path = path.map_err(|e| CompareError::Run(format!("fig3-28 path: {e}")))?;
    let chosen = halves[1];
    let far = 1.5 * l_max;
    let mut audit = Vec::new();
    let mut rows = Vec::new();
    let mut new_ever_left = false;
    let mut min_cover: f64 = f64::INFINITY;
    let mut osc_ok = true;
    let mut left_ok = true;
    let mut osc_ev = Vec::new();
    let mut left_ev = Vec::new();
    let mut lit_entries = Vec::new();
    let mut figs = None;
    for &h in &halves {
        for amp in [5.0, 10.0] {
            let new = one(&path, name, Law::Epc, true, amp, h, far, &mut audit)?;
            let lit = one(&path, name, Law::Epc, false, amp, h, far, &mut audit)?;
            let old = one(&path, name, Law::Brent, false, amp, h, far, &mut audit)?;
            new_ever_left |= new.left;
            let allowed_m = (6.0 * h + 40.0) * v;
            min_cover = min_cover.min(new.distance / allowed_m);
            lit_entries.push(format!("±{amp}, h = {h}: {}", lit.entries));
            if amp == 5.0 {
                osc_ok &= old.osc > new.osc;
                osc_ev.push(format!(
                    "h = {h}: old {}, new {}",
                    f(old.osc, 1),
                    f(new.osc, 1)
                ));
            } else {
                left_ok &= old.left && !new.left;
                left_ev.push(format!(
                    "h = {h}: old left = {}, max |l| {}; new left = {}, max |l| {}",
                    old.left,
                    f(old.max_err, 2),
                    new.left,
                    f(new.max_err, 2)
                ));
            }
            rows.push(vec![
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
            if h == chosen {
                match figs.take() {
                    None => figs = Some((new, old, None)),
                    Some((n5, o5, _)) => figs = Some((n5, o5, Some((new, old)))),
                }
            }
        }
    }
    let Some((n5, o5, Some((n10, o10)))) = figs else {
        return Err(CompareError::Run(
            "fig3-28: the chosen half-period is not in the grid".into(),
        ));
    };
    let claims = vec![
        Claim {
            text: "At ±5 the old EPC oscillates in heading more than the new one, at every half-period".into(),
            holds: osc_ok,
            evidence: format!("heading oscillations (>5° swings): {}", osc_ev.join("; ")),
        },
        Claim {
            text: "At ±10 the old EPC leaves the path for good, the new one does not, at every half-period".into(),
            holds: left_ok,
            evidence: left_ev.join("; "),
        },
        Claim {
            text: "The new EPC never leaves the path for good (whole grid)".into(),
            holds: !new_ever_left,
            evidence: format!("over half-periods {halves:?} s and ±5, ±10"),
        },
        Claim {
            text: "The new EPC keeps driving: it covers at least 95 % of the distance the run allows (whole grid)".into(),
            holds: min_cover >= 0.95,
            evidence: format!(
                "least distance covered {} % of v_max × duration; the literal law (guard off) enters the region {}",
                f(100.0 * min_cover, 1),
                lit_entries.join(", ")
            ),
        },
        guard_claim(&audit),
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
        audit,
    })
}

fn yes(b: bool) -> String {
    if b { "yes" } else { "no" }.into()
}
