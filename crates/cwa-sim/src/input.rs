//! Scripted stick input: timed keyframes.

use cwa_control::StickInput;
use serde::{Deserialize, Serialize};

/// One keyframe: from `t_s` on, the stick reads `(fx, fy)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    /// Time, seconds from the start.
    pub t_s: f64,
    /// Forward stick value (force units; ±`fx_max` is full scale).
    pub fx: f64,
    /// Sideways stick value, positive to the left.
    pub fy: f64,
}

/// How values between keyframes are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Interpolation {
    /// Each keyframe is held until the next (piecewise constant).
    #[default]
    Hold,
    /// Straight lines between keyframes (piecewise linear).
    Linear,
}

/// A stick script. Before the first keyframe the stick is neutral; after
/// the last it holds the last value.
#[derive(Debug, Clone, PartialEq)]
pub struct StickScript {
    keyframes: Vec<Keyframe>,
    interpolation: Interpolation,
}

impl StickScript {
    /// Makes a script from keyframes sorted by strictly increasing `t_s`
    /// (checked by the scenario's validation).
    pub fn new(keyframes: Vec<Keyframe>, interpolation: Interpolation) -> Self {
        Self {
            keyframes,
            interpolation,
        }
    }

    /// The stick at time `t_s`.
    pub fn at(&self, t_s: f64) -> StickInput {
        let k = &self.keyframes;
        let idx = k.partition_point(|f| f.t_s <= t_s);
        if idx == 0 {
            return StickInput::default();
        }
        let a = k[idx - 1];
        match (self.interpolation, k.get(idx)) {
            (Interpolation::Linear, Some(b)) => {
                let w = (t_s - a.t_s) / (b.t_s - a.t_s);
                StickInput::new(a.fx + w * (b.fx - a.fx), a.fy + w * (b.fy - a.fy))
            }
            _ => StickInput::new(a.fx, a.fy),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hold_and_linear() {
        let frames = vec![
            Keyframe {
                t_s: 1.0,
                fx: 10.0,
                fy: 0.0,
            },
            Keyframe {
                t_s: 3.0,
                fx: 0.0,
                fy: 4.0,
            },
        ];
        let hold = StickScript::new(frames.clone(), Interpolation::Hold);
        assert_eq!(hold.at(0.5), StickInput::default());
        assert_eq!(hold.at(1.0), StickInput::new(10.0, 0.0));
        assert_eq!(hold.at(2.9), StickInput::new(10.0, 0.0));
        assert_eq!(hold.at(9.0), StickInput::new(0.0, 4.0));
        let lin = StickScript::new(frames, Interpolation::Linear);
        assert_eq!(lin.at(2.0), StickInput::new(5.0, 2.0));
        assert_eq!(lin.at(5.0), StickInput::new(0.0, 4.0));
    }
}
