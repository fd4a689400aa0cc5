//! Samson's controller against the new EPC on a curved path (sections 3.5.1
//! and 3.5.3), from the same off-path starts, one near the path's centre of
//! curvature.

use crate::comparison::{Claim, Comparison, Setting, Table};
use crate::error::CompareError;
use crate::figures::{lateral_error_figure, Series};
use crate::metrics::{distance_to_converge, error_vs_distance};
use crate::runner::{f, guard_claim, linear_preset, load_preset, pose_on, Run, RunAudit};
use cwa_control::samson::{samson_turn_rate, SamsonOutput};
use cwa_control::{EpcParams, Law};
use cwa_path::builder::PathBuilder;
use cwa_path::GuidePath;

/// Eq. 3.9 at `Δθ = 0` on an arc (`g_c = 0`), in closed form:
/// `ω/v = (c_c − P l/q)/q` with `q = 1 − c_c l`. Written out here, apart
/// from [`samson_turn_rate`], to check it.
fn closed_form_curvature(c_c: f64, l: f64, p: f64) -> f64 {
    let q = 1.0 - c_c * l;
    (c_c - p * l / q) / q
}

/// The distances `1 − c_c l` to the centre of curvature at which the
/// breakdown is shown.
const QS: [f64; 6] = [0.3, 0.1, 0.03, 0.01, 0.003, 0.001];

/// The tightest curvature any preset allows: the thesis presets'
/// `ω_max / v_max`, the tightest of both settings.
const KAPPA_MAX: f64 = 1.0 / 0.2;

/// One start, driven by both controllers.
#[derive(Clone, Copy)]
struct Start {
    /// The start's offset `l₀` (towards the arc's centre is positive).
    off: f64,
    /// Distance the EPC drove before reaching the path.
    epc: Option<f64>,
    /// Distance Samson's controller drove before reaching the path.
    samson: Option<f64>,
    /// Whether Samson's controller stopped at the centre of curvature.
    stopped: bool,
}

/// What the starts of the grid found.
struct Starts {
    /// The table's rows.
    rows: Vec<Vec<String>>,
    /// The figure's series: both controllers from each start.
    series: Vec<Series>,
    /// Each start's outcome.
    starts: Vec<Start>,
}

/// A distance to reach the path, or `never`.
fn reach_text(reach: Option<f64>) -> String {
    reach.map_or("never".into(), |v| f(v, 2))
}

