//! `cwa tune h2`: H2-optimal EPC gains (section 4.2).

use anyhow::Result;
use std::path::PathBuf;

/// The flags of `cwa tune h2`.
#[derive(clap::Args)]
pub struct H2Options {
    /// The perturbation ε of eq. 4.3.
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    pub epsilon: f64,
    /// Pick ε from the chair's limits instead (see below).
    #[arg(long)]
    pub for_chair: bool,
    /// --for-chair: largest speed, m/s.
    #[arg(long = "v-max", default_value_t = 1.0)]
    pub v_max_mps: f64,
    /// --for-chair: largest turn rate, rad/s.
    #[arg(long = "omega-max", default_value_t = 1.0)]
    pub omega_max_radps: f64,
    /// --for-chair: the offset whose return may ask for the sharpest turn, m.
    #[arg(long = "l-ref", default_value_t = 0.8)]
    pub l_ref_m: f64,
    /// --for-chair: the steady offset of a full push the written preset keeps (sets β), m.
    #[arg(long = "l-max", default_value_t = 1.0)]
    pub l_max_m: f64,
    /// Sweep ε from 0.1 to 0.001: a table and a PNG of gain against H2 norm.
    #[arg(long, conflicts_with_all = ["write", "for_chair"])]
    pub sweep: bool,
    /// Write the gains as a controller preset file that `cwa sim` accepts.
    #[arg(long)]
    pub write: Option<PathBuf>,
    /// Output directory of --sweep.
    #[arg(long, default_value = "out/tune")]
    pub out: PathBuf,
}

/// Runs `cwa tune h2` ([`cwa_compare::tune_h2`]) and prints its report.
pub fn h2(o: &H2Options) -> Result<()> {
    let request = cwa_compare::H2Request {
        epsilon: o.epsilon,
        for_chair: o.for_chair,
        v_max_mps: o.v_max_mps,
        omega_max_radps: o.omega_max_radps,
        l_ref_m: o.l_ref_m,
        l_max_m: o.l_max_m,
        sweep: o.sweep,
        write: o.write.clone(),
        out: o.out.clone(),
    };
    for line in cwa_compare::tune_h2(&request)? {
        say!("{line}");
    }
    Ok(())
}
