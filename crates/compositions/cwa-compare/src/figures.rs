//! Figure builders shared by the comparisons.

use crate::comparison::Figure;
use cwa_path::GuidePath;

/// One named line of a figure: `(x, y)` points.
pub type Series = (String, Vec<(f64, f64)>);

/// A chart of lateral error against distance driven, both in `unit`.
pub fn lateral_error_figure(
    file: String,
    title: String,
    unit: &str,
    series: Vec<Series>,
) -> Figure {
    Figure {
        file,
        title,
        x_label: format!("distance driven ({unit})"),
        y_label: format!("lateral error ({unit})"),
        series,
        equal_aspect: false,
    }
}

/// A map of driven paths, `x` against `y` in `unit`, at equal aspect.
pub fn map_figure(file: String, title: String, unit: &str, series: Vec<Series>) -> Figure {
    Figure {
        file,
        title,
        x_label: format!("x ({unit})"),
        y_label: format!("y ({unit})"),
        series,
        equal_aspect: true,
    }
}

/// The guide path as `n + 1` points evenly spaced in arc length, for a map.
pub fn guide_xy(path: &GuidePath, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|i| path.position(path.length_m() * i as f64 / n as f64))
        .map(|p| (p.x, p.y))
        .collect()
}
