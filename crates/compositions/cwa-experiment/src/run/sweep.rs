//! `cwa experiment sweep PROTOCOL --param beta --values …`: a parameter
//! study over the virtual drivers (section 6.2 names choosing β by such
//! studies as future work). For each value the whole protocol is run with
//! the same subjects and seeds (common random numbers: only the parameter
//! changes), and per condition the means of travel time, joystick effort
//! (`parallel_move + normal_move`) and shortest distance, and the
//! collision and target-unreached rates, are reported.

use crate::error::ExperimentError;
use crate::run::metrics::Outcome;
use crate::run::runner::{run_protocol, RunOptions};
use crate::Protocol;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// The parameter swept.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepParam {
    /// `elastic.beta`, m/N·(1/m²) (eq. 3.24: `l_max = β F_y,max / P`).
    Beta,
    /// `gains.p`, 1/m².
    P,
}

impl SweepParam {
    /// Parses `beta` or `p`.
    pub fn parse(s: &str) -> Result<Self, ExperimentError> {
        match s {
            "beta" => Ok(Self::Beta),
            "p" => Ok(Self::P),
            _ => Err(ExperimentError::Parameter {
                name: "--param".into(),
                message: format!("'{s}' is not a parameter that can be swept (beta, p)"),
            }),
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Beta => "beta",
            Self::P => "p",
        }
    }
}

/// One condition at one value.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// The parameter's value.
    pub value: f64,
    /// The condition.
    pub condition: String,
    /// Trials.
    pub n: usize,
    /// Mean travel time, s.
    pub travel_time_s: f64,
    /// Mean `parallel_move + normal_move`, N.
    pub joystick_move: f64,
    /// Mean shortest distance, m.
    pub min_distance_m: f64,
    /// Share of trials with a collision.
    pub collision_rate: f64,
    /// Share of trials that missed the target.
    pub target_unreached_rate: f64,
}

