//! Identifying a driver from its recorded trials (`cwa experiment fit`):
//! the parameters of the virtual driver's model ([`crate::driver::policy`],
//! [`crate::driver::virtual_driver`]) that best explain the sticks a subject gave.
//!
//! **Method: least squares on the stick, by open-loop replay.** Each
//! recorded trial is replayed through the condition's senses
//! ([`crate::driver::percept::Senses`], with no perception biases: the trial's
//! biases are unknown) to the percepts the subject could have had, cycle by
//! cycle from the recorded pose, speed and stick force; a noise-free mind
//! with candidate parameters `θ` acts on them, and `θ̂` minimises
//! `SSE(θ) = Σ_trials Σ_k ‖stick_k − stick̂_k(θ)‖²` (N², both axes). That
//! is maximum likelihood if the residual is white Gaussian; it is not
//! (the motor noise is an Ornstein–Uhlenbeck process through the hand's
//! lag), which the uncertainties allow for (below).
//!
//! Fitted: `reaction_time_s` (a profile: for each delay from 0.10 to 0.60 s
//! by 0.05 s the others are searched, then round the best ±0.04 s by
//! 0.01 s; the SSE is piecewise constant in the delay, at the cycle's
//! resolution), and `preferred_speed`, `lateral_gain_per_m`,
//! `lateral_damping_s`, `compliance`, `clearance_aim_m`, `avoid_lead_m`,
//! `lookahead_m`, `caution_per_rad` (a bounded coordinate pattern search
//! within the population's ranges, steps halved to 1/128 of the first);
//! then `motor_noise` from the residual: its RMS `r` (N) over full stick,
//! times `√((τ_n + τ_h)/τ_n)` (an OU process of time constant `τ_n`
//! through the hand's first-order lag `τ_h` keeps `τ_n/(τ_n + τ_h)` of its
//! variance). Every other parameter keeps its population mean (`prior`).
//!
//! Uncertainties: for each continuous parameter the curvature of the SSE,
//! `c = (SSE(θ+h) − 2 SSE(θ) + SSE(θ−h))/h²`, gives
//! `SE = √(2 σ̂²/c · n/n_eff)` with `σ̂² = SSE/(n − p)` and the effective
//! sample count `n_eff = n (1 − ρ)/(1 + ρ)` for the residual's lag-one
//! autocorrelation `ρ`. A parameter the data cannot inform (compliance
//! without force on the stick: `c = 0`) has no SE and keeps its prior.
//!
//! A person's replay starts [`LEAD_S`] before the stick first leaves
//! neutral (the session runs before they touch it; their go is their own).
//! Only the rows on time count in `SSE` ([`FitRow::on_time`]: of a live
//! recording, not a cycle the machine delayed nor the settling after it);
//! the model is still stepped through every row.

use crate::driver::percept::{Motion, Percept, Senses};
use crate::driver::policy::Knowledge;
use crate::driver::population::{Population, SubjectParams, TrialErrors};
pub use crate::driver::recordings::{FitRow, RecordedTrial, FIT_COLUMNS};
use crate::driver::virtual_driver::{Mind, HAND_TAU_S};
use crate::error::ExperimentError;
use crate::run::protocol::Protocol;
use crate::run::trial::TrialBench;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How long before the first touch of the stick a person's replay starts, s.
pub const LEAD_S: f64 = 0.6;

/// The parameters the fit estimates, in the order of [`FittedSubject::se`].
pub const FITTED: [&str; 10] = [
    "reaction_time_s",
    "preferred_speed",
    "lateral_gain_per_m",
    "lateral_damping_s",
    "compliance",
    "clearance_aim_m",
    "avoid_lead_m",
    "lookahead_m",
    "caution_per_rad",
    "motor_noise",
];

/// One subject's fitted parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FittedSubject {
    /// The subject's number in the recordings.
    pub subject: u32,
    /// Trials fitted.
    pub trials: usize,
    /// Trials left out: those of conditions without vision (see
    /// [`fit_all`]).
    #[serde(default)]
    pub left_out_blind: usize,
    /// Rows fitted.
    pub rows: usize,
    /// RMS of the stick residual, N.
    pub rms_residual_n: f64,
    /// Every parameter: the fitted ones estimated, the rest the prior's.
    pub params: SubjectParams,
    /// Standard errors of the fitted parameters ([`FITTED`]); absent for a
    /// parameter the data do not inform.
    pub se: BTreeMap<String, f64>,
}

