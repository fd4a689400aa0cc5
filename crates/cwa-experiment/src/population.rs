//! The virtual subjects' population: each parameter of the driver model
//! ([`crate::virtual_driver`]) is drawn per subject from a seeded, clipped
//! normal distribution `clamp(N(mean, sd²), min, max)`.
//!
//! The defaults are plausible magnitudes for an able-bodied adult at a
//! powered-wheelchair joystick, chosen for piloting a study, not fitted to
//! the thesis's subjects: a virtual driver is a model for trying a
//! protocol and its analysis before people drive it, not a claim about
//! people.

use crate::error::{protocol_err, ExperimentError};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// `clamp(N(mean, sd²), min, max)`; `sd = 0` gives `mean` for everyone.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Standard deviation between subjects (≥ 0).
    pub sd: f64,
    /// Smallest value drawn.
    pub min: f64,
    /// Largest value drawn.
    pub max: f64,
}

impl Spread {
    const fn new(mean: f64, sd: f64, min: f64, max: f64) -> Self {
        Self { mean, sd, min, max }
    }

    fn validate(&self, file: &str, key: &str) -> Result<(), ExperimentError> {
        let finite = [self.mean, self.sd, self.min, self.max]
            .iter()
            .all(|v| v.is_finite());
        if !finite
            || self.sd < 0.0
            || self.min > self.max
            || !(self.min..=self.max).contains(&self.mean)
        {
            return Err(protocol_err(
                file,
                key,
                format!(
                    "needs finite mean, sd ≥ 0 and min ≤ mean ≤ max, got mean {}, sd {}, min {}, max {}",
                    self.mean, self.sd, self.min, self.max
                ),
            ));
        }
        Ok(())
    }

    /// One draw.
    pub fn draw(&self, rng: &mut ChaCha8Rng) -> f64 {
        let x = match Normal::new(self.mean, self.sd) {
            Ok(n) if self.sd > 0.0 => n.sample(rng),
            _ => self.mean,
        };
        x.clamp(self.min, self.max)
    }
}