/// Runs the sweep (see the module docs). Each value's controller
/// parameters are validated first; an invalid value is an error naming
/// it. `progress` is called once per finished trial.
pub fn sweep(
    protocol: &Protocol,
    param: SweepParam,
    values: &[f64],
    subjects: u32,
    seed: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<SweepPoint>, ExperimentError> {
    sweep_kept(protocol, param, values, subjects, seed, progress, None)
}

/// The folder a sweep keeps its progress in, inside its `--out`.
pub const SWEEP_RESUME_DIR: &str = ".resume-sweep";

/// [`sweep`], its progress kept in `out/.resume-sweep/value-K/` (each
/// value's run kept trial by trial, [`crate::run::checkpoint`]) when
/// `kept` names `out` and how to keep it: a sweep killed or stopped at any
/// moment is completed by `--resume` to the same points; a stopped one
/// ends with [`ExperimentError::Interrupted`], counting the trials of
/// every value. The progress goes once every value is done.
pub fn sweep_kept(
    protocol: &Protocol,
    param: SweepParam,
    values: &[f64],
    subjects: u32,
    seed: u64,
    progress: &(dyn Fn() + Sync),
    kept: Option<(&std::path::Path, &crate::run::runner::KeepOptions<'_>)>,
) -> Result<Vec<SweepPoint>, ExperimentError> {
    if values.is_empty() || values.len() > 200 {
        return Err(ExperimentError::Parameter {
            name: "--values".into(),
            message: format!("needs 1–200 values, got {}", values.len()),
        });
    }
    let mut out = Vec::new();
    let per_value = crate::run::runner::plan(protocol, subjects).len();
    for (k, &value) in values.iter().enumerate() {
        let mut params = protocol.scenario.params();
        match param {
            SweepParam::Beta => params.elastic.beta = value,
            SweepParam::P => params.gains.p = value,
        }
        params.validate().map_err(|e| ExperimentError::Parameter {
            name: "--values".into(),
            message: format!("{} = {value}: {}: {}", param.name(), e.field, e.message),
        })?;
        let opts = RunOptions {
            subjects,
            seed,
            params: Some(params),
            trace_every: crate::run::runner::TRACE_EVERY,
        };
        let run = match kept {
            None => run_protocol(protocol, &opts, None, progress)?,
            Some((dir, keep)) => {
                let id = format!(
                    "sweep of {}: value {k} = {value}, {subjects} subjects, seed {seed}, protocol {}\n",
                    param.name(),
                    protocol.file.name
                );
                let at = dir.join(SWEEP_RESUME_DIR).join(format!("value-{k}"));
                let checkpoint =
                    crate::run::checkpoint::Checkpoint::open(&at, &id, keep.resume, per_value)?;
                let ctl = crate::run::runner::Control {
                    checkpoint: Some(&checkpoint),
                    stop: keep.stop,
                };
                crate::run::runner::run_part_kept(
                    protocol,
                    &opts,
                    crate::run::runner::Shard::WHOLE,
                    None,
                    progress,
                    &ctl,
                )
                .map_err(|e| match e {
                    ExperimentError::Interrupted { done, .. } => ExperimentError::Interrupted {
                        done: k * per_value + done,
                        total: values.len() * per_value,
                    },
                    e => e,
                })?
            }
        };
        for (i, c) in protocol.conditions().iter().enumerate() {
            let t: Vec<_> = run
                .trials
                .iter()
                .filter(|t| t.planned.condition == i)
                .map(|t| t.metrics)
                .collect();
            let n = t.len().max(1) as f64;
            let mean = |f: &dyn Fn(&crate::run::metrics::TrialMetrics) -> f64| {
                t.iter().map(f).sum::<f64>() / n
            };
            out.push(SweepPoint {
                value,
                condition: c.name.clone(),
                n: t.len(),
                travel_time_s: mean(&|m| m.travel_time_s),
                joystick_move: mean(&|m| m.parallel_move + m.normal_move),
                min_distance_m: mean(&|m| m.min_distance_m),
                collision_rate: mean(&|m| f64::from(u8::from(m.collided))),
                target_unreached_rate: mean(&|m| {
                    f64::from(u8::from(m.outcome == Outcome::TargetUnreached))
                }),
            });
        }
    }
    if let Some((dir, _)) = kept {
        let _ = std::fs::remove_dir_all(dir.join(SWEEP_RESUME_DIR));
    }
    Ok(out)
}

/// The sweep as a Markdown table, one row a point (what `cwa experiment
/// sweep` prints).
pub fn sweep_table(param: SweepParam, points: &[SweepPoint]) -> String {
    let mut out = format!("| {} | condition | travel time (s) | joystick move (N) | shortest distance (m) | collisions | target unreached |\n|---|---|---|---|---|---|---|", param.name());
    for p in points {
        out.push_str(&format!(
            "\n| {} | {} | {:.2} | {:.1} | {:.3} | {:.0}% | {:.0}% |",
            p.value,
            p.condition,
            p.travel_time_s,
            p.joystick_move,
            p.min_distance_m,
            100.0 * p.collision_rate,
            100.0 * p.target_unreached_rate
        ));
    }
    out
}

/// `sweep.csv`.
pub fn sweep_csv(param: SweepParam, points: &[SweepPoint]) -> String {
    let mut out = String::from(
        "param,value,condition,n,travel_time_s,joystick_move,min_distance_m,collision_rate,target_unreached_rate\n",
    );
    for p in points {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{}",
            param.name(),
            p.value,
            p.condition,
            p.n,
            p.travel_time_s,
            p.joystick_move,
            p.min_distance_m,
            p.collision_rate,
            p.target_unreached_rate
        );
    }
    out
}

/// Draws `sweep.png` (four panels against the parameter, one line per
/// condition) into `dir`, atomically.
pub fn draw_sweep(
    dir: &Path,
    param: SweepParam,
    points: &[SweepPoint],
) -> Result<String, ExperimentError> {
    let name = "sweep.png".to_string();
    let file = dir.join(&name);
    let tmp = cwa_scenario::files::temp_beside(&file)?;
    let perr = |e: &dyn std::fmt::Display| {
        ExperimentError::Sim(cwa_sim::SimError::Plot {
            path: file.display().to_string(),
            message: e.to_string(),
        })
    };
    let mut conditions: Vec<&str> = Vec::new();
    for p in points {
        if !conditions.contains(&p.condition.as_str()) {
            conditions.push(&p.condition);
        }
    }
    let (v0, v1) = points.iter().fold((f64::MAX, f64::MIN), |(a, b), p| {
        (a.min(p.value), b.max(p.value))
    });
    let (v0, v1) = if v1 > v0 {
        (v0, v1)
    } else {
        (v0 - 0.5, v0 + 0.5)
    };
    cwa_sim::plot::register_fonts();
    {
        let root = BitMapBackend::new(&tmp, (1100, 800)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| perr(&e))?;
        let panels = root.split_evenly((2, 2));
        type Get = fn(&SweepPoint) -> f64;
        let metrics: [(&str, Get); 4] = [
            ("mean travel time (s)", |p| p.travel_time_s),
            ("mean joystick move, parallel + normal (N)", |p| {
                p.joystick_move
            }),
            ("mean shortest distance (m)", |p| p.min_distance_m),
            ("collision rate", |p| p.collision_rate),
        ];
        for (panel, (label, get)) in panels.iter().zip(metrics) {
            let ys: Vec<f64> = points.iter().map(get).filter(|v| v.is_finite()).collect();
            let (y0, y1) = ys
                .iter()
                .fold((0.0f64, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
            let y1 = if y1 > y0 { y1 * 1.1 } else { y0 + 1.0 };
            let mut chart = ChartBuilder::on(panel)
                .caption(label, ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(34)
                .y_label_area_size(55)
                .build_cartesian_2d(v0..v1, y0..y1)
                .map_err(|e| perr(&e))?;
            chart
                .configure_mesh()
                .x_desc(param.name())
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|e| perr(&e))?;
            for (i, c) in conditions.iter().enumerate() {
                let col = cwa_sim::plot::COLOURS[i % cwa_sim::plot::COLOURS.len()];
                let s: Vec<(f64, f64)> = points
                    .iter()
                    .filter(|p| p.condition == *c)
                    .map(|p| (p.value, get(p)))
                    .filter(|(_, y)| y.is_finite())
                    .collect();
                chart
                    .draw_series(LineSeries::new(s.clone(), col.stroke_width(2)))
                    .map_err(|e| perr(&e))?
                    .label(*c)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2))
                    });
                chart
                    .draw_series(s.iter().map(|&p| Circle::new(p, 3, col.filled())))
                    .map_err(|e| perr(&e))?;
            }
            cwa_sim::plot::draw_legend(&mut chart, SeriesLabelPosition::UpperRight, &file)?;
        }
        root.present().map_err(|e| perr(&e))?;
    }
    cwa_scenario::files::commit_temp(&tmp, &file)?;
    Ok(name)
}
