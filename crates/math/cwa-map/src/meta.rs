//! The map's YAML file, as ROS's `map_server` (and Nav2's) reads it.

use crate::error::{field, MapError};
use serde::{Deserialize, Serialize};

/// How an image's pixels become occupancy values (`mode` in the YAML).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MapMode {
    /// Occupied (100), free (0) or unknown (−1) by the two thresholds (the default).
    #[default]
    Trinary,
    /// Between the thresholds, a value scaled linearly over 0…99; a
    /// translucent pixel is unknown.
    Scale,
    /// The pixel's value itself (0…100; anything else unknown).
    Raw,
}

/// `negate` as map files write it: `0`/`1` or `false`/`true`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
enum Flag {
    Bool(bool),
    Int(i64),
}

/// The fields of a `map_server` YAML file.
///
/// ```yaml
/// image: ward.pgm            # relative to the YAML file
/// resolution: 0.05           # m a cell
/// origin: [0.0, 0.0, 0.0]    # the lower-left cell's corner in `map`: x m, y m, yaw rad
/// negate: 0                  # 1: white is occupied
/// occupied_thresh: 0.65      # occupancy probability above which a cell is occupied
/// free_thresh: 0.196         # and below which it is free
/// mode: trinary              # optional: trinary, scale or raw
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapMeta {
    /// The image file (PGM or PNG), relative to the YAML file's directory.
    pub image: String,
    /// Side of a cell, m (> 0).
    pub resolution: f64,
    /// The pose of the image's lower-left corner in the map frame:
    /// `[x_m, y_m, yaw_rad]`.
    pub origin: [f64; 3],
    #[serde(default = "no", deserialize_with = "flag")]
    negate: Flag,
    /// Occupancy probability `p` above which a cell is occupied (0…1,
    /// default 0.65 as `map_saver` writes).
    #[serde(default = "occupied_default")]
    pub occupied_thresh: f64,
    /// Occupancy probability below which a cell is free (0…1, below
    /// `occupied_thresh`; default 0.196, so that `map_saver`'s grey 205
    /// for unknown, `p = 50/255 = 0.196`, reads unknown).
    #[serde(default = "free_default")]
    pub free_thresh: f64,
    /// How pixels become values.
    #[serde(default)]
    pub mode: MapMode,
}

/// `negate`, with a message that names it.
fn flag<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Flag, D::Error> {
    Flag::deserialize(d).map_err(|_| serde::de::Error::custom("negate: want 0, 1, true or false"))
}

fn no() -> Flag {
    Flag::Int(0)
}
fn occupied_default() -> f64 {
    0.65
}
fn free_default() -> f64 {
    0.196
}

impl MapMeta {
    /// Reads and checks a map YAML; `source_name` (the file's name) is
    /// in every message.
    pub fn from_yaml(text: &str, source_name: &str) -> Result<Self, MapError> {
        let meta: MapMeta = serde_norway::from_str(text).map_err(|e| MapError::File {
            path: source_name.into(),
            message: e.to_string(),
        })?;
        meta.validate(source_name)?;
        Ok(meta)
    }

    /// A meta for a grid made in memory (trinary, the default thresholds).
    pub fn new(image: &str, resolution: f64, origin: [f64; 3]) -> Self {
        Self {
            image: image.into(),
            resolution,
            origin,
            negate: no(),
            occupied_thresh: occupied_default(),
            free_thresh: free_default(),
            mode: MapMode::Trinary,
        }
    }

    /// Whether white means occupied (`negate: 1`).
    pub fn negate(&self) -> bool {
        matches!(self.negate, Flag::Bool(true) | Flag::Int(1))
    }

