//! Every figure CWA draws, in one place: the trajectory of a run
//! ([`plot_trajectory`]) and line charts ([`Figure`], [`draw_figure`]) for
//! the comparisons, `cwa tune` and `cwa plot`. Each is written to a
//! temporary file beside its name, synced and renamed
//! ([`cwa_scenario::files::commit_temp`]). Plots use the bundled DejaVu Sans, so
//! they look the same on every machine.

mod chart;
mod trajectory;

pub use chart::{draw as draw_figure, Figure};
pub use trajectory::plot_trajectory;

use crate::error::SimError;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

/// Registers the bundled DejaVu Sans as plotters' `sans-serif` (the
/// machine's own fonts are not used, so plots look the same everywhere).
pub fn register_fonts() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../../assets/DejaVuSans.ttf"),
        );
    });
}

/// The series colours of every chart, in order (a colour-blind-safe
/// tab10 subset).
pub const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(90, 90, 90),
];

/// Draws the legend of `chart`'s labelled series in every figure's style
/// (white, black border) at `position`.
pub fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    file: &Path,
) -> Result<(), SimError> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(position)
        .draw()
        .map_err(|e| plot_err(file, e))
}

/// A plotting failure of `file`, as a [`SimError::Plot`].
pub fn plot_err(file: &Path, e: impl std::fmt::Display) -> SimError {
    SimError::Plot {
        path: file.display().to_string(),
        message: e.to_string(),
    }
}

/// Equal-aspect bounds round a set of points, with a margin.
pub fn equal_aspect_bounds(
    points: impl Iterator<Item = (f64, f64)>,
    width_px: u32,
    height_px: u32,
) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in points {
        if x.is_finite() && y.is_finite() && x.abs() < 1e9 && y.abs() < 1e9 {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if !x0.is_finite() {
        return ((-1.0, 1.0), (-1.0, 1.0));
    }
    // Points beyond any world the scenarios allow are left out, so the
    // spans below cannot overflow (a plot never hangs on huge values).
    let margin = 0.08 * (x1 - x0).max(y1 - y0).max(1.0);
    if !margin.is_finite() {
        return ((-1.0, 1.0), (-1.0, 1.0));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (x0 - margin, x1 + margin, y0 - margin, y1 + margin);
    let want = width_px as f64 / height_px as f64;
    let (w, h) = (x1 - x0, y1 - y0);
    if w / h < want {
        let extra = (h * want - w) / 2.0;
        x0 -= extra;
        x1 += extra;
    } else {
        let extra = (w / want - h) / 2.0;
        y0 -= extra;
        y1 += extra;
    }
    ((x0, x1), (y0, y1))
}
