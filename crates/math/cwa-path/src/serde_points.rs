//! Serde readers for points `[x, y]` that refuse anything but exactly two
//! numbers (a `[x, y, z]` is an error, not a silently dropped `z`).

use serde::de::{Deserializer, Error, IgnoredAny, SeqAccess, Visitor};
use serde::Deserialize;
use std::fmt;

/// One point, exactly two numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair(pub [f64; 2]);

impl<'de> Deserialize<'de> for Pair {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Pair;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a point [x, y] of exactly two numbers")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Pair, A::Error> {
                let x: f64 = seq
                    .next_element()?
                    .ok_or_else(|| A::Error::custom("a point is [x, y]; got no x"))?;
                let y: f64 = seq
                    .next_element()?
                    .ok_or_else(|| A::Error::custom("a point is [x, y]; got only one number"))?;
                if seq.next_element::<IgnoredAny>()?.is_some() {
                    return Err(A::Error::custom(
                        "a point is [x, y]: two numbers, got more (no z)",
                    ));
                }
                Ok(Pair([x, y]))
            }
        }
        d.deserialize_seq(V)
    }
}

/// `Vec<[f64; 2]>`, each exactly two numbers.
pub fn vec<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 2]>, D::Error> {
    Ok(Vec::<Pair>::deserialize(d)?
        .into_iter()
        .map(|p| p.0)
        .collect())
}

/// One `[f64; 2]`, exactly two numbers.
pub fn one<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    Ok(Pair::deserialize(d)?.0)
}

/// `Option<[f64; 2]>`, exactly two numbers when present.
pub fn option<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    Ok(Option::<Pair>::deserialize(d)?.map(|p| p.0))
}

#[cfg(test)]
mod tests {
    #[derive(serde::Deserialize, Debug)]
    struct T {
        #[serde(deserialize_with = "super::vec")]
        pts: Vec<[f64; 2]>,
    }

    #[test]
    fn exactly_two_numbers() {
        let t: T = serde_json::from_str(r#"{"pts": [[1, 2], [3.5, -4]]}"#).unwrap();
        assert_eq!(t.pts, vec![[1.0, 2.0], [3.5, -4.0]]);
        for bad in [r#"{"pts": [[1, 2, 3]]}"#, r#"{"pts": [[1]]}"#] {
            let e = serde_json::from_str::<T>(bad).unwrap_err().to_string();
            assert!(e.contains("a point is [x, y]"), "{e}");
        }
    }
}
