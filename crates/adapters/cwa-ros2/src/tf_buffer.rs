//! A transform buffer in the plane, as tf2's (REP 105: `map → odom →
//! base_link → sensor frames`), pure and clock-free: time enters only as
//! the samples' stamps and the time asked for.
//!
//! Each edge `parent → child` holds the child's pose in the parent
//! ([`Transform2`]: `x`, `y` and the yaw of the quaternion). Samples from
//! `/tf` are kept for a window (`window_ns` behind the edge's newest, the
//! newest always kept) and interpolated between; a sample from
//! `/tf_static` is latched: one value, valid at every time. The frames form
//! a tree: a child has one parent, and no edge may close a cycle.
//! [`TfBuffer::lookup`] gives `target → source` (the source frame's pose in
//! the target frame) along any chain through their common ancestor, at the
//! latest common time or a given one, or a [`TfError`] naming the missing
//! or too-old edge.

use crate::msgs::geometry::TransformStamped;
use crate::msgs::Time;
use std::collections::{HashMap, VecDeque};
use std::f64::consts::{PI, TAU};
use thiserror::Error;

/// `ψ` wrapped into `(−π, π]`.
fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

/// A rigid transform of the plane: the pose of a child frame in its
/// parent, `p_parent = R(ψ)·p_child + (x, y)`; metres and radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform2 {
    /// Translation x, m.
    pub x_m: f64,
    /// Translation y, m.
    pub y_m: f64,
    /// Rotation about z, rad in `(−π, π]`.
    pub yaw_rad: f64,
}

impl Transform2 {
    /// No motion.
    pub const IDENTITY: Self = Self {
        x_m: 0.0,
        y_m: 0.0,
        yaw_rad: 0.0,
    };

    /// The transform `(x, y, ψ)`, the yaw wrapped into `(−π, π]`.
    pub fn new(x_m: f64, y_m: f64, yaw_rad: f64) -> Self {
        Self {
            x_m,
            y_m,
            yaw_rad: wrap(yaw_rad),
        }
    }

    /// `self ∘ b`: with `self = T_ab` and `b = T_bc`, `T_ac`:
    /// `t = t_ab + R(ψ_ab)·t_bc`, `ψ = ψ_ab + ψ_bc`.
    pub fn then(&self, b: &Self) -> Self {
        let (s, c) = self.yaw_rad.sin_cos();
        Self::new(
            self.x_m + c * b.x_m - s * b.y_m,
            self.y_m + s * b.x_m + c * b.y_m,
            self.yaw_rad + b.yaw_rad,
        )
    }

    /// `T⁻¹`: `ψ' = −ψ`, `t' = −R(−ψ)·t`.
    pub fn inverse(&self) -> Self {
        let (s, c) = self.yaw_rad.sin_cos();
        Self::new(
            -(c * self.x_m + s * self.y_m),
            s * self.x_m - c * self.y_m,
            -self.yaw_rad,
        )
    }

    /// A point of the child frame in the parent: `R(ψ)·p + t`, m.
    pub fn apply(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        let (s, c) = self.yaw_rad.sin_cos();
        (self.x_m + c * x_m - s * y_m, self.y_m + s * x_m + c * y_m)
    }

    /// Between `a` (at `r = 0`) and `b` (at `r = 1`): the translation
    /// linearly, the yaw by the shortest angle, `ψ_a + r·wrap(ψ_b − ψ_a)`.
    pub fn interpolate(a: &Self, b: &Self, r: f64) -> Self {
        Self::new(
            a.x_m + r * (b.x_m - a.x_m),
            a.y_m + r * (b.y_m - a.y_m),
            a.yaw_rad + r * wrap(b.yaw_rad - a.yaw_rad),
        )
    }
}

/// A stamp in ns since the epoch of the stamps' clock.
pub fn stamp_ns(t: &Time) -> i64 {
    i64::from(t.sec) * 1_000_000_000 + i64::from(t.nanosec)
}

