//! The safety supervisor of the live system: what stick the cycle gets.
//!
//! Pure: it takes the latest stick frame (with the time it arrived, on the
//! loop's monotonic clock) and the time now, and decides the stick to apply
//! and the safety state. The rules:
//!
//! * **No client** or **stale input** (no valid frame for `stale_ms`, or the
//!   link lost): the target speed is 0 — the chair slows at the
//!   deceleration limit and is held at rest (a soft stop); it never coasts
//!   on the last command.
//! * **Resume window**: a stale gap no longer than the resume window (a
//!   link that jitters: Wi-Fi, a busy machine) only slows the chair; when
//!   fresh frames flow again (two within `stale_ms` of each other) it
//!   drives on from the speed it has, ramping at the acceleration limit,
//!   with no neutral needed. A link that brings one frame now and then
//!   (throttled, its frames ever later) never flows again: the chair stays
//!   held, and the gap outlasts the window. The gap is measured from
//!   the arrival of the last frame before it to the first fresh one after
//!   it ([`LinkGap`]); a window of 0 makes every stale gap arm the inhibit.
//! * **Neutral**: a stick back at neutral sets the target to 0 on the same
//!   cycle (the controller's own law: `v ∝ F_x`).
//! * **Switch-on inhibit** (ISO 7176-14 §8.3): a driver whose first frames
//!   are deflected gets no motion until neutral has been seen. The inhibit
//!   is armed again by a stale gap longer than the resume window, by a lost
//!   connection or a new session, and by stale odometry ([`Supervisor::rearm`]):
//!   a driver whose link stalled with the stick held, and who resumes
//!   deflected, is held until neutral. Neutral is seen when the latest
//!   frame is neutral, or when a neutral frame arrived since the last cycle
//!   ([`StickFrame::neutrals`] counts them): a touch that lands at neutral
//!   and drags at once, faster than a cycle, passes neutral.
//! * **Fault**: a cycle that ended in an emergency stop latches the fault
//!   state until a neutral stick is seen again.

use crate::link_gap::GapWatch;
pub use crate::link_gap::LinkGap;
use cwa_control::StickInput;
use serde::{Deserialize, Serialize};

/// The neutral zone, stick units: a stick with both axes within it is at
/// neutral (the link counts neutral frames with the same test).
pub const NEUTRAL_TOLERANCE: f64 = 0.05;

/// Whether `s` is at neutral: `|fx| ≤ 0.05` and `|fy| ≤ 0.05`
/// ([`NEUTRAL_TOLERANCE`]).
pub fn is_neutral(s: StickInput) -> bool {
    s.fx.abs() <= NEUTRAL_TOLERANCE && s.fy.abs() <= NEUTRAL_TOLERANCE
}

/// The safety state, as `/state` and the link report it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Safety {
    /// A driver's fresh stick is applied.
    Ok,
    /// Nobody drives: the chair is held at rest.
    NoClient,
    /// The driver's input is older than `stale_ms`: the chair slows to rest.
    Stale,
    /// Switch-on inhibit: the stick has not been at neutral since the
    /// driver connected.
    Inhibited,
    /// A fault (emergency stop) until the stick is back at neutral.
    Fault,
}

impl Safety {
    /// The word used in `/state`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Safety::Ok => "ok",
            Safety::NoClient => "no-client",
            Safety::Stale => "stale",
            Safety::Inhibited => "inhibited",
            Safety::Fault => "fault",
        }
    }
}

/// Why the switch-on inhibit holds the chair: what armed it last.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Inhibit {
    /// A driver's session began (a new driver, a connection back, or a
    /// seat taken again after the frames came too sparsely to keep it).
    NewSession,
    /// A stale gap in the driver's frames outlasted the resume window.
    LinkGap,
    /// The base's odometry went stale.
    Odometry,
}

impl Inhibit {
    /// The word used in `/state`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Inhibit::NewSession => "new-session",
            Inhibit::LinkGap => "link-gap",
            Inhibit::Odometry => "odometry",
        }
    }
}

