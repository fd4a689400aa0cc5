//! Figs. 4.5 and 4.7: linear against nonlinear EPC under a steady full push.

use crate::comparison::{Claim, Comparison, Figure, Setting, Table};
use crate::error::CompareError;
use crate::metrics::{distance, distance_to_reach, error_at_distance, error_vs_distance};
use crate::runner::{f, guard_claim, linear_preset, load_preset, nonlinear_preset, Run, RunAudit};
use cwa_control::{preset, EpcParams, Pose2};
use cwa_path::builder::straight;
use cwa_path::GuidePath;
use cwa_sim::RunResult;

/// The nonlinear EPC's steady drift rate `dl/ds = sin Δθ` at distance `l`
/// under a full push, from the law alone (eqs. 4.11–4.12 with `+F⊥`, note
/// 2): in a steady drift `l_n'' = 0`, so the normal force `βF cos Δθ`
/// balances the restoring force `F_γ(l)` and the damping `D sin Δθ`:
/// `A cos x − B sin x = C` with `A = βF`, `B = D`, `C = F_γ(l)`, whose
/// root is `x = acos(C/√(A²+B²)) − atan2(B, A)`. `l = ∞` gives the
/// asymptote (`C = F_m`). `None` when `C ≥ √(A²+B²)` (no drift: bounded).
pub fn predicted_drift_rate(p: &EpcParams, f_y: f64, l: f64) -> Option<f64> {
    let a = p.elastic.beta * f_y;
    let b = p.gains.d;
    let c = if l.is_finite() {
        (p.nonlinear.f_m - p.nonlinear.threshold) * (1.0 - (-p.nonlinear.decay_per_m * l).exp())
            + p.nonlinear.threshold
    } else {
        p.nonlinear.f_m
    };
    let r = (a * a + b * b).sqrt();
    (c < r).then(|| ((c / r).acos() - b.atan2(a)).sin())
}

/// Measured drift over the window of distance driven `[from, to]`:
/// `(Δ|l| / Δs, the prediction averaged over the window's rows)`.
fn drift(r: &RunResult, p: &EpcParams, f_y: f64, from: f64, to: f64) -> Option<(f64, f64)> {
    let d = distance(&r.trace, 0.01);
    let idx: Vec<usize> = (0..d.len())
        .filter(|&i| d[i] >= from && d[i] <= to)
        .collect();
    let (&i0, &i1) = (idx.first()?, idx.last()?);
    if d[i1] - d[i0] < 0.5 * (to - from) {
        return None;
    }
    let rows = &r.trace.rows;
    let measured =
        (rows[i1].lateral_error_m.abs() - rows[i0].lateral_error_m.abs()) / (d[i1] - d[i0]);
    let mut sum = 0.0;
    for &i in &idx {
        sum += predicted_drift_rate(p, f_y, rows[i].lateral_error_m.abs())?;
    }
    Some((measured, sum / idx.len() as f64))
}

/// One run of `preset_name` under a full push ramped up over `ramp_s`
/// (a step at 0).
fn push(
    path: &GuidePath,
    preset_name: &str,
    ramp_s: f64,
    duration_s: f64,
    audit: &mut Vec<RunAudit>,
) -> Result<RunResult, CompareError> {
    let mut r = Run::new(
        path,
        Pose2::new(0.0, 0.0, 0.0),
        preset_name,
        10.0,
        10.0,
        duration_s,
    );
    if ramp_s > 0.0 {
        r.keys = vec![(0.0, 10.0, 0.0), (ramp_s, 10.0, 10.0)];
        r.linear = true;
    }
    r.go(&format!("{preset_name}, full push, ramp {ramp_s} s"), audit)
}

/// The presets, path and windows the comparison runs with.
struct Setup {
    /// The linear preset.
    lin: &'static str,
    /// The nonlinear preset.
    non: &'static str,
    /// The linear preset's `l_max` (eq. 3.24).
    l_max: f64,
    /// The nonlinear preset's parameters.
    np: EpcParams,
    /// The full push after the dead band.
    fy_eff: f64,
    /// The run's duration, s.
    duration: f64,
    /// Two windows of distance driven, late in the run, for the drift.
    windows: [(f64, f64); 2],
    /// The straight path.
    path: GuidePath,
    /// The unit of distance.
    unit: &'static str,
}

impl Setup {
    /// The setting's presets and a straight path long enough for the run.
    fn of(setting: Setting) -> Result<Self, CompareError> {
        let (lin, non) = (linear_preset(setting), nonlinear_preset(setting));
        let l_max = load_preset("fig4-7", lin)?.epc.l_max_m();
        let np = load_preset("fig4-7", non)?.epc;
        let fy_eff = cwa_control::dead_band(np.stick.fy_max, np.stick.deadband);
        let (len, duration, unit) = match setting {
            Setting::Thesis => (400.0, 140.0, "units"),
            Setting::Chair => (200.0, 140.0, "m"),
        };
        let path = straight(len).map_err(CompareError::path("fig4-7"))?;
        let windows = [
            (0.5 * duration, 0.7 * duration),
            (0.75 * duration, 0.95 * duration),
        ];
        Ok(Self {
            lin,
            non,
            l_max,
            np,
            fy_eff,
            duration,
            windows,
            path,
            unit,
        })
    }
}

