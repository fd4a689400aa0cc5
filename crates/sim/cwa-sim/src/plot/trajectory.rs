//! Trajectory figure in the style of Fig. 3.26: guide path thin, driven
//! path thick, start and end marked.

use super::{draw_legend, equal_aspect_bounds, plot_err, register_fonts};
use crate::error::SimError;
use cwa_path::GuidePath;
use cwa_scenario::files::{commit_temp, temp_beside};
use cwa_world::World;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// The figure's size, px.
const SIZE: (u32, u32) = (1000, 700);

/// Points the guide path is drawn with.
const GUIDE_SAMPLES: usize = 400;

/// Most control points drawn (more would only blot the path).
const MAX_CONTROL_POINTS: usize = 200;

/// The guide path's colour.
const GUIDE: RGBColor = RGBColor(90, 90, 90);

/// The obstacles' colour (drawn half transparent).
const OBSTACLE: RGBColor = RGBColor(200, 120, 60);

/// The world's lines' colour.
const LINE: RGBColor = RGBColor(220, 180, 0);

/// The control points' colour.
const CONTROL_POINT: RGBColor = RGBColor(160, 160, 200);

/// The chart the figure is drawn on: metres on both axes.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// What the figure shows, in plot coordinates (m).
struct Shapes {
    /// The guide path, sampled evenly along its length.
    guide: Vec<(f64, f64)>,
    /// The obstacles' outlines.
    outlines: Vec<Vec<(f64, f64)>>,
    /// The world's lines, each from its start to its end.
    lines: Vec<Vec<(f64, f64)>>,
    /// The guide path's control points.
    control_points: Vec<(f64, f64)>,
}

impl Shapes {
    /// The shapes of `path` and, if given, `world`.
    fn of(path: &GuidePath, world: Option<&World>) -> Self {
        let n = GUIDE_SAMPLES;
        let guide = (0..=n)
            .map(|i| {
                let p = path.position(path.length_m() * i as f64 / n as f64);
                (p.x, p.y)
            })
            .collect();
        let outlines = world.map_or_else(Vec::new, |w| {
            w.outlines()
                .iter()
                .map(|o| o.iter().map(|p| (p[0], p[1])).collect())
                .collect()
        });
        let lines = world.map_or_else(Vec::new, |w| {
            w.lines()
                .map(|(_, a, b)| vec![(a.x, a.y), (b.x, b.y)])
                .collect()
        });
        let control_points = path.control_points().iter().map(|p| (p.x, p.y)).collect();
        Self {
            guide,
            outlines,
            lines,
            control_points,
        }
    }

    /// Equal-aspect bounds round the shapes and `trail`, fitted to the plot
    /// area (the image less its label areas).
    fn bounds(&self, trail: &[(f64, f64)]) -> ((f64, f64), (f64, f64)) {
        equal_aspect_bounds(
            self.guide
                .iter()
                .chain(trail.iter())
                .chain(self.outlines.iter().flatten())
                .chain(self.lines.iter().flatten())
                .copied(),
            SIZE.0 - 90,
            SIZE.1 - 100,
        )
    }
}

/// Draws `trajectory.png`-style figure to `file` (PNG), atomically.
pub fn plot_trajectory(
    file: &Path,
    title: &str,
    path: &GuidePath,
    trail: &[(f64, f64)],
    world: Option<&World>,
) -> Result<(), SimError> {
    register_fonts();
    let shapes = Shapes::of(path, world);
    let ((x0, x1), (y0, y1)) = shapes.bounds(trail);
    let tmp = temp_beside(file)?;
    {
        let root = BitMapBackend::new(&tmp, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(file, e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| plot_err(file, e))?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| plot_err(file, e))?;
        draw_guide(&mut chart, &shapes.guide, file)?;
        draw_world(&mut chart, &shapes, file)?;
        draw_control_points(&mut chart, &shapes.control_points, file)?;
        draw_driven(&mut chart, trail, file)?;
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, file)?;
        root.present().map_err(|e| plot_err(file, e))?;
    }
    Ok(commit_temp(&tmp, file)?)
}

/// The guide path, thin and grey, labelled "guide path".
fn draw_guide(chart: &mut Chart, guide: &[(f64, f64)], file: &Path) -> Result<(), SimError> {
    chart
        .draw_series(LineSeries::new(
            guide.iter().copied(),
            GUIDE.stroke_width(1),
        ))
        .map_err(|e| plot_err(file, e))?
        .label("guide path")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GUIDE.stroke_width(1)));
    Ok(())
}

/// The obstacles (filled, half transparent) and the world's lines, each
/// labelled once in the legend.
fn draw_world(chart: &mut Chart, shapes: &Shapes, file: &Path) -> Result<(), SimError> {
    for (i, o) in shapes.outlines.iter().enumerate() {
        let s = chart
            .draw_series(std::iter::once(Polygon::new(
                o.clone(),
                OBSTACLE.mix(0.5).filled(),
            )))
            .map_err(|e| plot_err(file, e))?;
        if i == 0 {
            s.label("obstacles").legend(|(x, y)| {
                Rectangle::new([(x, y - 4), (x + 16, y + 4)], OBSTACLE.mix(0.5).filled())
            });
        }
    }
    for (i, l) in shapes.lines.iter().enumerate() {
        let s = chart
            .draw_series(LineSeries::new(l.iter().copied(), LINE.stroke_width(2)))
            .map_err(|e| plot_err(file, e))?;
        if i == 0 {
            s.label("target line")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], LINE.stroke_width(2)));
        }
    }
    Ok(())
}

/// The guide path's control points as small crosses, unless there are
/// more than [`MAX_CONTROL_POINTS`].
fn draw_control_points(
    chart: &mut Chart,
    control_points: &[(f64, f64)],
    file: &Path,
) -> Result<(), SimError> {
    if control_points.len() > MAX_CONTROL_POINTS {
        return Ok(());
    }
    chart
        .draw_series(
            control_points
                .iter()
                .map(|&c| Cross::new(c, 3, CONTROL_POINT)),
        )
        .map_err(|e| plot_err(file, e))?
        .label("control points")
        .legend(|(x, y)| Cross::new((x + 10, y), 3, CONTROL_POINT));
    Ok(())
}

/// The driven path, thick and blue, with its start (a green dot) and end
/// (a red triangle).
fn draw_driven(chart: &mut Chart, trail: &[(f64, f64)], file: &Path) -> Result<(), SimError> {
    chart
        .draw_series(LineSeries::new(trail.iter().copied(), BLUE.stroke_width(3)))
        .map_err(|e| plot_err(file, e))?
        .label("driven path")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(3)));
    if let (Some(first), Some(last)) = (trail.first(), trail.last()) {
        chart
            .draw_series(std::iter::once(Circle::new(*first, 7, GREEN.filled())))
            .map_err(|e| plot_err(file, e))?
            .label("start")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, GREEN.filled()));
        chart
            .draw_series(std::iter::once(TriangleMarker::new(*last, 8, RED.filled())))
            .map_err(|e| plot_err(file, e))?
            .label("end")
            .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, RED.filled()));
    }
    Ok(())
}
