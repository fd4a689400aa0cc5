//! The virtual subjects' population: each parameter of the driver model
//! ([`crate::driver::virtual_driver`]) is drawn per subject from a seeded, clipped
//! normal distribution `clamp(N(mean, sd²), min, max)`.
//!
//! The defaults are plausible magnitudes for an able-bodied adult at a
//! powered-wheelchair joystick, chosen for piloting a study, not fitted to
//! the thesis's subjects: a virtual driver is a model for trying a
//! protocol and its analysis before people drive it, not a claim about
//! people.

use crate::error::{protocol_err, ExperimentError};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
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

    /// One draw, `clamp(mean + sd·z, min, max)` with `z ~ N(0, 1)`. The
    /// normal number is drawn even when `sd = 0`, so that every subject
    /// draws the same count of random numbers whatever the overrides: fixing
    /// one parameter changes no other parameter of any subject.
    pub fn draw(&self, rng: &mut ChaCha8Rng) -> f64 {
        let z: f64 = StandardNormal.sample(rng);
        (self.mean + self.sd * z).clamp(self.min, self.max)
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

            /// Checks that every parameter of `s` lies in this population's
            /// `[min, max]`; the error names the field.
            pub fn check(&self, s: &SubjectParams) -> Result<(), String> {
                $(
                    let v = s.$name;
                    if !(v.is_finite() && (self.$name.min..=self.$name.max).contains(&v)) {
                        return Err(format!(
                            "{} = {v} is outside {}–{}",
                            stringify!($name), self.$name.min, self.$name.max
                        ));
                    }
                )*
                Ok(())
            }

            /// The subject with every parameter at its mean.
            pub fn means(&self) -> SubjectParams {
                SubjectParams { $( $name: self.$name.mean, )* }
            }

            /// Draws one subject, field by field in declaration order.
            pub fn draw(&self, rng: &mut ChaCha8Rng) -> SubjectParams {
                SubjectParams { $( $name: self.$name.draw(rng), )* }
            }
        }
    };
}

population! {
    /// Delay from what the subject perceives to the hand's response, s:
    /// the policy acts on the percept of `reaction_time_s` ago.
    reaction_time_s = (0.25, 0.05, 0.1, 0.6),
    /// Motor noise on each stick axis: the standard deviation of an
    /// Ornstein–Uhlenbeck process (time constant `motor_noise_tau_s`), as a
    /// fraction of full stick.
    motor_noise = (0.04, 0.015, 0.0, 0.2),
    /// Correlation time of the motor noise, s.
    motor_noise_tau_s = (0.4, 0.1, 0.1, 1.5),
    /// Drop of the motor noise per trial already driven (practice):
    /// the noise of the subject's `k`-th trial (1-based, over all
    /// conditions, in the order driven) is scaled by `exp(−learning·(k − 1))`.
    learning = (0.08, 0.04, 0.0, 0.4),
    /// Preferred forward stick, as a fraction of full stick.
    preferred_speed = (0.6, 0.1, 0.3, 1.0),
    /// How much the subject discounts what it does for its uncertainty
    /// about where it is: its speed and its steering corrections are
    /// scaled by `1 / (1 + σ_pos / uncertainty_scale_m)` for the SD
    /// `σ_pos` of its own position estimate, m.
    uncertainty_scale_m = (2.0, 0.5, 0.3, 6.0),
    /// How far the felt force moves the hand, stick units (N) per N of
    /// force: the hand yields to the force on the stick.
    compliance = (0.5, 0.2, 0.0, 2.0),
    /// Error of seen positions (obstacle, own position against it), m:
    /// a per-trial bias drawn with this SD.
    vision_sd_m = (0.05, 0.02, 0.0, 0.3),
    /// Error of a remembered obstacle position (told before the trial), m:
    /// a per-trial bias drawn with this SD along and across the path.
    memory_sd_m = (0.35, 0.1, 0.0, 1.5),
    /// Relative error of the sense of one's own motion (dead reckoning of
    /// distance and turn): a per-trial scale error with this SD.
    odometry_sd = (0.15, 0.05, 0.0, 0.5),
    /// Relative error of the subject's sense of the chair's braking
    /// distance: a per-trial scale error with this SD.
    braking_sd = (0.2, 0.05, 0.0, 0.6),
    /// Relative error of force perception (Weber fraction): a per-trial
    /// scale error of the felt force with this SD, and the SD the subject
    /// gives its reading of a distance from a force.
    force_weber = (0.15, 0.05, 0.02, 0.5),
    /// The subject's caution: the number of SDs of its own uncertainty it
    /// keeps in hand when stopping short of a wall or passing an obstacle.
    caution_sd = (0.5, 0.3, 0.0, 2.0),
    /// Case 1: the gap, m, between the front border and the wall the
    /// subject aims to stop at.
    stop_gap_m = (0.2, 0.07, 0.02, 0.6),
    /// Case 2: the clearance, m, the subject wants between the footprint
    /// and the obstacle while passing it.
    clearance_aim_m = (0.3, 0.1, 0.05, 0.8),
    /// Case 2: how far ahead of the obstacle, m, the subject begins to
    /// move aside.
    avoid_lead_m = (2.5, 0.5, 1.0, 5.0),
    /// The sideways push per N of felt force that the subject's model of
    /// the spring does not explain (an obstacle felt on the stick), stick
    /// units per N.
    ff_reaction = (1.5, 0.4, 0.0, 4.0),
    /// Sideways correction per metre of perceived lateral error, stick
    /// units per m.
    lateral_gain_per_m = (25.0, 6.0, 5.0, 60.0),
    /// Damping of the sideways correction: the push against the perceived
    /// lateral rate is `lateral_gain_per_m · lateral_damping_s · ė`, s.
    lateral_damping_s = (0.3, 0.1, 0.0, 1.2),
    /// Look-ahead distance of the subject's steering towards the route, m.
    lookahead_m = (0.9, 0.15, 0.5, 2.0),
    /// How much the subject slows for a heading error; the speed is scaled
    /// by `max(0.3, 1 − caution·|α|)` for the angle `α` to the look-ahead
    /// point, per rad.
    caution_per_rad = (1.2, 0.3, 0.0, 3.0),
}

