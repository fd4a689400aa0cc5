//! Eq. 3.26 on arcs: the steady offset under a constant sideways push,
//! `l_ss = β|F_y|/P`, for each pairing of desired point and bias (thesis note 9).

use crate::comparison::{Claim, Comparison, Setting, Table};
use crate::error::CompareError;
use crate::runner::{f, guard_claim, linear_preset, load_preset, pose_on, Run, RunAudit};
use cwa_control::{dead_band, BiasForm, DesiredPoint, EpcParams};
use cwa_path::builder::left_turn;
use cwa_path::GuidePath;

/// The steady offset on an arc of curvature `kappa` (towards its centre for
/// `f > 0`) when the *projected* desired point is paired with the *printed*
/// bias: the root within `l_max` of
/// `0 = −(1 − λ)P l + λβF + κ² s_d'² l`, `s_d' = 1/(1 − κ l)`, λ from eq.
/// 3.23 (clamped to [0.1, 0.9]), by bisection. A closed form written apart
/// from the controller, to check it (see [`BiasForm`]).
pub fn anti_stiffness_offset(p: f64, beta: f64, f: f64, fy_max: f64, kappa: f64) -> Option<f64> {
    let l_max = beta * fy_max / p;
    let g = |l: f64| {
        let lambda = (0.5 * ((f / fy_max).powi(2) - (l / l_max).powi(2) + 1.0)).clamp(0.1, 0.9);
        let sdp = 1.0 / (1.0 - kappa * l);
        -(1.0 - lambda) * p * l + lambda * beta * f + kappa * kappa * sdp * sdp * l
    };
    let (mut lo, mut hi) = if f > 0.0 { (0.0, l_max) } else { (-l_max, 0.0) };
    if g(lo).signum() == g(hi).signum() {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid).signum() == g(lo).signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// A pairing of desired point and bias.
#[derive(Clone, Copy)]
struct Pairing {
    label: &'static str,
    point: DesiredPoint,
    bias: BiasForm,
}

const PAIRINGS: [Pairing; 3] = [
    Pairing {
        label: "integrated + printed (the thesis)",
        point: DesiredPoint::Integrated,
        bias: BiasForm::Thesis,
    },
    Pairing {
        label: "projection + projection bias (chair)",
        point: DesiredPoint::Projection,
        bias: BiasForm::Projection,
    },
    Pairing {
        label: "projection + printed (mismatched)",
        point: DesiredPoint::Projection,
        bias: BiasForm::Thesis,
    },
];

/// The mean lateral error and its spread while the desired point is in
/// `[0.75, 0.9]` of the arc, or `None` if it never got there.
fn steady(
    path: &GuidePath,
    name: &str,
    pairing: Pairing,
    fy: f64,
    audit: &mut Vec<RunAudit>,
) -> Result<Option<(f64, f64)>, CompareError> {
    let len = path.length_m();
    let mut r = Run::new(
        path,
        pose_on(path, 0.0, 0.0, 0.0),
        name,
        10.0,
        fy,
        len + 10.0,
    );
    r.desired_point = Some(pairing.point);
    r.bias = Some(pairing.bias);
    let res = r.go(
        &format!("{}, fy {fy}, arc {:.1}", pairing.label, len),
        audit,
    )?;
    let window: Vec<f64> = res
        .trace
        .rows
        .iter()
        .filter(|x| x.s_d_m >= 0.75 * len && x.s_d_m <= 0.9 * len)
        .map(|x| x.lateral_error_m)
        .collect();
    if window.is_empty() {
        return Ok(None);
    }
    let mean = window.iter().sum::<f64>() / window.len() as f64;
    let spread = window.iter().fold(0.0f64, |a, x| a.max((x - mean).abs()));
    Ok(Some((mean, spread)))
}

/// What the grid of arcs and pushes found.
#[derive(Default)]
struct Grid {
    /// One row per arc, push and pairing.
    rows: Vec<Vec<String>>,
    /// Per pairing: the worst relative deviation from eq. 3.26.
    worst: [f64; 3],
    /// The mismatched pairing's worst relative deviation from its closed
    /// form.
    worst_closed: f64,
    /// The thesis pairing's offsets beside eq. 3.26, for the evidence.
    literal_numbers: Vec<String>,
    /// Where the mismatched pairing or its closed form had no steady offset.
    missing: Vec<String>,
}

/// The preset the comparison runs and its unit of distance.
struct Setup<'a> {
    /// The preset's name.
    name: &'a str,
    /// Its parameters.
    p: EpcParams,
    /// The unit of distance.
    unit: &'a str,
}

