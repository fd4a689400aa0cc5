//! Path files (`.toml` or `.json`) on disk, read and written atomically.

use crate::error::ScenarioError;
use crate::toml_error::{err, part};
use cwa_path::{GuidePath, PathFile, PathFormat};
use std::path::Path;

/// The path-file format named by `file`'s extension.
fn path_format(file: &Path) -> Result<PathFormat, ScenarioError> {
    file.extension()
        .and_then(|e| e.to_str())
        .and_then(PathFormat::from_extension)
        .ok_or_else(|| {
            err(
                &file.display().to_string(),
                "(file name)",
                "path files end in .toml or .json",
            )
        })
}

/// Loads and validates a path file (`.toml` or `.json`).
pub fn load_path_file(file: &Path) -> Result<GuidePath, ScenarioError> {
    let name = file.display().to_string();
    let format = path_format(file)?;
    let text = crate::files::read_text(file)?;
    let pf = PathFile::parse(&text, format).map_err(|e| part(&name, "control_points", e))?;
    crate::limits::check_points(&name, "control_points", &pf.control_points)?;
    pf.to_guide_path()
        .map_err(|e| part(&name, "control_points", e))
}

/// Writes a path file atomically (`.toml` or `.json` by extension).
pub fn save_path_file(
    file: &Path,
    path: &GuidePath,
    name: Option<String>,
) -> Result<(), ScenarioError> {
    let label = file.display().to_string();
    let format = path_format(file)?;
    let text = PathFile::from_path(path, name)
        .to_text(format)
        .map_err(|e| part(&label, "control_points", e))?;
    crate::files::write_atomic(file, text.as_bytes())
}
