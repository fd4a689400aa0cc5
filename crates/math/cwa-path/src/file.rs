//! Path files: a list of control points in TOML or JSON.
//!
//! ```toml
//! name = "corridor to the lab"
//! control_points = [[0.0, 0.0], [4.0, 0.0], [8.0, 2.0], [12.0, 2.0]]
//! ```
//!
//! Coordinates are metres in the world frame. Parsing and writing here work
//! on text; reading and (atomically) writing files is the adapters' job.

use crate::{GuidePath, PathError, Vec2};
use serde::{Deserialize, Serialize};

/// The on-disk form of a guide path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathFile {
    /// A human-readable name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Control points `[x_m, y_m]` of the clamped B-spline.
    #[serde(deserialize_with = "crate::serde_points::vec")]
    pub control_points: Vec<[f64; 2]>,
}

/// Text format of a path file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathFormat {
    /// TOML (`.toml`).
    Toml,
    /// JSON (`.json`).
    Json,
}

impl PathFormat {
    /// The format for a file extension (`toml` or `json`, any case).
    pub fn from_extension(ext: &str) -> Option<Self> {
        match ext.to_ascii_lowercase().as_str() {
            "toml" => Some(Self::Toml),
            "json" => Some(Self::Json),
            _ => None,
        }
    }
}

impl PathFile {
    /// The file of `path`'s control points.
    pub fn from_path(path: &GuidePath, name: Option<String>) -> Self {
        Self {
            name,
            control_points: path.control_points().iter().map(|p| [p.x, p.y]).collect(),
        }
    }

    /// Parses text; unknown keys are errors. Does not validate geometry.
    pub fn parse(text: &str, format: PathFormat) -> Result<Self, PathError> {
        match format {
            PathFormat::Toml => toml::from_str(text).map_err(|e| PathError::File(e.to_string())),
            PathFormat::Json => {
                serde_json::from_str(text).map_err(|e| PathError::File(e.to_string()))
            }
        }
    }

    /// Writes text.
    pub fn to_text(&self, format: PathFormat) -> Result<String, PathError> {
        match format {
            PathFormat::Toml => toml::to_string(self).map_err(|e| PathError::File(e.to_string())),
            PathFormat::Json => {
                serde_json::to_string_pretty(self).map_err(|e| PathError::File(e.to_string()))
            }
        }
    }

    /// Validates and builds the guide path (errors name the point).
    pub fn to_guide_path(&self) -> Result<GuidePath, PathError> {
        let pts: Vec<Vec2> = self
            .control_points
            .iter()
            .map(|p| Vec2::new(p[0], p[1]))
            .collect();
        GuidePath::new(&pts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_both_formats() {
        let path = GuidePath::from_xy(&[[0.0, 0.0], [4.0, 0.0], [8.0, 2.0], [12.0, 2.0]]).unwrap();
        let file = PathFile::from_path(&path, Some("demo".into()));
        for f in [PathFormat::Toml, PathFormat::Json] {
            let text = file.to_text(f).unwrap();
            let back = PathFile::parse(&text, f).unwrap();
            assert_eq!(back, file);
            assert_eq!(back.to_guide_path().unwrap(), path);
        }
    }

    #[test]
    fn rejects_unknown_keys_and_bad_points() {
        assert!(PathFile::parse(
            "control_points = [[0.0,0.0],[1.0,0.0]]\ncolour = 1",
            PathFormat::Toml
        )
        .is_err());
        let one = PathFile::parse("control_points = [[0.0,0.0]]", PathFormat::Toml).unwrap();
        assert_eq!(
            one.to_guide_path().unwrap_err(),
            PathError::TooFewPoints { count: 1 }
        );
        let rep = PathFile::parse(
            "control_points = [[0.0,0.0],[1.0,0.0],[1.0,0.0]]",
            PathFormat::Toml,
        )
        .unwrap();
        let e = rep.to_guide_path().unwrap_err().to_string();
        assert!(e.contains("control point 2"), "{e}");
        let nan = PathFile::parse(
            r#"{"control_points": [[0.0, 0.0], [1.0, 1e999]]}"#,
            PathFormat::Json,
        );
        // serde_json reads 1e999 as an error or infinity; either way it must not build.
        if let Ok(f) = nan {
            assert!(f.to_guide_path().is_err());
        }
    }
}
