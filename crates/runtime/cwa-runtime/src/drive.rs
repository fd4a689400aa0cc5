//! The one loop body round the tick, written once for every loop: the
//! live loop ([`crate::live::LiveLoop`]), the simulation and the virtual
//! studies (`cwa_sim::run_driven`) and the replay (`cwa_sim::replay`).
//!
//! A cycle of the body ([`cycle`]):
//!
//! 1. gather: the odometry from the [`Base`] (an error is a fault: the
//!    tick runs without a pose), whether the base's inputs are stale,
//!    whether the chair stands against an obstacle, the sonar from the
//!    [`Sensors`] at the tick's nominal time `t = k·dt` (not read when
//!    odometry failed), and the driver's latest frame (the loop's
//!    [`Frames`], shown the pose: a virtual driver observes it);
//! 2. [`Tick::step`]: every safety rule, then the cycle;
//! 3. the faults the loop round the tick finds, each latched until
//!    neutral from the next tick on ([`Tick::fault`]): readings that a
//!    record cannot hold (more than [`crate::MAX_RECORDED_SENSORS`], or a
//!    range that is not a finite number: the cycle ran without them);
//! 4. apply: the command to the base, for `dt` seconds; a base that
//!    refuses it is a fault too;
//! 5. contact: what the base says of the chair against an obstacle, as
//!    the cycle began.
//!
//! Each loop brings only what differs: its clock ([`Clock`]: absolute
//! deadlines on the monotonic clock, `k·dt`, or the recorded `now_ns`),
//! where its frames come from ([`Frames`]: the input slot, a script or a
//! virtual driver, the recording) and where the outcome goes ([`Driven`]:
//! the state and record slots, a trace row, a comparison with the
//! recording). Its ports are [`Base`] and [`Sensors`]: the simulated
//! chair and ring, a robot's over ROS 2, or a recording's.

use crate::ports::{Base, Sensors};
use crate::supervisor::StickFrame;
use crate::tick::{Tick, TickInput, Ticked};
use cwa_control::Pose2;

/// What the loop's clock says as a cycle begins.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Clock {
    /// The clock's reading, ns (the driver's frame is aged by it): the
    /// live loop's wake-up on its absolute deadline, `k·dt` offline, the
    /// recorded `now_ns` in a replay.
    pub now_ns: u64,
    /// The session is ending: the tick brings the chair to rest.
    pub stop_asked: bool,
}

/// Where a loop's frames come from: asked once a cycle, after odometry,
/// with the pose read (`None`: odometry failed). The live loop reads its
/// input slot, the simulator asks its script or virtual driver (which
/// observes the pose), a replay takes the recorded frame.
pub trait Frames {
    /// The driver's latest frame (`None`: nobody drives).
    fn frame(&mut self, pose: Option<Pose2>) -> Option<StickFrame>;
}

impl<F: FnMut(Option<Pose2>) -> Option<StickFrame>> Frames for F {
    fn frame(&mut self, pose: Option<Pose2>) -> Option<StickFrame> {
        self(pose)
    }
}

/// One cycle through the body: what the tick gave, and what the ports
/// said (what a record keeps beside the tick's outcome).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Driven {
    /// The tick's outcome.
    pub ticked: Ticked,
    /// The frame the tick was given.
    pub frame: Option<StickFrame>,
    /// Whether odometry could be read (a failure is a fault).
    pub pose_read: bool,
    /// The base's own inputs were stale.
    pub base_stale: bool,
    /// The sonar's readings could not be recorded (more than a record
    /// holds, or a range that is not a finite number): the cycle ran
    /// without them, and it is a fault from the next tick on.
    pub sonar_failed: bool,
    /// The base refused the cycle's command: a fault from the next tick
    /// on.
    pub base_failed: bool,
    /// The chair stood against an obstacle as the cycle began (its last
    /// step was stopped by contact, [`Base::contact`]).
    pub contact: bool,
}

