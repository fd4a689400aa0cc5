//! The figures of `cwa experiment analyze`, drawn with plotters (PNG,
//! the bundled DejaVu Sans), each written atomically:
//!
//! - `trajectories-COND.png`: a grid of every trial's trajectory in one
//!   condition, one row per subject and one column per trial (Figs. 5.17,
//!   5.21), drawn over the guide path (grey), the obstacles (brown) and the
//!   lines (yellow), the chair's footprint at its last pose; green for
//!   success, orange for target unreached, red for a collision. The first
//!   [`GRID_SUBJECTS`] subjects are drawn.
//! - `normplot-min_distance_m.png`: the normal-probability plot of the
//!   shortest distance per condition (Figs. 5.18, 5.22), as MATLAB's
//!   `normplot`: the `i`-th smallest of `n` values against the standard
//!   normal quantile `Φ⁻¹((i − 0.5)/n)`, with a line through each
//!   condition's first and third quartiles.
//! - `joystick-move.png`: the parallel and normal joystick move of every
//!   trial against its number within its condition, with each condition's
//!   mean per trial number (Figs. 3.30, 3.31).

use crate::analysis::stats::Analysis;
use crate::error::ExperimentError;
use crate::files::scene_file::SceneFile;
use crate::files::trial_traces::TrialTraces;
use crate::run::metrics::Outcome;
use cwa_scenario::files::{commit_temp, temp_beside};
use cwa_sim::plot::COLOURS;
use cwa_sim::trace_reader::TracePoses;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use statrs::distribution::{ContinuousCDF, Normal};
use std::path::Path;

/// The most subjects a trajectory grid shows.
pub const GRID_SUBJECTS: u32 = 6;

/// A figure's drawing area, the whole image or a part of it.
type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// A chart in metres on both axes.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A plotting failure of `file`.
fn plot_err(file: &Path, e: impl std::fmt::Display) -> ExperimentError {
    ExperimentError::Sim(cwa_sim::plot::plot_err(file, e))
}

/// Draws a PNG of `size` px into `file`, atomically: `draw` paints on a
/// white page, which is then written to a file beside `file` and renamed.
fn draw_png(
    file: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> Result<(), ExperimentError>,
) -> Result<(), ExperimentError> {
    let tmp = temp_beside(file)?;
    cwa_sim::plot::register_fonts();
    {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(file, e))?;
        draw(&root)?;
        root.present().map_err(|e| plot_err(file, e))?;
    }
    commit_temp(&tmp, file)?;
    Ok(())
}

/// The `x_m`, `y_m` columns of a trace CSV (every `step`-th row, and the
/// last), and the last row's `heading_rad` (read by
/// [`cwa_sim::trace_reader::read_trace`]).
pub fn read_xy(file: &Path, step: usize) -> Result<(Vec<(f64, f64)>, f64), ExperimentError> {
    let t = cwa_sim::trace_reader::read_trace(file)?;
    thin_poses(&t, step, &file.display().to_string())
}

/// Every `step`-th position of `t` (and the last) and its last heading;
/// `what` names the trace in the error of rows without headings.
fn thin_poses(
    t: &TracePoses,
    step: usize,
    what: &str,
) -> Result<(Vec<(f64, f64)>, f64), ExperimentError> {
    // An empty trace draws nothing; rows without headings cannot be drawn.
    let heading = match (t.heading_rad.last(), t.xy.is_empty()) {
        (Some(&h), _) => h,
        (None, true) => 0.0,
        (None, false) => {
            return Err(ExperimentError::Data {
                file: what.to_string(),
                line: 1,
                message: "no heading_rad column".into(),
            })
        }
    };
    let n = t.xy.len();
    let out =
        t.xy.iter()
            .enumerate()
            .filter(|(i, _)| i % step.max(1) == 0 || i + 1 == n)
            .map(|(_, p)| (p[0], p[1]))
            .collect();
    Ok((out, heading))
}

/// The corners of a `[length, width, offset]` footprint at `(x, y, ψ)`,
/// closed.
fn footprint_outline(f: [f64; 3], x: f64, y: f64, heading: f64) -> Vec<(f64, f64)> {
    let (c, s) = (heading.cos(), heading.sin());
    let (hl, hw) = (0.5 * f[0], 0.5 * f[1]);
    [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw), (hl, hw)]
        .iter()
        .map(|&(a, b)| {
            let a = a + f[2];
            (x + c * a - s * b, y + s * a + c * b)
        })
        .collect()
}

