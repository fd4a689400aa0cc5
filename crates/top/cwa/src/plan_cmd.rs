//! `cwa path plan`: a guide path planned on a map (crate cwa-plan), its
//! file written atomically; a refusal writes nothing.

use anyhow::{bail, Context, Result};
use cwa_path::{PathFile, PathFormat};
use cwa_plan::{plan, PlanParams, PlanPose};
use std::path::Path;

/// `X,Y,HEADING_DEG` as a pose.
pub fn parse_pose(text: &str) -> Result<PlanPose, String> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("`{text}`: {e}; want X,Y,HEADING_DEG"))?;
    match v[..] {
        [x, y, h] if v.iter().all(|a| a.is_finite()) && h.abs() <= 3600.0 => {
            Ok(PlanPose::from_deg(x, y, h))
        }
        _ => Err(format!(
            "`{text}`: want three finite numbers X,Y,HEADING_DEG (|HEADING_DEG| ≤ 3600)"
        )),
    }
}

/// What `cwa path plan` is asked.
pub struct PlanArgs<'a> {
    pub map: &'a Path,
    pub from: PlanPose,
    pub to: PlanPose,
    pub out: &'a Path,
    pub margin_m: Option<f64>,
    pub kappa_max_per_m: Option<f64>,
    pub scenario: Option<&'a Path>,
}

/// Plans, writes the path file and prints its length, least clearance and
/// largest curvature.
pub fn plan_path(a: &PlanArgs) -> Result<()> {
    let format = a
        .out
        .extension()
        .and_then(|e| e.to_str())
        .and_then(PathFormat::from_extension)
        .with_context(|| format!("--out {}: name a .toml or .json file", a.out.display()))?;
    let map = cwa_scenario::map_file::load_map(a.map)?;
    let (footprint, limits) = match a.scenario {
        Some(s) => {
            let sc = cwa_scenario::Scenario::load(s)?;
            (sc.footprint(), sc.limits())
        }
        None => (
            cwa_world::Footprint::default(),
            cwa_control::ChairLimits::default(),
        ),
    };
    let mut params = PlanParams::for_chair(limits.omega_max_radps, limits.v_max_mps);
    if let Some(m) = a.margin_m {
        params.margin_m = m;
    }
    if let Some(k) = a.kappa_max_per_m {
        params.kappa_max_per_m = k;
    }
    let planned = match plan(&map.grid, &footprint, &a.from, &a.to, &params) {
        Ok(p) => p,
        Err(e) => bail!("{}: no path written: {e}", a.map.display()),
    };
    let name = a.out.file_stem().map(|s| s.to_string_lossy().into_owned());
    let text = PathFile::from_path(&planned.path, name).to_text(format)?;
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
    }
    cwa_scenario::files::write_atomic(a.out, text.as_bytes())?;
    let c = &planned.check;
    say!(
        "wrote {} ({} control points): length {:.2} m, min clearance {:.3} m, max curvature {:.3} /m (bounds: margin {:.3} m, κ_max {:.3} /m; checked every 1 cm)",
        a.out.display(),
        planned.path.control_points().len(),
        c.length_m,
        c.min_clearance_m,
        c.max_kappa_per_m,
        params.margin_m,
        params.kappa_max_per_m
    );
    Ok(())
}
