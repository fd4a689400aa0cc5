//! The node's settings: the scenario's `[ros2]` table (and `--set
//! ros2.KEY=VALUE` on the command line). Every field has a default; an
//! unknown key is an error naming it; [`Ros2Config::validate`] names the
//! field at fault.
//!
//! ```toml
//! [ros2]
//! domain_id = 0
//! distro = "jazzy"            # jazzy (Iron and later) | humble: sensor_msgs/Range's layout
//! loopback_only = true        # DDS on 127.0.0.1 only (multicast and locators)
//! node_name = "cwa"
//! namespace = "/"
//! twist_stamped = false       # cmd_vel as TwistStamped
//! sonar = "ranges"            # ranges (one Range topic a sensor) | scan (LaserScan) | none
//!
//! [ros2.topics]
//! cmd_vel = "cmd_vel"
//! odom = "odom"
//! joy = "joy"
//! range_prefix = "sonar/range_"   # + 00 … 23
//! scan = "scan"
//! guide_path = "guide_path"       # published, nav_msgs/Path
//! set_guide_path = "set_guide_path" # subscribed, nav_msgs/Path
//! desired_pose = "desired_pose"   # geometry_msgs/PoseStamped
//! lateral_error = "lateral_error" # geometry_msgs/Vector3Stamped
//! feedback_force = "feedback_force" # geometry_msgs/Vector3Stamped
//! diagnostics = "/diagnostics"    # diagnostic_msgs/DiagnosticArray
//! tf = "/tf"                      # subscribed (and published with tf.publish_odom_to_base)
//! tf_static = "/tf_static"        # subscribed, latched
//! map = "/map"                    # subscribed, nav_msgs/OccupancyGrid, latched (map_server's QoS)
//! goal_pose = "/goal_pose"        # subscribed, geometry_msgs/PoseStamped (RViz's 2D Goal Pose)
//!
//! [ros2.frames]                # REP 105: map → odom → base_link → sensor frames
//! path = "map"                 # the guide path's frame; "odom": no TF needed
//! odom = "odom"                # the odometry's frame
//! base = "base_link"           # the chair's body frame
//!
//! [ros2.tf]
//! stale_ms = 500              # a path → odom older than this ramps cmd_vel to zero
//! window_s = 10               # how long /tf samples are kept
//! publish_odom_to_base = false # true: publish odom → base_link from the odometry
//!
//! [ros2.joy]                  # teleop_twist_joy's defaults
//! axis_forward = 1
//! axis_sideways = 0           # positive to the left
//! deadman_button = 0          # -1: none
//! scale_forward = 1.0         # an axis at ±scale is a full stick
//! scale_sideways = 1.0
//!
//! [ros2.timeouts]
//! joy_ms = 250                # stale joy ramps cmd_vel to zero
//! odom_ms = 200               # stale odom ramps cmd_vel to zero
//! sonar_ms = 500              # stale sonar reads as no echo (reported)
//!
//! [ros2.rates]
//! state_hz = 20               # desired pose, lateral error, feedback, diagnostics
//! path_hz = 1                 # the guide path
//!
//! [ros2.plan]                # a goal on goal_pose is planned on the map (crate cwa-plan)
//! margin_m = 0.05             # least distance from the footprint to an occupied or unknown cell
//! # kappa_max_per_m = 1.0      # largest curvature, 1/m (default ω_max / v_max of the chair)
//! max_expansions = 400000     # the search's budget (a refusal near it takes seconds)
//!
//! [ros2.qos]
//! reliable = true             # commands, paths, state (false: best effort)
//! sensors_reliable = false    # odom, joy, sonar (best effort, as sensor drivers publish)
//! depth = 10
//! ```

use crate::error::Ros2Error;
use serde::{Deserialize, Serialize};

/// `sensor_msgs/Range`'s layout on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distro {
    /// Iron, Jazzy and later: with `variance`.
    #[default]
    Jazzy,
    /// Humble: without `variance`.
    Humble,
}

