//! The DDS side, thinly: a participant (on loopback only if asked), a node,
//! and typed publishers and subscriptions by name, type and QoS. Every
//! failure becomes [`Ros2Error::Dds`] naming what could not be made.

use crate::config::Ros2Config;
use crate::error::Ros2Error;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{Context, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::net::{IpAddr, Ipv4Addr};

pub(crate) use ros2_client::{Publisher, Subscription};

fn dds(
    what: impl std::fmt::Display,
    e: impl std::error::Error + Send + Sync + 'static,
) -> Ros2Error {
    Ros2Error::Dds {
        what: what.to_string(),
        source: Box::new(e),
    }
}

/// A node with its context.
pub(crate) struct RosNode {
    // The node holds the context; both live as long as this.
    node: Node,
    namespace: String,
    depth: usize,
}

impl RosNode {
    /// The participant (domain `c.domain_id`; with `loopback_only`, its
    /// multicast and advertised locators on 127.0.0.1 alone) and the node
    /// `name` in `c.namespace`. The node's spinner (ROS graph, parameters)
    /// runs on a thread of its own.
    pub(crate) fn new(c: &Ros2Config, name: &str) -> Result<Self, Ros2Error> {
        let mut b = rustdds::DomainParticipantBuilder::new(c.domain_id);
        if c.loopback_only {
            b = b.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
        }
        let dp = b.build().map_err(|e| dds("the DDS participant", e))?;
        let context =
            Context::from_domain_participant(dp).map_err(|e| dds("the ROS 2 context", e))?;
        let node_name =
            NodeName::new(&c.namespace, name).map_err(|e| dds(format!("node name {name}"), e))?;
        let mut node = context
            .new_node(node_name, NodeOptions::new())
            .map_err(|e| dds("the node", e))?;
        let spinner = node.spinner().map_err(|e| dds("the node's spinner", e))?;
        std::thread::Builder::new()
            .name("cwa-ros2-spin".into())
            .spawn(move || {
                let _ = futures::executor::block_on(spinner.spin());
            })
            .map_err(|e| dds("the spinner thread", e))?;
        Ok(Self {
            node,
            namespace: c.namespace.clone(),
            depth: c.qos.depth as usize,
        })
    }

    fn qos(&self, reliable: bool) -> QosProfile {
        let q = QosProfile::subscription_default().history(History::KeepLast { depth: self.depth });
        if reliable {
            q.reliability_reliable(WhenFull::DEFAULT)
        } else {
            q.reliability_best_effort()
        }
    }

    /// tf2's QoS: `/tf` reliable, volatile, keep last 100
    /// (`DynamicListenerQoS`); `/tf_static` (`latched`) reliable, transient
    /// local, keep last 1 (`StaticListenerQoS`: the broadcaster sends all
    /// its static transforms in one message).
    fn tf_qos(latched: bool) -> QosProfile {
        let q = QosProfile::subscription_default().reliability_reliable(WhenFull::DEFAULT);
        if latched {
            q.history(History::KeepLast { depth: 1 })
                .durability(Durability::TransientLocal)
        } else {
            q.history(History::KeepLast { depth: 100 })
        }
    }

    fn topic(
        &mut self,
        name: &str,
        ty: (&str, &str),
        reliable: bool,
    ) -> Result<(ros2_client::dds::rustdds::Topic, QosProfile), Ros2Error> {
        let qos = self.qos(reliable);
        self.topic_with(name, ty, qos)
    }

    fn topic_with(
        &mut self,
        name: &str,
        (package, ty): (&str, &str),
        qos: QosProfile,
    ) -> Result<(ros2_client::dds::rustdds::Topic, QosProfile), Ros2Error> {
        let (ns, base) = match name.strip_prefix('/') {
            Some(abs) => match abs.rsplit_once('/') {
                Some((ns, base)) => (format!("/{ns}"), base.to_string()),
                None => ("/".to_string(), abs.to_string()),
            },
            None => match name.rsplit_once('/') {
                Some((ns, base)) => (
                    format!("{}/{ns}", self.namespace.trim_end_matches('/')),
                    base.to_string(),
                ),
                None => (self.namespace.clone(), name.to_string()),
            },
        };
        let n = Name::new(&ns, &base).map_err(|e| dds(format!("topic name {name}"), e))?;
        let t = self
            .node
            .create_topic(&n, MessageTypeName::new(package, ty), &qos)
            .map_err(|e| dds(format!("topic {name}"), e))?;
        Ok((t, qos))
    }

    /// A publisher of `ty` (`("geometry_msgs", "Twist")`) on `name`.
    pub(crate) fn publisher<M: Serialize>(
        &mut self,
        name: &str,
        ty: (&str, &str),
        reliable: bool,
    ) -> Result<Publisher<M>, Ros2Error> {
        let (t, q) = self.topic(name, ty, reliable)?;
        self.node
            .create_publisher(&t, Some(q))
            .map_err(|e| dds(format!("publisher {name}"), e))
    }

    /// A subscription to `ty` on `name`.
    pub(crate) fn subscription<M: DeserializeOwned + 'static>(
        &mut self,
        name: &str,
        ty: (&str, &str),
        reliable: bool,
    ) -> Result<Subscription<M>, Ros2Error> {
        let (t, q) = self.topic(name, ty, reliable)?;
        self.node
            .create_subscription(&t, Some(q))
            .map_err(|e| dds(format!("subscription {name}"), e))
    }
}

