//! `cwa plot obstacle-force`: Figs. 5.11–5.13 and the sampled curves.

use anyhow::Result;
use cwa_world::ForceCurveParams;
use std::path::PathBuf;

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
    /// Draws the curves of these flags ([`cwa_compare::obstacle_force`]).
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
        for line in cwa_compare::obstacle_force(&p, &self.out, self.csv.as_deref())? {
            say!("{line}");
        }
        Ok(())
    }
}
