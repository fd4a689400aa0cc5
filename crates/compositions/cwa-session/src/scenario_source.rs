//! Where a live command's scenario comes from: a file or the built-in lab
//! scenario, with `--set KEY=VALUE` overrides applied to its text.

use crate::SessionError;
use std::path::{Path, PathBuf};

/// The built-in lab scenario: a path through a 0.8 m doorway with a bin
/// beside it (section 5.5.3).
pub const LAB: &str =
    include_str!("../../../../examples/scenarios/08_obstacle_before_doorway.toml");

/// A scenario's text, its label in messages and the folder its relative
/// files are resolved in.
#[derive(Debug, Clone)]
pub struct ScenarioText {
    /// The TOML text, overrides applied.
    pub text: String,
    /// The file's name, or `the built-in lab scenario`.
    pub label: String,
    /// The file's folder (`None` for the built-in one).
    pub dir: Option<PathBuf>,
}

impl ScenarioText {
    /// Reads `file` (the built-in lab scenario if `None`) and applies the
    /// overrides (see [`apply_sets`]).
    pub fn read(file: Option<&Path>, sets: &[String]) -> Result<Self, SessionError> {
        let (text, dir, label) = match file {
            Some(f) => (
                cwa_scenario::files::read_text(f)?,
                f.parent().map(|d| d.to_path_buf()),
                f.display().to_string(),
            ),
            None => (
                LAB.to_string(),
                None,
                "the built-in lab scenario".to_string(),
            ),
        };
        Ok(Self {
            text: apply_sets(&text, &label, sets)?,
            label,
            dir,
        })
    }
}

/// Applies `KEY=VALUE` overrides to scenario text: the key is a dotted path
/// of tables (`controller.elastic.beta`), the value is read as a TOML value
/// (a number, `true`, `"text"`, `[1, 2]`), or else as a string. Errors name
/// the override.
pub fn apply_sets(text: &str, label: &str, sets: &[String]) -> Result<String, SessionError> {
    if sets.is_empty() {
        return Ok(text.to_string());
    }
    let mut t: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| SessionError::flag(label, format!("is not TOML: {e}")))?;
    for s in sets {
        let bad = |why: String| SessionError::flag(&format!("--set {s}:"), why);
        let Some((key, value)) = s.split_once('=') else {
            return Err(bad("expected KEY=VALUE".into()));
        };
        let parts: Vec<&str> = key.trim().split('.').collect();
        if parts.iter().any(|p| p.is_empty()) {
            return Err(bad(format!("{key:?} is not a key")));
        }
        let v: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.to_string()));
        let mut table = &mut t;
        for p in &parts[..parts.len() - 1] {
            let e = table
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = e
                .as_table_mut()
                .ok_or_else(|| bad(format!("{p} is not a table")))?;
        }
        table.insert(parts[parts.len() - 1].to_string(), v);
    }
    toml::to_string(&t).map_err(|e| SessionError::flag(label, format!("cannot be written: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_reaches_a_nested_key_and_keeps_the_rest() {
        let out = apply_sets(
            "name = \"x\"\n[controller]\npreset = \"chair\"\n",
            "t",
            &["controller.elastic.beta=0.2".into()],
        )
        .unwrap();
        let t: toml::Table = out.parse().unwrap();
        assert_eq!(t["name"].as_str(), Some("x"));
        assert_eq!(t["controller"]["preset"].as_str(), Some("chair"));
        assert_eq!(t["controller"]["elastic"]["beta"].as_float(), Some(0.2));
    }

    #[test]
    fn a_set_without_a_value_or_into_a_value_is_refused_by_name() {
        let e = apply_sets("a = 1\n", "t", &["novalue".into()]).unwrap_err();
        assert!(e.to_string().contains("expected KEY=VALUE"), "{e}");
        let e = apply_sets("a = 1\n", "t", &["a.b=2".into()]).unwrap_err();
        assert!(e.to_string().contains("a is not a table"), "{e}");
        let e = apply_sets("a = 1\n", "t", &["a..b=2".into()]).unwrap_err();
        assert!(e.to_string().contains("is not a key"), "{e}");
    }

    #[test]
    fn a_value_that_is_not_toml_is_taken_as_a_string() {
        let out = apply_sets("", "t", &["ros2.topics.cmd_vel=/chair/cmd_vel".into()]).unwrap();
        let t: toml::Table = out.parse().unwrap();
        assert_eq!(
            t["ros2"]["topics"]["cmd_vel"].as_str(),
            Some("/chair/cmd_vel")
        );
    }
}
