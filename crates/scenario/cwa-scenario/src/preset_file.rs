//! Controller preset files, as written by `cwa tune h2 --write`.

use crate::controller_table::apply_overrides;
use crate::error::ScenarioError;
use crate::files::read_text;
use crate::toml_error::{err, parse_toml, part};
use crate::ControllerSection;
use std::path::Path;

/// Reads a controller preset file: a `[controller]` table of its own (no
/// `mode`) whose `preset` names a built-in preset, with overrides:
///
/// ```toml
/// preset = "thesis-h2"
/// gains = { p = 100.005, d = 14.178 }
/// ```
///
/// Returns the base preset with the overrides applied and validated, and
/// the section as read.
pub fn load_preset_file(
    file: &Path,
) -> Result<(cwa_control::Preset, ControllerSection), ScenarioError> {
    let name = file.display().to_string();
    let text = read_text(file)?;
    let c: ControllerSection = parse_toml(&text, &name)?;
    if c.mode.is_some() {
        return Err(err(
            &name,
            "mode",
            "a preset file does not set the mode; the scenario does",
        ));
    }
    let mut pre = cwa_control::preset(&c.preset).map_err(|e| err(&name, "preset", e.message))?;
    pre.epc = apply_overrides(&pre.epc, &c.overrides, &name)?;
    Ok((pre, c))
}

/// The text of a preset file: the comment, then `preset = base` and the
/// overrides.
pub fn preset_file_text(
    comment: &str,
    section: &ControllerSection,
) -> Result<String, ScenarioError> {
    let body = toml::to_string(section).map_err(|e| part("(preset)", "(file)", e))?;
    let header: String = comment.lines().map(|l| format!("# {l}\n")).collect();
    Ok(format!("{header}{body}"))
}
