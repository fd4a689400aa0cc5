//! `cwa plot obstacle-force`: Figs. 5.11–5.13 and the sampled curves.

use anyhow::{Context, Result};
use cwa_compare::{draw_figure, Figure};
use cwa_world::{ForceCurve, ForceCurveParams};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The flags of `cwa plot obstacle-force`.
#[derive(clap::Args)]
pub struct ForceArgs {
    /// Security-region radius r_s, m.
    #[arg(long, default_value_t = 1.5)]
    pub r_s: f64,
    /// Effective length of the chair L_w (VCP to its border), m.
    #[arg(long, default_value_t = 0.55)]
    pub lw: f64,
    /// Clearance C_r, m.
    #[arg(long, default_value_t = 0.1)]
    pub cr: f64,
    /// Largest force F_max.
    #[arg(long, default_value_t = 2.5)]
    pub fmax: f64,
    /// Junction of hyperbola and line H_max, m.
    #[arg(long, default_value_t = 1.0)]
    pub hmax: f64,
    /// Slope k (< 0) of the line, per metre.
    #[arg(long, default_value_t = -2.0, allow_negative_numbers = true)]
    pub k: f64,
    /// a of the linear curve (its force at d = 0).
    #[arg(long, default_value_t = 5.0)]
    pub a: f64,
    /// The PNG to write.
    #[arg(long, default_value = "out/obstacle-force.png")]
    pub out: PathBuf,
    /// Also write the sampled curves (d_m,linear,hyperbola,hybrid) to this CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

impl ForceArgs {
    /// Draws the curves of these flags (see [`obstacle_force`]).
    pub fn run(&self) -> Result<()> {
        let p = ForceCurveParams {
            r_s_m: self.r_s,
            lw_m: self.lw,
            cr_m: self.cr,
            f_max: self.fmax,
            h_max_m: self.hmax,
            k_per_m: self.k,
            a_linear: self.a,
            ..Default::default()
        };
        obstacle_force(&p, &self.out, self.csv.as_ref())
    }
}

/// Draws the three curves with `H_min`, `H_max` and `r_s` marked to `out`,
/// writes the samples to `csv` if asked, and prints the derived constants.
pub fn obstacle_force(p: &ForceCurveParams, out: &Path, csv: Option<&PathBuf>) -> Result<()> {
    p.validate()?;
    let h = p.hybrid();
    say!("obstacle-force curves: r_s = {} m, L_w = {} m, C_r = {} m, F_max = {}, H_max = {} m, k = {} /m, linear a = {}", p.r_s_m, p.lw_m, p.cr_m, p.f_max, p.h_max_m, p.k_per_m, p.a_linear);
    say!(
        "hybrid (thesis note 1): a = {:.6}, F0 = {:.6}, Hmin = {:.6} m",
        h.a,
        h.f0,
        h.h_min_m
    );
    say!(
        "hyperbola (eq. 5.4): Hmin = {:.6} m; linear (eqs. 5.1-5.2): b = {:.6} /m, Hmin = {:.6} m",
        p.hyperbola_h_min_m(),
        p.a_linear / p.r_s_m,
        p.linear_h_min_m()
    );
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
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    draw_figure(out, &fig)?;
    say!("figure: {}", out.display());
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
        cwa_sim::files::write_atomic(csv, text.as_bytes())
            .with_context(|| format!("writing {}", csv.display()))?;
        say!("samples: {} ({} rows)", csv.display(), ds.len());
    }
    Ok(())
}
