//! Seeds: every subject and trial gets its own, derived from the run's
//! seed by SplitMix64's finaliser, so a trial's draws do not depend on
//! which thread runs it or in what order (`--jobs` changes nothing).

/// SplitMix64's output function (Steele, Lea & Flood 2014).
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of subject `subject` (from 1) of a run seeded `seed`.
pub fn subject_seed(seed: u64, subject: u32) -> u64 {
    mix(mix(seed) ^ u64::from(subject))
}

/// The seed of one trial: the subject's seed, the condition's index and
/// the trial's number.
pub fn trial_seed(seed: u64, subject: u32, condition: usize, trial: u32) -> u64 {
    mix(mix(subject_seed(seed, subject) ^ ((condition as u64) << 32)) ^ u64::from(trial))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_differ_between_subjects_conditions_and_trials() {
        let mut all = std::collections::HashSet::new();
        for s in 1..=20 {
            assert!(all.insert(subject_seed(7, s)));
            for c in 0..4 {
                for t in 1..=5 {
                    assert!(all.insert(trial_seed(7, s, c, t)));
                }
            }
        }
        assert_ne!(subject_seed(1, 1), subject_seed(2, 1));
        // SplitMix64 of 0 (the first output of the generator seeded 0).
        assert_eq!(mix(0), 0xE220_A839_7B1D_CDAF);
    }
}
