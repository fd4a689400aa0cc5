//! Serde helpers: angles are radians inside and degrees in files, and an
//! optional limit is switched off by writing 0.

use serde::{Deserialize, Deserializer, Serializer};

/// `f64` radians inside, degrees in files.
pub mod degrees {
    use super::*;

    /// Writes radians as degrees.
    pub fn serialize<S: Serializer>(rad: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(rad.to_degrees())
    }

    /// Reads degrees as radians.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(f64::deserialize(d)?.to_radians())
    }
}

/// `Option<f64>` radians inside, degrees in files; 0 (or absent) is `None`.
pub mod degrees_or_off {
    use super::*;

    /// Writes `Some(rad)` as degrees; `None` as 0.
    pub fn serialize<S: Serializer>(rad: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(rad.map_or(0.0, f64::to_degrees))
    }

    /// Reads degrees; 0 is `None`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        let deg = f64::deserialize(d)?;
        Ok((deg != 0.0).then(|| deg.to_radians()))
    }
}

/// `Option<f64>` in its own unit; 0 (or absent) is `None`.
pub mod value_or_off {
    use super::*;

    /// Writes `None` as 0.
    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(v.unwrap_or(0.0))
    }

    /// Reads a value; 0 is `None`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        let v = f64::deserialize(d)?;
        Ok((v != 0.0).then_some(v))
    }
}

/// `Option<u32>`; 0 (or absent) is `None`.
pub mod count_or_off {
    use super::*;

    /// Writes `None` as 0.
    pub fn serialize<S: Serializer>(v: &Option<u32>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u32(v.unwrap_or(0))
    }

    /// Reads a count; 0 is `None`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
        let v = u32::deserialize(d)?;
        Ok((v != 0).then_some(v))
    }
}