/// Runs every pairing on an arc of `radius` under push `fy`, against
/// `l_ss = β|F_y|/P` (eq. 3.26, `F_y` after the dead band) and, for the
/// mismatched pairing, against [`anti_stiffness_offset`].
fn measure_arc(
    setup: &Setup,
    path: &GuidePath,
    radius: f64,
    fy: f64,
    grid: &mut Grid,
    audit: &mut Vec<RunAudit>,
) -> Result<(), CompareError> {
    let Setup { name, p, unit } = setup;
    let f_eff = dead_band(fy, p.stick.deadband);
    let want = p.elastic.beta * f_eff / p.gains.p;
    let closed = anti_stiffness_offset(
        p.gains.p,
        p.elastic.beta,
        f_eff,
        p.stick.fy_max,
        1.0 / radius,
    );
    for (i, pairing) in PAIRINGS.iter().enumerate() {
        let got = steady(path, name, *pairing, fy, audit)?;
        let dev = got.map_or(f64::INFINITY, |g| ((g.0 - want) / want).abs());
        grid.worst[i] = grid.worst[i].max(dev);
        if i == 0 {
            grid.literal_numbers.push(format!(
                "r = {radius}, F_y = {fy}: {} {unit} (eq. 3.26: {})",
                got.map_or("—".into(), |g| f(g.0, 4)),
                f(want, 4)
            ));
        }
        if i == 2 {
            match (got, closed) {
                (Some(g), Some(c)) => {
                    grid.worst_closed = grid.worst_closed.max(((g.0 - c) / c).abs())
                }
                _ => grid.missing.push(format!("r = {radius}, F_y = {fy}")),
            }
        }
        grid.rows.push(vec![
            f(radius, 1),
            f(fy, 1),
            pairing.label.to_string(),
            got.map_or("never settled".into(), |g| f(g.0, 5)),
            got.map_or("—".into(), |g| format!("{:.1e}", g.1)),
            f(want, 5),
            if i == 2 {
                closed.map_or("—".into(), |c| f(c, 5))
            } else {
                String::new()
            },
        ]);
    }
    Ok(())
}

/// The three pairings' claims (and the exit guard's) on the grid's worst
/// deviations.
fn claims(grid: &Grid, audit: &[RunAudit]) -> Vec<Claim> {
    let Grid {
        worst,
        worst_closed,
        literal_numbers,
        missing,
        ..
    } = grid;
    vec![
        Claim {
            text: "With the thesis's formulation (integrated desired point, printed bias) the steady offset on arcs is β|F_y|/P (eq. 3.26), within 1 %".into(),
            holds: worst[0] < 0.01,
            evidence: format!("worst deviation {} %: {}", f(100.0 * worst[0], 3), literal_numbers.join("; ")),
        },
        Claim {
            text: "With the projected desired point and its bias the steady offset on arcs is β|F_y|/P, within 0.1 %".into(),
            holds: worst[1] < 0.001,
            evidence: format!("worst deviation {} %", f(100.0 * worst[1], 4)),
        },
        Claim {
            text: "The mismatched pairing (projection, printed bias) leaves eq. 3.26 by the anti-stiffness κ_d² s_d'² l_n, as its closed form predicts (within 0.5 %)".into(),
            holds: missing.is_empty() && *worst_closed < 0.005 && worst[2] > 0.005,
            evidence: format!(
                "worst deviation from eq. 3.26 {} %, from the closed form {} %{}",
                f(100.0 * worst[2], 2),
                f(100.0 * worst_closed, 3),
                if missing.is_empty() { String::new() } else { format!("; no steady offset at {}", missing.join(", ")) }
            ),
        },
        guard_claim(audit),
    ]
}

/// Runs the comparison.
pub fn run(setting: Setting) -> Result<Comparison, CompareError> {
    let name = linear_preset(setting);
    let p: EpcParams = load_preset("eq3-26", name)?.epc;
    let (radii, push, unit): (&[f64], f64, &str) = match setting {
        Setting::Thesis => (&[5.0, 20.0], 2.0, "units"),
        Setting::Chair => (&[3.0, 10.0], 6.0, "m"),
    };
    let setup = Setup { name, p, unit };
    let mut audit = Vec::new();
    let mut grid = Grid::default();
    for &radius in radii {
        let path =
            left_turn(radius, 1.5 * std::f64::consts::PI).map_err(CompareError::path("eq3-26"))?;
        for fy in [push, -push] {
            measure_arc(&setup, &path, radius, fy, &mut grid, &mut audit)?;
        }
    }
    let claims = claims(&grid, &audit);
    Ok(Comparison {
        name: "eq3-26".into(),
        setting,
        title: "Eq. 3.26 on arcs: steady offset under a sideways push".into(),
        reconstruction: format!(
            "A left arc of 270° (radius {radii:?} {unit}), the chair starting on it and driving at full speed with a constant sideways push of ±{push} (towards the centre for +) from the start; `{name}` gains (P = {}, β = {}, dead band {}), each run with the three pairings of desired point and bias of thesis note 9. The steady offset is the mean lateral error while the desired point is in [0.75, 0.9] of the arc (the spread column is the largest departure from that mean).",
            f(p.gains.p, 3), f(p.elastic.beta, 3), f(p.stick.deadband, 2)
        ),
        how: "Each offset is compared with β|F_y|/P (F_y after the dead band); the mismatched pairing also with the root of its own steady equation 0 = −(1 − λ)P l + λβF + κ² s_d'² l (λ of eq. 3.23, s_d' = 1/(1 − κl)), solved by bisection apart from the controller.".into(),
        claims,
        tables: vec![Table {
            caption: format!("Steady offsets ({unit}) by pairing"),
            header: ["radius", "F_y", "pairing", "steady l", "spread", "β|F_y|/P", "closed form (mismatched)"].map(String::from).to_vec(),
            rows: grid.rows,
        }],
        figures: Vec::new(),
        audit,
    })
}
