//! Scripted stick input: timed keyframes. The one keyframe type of the
//! project: a scenario's `[input]` (`cwa sim`), a joystick script
//! (`cwa joystick --input script:FILE`) and ROS 2's scripted Joy all hold
//! [`Keyframe`]s and read them with [`value_at`], checked by
//! [`check_keyframes`].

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

    /// The stick at time `t_s` (see [`value_at`]).
    pub fn at(&self, t_s: f64) -> StickInput {
        value_at(&self.keyframes, self.interpolation, t_s)
    }
}

/// The stick at time `t_s` of keyframes sorted by strictly increasing
/// time: neutral before the first; with [`Interpolation::Hold`] the last
/// keyframe at or before `t_s`, with [`Interpolation::Linear`]
/// `a + (t − t_a)/(t_b − t_a)·(b − a)` between keyframes `a` and `b`; the
/// last value after the last keyframe.
pub fn value_at(keyframes: &[Keyframe], interpolation: Interpolation, t_s: f64) -> StickInput {
    let k = keyframes;
    let idx = k.partition_point(|f| f.t_s <= t_s);
    if idx == 0 {
        return StickInput::default();
    }
    let a = k[idx - 1];
    match (interpolation, k.get(idx)) {
        (Interpolation::Linear, Some(b)) => {
            let w = (t_s - a.t_s) / (b.t_s - a.t_s);
            StickInput::new(a.fx + w * (b.fx - a.fx), a.fy + w * (b.fy - a.fy))
        }
        _ => StickInput::new(a.fx, a.fy),
    }
}

/// A keyframe that cannot be played: which one, which field, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("keyframes[{index}].{field}: {message}")]
pub struct KeyframeError {
    /// Its index, from 0.
    pub index: usize,
    /// `t_s`, `fx` or `fy`.
    pub field: &'static str,
    /// What is wrong.
    pub message: String,
}

/// Checks keyframes: times finite in `[0, max_t_s]` s and strictly
/// increasing, stick values finite in `[−max_stick, max_stick]`.
pub fn check_keyframes(
    keyframes: &[Keyframe],
    max_t_s: f64,
    max_stick: f64,
) -> Result<(), KeyframeError> {
    let mut last_t = f64::NEG_INFINITY;
    for (index, k) in keyframes.iter().enumerate() {
        for (field, v, lo, hi, unit) in [
            ("t_s", k.t_s, 0.0, max_t_s, " s"),
            ("fx", k.fx, -max_stick, max_stick, ""),
            ("fy", k.fy, -max_stick, max_stick, ""),
        ] {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(KeyframeError {
                    index,
                    field,
                    message: format!("must be a finite number in [{lo}, {hi}]{unit}, got {v}"),
                });
            }
        }
        if k.t_s <= last_t {
            return Err(KeyframeError {
                index,
                field: "t_s",
                message: format!("times must increase strictly; {} follows {last_t}", k.t_s),
            });
        }
        last_t = k.t_s;
    }
    Ok(())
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

    #[test]
    fn keyframes_out_of_order_or_not_finite_are_named() {
        let k = |t_s, fx| Keyframe { t_s, fx, fy: 0.0 };
        assert!(check_keyframes(&[k(0.0, 1.0), k(1.0, -1.0)], 10.0, 2.0).is_ok());
        let e = check_keyframes(&[k(1.0, 0.0), k(1.0, 0.0)], 10.0, 2.0).unwrap_err();
        assert_eq!((e.index, e.field), (1, "t_s"));
        let e = check_keyframes(&[k(0.0, f64::NAN)], 10.0, 2.0).unwrap_err();
        assert_eq!((e.index, e.field), (0, "fx"));
        let e = check_keyframes(&[k(11.0, 0.0)], 10.0, 2.0).unwrap_err();
        assert!(e.to_string().starts_with("keyframes[0].t_s: "), "{e}");
    }
}