/// Both laws under one ramp of the push, measured.
struct RampOutcome {
    /// The linear EPC's run.
    a: RunResult,
    /// The nonlinear EPC's run.
    b: RunResult,
    /// The nonlinear EPC's `l` after 100 of distance.
    lb: f64,
    /// Distance the linear EPC drove to reach 0.4 `l_max`.
    ra: Option<f64>,
    /// Distance the nonlinear EPC drove to reach 0.4 `l_max`.
    rb: Option<f64>,
    /// The measured (predicted) drift rates of both windows, as text.
    dtext: String,
    /// Whether both windows drift at the predicted rate (within 3 %).
    drift_ok: bool,
    /// Whether the linear EPC stays within 1.01 `l_max`.
    linear_ok: bool,
    /// The table row.
    row: Vec<String>,
}

/// Runs both laws under a push ramped up over `ramp` s and measures them.
fn measure_ramp(
    setup: &Setup,
    ramp: f64,
    audit: &mut Vec<RunAudit>,
) -> Result<RampOutcome, CompareError> {
    let Setup {
        lin,
        non,
        l_max,
        fy_eff,
        duration,
        ..
    } = *setup;
    let a = push(&setup.path, lin, ramp, duration, audit)?;
    let b = push(&setup.path, non, ramp, duration, audit)?;
    let (la, lb) = (
        error_at_distance(&a.trace, 0.01, 100.0),
        error_at_distance(&b.trace, 0.01, 100.0),
    );
    let (ra, rb) = (
        distance_to_reach(&a.trace, 0.01, 0.4 * l_max),
        distance_to_reach(&b.trace, 0.01, 0.4 * l_max),
    );
    let linear_ok = a.summary.max_abs_lateral_error_m <= 1.01 * l_max;
    let dr: Vec<Option<(f64, f64)>> = setup
        .windows
        .iter()
        .map(|&(x, y)| drift(&b, &setup.np, fy_eff, x, y))
        .collect();
    let drift_ok = dr
        .iter()
        .all(|w| matches!(w, Some((m, p)) if *m > 0.0 && ((m - p) / p).abs() < 0.03));
    let dtext = dr
        .iter()
        .map(|w| w.map_or("—".into(), |(m, p)| format!("{} ({})", f(m, 4), f(p, 4))))
        .collect::<Vec<_>>()
        .join(", ");
    let row = vec![
        f(ramp, 0),
        f(a.summary.max_abs_lateral_error_m, 3),
        f(la, 3),
        ra.map_or("never".into(), |v| f(v, 2)),
        a.summary.singular_steps.to_string(),
        f(lb, 3),
        rb.map_or("never".into(), |v| f(v, 2)),
        b.summary.singular_steps.to_string(),
        dtext.clone(),
    ];
    Ok(RampOutcome {
        a,
        b,
        lb,
        ra,
        rb,
        dtext,
        drift_ok,
        linear_ok,
        row,
    })
}

/// "; holds over the grid" or that it does not hold everywhere.
fn over_grid(ok: bool) -> String {
    if ok {
        "; holds over the grid".to_string()
    } else {
        "; does not hold everywhere in the grid (see table)".to_string()
    }
}

/// The claims at the chosen ramp `c`, with whether the two laws' claims
/// hold over the whole grid.
fn claims(
    setup: &Setup,
    c: &RampOutcome,
    chosen: f64,
    everywhere: (bool, bool),
    audit: &[RunAudit],
) -> Vec<Claim> {
    let Setup {
        l_max,
        fy_eff,
        windows,
        unit,
        ..
    } = *setup;
    let np = &setup.np;
    let asymptote = predicted_drift_rate(np, fy_eff, f64::INFINITY);
    let (ra, rb) = (c.ra, c.rb);
    vec![
        Claim {
            text: "The linear EPC's deviation levels off at or below l_max (≤ 1.01 l_max)".into(),
            holds: c.a.summary.max_abs_lateral_error_m <= 1.01 * l_max,
            evidence: format!(
                "max |l| = {} {unit}, l_max = {} (ramp {chosen} s){}",
                f(c.a.summary.max_abs_lateral_error_m, 3),
                f(l_max, 2),
                over_grid(everywhere.0)
            ),
        },
        Claim {
            text: "The nonlinear EPC keeps moving away: a sustained positive drift rate dl/ds that matches the law's prediction".into(),
            holds: c.drift_ok && asymptote.is_some_and(|r| r > 0.0),
            evidence: format!(
                "measured (predicted) drift rate over distance windows {windows:?} {unit}: {}; asymptotic prediction {} per {unit} (from βF cos Δθ − D sin Δθ = F_m with βF = {}, D = {}, F_m = {}); |l(100)| = {} {unit}{}",
                c.dtext,
                asymptote.map_or("none (bounded)".into(), |r| f(r, 4)),
                f(np.elastic.beta * fy_eff, 3),
                f(np.gains.d, 3),
                f(np.nonlinear.f_m, 3),
                f(c.lb.abs(), 2),
                over_grid(everywhere.1)
            ),
        },
        Claim {
            text: "The linear EPC responds faster (reaches 0.4 l_max in a shorter distance)".into(),
            holds: matches!((ra, rb), (Some(x), Some(y)) if x < y),
            evidence: format!(
                "distance to 0.4 l_max: linear {}, nonlinear {} {unit}",
                ra.map_or("never".into(), |v| f(v, 2)),
                rb.map_or("never".into(), |v| f(v, 2))
            ),
        },
        guard_claim(audit),
    ]
}