/// The latest stick frame of the driver.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StickFrame {
    /// The stick, controller units (already validated by the link).
    pub stick: StickInput,
    /// When it arrived, ns on the loop's monotonic clock.
    pub received_ns: u64,
    /// The driver's session number (a new number is a new driver).
    pub session: u64,
    /// Neutral frames the driver has sent in this session so far (0 where
    /// the writer does not count them).
    pub neutrals: u64,
    /// The link's frame number (`None`: not a link frame).
    pub seq: Option<u64>,
}

/// What the supervisor decided for one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The stick the cycle applies (neutral unless [`Safety::Ok`]).
    pub stick: StickInput,
    /// Whether the cycle must soft-stop (target speed 0, ramped).
    pub soft_stop: bool,
    /// The state.
    pub safety: Safety,
    /// Age of the driver's last frame, ms (`None`: no driver).
    pub age_ms: Option<f64>,
    /// The last stale gap of the driver's session that has ended (`None`:
    /// none yet, or no driver).
    pub link_gap: Option<LinkGap>,
    /// What armed the switch-on inhibit, while it holds the chair
    /// ([`Safety::Inhibited`]; `None` in every other state).
    pub inhibit: Option<Inhibit>,
}

/// The supervisor's memory between cycles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervisor {
    stale_ns: u64,
    session: Option<u64>,
    /// What armed the switch-on inhibit (`None`: neutral seen since).
    armed: Option<Inhibit>,
    fault: bool,
    last_neutrals: u64,
    gaps: GapWatch,
}

impl Supervisor {
    /// A supervisor with a staleness limit of `stale_ms` (> 0), the
    /// neutral zone [`NEUTRAL_TOLERANCE`] and no resume window (every stale
    /// gap arms the switch-on inhibit; see [`Self::with_resume_window_s`]).
    pub fn new(stale_ms: f64) -> Self {
        Self {
            stale_ns: (stale_ms.max(1.0) * 1e6) as u64,
            session: None,
            armed: Some(Inhibit::NewSession),
            fault: false,
            last_neutrals: 0,
            gaps: GapWatch::new(0.0, (stale_ms.max(1.0) * 1e6) as u64),
        }
    }

    /// The same supervisor with a resume window of `window_s` seconds, in
    /// `[0, 2]` (clamped; not a number: 0): a stale gap no longer than it
    /// slows the chair, and the chair drives on when fresh frames return.
    pub fn with_resume_window_s(mut self, window_s: f64) -> Self {
        self.gaps = GapWatch::new(window_s, self.stale_ns);
        self
    }

    /// A supervisor for an offline run's one driver, `session`, whose stick
    /// was at neutral before the run began (a scripted stick may start
    /// deflected). Its frames are always fresh; every other rule holds.
    pub fn ready_for(session: u64) -> Self {
        Self {
            session: Some(session),
            armed: None,
            ..Self::new(1e3)
        }
    }

    /// Arms the switch-on inhibit again (the base's odometry went stale:
    /// the chair moves on only through neutral).
    pub fn rearm(&mut self) {
        self.armed = Some(Inhibit::Odometry);
    }

    /// Records that the last cycle was an emergency stop (a fault).
    pub fn report_fault(&mut self) {
        self.fault = true;
    }

    /// Decides the stick for the cycle at `now_ns` from the driver's latest
    /// frame (`None`: no driver connected).
    pub fn decide(&mut self, now_ns: u64, frame: Option<StickFrame>) -> Decision {
        let Some(f) = frame else {
            self.session = None;
            self.armed = Some(Inhibit::NewSession);
            self.last_neutrals = 0;
            self.gaps.reset();
            return self.hold(Safety::NoClient, None);
        };
        if self.session != Some(f.session) {
            // A new driver: the switch-on inhibit starts again.
            self.session = Some(f.session);
            self.armed = Some(Inhibit::NewSession);
            self.last_neutrals = 0;
            self.gaps.reset();
        }
        let neutral_arrived = f.neutrals > self.last_neutrals;
        self.last_neutrals = f.neutrals;
        let age_ns = now_ns.saturating_sub(f.received_ns);
        let age_ms = Some(age_ns as f64 / 1e6);
        if age_ns > self.stale_ns {
            // Beyond the resume window, motion resumes only through
            // neutral after the gap.
            if self.gaps.stale(f.received_ns, now_ns) {
                self.armed = Some(Inhibit::LinkGap);
            }
            return self.hold(Safety::Stale, age_ms);
        }
        let gap = self.gaps.fresh(f.received_ns, now_ns);
        if gap.rearm {
            self.armed = Some(Inhibit::LinkGap);
        }
        let neutral = neutral_arrived || is_neutral(f.stick);
        if neutral {
            self.armed = None;
            self.fault = false;
        }
        if gap.held {
            // Fresh, but the frames do not flow yet (one frame after a
            // gap, or a link that brings one now and then): still held.
            return self.hold(Safety::Stale, age_ms);
        }
        if self.fault {
            return self.hold(Safety::Fault, age_ms);
        }
        if self.armed.is_some() {
            return self.hold(Safety::Inhibited, age_ms);
        }
        Decision {
            stick: f.stick,
            soft_stop: false,
            safety: Safety::Ok,
            age_ms,
            link_gap: self.gaps.last(),
            inhibit: None,
        }
    }