/// The colour of a trial's trajectory: green, orange or red.
fn outcome_colour(o: Outcome) -> RGBColor {
    match o {
        Outcome::Success => RGBColor(30, 150, 60),
        Outcome::TargetUnreached => RGBColor(240, 140, 0),
        Outcome::Collision => RGBColor(210, 30, 30),
    }
}

/// The box round the scene's path and obstacles, with a 0.5 m margin
/// (the unit square for an empty scene).
fn bounds(scene: &SceneFile) -> ((f64, f64), (f64, f64)) {
    let pts = scene
        .path
        .iter()
        .chain(scene.obstacles.iter().flatten())
        .map(|p| (p[0], p[1]));
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let m = 0.5;
    ((x0 - m, x1 + m), (y0 - m, y1 + m))
}

/// One trial of a trajectory grid.
struct GridCell {
    /// The subject: the cell's row, from 1.
    subject: u32,
    /// The trial's number in its condition: the cell's column, from 1.
    trial: u32,
    /// What the trial came to (the trajectory's colour).
    outcome: Outcome,
    /// The trajectory, every fifth trace row and the last.
    xy: Vec<(f64, f64)>,
    /// The heading at the last row, rad (the footprint drawn there).
    heading: f64,
}

/// The cells of `condition`'s grid, the first [`GRID_SUBJECTS`] subjects'
/// trials read from their traces; `None` when there is none or a trace is
/// missing (a run made with `--no-traces`).
fn grid_cells(
    traces: &TrialTraces,
    a: &Analysis,
    condition: &str,
) -> Result<Option<Vec<GridCell>>, ExperimentError> {
    let mut cells = Vec::new();
    for t in a
        .trials
        .iter()
        .filter(|t| t.condition == condition && t.subject <= GRID_SUBJECTS)
    {
        let Some(poses) = traces.poses(t.subject, condition, t.trial)? else {
            return Ok(None);
        };
        let what = format!(
            "the trace of subject {} {condition} trial {}",
            t.subject, t.trial
        );
        let (xy, heading) = thin_poses(&poses, 5, &what)?;
        cells.push(GridCell {
            subject: t.subject,
            trial: t.trial,
            outcome: t.outcome,
            xy,
            heading,
        });
    }
    Ok((!cells.is_empty()).then_some(cells))
}

/// The shape of a trajectory grid.
struct GridLayout {
    /// Rows: the most subjects of a cell.
    subjects: usize,
    /// Columns: the most trials of a cell.
    trials: usize,
    /// Every cell's `x` range, m.
    x: (f64, f64),
    /// Every cell's `y` range, m.
    y: (f64, f64),
    /// The image, px: cells 260 px wide, as tall as the scene's aspect
    /// asks (60–400 px) and a caption, under a 40 px title.
    size: (u32, u32),
}

impl GridLayout {
    /// The layout of `cells` over `scene`.
    fn of(cells: &[GridCell], scene: &SceneFile) -> Self {
        let subjects = cells.iter().map(|c| c.subject).max().unwrap_or(1) as usize;
        let trials = cells.iter().map(|c| c.trial).max().unwrap_or(1) as usize;
        let ((x0, x1), (y0, y1)) = bounds(scene);
        let cell_w = 260u32;
        let cell_h =
            ((f64::from(cell_w) * (y1 - y0) / (x1 - x0)).round() as u32).clamp(60, 400) + 24;
        Self {
            subjects,
            trials,
            x: (x0, x1),
            y: (y0, y1),
            size: (cell_w * trials as u32, cell_h * subjects as u32 + 40),
        }
    }
}

