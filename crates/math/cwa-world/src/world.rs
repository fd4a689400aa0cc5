//! The world: obstacles and named lines; distance and ray queries.

use crate::broad_phase::{Aabb2, BroadPhase};
use crate::error::{param, WorldError};
use crate::footprint::Footprint;
use crate::obstacle::{LineSpec, Obstacle, ObstacleSpec};
use cwa_path::Vec2;
use parry2d_f64::math::Vector;
use parry2d_f64::query::{self, Ray};

/// Closer than this counts as touching (rounding of exact contact), m.
pub const CONTACT_TOLERANCE_M: f64 = 1e-9;

/// Clearance of the footprint at one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Clearance {
    /// Shortest distance from the footprint to any obstacle, m (0 when
    /// touching or overlapping; +∞ with no obstacles).
    pub min_m: f64,
    /// The footprint touches (within [`CONTACT_TOLERANCE_M`]) or overlaps an obstacle.
    pub collided: bool,
    /// The nearest obstacle's index in [`World::obstacles`].
    pub nearest: Option<usize>,
}

/// Obstacles and lines.
#[derive(Debug, Clone, Default)]
pub struct World {
    obstacles: Vec<Obstacle>,
    outlines: Vec<Vec<[f64; 2]>>,
    /// Each obstacle's bounding circle (centre, radius), for culling.
    bounds: Vec<(Vec2, f64)>,
    /// The obstacles' boxes in a tree (the broad phase, docs/WORLD.md).
    broad: BroadPhase,
    lines: Vec<(String, Vec2, Vec2)>,
}

/// The bounding circle of an outline: its box's centre and the farthest
/// vertex from it (a polygon's vertices; a circle's outline has its
/// vertices on the circle), widened by 1 µm for rounding.
fn bounding_circle(outline: &[[f64; 2]]) -> (Vec2, f64) {
    let (mut lo, mut hi) = (Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY));
    for p in outline {
        let q = Vec2::new(p[0], p[1]);
        lo = lo.inf(&q);
        hi = hi.sup(&q);
    }
    let c = 0.5 * (lo + hi);
    let r = outline
        .iter()
        .map(|p| (Vec2::new(p[0], p[1]) - c).norm())
        .fold(0.0, f64::max);
    (c, r * (1.0 + 1e-9) + 1e-6)
}

fn specs_outlines(specs: &[ObstacleSpec]) -> Vec<Vec<[f64; 2]>> {
    specs.iter().map(ObstacleSpec::outline).collect()
}

pub(crate) fn v(p: Vec2) -> Vector {
    Vector::new(p.x, p.y)
}

