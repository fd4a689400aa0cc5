//! The chair's pose in the guide path's frame (REP 105): the odometry's
//! `odom → base_link` composed with `path → odom` from the transform
//! buffer, and whether that transform is fresh. Pure and clock-free: the
//! caller passes the stamps and the time now (on the stamps' clock).

use crate::config::Ros2Config;
use crate::msgs::geometry::TransformStamped;
use crate::tf_buffer::{At, TfBuffer, TfError, Transform2};
use cwa_control::Pose2;

/// How the transform the pose needs stands.
#[derive(Debug, Clone, PartialEq)]
pub enum TfHealth {
    /// The path is in the odometry's frame: no transform is needed.
    NotNeeded,
    /// The chain is known and fresh: its slowest `/tf` edge `(parent,
    /// child)` and that edge's newest sample's age, ns (`None`: every edge
    /// is static).
    Fresh(Option<(String, String, i64)>),
    /// The slowest `/tf` edge `(parent, child)` is older than the limit:
    /// its age and the limit, ns.
    Stale {
        /// The edge's parent frame.
        parent: String,
        /// The edge's child frame.
        child: String,
        /// Its newest sample's age, ns.
        age_ns: i64,
        /// `tf.stale_ms`, ns.
        limit_ns: i64,
    },
    /// The chain cannot be looked up.
    Missing(TfError),
}

impl TfHealth {
    /// Whether the chair may drive on this (not stale, not missing).
    pub fn usable(&self) -> bool {
        matches!(self, Self::NotNeeded | Self::Fresh(_))
    }

    /// How long a pose made now stays usable, ns: the limit less the
    /// slowest edge's age (`u64::MAX`: no `/tf` edge; 0: not usable).
    pub fn usable_for_ns(&self, limit_ns: i64) -> u64 {
        match self {
            Self::NotNeeded | Self::Fresh(None) => u64::MAX,
            Self::Fresh(Some((_, _, age))) => u64::try_from(limit_ns - age).unwrap_or(0),
            _ => 0,
        }
    }

    /// One line for the diagnostics and stderr, naming the transform:
    /// `map → odom: 12 ms old`, `map → odom is stale: 730 ms old (limit
    /// 500 ms)`, `map → odom: missing (…)`.
    pub fn describe(&self, path: &str, odom: &str) -> String {
        let ms = |ns: i64| ns as f64 / 1e6;
        match self {
            Self::NotNeeded => format!("none needed (the path is in {odom})"),
            Self::Fresh(None) => format!("{path} → {odom}: static"),
            Self::Fresh(Some((p, c, age))) => format!("{p} → {c}: {:.0} ms old", ms(*age)),
            Self::Stale {
                parent,
                child,
                age_ns,
                limit_ns,
            } => format!(
                "{parent} → {child} is stale: {:.0} ms old (limit {:.0} ms)",
                ms(*age_ns),
                ms(*limit_ns)
            ),
            Self::Missing(e) => format!("{path} → {odom}: missing ({e})"),
        }
    }
}

/// The transform buffer with the node's frames.
#[derive(Debug, Clone)]
pub struct ChairFrames {
    buffer: TfBuffer,
    /// `frames.path`.
    pub path: String,
    /// `frames.odom`.
    pub odom: String,
    /// `frames.base`.
    pub base: String,
    /// `tf.stale_ms`, ns.
    pub stale_ns: i64,
}

/// Two frame names equal but for a leading `/`.
pub fn same_frame(a: &str, b: &str) -> bool {
    a.trim_start_matches('/') == b.trim_start_matches('/')
}

impl ChairFrames {
    /// The frames and limits of `c` (`[ros2.frames]`, `[ros2.tf]`), an
    /// empty buffer.
    pub fn new(c: &Ros2Config) -> Self {
        Self {
            buffer: TfBuffer::new((c.tf.window_s * 1e9) as i64),
            path: c.frames.path.clone(),
            odom: c.frames.odom.clone(),
            base: c.frames.base.clone(),
            stale_ns: (c.tf.stale_ms * 1e6) as i64,
        }
    }

    /// Whether the pose needs a transform (the path is not in `odom`).
    pub fn needs_tf(&self) -> bool {
        !same_frame(&self.path, &self.odom)
    }

    /// Takes one transform (see [`TfBuffer::insert`]).
    pub fn insert(&mut self, m: &TransformStamped, is_static: bool) -> Result<(), TfError> {
        self.buffer.insert(m, is_static)
    }

