//! The disturbance demo of section 4.2: with an equivalent disturbance `w`
//! (seeded noise on `u`, eq. 4.1) on a curved path, the RMS lateral error
//! with the H2 gains against the `thesis-ch3` gains.

use crate::metrics::error_vs_distance;
use crate::report::{Claim, Comparison, Figure, Setting, Table};
use crate::runner::{f, pose_on};
use cwa_control::{preset, Mode};
use cwa_path::builder::PathBuilder;
use cwa_path::GuidePath;
use cwa_sim::input::{Interpolation, Keyframe};
use cwa_sim::{run as simulate, RunResult, Scenario};

fn one(
    path: &GuidePath,
    preset_name: &str,
    gains: Option<(f64, f64)>,
    sigma: f64,
    seed: u64,
) -> RunResult {
    let Ok(mut sc) = Scenario::new(
        "disturbance",
        path.clone(),
        pose_on(path, 0.0, 0.0, 0.0),
        preset_name,
        Mode::Elastic,
    ) else {
        unreachable!("built-in preset")
    };
    if let Some((p, d)) = gains {
        sc.params.p = p;
        sc.params.d = d;
    }
    sc.disturbance.curvature_sigma_per_m = sigma;
    sc.disturbance.seed = seed;
    let duration = path.length_m() - 1.0;
    simulate(
        &sc.with_keyframes(
            vec![Keyframe {
                t_s: 0.0,
                fx: 10.0,
                fy: 0.0,
            }],
            Interpolation::Hold,
        )
        .with_duration(duration),
    )
}

fn rms(r: &RunResult) -> f64 {
    let rows = &r.trace.rows;
    let tail = &rows[rows.len().min(200)..];
    (tail
        .iter()
        .map(|x| x.lateral_error_m * x.lateral_error_m)
        .sum::<f64>()
        / tail.len().max(1) as f64)
        .sqrt()
}

/// Runs the comparison.
pub fn run(setting: Setting) -> Comparison {
    // (H2 preset, its gains override, reference preset, reference gains, σ grid, unit)
    let (h2_name, ref_name, ref_gains, sigmas, scale, unit, ref_label) = match setting {
        Setting::Thesis => (
            "thesis-h2",
            "thesis-ch3",
            None,
            [0.5, 1.0, 2.0],
            1.0,
            "units",
            "thesis-ch3 (P = 4, D = 4)".to_string(),
        ),
        Setting::Chair => {
            let p = preset("chair").map_or(2.5, |p| p.epc.p);
            (
                "chair",
                "chair",
                Some((p, 2.0 * p.sqrt())),
                [0.05, 0.1, 0.2],
                0.3,
                "m",
                format!(
                    "chair with D = 2√P = {} (critically damped)",
                    f(2.0 * p.sqrt(), 3)
                ),
            )
        }
    };
    let Ok(path) = PathBuilder::new()
        .straight(5.0 * scale)
        .left_turn(10.0 * scale, 1.2)
        .right_turn(8.0 * scale, 1.5)
        .straight(20.0 * scale + 30.0)
        .build()
    else {
        unreachable!("fixed path is valid")
    };
    let seeds = [1u64, 2, 3, 4, 5];
    let mut rows = Vec::new();
    let mut wins = 0;
    let mut figure = Vec::new();
    for &sigma in &sigmas {
        let (mut a, mut b) = (0.0, 0.0);
        for &seed in &seeds {
            let h = one(&path, h2_name, None, sigma, seed);
            let r = one(&path, ref_name, ref_gains, sigma, seed);
            a += rms(&h) / seeds.len() as f64;
            b += rms(&r) / seeds.len() as f64;
            if seed == 1 && sigma == sigmas[1] {
                figure.push((
                    "H2 gains".to_string(),
                    error_vs_distance(&h.trace, 0.01, 2000),
                ));
                figure.push((ref_label.clone(), error_vs_distance(&r.trace, 0.01, 2000)));
            }
        }
        wins += usize::from(a < b);
        rows.push(vec![
            f(sigma, 3),
            format!("{:.5}", a),
            format!("{:.5}", b),
            f(b / a, 2),
        ]);
    }
    let h2 = preset(h2_name)
        .map(|p| (p.epc.p, p.epc.d))
        .unwrap_or((0.0, 0.0));
    let claims = vec![Claim {
        text: "The H2 gains give a smaller RMS lateral error under the disturbance".into(),
        holds: wins == sigmas.len(),
        evidence: format!(
            "smaller at {wins} of {} noise levels (mean of {} seeds each)",
            sigmas.len(),
            seeds.len()
        ),
    }];
    Comparison {
        name: "h2-disturbance".into(),
        setting,
        title: "Section 4.2: H2 gains under an equivalent disturbance".into(),
        reconstruction: format!(
            "The equivalent disturbance w of eq. 4.1 enters the simulated plant as extra curvature (the chair turns at ω + w|v|), w ~ N(0, σ²) drawn each 10 ms step from a seeded ChaCha8 generator; seeds {seeds:?}. The chair drives a curved path at full speed with no push, starting on it; the RMS lateral error is taken after the first 2 s. H2: `{h2_name}` (P = {}, D = {}); reference: {ref_label}."
            , f(h2.0, 3), f(h2.1, 3)
        ),
        claims,
        tables: vec![Table {
            caption: format!("RMS lateral error ({unit}) against the noise level σ (1/{unit})"),
            header: ["σ", "H2", "reference", "reference / H2"].map(String::from).to_vec(),
            rows,
        }],
        figures: vec![Figure {
            file: format!("h2-disturbance-{}.png", setting.as_str()),
            title: format!("Lateral error under disturbance, σ = {} ({})", sigmas[1], setting.as_str()),
            x_label: format!("distance driven ({unit})"),
            y_label: format!("lateral error ({unit})"),
            series: figure,
            equal_aspect: false,
        }],
    }
}
