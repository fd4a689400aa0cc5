//! Trajectory figure in the style of Fig. 3.26: guide path thin, driven
//! path thick, start and end marked.

use super::{equal_aspect_bounds, plot_err, register_fonts};
use crate::error::SimError;
use crate::files::{commit_temp, temp_beside};
use cwa_path::GuidePath;
use cwa_world::World;
use plotters::prelude::*;
use std::path::Path;

/// Draws `trajectory.png`-style figure to `file` (PNG), atomically.
pub fn plot_trajectory(
    file: &Path,
    title: &str,
    path: &GuidePath,
    trail: &[(f64, f64)],
    world: Option<&World>,
) -> Result<(), SimError> {
    register_fonts();
    let (w, h) = (1000u32, 700u32);
    let n = 400usize;
    let guide: Vec<(f64, f64)> = (0..=n)
        .map(|i| {
            let p = path.position(path.length_m() * i as f64 / n as f64);
            (p.x, p.y)
        })
        .collect();
    let driven: Vec<(f64, f64)> = trail.to_vec();
    // Plot area is smaller than the image by the label areas.
    let outlines: Vec<Vec<(f64, f64)>> = world.map_or_else(Vec::new, |w| {
        w.outlines()
            .iter()
            .map(|o| o.iter().map(|p| (p[0], p[1])).collect())
            .collect()
    });
    let lines: Vec<Vec<(f64, f64)>> = world.map_or_else(Vec::new, |w| {
        w.lines()
            .map(|(_, a, b)| vec![(a.x, a.y), (b.x, b.y)])
            .collect()
    });
    let ((x0, x1), (y0, y1)) = equal_aspect_bounds(
        guide
            .iter()
            .chain(driven.iter())
            .chain(outlines.iter().flatten())
            .chain(lines.iter().flatten())
            .copied(),
        w - 90,
        h - 100,
    );
    let tmp = temp_beside(file)?;
    {
        let root = BitMapBackend::new(&tmp, (w, h)).into_drawing_area();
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
        chart
            .draw_series(LineSeries::new(
                guide.clone(),
                RGBColor(90, 90, 90).stroke_width(1),
            ))
            .map_err(|e| plot_err(file, e))?
            .label("guide path")
            .legend(|(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 20, y)],
                    RGBColor(90, 90, 90).stroke_width(1),
                )
            });
        let cps: Vec<(f64, f64)> = path.control_points().iter().map(|p| (p.x, p.y)).collect();
        for (i, o) in outlines.iter().enumerate() {
            let s = chart
                .draw_series(std::iter::once(Polygon::new(
                    o.clone(),
                    RGBColor(200, 120, 60).mix(0.5).filled(),
                )))
                .map_err(|e| plot_err(file, e))?;
            if i == 0 {
                s.label("obstacles").legend(|(x, y)| {
                    Rectangle::new(
                        [(x, y - 4), (x + 16, y + 4)],
                        RGBColor(200, 120, 60).mix(0.5).filled(),
                    )
                });
            }
        }
        for (i, l) in lines.iter().enumerate() {
            let s = chart
                .draw_series(LineSeries::new(
                    l.clone(),
                    RGBColor(220, 180, 0).stroke_width(2),
                ))
                .map_err(|e| plot_err(file, e))?;
            if i == 0 {
                s.label("target line").legend(|(x, y)| {
                    PathElement::new(
                        vec![(x, y), (x + 20, y)],
                        RGBColor(220, 180, 0).stroke_width(2),
                    )
                });
            }
        }
        if cps.len() <= 200 {
            chart
                .draw_series(
                    cps.iter()
                        .map(|&c| Cross::new(c, 3, RGBColor(160, 160, 200))),
                )
                .map_err(|e| plot_err(file, e))?
                .label("control points")
                .legend(|(x, y)| Cross::new((x + 10, y), 3, RGBColor(160, 160, 200)));
        }
        chart
            .draw_series(LineSeries::new(driven.clone(), BLUE.stroke_width(3)))
            .map_err(|e| plot_err(file, e))?
            .label("driven path")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(3)));
        if let (Some(first), Some(last)) = (driven.first(), driven.last()) {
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
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(|e| plot_err(file, e))?;
        root.present().map_err(|e| plot_err(file, e))?;
    }
    commit_temp(&tmp, file)
}