/// What the buffer refuses or cannot answer; each names the edge or frame.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TfError {
    /// A frame name is empty.
    #[error("a transform with an empty frame name ('{parent}' → '{child}')")]
    EmptyFrame {
        /// The parent frame.
        parent: String,
        /// The child frame.
        child: String,
    },
    /// A translation or rotation component is not finite.
    #[error("{parent} → {child}: {field} is not finite")]
    NonFinite {
        /// The parent frame.
        parent: String,
        /// The child frame.
        child: String,
        /// The field (`transform.rotation`, …).
        field: &'static str,
    },
    /// The rotation is not a unit quaternion (`| |q|² − 1 | > 0.01`).
    #[error("{parent} → {child}: |q|² = {norm2} is not a unit quaternion")]
    NotUnitQuaternion {
        /// The parent frame.
        parent: String,
        /// The child frame.
        child: String,
        /// `|q|²`.
        norm2: f64,
    },
    /// A frame is its own parent.
    #[error("{frame} → {frame}: a frame cannot be its own parent")]
    SelfParent {
        /// The frame.
        frame: String,
    },
    /// The child has another parent already (a tree has one).
    #[error("{parent} → {child}: '{child}' already has the parent '{existing}'")]
    SecondParent {
        /// The parent offered.
        parent: String,
        /// The child frame.
        child: String,
        /// The parent it has.
        existing: String,
    },
    /// The edge would close a cycle.
    #[error("{parent} → {child}: '{parent}' descends from '{child}' (a cycle)")]
    Cycle {
        /// The parent offered.
        parent: String,
        /// The child frame.
        child: String,
    },
    /// A `/tf` sample on an edge latched by `/tf_static`, or the reverse.
    #[error("{parent} → {child}: published both on /tf and on /tf_static")]
    StaticAndDynamic {
        /// The parent frame.
        parent: String,
        /// The child frame.
        child: String,
    },
    /// No transform has mentioned the frame.
    #[error("no transform to '{frame}' is known")]
    UnknownFrame {
        /// The frame.
        frame: String,
    },
    /// Both frames are known but in different trees.
    #[error("'{target}' and '{from}' are not connected (no common ancestor)")]
    NotConnected {
        /// The target frame.
        target: String,
        /// The source frame.
        from: String,
    },
    /// The time asked for is before the edge's oldest sample kept.
    #[error(
        "{parent} → {child}: {at_ns} ns is older than the oldest sample kept ({oldest_ns} ns)"
    )]
    TooOld {
        /// The parent frame.
        parent: String,
        /// The child frame.
        child: String,
        /// The time asked for, ns.
        at_ns: i64,
        /// The oldest sample, ns.
        oldest_ns: i64,
    },
    /// The time asked for is after the edge's newest sample (no
    /// extrapolation, as tf2).
    #[error("{parent} → {child}: {at_ns} ns is after the newest sample ({newest_ns} ns)")]
    Future {
        /// The parent frame.
        parent: String,
        /// The child frame.
        child: String,
        /// The time asked for, ns.
        at_ns: i64,
        /// The newest sample, ns.
        newest_ns: i64,
    },
}

/// When to look a transform up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum At {
    /// The latest time every `/tf` edge of the chain has (tf2's time 0).
    Latest,
    /// This stamp, ns (every `/tf` edge of the chain must cover it).
    Time(i64),
}

/// A looked-up transform.
#[derive(Debug, Clone, PartialEq)]
pub struct Lookup {
    /// `target → source`: the source frame's pose in the target frame.
    pub transform: Transform2,
    /// The time it holds at, ns (`None`: every edge is static).
    pub stamp_ns: Option<i64>,
    /// The chain's `/tf` edge with the oldest newest sample, `(parent,
    /// child, newest_ns)`: the one a staleness check is about (`None`:
    /// every edge is static).
    pub limiting: Option<(String, String, i64)>,
}

/// One edge's samples, oldest first.
#[derive(Debug, Clone)]
struct Edge {
    parent: String,
    is_static: bool,
    samples: VecDeque<(i64, Transform2)>,
}

impl Edge {
    fn newest_ns(&self) -> i64 {
        self.samples.back().map_or(i64::MIN, |s| s.0)
    }