/// How the push and presets were reconstructed.
fn reconstruction(setup: &Setup, chosen: f64, ramps: &[f64]) -> String {
    let Setup {
        lin,
        non,
        l_max,
        unit,
        ..
    } = *setup;
    format!(
        "A straight path; the chair drives at full speed and the sideways stick goes to full scale (10) over a ramp of {chosen} s and stays there (a hand pushing to full; the thesis says only that the input 'keeps at 10N'). Linear: `{lin}` (β = {}, P = {}, l_max = {} {unit}); nonlinear: `{non}` (F_m = {}, T = {}, normal force up to {} with β = {}). Grid: ramps {ramps:?} s (0 = a step).",
        preset(lin).map_or(0.0, |p| p.epc.elastic.beta),
        preset(lin).map_or(0.0, |p| p.epc.gains.p),
        f(l_max, 2),
        preset(non).map_or(0.0, |p| p.epc.nonlinear.f_m),
        preset(non).map_or(0.0, |p| p.epc.nonlinear.threshold),
        preset(non).map_or(0.0, |p| p.epc.elastic.beta * p.epc.stick.fy_max),
        preset(non).map_or(0.0, |p| p.epc.elastic.beta),
    )
}

/// Runs the comparison.
pub fn run(setting: Setting) -> Result<Comparison, CompareError> {
    let setup = Setup::of(setting)?;
    let unit = setup.unit;
    let mut audit = Vec::new();
    let ramps = [0.0, 10.0, 40.0];
    let chosen = 10.0;
    let mut rows = Vec::new();
    let mut chosen_run = None;
    let mut everywhere = (true, true);
    for &ramp in &ramps {
        let mut o = measure_ramp(&setup, ramp, &mut audit)?;
        everywhere.0 &= o.linear_ok;
        everywhere.1 &= o.drift_ok;
        rows.push(std::mem::take(&mut o.row));
        if ramp == chosen {
            chosen_run = Some(o);
        }
    }
    let Some(c) = chosen_run else {
        return Err(CompareError::NotInGrid {
            comparison: "fig4-7",
            what: "ramp",
        });
    };
    let claims = claims(&setup, &c, chosen, everywhere, &audit);
    Ok(Comparison {
        name: "fig4-7".into(),
        setting,
        title: "Figs. 4.5 and 4.7: linear vs nonlinear EPC under a steady full push".into(),
        reconstruction: reconstruction(&setup, chosen, &ramps),
        claims,
        tables: vec![Table {
            caption: format!("Grid (distances in {unit}): linear max |l|, |l| after 100, distance to 0.4 l_max, singular steps; nonlinear |l| after 100, distance to 0.4 l_max, singular steps, measured drift rate d|l|/ds with the law's prediction"),
            header: ["ramp (s)", "lin. max |l|", "lin. l(100)", "lin. to 0.4 l_max", "lin. singular", "nonlin. l(100)", "nonlin. to 0.4 l_max", "nonlin. singular", "nonlin. drift rate (predicted), two windows"].map(String::from).to_vec(),
            rows,
        }],
        figures: vec![Figure {
            file: format!("fig4-7-{}.png", setting.as_str()),
            title: format!("Deviation under a full push, ramp {chosen} s ({})", setting.as_str()),
            x_label: format!("distance driven ({unit})"),
            y_label: format!("lateral deviation ({unit})"),
            series: vec![("linear EPC".into(), error_vs_distance(&c.a.trace, 0.01, 3000)), ("nonlinear EPC".into(), error_vs_distance(&c.b.trace, 0.01, 3000))],
            equal_aspect: false,
        }],
        how: "Linear: the largest |l| of the run against 1.01 l_max (eq. 3.24). Nonlinear: unboundedness is a sustained drift, so the drift rate Δ|l|/Δs is measured over two late windows of distance driven and compared (within 3 %) with the rate the law itself predicts at the row's |l| (steady drift: βF cos Δθ − D sin Δθ = F_γ(|l|), solved in closed form), and the predicted asymptote (F_γ → F_m) must be positive. 'Responds faster': distance driven to 0.4 l_max.".into(),
        audit,
    })
}
