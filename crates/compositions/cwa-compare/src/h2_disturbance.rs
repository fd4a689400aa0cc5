//! The disturbance demo of section 4.2: under an equivalent disturbance
//! `w` (seeded noise on `l''`, eq. 4.1), is the H2 pair the best gain for
//! its cost? A scan of gains round it, and a family of gains at the same
//! control effort.

use crate::comparison::{Claim, Comparison, Figure, Setting, Table};
use crate::error::CompareError;
use crate::figures::lateral_error_figure;
use crate::metrics::error_vs_distance;
use crate::runner::{f, guard_claim, load_preset, pose_on, Run, RunAudit};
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

/// One pair of the grid round the H2 pair.
struct Point {
    /// Factor on the preset's P.
    a: f64,
    /// Factor on the preset's D.
    b: f64,
    /// Measured moments, mean over seeds.
    m: Moments,
    /// Closed-form moments for the loop the chair runs.
    c: Moments,
}

/// One pair of the equal-effort family.
struct Member {
    /// The gains `(P, D)`.
    pd: (f64, f64),
    /// Measured moments, mean over seeds.
    m: Moments,
    /// Closed-form moments for the loop the chair runs.
    c: Moments,
}

/// `(E[l²], E[l'²], E[u²])`.
type Moments = (f64, f64, f64);

/// The H2 problem, the disturbance and the path of a setting.
struct Setup {
    /// The preset with the H2 pair.
    name: &'static str,
    /// The perturbation ε the pair is designed for.
    epsilon: f64,
    /// The disturbance's σ per unit of distance.
    sigma: f64,
    /// The unit of distance.
    unit: &'static str,
    /// The preset's (H2) P.
    p0: f64,
    /// The preset's (H2) D.
    d0: f64,
    /// The cost weights `(q₁, q₂, r)` of eqs. 4.2–4.5.
    weights: (f64, f64, f64),
    /// λ near the path with no push (eq. 3.23).
    lam: f64,
    /// The time step, s.
    dt: f64,
    /// The disturbance's intensity per unit of distance, `σ² v dt`.
    w: f64,
    /// The run's duration, s.
    duration: f64,
    /// The straight path.
    path: GuidePath,
    /// The seeds, the same for every pair (common random numbers).
    seeds: [u64; 2],
}

impl Setup {
    /// The setting's H2 pair and disturbance.
    fn of(setting: Setting) -> Result<Self, CompareError> {
        let (name, epsilon, sigma, unit) = match setting {
            // The thesis's H2 gains for ε = 0.01 (P = 100, D = 14.2).
            Setting::Thesis => ("thesis-h2", 0.01, 1.0, "units"),
            // The chair's: ε from its turn limit (presets::chair_gains).
            Setting::Chair => ("chair", 4.0 / 3.0, 0.3, "m"),
        };
        let pre = load_preset("h2-disturbance", name)?;
        let v = pre.limits.v_max_mps;
        let dt = 0.01;
        let duration = 200.0;
        let path = straight(duration * v + 20.0).map_err(CompareError::path("h2-disturbance"))?;
        Ok(Self {
            name,
            epsilon,
            sigma,
            unit,
            p0: pre.epc.gains.p,
            d0: pre.epc.gains.d,
            weights: weights(epsilon),
            lam: CHAIR_LAMBDA0, // λ = 0.5 near the path with no push (eq. 3.23)
            dt,
            w: sigma * sigma * v * dt, // intensity per metre of the per-step noise
            duration,
            path,
            seeds: [11u64, 12],
        })
    }

    /// The H2 cost `J = q₁E[l²] + q₂E[l'²] + rE[u²]`.
    fn cost(&self, m: Moments) -> f64 {
        let (q1, q2, r) = self.weights;
        q1 * m.0 + q2 * m.1 + r * m.2
    }

    /// The weighted error `q₁E[l²] + q₂E[l'²]`.
    fn werr(&self, m: Moments) -> f64 {
        let (q1, q2, _) = self.weights;
        q1 * m.0 + q2 * m.1
    }

    /// Whether `pd` is the preset's (H2) pair.
    fn is_h2(&self, pd: (f64, f64)) -> bool {
        (pd.0 - self.p0).abs() < 1e-9 && (pd.1 - self.d0).abs() < 1e-9
    }