/// `population.toml`: fitted subjects (`cwa experiment run --population`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PopulationFile {
    /// The protocol the recordings were of.
    pub protocol: String,
    /// How the parameters were estimated.
    pub method: String,
    /// The subjects, in the order they run.
    pub subject: Vec<FittedSubject>,
}

impl PopulationFile {
    /// Reads and checks `population.toml` text: at least one subject, every
    /// parameter finite. Errors name `file` and the subject.
    pub fn parse(text: &str, file: &str) -> Result<Self, ExperimentError> {
        let p: Self =
            toml::from_str(text).map_err(|e| crate::error::part_err(file, "(file)", e))?;
        if p.subject.is_empty() {
            return Err(ExperimentError::Parameter {
                name: file.to_string(),
                message: "no [[subject]]".into(),
            });
        }
        for s in &p.subject {
            let v = serde_json::to_value(s.params)
                .map_err(crate::error::encode_err("a subject's parameters"))?;
            let finite = v
                .as_object()
                .is_some_and(|o| o.values().all(|x| x.as_f64().is_some_and(f64::is_finite)));
            if !finite {
                return Err(ExperimentError::Parameter {
                    name: format!("{file}: subject {}", s.subject),
                    message: "every parameter must be a finite number".into(),
                });
            }
        }
        Ok(p)
    }

    /// The subjects' parameters, in order.
    pub fn params(&self) -> Vec<SubjectParams> {
        self.subject.iter().map(|s| s.params).collect()
    }
}

/// A trial made ready for the fit: its percepts (they do not depend on
/// the fitted parameters) and the recorded sticks.
struct Prepared {
    knowledge: Knowledge,
    s0_m: f64,
    trial: u32,
    dt_s: f64,
    t_s: Vec<f64>,
    percepts: Vec<Option<Percept>>,
    force_now: Vec<[f64; 2]>,
    sticks: Vec<[f64; 2]>,
    /// Whether each row's residual counts ([`FitRow::on_time`]).
    counted: Vec<bool>,
}

fn prepare(
    protocol: &Protocol,
    bench: &TrialBench,
    t: &RecordedTrial,
    prior: &SubjectParams,
) -> Result<Prepared, ExperimentError> {
    let (Some(setting), Some(condition)) = (
        bench.setting(t.condition),
        protocol.conditions().get(t.condition),
    ) else {
        return Err(ExperimentError::Parameter {
            name: "condition".into(),
            message: format!("no condition {} in the protocol", t.condition),
        });
    };
    let first_touch = t
        .rows
        .iter()
        .find(|r| r.stick != [0.0, 0.0])
        .map_or(0.0, |r| r.t_s);
    let t_start = t
        .rows
        .first()
        .map_or(0.0, |r| r.t_s)
        .max(first_touch - LEAD_S);
    let rows: Vec<&FitRow> = t.rows.iter().filter(|r| r.t_s >= t_start).collect();
    // The replay steps the senses and the hand one cycle a row: the rows
    // must be every cycle (a thinned trace, `--trace-every K > 1`, is not).
    if let Some(w) = rows
        .windows(2)
        .find(|w| (w[1].t_s - w[0].t_s - setting.dt_s).abs() > 0.25 * setting.dt_s)
    {
        return Err(ExperimentError::Parameter {
            name: format!("subject {} {} trial {}", t.subject, condition.name, t.trial),
            message: format!(
                "rows {:.3} s apart at t = {:.3} s, the cycle is {} s: the fit needs every cycle (a run's traces with --trace-every 1, or a recorded session)",
                w[1].t_s - w[0].t_s,
                w[0].t_s,
                setting.dt_s
            ),
        });
    }
    let start = rows.first().map_or(setting.start, |r| r.pose);
    let errors = TrialErrors::NONE;
    let mut senses = Senses::new(
        condition,
        prior,
        errors,
        setting.world.clone(),
        setting.path.clone(),
        setting.footprint,
        setting.obstacle,
        start,
        setting.dt_s,
    );
    let (mut percepts, mut force_now, mut sticks, mut times) = (vec![], vec![], vec![], vec![]);
    let mut counted = vec![];
    let mut last: Option<Motion> = None;
    for r in rows {
        let t_rel = r.t_s - t_start;
        percepts.push(senses.step(t_rel, r.pose, last));
        force_now.push(senses.force_now());
        let clean = |v: f64| if v.is_finite() { v } else { 0.0 };
        sticks.push([clean(r.stick[0]), clean(r.stick[1])]);
        times.push(t_rel);
        counted.push(r.on_time);
        last = Some(r.motion);
    }
    let s0_m = setting.path.nearest_global(start.position_in_world()).s_m;
    Ok(Prepared {
        knowledge: setting.knowledge(protocol.file.intent, prior, &errors),
        s0_m,
        trial: t.trial,
        dt_s: setting.dt_s,
        t_s: times,
        percepts,
        force_now,
        sticks,
        counted,
    })
}

