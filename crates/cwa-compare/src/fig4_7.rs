//! Figs. 4.5 and 4.7: linear against nonlinear EPC under a steady full push.

use crate::metrics::{distance_to_reach, error_at_distance, error_vs_distance};
use crate::report::{Claim, Comparison, Figure, Setting, Table};
use crate::runner::{f, linear_preset, nonlinear_preset, Run};
use cwa_control::{preset, Pose2};
use cwa_path::builder::straight;
use cwa_sim::RunResult;

fn push(path: &cwa_path::GuidePath, preset_name: &str, ramp_s: f64, duration_s: f64) -> RunResult {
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
    r.go()
}

/// Runs the comparison.
pub fn run(setting: Setting) -> Comparison {
    let (lin, non) = (linear_preset(setting), nonlinear_preset(setting));
    let l_max = preset(lin).map(|p| p.epc.l_max_m()).unwrap_or(1.0);
    let (len, duration, unit) = match setting {
        Setting::Thesis => (400.0, 140.0, "units"),
        Setting::Chair => (200.0, 140.0, "m"),
    };
    let Ok(path) = straight(len) else {
        unreachable!("fixed path is valid")
    };
    let ramps = [0.0, 10.0, 40.0];
    let chosen = 10.0;
    let mut rows = Vec::new();
    let mut chosen_runs = None;
    let mut linear_ok_everywhere = true;
    let mut nonlinear_ok_everywhere = true;
    for &ramp in &ramps {
        let a = push(&path, lin, ramp, duration);
        let b = push(&path, non, ramp, duration);
        let (la, lb) = (
            error_at_distance(&a.trace, 0.01, 100.0),
            error_at_distance(&b.trace, 0.01, 100.0),
        );
        let (ra, rb) = (
            distance_to_reach(&a.trace, 0.01, 0.4 * l_max),
            distance_to_reach(&b.trace, 0.01, 0.4 * l_max),
        );
        linear_ok_everywhere &= a.summary.max_abs_lateral_error_m <= 1.01 * l_max;
        nonlinear_ok_everywhere &= lb.abs() > 3.0 * l_max;
        let to3 = distance_to_reach(&b.trace, 0.01, 3.0 * l_max);
        rows.push(vec![
            f(ramp, 0),
            f(a.summary.max_abs_lateral_error_m, 3),
            f(la, 3),
            ra.map_or("never".into(), |v| f(v, 2)),
            a.summary.singular_steps.to_string(),
            f(lb, 3),
            rb.map_or("never".into(), |v| f(v, 2)),
            b.summary.singular_steps.to_string(),
            to3.map_or("never".into(), |v| f(v, 1)),
        ]);
        if ramp == chosen {
            chosen_runs = Some((a, b, la, lb, ra, rb));
        }
    }
    let Some((a, b, _la, lb, ra, rb)) = chosen_runs else {
        unreachable!("chosen ramp is in the grid")
    };
    let claims = vec![
        Claim {
            text: "The linear EPC's deviation levels off at or below l_max (≤ 1.01 l_max)".into(),
            holds: a.summary.max_abs_lateral_error_m <= 1.01 * l_max,
            evidence: format!(
                "max |l| = {} {unit}, l_max = {} (ramp {chosen} s){}",
                f(a.summary.max_abs_lateral_error_m, 3),
                f(l_max, 2),
                if linear_ok_everywhere {
                    "; holds over the grid".to_string()
                } else {
                    "; does not hold everywhere in the grid (see table)".to_string()
                }
            ),
        },
        Claim {
            text:
                "The nonlinear EPC keeps moving away: deviation after 100 of travel exceeds 3 l_max"
                    .into(),
            holds: lb.abs() > 3.0 * l_max,
            evidence: format!(
                "|l(100)| = {} {unit} vs 3 l_max = {}{}",
                f(lb.abs(), 2),
                f(3.0 * l_max, 2),
                if nonlinear_ok_everywhere {
                    "; holds over the grid".to_string()
                } else {
                    "; does not hold everywhere in the grid (see table)".to_string()
                }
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
    ];
    Comparison {
        name: "fig4-7".into(),
        setting,
        title: "Figs. 4.5 and 4.7: linear vs nonlinear EPC under a steady full push".into(),
        reconstruction: format!(
            "A straight path; the chair drives at full speed and the sideways stick goes to full scale (10) over a ramp of {chosen} s and stays there (a hand pushing to full; the thesis says only that the input 'keeps at 10N'). Linear: `{lin}` (β = {}, P = {}, l_max = {} {unit}); nonlinear: `{non}` (F_m = {}, T = {}, normal force up to {} with β = {}). Grid: ramps {ramps:?} s (0 = a step).",
            preset(lin).map_or(0.0, |p| p.epc.beta),
            preset(lin).map_or(0.0, |p| p.epc.p),
            f(l_max, 2),
            preset(non).map_or(0.0, |p| p.epc.f_m),
            preset(non).map_or(0.0, |p| p.epc.threshold),
            preset(non).map_or(0.0, |p| p.epc.beta * p.epc.fy_max),
            preset(non).map_or(0.0, |p| p.epc.beta),
        ),
        claims,
        tables: vec![Table {
            caption: format!("Grid (distances in {unit}): linear max |l|, |l| after 100, distance to 0.4 l_max, singular steps; nonlinear |l| after 100, distance to 0.4 l_max, singular steps, distance to 3 l_max"),
            header: ["ramp (s)", "lin. max |l|", "lin. l(100)", "lin. to 0.4 l_max", "lin. singular", "nonlin. l(100)", "nonlin. to 0.4 l_max", "nonlin. singular", "nonlin. to 3 l_max"].map(String::from).to_vec(),
            rows,
        }],
        figures: vec![Figure {
            file: format!("fig4-7-{}.png", setting.as_str()),
            title: format!("Deviation under a full push, ramp {chosen} s ({})", setting.as_str()),
            x_label: format!("distance driven ({unit})"),
            y_label: format!("lateral deviation ({unit})"),
            series: vec![("linear EPC".into(), error_vs_distance(&a.trace, 0.01, 3000)), ("nonlinear EPC".into(), error_vs_distance(&b.trace, 0.01, 3000))],
            equal_aspect: false,
        }],
    }
}