impl SubjectParams {
    /// The per-trial errors of this subject's perception, drawn from `rng`:
    /// biases of seen and remembered positions, odometry, braking, spring
    /// calibration and force scale errors.
    pub fn trial_errors(&self, rng: &mut ChaCha8Rng) -> TrialErrors {
        // Every error is drawn whatever its SD (see [`Spread::draw`]).
        let mut n = |sd: f64| -> f64 {
            let z: f64 = StandardNormal.sample(rng);
            z * sd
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
            force_scale: 1.0 + n(self.force_weber).clamp(-0.6, 0.6),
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
    /// Felt force over the force on the stick (SD `force_weber`).
    pub force_scale: f64,
}

impl TrialErrors {
    /// No error: biases 0, scales 1 (what a replay assumes when the trial's
    /// errors are unknown, [`crate::driver::fit`]).
    pub const NONE: TrialErrors = TrialErrors {
        vision_along_m: 0.0,
        vision_across_m: 0.0,
        memory_along_m: 0.0,
        memory_across_m: 0.0,
        odometry_scale: 1.0,
        turn_scale: 1.0,
        braking_scale: 1.0,
        calibration_scale: 1.0,
        force_scale: 1.0,
    };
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
    fn fixing_one_parameter_changes_no_other_parameter_of_any_subject() {
        let free = Population::default();
        let fixed = Population {
            compliance: Spread::new(0.7, 0.0, 0.0, 2.0),
            ..Population::default()
        };
        let (mut a, mut b) = (ChaCha8Rng::seed_from_u64(9), ChaCha8Rng::seed_from_u64(9));
        for _ in 0..50 {
            let (x, mut y) = (free.draw(&mut a), fixed.draw(&mut b));
            assert_eq!(y.compliance, 0.7);
            y.compliance = x.compliance;
            assert_eq!(x, y, "only the fixed parameter differs");
            // The trial errors too draw every number whatever their SDs.
            let mut z = x;
            z.memory_sd_m = 0.0;
            let (ex, ez) = (
                x.trial_errors(&mut a.clone()),
                z.trial_errors(&mut a.clone()),
            );
            assert_eq!(ez.memory_along_m, 0.0);
            assert_eq!(
                (ex.odometry_scale, ex.force_scale),
                (ez.odometry_scale, ez.force_scale)
            );
        }
    }

    #[test]
    fn a_subject_outside_the_ranges_is_refused_naming_the_field() {
        let pop = Population::default();
        let mut s = pop.means();
        assert_eq!(pop.check(&s), Ok(()));
        s.uncertainty_scale_m = 0.0;
        let e = pop.check(&s).unwrap_err();
        assert!(
            e.starts_with("uncertainty_scale_m = 0 is outside 0.3"),
            "{e}"
        );
        s.uncertainty_scale_m = f64::NAN;
        assert!(pop.check(&s).is_err());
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