/// The residuals of `trials` for parameters `s` (noise-free), both axes
/// interleaved.
fn residuals(trials: &[Prepared], s: &SubjectParams) -> Vec<f64> {
    let mut quiet = *s;
    quiet.motor_noise = 0.0;
    let mut out = Vec::new();
    for t in trials {
        let mut mind = Mind::new(t.knowledge.clone(), quiet, t.trial, t.dt_s, 0);
        mind.start_at(t.s0_m);
        for k in 0..t.t_s.len() {
            let st = mind.act(t.t_s[k], t.percepts[k], t.force_now[k]);
            if t.counted[k] {
                out.push(t.sticks[k][0] - st.fx);
                out.push(t.sticks[k][1] - st.fy);
            }
        }
    }
    out
}

fn sse(trials: &[Prepared], s: &SubjectParams) -> f64 {
    residuals(trials, s).iter().map(|r| r * r).sum()
}

/// The continuous fitted parameters: get, set, first step, range.
type Knob = (
    fn(&SubjectParams) -> f64,
    fn(&mut SubjectParams, f64),
    f64,
    (f64, f64),
);

/// A knob of `pop`'s field `$f`, its first step `$step`.
macro_rules! knob {
    ($pop:ident, $f:ident, $step:expr) => {
        (
            |s: &SubjectParams| s.$f,
            |s: &mut SubjectParams, v| s.$f = v,
            $step,
            ($pop.$f.min, $pop.$f.max),
        )
    };
}

fn knobs(pop: &Population) -> [Knob; 8] {
    [
        knob!(pop, preferred_speed, 0.08),
        knob!(pop, lateral_gain_per_m, 8.0),
        knob!(pop, lateral_damping_s, 0.15),
        knob!(pop, compliance, 0.3),
        knob!(pop, clearance_aim_m, 0.1),
        knob!(pop, avoid_lead_m, 0.5),
        knob!(pop, lookahead_m, 0.2),
        knob!(pop, caution_per_rad, 0.4),
    ]
}

fn grid_delay(trials: &[Prepared], s: &mut SubjectParams, from: f64, to: f64, step: f64) {
    let mut best = (f64::INFINITY, s.reaction_time_s);
    let n = ((to - from) / step).round() as usize;
    for i in 0..=n {
        let mut c = *s;
        c.reaction_time_s = from + step * i as f64;
        let e = sse(trials, &c);
        if e < best.0 {
            best = (e, c.reaction_time_s);
        }
    }
    s.reaction_time_s = best.1;
}

fn pattern_search(trials: &[Prepared], s: &mut SubjectParams, knobs: &[Knob; 8], halvings: u32) {
    let mut steps: Vec<f64> = knobs.iter().map(|k| k.2).collect();
    let mut best = sse(trials, s);
    for _ in 0..halvings {
        let mut improved = true;
        while improved {
            improved = false;
            for (i, (get, set, _, (lo, hi))) in knobs.iter().enumerate() {
                for dir in [1.0, -1.0] {
                    let mut c = *s;
                    set(&mut c, (get(s) + dir * steps[i]).clamp(*lo, *hi));
                    let e = sse(trials, &c);
                    if e < best - 1e-9 {
                        best = e;
                        *s = c;
                        improved = true;
                    }
                }
            }
        }
        steps.iter_mut().for_each(|h| *h *= 0.5);
    }
}

/// The search from `prior` within `population`'s ranges: a coarse profile
/// over the delay (the other parameters searched at each), then a fine one
/// round the best.
fn search(
    prepared: &[Prepared],
    prior: &SubjectParams,
    population: &Population,
    knobs: &[Knob; 8],
) -> SubjectParams {
    let mut best: Option<(f64, SubjectParams)> = None;
    for i in 0..=10 {
        let mut c = *prior;
        c.reaction_time_s = (0.10 + 0.05 * f64::from(i)).clamp(
            population.reaction_time_s.min,
            population.reaction_time_s.max,
        );
        pattern_search(prepared, &mut c, knobs, 4);
        let e = sse(prepared, &c);
        if best.is_none_or(|(b, _)| e < b) {
            best = Some((e, c));
        }
    }
    let mut s = best.map_or(*prior, |b| b.1);
    let t0 = s.reaction_time_s;
    let (lo, hi) = (
        population.reaction_time_s.min,
        population.reaction_time_s.max,
    );
    grid_delay(
        prepared,
        &mut s,
        (t0 - 0.04).max(lo),
        (t0 + 0.04).min(hi),
        0.01,
    );
    pattern_search(prepared, &mut s, knobs, 7);
    s
}

