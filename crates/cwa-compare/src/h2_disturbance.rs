//! The disturbance demo of section 4.2: under an equivalent disturbance
//! `w` (seeded noise on `l''`, eq. 4.1), is the H2 pair the best gain for
//! its cost? A scan of gains round it, and a family of gains at the same
//! control effort.

use crate::metrics::error_vs_distance;
use crate::report::{Claim, CompareError, Comparison, Figure, Setting, Table};
use crate::runner::{f, guard_claim, pose_on, Run, RunAudit};
use cwa_control::preset;
use cwa_control::presets::CHAIR_LAMBDA0;
use cwa_path::builder::straight;
use cwa_path::GuidePath;
use cwa_sim::RunResult;

/// The weights of the H2 problem (eqs. 4.2–4.5) for perturbation ε:
/// `z = (√q₁ l, √q₂ l', √r u)` with `q₁ = 1 + ε²`, `q₂ = ε²`, `r = ε²`.
fn weights(epsilon: f64) -> (f64, f64, f64) {
    let e2 = epsilon * epsilon;
    (1.0 + e2, e2, e2)
}

/// The stationary moments of `l'' = −p l − d l' + w` with white `w` of
/// intensity `W` (per metre travelled), in closed form:
/// `E[l²] = W/(2pd)`, `E[l'²] = W/(2d)`, `E[u²] = W (p/(2d) + d/2)`.
fn closed_moments(p: f64, d: f64, w: f64) -> (f64, f64, f64) {
    (
        w / (2.0 * p * d),
        w / (2.0 * d),
        w * (p / (2.0 * d) + 0.5 * d),
    )
}

/// Moments measured on a run after `skip_s`: `(E[l²], E[l'²], E[u²])` with
/// `l' = sin Δθ` and `u` the commanded curvature (straight path).
fn moments(r: &RunResult, skip_s: f64) -> (f64, f64, f64) {
    let rows: Vec<_> = r.trace.rows.iter().filter(|x| x.t_s >= skip_s).collect();
    let n = rows.len().max(1) as f64;
    let m = |g: &dyn Fn(&cwa_sim::TraceRow) -> f64| rows.iter().map(|x| g(x)).sum::<f64>() / n;
    (
        m(&|x| x.lateral_error_m * x.lateral_error_m),
        m(&|x| x.delta_theta_rad.sin().powi(2)),
        m(&|x| x.curvature_per_m * x.curvature_per_m),
    )
}

struct Point {
    /// Factors on the preset's (P, D).
    a: f64,
    b: f64,
    /// Measured moments, mean over seeds.
    m: (f64, f64, f64),
    /// Closed-form moments for the loop the chair runs.
    c: (f64, f64, f64),
}

#[allow(clippy::too_many_arguments)]
fn measure(
    path: &GuidePath,
    name: &str,
    pd: (f64, f64),
    sigma: f64,
    seeds: &[u64],
    duration_s: f64,
    audit: &mut Vec<RunAudit>,
    keep: &mut Option<RunResult>,
) -> Result<(f64, f64, f64), CompareError> {
    let mut acc = (0.0, 0.0, 0.0);
    for &seed in seeds {
        let mut r = Run::new(
            path,
            pose_on(path, 0.0, 0.0, 0.0),
            name,
            10.0,
            0.0,
            duration_s,
        );
        r.gains = Some(pd);
        r.disturbance = Some((sigma, seed));
        r.stop_at_end = false;
        let res = r.go(
            &format!("P = {}, D = {}, seed {seed}", f(pd.0, 3), f(pd.1, 3)),
            audit,
        )?;
        let m = moments(&res, 5.0);
        let k = seeds.len() as f64;
        acc = (acc.0 + m.0 / k, acc.1 + m.1 / k, acc.2 + m.2 / k);
        if keep.is_none() {
            *keep = Some(res);
        }
    }
    Ok(acc)
}

