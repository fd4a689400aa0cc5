//! TOML parsing with errors that name the file, the key and the line.

use crate::error::ScenarioError;

pub(crate) fn err(file: &str, key: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        file: file.to_string(),
        key: key.into(),
        message: message.into(),
    }
}

/// A part of `file` under `key` refused by its own crate: `source` kept as
/// the cause ([`ScenarioError::Part`]).
pub(crate) fn part(
    file: &str,
    key: impl Into<String>,
    source: impl std::error::Error + Send + Sync + 'static,
) -> ScenarioError {
    ScenarioError::part(file, key, source)
}

/// Parses TOML text into `T`; an error names `label`, the key (located by
/// the parser's span) and the parser's message.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(
    text: &str,
    label: &str,
) -> Result<T, ScenarioError> {
    toml::from_str(text).map_err(|e| {
        let key = e
            .span()
            .map(|s| key_at(text, s.start))
            .unwrap_or_else(|| "(file)".into());
        err(label, key, e.message().to_string())
    })
}

/// The dotted key of the TOML entry at byte `offset` (best effort: the
/// nearest `[table]` header above and the key on that line).
pub(crate) fn key_at(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or("");
    let line_no = before.matches('\n').count() + 1;
    let table = before
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('[') && !l.starts_with("[["))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    let key = line.split('=').next().unwrap_or("").trim();
    let key = if key.is_empty() || key.starts_with('[') || key.starts_with('{') {
        None
    } else {
        Some(key)
    };
    match (table, key) {
        (Some(t), Some(k)) => format!("{t}.{k} (line {line_no})"),
        (None, Some(k)) => format!("{k} (line {line_no})"),
        (Some(t), None) => format!("{t} (line {line_no})"),
        (None, None) => format!("line {line_no}"),
    }
}