    /// Checks every field by name.
    pub fn validate(&self, source_name: &str) -> Result<(), MapError> {
        let bad = |f: &str, m: String| Err(field(source_name, f, m));
        if self.image.trim().is_empty() {
            return bad("image", "is empty".into());
        }
        if !(self.resolution.is_finite() && self.resolution >= 1e-3 && self.resolution <= 10.0) {
            return bad(
                "resolution",
                format!("{} is not within 0.001…10 m a cell", self.resolution),
            );
        }
        if let Some(i) = self.origin.iter().position(|v| !v.is_finite()) {
            return bad(&format!("origin[{i}]"), "is not a finite number".into());
        }
        if let Flag::Int(n) = self.negate {
            if n != 0 && n != 1 {
                return bad("negate", format!("{n} is neither 0 nor 1"));
            }
        }
        for (f, v) in [
            ("occupied_thresh", self.occupied_thresh),
            ("free_thresh", self.free_thresh),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return bad(f, format!("{v} is not within 0…1"));
            }
        }
        if self.free_thresh >= self.occupied_thresh {
            return bad(
                "free_thresh",
                format!(
                    "{} is not below occupied_thresh {}",
                    self.free_thresh, self.occupied_thresh
                ),
            );
        }
        Ok(())
    }

    /// The occupancy value (ROS `nav_msgs/OccupancyGrid`: 0…100, −1
    /// unknown) of a pixel whose shade is `shade` (0…255, the mean of its
    /// colour channels) and alpha `alpha` (0…255), as Nav2's map server
    /// makes it: `p = (255 − shade)/255` (`p = shade/255` with `negate`);
    /// trinary: 100 if `p > occupied_thresh`, 0 if `p < free_thresh`, else
    /// −1; scale: the same, but between the thresholds
    /// `round(99·(p − free)/(occupied − free))`, and −1 for a translucent
    /// pixel; raw: `shade` itself when 0…100, else −1.
    pub fn occupancy_of(&self, shade: u8, alpha: u8) -> i8 {
        if self.mode == MapMode::Raw {
            return if shade <= 100 { shade as i8 } else { -1 };
        }
        let s = f64::from(shade) / 255.0;
        let p = if self.negate() { s } else { 1.0 - s };
        if self.mode == MapMode::Scale && alpha < 255 {
            return -1;
        }
        if p > self.occupied_thresh {
            100
        } else if p < self.free_thresh {
            0
        } else if self.mode == MapMode::Scale {
            let r = (p - self.free_thresh) / (self.occupied_thresh - self.free_thresh);
            (99.0 * r).round().clamp(0.0, 99.0) as i8
        } else {
            -1
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WARD: &str = "image: ward.pgm\nresolution: 0.05\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

    #[test]
    fn a_map_saver_file_is_read() {
        let m = MapMeta::from_yaml(WARD, "ward.yaml").unwrap();
        assert_eq!(m.image, "ward.pgm");
        assert_eq!(m.resolution, 0.05);
        assert_eq!(m.origin, [-1.0, -2.0, 0.0]);
        assert!(!m.negate());
        assert_eq!(m.mode, MapMode::Trinary);
    }

    #[test]
    fn black_is_occupied_white_free_grey_unknown() {
        let m = MapMeta::from_yaml(WARD, "ward.yaml").unwrap();
        assert_eq!(m.occupancy_of(0, 255), 100);
        assert_eq!(m.occupancy_of(254, 255), 0);
        assert_eq!(m.occupancy_of(205, 255), -1);
        let neg = MapMeta::from_yaml(&WARD.replace("negate: 0", "negate: 1"), "w").unwrap();
        assert_eq!(neg.occupancy_of(0, 255), 0);
        assert_eq!(neg.occupancy_of(255, 255), 100);
    }

    #[test]
    fn scale_and_raw_modes() {
        let s = MapMeta::from_yaml(&format!("{WARD}mode: scale\n"), "w").unwrap();
        // p = 128/255 = 0.502: (0.502 − 0.196)/(0.65 − 0.196) · 99 = 66.7.
        assert_eq!(s.occupancy_of(127, 255), 67);
        assert_eq!(s.occupancy_of(0, 100), -1);
        let r = MapMeta::from_yaml(&format!("{WARD}mode: raw\n"), "w").unwrap();
        assert_eq!(r.occupancy_of(42, 255), 42);
        assert_eq!(r.occupancy_of(200, 255), -1);
    }

    #[test]
    fn bad_fields_are_named() {
        for (text, named) in [
            (WARD.replace("0.05", "0"), "resolution"),
            (WARD.replace("0.05", ".nan"), "resolution"),
            (
                WARD.replace("[-1.0, -2.0, 0.0]", "[-1.0, .inf, 0.0]"),
                "origin[1]",
            ),
            (WARD.replace("negate: 0", "negate: 3"), "negate"),
            (WARD.replace("0.196", "0.7"), "free_thresh"),
            (WARD.replace("0.65", "1.5"), "occupied_thresh"),
            (format!("{WARD}colour: red\n"), "colour"),
            (WARD.replace("image: ward.pgm\n", ""), "image"),
            (format!("{WARD}mode: fuzzy\n"), "fuzzy"),
            (
                WARD.replace("negate: 0", "negate: \"0\""),
                "negate: want 0, 1",
            ),
        ] {
            let e = MapMeta::from_yaml(&text, "ward.yaml")
                .unwrap_err()
                .to_string();
            assert!(e.contains("ward.yaml") && e.contains(named), "{named}: {e}");
        }
    }
}
