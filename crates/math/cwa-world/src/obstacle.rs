//! Obstacles as declared in a scenario, validated into parry2d shapes.

use crate::error::WorldError;
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::shape::{Ball, ConvexPolygon, Cuboid, SharedShape};
use serde::{Deserialize, Serialize};

/// An obstacle in a scenario file (`[[world.obstacles]]`), metres/degrees.
///
/// ```toml
/// [[world.obstacles]]
/// name = "bin"
/// shape = "circle"
/// x_m = 4.0
/// y_m = 0.8
/// radius_m = 0.3
///
/// [[world.obstacles]]
/// name = "wall"
/// shape = "rectangle"        # centre, size, rotation
/// x_m = 8.0
/// y_m = 0.0
/// length_m = 0.2             # along its own x axis
/// width_m = 3.0
/// angle_deg = 0.0
///
/// [[world.obstacles]]
/// name = "table"
/// shape = "polygon"          # convex, counter-clockwise or clockwise
/// points = [[2.0, 2.0], [3.0, 2.0], [3.0, 3.0]]
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum ObstacleSpec {
    /// A circle (a bin, a pillar).
    Circle {
        /// Name used in messages and traces.
        #[serde(default)]
        name: Option<String>,
        /// Centre x, m.
        x_m: f64,
        /// Centre y, m.
        y_m: f64,
        /// Radius, m (> 0).
        radius_m: f64,
    },
    /// A rectangle, axis-aligned or rotated (walls, boxes, door posts).
    Rectangle {
        /// Name.
        #[serde(default)]
        name: Option<String>,
        /// Centre x, m.
        x_m: f64,
        /// Centre y, m.
        y_m: f64,
        /// Side along its own x axis, m (> 0).
        length_m: f64,
        /// Side along its own y axis, m (> 0).
        width_m: f64,
        /// Rotation, degrees counter-clockwise.
        #[serde(default)]
        angle_deg: f64,
    },
    /// A convex polygon.
    Polygon {
        /// Name.
        #[serde(default)]
        name: Option<String>,
        /// Vertices `[x_m, y_m]`, at least 3, convex.
        #[serde(deserialize_with = "cwa_path::serde_points::vec")]
        points: Vec<[f64; 2]>,
    },
}

/// A named line (a target line, section 5.5.2), metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LineSpec {
    /// Name the scenario refers to.
    pub name: String,
    /// One end `[x_m, y_m]`.
    #[serde(deserialize_with = "cwa_path::serde_points::one")]
    pub from: [f64; 2],
    /// The other end.
    #[serde(deserialize_with = "cwa_path::serde_points::one")]
    pub to: [f64; 2],
}

/// A validated obstacle: a shape at a pose.
#[derive(Clone)]
pub struct Obstacle {
    /// Its name.
    pub name: String,
    /// parry2d shape.
    pub shape: SharedShape,
    /// Where it is.
    pub pose: Pose,
}

impl std::fmt::Debug for Obstacle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Obstacle")
            .field("name", &self.name)
            .finish()
    }
}

fn bad(name: &str, message: impl Into<String>) -> WorldError {
    WorldError::Obstacle {
        name: name.to_string(),
        message: message.into(),
    }
}

fn finite(name: &str, what: &str, v: f64) -> Result<(), WorldError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(bad(name, format!("{what} must be finite, got {v}")))
    }
}

impl ObstacleSpec {
    /// The obstacle's name, or `#index` if it has none.
    pub fn label(&self, index: usize) -> String {
        let n = match self {
            ObstacleSpec::Circle { name, .. }
            | ObstacleSpec::Rectangle { name, .. }
            | ObstacleSpec::Polygon { name, .. } => name,
        };
        n.clone().unwrap_or_else(|| format!("#{index}"))
    }

    /// The outline as a closed list of world points (for drawing; a circle
    /// as 48 points).
    pub fn outline(&self) -> Vec<[f64; 2]> {
        match *self {
            ObstacleSpec::Circle {
                x_m, y_m, radius_m, ..
            } => (0..=48)
                .map(|i| {
                    let a = i as f64 / 48.0 * std::f64::consts::TAU;
                    [x_m + radius_m * a.cos(), y_m + radius_m * a.sin()]
                })
                .collect(),
            ObstacleSpec::Rectangle {
                x_m,
                y_m,
                length_m,
                width_m,
                angle_deg,
                ..
            } => {
                let (s, c) = angle_deg.to_radians().sin_cos();
                [
                    (1.0, 1.0),
                    (-1.0, 1.0),
                    (-1.0, -1.0),
                    (1.0, -1.0),
                    (1.0, 1.0),
                ]
                .iter()
                .map(|&(u, v)| {
                    let (dx, dy) = (0.5 * length_m * u, 0.5 * width_m * v);
                    [x_m + c * dx - s * dy, y_m + s * dx + c * dy]
                })
                .collect()
            }
            ObstacleSpec::Polygon { ref points, .. } => {
                points.iter().chain(points.first()).copied().collect()
            }
        }
    }

