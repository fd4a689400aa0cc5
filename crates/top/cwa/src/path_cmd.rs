//! `cwa path from-trace`: walk-through programming from a file (section
//! 3.4): the trail of a `cwa sim` or `cwa replay --out` trace, or of a
//! recorded session, becomes a path file.

use anyhow::{bail, Context, Result};
use cwa_path::fit::{fit_polyline, FitOptions};
use cwa_path::walkthrough::thin_by_distance;
use cwa_path::{GuidePath, PathFile, PathFormat, Vec2};
use std::path::Path;

/// The positions of a trace CSV or of a recording (`.mcap`), read by
/// [`cwa_sim::trace_reader::read_trail`].
pub fn read_trail(file: &Path) -> Result<Vec<Vec2>> {
    let t = cwa_sim::trace_reader::read_trail(file)?;
    Ok(t.into_iter().map(|p| Vec2::new(p[0], p[1])).collect())
}

/// Makes the control points of `trail`: thinned to one every `every_m`, or
/// fitted with `fit` control points and smoothing `smooth`; validated as a
/// guide path.
pub fn control_points(
    trail: &[Vec2],
    every_m: f64,
    fit: Option<usize>,
    smooth: f64,
) -> Result<GuidePath> {
    let points = match fit {
        Some(n) => fit_polyline(
            trail,
            &FitOptions {
                control_points: n,
                smoothing: smooth,
            },
        )?
        .path
        .control_points()
        .to_vec(),
        None => thin_by_distance(trail, every_m)?,
    };
    Ok(GuidePath::new(&points)?)
}

/// `cwa path from-trace TRACE --every-m M [--fit N --smooth W] --out PATH`.
pub fn from_trace(
    trace: &Path,
    every_m: f64,
    fit: Option<usize>,
    smooth: f64,
    out: &Path,
) -> Result<()> {
    if !(every_m.is_finite() && every_m > 0.0) {
        bail!("--every-m must be positive, got {every_m}");
    }
    if !(smooth.is_finite() && smooth >= 0.0) {
        bail!("--smooth must be ≥ 0, got {smooth}");
    }
    let format = out
        .extension()
        .and_then(|e| e.to_str())
        .and_then(PathFormat::from_extension)
        .with_context(|| format!("--out {}: name a .toml or .json file", out.display()))?;
    let trail = read_trail(trace)?;
    let path = control_points(&trail, every_m, fit, smooth)
        .with_context(|| format!("{}: the trail makes no guide path", trace.display()))?;
    let name = out.file_stem().map(|s| s.to_string_lossy().into_owned());
    let text = PathFile::from_path(&path, name).to_text(format)?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
    }
    cwa_scenario::files::write_atomic(out, text.as_bytes())?;
    say!(
        "wrote {} ({} control points from {} samples, {:.2} m long)",
        out.display(),
        path.control_points().len(),
        trail.len(),
        path.length_m()
    );
    Ok(())
}