    /// The chair held: neutral, a soft stop, in state `safety`.
    fn hold(&self, safety: Safety, age_ms: Option<f64>) -> Decision {
        Decision {
            stick: StickInput::default(),
            soft_stop: true,
            safety,
            age_ms,
            link_gap: self.gaps.last(),
            inhibit: self.armed.filter(|_| safety == Safety::Inhibited),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(fx: f64, t_ms: u64, session: u64) -> Option<StickFrame> {
        Some(StickFrame {
            stick: StickInput::new(fx, 0.0),
            received_ns: t_ms * 1_000_000,
            session,
            neutrals: 0,
            seq: None,
        })
    }

    #[test]
    fn no_client_and_stale_input_hold_the_chair() {
        let mut s = Supervisor::new(100.0);
        let d = s.decide(0, None);
        assert_eq!((d.safety, d.soft_stop), (Safety::NoClient, true));
        assert_eq!(s.decide(10_000_000, frame(0.0, 5, 1)).safety, Safety::Ok);
        assert_eq!(s.decide(50_000_000, frame(5.0, 45, 1)).safety, Safety::Ok);
        // 100 ms after the last frame: still fresh; 101 ms: stale.
        assert_eq!(s.decide(145_000_000, frame(5.0, 45, 1)).safety, Safety::Ok);
        let d = s.decide(146_000_001, frame(5.0, 45, 1));
        assert_eq!(
            (d.safety, d.stick, d.soft_stop),
            (Safety::Stale, StickInput::default(), true)
        );
    }

    #[test]
    fn switch_on_is_inhibited_until_neutral_and_again_for_a_new_driver() {
        let mut s = Supervisor::new(100.0);
        assert_eq!(
            s.decide(1_000_000, frame(6.0, 1, 1)).safety,
            Safety::Inhibited
        );
        assert_eq!(
            s.decide(2_000_000, frame(6.0, 2, 1)).stick,
            StickInput::default()
        );
        assert_eq!(s.decide(3_000_000, frame(0.01, 3, 1)).safety, Safety::Ok);
        let d = s.decide(4_000_000, frame(6.0, 4, 1));
        assert_eq!((d.safety, d.stick.fx), (Safety::Ok, 6.0));
        // Reconnected (a new session) while deflected: inhibited again.
        assert_eq!(
            s.decide(5_000_000, frame(6.0, 5, 2)).safety,
            Safety::Inhibited
        );
    }

    #[test]
    fn without_a_resume_window_every_stale_gap_arms_the_inhibit_again() {
        let mut s = Supervisor::new(100.0);
        assert_eq!(s.decide(1_000_000, frame(0.0, 1, 1)).safety, Safety::Ok);
        assert_eq!(s.decide(2_000_000, frame(6.0, 2, 1)).safety, Safety::Ok);
        // Silent for 1.5 s with the stick held: stale.
        assert_eq!(
            s.decide(1_500_000_000, frame(6.0, 2, 1)).safety,
            Safety::Stale
        );
        // One frame back: still held until the frames flow.
        let d = s.decide(1_510_000_000, frame(6.0, 1_505, 1));
        assert_eq!((d.safety, d.stick), (Safety::Stale, StickInput::default()));
        // Flowing, still deflected: held until neutral.
        let d = s.decide(1_520_000_000, frame(6.0, 1_515, 1));
        assert_eq!(
            (d.safety, d.stick),
            (Safety::Inhibited, StickInput::default())
        );
        assert_eq!(
            s.decide(1_530_000_000, frame(0.0, 1_525, 1)).safety,
            Safety::Ok
        );
        assert_eq!(s.decide(1_540_000_000, frame(6.0, 1_535, 1)).stick.fx, 6.0);
        // A gap just over the staleness limit arms it too (window 0).
        assert_eq!(
            s.decide(1_636_000_001, frame(6.0, 1_535, 1)).safety,
            Safety::Stale
        );
        s.decide(1_640_000_000, frame(6.0, 1_638, 1));
        let d = s.decide(1_650_000_000, frame(6.0, 1_648, 1));
        assert_eq!(d.safety, Safety::Inhibited);
        let gap = d.link_gap.unwrap();
        assert_eq!((gap.ms, gap.resumed, gap.count), (113.0, false, 2));
        assert_eq!(d.inhibit, Some(Inhibit::LinkGap));
    }

    #[test]
    fn a_gap_within_the_resume_window_slows_and_then_drives_on_without_neutral() {
        let mut s = Supervisor::new(100.0).with_resume_window_s(0.5);
        assert_eq!(s.decide(1_000_000, frame(0.0, 1, 1)).safety, Safety::Ok);
        assert_eq!(s.decide(2_000_000, frame(6.0, 2, 1)).link_gap, None);
        // 230 ms without a frame, the stick held: stale (a soft stop)...
        let d = s.decide(200_000_000, frame(6.0, 2, 1));
        assert_eq!((d.safety, d.soft_stop), (Safety::Stale, true));
        assert_eq!(d.stick, StickInput::default());
        assert_eq!(
            s.decide(230_000_000, frame(6.0, 2, 1)).safety,
            Safety::Stale
        );
        // ...the first frame back (the frames do not flow yet)...
        let d = s.decide(240_000_000, frame(6.0, 232, 1));
        assert_eq!((d.safety, d.soft_stop), (Safety::Stale, true));
        // ...and the next: on at once, still deflected.
        let d = s.decide(250_000_000, frame(6.0, 249, 1));
        assert_eq!(
            (d.safety, d.stick.fx, d.soft_stop),
            (Safety::Ok, 6.0, false)
        );
        assert_eq!(
            d.link_gap,
            Some(LinkGap {
                ms: 247.0,
                resumed: true,
                count: 1
            })
        );
        // The report stays until the next gap.
        assert_eq!(
            s.decide(260_000_000, frame(6.0, 255, 1)).link_gap,
            d.link_gap
        );
    }

    #[test]
    fn a_link_that_brings_a_frame_now_and_then_never_drives_on() {
        // A throttled link: a frame every 150 ms, each one ever later.
        let mut s = Supervisor::new(100.0).with_resume_window_s(0.5);
        s.decide(1_000_000, frame(0.0, 1, 1));
        s.decide(10_000_000, frame(6.0, 9, 1));
        let mut said = Vec::new();
        for k in 0..=40u64 {
            let at_ms = 9 + 150 * k;
            for c in 1..=15u64 {
                let now_ms = at_ms + 10 * c;
                let d = s.decide(now_ms * 1_000_000, frame(6.0, at_ms, 1));
                said.push((now_ms, d.safety, d.stick.fx));
            }
        }
        // Held from the first gap on (stale, never the stick applied),
        // and armed once the gap outlasts the window.
        assert!(said
            .iter()
            .filter(|&&(t, _, _)| t > 130)
            .all(|&(_, safety, fx)| safety == Safety::Stale && fx == 0.0));
        // Flowing again, deflected: inhibited until neutral.
        let t = 9 + 150 * 41;
        s.decide(t * 1_000_000, frame(6.0, t, 1));
        let d = s.decide((t + 10) * 1_000_000, frame(6.0, t + 10, 1));
        assert_eq!(d.safety, Safety::Inhibited);
        assert!(!d.link_gap.unwrap().resumed);
    }

    #[test]
    fn a_gap_beyond_the_resume_window_wants_neutral_however_it_is_seen() {
        let mut s = Supervisor::new(100.0).with_resume_window_s(0.5);
        s.decide(1_000_000, frame(0.0, 1, 1));
        s.decide(2_000_000, frame(6.0, 2, 1));
        // Seen stale while it lasts: armed once it outlasts the window.
        assert_eq!(
            s.decide(400_000_000, frame(6.0, 2, 1)).safety,
            Safety::Stale
        );
        assert_eq!(
            s.decide(1_200_000_000, frame(6.0, 2, 1)).safety,
            Safety::Stale
        );
        s.decide(1_210_000_000, frame(6.0, 1_202, 1));
        let d = s.decide(1_220_000_000, frame(6.0, 1_212, 1));
        assert_eq!(
            (d.safety, d.stick),
            (Safety::Inhibited, StickInput::default())
        );
        let gap = d.link_gap.unwrap();
        assert_eq!((gap.ms, gap.resumed), (1_210.0, false));
        assert_eq!(
            s.decide(1_230_000_000, frame(0.0, 1_225, 1)).safety,
            Safety::Ok
        );
        assert_eq!(s.decide(1_240_000_000, frame(6.0, 1_235, 1)).stick.fx, 6.0);
        // Seen stale once early, then not again until its end (the loop
        // itself was late): its length at the end arms it.
        assert_eq!(
            s.decide(1_340_000_000, frame(6.0, 1_235, 1)).safety,
            Safety::Stale
        );
        s.decide(1_900_000_000, frame(6.0, 1_899, 1));
        let d = s.decide(1_910_000_000, frame(6.0, 1_905, 1));
        assert_eq!(d.safety, Safety::Inhibited);
        assert_eq!(d.link_gap.unwrap().ms, 670.0);
        // A neutral frame that came back first counts (the stick let go
        // during the gap).
        s.decide(2_400_000_000, frame(6.0, 1_905, 1));
        let d = s.decide(2_500_000_000, frame(0.0, 2_495, 1));
        assert_eq!(d.safety, Safety::Stale);
        assert_eq!(
            s.decide(2_510_000_000, frame(6.0, 2_505, 1)).safety,
            Safety::Ok
        );
        // A gap just within the window resumes.
        s.decide(2_520_000_000, frame(6.0, 2_515, 1));
        assert_eq!(
            s.decide(2_900_000_000, frame(6.0, 2_515, 1)).safety,
            Safety::Stale
        );
        s.decide(3_012_000_000, frame(6.0, 3_010, 1));
        let d = s.decide(3_016_000_000, frame(6.0, 3_015, 1));
        assert_eq!((d.safety, d.link_gap.unwrap().resumed), (Safety::Ok, true));
    }

    #[test]
    fn a_new_driver_or_none_starts_without_a_gap_and_with_the_inhibit() {
        let mut s = Supervisor::new(100.0).with_resume_window_s(0.5);
        s.decide(1_000_000, frame(0.0, 1, 1));
        s.decide(200_000_000, frame(6.0, 2, 1));
        s.decide(210_000_000, frame(6.0, 205, 1));
        assert!(s.decide(220_000_000, frame(6.0, 215, 1)).link_gap.is_some());
        // A new session after a short silence: the inhibit, no gap.
        let d = s.decide(300_000_000, frame(6.0, 295, 2));
        assert_eq!((d.safety, d.link_gap), (Safety::Inhibited, None));
        assert_eq!(d.inhibit, Some(Inhibit::NewSession));
        s.decide(310_000_000, frame(0.0, 305, 2));
        assert_eq!(s.decide(320_000_000, frame(6.0, 315, 2)).safety, Safety::Ok);
        // The connection lost, the same session back within the window:
        // a lost connection arms the inhibit.
        assert_eq!(s.decide(330_000_000, None).safety, Safety::NoClient);
        let d = s.decide(340_000_000, frame(6.0, 335, 2));
        assert_eq!((d.safety, d.link_gap), (Safety::Inhibited, None));
    }

    #[test]
    fn a_neutral_frame_between_two_cycles_counts() {
        let mut s = Supervisor::new(100.0);
        let f = |fx: f64, t_ms: u64, neutrals: u64| {
            Some(StickFrame {
                stick: StickInput::new(fx, 0.0),
                received_ns: t_ms * 1_000_000,
                session: 1,
                neutrals,
                seq: None,
            })
        };
        // The first cycle sees a deflected frame, no neutral before it.
        assert_eq!(s.decide(10_000_000, f(6.0, 9, 0)).safety, Safety::Inhibited);
        // A neutral frame came and went between two cycles (the touch
        // landed at neutral, the drag followed within a period).
        assert_eq!(s.decide(20_000_000, f(6.0, 19, 1)).safety, Safety::Ok);
        // After a stale gap, an old count does not clear the inhibit.
        assert_eq!(s.decide(300_000_000, f(6.0, 19, 1)).safety, Safety::Stale);
        assert_eq!(s.decide(310_000_000, f(6.0, 305, 1)).safety, Safety::Stale);
        assert_eq!(
            s.decide(315_000_000, f(6.0, 311, 1)).safety,
            Safety::Inhibited
        );
        assert_eq!(s.decide(320_000_000, f(6.0, 315, 2)).safety, Safety::Ok);
        // The base's odometry went stale: inhibited again until neutral.
        s.rearm();
        let d = s.decide(330_000_000, f(6.0, 325, 2));
        assert_eq!(
            (d.safety, d.inhibit),
            (Safety::Inhibited, Some(Inhibit::Odometry))
        );
    }

    /// A driver's frames, arriving at `arrivals` (ms, rising; `true`:
    /// neutral), read by cycles every 10 ms as the live loop reads its
    /// slot: the latest frame that has arrived, with the count of neutral
    /// frames so far. Each cycle's time and decision.
    fn run(s: &mut Supervisor, arrivals: &[(u64, bool)]) -> Vec<(u64, Decision)> {
        let end = arrivals.last().map_or(0, |a| a.0) + 20;
        let mut out = Vec::new();
        let mut t_ms = 0;
        while t_ms <= end {
            let arrived = arrivals.iter().take_while(|a| a.0 <= t_ms);
            let (mut latest, mut neutrals) = (None, 0);
            for &(at, neutral) in arrived {
                neutrals += u64::from(neutral);
                let fx = if neutral { 0.0 } else { 6.0 };
                latest = Some((at, fx));
            }
            let f = latest.map(|(at, fx)| StickFrame {
                stick: StickInput::new(fx, 0.0),
                received_ns: at * 1_000_000,
                session: 1,
                neutrals,
                seq: None,
            });
            out.push((t_ms, s.decide(t_ms * 1_000_000, f)));
            t_ms += 10;
        }
        out
    }

    /// Arrival times from gaps (ms) and neutral flags; the first frame,
    /// neutral, at 1 ms.
    fn arrivals(gaps: &[(u64, bool)]) -> Vec<(u64, bool)> {
        let mut t = 1;
        let mut out = vec![(t, true)];
        for &(g, neutral) in gaps {
            t += g;
            out.push((t, neutral));
        }
        out
    }

    /// Whether, before `t_ms`, two frames that flow are further apart than
    /// `window_ms` less a cycle. A frame flows when a cycle (every 10 ms)
    /// finds it the latest and the one the cycle before found arrived
    /// within 100 ms before it (the first frame counts).
    fn no_flow_beyond(a: &[(u64, bool)], window_ms: u64, t_ms: u64) -> bool {
        let mut seen: Vec<u64> = Vec::new();
        for c in (0..=t_ms).step_by(10) {
            if let Some(l) = a.iter().rev().find(|f| f.0 <= c) {
                if seen.last() != Some(&l.0) {
                    seen.push(l.0);
                }
            }
        }
        let flows: Vec<u64> = seen
            .iter()
            .enumerate()
            .filter(|(i, &at)| *i == 0 || at - seen[i - 1] <= 100)
            .map(|(_, &at)| at)
            .collect();
        flows.windows(2).any(|w| w[1] - w[0] + 10 > window_ms)
            || flows.last().is_some_and(|&l| t_ms - l + 10 > window_ms)
    }

    /// What `/state` is told agrees with itself: a gap that did not resume
    /// is longer than the window and one that did is not (the chair was
    /// held for `ms`), and an inhibit always says what armed it.
    fn check_the_report(
        d: &Decision,
        window_ms: u64,
    ) -> Result<(), proptest::test_runner::TestCaseError> {
        if let Some(g) = d.link_gap {
            proptest::prop_assert_eq!(g.resumed, g.ms <= window_ms as f64, "{:?}", g);
        }
        proptest::prop_assert_eq!(
            d.inhibit.is_some(),
            d.safety == Safety::Inhibited,
            "{:?}",
            d
        );
        Ok(())
    }

    proptest::proptest! {
        /// Whatever the frames' arrival pattern, no deflected stick is
        /// applied after a gap longer than the window (and than the stale
        /// time, by more than a cycle) until a neutral frame has arrived
        /// after it.
        #[test]
        fn no_motion_after_a_gap_beyond_the_window_until_neutral(
            window_ms in 0u64..1_000,
            gaps in proptest::collection::vec(
                (proptest::prop_oneof![1u64..60, 60u64..400, 400u64..1_500], proptest::bool::weighted(0.1)),
                1..40,
            ),
        ) {
            let a = arrivals(&gaps);
            let mut s = Supervisor::new(100.0).with_resume_window_s(window_ms as f64 / 1e3);
            let cycles = run(&mut s, &a);
            for (_, d) in &cycles {
                check_the_report(d, window_ms)?;
            }
            // From each long gap's end: held until a neutral arrives.
            for w in a.windows(2) {
                if w[1].0 - w[0].0 <= window_ms.max(100) + 10 {
                    continue;
                }
                let neutral_at = a.iter().find(|f| f.0 >= w[1].0 && f.1).map_or(u64::MAX, |f| f.0);
                for (t, d) in &cycles {
                    if *t >= w[1].0 && *t < neutral_at {
                        proptest::prop_assert_eq!(d.stick, StickInput::default(), "at {} ms after the gap {:?}", t, w);
                        proptest::prop_assert_ne!(d.safety, Safety::Ok);
                    }
                }
            }
        }

        /// Gaps shorter than the window by a cycle arm the inhibit only
        /// where frames came too sparsely to flow for longer than the
        /// window; every cycle that finds the frames flowing applies them.
        #[test]
        fn gaps_within_the_window_never_inhibit(
            window_ms in 110u64..2_000,
            gaps in proptest::collection::vec((1u64..2_000, proptest::bool::weighted(0.1)), 1..40),
        ) {
            let gaps: Vec<_> = gaps.into_iter().map(|(g, n)| (g.min(window_ms - 10), n)).collect();
            let a = arrivals(&gaps);
            let mut s = Supervisor::new(100.0).with_resume_window_s(window_ms as f64 / 1e3);
            let mut before: Option<(u64, Decision)> = None;
            for (t, d) in run(&mut s, &a) {
                // Inhibited only after a span longer than the window (less
                // a cycle) between two frames that flow (each within the
                // stale time of the one before).
                if d.safety == Safety::Inhibited {
                    proptest::prop_assert!(
                        no_flow_beyond(&a, window_ms, t),
                        "inhibited at {} ms with no span beyond the window", t
                    );
                }
                // The frames flow (this cycle's frame fresh, and new, and
                // within the stale time of the last cycle's): applied.
                let arrived = |t: u64, d: &Decision| d.age_ms.map(|age| t as f64 - age);
                if let (Some(now), Some((t0, d0))) = (arrived(t, &d), before) {
                    if let Some(then) = arrived(t0, &d0) {
                        let flowing = d.age_ms.is_some_and(|age| age <= 100.0) && now > then && now - then <= 100.0;
                        if flowing && !no_flow_beyond(&a, window_ms, t) {
                            proptest::prop_assert_eq!(d.safety, Safety::Ok, "at {} ms", t);
                        }
                    }
                }
                before = Some((t, d));
                if let Some(g) = d.link_gap {
                    proptest::prop_assert!(g.resumed || no_flow_beyond(&a, window_ms, t), "{:?}", g);
                }
                check_the_report(&d, window_ms)?;
            }
        }
    }

    #[test]
    fn a_fault_latches_until_neutral() {
        let mut s = Supervisor::new(100.0);
        s.decide(1_000_000, frame(0.0, 1, 1));
        s.report_fault();
        assert_eq!(s.decide(2_000_000, frame(6.0, 2, 1)).safety, Safety::Fault);
        assert_eq!(s.decide(3_000_000, frame(0.0, 3, 1)).safety, Safety::Ok);
        assert_eq!(s.decide(4_000_000, frame(6.0, 4, 1)).safety, Safety::Ok);
    }
}
