//! `cwa experiment analyze DIR`: the statistics of a run's `trials.csv`
//! (`stats.csv`, `ttests.csv`), its figures and `report.md`.
//!
//! - `stats.csv`: `metric,condition,n,mean,sd,min,max` for each metric
//!   (named by its `trials.csv` column; `collided` and `target_unreached`
//!   as 0/1, so their mean is the rate) and condition; `sd` is the sample
//!   SD with `n − 1` (MATLAB's `std`, [`Summary::of`]), empty for `n = 1`
//!   or a value that is not finite.
//! - `ttests.csv`: `metric,condition_a,condition_b,tail,variance,t,df,p`:
//!   MATLAB's `ttest2(a, b)` ([`cwa_study::stats::ttest2`]) for every
//!   metric and every pair of conditions `a` before `b` in the protocol's
//!   order, each tail (`both`, `left`: mean a < mean b, `right`) and each
//!   variance (`equal`: pooled, `unequal`: Welch). Where `t` is undefined
//!   (both samples constant, or fewer than 2 trials), `t`, `df` and `p`
//!   are empty and the report says why.

use crate::error::{io_err, ExperimentError};
use crate::metrics::Outcome;
use crate::run::{SceneFile, TRIALS_HEADER};
use cwa_study::stats::{ttest2, StatsError, Summary, Tail, VarType};
use std::fmt::Write as _;
use std::path::Path;

/// The metrics of `trials.csv` that are analysed, in column order.
pub const METRICS: [&str; 8] = [
    "travel_time_s",
    "parallel_move",
    "normal_move",
    "min_distance_m",
    "collided",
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
    pub values: [f64; 8],
    /// The outcome.
    pub outcome: Outcome,
}

