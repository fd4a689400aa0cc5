//! A run's summary checked against its scenario's `[expect]`: the
//! sentences of what it fails (`cwa sim --check`, the scenario tests).

use crate::summary::Summary;
use cwa_scenario::Expectations;

impl Summary {
    /// The expectations of `expect` (a scenario's `[expect]`) this run
    /// fails, as readable sentences (empty if all hold). A run with no
    /// step fails every expectation: there is nothing to check.
    pub fn failures(&self, expect: &Expectations) -> Vec<String> {
        if self.steps == 0 {
            return vec!["the run has no step: nothing to check".to_string()];
        }
        let mut f = Failures::default();
        f.flag(
            "reached_end",
            self.reached_end,
            expect.reached_end,
            String::new,
        );
        f.below(
            "|final_lateral_error_m|",
            self.final_lateral_error_m.abs(),
            expect.final_abs_lateral_error_m_below,
            4,
        );
        let max_lateral = self.max_abs_lateral_error_m;
        f.below(
            "max_abs_lateral_error_m",
            max_lateral,
            expect.max_abs_lateral_error_m_below,
            4,
        );
        f.above(
            "max_abs_lateral_error_m",
            max_lateral,
            expect.max_abs_lateral_error_m_above,
            4,
        );
        f.at_least(
            "singular_steps",
            self.singular_steps,
            expect.singular_steps_at_least,
        );
        f.at_most(
            "singular_steps",
            self.singular_steps,
            expect.singular_steps_at_most,
        );
        f.at_most(
            "singular_entries",
            self.singular_entries,
            expect.singular_entries_at_most,
        );
        f.danger(self.danger_steps, expect.danger);
        f.above(
            "backward_distance_m",
            self.backward_distance_m,
            expect.backward_distance_m_above,
            3,
        );
        f.within(
            "final_lateral_error_m",
            self.final_lateral_error_m,
            expect.final_lateral_error_m_between,
        );
        f.flag("collided", self.collided, expect.collided, || {
            self.first_collision_t_s
                .map_or(String::new(), |t| format!(", first at {t:.2} s"))
        });
        f.some_above(
            "min_clearance_m",
            self.min_clearance_m,
            expect.min_clearance_m_above,
        );
        f.some_below(
            "final_front_to_target_m",
            self.final_front_to_target_m,
            expect.final_front_to_target_m_below,
        );
        if self.invalid_steps > 0 {
            f.0.push(format!("{} steps had invalid input", self.invalid_steps));
        }
        f.0
    }
}

/// The sentences of the expectations a summary fails, in the order they
/// are checked. Each check does nothing when its expectation is not set.
#[derive(Debug, Default)]
struct Failures(Vec<String>);

impl Failures {
    /// `name` is `value`, expected `want`; `detail` is appended to the
    /// sentence.
    fn flag(
        &mut self,
        name: &str,
        value: bool,
        want: Option<bool>,
        detail: impl FnOnce() -> String,
    ) {
        if let Some(want) = want {
            if value != want {
                self.0
                    .push(format!("{name} is {value} (expected {want}){}", detail()));
            }
        }
    }

    /// `value` (shown with `decimals`) must be below `bound`.
    fn below(&mut self, name: &str, value: f64, bound: Option<f64>, decimals: usize) {
        if let Some(b) = bound {
            if value >= b {
                self.0
                    .push(format!("{name} = {value:.decimals$} is not below {b}"));
            }
        }
    }

    /// `value` (shown with `decimals`) must be above `bound`.
    fn above(&mut self, name: &str, value: f64, bound: Option<f64>, decimals: usize) {
        if let Some(b) = bound {
            if value <= b {
                self.0
                    .push(format!("{name} = {value:.decimals$} is not above {b}"));
            }
        }
    }

    /// `value` (shown with 4 decimals) must be in `[lo, hi]`.
    fn within(&mut self, name: &str, value: f64, range: Option<[f64; 2]>) {
        if let Some([lo, hi]) = range {
            if !(lo..=hi).contains(&value) {
                self.0
                    .push(format!("{name} = {value:.4} is not in [{lo}, {hi}]"));
            }
        }
    }

    /// Whether the chair was in danger (it was for `danger_steps` steps)
    /// must be `want`.
    fn danger(&mut self, danger_steps: u64, want: Option<bool>) {
        if let Some(d) = want {
            if (danger_steps > 0) != d {
                self.0.push(format!(
                    "danger = {d} expected, but the chair was in danger for {danger_steps} steps"
                ));
            }
        }
    }

    /// The count `value` must be at least `bound`.
    fn at_least(&mut self, name: &str, value: u64, bound: Option<u64>) {
        if let Some(n) = bound {
            if value < n {
                self.0.push(format!("{name} = {value} is fewer than {n}"));
            }
        }
    }

    /// The count `value` must be at most `bound`.
    fn at_most(&mut self, name: &str, value: u64, bound: Option<u64>) {
        if let Some(n) = bound {
            if value > n {
                self.0.push(format!("{name} = {value} is more than {n}"));
            }
        }
    }

    /// `value` must be there and above `bound`.
    fn some_above(&mut self, name: &str, value: Option<f64>, bound: Option<f64>) {
        if let Some(b) = bound {
            match value {
                Some(m) if m > b => {}
                m => self.0.push(format!("{name} = {m:?} is not above {b}")),
            }
        }
    }

    /// `value` must be there and below `bound`.
    fn some_below(&mut self, name: &str, value: Option<f64>, bound: Option<f64>) {
        if let Some(b) = bound {
            match value {
                Some(d) if d < b => {}
                d => self.0.push(format!("{name} = {d:?} is not below {b}")),
            }
        }
    }
}