impl RosNode {
    /// A `tf2_msgs/TFMessage` publisher on `name` with tf2's QoS
    /// (`latched`: `/tf_static`'s).
    pub(crate) fn tf_publisher(
        &mut self,
        name: &str,
        latched: bool,
    ) -> Result<Publisher<crate::msgs::tf::TfMessage>, Ros2Error> {
        let (t, q) = self.topic_with(name, types::TF_MESSAGE, Self::tf_qos(latched))?;
        self.node
            .create_publisher(&t, Some(q))
            .map_err(|e| dds(format!("publisher {name}"), e))
    }

    /// A `tf2_msgs/TFMessage` subscription on `name` with tf2's QoS
    /// (`latched`: `/tf_static`'s).
    pub(crate) fn tf_subscription(
        &mut self,
        name: &str,
        latched: bool,
    ) -> Result<Subscription<crate::msgs::tf::TfMessage>, Ros2Error> {
        let (t, q) = self.topic_with(name, types::TF_MESSAGE, Self::tf_qos(latched))?;
        self.node
            .create_subscription(&t, Some(q))
            .map_err(|e| dds(format!("subscription {name}"), e))
    }
}

impl RosNode {
    /// `map_server`'s QoS for `/map`: reliable, transient local, keep last
    /// 1 (a late subscriber still gets the map).
    fn latched_qos() -> QosProfile {
        QosProfile::subscription_default()
            .reliability_reliable(WhenFull::DEFAULT)
            .history(History::KeepLast { depth: 1 })
            .durability(Durability::TransientLocal)
    }

    /// A subscription to `ty` on `name` with `map_server`'s QoS.
    pub(crate) fn latched_subscription<M: DeserializeOwned + 'static>(
        &mut self,
        name: &str,
        ty: (&str, &str),
    ) -> Result<Subscription<M>, Ros2Error> {
        let (t, q) = self.topic_with(name, ty, Self::latched_qos())?;
        self.node
            .create_subscription(&t, Some(q))
            .map_err(|e| dds(format!("subscription {name}"), e))
    }

    /// A publisher of `ty` on `name` with `map_server`'s QoS (the simulated
    /// robot publishes its map so).
    #[cfg(feature = "sim")]
    pub(crate) fn latched_publisher<M: Serialize>(
        &mut self,
        name: &str,
        ty: (&str, &str),
    ) -> Result<Publisher<M>, Ros2Error> {
        let (t, q) = self.topic_with(name, ty, Self::latched_qos())?;
        self.node
            .create_publisher(&t, Some(q))
            .map_err(|e| dds(format!("publisher {name}"), e))
    }
}

/// Publishes, counting failures rather than stopping (a DDS write fails
/// only when its queue is full).
pub(crate) fn publish<M: Serialize>(
    p: &Publisher<M>,
    m: M,
    failures: &std::sync::atomic::AtomicU64,
) {
    if p.publish(m).is_err() {
        failures.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
}

/// The next message of `s`, if any (never waits). A message that does not
/// deserialise is counted in `bad` and skipped.
pub(crate) fn take<M: DeserializeOwned + 'static>(
    s: &Subscription<M>,
    bad: &std::sync::atomic::AtomicU64,
) -> Option<M> {
    loop {
        match s.take() {
            Ok(Some((m, _))) => return Some(m),
            Ok(None) => return None,
            Err(_) => {
                bad.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
        }
    }
}

/// The ROS 2 type names of the messages.
pub(crate) mod types {
    pub(crate) const TWIST: (&str, &str) = ("geometry_msgs", "Twist");
    pub(crate) const TWIST_STAMPED: (&str, &str) = ("geometry_msgs", "TwistStamped");
    pub(crate) const POSE_STAMPED: (&str, &str) = ("geometry_msgs", "PoseStamped");
    pub(crate) const VECTOR3_STAMPED: (&str, &str) = ("geometry_msgs", "Vector3Stamped");
    pub(crate) const ODOMETRY: (&str, &str) = ("nav_msgs", "Odometry");
    pub(crate) const PATH: (&str, &str) = ("nav_msgs", "Path");
    pub(crate) const OCCUPANCY_GRID: (&str, &str) = ("nav_msgs", "OccupancyGrid");
    pub(crate) const JOY: (&str, &str) = ("sensor_msgs", "Joy");
    pub(crate) const RANGE: (&str, &str) = ("sensor_msgs", "Range");
    pub(crate) const LASER_SCAN: (&str, &str) = ("sensor_msgs", "LaserScan");
    pub(crate) const TF_MESSAGE: (&str, &str) = ("tf2_msgs", "TFMessage");
    pub(crate) const DIAGNOSTIC_ARRAY: (&str, &str) = ("diagnostic_msgs", "DiagnosticArray");
}