    /// Validates and builds the parry2d shape; errors name the obstacle.
    pub fn build(&self, index: usize) -> Result<Obstacle, WorldError> {
        let name = self.label(index);
        let n = name.as_str();
        let (shape, pose) = match *self {
            ObstacleSpec::Circle {
                x_m, y_m, radius_m, ..
            } => circle(n, x_m, y_m, radius_m)?,
            ObstacleSpec::Rectangle {
                x_m,
                y_m,
                length_m,
                width_m,
                angle_deg,
                ..
            } => rectangle(n, x_m, y_m, length_m, width_m, angle_deg)?,
            ObstacleSpec::Polygon { ref points, .. } => polygon(n, points)?,
        };
        Ok(Obstacle { name, shape, pose })
    }
}

/// A circle of `radius_m` centred on `(x_m, y_m)`; errors name obstacle `n`.
fn circle(n: &str, x_m: f64, y_m: f64, radius_m: f64) -> Result<(SharedShape, Pose), WorldError> {
    finite(n, "x_m", x_m)?;
    finite(n, "y_m", y_m)?;
    if !(radius_m.is_finite() && radius_m > 0.0) {
        return Err(bad(
            n,
            format!("radius_m must be a finite number > 0, got {radius_m}"),
        ));
    }
    Ok((
        SharedShape::new(Ball::new(radius_m)),
        Pose::translation(x_m, y_m),
    ))
}

/// A rectangle `length_m × width_m` centred on `(x_m, y_m)`, turned by
/// `angle_deg` counter-clockwise; errors name obstacle `n`.
fn rectangle(
    n: &str,
    x_m: f64,
    y_m: f64,
    length_m: f64,
    width_m: f64,
    angle_deg: f64,
) -> Result<(SharedShape, Pose), WorldError> {
    finite(n, "x_m", x_m)?;
    finite(n, "y_m", y_m)?;
    finite(n, "angle_deg", angle_deg)?;
    for (what, v) in [("length_m", length_m), ("width_m", width_m)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(
                n,
                format!("{what} must be a finite number > 0, got {v}"),
            ));
        }
    }
    Ok((
        SharedShape::new(Cuboid::new(Vector::new(0.5 * length_m, 0.5 * width_m))),
        Pose::new(Vector::new(x_m, y_m), angle_deg.to_radians()),
    ))
}

/// A convex polygon of `points` (world frame, either orientation); errors
/// name obstacle `n`.
fn polygon(n: &str, points: &[[f64; 2]]) -> Result<(SharedShape, Pose), WorldError> {
    if points.len() < 3 {
        return Err(bad(
            n,
            format!("a polygon needs at least 3 points, got {}", points.len()),
        ));
    }
    for (i, p) in points.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(bad(n, format!("point {i} is not finite")));
        }
    }
    let pts = counter_clockwise(n, points)?;
    if !is_convex(&pts) {
        return Err(bad(
            n,
            "the polygon is not convex; split it into convex pieces",
        ));
    }
    let poly = ConvexPolygon::from_convex_polyline(pts)
        .ok_or_else(|| bad(n, "the polygon is degenerate"))?;
    Ok((SharedShape::new(poly), Pose::IDENTITY))
}

/// The vertices turned counter-clockwise by the sign of the shoelace area
/// `A = ½ Σ (x_i y_{i+1} − x_{i+1} y_i)`; a degenerate polygon (`|A| < 1e-9`)
/// is refused, naming obstacle `n`.
fn counter_clockwise(n: &str, points: &[[f64; 2]]) -> Result<Vec<Vector>, WorldError> {
    let mut pts: Vec<Vector> = points.iter().map(|p| Vector::new(p[0], p[1])).collect();
    // Signed area: orient counter-clockwise, reject degenerate.
    let area: f64 = (0..pts.len())
        .map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
        * 0.5;
    if area.abs() < 1e-9 {
        return Err(bad(n, "the polygon is degenerate (zero area)"));
    }
    if area < 0.0 {
        pts.reverse();
    }
    Ok(pts)
}

/// Whether the counter-clockwise vertices `pts` make a convex polygon.
///
/// Convex exactly when every turn is to the left (or straight on, never
/// back) *and* the turns add up to one full turn: a star such as a
/// pentagram turns left at every vertex but twice round (4π).
fn is_convex(pts: &[Vector]) -> bool {
    let m = pts.len();
    let mut turning = 0.0;
    for i in 0..m {
        let (a, b, c) = (pts[i], pts[(i + 1) % m], pts[(i + 2) % m]);
        let (e1, e2) = (b - a, c - b);
        let cross = e1.perp_dot(e2);
        let dot = e1.dot(e2);
        if cross < 0.0 || (cross == 0.0 && dot <= 0.0) {
            return false;
        }
        turning += cross.atan2(dot);
    }
    (turning - std::f64::consts::TAU).abs() < std::f64::consts::PI
}