    /// The moments of gains `pd` under the disturbance, the mean over the
    /// seeds; the first run is kept in `keep` if it is empty.
    fn measure(
        &self,
        pd: (f64, f64),
        audit: &mut Vec<RunAudit>,
        keep: &mut Option<RunResult>,
    ) -> Result<Moments, CompareError> {
        let (path, seeds) = (&self.path, &self.seeds);
        let mut acc = (0.0, 0.0, 0.0);
        for &seed in seeds {
            let mut r = Run::new(
                path,
                pose_on(path, 0.0, 0.0, 0.0),
                self.name,
                10.0,
                0.0,
                self.duration,
            );
            r.gains = Some(pd);
            r.disturbance = Some((self.sigma, seed));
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
}

/// The runs kept for the figure: the H2 pair and `P × 0.7, D × 1.4`.
type Kept = (Option<RunResult>, Option<RunResult>);

/// The grid round the preset's pair: P and D each × 0.7, 1, 1.4, measured
/// and in closed form for the loop the chair runs (gains × (1 − λ₀)).
fn scan_grid(setup: &Setup, audit: &mut Vec<RunAudit>) -> Result<(Vec<Point>, Kept), CompareError> {
    let Setup { p0, d0, lam, w, .. } = *setup;
    let mut keep_h2 = None;
    let mut keep_other = None;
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
            let m = setup.measure((a * p0, b * d0), audit, keep)?;
            let c = closed_moments((1.0 - lam) * a * p0, (1.0 - lam) * b * d0, w);
            grid.push(Point { a, b, m, c });
        }
    }
    Ok((grid, (keep_h2, keep_other)))
}

/// Equal control effort: the family `(p, d)` of the loop the chair runs
/// with the closed-form `E[u²]` of the H2 pair, `p = d (2c − d)` with
/// `c = (p_e/d_e + d_e)/2`; the H2 pair itself (measured as `h2`) is not
/// run again.
fn equal_effort_family(
    setup: &Setup,
    h2: Moments,
    audit: &mut Vec<RunAudit>,
) -> Result<Vec<Member>, CompareError> {
    let Setup { p0, d0, lam, w, .. } = *setup;
    let (pe, de) = ((1.0 - lam) * p0, (1.0 - lam) * d0);
    let c_eff = 0.5 * (pe / de + de);
    let mut family = Vec::new();
    for b in [0.6, 0.8, 1.0, 1.15, 1.3] {
        let d_e = b * de;
        let p_e = d_e * (2.0 * c_eff - d_e);
        let pd = (p_e / (1.0 - lam), d_e / (1.0 - lam));
        let m = if b == 1.0 {
            h2
        } else {
            setup.measure(pd, audit, &mut None)?
        };
        family.push(Member {
            pd,
            m,
            c: closed_moments(p_e, d_e, w),
        });
    }
    Ok(family)
}

/// The member of `family` lowest by `key`.
fn lowest(family: &[Member], key: impl Fn(&Member) -> f64) -> Result<&Member, CompareError> {
    family
        .iter()
        .min_by(|x, y| key(x).total_cmp(&key(y)))
        .ok_or(CompareError::EmptyGrid {
            comparison: "h2-disturbance",
            what: "family",
        })
}

/// The claims: the H2 pair is lowest in the grid by the H2 cost, and lowest
/// in the equal-effort family by the weighted error (and the exit guard's).
fn claims(
    setting: Setting,
    setup: &Setup,
    grid: &[Point],
    (best, h2): (&Point, &Point),
    family: &[Member],
    audit: &[RunAudit],
) -> Result<Vec<Claim>, CompareError> {
    let Setup {
        epsilon, lam, unit, ..
    } = *setup;
    let fam_best = lowest(family, |x| setup.werr(x.m))?;
    let fam_rms_best = lowest(family, |x| x.m.0)?;
    let efforts: Vec<f64> = family.iter().map(|x| x.m.2 / h2.m.2).collect();
    let effort_spread = efforts.iter().fold(0.0f64, |a, e| a.max((e - 1.0).abs()));
    let sim_vs_closed = grid
        .iter()
        .map(|x| (setup.cost(x.m) / setup.cost(x.c) - 1.0).abs())
        .fold(0.0f64, f64::max);
    Ok(vec![
        Claim {
            text: "Over a grid of gains round the H2 pair, the simulated H2 cost is lowest at the H2 pair".into(),
            holds: best.a == 1.0 && best.b == 1.0,
            evidence: format!(
                "J = q₁E[l²] + q₂E[l'²] + rE[u²] (ε = {epsilon}); lowest at P × {}, D × {} (J = {:.4e}); at the H2 pair J = {:.4e}; simulated J within {} % of the closed form for the loop run (λ₀ = {lam}) over the grid{}",
                best.a, best.b, setup.cost(best.m), setup.cost(h2.m), f(100.0 * sim_vs_closed, 1),
                if setting == Setting::Thesis { "; the thesis designs P, D for l'' = u, but its law scales them by 1 − λ = 0.5 near the path, so the loop it runs is not the H2 one" } else { "" }
            ),
        },
        Claim {
            text: "At equal control effort, the H2 pair has the lowest weighted error q₁E[l²] + q₂E[l'²]".into(),
            holds: setup.is_h2(fam_best.pd),
            evidence: format!(
                "family of {} gains with the H2 pair's closed-form E[u²] (measured efforts within {} % of it): lowest weighted error at P = {}, D = {}; the lowest RMS l alone is at P = {}, D = {} (RMS {:.5} vs {:.5} {unit} at the H2 pair)",
                family.len(),
                f(100.0 * effort_spread, 1),
                f(fam_best.pd.0, 3), f(fam_best.pd.1, 3),
                f(fam_rms_best.pd.0, 3), f(fam_rms_best.pd.1, 3),
                fam_rms_best.m.0.sqrt(),
                h2.m.0.sqrt(),
            ),
        },
        guard_claim(audit),
    ])
}