/// One cycle of the body (see the module's docs): gather from `base`,
/// `sensors` and `frames` at `clock`, tick, take the faults, apply the
/// command to `base` for the tick's step `dt`. Nothing is allocated.
pub fn cycle(
    tick: &mut Tick,
    base: &mut dyn Base,
    sensors: &mut dyn Sensors,
    frames: &mut dyn Frames,
    clock: Clock,
) -> Driven {
    // The tick's own nominal time `t = k·dt`, as every loop computes it.
    let t_s = tick.count() as f64 * tick.dt_s();
    let pose = base.odometry().ok();
    let base_stale = base.stale();
    let contact = base.contact();
    let echoes = match pose {
        Some(p) => sensors.read(t_s, p),
        None => None,
    };
    let frame = frames.frame(pose);
    let ticked = tick.step(&TickInput {
        now_ns: clock.now_ns,
        frame,
        pose,
        base_stale,
        echoes,
        stop_asked: clock.stop_asked,
    });
    let sonar_failed = ticked.sonar.is_none();
    if sonar_failed {
        // Stop rather than run on readings a record cannot hold.
        tick.fault();
    }
    let step = ticked.report.step;
    let base_failed = base.apply(step.command, step.wheels, tick.dt_s()).is_err();
    if base_failed {
        tick.fault();
    }
    Driven {
        ticked,
        frame,
        pose_read: pose.is_some(),
        base_stale,
        sonar_failed,
        base_failed,
        contact,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ports::BaseError;
    use crate::supervisor::Safety;
    use cwa_control::{Command, StickInput, WheelSpeeds};
    use cwa_world::Echo;

    const DT: f64 = 0.01;

    fn tick() -> Tick {
        Tick::offline(crate::tick::tests::chair_on_a_line(), DT)
    }

    /// A chair on the line that refuses its command when told to.
    struct Line {
        x_m: f64,
        refuse: bool,
    }

    impl Base for Line {
        fn apply(&mut self, c: Command, _: WheelSpeeds, dt_s: f64) -> Result<(), BaseError> {
            if self.refuse {
                return Err(BaseError::NotFinite("command"));
            }
            self.x_m += c.v_mps * dt_s;
            Ok(())
        }
        fn odometry(&mut self) -> Result<Pose2, BaseError> {
            Ok(Pose2::new(self.x_m, 0.0, 0.0))
        }
    }

    /// A ring of 24 with one reading, or a NaN one.
    struct Ring(Vec<Echo>);

    impl Sensors for Ring {
        fn read(&mut self, _t_s: f64, _pose: Pose2) -> Option<&[Echo]> {
            Some(&self.0)
        }
    }

    fn run(t: &mut Tick, base: &mut Line, ring: &mut Ring, n: usize) -> Driven {
        let mut last = None;
        for _ in 0..n {
            let now_ns = t.offline_now_ns();
            let f = crate::tick::offline_frame_at(now_ns, StickInput::new(5.0, 0.0));
            last = Some(cycle(
                t,
                base,
                ring,
                &mut |_: Option<Pose2>| Some(f),
                Clock {
                    now_ns,
                    stop_asked: false,
                },
            ));
        }
        last.unwrap()
    }

    #[test]
    fn a_refused_command_and_a_nan_reading_are_faults_from_the_next_tick() {
        let mut t = tick();
        let mut base = Line {
            x_m: 0.0,
            refuse: false,
        };
        let mut ring = Ring(vec![Echo::NoEcho; 24]);
        ring.0[2] = Echo::Range(2.0);
        let d = run(&mut t, &mut base, &mut ring, 100);
        assert_eq!(d.ticked.safety, Safety::Ok);
        assert!(base.x_m > 0.0, "applied");
        assert_eq!(d.ticked.sonar.map(|s| s.count), Some(24));
        base.refuse = true;
        let d = run(&mut t, &mut base, &mut ring, 1);
        assert!(d.base_failed && d.ticked.safety == Safety::Ok);
        base.refuse = false;
        assert_eq!(
            run(&mut t, &mut base, &mut ring, 1).ticked.safety,
            Safety::Fault
        );

        let mut t = tick();
        ring.0[5] = Echo::Range(f64::NAN);
        let d = run(&mut t, &mut base, &mut ring, 1);
        assert!(d.sonar_failed && d.ticked.sonar.is_none());
        assert_eq!(d.ticked.report.nearest_echo_m, None, "ran without them");
        ring.0[5] = Echo::NoEcho;
        assert_eq!(
            run(&mut t, &mut base, &mut ring, 1).ticked.safety,
            Safety::Fault
        );
    }
}