/// Where the obstacle force's echoes come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SonarSource {
    /// One `sensor_msgs/Range` topic per sensor of the ring.
    #[default]
    Ranges,
    /// One `sensor_msgs/LaserScan`, binned into the ring's sectors.
    Scan,
    /// No obstacle force.
    None,
}

macro_rules! section {
    ($(#[$doc:meta])* $name:ident { $( $(#[$fdoc:meta])* $field:ident : $ty:ty = $default:expr, )* }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $name {
            $( $(#[$fdoc])* pub $field: $ty, )*
        }
        impl Default for $name {
            fn default() -> Self {
                Self { $( $field: $default, )* }
            }
        }
    };
}

section! {
    /// `[ros2.topics]`: topic names (relative names resolve in the namespace).
    Topics {
        /// Published: the command, `geometry_msgs/Twist` (or `TwistStamped`).
        cmd_vel: String = "cmd_vel".into(),
        /// Subscribed: `nav_msgs/Odometry`.
        odom: String = "odom".into(),
        /// Subscribed: `sensor_msgs/Joy`.
        joy: String = "joy".into(),
        /// Subscribed: `sensor_msgs/Range`, sensor `i` on `PREFIX` + two digits.
        range_prefix: String = "sonar/range_".into(),
        /// Subscribed: `sensor_msgs/LaserScan`.
        scan: String = "scan".into(),
        /// Published: the guide path, `nav_msgs/Path`.
        guide_path: String = "guide_path".into(),
        /// Subscribed: a `nav_msgs/Path` that replaces the guide path.
        set_guide_path: String = "set_guide_path".into(),
        /// Published: the desired point, `geometry_msgs/PoseStamped`.
        desired_pose: String = "desired_pose".into(),
        /// Published: the error vector `l = R − R_d`, `geometry_msgs/Vector3Stamped`.
        lateral_error: String = "lateral_error".into(),
        /// Published: the feedback force, `geometry_msgs/Vector3Stamped`.
        feedback_force: String = "feedback_force".into(),
        /// Published: `diagnostic_msgs/DiagnosticArray`.
        diagnostics: String = "/diagnostics".into(),
        /// Subscribed (published with `tf.publish_odom_to_base`):
        /// `tf2_msgs/TFMessage`, volatile.
        tf: String = "/tf".into(),
        /// Subscribed: `tf2_msgs/TFMessage`, latched (transient local).
        tf_static: String = "/tf_static".into(),
        /// Subscribed: `nav_msgs/OccupancyGrid` in the path's frame,
        /// reliable, transient local, keep last 1 (as `map_server` and
        /// SLAM publish it).
        map: String = "/map".into(),
        /// Subscribed: `geometry_msgs/PoseStamped` in the path's frame, a
        /// goal planned to on the map (RViz's "2D Goal Pose").
        goal_pose: String = "/goal_pose".into(),
    }
}

section! {
    /// `[ros2.frames]` (REP 105).
    Frames {
        /// The guide path's frame: the pose the controller uses is the
        /// chair's in it (`path → odom` from TF composed with the
        /// odometry). Equal to `odom`, no TF is needed.
        path: String = "map".into(),
        /// The odometry's frame (the pose of `nav_msgs/Odometry`).
        odom: String = "odom".into(),
        /// The chair's body frame.
        base: String = "base_link".into(),
    }
}

section! {
    /// `[ros2.tf]`: the transforms from `/tf` and `/tf_static`.
    Tf {
        /// A `path → odom` whose newest sample is older than this, ms, is a
        /// stale sensor: the chair ramps to rest (10–10000).
        stale_ms: f64 = 500.0,
        /// How long `/tf` samples are kept behind each edge's newest, s
        /// (0.5–120, and at least `stale_ms`).
        window_s: f64 = 10.0,
        /// Publish `odom → base_link` on `/tf` from each odometry message,
        /// for bases that do not (default: nothing is published on `/tf`).
        publish_odom_to_base: bool = false,
    }
}

section! {
    /// `[ros2.joy]`: the stick from `sensor_msgs/Joy`.
    JoyMapping {
        /// The axis of the forward stick.
        axis_forward: usize = 1,
        /// The axis of the sideways stick, positive to the left.
        axis_sideways: usize = 0,
        /// The deadman button (−1: none); released, the stick reads neutral.
        deadman_button: i64 = 0,
        /// The forward axis value that is a full stick.
        scale_forward: f64 = 1.0,
        /// The sideways axis value that is a full stick.
        scale_sideways: f64 = 1.0,
    }
}

section! {
    /// `[ros2.timeouts]`, ms.
    Timeouts {
        /// A `joy` older than this is stale: the chair ramps to rest.
        joy_ms: f64 = 250.0,
        /// An `odom` older than this is stale: the chair ramps to rest.
        odom_ms: f64 = 200.0,
        /// A sensor's `Range` (or the scan) older than this reads as no echo.
        sonar_ms: f64 = 500.0,
    }
}

section! {
    /// `[ros2.rates]`, Hz.
    Rates {
        /// Desired pose, lateral error, feedback force and diagnostics.
        state_hz: f64 = 20.0,
        /// The guide path.
        path_hz: f64 = 1.0,
    }
}

section! {
    /// `[ros2.plan]`: how a goal from `goal_pose` is planned on the map
    /// ([`cwa_plan::PlanParams`]).
    PlanSettings {
        /// The least distance between the footprint and every occupied or
        /// unknown cell (and the map's outside), m, 0…1.
        margin_m: f64 = cwa_plan::PlanParams::default().margin_m,
        /// The path's largest curvature, 1/m, 0.05…20 (`None`: `ω_max /
        /// v_max` of the scenario's chair limits).
        kappa_max_per_m: Option<f64> = None,
        /// The search's budget: poses expanded before it refuses, 1…10⁸.
        max_expansions: usize = cwa_plan::PlanParams::default().max_expansions,
    }
}

impl PlanSettings {
    /// The planner's parameters for a chair of turn-rate limit
    /// `omega_max_radps` (rad/s) and speed limit `v_max_mps` (m/s): the
    /// curvature bound, unless set, `κ_max = ω_max / v_max` (1/m;
    /// [`cwa_plan::PlanParams::for_chair`]); checked, the error naming
    /// `ros2.plan.FIELD`.
    pub fn params(
        &self,
        omega_max_radps: f64,
        v_max_mps: f64,
    ) -> Result<cwa_plan::PlanParams, Ros2Error> {
        let mut p = cwa_plan::PlanParams::for_chair(omega_max_radps, v_max_mps);
        p.margin_m = self.margin_m;
        p.max_expansions = self.max_expansions;
        if let Some(k) = self.kappa_max_per_m {
            p.kappa_max_per_m = k;
        }
        p.validate().map_err(|e| match e {
            cwa_plan::PlanError::Param { field, message } => bad(&format!("plan.{field}"), message),
            other => bad("plan", other.to_string()),
        })?;
        Ok(p)
    }
}

section! {
    /// `[ros2.qos]`.
    Qos {
        /// Commands, paths and state reliable (else best effort).
        reliable: bool = true,
        /// Odometry, joy and sonar reliable (else best effort, as most
        /// drivers publish them).
        sensors_reliable: bool = false,
        /// History depth, 1–1000.
        depth: i32 = 10,
    }
}

section! {
    /// `[ros2]`.
    Ros2Config {
        /// The DDS domain, 0–232.
        domain_id: u16 = 0,
        /// `sensor_msgs/Range`'s layout.
        distro: Distro = Distro::Jazzy,
        /// Restrict DDS to 127.0.0.1 (multicast and advertised locators).
        loopback_only: bool = true,
        /// The node's name.
        node_name: String = "cwa".into(),
        /// The node's namespace, absolute.
        namespace: String = "/".into(),
        /// `cmd_vel` as `geometry_msgs/TwistStamped`.
        twist_stamped: bool = false,
        /// The echoes' source.
        sonar: SonarSource = SonarSource::Ranges,
        /// Topic names.
        topics: Topics = Topics::default(),
        /// Frame names.
        frames: Frames = Frames::default(),
        /// The transform buffer.
        tf: Tf = Tf::default(),
        /// The joystick mapping.
        joy: JoyMapping = JoyMapping::default(),
        /// Staleness limits.
        timeouts: Timeouts = Timeouts::default(),
        /// Publishing rates.
        rates: Rates = Rates::default(),
        /// Planning goals on the map.
        plan: PlanSettings = PlanSettings::default(),
        /// Quality of service.
        qos: Qos = Qos::default(),
    }
}

fn bad(field: &str, message: impl Into<String>) -> Ros2Error {
    Ros2Error::Config {
        field: format!("ros2.{field}"),
        message: message.into(),
    }
}

/// A ROS 2 name part: letters, digits, `_` and `/`, not starting with a
/// digit, no `//`, not ending in `/` (unless it is `/`).
fn check_name(field: &str, name: &str) -> Result<(), Ros2Error> {
    let ok = !name.is_empty()
        && name.len() <= 200
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/')
        && !name.contains("//")
        && !name
            .trim_start_matches('/')
            .starts_with(|c: char| c.is_ascii_digit())
        && (name == "/" || !name.ends_with('/') || field == "topics.range_prefix");
    if ok {
        Ok(())
    } else {
        Err(bad(field, format!("'{name}' is not a valid ROS 2 name")))
    }
}

impl Ros2Config {
    /// The node's settings for `scenario`: its `[ros2]` table, checked
    /// ([`Ros2Config::from_table`]; no table: every default).
    pub fn of_scenario(scenario: &cwa_scenario::Scenario) -> Result<Self, Ros2Error> {
        Self::from_table(scenario.ros2_table())
    }

    /// The `[ros2]` table of a scenario (`None`: every default).
    pub fn from_table(table: Option<&toml::Table>) -> Result<Self, Ros2Error> {
        let c: Self = match table {
            None => Self::default(),
            Some(t) => t
                .clone()
                .try_into()
                .map_err(|e: toml::de::Error| Ros2Error::Config {
                    field: "ros2".into(),
                    message: e.message().to_string(),
                })?,
        };
        c.validate()?;
        Ok(c)
    }

    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<(), Ros2Error> {
        if self.domain_id > 232 {
            return Err(bad(
                "domain_id",
                format!("must be 0–232, got {}", self.domain_id),
            ));
        }
        self.validate_names()?;
        self.validate_frames()?;
        self.validate_tf()?;
        self.validate_joy()?;
        self.validate_rates()?;
        // The curvature's own default stands in for the chair's limits
        // here; the node checks again with them.
        self.plan.params(1.0, 1.0)?;
        if !(1..=1000).contains(&self.qos.depth) {
            return Err(bad(
                "qos.depth",
                format!("must be 1–1000, got {}", self.qos.depth),
            ));
        }
        Ok(())
    }

    /// Checks the node name, the namespace and every topic name.
    fn validate_names(&self) -> Result<(), Ros2Error> {
        check_name("node_name", &self.node_name)?;
        if self.node_name.contains('/') {
            return Err(bad("node_name", "must not contain '/'"));
        }
        if !self.namespace.starts_with('/') {
            return Err(bad("namespace", "must be absolute (start with '/')"));
        }
        check_name("namespace", &self.namespace)?;
        let t = &self.topics;
        for (f, v) in [
            ("cmd_vel", &t.cmd_vel),
            ("odom", &t.odom),
            ("joy", &t.joy),
            ("range_prefix", &t.range_prefix),
            ("scan", &t.scan),
            ("guide_path", &t.guide_path),
            ("set_guide_path", &t.set_guide_path),
            ("desired_pose", &t.desired_pose),
            ("lateral_error", &t.lateral_error),
            ("feedback_force", &t.feedback_force),
            ("diagnostics", &t.diagnostics),
            ("tf", &t.tf),
            ("tf_static", &t.tf_static),
            ("map", &t.map),
            ("goal_pose", &t.goal_pose),
        ] {
            check_name(&format!("topics.{f}"), v)?;
        }
        Ok(())
    }

    /// Checks the frame names and that the base frame is its own.
    fn validate_frames(&self) -> Result<(), Ros2Error> {
        let fr = &self.frames;
        for (f, v) in [
            ("frames.path", &fr.path),
            ("frames.odom", &fr.odom),
            ("frames.base", &fr.base),
        ] {
            let bare = v.trim_start_matches('/');
            if bare.is_empty() || v.len() > 100 || v.chars().any(|c| c.is_whitespace()) {
                return Err(bad(f, format!("'{v}' is not a frame name")));
            }
        }
        let same = |a: &str, b: &str| a.trim_start_matches('/') == b.trim_start_matches('/');
        if same(&fr.base, &fr.odom) || same(&fr.base, &fr.path) {
            return Err(bad(
                "frames.base",
                format!("'{}' must differ from frames.odom and frames.path", fr.base),
            ));
        }
        Ok(())
    }

    /// Checks the TF staleness and buffer window.
    fn validate_tf(&self) -> Result<(), Ros2Error> {
        let tf = &self.tf;
        if !(tf.stale_ms.is_finite() && (10.0..=10_000.0).contains(&tf.stale_ms)) {
            return Err(bad(
                "tf.stale_ms",
                format!("must be in [10, 10000] ms, got {}", tf.stale_ms),
            ));
        }
        if !(tf.window_s.is_finite()
            && (0.5..=120.0).contains(&tf.window_s)
            && tf.window_s * 1000.0 >= tf.stale_ms)
        {
            return Err(bad(
                "tf.window_s",
                format!(
                    "must be in [0.5, 120] s and hold tf.stale_ms ({} ms), got {}",
                    tf.stale_ms, tf.window_s
                ),
            ));
        }
        Ok(())
    }

    /// Checks the joystick axes, dead-man button and scales.
    fn validate_joy(&self) -> Result<(), Ros2Error> {
        let j = &self.joy;
        if j.axis_forward > 63 || j.axis_sideways > 63 || j.axis_forward == j.axis_sideways {
            return Err(bad(
                "joy.axis_forward",
                format!(
                    "the axes must be two different indices in 0–63, got {} and {}",
                    j.axis_forward, j.axis_sideways
                ),
            ));
        }
        if !(-1..=127).contains(&j.deadman_button) {
            return Err(bad("joy.deadman_button", "must be −1 (none) or 0–127"));
        }
        for (f, v) in [
            ("joy.scale_forward", j.scale_forward),
            ("joy.scale_sideways", j.scale_sideways),
        ] {
            if !(v.is_finite() && v.abs() >= 0.01 && v.abs() <= 100.0) {
                return Err(bad(
                    f,
                    format!("must be finite with 0.01 ≤ |scale| ≤ 100, got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// Checks the input timeouts and the publishing rates.
    fn validate_rates(&self) -> Result<(), Ros2Error> {
        let o = &self.timeouts;
        for (f, v) in [
            ("timeouts.joy_ms", o.joy_ms),
            ("timeouts.odom_ms", o.odom_ms),
            ("timeouts.sonar_ms", o.sonar_ms),
        ] {
            if !(v.is_finite() && (10.0..=10_000.0).contains(&v)) {
                return Err(bad(f, format!("must be in [10, 10000] ms, got {v}")));
            }
        }
        for (f, v, hi) in [
            ("rates.state_hz", self.rates.state_hz, 200.0),
            ("rates.path_hz", self.rates.path_hz, 50.0),
        ] {
            if !(v.is_finite() && v >= 0.1 && v <= hi) {
                return Err(bad(f, format!("must be in [0.1, {hi}] Hz, got {v}")));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_follow_teleop_twist_joy_and_rep_105() {
        let c = Ros2Config::from_table(None).unwrap();
        assert_eq!(
            (
                c.joy.axis_forward,
                c.joy.axis_sideways,
                c.joy.deadman_button
            ),
            (1, 0, 0)
        );
        assert_eq!(
            (c.frames.odom.as_str(), c.frames.base.as_str()),
            ("odom", "base_link")
        );
        assert_eq!(c.topics.cmd_vel, "cmd_vel");
        assert_eq!(
            (
                c.frames.path.as_str(),
                c.topics.tf.as_str(),
                c.topics.tf_static.as_str()
            ),
            ("map", "/tf", "/tf_static")
        );
        assert!(!c.tf.publish_odom_to_base, "nothing on /tf by default");
    }

    #[test]
    fn the_path_may_be_in_odom_and_tf_settings_are_read() {
        let t: toml::Table = "[frames]\npath = \"odom\"\n[tf]\nstale_ms = 250.0\nwindow_s = 2.0\npublish_odom_to_base = true"
            .parse()
            .unwrap();
        let c = Ros2Config::from_table(Some(&t)).unwrap();
        assert_eq!(c.frames.path, c.frames.odom);
        assert_eq!((c.tf.stale_ms, c.tf.window_s), (250.0, 2.0));
        assert!(c.tf.publish_odom_to_base);
        let t: toml::Table = "[tf]\nstale = 1.0".parse().unwrap();
        let e = Ros2Config::from_table(Some(&t)).unwrap_err().to_string();
        assert!(e.contains("stale"), "{e}");
    }

    #[test]
    fn bad_settings_are_named() {
        let cases = [
            ("[topics]\ncmd_vel = \"a b\"", "ros2.topics.cmd_vel"),
            ("[joy]\naxis_forward = 0", "ros2.joy.axis_forward"),
            ("[timeouts]\nodom_ms = 0.0", "ros2.timeouts.odom_ms"),
            ("[qos]\ndepth = 0", "ros2.qos.depth"),
            ("namespace = \"chair\"", "ros2.namespace"),
            ("domain_id = 300", "ros2.domain_id"),
            ("[joy]\nscale_forward = nan", "ros2.joy.scale_forward"),
            ("[frames]\npath = \"\"", "ros2.frames.path"),
            ("[frames]\npath = \"base_link\"", "ros2.frames.base"),
            ("[frames]\nodom = \"/base_link\"", "ros2.frames.base"),
            ("[tf]\nstale_ms = 5.0", "ros2.tf.stale_ms"),
            ("[tf]\nstale_ms = inf", "ros2.tf.stale_ms"),
            ("[tf]\nwindow_s = 0.1", "ros2.tf.window_s"),
            (
                "[tf]\nwindow_s = 1.0\nstale_ms = 2000.0",
                "ros2.tf.window_s",
            ),
            ("[topics]\ntf = \"tf tf\"", "ros2.topics.tf"),
            ("[topics]\nmap = \"1map\"", "ros2.topics.map"),
            ("[topics]\ngoal_pose = \"\"", "ros2.topics.goal_pose"),
            ("[plan]\nmargin_m = -0.1", "ros2.plan.margin_m"),
            ("[plan]\nkappa_max_per_m = 0.0", "ros2.plan.kappa_max_per_m"),
            ("[plan]\nmax_expansions = 0", "ros2.plan.max_expansions"),
        ];
        for (text, field) in cases {
            let t: toml::Table = text.parse().unwrap();
            match Ros2Config::from_table(Some(&t)) {
                Err(Ros2Error::Config { field: f, .. }) => assert_eq!(f, field, "{text}"),
                other => panic!("{text}: {other:?}"),
            }
        }
        let t: toml::Table = "[topics]\ncmdvel = \"x\"".parse().unwrap();
        let e = Ros2Config::from_table(Some(&t)).unwrap_err().to_string();
        assert!(e.contains("cmdvel"), "{e}");
    }
}

#[cfg(test)]
mod example {
    use super::*;

    #[test]
    fn the_example_scenario_shows_every_default() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../examples/ros2/lab.toml");
        let sc = cwa_scenario::Scenario::load(&file).unwrap();
        let c = Ros2Config::of_scenario(&sc).unwrap();
        assert_eq!(c, Ros2Config::default(), "the example lists the defaults");
        assert!(sc.ros2_table().is_some());
    }
}