macro_rules! population {
    ($( $(#[$doc:meta])* $name:ident = ($mean:expr, $sd:expr, $min:expr, $max:expr), )*) => {
        /// The population the subjects are drawn from (the protocol's
        /// `[driver]` table overrides any of it). Each field is a
        /// [`Spread`]; the units are in the names.
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct Population {
            $( $(#[$doc])* pub $name: Spread, )*
        }

        impl Default for Population {
            fn default() -> Self {
                Self { $( $name: Spread::new($mean, $sd, $min, $max), )* }
            }
        }

        /// One virtual subject's parameters, drawn from a [`Population`].
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        pub struct SubjectParams {
            $( $(#[$doc])* pub $name: f64, )*
        }

        impl Population {
            /// Checks every spread; errors name `driver.FIELD`.
            pub fn validate(&self, file: &str) -> Result<(), ExperimentError> {
                $( self.$name.validate(file, concat!("driver.", stringify!($name)))?; )*
                Ok(())
            }

            /// Draws one subject, field by field in declaration order.
            pub fn draw(&self, rng: &mut ChaCha8Rng) -> SubjectParams {
                SubjectParams { $( $name: self.$name.draw(rng), )* }
            }
        }
    };
}

population! {
    /// Delay from a cue to the hand's response, s.
    reaction_time_s = (0.25, 0.05, 0.1, 0.6),
    /// Motor noise on each stick axis: the standard deviation of an
    /// Ornstein–Uhlenbeck process (time constant `motor_noise_tau_s`), as a
    /// fraction of full stick.
    motor_noise = (0.04, 0.015, 0.0, 0.2),
    /// Correlation time of the motor noise, s.
    motor_noise_tau_s = (0.4, 0.1, 0.1, 1.5),
    /// Drop of the motor noise per trial already driven (practice):
    /// the noise of trial `k` (1-based) is scaled by `exp(−learning·(k − 1))`.
    learning = (0.08, 0.04, 0.0, 0.4),
    /// Preferred forward stick, as a fraction of full stick.
    preferred_speed = (0.6, 0.1, 0.3, 1.0),
    /// Without vision the subject drives slower: the preferred speed is
    /// scaled by this.
    blind_speed_factor = (0.7, 0.1, 0.4, 1.0),
    /// How far the feedback force moves the hand when it is felt, stick
    /// units (N) per N of force: the hand yields to the force.
    compliance = (0.5, 0.2, 0.0, 2.0),
    /// Error of seen positions (obstacle, own position against it), m:
    /// a per-trial bias drawn with this SD.
    vision_sd_m = (0.05, 0.02, 0.0, 0.3),
    /// Error of a remembered obstacle position (told before the trial, not
    /// seen), m: a per-trial bias drawn with this SD along and across the path.
    memory_sd_m = (0.35, 0.1, 0.0, 1.5),
    /// Relative error of the sense of one's own motion without vision
    /// (dead reckoning of distance and turn): a per-trial scale error with
    /// this SD.
    odometry_sd = (0.15, 0.05, 0.0, 0.5),
    /// Relative error of the subject's sense of the chair's braking
    /// distance: a per-trial scale error with this SD.
    braking_sd = (0.2, 0.05, 0.0, 0.6),
    /// Case 1: the feedback force, N, at which a subject who feels it
    /// takes the wall to be near and lets go.
    stop_force_n = (0.7, 0.25, 0.2, 2.4),
    /// Case 1: the gap, m, between the front border and the wall the
    /// subject aims to stop at.
    stop_gap_m = (0.2, 0.07, 0.02, 0.6),
    /// Case 2: the clearance, m, the subject wants between the footprint
    /// and the obstacle while passing it.
    clearance_aim_m = (0.3, 0.1, 0.05, 0.8),
    /// Case 2: how far ahead of the obstacle, m, the subject begins to
    /// move aside.
    avoid_lead_m = (2.5, 0.5, 1.0, 5.0),
    /// With force feedback, the sideways push per N of felt force beyond
    /// the restoring force the subject expects for its own offset
    /// (`−P·ê`): the reaction to an obstacle felt on the stick, stick units
    /// per N.
    ff_reaction = (1.5, 0.4, 0.0, 4.0),
    /// Sideways correction per metre of lateral error, stick units per m.
    lateral_gain_per_m = (25.0, 6.0, 5.0, 60.0),
    /// Free Mode: look-ahead distance of the subject's steering, m.
    lookahead_m = (0.9, 0.15, 0.5, 2.0),
    /// Free Mode: how much the subject slows for a heading error; the
    /// speed is scaled by `max(0.3, 1 − caution·|α|)` for the angle `α`
    /// to the look-ahead point, rad.
    caution_per_rad = (1.2, 0.3, 0.0, 3.0),
}

impl SubjectParams {
    /// The per-trial errors of this subject's perception, drawn from `rng`:
    /// biases of seen and remembered positions, odometry and braking scale
    /// errors.
    pub fn trial_errors(&self, rng: &mut ChaCha8Rng) -> TrialErrors {
        let mut n = |sd: f64| -> f64 {
            if sd > 0.0 {
                let z: f64 = rng.sample(rand_distr::StandardNormal);
                z * sd
            } else {
                0.0
            }
        };
        TrialErrors {
            vision_along_m: n(self.vision_sd_m),
            vision_across_m: n(self.vision_sd_m),
            memory_along_m: n(self.memory_sd_m),
            memory_across_m: n(self.memory_sd_m * 0.5),
            odometry_scale: 1.0 + n(self.odometry_sd).clamp(-0.6, 0.6),
            turn_scale: 1.0 + n(self.odometry_sd).clamp(-0.6, 0.6),
            braking_scale: 1.0 + n(self.braking_sd).clamp(-0.6, 0.6),
            calibration_scale: 1.0 + n(0.15).clamp(-0.5, 0.5),
        }
    }
}

/// One trial's perception errors (see [`SubjectParams::trial_errors`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrialErrors {
    /// Seen obstacle position, bias along the path, m.
    pub vision_along_m: f64,
    /// Seen obstacle position, bias across the path, m.
    pub vision_across_m: f64,
    /// Remembered obstacle position, bias along the path, m.
    pub memory_along_m: f64,
    /// Remembered obstacle position, bias across the path (half the SD), m.
    pub memory_across_m: f64,
    /// Dead-reckoned distance over true distance.
    pub odometry_scale: f64,
    /// Dead-reckoned turn over true turn.
    pub turn_scale: f64,
    /// Estimated braking distance over true braking distance.
    pub braking_scale: f64,
    /// Estimated sideways push needed for an offset over the true one
    /// (SD 0.15): the subject's calibration of the Elastic Mode's spring.
    pub calibration_scale: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn draws_stay_in_range_and_repeat_with_the_seed() {
        let pop = Population::default();
        pop.validate("default").unwrap();
        let mut a = ChaCha8Rng::seed_from_u64(5);
        let mut b = ChaCha8Rng::seed_from_u64(5);
        let mut rts = Vec::new();
        for _ in 0..2000 {
            let s = pop.draw(&mut a);
            assert_eq!(s, pop.draw(&mut b));
            assert!((0.1..=0.6).contains(&s.reaction_time_s));
            assert!((0.3..=1.0).contains(&s.preferred_speed));
            rts.push(s.reaction_time_s);
        }
        // The clipped normal's mean is the mean (symmetric, barely clipped).
        let m = rts.iter().sum::<f64>() / rts.len() as f64;
        assert!((m - 0.25).abs() < 0.005, "{m}");
    }

    #[test]
    fn no_spread_gives_the_mean_and_bad_spreads_are_named() {
        let mut pop = Population {
            compliance: Spread::new(0.7, 0.0, 0.0, 2.0),
            ..Population::default()
        };
        let mut r = ChaCha8Rng::seed_from_u64(1);
        assert_eq!(pop.draw(&mut r).compliance, 0.7);
        pop.lookahead_m = Spread::new(1.0, -0.1, 0.5, 2.0);
        let e = pop.validate("f").unwrap_err().to_string();
        assert!(e.contains("driver.lookahead_m"), "{e}");
        pop.lookahead_m = Spread::new(f64::NAN, 0.1, 0.5, 2.0);
        assert!(pop.validate("f").is_err());
    }
}
