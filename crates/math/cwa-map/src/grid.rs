//! The occupancy grid: cells in the map frame, as `nav_msgs/OccupancyGrid`.

use crate::error::{field, MapError};
use std::collections::HashMap;

/// At or above this occupancy value (percent) a cell is occupied.
pub const OCCUPIED_AT_LEAST: i8 = 65;

/// The most cells a grid may hold (2²⁶, a 8192 × 8192 image): a bigger
/// map is refused before it is decoded.
pub const MAX_CELLS: usize = 1 << 26;

/// What a cell holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cell {
    /// Occupancy below [`OCCUPIED_AT_LEAST`].
    Free,
    /// Occupancy at or above [`OCCUPIED_AT_LEAST`].
    Occupied,
    /// Not known (−1), or outside the grid.
    Unknown,
}

/// Where the grid lies in the map frame: the pose of cell (0, 0)'s
/// lower-left corner (the YAML's `origin`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapOrigin {
    /// x of the corner in `map`, m.
    pub x_m: f64,
    /// y of the corner in `map`, m.
    pub y_m: f64,
    /// Rotation of the grid's axes from the map's, rad (counter-clockwise).
    pub yaw_rad: f64,
}

/// Occupied cells merged into one rectangle of the map (for the world's
/// obstacles): centre, sides and rotation in the map frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellRect {
    /// Centre in `map`, m.
    pub centre_in_map: [f64; 2],
    /// Side along the grid's x axis, m.
    pub length_m: f64,
    /// Side along the grid's y axis, m.
    pub width_m: f64,
    /// The grid's rotation, rad.
    pub yaw_rad: f64,
}

/// A grid of occupancy values, row-major from cell (0, 0) at the origin
/// (column `i` along the grid's x, row `j` along its y), values 0…100 or
/// −1 for unknown: the layout of ROS's `nav_msgs/OccupancyGrid`.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    width: usize,
    height: usize,
    resolution_m: f64,
    origin: MapOrigin,
    data: Vec<i8>,
}