impl World {
    /// Builds the world; errors name the obstacle or line.
    pub fn new(obstacles: &[ObstacleSpec], lines: &[LineSpec]) -> Result<Self, WorldError> {
        let obstacles_specs = obstacles;
        let obstacles = obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| o.build(i))
            .collect::<Result<Vec<_>, _>>()?;
        let mut ls = Vec::new();
        for l in lines {
            let (a, b) = (Vec2::new(l.from[0], l.from[1]), Vec2::new(l.to[0], l.to[1]));
            if !(a.iter().chain(b.iter()).all(|c| c.is_finite())) || (a - b).norm() < 1e-9 {
                return Err(param(
                    &format!("world.lines.{}", l.name),
                    "needs two distinct finite end points",
                ));
            }
            ls.push((l.name.clone(), a, b));
        }
        let outlines = specs_outlines(obstacles_specs);
        let bounds = outlines.iter().map(|o| bounding_circle(o)).collect();
        let broad = BroadPhase::new(
            obstacles
                .iter()
                .map(|o| Aabb2::of_shape(o.shape.as_ref(), &o.pose))
                .collect(),
        );
        Ok(Self {
            obstacles,
            outlines,
            bounds,
            broad,
            lines: ls,
        })
    }

    /// A lower bound, m, of the distance from `footprint` (VCP at
    /// `position_in_world`, heading `heading_rad`) to obstacle `index`: the
    /// gap between their bounding circles, `|c_f − c_o| − r_f − r_o`
    /// (≤ [`World::distance_to`]; `None` for no such obstacle).
    pub fn distance_lower_bound(
        &self,
        footprint: &Footprint,
        position_in_world: Vec2,
        heading_rad: f64,
        index: usize,
    ) -> Option<f64> {
        let (c, r) = self.bounds.get(index)?;
        let (fc, fr) = footprint.bounding_circle(position_in_world, heading_rad);
        Some((fc - c).norm() - fr - r)
    }

    /// Whether there is nothing in it.
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }

    /// The obstacles.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// Obstacle outlines (closed point lists) for drawing.
    pub fn outlines(&self) -> &[Vec<[f64; 2]>] {
        &self.outlines
    }

    /// The named lines.
    pub fn lines(&self) -> impl Iterator<Item = (&str, Vec2, Vec2)> {
        self.lines.iter().map(|(n, a, b)| (n.as_str(), *a, *b))
    }

    /// A named line's end points.
    pub fn line(&self, name: &str) -> Option<(Vec2, Vec2)> {
        self.lines.iter().find(|l| l.0 == name).map(|l| (l.1, l.2))
    }

    /// Clearance of `footprint` with its VCP at `position_in_world`,
    /// heading `heading_rad` (parry2d distance queries): the least distance
    /// to any obstacle and the least index reaching it, exactly as asking
    /// every obstacle in index order, but asking only those the broad phase
    /// cannot rule out (their box and bounding circle no farther than the
    /// best so far). Allocates nothing.
    pub fn clearance(
        &self,
        footprint: &Footprint,
        position_in_world: Vec2,
        heading_rad: f64,
    ) -> Clearance {
        let shape = footprint.shape();
        let pose = footprint.pose_in_world(position_in_world, heading_rad);
        let query = Aabb2::of_shape(&shape, &pose);
        let (fc, fr) = footprint.bounding_circle(position_in_world, heading_rad);
        let (min_m, nearest) = self.broad.nearest(&query, |i, best| {
            let (o, (c, r)) = (&self.obstacles[i], self.bounds[i]);
            // The bounding circles' gap beyond the best: it cannot win.
            if (fc - c).norm() - fr - r > best {
                return f64::INFINITY;
            }
            query::distance(&pose, &shape, &o.pose, o.shape.as_ref())
                .map(|d| d.distance)
                .unwrap_or(f64::INFINITY)
        });
        Clearance {
            min_m,
            collided: nearest.is_some() && min_m <= CONTACT_TOLERANCE_M,
            nearest,
        }
    }

    /// The index of the obstacle named `name` in [`World::obstacles`].
    pub fn obstacle_index(&self, name: &str) -> Option<usize> {
        self.obstacles.iter().position(|o| o.name == name)
    }

    /// Shortest distance, m, from `footprint` (VCP at `position_in_world`,
    /// heading `heading_rad`) to obstacle `index` alone (0 when touching or
    /// overlapping; `None` for no such obstacle). Allocates nothing.
    pub fn distance_to(
        &self,
        footprint: &Footprint,
        position_in_world: Vec2,
        heading_rad: f64,
        index: usize,
    ) -> Option<f64> {
        let o = self.obstacles.get(index)?;
        let pose = footprint.pose_in_world(position_in_world, heading_rad);
        Some(
            query::distance(&pose, &footprint.shape(), &o.pose, o.shape.as_ref())
                .map(|d| d.distance)
                .unwrap_or(f64::INFINITY),
        )
    }

    /// Whether `footprint` (VCP at `position_in_world`, heading
    /// `heading_rad`) touches or overlaps an obstacle: some distance
    /// within the contact tolerance (as [`World::clearance`]'s
    /// `collided`), asking only the obstacles whose box lies within the
    /// tolerance of the footprint's. Allocates nothing (the simulated chair
    /// asks it every step).
    pub fn in_contact(
        &self,
        footprint: &Footprint,
        position_in_world: Vec2,
        heading_rad: f64,
    ) -> bool {
        let shape = footprint.shape();
        let pose = footprint.pose_in_world(position_in_world, heading_rad);
        let query = Aabb2::of_shape(&shape, &pose);
        self.broad.any_near(&query, CONTACT_TOLERANCE_M, |i| {
            let o = &self.obstacles[i];
            query::distance(&pose, &shape, &o.pose, o.shape.as_ref())
                .is_ok_and(|d| d.distance <= CONTACT_TOLERANCE_M)
        })
    }

    /// Distance along the ray from `origin` in unit direction `dir` to the
    /// first obstacle within `max_m`, or `None` (solid: an origin inside an
    /// obstacle reads 0): the least parry2d ray hit over all obstacles,
    /// asking only those whose box the ray enters before the best hit so
    /// far. Allocates nothing.
    pub fn ray_cast(&self, origin: Vec2, dir: Vec2, max_m: f64) -> Option<f64> {
        let ray = Ray::new(v(origin), v(dir));
        self.broad.ray(origin, dir, max_m, |i| {
            let o = &self.obstacles[i];
            o.shape.cast_ray(&o.pose, &ray, max_m, true)
        })
    }

    /// [`World::ray_cast`] asking only the obstacles `candidates` (indices
    /// into [`World::obstacles`]; unknown ones are ignored). The same as
    /// `ray_cast` whenever `candidates` holds every obstacle whose box the
    /// ray meets within `max_m` (the sensor ring gathers them once a scan).
    pub fn ray_cast_among(
        &self,
        candidates: &[u32],
        origin: Vec2,
        dir: Vec2,
        max_m: f64,
    ) -> Option<f64> {
        let ray = Ray::new(v(origin), v(dir));
        let mut best: Option<f64> = None;
        for &i in candidates {
            let (Some(o), Some(b)) = (
                self.obstacles.get(i as usize),
                self.broad.bounds_of(i as usize),
            ) else {
                continue;
            };
            let reach = best.unwrap_or(max_m);
            if b.ray_entry(origin, dir, reach).is_none() {
                continue;
            }
            if let Some(t) = o.shape.cast_ray(&o.pose, &ray, max_m, true) {
                best = Some(best.map_or(t, |b| b.min(t)));
            }
        }
        best
    }

    /// Replaces `out` with the obstacles (indices, ascending) whose
    /// widened box meets the axis-aligned square of half side `half_m`
    /// about `centre` (a superset of those within `half_m` of it).
    /// Allocates only if `out` must grow.
    pub fn obstacles_near(&self, centre: Vec2, half_m: f64, out: &mut Vec<u32>) {
        self.broad.overlapping(&Aabb2::around(centre, half_m), out);
    }

    /// Obstacle `index`'s widened axis-aligned box `(lo, hi)`, m (`None`
    /// for no such obstacle).
    pub fn obstacle_box(&self, index: usize) -> Option<(Vec2, Vec2)> {
        self.broad.bounds_of(index).map(|b| (b.lo, b.hi))
    }

    /// An upper bound of how many obstacles (their widened boxes) a square
    /// of half side `radius_m` anywhere can meet, so a disc of that radius
    /// too: the boxes counted on a grid of cells of side `radius_m`, the
    /// fullest 3 × 3 block, plus boxes over more than 64 cells counted
    /// everywhere. For bounding work, e.g. the obstacles a sensor ring of
    /// reach `radius_m` gathers ([`World::obstacles_near`]); allocates.
    pub fn most_obstacles_within(&self, radius_m: f64) -> usize {
        self.broad.most_within(radius_m)
    }

    /// Signed distance from the footprint's front border to the named line
    /// (section 5.5.2), along the chair's heading: positive while the line
    /// is still ahead of the front border, negative once the front has
    /// crossed it (and stays so as the whole chair passes). With `n` the
    /// line's unit normal turned to face the heading `h` (`n·h ≥ 0`), it is
    /// `min(n·(a − c_l), n·(a − c_r))` for a point `a` of the line and the
    /// front corners `c_l`, `c_r`. `None` for an unknown line.
    pub fn front_to_line(
        &self,
        footprint: &Footprint,
        position_in_world: Vec2,
        heading_rad: f64,
        line: &str,
    ) -> Option<f64> {
        let (a, b) = self.line(line)?;
        let mut n = cwa_path::rot90((b - a).normalize());
        let h = Vec2::new(heading_rad.cos(), heading_rad.sin());
        if n.dot(&h) < 0.0 {
            n = -n;
        }
        let (fl, fr) = footprint.front_corners(position_in_world, heading_rad);
        Some((a - fl).dot(&n).min((a - fr).dot(&n)))
    }
}