/// Draws `trajectories-COND.png` (see the module docs) and returns its
/// name, or `None` without the traces.
fn trajectory_grid(
    dir: &Path,
    traces: &TrialTraces,
    a: &Analysis,
    scene: &SceneFile,
    condition: &str,
) -> Result<Option<String>, ExperimentError> {
    let Some(cells) = grid_cells(traces, a, condition)? else {
        return Ok(None);
    };
    let layout = GridLayout::of(&cells, scene);
    let name = format!("trajectories-{condition}.png");
    let file = dir.join(&name);
    draw_png(&file, layout.size, |root| {
        let (title, body) = root.split_vertically(40);
        title
            .draw_text(
                &format!(
                    "{condition}: every trial (rows: subjects, columns: trials); green success, orange target unreached, red collision"
                ),
                &("sans-serif", 16).into_text_style(&title),
                (10, 12),
            )
            .map_err(|e| plot_err(&file, e))?;
        let areas = body.split_evenly((layout.subjects, layout.trials));
        for cell in &cells {
            let idx = (cell.subject as usize - 1) * layout.trials + (cell.trial as usize - 1);
            let Some(area) = areas.get(idx) else { continue };
            draw_grid_cell(area, cell, scene, &layout, &file)?;
        }
        Ok(())
    })?;
    Ok(Some(name))
}

/// One cell of a trajectory grid: the scene, the trial's trajectory in
/// its outcome's colour, the footprint at its last pose and a grey frame.
fn draw_grid_cell(
    area: &Area,
    cell: &GridCell,
    scene: &SceneFile,
    layout: &GridLayout,
    file: &Path,
) -> Result<(), ExperimentError> {
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("subject {}, trial {}", cell.subject, cell.trial),
            ("sans-serif", 12),
        )
        .margin(4)
        .build_cartesian_2d(layout.x.0..layout.x.1, layout.y.0..layout.y.1)
        .map_err(|e| plot_err(file, e))?;
    draw_scene(&mut chart, scene, file)?;
    let colour = outcome_colour(cell.outcome);
    chart
        .draw_series(LineSeries::new(
            cell.xy.iter().copied(),
            colour.stroke_width(2),
        ))
        .map_err(|e| plot_err(file, e))?;
    if let (Some(f), Some(&(x, y))) = (scene.footprint, cell.xy.last()) {
        chart
            .draw_series(LineSeries::new(
                footprint_outline(f, x, y, cell.heading),
                colour.stroke_width(1),
            ))
            .map_err(|e| plot_err(file, e))?;
    }
    let (w, h) = area.dim_in_pixel();
    area.draw(&Rectangle::new(
        [(0, 0), (w as i32 - 1, h as i32 - 1)],
        RGBColor(220, 220, 220),
    ))
    .map_err(|e| plot_err(file, e))
}

/// The scene under a trajectory: the obstacles (brown), the lines
/// (yellow) and the guide path (grey).
fn draw_scene(chart: &mut Chart, scene: &SceneFile, file: &Path) -> Result<(), ExperimentError> {
    for o in &scene.obstacles {
        chart
            .draw_series(std::iter::once(Polygon::new(
                o.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
                RGBColor(205, 150, 100).filled(),
            )))
            .map_err(|e| plot_err(file, e))?;
    }
    for (_, from, to) in &scene.lines {
        chart
            .draw_series(LineSeries::new(
                [(from[0], from[1]), (to[0], to[1])],
                RGBColor(230, 180, 0).stroke_width(2),
            ))
            .map_err(|e| plot_err(file, e))?;
    }
    chart
        .draw_series(LineSeries::new(
            scene.path.iter().map(|p| (p[0], p[1])),
            RGBColor(160, 160, 160).stroke_width(1),
        ))
        .map_err(|e| plot_err(file, e))?;
    Ok(())
}

/// The `q`-quantile of sorted values (linear between order statistics,
/// MATLAB's `prctile` convention: the `i`-th of `n` is at `(i − 0.5)/n`).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let pos = q * n as f64 - 0.5;
    if pos <= 0.0 {
        return sorted[0];
    }
    let i = pos.floor() as usize;
    if i + 1 >= n {
        return sorted[n - 1];
    }
    let w = pos - i as f64;
    sorted[i] * (1.0 - w) + sorted[i + 1] * w
}

/// The points of a normal-probability plot: `(x_(i), Φ⁻¹((i − 0.5)/n))`.
pub fn normal_probability_points(values: &[f64]) -> Vec<(f64, f64)> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let Ok(z) = Normal::new(0.0, 1.0) else {
        return Vec::new();
    };
    v.iter()
        .enumerate()
        .map(|(i, x)| (*x, z.inverse_cdf((i as f64 + 0.5) / n as f64)))
        .collect()
}

