//! The planning thread: a goal from `goal_pose` planned on the latest map
//! from `/map` ([`cwa_plan::plan`]), from the chair's pose at the moment
//! the planning begins, on a thread of its own (`cwa-ros2-plan`) so that
//! neither the DDS thread nor the control loop ever waits for a search
//! (~0.1 s on a ward, seconds for a refusal near the budget).
//!
//! One plan at a time; one goal waits behind it, and a newer goal
//! replaces the waiting one (the driver changed their mind: only the
//! latest is worth planning). Each goal ends in a [`PlanOutcome`]: a
//! planned path with its figures, or a refusal with its reason (no map
//! yet, the chair's pose unknown, the goal occupied, no way found, …).

use crate::error::Ros2Error;
use cwa_control::Pose2;
use cwa_map::OccupancyGrid;
use cwa_plan::{plan, PlanParams, PlanPose, Planned};
use cwa_world::Footprint;
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Instant;

/// The chair's current pose in the map frame, or why it is not known.
pub type PoseSource = Box<dyn Fn() -> Result<Pose2, String> + Send>;

/// How one goal ended.
#[derive(Debug, Clone)]
pub enum PlanOutcome {
    /// A path from the chair's pose to the goal.
    Planned {
        /// The goal (map frame).
        goal: PlanPose,
        /// The chair's pose the path starts from (map frame).
        from: Pose2,
        /// The path and its check.
        planned: Box<Planned>,
        /// How long the planning took, ms (wall clock).
        elapsed_ms: f64,
    },
    /// No path: why.
    Refused {
        /// The goal (map frame).
        goal: PlanPose,
        /// The reason, for stderr and the diagnostics.
        reason: String,
        /// How long until the refusal, ms (wall clock).
        elapsed_ms: f64,
    },
}

impl PlanOutcome {
    /// One line: the goal and the path's figures (length, least
    /// clearance, largest curvature, expansions, time), or the refusal's
    /// reason.
    pub fn describe(&self) -> String {
        match self {
            Self::Planned {
                goal,
                from,
                planned,
                elapsed_ms,
            } => {
                let c = &planned.check;
                format!(
                    "planned {} from ({:.2}, {:.2}, {:.0}°): length {:.2} m, min clearance {:.3} m, max curvature {:.3} /m, {} expansions, {:.0} ms",
                    goal_text(goal),
                    from.x_m,
                    from.y_m,
                    from.heading_rad.to_degrees(),
                    c.length_m,
                    c.min_clearance_m,
                    c.max_kappa_per_m,
                    planned.expansions,
                    elapsed_ms
                )
            }
            Self::Refused { goal, reason, .. } => {
                format!("refused {}: {reason}", goal_text(goal))
            }
        }
    }
}

/// `the goal (x, y, ψ°)`.
pub fn goal_text(g: &PlanPose) -> String {
    format!(
        "the goal ({:.2}, {:.2}, {:.0}°)",
        g.x_m,
        g.y_m,
        g.yaw_rad.to_degrees()
    )
}

/// What the DDS thread and the planning thread share.
#[derive(Default)]
struct Inbox {
    /// The latest accepted map.
    map: Option<Arc<OccupancyGrid>>,
    /// The goal waiting to be planned.
    goal: Option<PlanPose>,
    /// Set to end the thread.
    stop: bool,
}

type Shared = Arc<(Mutex<Inbox>, Condvar)>;

fn lock(s: &Shared) -> MutexGuard<'_, Inbox> {
    // A panic on the other side leaves the inbox as it was: go on with it.
    s.0.lock().unwrap_or_else(|e| e.into_inner())
}

