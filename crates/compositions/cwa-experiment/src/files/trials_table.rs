//! `trials.csv`, one row per trial: its header, its rows ([`TrialRow`]),
//! reading ([`parse_trials`]) and writing ([`trials_csv_of`]). A virtual
//! run ([`crate::run::runner`]) and a person's filed trials ([`crate::files::filing`])
//! write it; the analysis ([`crate::analysis::stats`]) reads it.

use crate::error::ExperimentError;
use crate::run::metrics::Outcome;
use crate::run::protocol::Protocol;
use crate::run::trial::TrialResult;
use std::fmt::Write as _;

/// The header of `trials.csv`.
pub const TRIALS_HEADER: &str = "protocol,condition,subject,trial,seed,travel_time_s,parallel_move,normal_move,min_distance_m,collided,contact,target_unreached,oscillations,danger_time_s,outcome,cycles";

/// The metrics of `trials.csv` that are analysed, in column order.
pub const METRICS: [&str; 9] = [
    "travel_time_s",
    "parallel_move",
    "normal_move",
    "min_distance_m",
    "collided",
    "contact",
    "target_unreached",
    "oscillations",
    "danger_time_s",
];

/// One row of `trials.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRow {
    /// The protocol's name.
    pub protocol: String,
    /// The condition's name.
    pub condition: String,
    /// The subject, from 1.
    pub subject: u32,
    /// The trial's number in its condition, from 1.
    pub trial: u32,
    /// The trial's seed.
    pub seed: u64,
    /// The metrics in [`METRICS`] order.
    pub values: [f64; 9],
    /// The outcome.
    pub outcome: Outcome,
    /// The control cycles measured (the trial's rows in its trace).
    pub cycles: u64,
}

impl TrialRow {
    /// The row of one simulated or filed trial.
    pub fn from_result(protocol: &Protocol, r: &TrialResult) -> Self {
        let m = &r.metrics;
        Self {
            protocol: protocol.file.name.clone(),
            condition: protocol
                .conditions()
                .get(r.planned.condition)
                .map_or("?".into(), |c| c.name.clone()),
            subject: r.planned.subject,
            trial: r.planned.trial,
            seed: r.seed,
            values: [
                m.travel_time_s,
                m.parallel_move,
                m.normal_move,
                m.min_distance_m,
                f64::from(u8::from(m.collided)),
                f64::from(u8::from(m.contact)),
                f64::from(u8::from(m.target_unreached)),
                f64::from(m.oscillations),
                m.danger_time_s,
            ],
            outcome: m.outcome,
            cycles: r.cycles,
        }
    }

    /// Its `trials.csv` line (with the newline; numbers in Rust's shortest
    /// round-trip form, flags and counts as integers).
    pub fn write_csv(&self, out: &mut String) {
        let _ = write!(
            out,
            "{},{},{},{},{}",
            self.protocol, self.condition, self.subject, self.trial, self.seed
        );
        for v in self.values {
            let _ = write!(out, ",{v}");
        }
        let _ = writeln!(out, ",{},{}", self.outcome.as_str(), self.cycles);
    }

    /// The value of `metric` (a [`METRICS`] name).
    pub fn value(&self, metric: &str) -> Option<f64> {
        METRICS
            .iter()
            .position(|m| *m == metric)
            .map(|i| self.values[i])
    }
}

/// Reads `trials.csv` text; errors name the line and column.
pub fn parse_trials(text: &str, file: &str) -> Result<Vec<TrialRow>, ExperimentError> {
    let bad = |line: usize, message: String| ExperimentError::Data {
        file: file.to_string(),
        line,
        message,
    };
    let mut lines = text.lines();
    match lines.next() {
        Some(h) if h.trim_end() == TRIALS_HEADER => {}
        Some(h) => {
            return Err(bad(
                1,
                format!("the header is not trials.csv's: expected {TRIALS_HEADER:?}, got {h:?}"),
            ))
        }
        None => return Err(bad(0, "the file is empty".into())),
    }
    let mut out = Vec::new();
    for (i, line) in lines.enumerate() {
        let n = i + 2;
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 16 {
            return Err(bad(n, format!("expected 16 columns, got {}", f.len())));
        }
        let int = |k: usize, what: &str| -> Result<u64, ExperimentError> {
            f[k].parse::<u64>()
                .map_err(|_| bad(n, format!("{what}: {:?} is not a whole number", f[k])))
        };
        let mut values = [0.0; 9];
        for (j, name) in METRICS.iter().enumerate() {
            let v: f64 = f[5 + j]
                .parse()
                .map_err(|_| bad(n, format!("{name}: {:?} is not a number", f[5 + j])))?;
            if v.is_nan() {
                return Err(bad(n, format!("{name}: NaN")));
            }
            values[j] = v;
        }
        let outcome = Outcome::parse(f[14]).ok_or_else(|| {
            bad(
                n,
                format!(
                    "outcome: {:?} is not success, target-unreached or collision",
                    f[14]
                ),
            )
        })?;
        let subject =
            u32::try_from(int(2, "subject")?).map_err(|_| bad(n, "subject: too large".into()))?;
        let trial =
            u32::try_from(int(3, "trial")?).map_err(|_| bad(n, "trial: too large".into()))?;
        out.push(TrialRow {
            protocol: f[0].to_string(),
            condition: f[1].to_string(),
            subject,
            trial,
            seed: int(4, "seed")?,
            values,
            outcome,
            cycles: int(15, "cycles")?,
        });
    }
    if out.is_empty() {
        return Err(bad(0, "no trials".into()));
    }
    Ok(out)
}

/// The text of `trials.csv`: the header, then `rows` in order.
pub fn trials_csv_of(rows: &[TrialRow]) -> String {
    let mut out = String::with_capacity(rows.len() * 120 + 200);
    out.push_str(TRIALS_HEADER);
    out.push('\n');
    for r in rows {
        r.write_csv(&mut out);
    }
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A trial row whose shortest distance (and travel time) is set by `d`.
    pub(crate) fn row(
        condition: &str,
        subject: u32,
        trial: u32,
        d: f64,
        outcome: Outcome,
    ) -> TrialRow {
        TrialRow {
            protocol: "p".into(),
            condition: condition.into(),
            subject,
            trial,
            seed: 7,
            values: [10.0 + d, 1.5, 0.25, d, 0.0, 0.0, 0.0, 2.0, 0.5],
            outcome,
            cycles: 1000,
        }
    }

    #[test]
    fn trials_csv_round_trips_and_bad_lines_are_named() {
        let rows = vec![
            row("A", 1, 1, 0.125, Outcome::Success),
            row("B", 1, 1, 0.0, Outcome::Collision),
        ];
        let text = trials_csv_of(&rows);
        assert!(
            text.contains("p,A,1,1,7,10.125,1.5,0.25,0.125,0,0,0,2,0.5,success,1000\n"),
            "{text}"
        );
        assert_eq!(parse_trials(&text, "t.csv").unwrap(), rows);
        let bad = text.replace("0.125,0,0,0", "x,0,0,0");
        let e = parse_trials(&bad, "t.csv").unwrap_err().to_string();
        assert!(e.starts_with("t.csv:2: min_distance_m"), "{e}");
        let e = parse_trials("a,b\n", "t.csv").unwrap_err().to_string();
        assert!(e.contains("t.csv:1"), "{e}");
        let e = parse_trials(&text.replace("success", "win"), "t.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("outcome"), "{e}");
    }
}