impl TrialRow {
    /// The row of one simulated or filed trial.
    pub fn from_result(protocol: &crate::Protocol, r: &crate::trial::TrialResult) -> Self {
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
                f64::from(u8::from(m.target_unreached)),
                f64::from(m.oscillations),
                m.danger_time_s,
            ],
            outcome: m.outcome,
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
        let _ = writeln!(out, ",{}", self.outcome.as_str());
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
        if f.len() != 14 {
            return Err(bad(n, format!("expected 14 columns, got {}", f.len())));
        }
        let int = |k: usize, what: &str| -> Result<u64, ExperimentError> {
            f[k].parse::<u64>()
                .map_err(|_| bad(n, format!("{what}: {:?} is not a whole number", f[k])))
        };
        let mut values = [0.0; 8];
        for (j, name) in METRICS.iter().enumerate() {
            let v: f64 = f[5 + j]
                .parse()
                .map_err(|_| bad(n, format!("{name}: {:?} is not a number", f[5 + j])))?;
            if v.is_nan() {
                return Err(bad(n, format!("{name}: NaN")));
            }
            values[j] = v;
        }
        let outcome = Outcome::parse(f[13]).ok_or_else(|| {
            bad(
                n,
                format!(
                    "outcome: {:?} is not success, target-unreached or collision",
                    f[13]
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

/// One line of `stats.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct StatLine {
    /// The metric.
    pub metric: &'static str,
    /// The condition.
    pub condition: String,
    /// Trials.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample SD (`n − 1`); `None` for one trial or a non-finite value.
    pub sd: Option<f64>,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

/// One line of `ttests.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct TTestLine {
    /// The metric.
    pub metric: &'static str,
    /// First sample's condition.
    pub a: String,
    /// Second sample's condition.
    pub b: String,
    /// The tail.
    pub tail: Tail,
    /// The variance assumption.
    pub variance: VarType,
    /// The test, or why it is undefined.
    pub result: Result<cwa_study::stats::TTest, StatsError>,
}

/// The analysis of a run.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// The conditions in order (the scene's order; any others after, in
    /// order of appearance).
    pub conditions: Vec<String>,
    /// The trials.
    pub trials: Vec<TrialRow>,
    /// Per metric and condition.
    pub stats: Vec<StatLine>,
    /// Per metric, pair, tail and variance.
    pub ttests: Vec<TTestLine>,
}

impl Analysis {
    /// The values of `metric` in `condition`, in file order.
    pub fn values(&self, metric: &str, condition: &str) -> Vec<f64> {
        self.trials
            .iter()
            .filter(|t| t.condition == condition)
            .filter_map(|t| t.value(metric))
            .collect()
    }

    /// The stats line of `metric` in `condition`.
    pub fn stat(&self, metric: &str, condition: &str) -> Option<&StatLine> {
        self.stats
            .iter()
            .find(|s| s.metric == metric && s.condition == condition)
    }

    /// The t-test of `metric`, `a` against `b`.
    pub fn ttest(
        &self,
        metric: &str,
        a: &str,
        b: &str,
        tail: Tail,
        var: VarType,
    ) -> Option<&TTestLine> {
        self.ttests.iter().find(|t| {
            t.metric == metric && t.a == a && t.b == b && t.tail == tail && t.variance == var
        })
    }
}

/// The statistics of `trials`, conditions in `order` first.
pub fn analyse(trials: Vec<TrialRow>, order: &[String]) -> Analysis {
    let mut conditions: Vec<String> = order
        .iter()
        .filter(|c| trials.iter().any(|t| &t.condition == *c))
        .cloned()
        .collect();
    for t in &trials {
        if !conditions.contains(&t.condition) {
            conditions.push(t.condition.clone());
        }
    }
    let mut a = Analysis {
        conditions,
        trials,
        stats: Vec::new(),
        ttests: Vec::new(),
    };
    for metric in METRICS {
        // Each condition's sample summary (MATLAB's mean and std), made
        // once for its stats line and every t-test it enters.
        let mut summaries = Vec::with_capacity(a.conditions.len());
        for c in &a.conditions {
            let v = a.values(metric, c);
            let summary = Summary::of(&v, "the sample");
            a.stats.push(StatLine {
                metric,
                condition: c.clone(),
                n: v.len(),
                mean: summary
                    .as_ref()
                    .map_or_else(|_| v.iter().sum::<f64>() / v.len() as f64, |s| s.mean),
                sd: summary.as_ref().ok().map(|s| s.sd),
                min: v.iter().copied().fold(f64::INFINITY, f64::min),
                max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            });
            summaries.push(summary);
        }
        for (i, ca) in a.conditions.iter().enumerate() {
            for (j, cb) in a.conditions.iter().enumerate().skip(i + 1) {
                let (sa, sb) = (&summaries[i], &summaries[j]);
                for tail in [Tail::Both, Tail::Left, Tail::Right] {
                    for variance in [VarType::Equal, VarType::Unequal] {
                        let result = match (sa, sb) {
                            (Ok(x), Ok(y)) => ttest2(*x, *y, tail, variance, 0.05),
                            (Err(e), _) | (_, Err(e)) => Err(e.clone()),
                        };
                        a.ttests.push(TTestLine {
                            metric,
                            a: ca.clone(),
                            b: cb.clone(),
                            tail,
                            variance,
                            result,
                        });
                    }
                }
            }
        }
    }
    a
}

fn word_tail(t: Tail) -> &'static str {
    match t {
        Tail::Both => "both",
        Tail::Left => "left",
        Tail::Right => "right",
    }
}

fn word_var(v: VarType) -> &'static str {
    match v {
        VarType::Equal => "equal",
        VarType::Unequal => "unequal",
    }
}

/// `stats.csv`.
pub fn stats_csv(a: &Analysis) -> String {
    let mut out = String::from("metric,condition,n,mean,sd,min,max\n");
    for s in &a.stats {
        let sd = s.sd.map_or(String::new(), |v| v.to_string());
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{}",
            s.metric, s.condition, s.n, s.mean, sd, s.min, s.max
        );
    }
    out
}

/// `ttests.csv`.
pub fn ttests_csv(a: &Analysis) -> String {
    let mut out = String::from("metric,condition_a,condition_b,tail,variance,t,df,p\n");
    for t in &a.ttests {
        let (tt, df, p) = match &t.result {
            Ok(r) => (r.t.to_string(), r.df.to_string(), r.p.to_string()),
            Err(_) => (String::new(), String::new(), String::new()),
        };
        let _ = writeln!(
            out,
            "{},{},{},{},{},{tt},{df},{p}",
            t.metric,
            t.a,
            t.b,
            word_tail(t.tail),
            word_var(t.variance)
        );
    }
    out
}

/// What `analyze` wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The analysis.
    pub analysis: Analysis,
    /// The figure files (names inside the directory).
    pub figures: Vec<String>,
}