    /// The edge at `t` (static: its one value), interpolated between the
    /// samples around it.
    fn at(&self, child: &str, t: i64) -> Result<Transform2, TfError> {
        let (first, last) = match (self.samples.front(), self.samples.back()) {
            (Some(f), Some(l)) => (*f, *l),
            _ => {
                return Err(TfError::UnknownFrame {
                    frame: child.to_string(),
                })
            }
        };
        if self.is_static {
            return Ok(last.1);
        }
        if t < first.0 {
            return Err(TfError::TooOld {
                parent: self.parent.clone(),
                child: child.to_string(),
                at_ns: t,
                oldest_ns: first.0,
            });
        }
        if t > last.0 {
            return Err(TfError::Future {
                parent: self.parent.clone(),
                child: child.to_string(),
                at_ns: t,
                newest_ns: last.0,
            });
        }
        let i = self.samples.partition_point(|s| s.0 < t);
        let b = self.samples[i];
        if b.0 == t || i == 0 {
            return Ok(b.1);
        }
        let a = self.samples[i - 1];
        let r = (t - a.0) as f64 / (b.0 - a.0) as f64;
        Ok(Transform2::interpolate(&a.1, &b.1, r))
    }
}

/// The buffer (see the module docs).
#[derive(Debug, Clone)]
pub struct TfBuffer {
    window_ns: i64,
    /// By child frame: its edge from its parent.
    edges: HashMap<String, Edge>,
}

/// A frame name without a leading `/`.
fn norm(frame: &str) -> &str {
    frame.trim_start_matches('/')
}

impl TfBuffer {
    /// An empty buffer keeping `/tf` samples for `window_ns` behind each
    /// edge's newest (at least 1 ns).
    pub fn new(window_ns: i64) -> Self {
        Self {
            window_ns: window_ns.max(1),
            edges: HashMap::new(),
        }
    }

    /// Takes one `geometry_msgs/TransformStamped` (`header.frame_id` the
    /// parent, `child_frame_id` the child), from `/tf_static` if
    /// `is_static`. Refuses an empty frame, a non-finite value, a rotation
    /// that is not a unit quaternion (`| |q|² − 1 | > 0.01`), a second
    /// parent, a cycle, and a mix of `/tf` and `/tf_static` on one edge.
    /// The yaw is the quaternion's (roll and pitch, and z, are dropped: the
    /// buffer is planar).
    pub fn insert(&mut self, m: &TransformStamped, is_static: bool) -> Result<(), TfError> {
        let (parent, child) = (norm(&m.header.frame_id), norm(&m.child_frame_id));
        let names = || (parent.to_string(), child.to_string());
        if parent.is_empty() || child.is_empty() {
            let (parent, child) = names();
            return Err(TfError::EmptyFrame { parent, child });
        }
        if parent == child {
            return Err(TfError::SelfParent {
                frame: child.to_string(),
            });
        }
        let tr = &m.transform;
        let field = if !(tr.translation.x.is_finite() && tr.translation.y.is_finite()) {
            Some("transform.translation")
        } else if !tr.rotation.is_finite() {
            Some("transform.rotation")
        } else {
            None
        };
        if let Some(field) = field {
            let (parent, child) = names();
            return Err(TfError::NonFinite {
                parent,
                child,
                field,
            });
        }
        let q = &tr.rotation;
        let norm2 = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
        if (norm2 - 1.0).abs() > 0.01 {
            let (parent, child) = names();
            return Err(TfError::NotUnitQuaternion {
                parent,
                child,
                norm2,
            });
        }
        let value = Transform2::new(tr.translation.x, tr.translation.y, q.yaw_rad());
        let t = stamp_ns(&m.header.stamp);
        match self.edges.get(child) {
            Some(e) if e.parent != parent => {
                let (parent, child) = names();
                return Err(TfError::SecondParent {
                    parent,
                    child,
                    existing: e.parent.clone(),
                });
            }
            Some(e) if e.is_static != is_static => {
                let (parent, child) = names();
                return Err(TfError::StaticAndDynamic { parent, child });
            }
            Some(_) => {}
            None => {
                // A new edge: the parent must not descend from the child.
                let mut f = parent;
                while let Some(e) = self.edges.get(f) {
                    if e.parent == child {
                        let (parent, child) = names();
                        return Err(TfError::Cycle { parent, child });
                    }
                    f = &e.parent;
                }
            }
        }
        let window = self.window_ns;
        let e = self.edges.entry(child.to_string()).or_insert_with(|| Edge {
            parent: parent.to_string(),
            is_static,
            samples: VecDeque::new(),
        });
        if is_static {
            e.samples.clear();
            e.samples.push_back((t, value));
            return Ok(());
        }
        let i = e.samples.partition_point(|s| s.0 < t);
        match e.samples.get(i) {
            Some(s) if s.0 == t => e.samples[i] = (t, value),
            _ => e.samples.insert(i, (t, value)),
        }
        let newest = e.newest_ns();
        while e.samples.len() > 1 && e.samples.front().is_some_and(|s| s.0 < newest - window) {
            e.samples.pop_front();
        }
        Ok(())
    }