/// Draws `normplot-METRIC.png` (see the module docs) and returns its
/// name, or `None` when no condition has two values.
fn normplot(dir: &Path, a: &Analysis, metric: &str) -> Result<Option<String>, ExperimentError> {
    let series: Vec<(String, Vec<(f64, f64)>)> = a
        .conditions
        .iter()
        .map(|c| (c.clone(), normal_probability_points(&a.values(metric, c))))
        .filter(|(_, p)| p.len() >= 2)
        .collect();
    if series.is_empty() {
        return Ok(None);
    }
    let all = series.iter().flat_map(|(_, p)| p.iter());
    let (mut x0, mut x1, mut z0, mut z1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, z) in all {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        z0 = z0.min(*z);
        z1 = z1.max(*z);
    }
    let mx = 0.05 * (x1 - x0).max(0.05);
    let name = format!("normplot-{metric}.png");
    let file = dir.join(&name);
    draw_png(&file, (900, 600), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("Normal probability plot of {metric}"),
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d((x0 - mx)..(x1 + mx), (z0 - 0.3)..(z1 + 0.3))
            .map_err(|e| plot_err(&file, e))?;
        let z = Normal::new(0.0, 1.0).map_err(|e| plot_err(&file, e))?;
        chart
            .configure_mesh()
            .x_desc(metric)
            .y_desc("probability")
            .y_label_formatter(&|v| format!("{:.3}", z.cdf(*v)))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| plot_err(&file, e))?;
        for (i, (c, pts)) in series.iter().enumerate() {
            let col = COLOURS[i % COLOURS.len()];
            chart
                .draw_series(
                    pts.iter()
                        .map(|&(x, y)| Cross::new((x, y), 5, col.stroke_width(2))),
                )
                .map_err(|e| plot_err(&file, e))?
                .label(c.as_str())
                .legend(move |(x, y)| Cross::new((x + 10, y), 5, col.stroke_width(2)));
            let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
            let (q1, q3) = (quantile(&xs, 0.25), quantile(&xs, 0.75));
            let (z1q, z3q) = (z.inverse_cdf(0.25), z.inverse_cdf(0.75));
            if q3 > q1 {
                // Clipped here: plotters clamps points outside the chart,
                // which would bend the line.
                let slope = (z3q - z1q) / (q3 - q1);
                let (zlo, zhi) = (z0 - 0.3, z1 + 0.3);
                let (xlo, xhi) = (x0 - mx, x1 + mx);
                let x_at = |zz: f64| (q1 + (zz - z1q) / slope).clamp(xlo, xhi);
                let line = [x_at(zlo), x_at(zhi)].map(|x| (x, z1q + slope * (x - q1)));
                chart
                    .draw_series(LineSeries::new(line, col.stroke_width(1)))
                    .map_err(|e| plot_err(&file, e))?;
            }
        }
        cwa_sim::plot::draw_legend(&mut chart, SeriesLabelPosition::LowerRight, &file)?;
        Ok(())
    })?;
    Ok(Some(name))
}