impl OccupancyGrid {
    /// A grid of `width × height` cells of side `resolution_m` (m, 0.001…10),
    /// `data` row-major from the origin (len `width·height`, values −1…100).
    pub fn new(
        width: usize,
        height: usize,
        resolution_m: f64,
        origin: MapOrigin,
        data: Vec<i8>,
    ) -> Result<Self, MapError> {
        let name = "map";
        if width == 0 || height == 0 {
            return Err(field(
                name,
                "size",
                format!("{width} × {height} holds no cell"),
            ));
        }
        if width.saturating_mul(height) > MAX_CELLS {
            return Err(field(
                name,
                "size",
                format!("{width} × {height} cells is more than {MAX_CELLS}"),
            ));
        }
        if data.len() != width * height {
            return Err(field(
                name,
                "data",
                format!("{} values for {width} × {height} cells", data.len()),
            ));
        }
        if !(resolution_m.is_finite() && (1e-3..=10.0).contains(&resolution_m)) {
            return Err(field(
                name,
                "resolution",
                format!("{resolution_m} is not within 0.001…10 m a cell"),
            ));
        }
        if ![origin.x_m, origin.y_m, origin.yaw_rad]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(field(name, "origin", "is not finite"));
        }
        if let Some(k) = data.iter().position(|&v| !(-1..=100).contains(&v)) {
            return Err(field(
                name,
                "data",
                format!("cell {k} holds {}, not −1…100", data[k]),
            ));
        }
        Ok(Self {
            width,
            height,
            resolution_m,
            origin,
            data,
        })
    }

    /// Cells along the grid's x.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Cells along the grid's y.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Side of a cell, m.
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// Where cell (0, 0)'s corner lies in `map`.
    pub fn origin(&self) -> MapOrigin {
        self.origin
    }

    /// The values, row-major from the origin (as `OccupancyGrid.data`).
    pub fn data(&self) -> &[i8] {
        &self.data
    }

    /// Cell `(i, j)`'s value (−1…100), `None` outside the grid.
    pub fn value(&self, i: usize, j: usize) -> Option<i8> {
        (i < self.width && j < self.height).then(|| self.data[j * self.width + i])
    }

    /// What cell `(i, j)` holds ([`Cell::Unknown`] outside the grid).
    pub fn cell(&self, i: usize, j: usize) -> Cell {
        match self.value(i, j) {
            Some(v) if v >= OCCUPIED_AT_LEAST => Cell::Occupied,
            Some(v) if v >= 0 => Cell::Free,
            _ => Cell::Unknown,
        }
    }

    /// A point of the grid's own frame (m from the origin's corner along
    /// the grid's axes) in `map`: `o + R(yaw)·g`.
    pub fn grid_to_map(&self, g: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.origin.yaw_rad.sin_cos();
        [
            self.origin.x_m + c * g[0] - s * g[1],
            self.origin.y_m + s * g[0] + c * g[1],
        ]
    }

    /// A point of `map` in the grid's own frame: `R(−yaw)·(p − o)`, m.
    pub fn map_to_grid(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.origin.yaw_rad.sin_cos();
        let (dx, dy) = (p[0] - self.origin.x_m, p[1] - self.origin.y_m);
        [c * dx + s * dy, -s * dx + c * dy]
    }

    /// Cell `(i, j)`'s centre in `map`, m: `o + R(yaw)·((i + ½)·r, (j + ½)·r)`.
    pub fn cell_centre_in_map(&self, i: usize, j: usize) -> [f64; 2] {
        let r = self.resolution_m;
        self.grid_to_map([(i as f64 + 0.5) * r, (j as f64 + 0.5) * r])
    }

    /// The cell holding `p_in_map`, `None` outside the grid (or not finite).
    pub fn cell_containing(&self, p_in_map: [f64; 2]) -> Option<(usize, usize)> {
        let g = self.map_to_grid(p_in_map);
        let (fi, fj) = (g[0] / self.resolution_m, g[1] / self.resolution_m);
        if !(fi >= 0.0 && fj >= 0.0 && fi < self.width as f64 && fj < self.height as f64) {
            return None;
        }
        Some((fi as usize, fj as usize))
    }

    /// The occupied cells as few rectangles: runs of a row, merged with the
    /// same run of the rows above. Every occupied cell lies in exactly one
    /// rectangle and no free or unknown cell in any. Linear in the cells.
    pub fn occupied_rectangles(&self) -> Vec<CellRect> {
        self.occupied_rectangles_at_most(usize::MAX)
            .unwrap_or_default()
    }

    /// [`OccupancyGrid::occupied_rectangles`], given up as soon as there
    /// are more than `max`: `Err(max + 1)`.
    pub fn occupied_rectangles_at_most(&self, max: usize) -> Result<Vec<CellRect>, usize> {
        // Open rectangles by their run (first column, one past the last):
        // the row they started on.
        let mut open: HashMap<(usize, usize), usize> = HashMap::new();
        let mut next: HashMap<(usize, usize), usize> = HashMap::new();
        let mut out = Vec::new();
        for j in 0..=self.height {
            next.clear();
            let mut i = 0;
            while j < self.height && i < self.width {
                if self.cell(i, j) != Cell::Occupied {
                    i += 1;
                    continue;
                }
                let a = i;
                while i < self.width && self.cell(i, j) == Cell::Occupied {
                    i += 1;
                }
                let start = open.get(&(a, i)).copied().unwrap_or(j);
                next.insert((a, i), start);
            }
            for (&(a, b), &start) in &open {
                if !next.contains_key(&(a, b)) {
                    if out.len() == max {
                        return Err(max.saturating_add(1));
                    }
                    out.push(self.rect(a, b, start, j));
                }
            }
            std::mem::swap(&mut open, &mut next);
        }
        // The order of a row's closings follows the hash map: sort for a
        // world that is the same on every run.
        out.sort_by(|p, q| {
            (p.centre_in_map[1], p.centre_in_map[0])
                .partial_cmp(&(q.centre_in_map[1], q.centre_in_map[0]))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        Ok(out)
    }

    fn rect(&self, i0: usize, i1: usize, j0: usize, j1: usize) -> CellRect {
        let r = self.resolution_m;
        CellRect {
            centre_in_map: self
                .grid_to_map([0.5 * (i0 + i1) as f64 * r, 0.5 * (j0 + j1) as f64 * r]),
            length_m: (i1 - i0) as f64 * r,
            width_m: (j1 - j0) as f64 * r,
            yaw_rad: self.origin.yaw_rad,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows_top_first: &[&str], yaw_rad: f64) -> OccupancyGrid {
        let h = rows_top_first.len();
        let w = rows_top_first[0].len();
        let mut data = vec![0i8; w * h];
        for (k, row) in rows_top_first.iter().enumerate() {
            for (i, ch) in row.chars().enumerate() {
                data[(h - 1 - k) * w + i] = match ch {
                    '#' => 100,
                    '?' => -1,
                    _ => 0,
                };
            }
        }
        let origin = MapOrigin {
            x_m: 1.0,
            y_m: -2.0,
            yaw_rad,
        };
        OccupancyGrid::new(w, h, 0.1, origin, data).unwrap()
    }

    fn inside(r: &CellRect, p: [f64; 2]) -> bool {
        let (s, c) = r.yaw_rad.sin_cos();
        let (dx, dy) = (p[0] - r.centre_in_map[0], p[1] - r.centre_in_map[1]);
        let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
        u.abs() < 0.5 * r.length_m && v.abs() < 0.5 * r.width_m
    }

    #[test]
    fn rectangles_cover_exactly_the_occupied_cells() {
        for yaw in [0.0, 0.7] {
            let g = grid(
                &[
                    "##########",
                    "#....?...#",
                    "#.##.....#",
                    "#.##..#..#",
                    "#.....#...",
                    "####..####",
                ],
                yaw,
            );
            let rects = g.occupied_rectangles();
            for j in 0..g.height() {
                for i in 0..g.width() {
                    let c = g.cell_centre_in_map(i, j);
                    let n = rects.iter().filter(|r| inside(r, c)).count();
                    let want = usize::from(g.cell(i, j) == Cell::Occupied);
                    assert_eq!(n, want, "cell ({i}, {j}) in {n} rectangles");
                }
            }
            // The 2 × 2 block is one rectangle, the wall rows one each.
            assert!(rects.len() <= 9, "{} rectangles", rects.len());
        }
    }

    #[test]
    fn cells_and_points_agree() {
        let g = grid(&["#..", "..#"], 0.3);
        for (i, j) in [(0, 0), (2, 1), (1, 0)] {
            let c = g.cell_centre_in_map(i, j);
            assert_eq!(g.cell_containing(c), Some((i, j)));
            let back = g.grid_to_map(g.map_to_grid(c));
            assert!((back[0] - c[0]).abs() < 1e-12 && (back[1] - c[1]).abs() < 1e-12);
        }
        // Row 0 is the image's bottom row.
        assert_eq!(g.cell(2, 0), Cell::Occupied);
        assert_eq!(g.cell(0, 1), Cell::Occupied);
        assert_eq!(g.cell(5, 0), Cell::Unknown);
        assert_eq!(g.cell_containing([f64::NAN, 0.0]), None);
        assert_eq!(g.cell_containing([-100.0, 0.0]), None);
    }

    #[test]
    fn bad_grids_are_named() {
        let o = MapOrigin {
            x_m: 0.0,
            y_m: 0.0,
            yaw_rad: 0.0,
        };
        for (g, named) in [
            (OccupancyGrid::new(0, 3, 0.05, o, vec![]), "size"),
            (OccupancyGrid::new(2, 2, 0.05, o, vec![0; 3]), "data"),
            (OccupancyGrid::new(2, 1, 0.05, o, vec![0, 101]), "cell 1"),
            (OccupancyGrid::new(1, 1, f64::NAN, o, vec![0]), "resolution"),
            (
                OccupancyGrid::new(1 << 14, 1 << 14, 0.05, o, vec![]),
                "more than",
            ),
        ] {
            let e = g.unwrap_err().to_string();
            assert!(e.contains(named), "{named}: {e}");
        }
    }
}