/// The standard errors of the delay and the knobs at the fit `s` (sum of
/// squares `best`, residual variance `sigma2`, inflated by `inflate` for
/// correlated residuals), from the sum of squares' curvature: `se =
/// √(2·σ²·inflate / c)`. A parameter without curvature has none; the
/// compliance then falls back to `prior`'s.
fn standard_errors(
    prepared: &[Prepared],
    knobs: &[Knob; 8],
    s: &mut SubjectParams,
    prior: &SubjectParams,
    best: f64,
    sigma2: f64,
    inflate: f64,
) -> BTreeMap<String, f64> {
    let se_of = |c: f64| (c > 1e-9).then(|| (2.0 * sigma2 / c * inflate).sqrt());
    let mut se = BTreeMap::new();
    let fitted = *s;
    let curvature = |set: &dyn Fn(&mut SubjectParams, f64), x: f64, h: f64| {
        let (mut a, mut b) = (fitted, fitted);
        set(&mut a, x + h);
        set(&mut b, x - h);
        (sse(prepared, &a) - 2.0 * best + sse(prepared, &b)) / (h * h)
    };
    if let Some(e) = se_of(curvature(
        &|p, v| p.reaction_time_s = v,
        fitted.reaction_time_s,
        0.02,
    )) {
        se.insert(FITTED[0].to_string(), e);
    }
    for (i, (get, set, step, _)) in knobs.iter().enumerate() {
        let h = step / 16.0;
        if let Some(e) = se_of(curvature(set, get(&fitted), h)) {
            se.insert(FITTED[i + 1].to_string(), e);
        } else if i == 3 {
            s.compliance = prior.compliance;
        }
    }
    se
}

/// Fits one subject's `trials` of `protocol` (see the module docs),
/// starting from `prior` (the population's means); `population` gives the
/// ranges the estimates stay within.
pub fn fit_subject(
    protocol: &Protocol,
    bench: &TrialBench,
    subject: u32,
    trials: &[RecordedTrial],
    prior: &SubjectParams,
    population: &Population,
) -> Result<FittedSubject, ExperimentError> {
    let prepared = trials
        .iter()
        .map(|t| prepare(protocol, bench, t, prior))
        .collect::<Result<Vec<_>, _>>()?;
    let rows: usize = prepared
        .iter()
        .map(|t| t.counted.iter().filter(|c| **c).count())
        .sum();
    if rows < 100 {
        return Err(ExperimentError::Parameter {
            name: format!("subject {subject}"),
            message: format!("{rows} recorded rows: too few to fit (at least 100)"),
        });
    }
    let knobs = knobs(population);
    let mut s = search(&prepared, prior, population, &knobs);

    let res = residuals(&prepared, &s);
    let n = res.len() as f64;
    let best: f64 = res.iter().map(|r| r * r).sum();
    let rms = (best / n).sqrt();
    let rho = {
        let num: f64 = res.windows(3).map(|w| w[0] * w[2]).sum();
        (num / best.max(1e-12)).clamp(0.0, 0.99)
    };
    let inflate = (1.0 + rho) / (1.0 - rho);
    let sigma2 = best / (n - FITTED.len() as f64).max(1.0);
    let mut se = standard_errors(&prepared, &knobs, &mut s, prior, best, sigma2, inflate);
    let stick = bench.setting(0).map_or(10.0, |st| {
        st.params.stick.fx_max.max(st.params.stick.fy_max)
    });
    let tau_n = s.motor_noise_tau_s.max(1e-3);
    s.motor_noise = (rms / stick * ((tau_n + HAND_TAU_S) / tau_n).sqrt())
        .clamp(population.motor_noise.min, population.motor_noise.max);
    se.insert(
        FITTED[9].to_string(),
        s.motor_noise / (2.0 * n / inflate).sqrt(),
    );
    s.reaction_time_s = s.reaction_time_s.max(0.0);
    Ok(FittedSubject {
        subject,
        trials: trials.len(),
        rows,
        rms_residual_n: rms,
        params: s,
        se,
        left_out_blind: 0,
    })
}