/// Draws `joystick-move.png` (see the module docs) and returns its name.
fn joystick_move(dir: &Path, a: &Analysis) -> Result<Option<String>, ExperimentError> {
    let trials_max = a.trials.iter().map(|t| t.trial).max().unwrap_or(1);
    let name = "joystick-move.png".to_string();
    let file = dir.join(&name);
    draw_png(&file, (1000, 900), |root| {
        let panels = root.split_evenly((2, 1));
        let nc = a.conditions.len().max(1) as f64;
        for (panel, (metric, title)) in panels.iter().zip([
            (
                "parallel_move",
                "Parallel joystick move per trial (Fig. 3.30)",
            ),
            ("normal_move", "Normal joystick move per trial (Fig. 3.31)"),
        ]) {
            let ymax = a
                .trials
                .iter()
                .filter_map(|t| t.value(metric))
                .fold(0.0, f64::max)
                .max(1e-6)
                * 1.08;
            let mut chart = ChartBuilder::on(panel)
                .caption(title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(60)
                .build_cartesian_2d(0.5..(f64::from(trials_max) + 0.5), 0.0..ymax)
                .map_err(|e| plot_err(&file, e))?;
            chart
                .configure_mesh()
                .x_desc("trial")
                .x_labels(trials_max as usize + 2)
                .x_label_formatter(&|v| {
                    if (v - v.round()).abs() < 1e-6 && *v >= 1.0 {
                        format!("{v:.0}")
                    } else {
                        String::new()
                    }
                })
                .y_desc(format!("{metric} (N)"))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|e| plot_err(&file, e))?;
            for (i, c) in a.conditions.iter().enumerate() {
                let col = COLOURS[i % COLOURS.len()];
                let offset = (i as f64 - 0.5 * (nc - 1.0)) * 0.08;
                let pts: Vec<(f64, f64)> = a
                    .trials
                    .iter()
                    .filter(|t| &t.condition == c)
                    .filter_map(|t| Some((f64::from(t.trial) + offset, t.value(metric)?)))
                    .collect();
                chart
                    .draw_series(
                        pts.iter()
                            .map(|&p| Circle::new(p, 3, col.mix(0.5).filled())),
                    )
                    .map_err(|e| plot_err(&file, e))?;
                let means: Vec<(f64, f64)> = (1..=trials_max)
                    .filter_map(|k| {
                        let v: Vec<f64> = a
                            .trials
                            .iter()
                            .filter(|t| &t.condition == c && t.trial == k)
                            .filter_map(|t| t.value(metric))
                            .collect();
                        (!v.is_empty()).then(|| {
                            (
                                f64::from(k) + offset,
                                v.iter().sum::<f64>() / v.len() as f64,
                            )
                        })
                    })
                    .collect();
                chart
                    .draw_series(LineSeries::new(means, col.stroke_width(2)))
                    .map_err(|e| plot_err(&file, e))?
                    .label(format!("{c} (mean)"))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2))
                    });
            }
            cwa_sim::plot::draw_legend(&mut chart, SeriesLabelPosition::UpperRight, &file)?;
        }
        Ok(())
    })?;
    Ok(Some(name))
}

/// Draws every figure of the module docs into `dir` and returns their
/// names. Trajectory grids need the traces (`traces.parquet`, else
/// `trials/*.csv`: [`TrialTraces`]); a run made with `--no-traces` has
/// none, and the report says so.
pub fn draw_all(
    dir: &Path,
    a: &Analysis,
    scene: &SceneFile,
) -> Result<Vec<String>, ExperimentError> {
    let mut out = Vec::new();
    let traces = TrialTraces::open(dir)?;
    for c in &a.conditions {
        if let Some(n) = trajectory_grid(dir, &traces, a, scene, c)? {
            out.push(n);
        }
    }
    if let Some(n) = normplot(dir, a, "min_distance_m")? {
        out.push(n);
    }
    if let Some(n) = joystick_move(dir, a)? {
        out.push(n);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_footprint_outline_turns_with_the_chair() {
        // 1.1 × 0.65 m, no offset, at (2, 1) facing +y: the front corners
        // at y = 1.55, x = 2 ∓ 0.325.
        let o = footprint_outline([1.1, 0.65, 0.0], 2.0, 1.0, std::f64::consts::FRAC_PI_2);
        assert_eq!(o.len(), 5);
        assert!(
            (o[0].0 - 1.675).abs() < 1e-12 && (o[0].1 - 1.55).abs() < 1e-12,
            "{o:?}"
        );
        assert!(
            (o[3].0 - 2.325).abs() < 1e-12 && (o[3].1 - 1.55).abs() < 1e-12,
            "{o:?}"
        );
        assert_eq!(o[0], o[4]);
    }

    #[test]
    fn normal_probability_points_are_the_blom_free_matlab_positions() {
        // n = 2: p = 0.25, 0.75 → z = ∓0.6744897501960817 (the quartiles of
        // N(0, 1), a table value).
        let p = normal_probability_points(&[3.0, 1.0]);
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].0, p[1].0), (1.0, 3.0), "sorted");
        assert!((p[0].1 + 0.6744897501960817).abs() < 1e-9, "{p:?}");
        assert!((p[1].1 - 0.6744897501960817).abs() < 1e-9);
        // n = 3: the middle one at p = 0.5, z = 0.
        let p = normal_probability_points(&[2.0, 1.0, 5.0]);
        assert!(p[1].1.abs() < 1e-12);
        assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0], 0.5), 2.5);
    }
}