    /// The chain from `frame` up to its root: the frames, `frame` first.
    fn ancestors<'a>(&'a self, frame: &'a str) -> Vec<&'a str> {
        let mut out = vec![frame];
        let mut f = frame;
        while let Some(e) = self.edges.get(f) {
            f = &e.parent;
            out.push(f);
        }
        out
    }

    /// Whether any transform has named `frame`.
    pub fn knows(&self, frame: &str) -> bool {
        let f = norm(frame);
        self.edges.contains_key(f) || self.edges.values().any(|e| e.parent == f)
    }

    /// `target → source`, the source frame's pose in the target frame:
    /// with `c` their nearest common ancestor and `T_c,f` the composition
    /// of the edges from `c` down to `f` (each at the lookup's time),
    /// `T_target,source = T_c,target⁻¹ ∘ T_c,source`. [`At::Latest`] takes
    /// the chain's latest common time (the oldest newest sample of its
    /// `/tf` edges); [`At::Time`] a given stamp, which every `/tf` edge of
    /// the chain must cover ([`TfError::TooOld`], [`TfError::Future`]).
    pub fn lookup(&self, target: &str, source: &str, at: At) -> Result<Lookup, TfError> {
        let (target, source) = (norm(target), norm(source));
        for f in [target, source] {
            if !self.knows(f) {
                return Err(TfError::UnknownFrame {
                    frame: f.to_string(),
                });
            }
        }
        let up_t = self.ancestors(target);
        let up_s = self.ancestors(source);
        let (it, is) = up_t
            .iter()
            .enumerate()
            .find_map(|(i, f)| up_s.iter().position(|g| g == f).map(|j| (i, j)))
            .ok_or_else(|| TfError::NotConnected {
                target: target.to_string(),
                from: source.to_string(),
            })?;
        // The edges of the chain, each named by its child.
        let chain: Vec<&str> = up_t[..it].iter().chain(&up_s[..is]).copied().collect();
        let mut limiting: Option<(String, String, i64)> = None;
        for child in &chain {
            if let Some(e) = self.edges.get(*child) {
                let n = e.newest_ns();
                if !e.is_static && limiting.as_ref().is_none_or(|l| n < l.2) {
                    limiting = Some((e.parent.clone(), child.to_string(), n));
                }
            }
        }
        let t = match at {
            At::Time(t) => Some(t),
            At::Latest => limiting.as_ref().map(|l| l.2),
        };
        let down = |ups: &[&str]| -> Result<Transform2, TfError> {
            let mut acc = Transform2::IDENTITY;
            for child in ups.iter().rev() {
                let e = self
                    .edges
                    .get(*child)
                    .ok_or_else(|| TfError::UnknownFrame {
                        frame: child.to_string(),
                    })?;
                acc = acc.then(&e.at(child, t.unwrap_or(0))?);
            }
            Ok(acc)
        };
        let c_target = down(&up_t[..it])?;
        let c_source = down(&up_s[..is])?;
        Ok(Lookup {
            transform: c_target.inverse().then(&c_source),
            stamp_ns: t,
            limiting,
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::msgs::geometry::{Quaternion, Transform, Vector3};
    use crate::msgs::Header;

    /// A transform `parent → child` at `t_ns` (for the tests here and in
    /// `frames`).
    pub(crate) fn tf(
        parent: &str,
        child: &str,
        t_ns: i64,
        x: f64,
        y: f64,
        yaw: f64,
    ) -> TransformStamped {
        TransformStamped {
            header: Header {
                stamp: Time {
                    sec: (t_ns / 1_000_000_000) as i32,
                    nanosec: (t_ns % 1_000_000_000) as u32,
                },
                frame_id: parent.into(),
            },
            child_frame_id: child.into(),
            transform: Transform {
                translation: Vector3 { x, y, z: 0.0 },
                rotation: Quaternion::from_yaw(yaw),
            },
        }
    }

    fn close(a: Transform2, x: f64, y: f64, yaw: f64) {
        assert!(
            (a.x_m - x).abs() < 1e-12
                && (a.y_m - y).abs() < 1e-12
                && (a.yaw_rad - yaw).abs() < 1e-12,
            "{a:?} against ({x}, {y}, {yaw})"
        );
    }

    const S: i64 = 1_000_000_000;

    #[test]
    fn a_chain_composes_as_computed_by_hand() {
        let mut b = TfBuffer::new(10 * S);
        // map → odom: (2, 1), turned 90°; odom → base_link: (1, 0), turned 90°.
        b.insert(&tf("map", "odom", S, 2.0, 1.0, PI / 2.0), false)
            .unwrap();
        b.insert(&tf("odom", "base_link", S, 1.0, 0.0, PI / 2.0), false)
            .unwrap();
        // base_link → sonar_00: (0.3, 0) ahead, static.
        b.insert(&tf("base_link", "sonar_00", 0, 0.3, 0.0, 0.0), true)
            .unwrap();
        // By hand: odom's x axis is map's y, so base_link sits at
        // (2 + 0, 1 + 1) = (2, 2), facing π (west); the sonar 0.3 m ahead
        // of it, west: (1.7, 2).
        let l = b.lookup("map", "base_link", At::Latest).unwrap();
        close(l.transform, 2.0, 2.0, PI);
        let l = b.lookup("map", "sonar_00", At::Latest).unwrap();
        close(l.transform, 1.7, 2.0, PI);
        assert_eq!(l.stamp_ns, Some(S));
        // Through the common ancestor odom: the sonar in odom is
        // (1, 0.3) facing north.
        let l = b.lookup("odom", "sonar_00", At::Time(S)).unwrap();
        close(l.transform, 1.0, 0.3, PI / 2.0);
        // Static only: valid at every time.
        let l = b.lookup("base_link", "sonar_00", At::Time(123)).unwrap();
        assert_eq!((l.stamp_ns, l.limiting), (Some(123), None));
        assert_eq!(
            b.lookup("base_link", "sonar_00", At::Latest)
                .unwrap()
                .stamp_ns,
            None
        );
    }

    #[test]
    fn the_reverse_lookup_is_the_inverse() {
        let mut b = TfBuffer::new(10 * S);
        b.insert(&tf("map", "odom", S, 2.0, -1.0, 0.7), false)
            .unwrap();
        b.insert(&tf("odom", "base_link", S, 0.5, 3.0, -2.0), false)
            .unwrap();
        let ab = b.lookup("map", "base_link", At::Latest).unwrap().transform;
        let ba = b.lookup("base_link", "map", At::Latest).unwrap().transform;
        close(ab.then(&ba), 0.0, 0.0, 0.0);
        // A point in base_link taken to map and back by hand.
        let (px, py) = ab.apply(1.0, 2.0);
        let (qx, qy) = ba.apply(px, py);
        assert!((qx - 1.0).abs() < 1e-12 && (qy - 2.0).abs() < 1e-12);
        close(
            b.lookup("odom", "odom", At::Latest).unwrap().transform,
            0.0,
            0.0,
            0.0,
        );
    }

    #[test]
    fn samples_interpolate_linearly_and_by_the_shortest_angle() {
        let mut b = TfBuffer::new(10 * S);
        b.insert(&tf("odom", "base_link", S, 0.0, 0.0, 3.0), false)
            .unwrap();
        b.insert(&tf("odom", "base_link", 3 * S, 4.0, -2.0, -3.0), false)
            .unwrap();
        // A quarter of the way: (1, −0.5); from 3 rad the short way
        // (through π) by 2π − 6 rad, a quarter of it.
        let l = b.lookup("odom", "base_link", At::Time(S + S / 2)).unwrap();
        close(l.transform, 1.0, -0.5, 3.0 + 0.25 * (TAU - 6.0));
        // Out of order in: still in order.
        b.insert(&tf("odom", "base_link", 2 * S, 9.0, 9.0, 0.0), false)
            .unwrap();
        close(
            b.lookup("odom", "base_link", At::Time(2 * S))
                .unwrap()
                .transform,
            9.0,
            9.0,
            0.0,
        );
    }

    #[test]
    fn a_missing_or_too_old_edge_is_named() {
        let mut b = TfBuffer::new(2 * S);
        b.insert(&tf("odom", "base_link", S, 0.0, 0.0, 0.0), false)
            .unwrap();
        assert_eq!(
            b.lookup("map", "base_link", At::Latest).unwrap_err(),
            TfError::UnknownFrame {
                frame: "map".into()
            }
        );
        b.insert(&tf("map", "world_x", S, 0.0, 0.0, 0.0), false)
            .unwrap();
        assert!(matches!(
            b.lookup("map", "base_link", At::Latest).unwrap_err(),
            TfError::NotConnected { .. }
        ));
        for k in 2..=5 {
            b.insert(&tf("odom", "base_link", k * S, 0.0, 0.0, 0.0), false)
                .unwrap();
        }
        // The window is 2 s behind the newest (5 s): 1 s and 2 s are gone.
        let e = b.lookup("odom", "base_link", At::Time(2 * S)).unwrap_err();
        assert_eq!(
            e,
            TfError::TooOld {
                parent: "odom".into(),
                child: "base_link".into(),
                at_ns: 2 * S,
                oldest_ns: 3 * S
            }
        );
        assert!(e.to_string().starts_with("odom → base_link:"), "{e}");
        assert!(matches!(
            b.lookup("odom", "base_link", At::Time(6 * S)).unwrap_err(),
            TfError::Future { .. }
        ));
        // The latest common time is the slowest edge's newest.
        b.insert(&tf("map", "odom", 4 * S, 1.0, 0.0, 0.0), false)
            .unwrap();
        let l = b.lookup("map", "base_link", At::Latest).unwrap();
        assert_eq!(l.stamp_ns, Some(4 * S));
        assert_eq!(l.limiting, Some(("map".into(), "odom".into(), 4 * S)));
    }

    #[test]
    fn a_cycle_a_second_parent_and_bad_rotations_are_refused() {
        let mut b = TfBuffer::new(10 * S);
        b.insert(&tf("map", "odom", S, 0.0, 0.0, 0.0), false)
            .unwrap();
        b.insert(&tf("odom", "base_link", S, 0.0, 0.0, 0.0), false)
            .unwrap();
        assert!(matches!(
            b.insert(&tf("base_link", "map", S, 0.0, 0.0, 0.0), false),
            Err(TfError::Cycle { .. })
        ));
        assert_eq!(
            b.insert(&tf("earth", "odom", S, 0.0, 0.0, 0.0), false),
            Err(TfError::SecondParent {
                parent: "earth".into(),
                child: "odom".into(),
                existing: "map".into()
            })
        );
        assert!(matches!(
            b.insert(&tf("odom", "odom", S, 0.0, 0.0, 0.0), false),
            Err(TfError::SelfParent { .. })
        ));
        assert!(matches!(
            b.insert(&tf("map", "odom", S, 0.0, 0.0, 0.0), true),
            Err(TfError::StaticAndDynamic { .. })
        ));
        let mut m = tf("odom", "base_link", 2 * S, 0.0, 0.0, 0.0);
        m.transform.rotation.w = 2.0;
        assert!(matches!(
            b.insert(&m, false),
            Err(TfError::NotUnitQuaternion { .. })
        ));
        m.transform.rotation.w = f64::NAN;
        assert!(matches!(
            b.insert(&m, false),
            Err(TfError::NonFinite {
                field: "transform.rotation",
                ..
            })
        ));
        let m = tf("odom", "base_link", 2 * S, f64::INFINITY, 0.0, 0.0);
        assert!(matches!(
            b.insert(&m, false),
            Err(TfError::NonFinite { .. })
        ));
        // None of the refused went in: the tree answers as before.
        close(
            b.lookup("map", "base_link", At::Latest).unwrap().transform,
            0.0,
            0.0,
            0.0,
        );
    }
}
