//! Eq. 3.26 on arcs: the steady offset under a constant sideways push,
//! `l_ss = β|F_y|/P`, for each pairing of desired point and bias (note 9).

use crate::report::{Claim, CompareError, Comparison, Setting, Table};
use crate::runner::{f, guard_claim, linear_preset, pose_on, Run, RunAudit};
use cwa_control::{dead_band, preset, BiasForm, DesiredPoint, EpcParams};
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

/// Runs the comparison.
pub fn run(setting: Setting) -> Result<Comparison, CompareError> {
    let name = linear_preset(setting);
    let p: EpcParams = preset(name)
        .map_err(|e| CompareError::Run(e.to_string()))?
        .epc;
    let (radii, push, unit): (&[f64], f64, &str) = match setting {
        Setting::Thesis => (&[5.0, 20.0], 2.0, "units"),
        Setting::Chair => (&[3.0, 10.0], 6.0, "m"),
    };
    let mut audit = Vec::new();
    let mut rows = Vec::new();
    // Per pairing: worst relative deviation from eq. 3.26, and (mismatched)
    // from the closed form.
    let mut worst = [0.0f64; 3];
    let mut worst_closed = 0.0f64;
    let mut literal_numbers = Vec::new();
    let mut missing = Vec::new();
    for &radius in radii {
        let path = left_turn(radius, 1.5 * std::f64::consts::PI)
            .map_err(|e| CompareError::Run(format!("eq3-26 arc: {e}")))?;
        for fy in [push, -push] {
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
                let got = steady(&path, name, *pairing, fy, &mut audit)?;
                let dev = got.map_or(f64::INFINITY, |g| ((g.0 - want) / want).abs());
                worst[i] = worst[i].max(dev);
                if i == 0 {
                    literal_numbers.push(format!(
                        "r = {radius}, F_y = {fy}: {} {unit} (eq. 3.26: {})",
                        got.map_or("—".into(), |g| f(g.0, 4)),
                        f(want, 4)
                    ));
                }
                if i == 2 {
                    match (got, closed) {
                        (Some(g), Some(c)) => {
                            worst_closed = worst_closed.max(((g.0 - c) / c).abs())
                        }
                        _ => missing.push(format!("r = {radius}, F_y = {fy}")),
                    }
                }
                rows.push(vec![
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
        }
    }
    let claims = vec![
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
            holds: missing.is_empty() && worst_closed < 0.005 && worst[2] > 0.005,
            evidence: format!(
                "worst deviation from eq. 3.26 {} %, from the closed form {} %{}",
                f(100.0 * worst[2], 2),
                f(100.0 * worst_closed, 3),
                if missing.is_empty() { String::new() } else { format!("; no steady offset at {}", missing.join(", ")) }
            ),
        },
        guard_claim(&audit),
    ];
    Ok(Comparison {
        name: "eq3-26".into(),
        setting,
        title: "Eq. 3.26 on arcs: steady offset under a sideways push".into(),
        reconstruction: format!(
            "A left arc of 270° (radius {radii:?} {unit}), the chair starting on it and driving at full speed with a constant sideways push of ±{push} (towards the centre for +) from the start; `{name}` gains (P = {}, β = {}, dead band {}), each run with the three pairings of desired point and bias of note 9. The steady offset is the mean lateral error while the desired point is in [0.75, 0.9] of the arc (the spread column is the largest departure from that mean).",
            f(p.gains.p, 3), f(p.elastic.beta, 3), f(p.stick.deadband, 2)
        ),
        how: "Each offset is compared with β|F_y|/P (F_y after the dead band); the mismatched pairing also with the root of its own steady equation 0 = −(1 − λ)P l + λβF + κ² s_d'² l (λ of eq. 3.23, s_d' = 1/(1 − κl)), solved by bisection apart from the controller.".into(),
        claims,
        tables: vec![Table {
            caption: format!("Steady offsets ({unit}) by pairing"),
            header: ["radius", "F_y", "pairing", "steady l", "spread", "β|F_y|/P", "closed form (mismatched)"].map(String::from).to_vec(),
            rows,
        }],
        figures: Vec::new(),
        audit,
    })
}
