//! `report.md`: the run's tables (like Tables 5.1–5.4) and figures.

use crate::analysis::stats::Analysis;
use crate::files::trials_table::METRICS;
use crate::run::metrics::Outcome;
use cwa_study::stats::{Tail, VarType};
use serde::Deserialize;
use std::fmt::Write as _;

/// What the report reads from `manifest.json` (a virtual run's or a
/// person's filed trials'); every field may be missing, and a file that
/// is not such JSON reads as all missing.
#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct ManifestHead {
    /// The protocol file as given.
    protocol_file: Option<String>,
    /// The protocol's name and description.
    protocol: ProtocolHead,
    /// How many subjects.
    subjects: Option<u64>,
    /// The run's seed.
    seed: Option<u64>,
    /// `cwa` and its version.
    program: Option<String>,
}

/// The protocol's part of [`ManifestHead`].
#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct ProtocolHead {
    /// The protocol's name.
    name: Option<String>,
    /// What it studies.
    description: Option<String>,
}

impl ManifestHead {
    /// Reads `manifest.json` text.
    fn parse(text: &str) -> Self {
        serde_json::from_str(text).unwrap_or_default()
    }
}

/// A number of the manifest as JSON writes it: `null` when missing.
fn json_number(v: Option<u64>) -> String {
    v.map_or_else(|| "null".to_string(), |v| v.to_string())
}

/// The heading of `metric`'s section, with where the thesis has it.
fn title_of(metric: &str) -> &'static str {
    match metric {
        "travel_time_s" => "Travel time, s (3.8.5)",
        "parallel_move" => "Parallel joystick move, N (3.8.5, Fig. 3.30)",
        "normal_move" => "Normal joystick move, N (3.8.5, Fig. 3.31)",
        "min_distance_m" => "Shortest distance, m (Tables 5.1, 5.2)",
        "collided" => "Collision rate (0/1 per trial)",
        "contact" => "Contact with the measured obstacle (0/1 per trial)",
        "target_unreached" => "Target-unreached rate (0/1 per trial)",
        "oscillations" => "Number of oscillations (Table 5.3)",
        "danger_time_s" => "Time in the danger state, s",
        _ => "",
    }
}

/// A p-value: 4 decimals, or 2 significant digits below 10⁻⁴.
fn pval(p: f64) -> String {
    if p < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}

/// A statistic: 4 decimals (non-finite values as Rust writes them).
fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        v.to_string()
    }
}

/// The SD comparisons of Tables 5.1–5.2: MATLAB's `vartest2` (the F-test),
/// both tails and the one-sided test in the direction observed.
fn sd_tests(out: &mut String, a: &Analysis, metric: &str) {
    use cwa_study::stats::Summary;
    use cwa_study::vartest::vartest2;
    let _ = writeln!(
        out,
        "SDs compared (the thesis compares them in 5.5.2–5.5.3): MATLAB's `vartest2`, the F-test.\n"
    );
    let _ = writeln!(
        out,
        "| test | SD a | SD b | F | p (both tails) | one-sided | p |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|");
    for (i, ca) in a.conditions.iter().enumerate() {
        for cb in &a.conditions[i + 1..] {
            let (Ok(sa), Ok(sb)) = (
                Summary::of(&a.values(metric, ca), "a"),
                Summary::of(&a.values(metric, cb), "b"),
            ) else {
                continue;
            };
            let (side, tail) = if sa.sd < sb.sd {
                (format!("SD {ca} < SD {cb}"), Tail::Left)
            } else {
                (format!("SD {ca} > SD {cb}"), Tail::Right)
            };
            match (
                vartest2(sa, sb, Tail::Both, 0.05),
                vartest2(sa, sb, tail, 0.05),
            ) {
                (Ok(b), Ok(o)) => {
                    let _ = writeln!(
                        out,
                        "| {ca} vs {cb} | {} | {} | {:.4} | {} | {side} | {} |",
                        num(sa.sd),
                        num(sb.sd),
                        b.f,
                        pval(b.p),
                        pval(o.p)
                    );
                }
                (Err(e), _) | (_, Err(e)) => {
                    let _ = writeln!(
                        out,
                        "| {ca} vs {cb} | {} | {} | – | undefined: {e} | – | – |",
                        num(sa.sd),
                        num(sb.sd)
                    );
                }
            }
        }
    }
    out.push('\n');
}

/// The report's Markdown: what was run (from `manifest.json`), the
/// outcome counts, one table per metric (mean, SD, min, max per
/// condition), the pairwise t-tests (MATLAB's `ttest2`, equal variance,
/// both tails and the one-sided test in the direction observed, as Table
/// 5.4) and the figures.
pub fn report_md(a: &Analysis, figures: &[String], manifest: &str) -> String {
    let mut out = String::new();
    write_head(&mut out, &ManifestHead::parse(manifest), a.trials.len());
    write_outcomes(&mut out, a);
    for metric in METRICS {
        let _ = writeln!(out, "## {}\n", title_of(metric));
        write_stats(&mut out, a, metric);
        write_ttests(&mut out, a, metric);
        if metric == "min_distance_m" {
            sd_tests(&mut out, a, metric);
        }
    }
    let _ = writeln!(
        out,
        "Tests: MATLAB's `ttest2` with equal variances (the pooled test, MATLAB's default); every \
         tail and the Welch test are in `ttests.csv`. Sample SDs use n − 1.\n"
    );
    write_figures(&mut out, figures);
    out
}