    /// The health of `path → odom` at `now_ns`: its slowest `/tf` edge's
    /// newest sample against `tf.stale_ms`.
    pub fn health(&self, now_ns: i64) -> TfHealth {
        if !self.needs_tf() {
            return TfHealth::NotNeeded;
        }
        match self.buffer.lookup(&self.path, &self.odom, At::Latest) {
            Err(e) => TfHealth::Missing(e),
            Ok(l) => match l.limiting {
                None => TfHealth::Fresh(None),
                Some((parent, child, newest)) => {
                    let age_ns = now_ns - newest;
                    if age_ns > self.stale_ns {
                        TfHealth::Stale {
                            parent,
                            child,
                            age_ns,
                            limit_ns: self.stale_ns,
                        }
                    } else {
                        TfHealth::Fresh(Some((parent, child, age_ns)))
                    }
                }
            },
        }
    }

    /// The chair's pose in the path's frame from the odometry's pose in
    /// `odom` stamped `odom_stamp_ns`: `T_path,base = T_path,odom ∘
    /// T_odom,base`, with `T_path,odom` at the odometry's stamp where the
    /// buffer covers it, else at the latest common time; and the health at
    /// `now_ns`. The path in `odom`: the odometry's pose as it is.
    pub fn pose_in_path(
        &self,
        odom_pose: Pose2,
        odom_stamp_ns: i64,
        now_ns: i64,
    ) -> (Result<Pose2, TfError>, TfHealth) {
        let health = self.health(now_ns);
        if !self.needs_tf() {
            return (Ok(odom_pose), health);
        }
        let looked = self
            .buffer
            .lookup(&self.path, &self.odom, At::Time(odom_stamp_ns))
            .or_else(|_| self.buffer.lookup(&self.path, &self.odom, At::Latest));
        let pose = looked.map(|l| {
            let b = Transform2::new(odom_pose.x_m, odom_pose.y_m, odom_pose.heading_rad);
            let p = l.transform.then(&b);
            Pose2::new(p.x_m, p.y_m, p.yaw_rad)
        });
        (pose, health)
    }

    /// A sensor frame's pose in the chair's body frame, `base → frame`, at
    /// the latest common time.
    pub fn sensor_mount(&self, frame: &str) -> Result<Transform2, TfError> {
        self.buffer
            .lookup(&self.base, frame, At::Latest)
            .map(|l| l.transform)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tf_buffer::tests::tf;

    const MS: i64 = 1_000_000;

    #[test]
    fn the_pose_in_map_composes_map_to_odom_with_the_odometry() {
        let mut f = ChairFrames::new(&Ros2Config::default());
        let odom = Pose2::new(1.0, 0.0, 0.0);
        let (p, h) = f.pose_in_path(odom, 0, 0);
        assert!(p.is_err() && matches!(h, TfHealth::Missing(_)));
        assert!(h.describe("map", "odom").starts_with("map → odom: missing"));
        // map → odom: odom's origin at (10, 5), turned +90°.
        f.insert(
            &tf(
                "map",
                "odom",
                1000 * MS,
                10.0,
                5.0,
                std::f64::consts::FRAC_PI_2,
            ),
            false,
        )
        .unwrap();
        let (p, h) = f.pose_in_path(odom, 1000 * MS, 1100 * MS);
        let p = p.unwrap();
        // 1 m along odom's x is 1 m along map's y.
        assert!((p.x_m - 10.0).abs() < 1e-12 && (p.y_m - 6.0).abs() < 1e-12);
        assert!((p.heading_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(
            h,
            TfHealth::Fresh(Some(("map".into(), "odom".into(), 100 * MS)))
        );
        assert_eq!(h.usable_for_ns(f.stale_ns), 400 * MS as u64);
        assert_eq!(h.describe("map", "odom"), "map → odom: 100 ms old");
        // 600 ms later than its stamp: stale, named.
        let h = f.health(1600 * MS);
        assert!(!h.usable());
        assert_eq!(h.usable_for_ns(f.stale_ns), 0);
        assert_eq!(
            h.describe("map", "odom"),
            "map → odom is stale: 600 ms old (limit 500 ms)"
        );
    }

    #[test]
    fn a_path_in_odom_needs_no_transform() {
        let mut c = Ros2Config::default();
        c.frames.path = "odom".into();
        let f = ChairFrames::new(&c);
        let odom = Pose2::new(1.0, 2.0, 0.3);
        let (p, h) = f.pose_in_path(odom, 0, i64::MAX);
        assert_eq!(p.unwrap(), odom);
        assert_eq!(h, TfHealth::NotNeeded);
        assert_eq!(h.usable_for_ns(f.stale_ns), u64::MAX);
    }

    #[test]
    fn a_static_map_to_odom_never_goes_stale() {
        let mut f = ChairFrames::new(&Ros2Config::default());
        f.insert(&tf("map", "odom", 0, 0.0, 0.0, 0.0), true)
            .unwrap();
        let h = f.health(1_000_000 * MS);
        assert_eq!(h, TfHealth::Fresh(None));
        assert_eq!(h.usable_for_ns(f.stale_ns), u64::MAX);
    }
}
