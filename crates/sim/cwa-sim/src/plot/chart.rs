//! Line charts: the comparisons' figures, `cwa tune h2 --sweep`,
//! `cwa plot obstacle-force`.

use super::{equal_aspect_bounds, register_fonts, COLOURS};
use crate::error::SimError;
use cwa_scenario::files::{commit_temp, temp_beside};
use plotters::prelude::*;
use std::path::Path;

/// A figure to draw: named series of points.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File name (PNG) inside the output directory.
    pub file: String,
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Named series of points.
    pub series: Vec<(String, Vec<(f64, f64)>)>,
    /// Equal axis scales (a map of the floor), e.g. for trajectories.
    pub equal_aspect: bool,
}

fn err(file: &Path, e: impl std::fmt::Display) -> SimError {
    SimError::Plot {
        path: file.display().to_string(),
        message: e.to_string(),
    }
}

/// Draws `fig` to `file` (PNG), atomically.
pub fn draw(file: &Path, fig: &Figure) -> Result<(), SimError> {
    register_fonts();
    let (w, h) = (1000u32, 620u32);
    let pts = || {
        fig.series
            .iter()
            .flat_map(|(_, s)| s.iter().copied())
            .filter(|(x, y)| x.is_finite() && y.is_finite() && x.abs() < 1e12 && y.abs() < 1e12)
    };
    let ((x0, x1), (y0, y1)) = if fig.equal_aspect {
        equal_aspect_bounds(pts(), w - 90, h - 100)
    } else {
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for (x, y) in pts() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        let my = 0.06 * (y1 - y0).max(1e-9);
        (
            (x0, if x1 > x0 { x1 } else { x0 + 1.0 }),
            (y0 - my, y1 + my),
        )
    };
    let tmp = temp_beside(file)?;
    {
        let root = BitMapBackend::new(&tmp, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(file, e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&fig.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(file, e))?;
        chart
            .configure_mesh()
            .x_desc(fig.x_label.as_str())
            .y_desc(fig.y_label.as_str())
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(file, e))?;
        for (i, (name, s)) in fig.series.iter().enumerate() {
            let c = COLOURS[i % COLOURS.len()];
            let width = if i == 0 && fig.equal_aspect { 1 } else { 2 };
            chart
                .draw_series(LineSeries::new(
                    s.iter()
                        .copied()
                        .filter(|(x, y)| x.is_finite() && y.is_finite()),
                    c.stroke_width(width),
                ))
                .map_err(|e| err(file, e))?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        super::draw_legend(&mut chart, SeriesLabelPosition::UpperRight, file)?;
        root.present().map_err(|e| err(file, e))?;
    }
    Ok(commit_temp(&tmp, file)?)
}