/// The title, the protocol's description, what was run and how the
/// trials were driven.
fn write_head(out: &mut String, m: &ManifestHead, trials: usize) {
    let name = m.protocol.name.as_deref().unwrap_or("experiment");
    let _ = writeln!(out, "# {name}: report\n");
    if let Some(d) = &m.protocol.description {
        let _ = writeln!(out, "{d}.\n");
    }
    let _ = writeln!(
        out,
        "- protocol file: `{}`\n- subjects: {}, trials: {}, seed: {}\n- program: {}\n",
        m.protocol_file.as_deref().unwrap_or("?"),
        json_number(m.subjects),
        trials,
        json_number(m.seed),
        m.program.as_deref().unwrap_or("?")
    );
    let _ = writeln!(
        out,
        "The trials were driven by virtual drivers (`cwa experiment run`): seeded models of a \
         user with a reaction time, motor noise, a preferred speed, an intent and a perception \
         that depends on the condition. They are a model for piloting a study and its analysis, \
         not a claim about people; a finding here is only as present as the model's assumptions \
         put it there. Trials filed by `cwa experiment serve` were driven by a person.\n"
    );
}

/// The outcome counts per condition.
fn write_outcomes(out: &mut String, a: &Analysis) {
    let _ = writeln!(out, "## Outcomes\n");
    let _ = writeln!(
        out,
        "| Condition | trials | success | target unreached | collision |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|");
    for c in &a.conditions {
        let t: Vec<_> = a.trials.iter().filter(|t| &t.condition == c).collect();
        let count = |o: Outcome| t.iter().filter(|t| t.outcome == o).count();
        let _ = writeln!(
            out,
            "| {c} | {} | {} | {} | {} |",
            t.len(),
            count(Outcome::Success),
            count(Outcome::TargetUnreached),
            count(Outcome::Collision)
        );
    }
    out.push('\n');
}

/// `metric`'s mean, SD, min and max per condition.
fn write_stats(out: &mut String, a: &Analysis, metric: &str) {
    let _ = writeln!(out, "| Type | n | Mean | SD | Min | Max |");
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    for c in &a.conditions {
        if let Some(s) = a.stat(metric, c) {
            let _ = writeln!(
                out,
                "| {c} | {} | {} | {} | {} | {} |",
                s.n,
                num(s.mean),
                s.sd.map_or("–".into(), num),
                num(s.min),
                num(s.max)
            );
        }
    }
    out.push('\n');
}

/// `metric`'s pairwise t-tests with equal variances: both tails and the
/// one-sided test in the direction observed (Table 5.4).
fn write_ttests(out: &mut String, a: &Analysis, metric: &str) {
    let _ = writeln!(
        out,
        "| test | mean a | mean b | t | df | p (both tails) | one-sided | p |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
    for (i, ca) in a.conditions.iter().enumerate() {
        for cb in &a.conditions[i + 1..] {
            write_ttest(out, a, metric, ca, cb);
        }
    }
    out.push('\n');
}

/// The t-test row of `metric`, condition `ca` against `cb` (none when
/// either has no stats line).
fn write_ttest(out: &mut String, a: &Analysis, metric: &str, ca: &str, cb: &str) {
    let (Some(sa), Some(sb)) = (a.stat(metric, ca), a.stat(metric, cb)) else {
        return;
    };
    let both = a.ttest(metric, ca, cb, Tail::Both, VarType::Equal);
    let (side, tail) = if sa.mean < sb.mean {
        (format!("{ca} < {cb}"), Tail::Left)
    } else {
        (format!("{ca} > {cb}"), Tail::Right)
    };
    let one = a.ttest(metric, ca, cb, tail, VarType::Equal);
    match (both.map(|t| &t.result), one.map(|t| &t.result)) {
        (Some(Ok(b)), Some(Ok(o))) => {
            let _ = writeln!(
                out,
                "| {ca} vs {cb} | {} | {} | {:.4} | {} | {} | {side} | {} |",
                num(sa.mean),
                num(sb.mean),
                b.t,
                num(b.df),
                pval(b.p),
                pval(o.p)
            );
        }
        (Some(Err(e)), _) | (_, Some(Err(e))) => {
            let _ = writeln!(
                out,
                "| {ca} vs {cb} | {} | {} | – | – | undefined: {e} | – | – |",
                num(sa.mean),
                num(sb.mean)
            );
        }
        _ => {}
    }
}

/// The figures, and why the trajectory grids are missing if they are.
fn write_figures(out: &mut String, figures: &[String]) {
    let _ = writeln!(out, "## Figures\n");
    if !figures.iter().any(|f| f.starts_with("trajectories-")) {
        let _ = writeln!(
            out,
            "No trajectory grids: the run has no traces (`cwa experiment run --no-traces`).\n"
        );
    }
    for f in figures {
        let _ = writeln!(out, "![{f}]({f})\n");
    }
}