/// The grid's and the family's tables.
fn tables(setup: &Setup, grid: &[Point], family: &[Member]) -> Vec<Table> {
    let Setup { p0, d0, unit, .. } = *setup;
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
                format!("{:.4e}", setup.cost(x.m)),
                format!("{:.4e}", setup.cost(x.c)),
            ]
        })
        .collect();
    let fam_rows = family
        .iter()
        .map(|Member { pd, m, c }| {
            vec![
                f(pd.0, 3),
                f(pd.1, 3),
                format!("{:.5}", m.0.sqrt()),
                format!("{:.4e}", m.2),
                format!("{:.4e}", c.2),
                format!("{:.4e}", setup.werr(*m)),
            ]
        })
        .collect();
    vec![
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
    ]
}

/// The lateral error of the kept runs under the disturbance.
fn figure(setting: Setting, setup: &Setup, (keep_h2, keep_other): &Kept) -> Figure {
    let Setup {
        sigma, unit, dt, ..
    } = *setup;
    let mut series = Vec::new();
    if let Some(h) = keep_h2 {
        series.push(("H2 pair".to_string(), error_vs_distance(&h.trace, dt, 2000)));
    }
    if let Some(o) = keep_other {
        series.push((
            "P × 0.7, D × 1.4".to_string(),
            error_vs_distance(&o.trace, dt, 2000),
        ));
    }
    lateral_error_figure(
        format!("h2-disturbance-{}.png", setting.as_str()),
        format!(
            "Lateral error under disturbance, σ = {sigma} ({})",
            setting.as_str()
        ),
        unit,
        series,
    )
}

/// How the disturbance and the H2 problem were set up.
fn reconstruction(setup: &Setup) -> String {
    let Setup {
        name,
        epsilon,
        sigma,
        unit,
        w,
        duration,
        seeds,
        ..
    } = *setup;
    format!(
        "The equivalent disturbance w of eq. 4.1 enters the simulated plant as extra curvature (the chair turns at ω + w|v|), w ~ N(0, σ²) with σ = {sigma} per {unit}, drawn each 10 ms step from a seeded ChaCha8 generator (seeds {seeds:?}, the same for every gain: common random numbers), i.e. white noise of intensity W = σ² v dt = {w:.1e} per {unit}. The chair drives a straight path at full speed with no push for {duration} s, starting on it; moments are taken after 5 s. H2 pair: `{name}` (P = {}, D = {}), designed for ε = {epsilon}; the cost weights are those of eqs. 4.2–4.5, q₁ = 1 + ε², q₂ = ε², r = ε².",
        f(setup.p0, 3), f(setup.d0, 3)
    )
}

/// Runs the comparison.
pub fn run(setting: Setting) -> Result<Comparison, CompareError> {
    let setup = Setup::of(setting)?;
    let mut audit = Vec::new();
    // 1. The grid round the preset's pair.
    let (grid, kept) = scan_grid(&setup, &mut audit)?;
    let best = grid
        .iter()
        .min_by(|x, y| setup.cost(x.m).total_cmp(&setup.cost(y.m)))
        .ok_or(CompareError::EmptyGrid {
            comparison: "h2-disturbance",
            what: "grid",
        })?;
    let h2 = grid
        .iter()
        .find(|x| x.a == 1.0 && x.b == 1.0)
        .ok_or(CompareError::NotInGrid {
            comparison: "h2-disturbance",
            what: "H2 pair (the grid's centre)",
        })?;
    // 2. Equal control effort.
    let family = equal_effort_family(&setup, h2.m, &mut audit)?;
    let claims = claims(setting, &setup, &grid, (best, h2), &family, &audit)?;
    Ok(Comparison {
        name: "h2-disturbance".into(),
        setting,
        title: "Section 4.2: H2 gains under an equivalent disturbance".into(),
        reconstruction: reconstruction(&setup),
        how: "Both claims are found by search, not assumed. Grid: P and D each × 0.7, 1, 1.4 (9 pairs); the claim holds only if the simulated cost is lowest at the centre. Equal effort: a family of 5 pairs (D × 0.6 … 1.3) whose closed-form E[u²] equals the H2 pair's (p = d(2c − d) for the loop the chair runs, p, d scaled by 1 − λ₀); the claim holds only if the H2 pair has the lowest simulated weighted error in it. The closed-form moments E[l²] = W/(2pd), E[l'²] = W/(2d), E[u²] = W(p/(2d) + d/2) are printed beside the simulated ones as an independent check of the simulation.".into(),
        claims,
        tables: tables(&setup, &grid, &family),
        figures: vec![figure(setting, &setup, &kept)],
        audit,
    })
}