/// Runs both controllers from every start, half a radius into the arc of
/// `radius` and heading along the path; 'reaches the path' is a lateral
/// error below `tol`, held for 2.
fn run_starts(
    path: &GuidePath,
    name: &str,
    radius: f64,
    tol: f64,
    audit: &mut Vec<RunAudit>,
) -> Result<Starts, CompareError> {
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
    let mut out = Starts {
        rows: Vec::new(),
        series: Vec::new(),
        starts: Vec::new(),
    };
    for &off in &offsets {
        let start = pose_on(path, s0, off, 0.0);
        let epc = Run::new(path, start, name, 10.0, 0.0, duration)
            .go(&format!("EPC from l₀ = {off}"), audit)?;
        let mut sam_run = Run::new(path, start, name, 10.0, 0.0, duration);
        sam_run.law = Some(Law::Samson);
        let sam = sam_run.go(&format!("Samson from l₀ = {off}"), audit)?;
        let de = distance_to_converge(&epc.trace, 0.01, tol, 2.0);
        let ds = distance_to_converge(&sam.trace, 0.01, tol, 2.0);
        let stopped = sam.summary.singular_steps > 0;
        out.rows.push(vec![
            f(off, 2),
            f(1.0 - off / radius, 2),
            reach_text(de),
            epc.summary.saturated_steps.to_string(),
            reach_text(ds),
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
        out.starts.push(Start {
            off,
            epc: de,
            samson: ds,
            stopped,
        });
        out.series.push((
            format!("EPC, l₀ = {}", f(off, 2)),
            error_vs_distance(&epc.trace, 0.01, 1500),
        ));
        out.series.push((
            format!("Samson, l₀ = {}", f(off, 2)),
            error_vs_distance(&sam.trace, 0.01, 1500),
        ));
    }
    Ok(out)
}

/// The breakdown itself, with the stop band off (band = 0): the curvature
/// eq. 3.9 demands at each of [`QS`] as the chair nears the centre of
/// curvature, heading along the path, beside the closed form:
/// `(1 − c_c l, eq. 3.9, closed form)`.
fn demand(c_c: f64, gains: &EpcParams) -> Vec<(f64, f64, f64)> {
    QS.iter()
        .map(|&q| {
            let l = (1.0 - q) / c_c;
            let got =
                match samson_turn_rate(1.0, l, 0.0, c_c, 0.0, gains.gains.p, gains.gains.d, 0.0) {
                    SamsonOutput::TurnRate(w) => w,
                    SamsonOutput::CentreOfCurvature => f64::NAN,
                };
            (q, got, closed_form_curvature(c_c, l, gains.gains.p))
        })
        .collect()
}

/// The claims: both reach the path from ordinary starts, Samson's law
/// breaks down near the centre (it agrees with the closed form, and
/// `|κ| ∝ q⁻²`), and the EPC reaches the path from the start near it.
fn claims(
    starts: &[Start],
    demand: &[(f64, f64, f64)],
    radius: f64,
    unit: &str,
    audit: &[RunAudit],
) -> Vec<Claim> {
    let ordinary = &starts[..3];
    let near = starts[4];
    let agrees = demand.iter().all(|&(_, g, c)| ((g - c) / c).abs() < 1e-9);
    // Growth: |κ| ∝ q⁻² (log–log slope −2) as q → 0.
    let (q0, k0) = (demand[1].0, demand[1].1.abs());
    let (q1, k1) = (demand[5].0, demand[5].1.abs());
    let slope = (k1.ln() - k0.ln()) / (q1.ln() - q0.ln());
    let kappa_max = KAPPA_MAX;
    vec![
        Claim {
            text: "Both controllers reach the path from ordinary off-path starts".into(),
            holds: ordinary.iter().all(|c| c.epc.is_some() && c.samson.is_some()),
            evidence: ordinary
                .iter()
                .map(|c| {
                    format!(
                        "l₀ = {}: EPC {}, Samson {}",
                        f(c.off, 2),
                        reach_text(c.epc),
                        reach_text(c.samson)
                    )
                })
                .collect::<Vec<_>>()
                .join("; "),
        },
        Claim {
            text: "Near the centre of curvature Samson's law breaks down: its demanded curvature grows without bound as |1 − c_c l| → 0".into(),
            holds: agrees && slope < -1.9 && k1 > 100.0 * kappa_max,
            evidence: format!(
                "eq. 3.9 with the stop band off, heading along the path: |κ| = {} at 1 − c_c l = {}; log–log slope {} (closed form −2); matches the closed form (c_c − P l/q)/q: {agrees}; the tightest chair limit is {kappa_max} /{unit}",
                demand.iter().map(|d| f(d.1.abs(), 1)).collect::<Vec<_>>().join(", "),
                QS.iter().map(|q| q.to_string()).collect::<Vec<_>>().join(", "),
                f(slope, 3)
            ),
        },
        Claim {
            text: "From the same start near the centre the EPC reaches the path".into(),
            holds: near.epc.is_some(),
            evidence: format!(
                "l₀ = {} (1 − c_c l = {}): EPC reaches the path after {} {unit}; Samson {}",
                f(near.off, 2),
                f(1.0 - near.off / radius, 2),
                reach_text(near.epc),
                if near.stopped { "stops (CWA's stop band |1 − c_c l| < 0.05)" } else { "keeps going" }
            ),
        },
        guard_claim(audit),
    ]
}

/// Runs the comparison.
pub fn run(setting: Setting) -> Result<Comparison, CompareError> {
    let name = linear_preset(setting);
    let gains = load_preset("samson", name)?.epc;
    let (radius, unit) = match setting {
        Setting::Thesis => (5.0, "units"),
        Setting::Chair => (3.0, "m"),
    };
    let path = PathBuilder::new()
        .straight(2.0)
        .left_turn(radius, 1.5 * std::f64::consts::PI)
        .straight(10.0)
        .build()
        .map_err(CompareError::path("samson"))?;
    let mut audit = Vec::new();
    let tol = 0.01;
    let Starts {
        rows,
        series,
        starts,
    } = run_starts(&path, name, radius, tol, &mut audit)?;
    let demand = demand(1.0 / radius, &gains);
    let claims = claims(&starts, &demand, radius, unit, &audit);
    let demand_rows = demand
        .iter()
        .map(|&(q, g, c)| vec![q.to_string(), f(g, 3), f(c, 3)])
        .collect();
    Ok(Comparison {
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
        }, Table {
            caption: format!("Samson's demanded curvature (1/{unit}) near the centre of curvature, eq. 3.9 with the stop band off, heading along the path"),
            header: ["1 − c_c l", "eq. 3.9", "closed form (c_c − P l/q)/q"].map(String::from).to_vec(),
            rows: demand_rows,
        }],
        figures: vec![lateral_error_figure(
            format!("samson-{}.png", setting.as_str()),
            format!("Lateral error from off-path starts on a curve ({})", setting.as_str()),
            unit,
            series,
        )],
        how: "'Reaches the path': lateral error below the tolerance, held for 2 (distance). The breakdown is shown on the law itself, with CWA's stop band switched off: eq. 3.9's demanded curvature at 1 − c_c l = 0.3 … 0.001, checked against its closed form at Δθ = 0 (to 1e-9), its log–log slope (< −1.9, closed form −2) and its size at 0.001 (above 100 × the tightest curvature any preset allows).".into(),
        audit,
    })
}