/// The planning thread's handle (ends and joins it when dropped).
pub struct GoalPlanner {
    shared: Shared,
    outcomes: Receiver<PlanOutcome>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl GoalPlanner {
    /// Starts the thread: it plans for a chair of `footprint` with
    /// `params` (checked here, the error naming the field), from the pose
    /// `pose_now` gives when each plan begins.
    pub fn spawn(
        footprint: Footprint,
        params: PlanParams,
        pose_now: PoseSource,
    ) -> Result<Self, Ros2Error> {
        params.validate().map_err(|e| Ros2Error::Config {
            field: "ros2.plan".into(),
            message: e.to_string(),
        })?;
        let shared: Shared = Arc::default();
        let (tx, outcomes) = channel();
        let s2 = shared.clone();
        let thread = std::thread::Builder::new()
            .name("cwa-ros2-plan".into())
            .spawn(move || work(&s2, &footprint, &params, &pose_now, &tx))
            .map_err(Ros2Error::Thread)?;
        Ok(Self {
            shared,
            outcomes,
            thread: Some(thread),
        })
    }

    /// Takes `grid` as the map for the plans that begin from now on (one
    /// under way keeps the map it began with).
    pub fn set_map(&self, grid: OccupancyGrid) {
        lock(&self.shared).map = Some(Arc::new(grid));
    }

    /// Asks for a plan to `goal`; whether it replaced a goal still
    /// waiting (never waits for a plan under way).
    pub fn ask(&self, goal: PlanPose) -> bool {
        let replaced = lock(&self.shared).goal.replace(goal).is_some();
        self.shared.1.notify_one();
        replaced
    }

    /// The next outcome, if one has come (never waits).
    pub fn try_outcome(&self) -> Option<PlanOutcome> {
        self.outcomes.try_recv().ok()
    }
}

impl Drop for GoalPlanner {
    /// Ends the thread after the plan under way, if any.
    fn drop(&mut self) {
        lock(&self.shared).stop = true;
        self.shared.1.notify_one();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The thread: waits for a goal, plans it on the map of that moment from
/// the pose of that moment, sends the outcome; until told to stop.
fn work(
    shared: &Shared,
    footprint: &Footprint,
    params: &PlanParams,
    pose_now: &PoseSource,
    out: &Sender<PlanOutcome>,
) {
    loop {
        let (goal, map) = {
            let mut inbox = lock(shared);
            loop {
                if inbox.stop {
                    return;
                }
                if let Some(g) = inbox.goal.take() {
                    break (g, inbox.map.clone());
                }
                inbox = shared.1.wait(inbox).unwrap_or_else(|e| e.into_inner());
            }
        };
        let started = Instant::now();
        let refused = |reason: String| PlanOutcome::Refused {
            goal,
            reason,
            elapsed_ms: started.elapsed().as_secs_f64() * 1e3,
        };
        let outcome = match (map, pose_now()) {
            (None, _) => refused("no map yet (nothing accepted on the map topic)".into()),
            (_, Err(why)) => refused(format!("the chair's pose in the map is not known: {why}")),
            (Some(map), Ok(from)) => {
                let start = PlanPose {
                    x_m: from.x_m,
                    y_m: from.y_m,
                    yaw_rad: from.heading_rad,
                };
                match plan(&map, footprint, &start, &goal, params) {
                    Ok(p) => PlanOutcome::Planned {
                        goal,
                        from,
                        planned: Box::new(p),
                        elapsed_ms: started.elapsed().as_secs_f64() * 1e3,
                    },
                    Err(e) => refused(e.to_string()),
                }
            }
        };
        if out.send(outcome).is_err() {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn ward() -> OccupancyGrid {
        let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../examples/maps/ward.yaml");
        cwa_scenario::map_file::load_map(&f).unwrap().grid
    }

    fn at_start() -> PoseSource {
        Box::new(|| Ok(Pose2::new(1.5, 1.0, 0.0)))
    }

    fn next(p: &GoalPlanner) -> PlanOutcome {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            if let Some(o) = p.try_outcome() {
                return o;
            }
            assert!(Instant::now() < deadline, "no outcome within 60 s");
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    fn reason(o: PlanOutcome) -> String {
        match o {
            PlanOutcome::Refused { reason, .. } => reason,
            PlanOutcome::Planned { .. } => panic!("planned: {}", o.describe()),
        }
    }

    #[test]
    fn a_goal_before_any_map_is_refused_as_such() {
        let p =
            GoalPlanner::spawn(Footprint::default(), PlanParams::default(), at_start()).unwrap();
        p.ask(PlanPose::from_deg(9.5, 4.4, 0.0));
        assert!(reason(next(&p)).starts_with("no map yet"));
    }

    #[test]
    fn a_goal_in_the_wall_and_an_unknown_pose_are_refused_with_the_reason() {
        let p =
            GoalPlanner::spawn(Footprint::default(), PlanParams::default(), at_start()).unwrap();
        p.set_map(ward());
        // The corridor's upper wall is at y = 2.5 m (beside the door).
        p.ask(PlanPose::from_deg(3.0, 2.55, 0.0));
        let r = reason(next(&p));
        assert!(r.contains("the goal (3.00, 2.55) is occupied"), "{r}");
        let lost = GoalPlanner::spawn(
            Footprint::default(),
            PlanParams::default(),
            Box::new(|| Err("map → odom is stale".into())),
        )
        .unwrap();
        lost.set_map(ward());
        lost.ask(PlanPose::from_deg(9.5, 4.4, 0.0));
        assert_eq!(
            reason(next(&lost)),
            "the chair's pose in the map is not known: map → odom is stale"
        );
    }

    #[test]
    fn a_goal_beside_the_bed_is_planned_through_the_door() {
        let p =
            GoalPlanner::spawn(Footprint::default(), PlanParams::default(), at_start()).unwrap();
        p.set_map(ward());
        let goal = PlanPose::from_deg(9.5, 4.4, 0.0);
        p.ask(goal);
        match next(&p) {
            PlanOutcome::Planned { planned, from, .. } => {
                let path = &planned.path;
                let (a, b) = (path.position(0.0), path.position(path.length_m()));
                assert!((a.x - from.x_m).hypot(a.y - from.y_m) < 1e-6);
                assert!((b.x - 9.5).hypot(b.y - 4.4) < 1e-6);
                // Through the door: some point of the path is at the
                // door's line (y = 2.575 m) between its posts.
                let n = (path.length_m() / 0.01) as usize;
                let through = (0..n)
                    .map(|i| path.position(i as f64 * 0.01))
                    .any(|q| (q.y - 2.575).abs() < 0.01 && (5.6..=6.4).contains(&q.x));
                assert!(through, "the path does not pass the door");
                assert!(planned.check.min_clearance_m >= 0.05);
            }
            o => panic!("{}", o.describe()),
        }
    }

    #[test]
    fn a_newer_goal_replaces_the_waiting_one() {
        // The pose source says when a plan begins and waits to be let go,
        // so that the goals arrive while the first is being planned.
        let (began_tx, began) = channel::<()>();
        let (go, go_rx) = channel::<()>();
        let source: PoseSource = Box::new(move || {
            let _ = began_tx.send(());
            let _ = go_rx.recv_timeout(Duration::from_secs(30));
            Ok(Pose2::new(1.5, 1.0, 0.0))
        });
        let p = GoalPlanner::spawn(Footprint::default(), PlanParams::default(), source).unwrap();
        p.set_map(ward());
        let goals = [
            PlanPose::from_deg(4.0, 1.0, 0.0),
            PlanPose::from_deg(9.5, 4.4, 0.0),
            PlanPose::from_deg(3.0, 1.2, 0.0),
        ];
        assert!(!p.ask(goals[0]));
        began.recv_timeout(Duration::from_secs(30)).unwrap();
        assert!(!p.ask(goals[1]), "nothing waits while the first is planned");
        assert!(p.ask(goals[2]), "the third replaces the second");
        go.send(()).unwrap();
        go.send(()).unwrap();
        let goal_of = |o: &PlanOutcome| match o {
            PlanOutcome::Planned { goal, .. } | PlanOutcome::Refused { goal, .. } => *goal,
        };
        assert_eq!(goal_of(&next(&p)), goals[0]);
        assert_eq!(goal_of(&next(&p)), goals[2]);
        std::thread::sleep(Duration::from_millis(300));
        assert!(p.try_outcome().is_none(), "the replaced goal was planned");
    }
}