/// Fits every subject of `trials` (grouped by subject, in order) with the
/// protocol's population's means as the prior. Trials of conditions
/// without vision are left out (and counted): the replay gives the senses
/// no perception errors, and a blind trial's dead-reckoning errors grow
/// with the distance driven, so its replayed percepts are not the
/// subject's (with a blind driver's true parameters the replay's residual
/// was 3.6 N RMS against 0.3–0.4 N with vision). A subject with no trial
/// with vision is refused.
pub fn fit_all(
    protocol: &Protocol,
    trials: &[RecordedTrial],
) -> Result<PopulationFile, ExperimentError> {
    let bench = TrialBench::new(protocol, None)?;
    let pop = protocol.file.driver;
    let prior = pop.means();
    let mut by: BTreeMap<u32, (Vec<RecordedTrial>, usize)> = BTreeMap::new();
    for t in trials {
        let e = by.entry(t.subject).or_default();
        let seeing = protocol
            .conditions()
            .get(t.condition)
            .is_some_and(|c| c.vision);
        if seeing {
            e.0.push(t.clone());
        } else {
            e.1 += 1;
        }
    }
    let mut subject = Vec::new();
    for (s, (ts, blind)) in &by {
        if ts.is_empty() {
            return Err(ExperimentError::Parameter {
                name: format!("subject {s}"),
                message: format!(
                    "{blind} recorded trials, none in a condition with vision: the fit replays what the subject saw (a blind trial's dead-reckoning errors are unknown)"
                ),
            });
        }
        let mut f = fit_subject(protocol, &bench, *s, ts, &prior, &pop)?;
        f.left_out_blind = *blind;
        subject.push(f);
    }
    Ok(PopulationFile {
        protocol: protocol.file.name.clone(),
        method: "least squares on the stick by open-loop replay (cwa experiment fit)".into(),
        subject,
    })
}

/// The RMS stick residual, N, of `trials` replayed with parameters `s`
/// (noise-free): how well a parameter set explains recorded trials.
pub fn rms_residual(
    protocol: &Protocol,
    bench: &TrialBench,
    trials: &[RecordedTrial],
    s: &SubjectParams,
) -> Result<f64, ExperimentError> {
    let prepared = trials
        .iter()
        .map(|t| prepare(protocol, bench, t, s))
        .collect::<Result<Vec<_>, _>>()?;
    let r = residuals(&prepared, s);
    Ok((r.iter().map(|x| x * x).sum::<f64>() / r.len().max(1) as f64).sqrt())
}

/// `cwa experiment fit`: loads the recorded trials under `paths`
/// ([`crate::driver::recordings::load_recordings`]), fits every subject and writes
/// `out` (`population.toml`, atomically). Returns what was written.
pub fn fit_into(
    protocol: &Protocol,
    paths: &[std::path::PathBuf],
    out: &std::path::Path,
) -> Result<PopulationFile, ExperimentError> {
    let trials = crate::driver::recordings::load_recordings(protocol, paths)?;
    let fitted = fit_all(protocol, &trials)?;
    let text =
        toml::to_string(&fitted).map_err(crate::error::encode_err("the fitted population"))?;
    let head = format!(
        "# Drivers fitted by cwa {} from {} recorded trials of {}: {}.\n# Run them: cwa experiment run PROTOCOL --population {}\n",
        env!("CARGO_PKG_VERSION"),
        trials.len(),
        protocol.file.name,
        fitted.method,
        out.display()
    );
    cwa_scenario::files::write_atomic(out, format!("{head}{text}").as_bytes())?;
    Ok(fitted)
}

/// Gives `protocol` the subjects of the population file `file`
/// (`cwa experiment run --population`); returns how many.
pub fn use_population(
    protocol: &mut Protocol,
    file: &std::path::Path,
) -> Result<u32, ExperimentError> {
    let text = cwa_scenario::files::read_text(file)?;
    let p = PopulationFile::parse(&text, &file.display().to_string())?;
    for f in &p.subject {
        protocol
            .file
            .driver
            .check(&f.params)
            .map_err(|m| ExperimentError::Parameter {
                name: format!("{}: subject {}", file.display(), f.subject),
                message: format!("{m} (the protocol's [driver] range)"),
            })?;
    }
    let n = u32::try_from(p.subject.len()).unwrap_or(u32::MAX);
    protocol.fitted = Some(p.params());
    Ok(n)
}