/// Reads `dir/trials.csv` (and `dir/scene.json`, `dir/trials/` for the
/// figures) and writes `stats.csv`, `ttests.csv`, the figures and
/// `report.md` into `dir`, each atomically.
pub fn analyze_dir(dir: &Path) -> Result<Written, ExperimentError> {
    let trials_path = dir.join("trials.csv");
    let text = cwa_sim::files::read_text(&trials_path)?;
    let trials = parse_trials(&text, &trials_path.display().to_string())?;
    let scene_path = dir.join("scene.json");
    let scene: SceneFile = {
        let t = cwa_sim::files::read_text(&scene_path)?;
        serde_json::from_str(&t).map_err(|e| ExperimentError::Data {
            file: scene_path.display().to_string(),
            line: e.line(),
            message: e.to_string(),
        })?
    };
    let analysis = analyse(trials, &scene.conditions);
    cwa_sim::files::write_atomic(&dir.join("stats.csv"), stats_csv(&analysis).as_bytes())?;
    cwa_sim::files::write_atomic(&dir.join("ttests.csv"), ttests_csv(&analysis).as_bytes())?;
    let figures = crate::figures::draw_all(dir, &analysis, &scene)?;
    let manifest = std::fs::read_to_string(dir.join("manifest.json"))
        .map_err(io_err(&dir.join("manifest.json")))?;
    let report = crate::report::report_md(&analysis, &figures, &manifest);
    cwa_sim::files::write_atomic(&dir.join("report.md"), report.as_bytes())?;
    Ok(Written { analysis, figures })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(condition: &str, subject: u32, trial: u32, d: f64, outcome: Outcome) -> TrialRow {
        TrialRow {
            protocol: "p".into(),
            condition: condition.into(),
            subject,
            trial,
            seed: 7,
            values: [10.0 + d, 1.5, 0.25, d, 0.0, 0.0, 2.0, 0.5],
            outcome,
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
            text.contains("p,A,1,1,7,10.125,1.5,0.25,0.125,0,0,2,0.5,success\n"),
            "{text}"
        );
        assert_eq!(parse_trials(&text, "t.csv").unwrap(), rows);
        let bad = text.replace("0.125,0,0", "x,0,0");
        let e = parse_trials(&bad, "t.csv").unwrap_err().to_string();
        assert!(e.starts_with("t.csv:2: min_distance_m"), "{e}");
        let e = parse_trials("a,b\n", "t.csv").unwrap_err().to_string();
        assert!(e.contains("t.csv:1"), "{e}");
        let e = parse_trials(&text.replace("success", "win"), "t.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("outcome"), "{e}");
    }

    #[test]
    fn stats_are_mean_sample_sd_min_max_by_hand() {
        // A: d = 1, 2, 4 → mean 7/3, SD √(((−4/3)² + (−1/3)² + (5/3)²)/2) = √(7/3).
        let rows = vec![
            row("A", 1, 1, 1.0, Outcome::Success),
            row("A", 1, 2, 2.0, Outcome::Success),
            row("A", 2, 1, 4.0, Outcome::Success),
            row("B", 1, 1, 3.0, Outcome::Success),
            row("B", 2, 1, 3.0, Outcome::Success),
        ];
        let a = analyse(rows, &["B".into(), "A".into()]);
        assert_eq!(a.conditions, ["B", "A"]);
        let s = a.stat("min_distance_m", "A").unwrap();
        assert_eq!(s.n, 3);
        assert!((s.mean - 7.0 / 3.0).abs() < 1e-12);
        assert!((s.sd.unwrap() - (7.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!((s.min, s.max), (1.0, 4.0));
        // B is constant in every metric and A is constant in all but two:
        // those t-tests are undefined and their cells empty.
        let csv = ttests_csv(&a);
        assert!(csv.contains("parallel_move,B,A,both,equal,,,\n"), "{csv}");
        let t = a
            .ttest("min_distance_m", "B", "A", Tail::Both, VarType::Equal)
            .unwrap();
        let r = t.result.as_ref().unwrap();
        // Pooled: s_p² = (0 + 2·7/3)/3, t = (3 − 7/3)/√(s_p²(1/2 + 1/3)).
        let sp2: f64 = 2.0 * 7.0 / 3.0 / 3.0;
        let t_hand = (3.0 - 7.0 / 3.0) / (sp2 * (0.5 + 1.0 / 3.0)).sqrt();
        assert!((r.t - t_hand).abs() < 1e-12 && r.df == 3.0);
        let stats = stats_csv(&a);
        assert!(
            stats.starts_with("metric,condition,n,mean,sd,min,max\ntravel_time_s,B,2,13,0,13,13\n"),
            "{stats}"
        );
    }
}