/// Runs the comparison.
pub fn run(setting: Setting) -> Result<Comparison, CompareError> {
    let (name, epsilon, sigma, unit) = match setting {
        // The thesis's H2 gains for ε = 0.01 (P = 100, D = 14.2).
        Setting::Thesis => ("thesis-h2", 0.01, 1.0, "units"),
        // The chair's: ε from its turn limit (presets::chair_gains).
        Setting::Chair => ("chair", 4.0 / 3.0, 0.3, "m"),
    };
    let pre = preset(name).map_err(|e| CompareError::Run(e.to_string()))?;
    let (p0, d0) = (pre.epc.gains.p, pre.epc.gains.d);
    let v = pre.limits.v_max_mps;
    let (q1, q2, r) = weights(epsilon);
    let lam = CHAIR_LAMBDA0; // λ = 0.5 near the path with no push (eq. 3.23)
    let dt = 0.01;
    let w = sigma * sigma * v * dt; // intensity per metre of the per-step noise
    let duration = 200.0;
    let path = straight(duration * v + 20.0)
        .map_err(|e| CompareError::Run(format!("h2-disturbance path: {e}")))?;
    let seeds = [11u64, 12];
    let mut audit = Vec::new();
    let cost = |m: (f64, f64, f64)| q1 * m.0 + q2 * m.1 + r * m.2;
    let werr = |m: (f64, f64, f64)| q1 * m.0 + q2 * m.1;
    let mut keep_h2 = None;
    let mut keep_other = None;
    // 1. The grid round the preset's pair.
    let factors = [0.7, 1.0, 1.4];
    let mut grid = Vec::new();
    for &a in &factors {
        for &b in &factors {
            let keep = if a == 1.0 && b == 1.0 {
                &mut keep_h2
            } else if a == 0.7 && b == 1.4 {
                &mut keep_other
            } else {
                &mut None
            };
            let m = measure(
                &path,
                name,
                (a * p0, b * d0),
                sigma,
                &seeds,
                duration,
                &mut audit,
                keep,
            )?;
            let c = closed_moments((1.0 - lam) * a * p0, (1.0 - lam) * b * d0, w);
            grid.push(Point { a, b, m, c });
        }
    }
    let best = grid
        .iter()
        .min_by(|x, y| cost(x.m).total_cmp(&cost(y.m)))
        .ok_or_else(|| CompareError::Run("h2-disturbance: empty grid".into()))?;
    let h2 = grid
        .iter()
        .find(|x| x.a == 1.0 && x.b == 1.0)
        .ok_or_else(|| CompareError::Run("h2-disturbance: no centre".into()))?;
    // 2. Equal control effort: the family (p, d) of the loop the chair runs
    //    with the closed-form E[u²] of the H2 pair: p = d (2c − d).
    let (pe, de) = ((1.0 - lam) * p0, (1.0 - lam) * d0);
    let c_eff = 0.5 * (pe / de + de);
    let mut family = Vec::new();
    for b in [0.6, 0.8, 1.0, 1.15, 1.3] {
        let d_e = b * de;
        let p_e = d_e * (2.0 * c_eff - d_e);
        let pd = (p_e / (1.0 - lam), d_e / (1.0 - lam));
        let m = if b == 1.0 {
            h2.m
        } else {
            measure(
                &path, name, pd, sigma, &seeds, duration, &mut audit, &mut None,
            )?
        };
        family.push((pd, m, closed_moments(p_e, d_e, w)));
    }
    let fam_best = family
        .iter()
        .min_by(|x, y| werr(x.1).total_cmp(&werr(y.1)))
        .ok_or_else(|| CompareError::Run("h2-disturbance: empty family".into()))?;
    let fam_rms_best = family
        .iter()
        .min_by(|x, y| x.1 .0.total_cmp(&y.1 .0))
        .ok_or_else(|| CompareError::Run("h2-disturbance: empty family".into()))?;
    let efforts: Vec<f64> = family.iter().map(|x| x.1 .2 / h2.m.2).collect();
    let effort_spread = efforts.iter().fold(0.0f64, |a, e| a.max((e - 1.0).abs()));
    let sim_vs_closed = grid
        .iter()
        .map(|x| (cost(x.m) / cost(x.c) - 1.0).abs())
        .fold(0.0f64, f64::max);
    let is_h2 = |pd: (f64, f64)| (pd.0 - p0).abs() < 1e-9 && (pd.1 - d0).abs() < 1e-9;
    let claims = vec![
        Claim {
            text: "Over a grid of gains round the H2 pair, the simulated H2 cost is lowest at the H2 pair".into(),
            holds: best.a == 1.0 && best.b == 1.0,
            evidence: format!(
                "J = q₁E[l²] + q₂E[l'²] + rE[u²] (ε = {epsilon}); lowest at P × {}, D × {} (J = {:.4e}); at the H2 pair J = {:.4e}; simulated J within {} % of the closed form for the loop run (λ₀ = {lam}) over the grid{}",
                best.a, best.b, cost(best.m), cost(h2.m), f(100.0 * sim_vs_closed, 1),
                if setting == Setting::Thesis { "; the thesis designs P, D for l'' = u, but its law scales them by 1 − λ = 0.5 near the path, so the loop it runs is not the H2 one" } else { "" }
            ),
        },
        Claim {
            text: "At equal control effort, the H2 pair has the lowest weighted error q₁E[l²] + q₂E[l'²]".into(),
            holds: is_h2(fam_best.0),
            evidence: format!(
                "family of {} gains with the H2 pair's closed-form E[u²] (measured efforts within {} % of it): lowest weighted error at P = {}, D = {}; the lowest RMS l alone is at P = {}, D = {} (RMS {:.5} vs {:.5} {unit} at the H2 pair)",
                family.len(),
                f(100.0 * effort_spread, 1),
                f(fam_best.0 .0, 3), f(fam_best.0 .1, 3),
                f(fam_rms_best.0 .0, 3), f(fam_rms_best.0 .1, 3),
                fam_rms_best.1 .0.sqrt(),
                h2.m.0.sqrt(),
            ),
        },
        guard_claim(&audit),
    ];
    let grid_rows = grid
        .iter()
        .map(|x| {
            vec![
                f(x.a, 1),
                f(x.b, 1),
                f(x.a * p0, 3),
                f(x.b * d0, 3),
                format!("{:.5}", x.m.0.sqrt()),
                format!("{:.4e}", x.m.2),
                format!("{:.4e}", cost(x.m)),
                format!("{:.4e}", cost(x.c)),
            ]
        })
        .collect();
    let fam_rows = family
        .iter()
        .map(|(pd, m, c)| {
            vec![
                f(pd.0, 3),
                f(pd.1, 3),
                format!("{:.5}", m.0.sqrt()),
                format!("{:.4e}", m.2),
                format!("{:.4e}", c.2),
                format!("{:.4e}", werr(*m)),
            ]
        })
        .collect();
    let mut figure = Vec::new();
    if let Some(h) = &keep_h2 {
        figure.push(("H2 pair".to_string(), error_vs_distance(&h.trace, dt, 2000)));
    }
    if let Some(o) = &keep_other {
        figure.push((
            "P × 0.7, D × 1.4".to_string(),
            error_vs_distance(&o.trace, dt, 2000),
        ));
    }
    Ok(Comparison {
        name: "h2-disturbance".into(),
        setting,
        title: "Section 4.2: H2 gains under an equivalent disturbance".into(),
        reconstruction: format!(
            "The equivalent disturbance w of eq. 4.1 enters the simulated plant as extra curvature (the chair turns at ω + w|v|), w ~ N(0, σ²) with σ = {sigma} per {unit}, drawn each 10 ms step from a seeded ChaCha8 generator (seeds {seeds:?}, the same for every gain: common random numbers), i.e. white noise of intensity W = σ² v dt = {w:.1e} per {unit}. The chair drives a straight path at full speed with no push for {duration} s, starting on it; moments are taken after 5 s. H2 pair: `{name}` (P = {}, D = {}), designed for ε = {epsilon}; the cost weights are those of eqs. 4.2–4.5, q₁ = 1 + ε², q₂ = ε², r = ε².",
            f(p0, 3), f(d0, 3)
        ),
        how: "Both claims are found by search, not assumed. Grid: P and D each × 0.7, 1, 1.4 (9 pairs); the claim holds only if the simulated cost is lowest at the centre. Equal effort: a family of 5 pairs (D × 0.6 … 1.3) whose closed-form E[u²] equals the H2 pair's (p = d(2c − d) for the loop the chair runs, p, d scaled by 1 − λ₀); the claim holds only if the H2 pair has the lowest simulated weighted error in it. The closed-form moments E[l²] = W/(2pd), E[l'²] = W/(2d), E[u²] = W(p/(2d) + d/2) are printed beside the simulated ones as an independent check of the simulation.".into(),
        claims,
        tables: vec![
            Table {
                caption: format!("Grid round the H2 pair: RMS l ({unit}), E[u²], simulated and closed-form H2 cost"),
                header: ["P ×", "D ×", "P", "D", "RMS l", "E[u²]", "J simulated", "J closed form"].map(String::from).to_vec(),
                rows: grid_rows,
            },
            Table {
                caption: "Equal control effort: the family, its measured and closed-form effort, and the weighted error".into(),
                header: ["P", "D", "RMS l", "E[u²] measured", "E[u²] closed form", "q₁E[l²] + q₂E[l'²]"].map(String::from).to_vec(),
                rows: fam_rows,
            },
        ],
        figures: vec![Figure {
            file: format!("h2-disturbance-{}.png", setting.as_str()),
            title: format!("Lateral error under disturbance, σ = {sigma} ({})", setting.as_str()),
            x_label: format!("distance driven ({unit})"),
            y_label: format!("lateral error ({unit})"),
            series: figure,
            equal_aspect: false,
        }],
        audit,
    })
}
