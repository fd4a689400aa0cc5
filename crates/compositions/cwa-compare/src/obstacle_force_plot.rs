//! `cwa plot obstacle-force`: the obstacle-force curves of Figs. 5.11–5.13
//! (linear, eqs. 5.1–5.2; hyperbola, eq. 5.4; hybrid, eqs. 5.5–5.7 and
//! thesis note 1) drawn against the distance from the VCP, and sampled.

use crate::{draw_figure, CompareError, Figure};
use cwa_world::{ForceCurve, ForceCurveParams};
use std::fmt::Write;
use std::path::Path;

/// Draws the three curves with `H_min`, `H_max` and `r_s` marked to `out`,
/// writes the samples to `csv` if asked; returns the lines to print (the
/// derived constants and the files written).
pub fn obstacle_force(
    p: &ForceCurveParams,
    out: &Path,
    csv: Option<&Path>,
) -> Result<Vec<String>, CompareError> {
    p.validate()
        .map_err(|source| CompareError::ForceCurve { source })?;
    let mut said = Vec::new();
    let h = p.hybrid();
    said.push(format!("obstacle-force curves: r_s = {} m, L_w = {} m, C_r = {} m, F_max = {}, H_max = {} m, k = {} /m, linear a = {}", p.r_s_m, p.lw_m, p.cr_m, p.f_max, p.h_max_m, p.k_per_m, p.a_linear));
    said.push(format!(
        "hybrid (thesis note 1): a = {:.6}, F0 = {:.6}, Hmin = {:.6} m",
        h.a, h.f0, h.h_min_m
    ));
    said.push(format!(
        "hyperbola (eq. 5.4): Hmin = {:.6} m; linear (eqs. 5.1-5.2): b = {:.6} /m, Hmin = {:.6} m",
        p.hyperbola_h_min_m(),
        p.a_linear / p.r_s_m,
        p.linear_h_min_m()
    ));
    let n = 1200;
    let d_max = 1.2 * p.r_s_m;
    let ds: Vec<f64> = (0..=n).map(|i| d_max * i as f64 / n as f64).collect();
    let series = |c: ForceCurve| {
        ds.iter()
            .map(|&d| (d, p.magnitude(c, d)))
            .collect::<Vec<_>>()
    };
    let mark = |name: &str, x: f64| {
        (
            format!("{name} = {x:.3} m"),
            vec![(x, 0.0), (x, p.f_max * 1.05)],
        )
    };
    let fig = Figure {
        file: String::new(),
        title: "Obstacle force against distance from the VCP (Figs. 5.11-5.13)".into(),
        x_label: "distance d from the VCP (m)".into(),
        y_label: "obstacle force".into(),
        series: vec![
            ("linear (5.1-5.2)".into(), series(ForceCurve::Linear)),
            ("hyperbola (5.4)".into(), series(ForceCurve::Hyperbola)),
            (
                "hybrid (5.5-5.7, thesis note 1)".into(),
                series(ForceCurve::Hybrid),
            ),
            mark("H_min", h.h_min_m),
            mark("H_max", p.h_max_m),
            mark("r_s", p.r_s_m),
        ],
        equal_aspect: false,
    };
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| CompareError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    draw_figure(out, &fig).map_err(|source| CompareError::Figure {
        file: out.display().to_string(),
        source,
    })?;
    said.push(format!("figure: {}", out.display()));
    if let Some(csv) = csv {
        let mut text = String::from("d_m,linear,hyperbola,hybrid\n");
        for &d in &ds {
            let _ = writeln!(
                text,
                "{d},{},{},{}",
                p.magnitude(ForceCurve::Linear, d),
                p.magnitude(ForceCurve::Hyperbola, d),
                p.magnitude(ForceCurve::Hybrid, d)
            );
        }
        cwa_scenario::files::write_atomic(csv, text.as_bytes()).map_err(|source| {
            CompareError::Write {
                path: csv.to_path_buf(),
                source,
            }
        })?;
        said.push(format!("samples: {} ({} rows)", csv.display(), ds.len()));
    }
    Ok(said)
}
