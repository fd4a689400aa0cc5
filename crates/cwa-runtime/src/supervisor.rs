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
//! * **Neutral**: a stick back at neutral sets the target to 0 on the same
//!   cycle (the controller's own law: `v ∝ F_x`).
//! * **Switch-on inhibit** (ISO 7176-14 §8.3): a driver whose first frames
//!   are deflected gets no motion until neutral has been seen. The inhibit
//!   is armed again after any stale gap (the driver's input, or the base's
//!   odometry): a driver whose link stalled with the stick held, and who
//!   resumes deflected, is held until neutral. Neutral is seen when the
//!   latest frame is neutral, or when a neutral frame arrived since the last
//!   cycle ([`StickFrame::neutrals`] counts them): a touch that lands at
//!   neutral and drags at once, faster than a cycle, passes neutral.
//! * **Fault**: a cycle that ended in an emergency stop latches the fault
//!   state until a neutral stick is seen again.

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
}

/// The supervisor's memory between cycles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervisor {
    stale_ns: u64,
    session: Option<u64>,
    neutral_seen: bool,
    fault: bool,
    last_neutrals: u64,
}

impl Supervisor {
    /// A supervisor with a staleness limit of `stale_ms` (> 0) and the
    /// neutral zone [`NEUTRAL_TOLERANCE`].
    pub fn new(stale_ms: f64) -> Self {
        Self {
            stale_ns: (stale_ms.max(1.0) * 1e6) as u64,
            session: None,
            neutral_seen: false,
            fault: false,
            last_neutrals: 0,
        }
    }

    /// A supervisor for an offline run's one driver, `session`, whose stick
    /// was at neutral before the run began (a scripted stick may start
    /// deflected). Its frames are always fresh; every other rule holds.
    pub fn ready_for(session: u64) -> Self {
        Self {
            session: Some(session),
            neutral_seen: true,
            ..Self::new(1e3)
        }
    }

    /// Arms the switch-on inhibit again (the base's odometry went stale:
    /// the chair moves on only through neutral).
    pub fn rearm(&mut self) {
        self.neutral_seen = false;
    }

    /// Records that the last cycle was an emergency stop (a fault).
    pub fn report_fault(&mut self) {
        self.fault = true;
    }

    /// Decides the stick for the cycle at `now_ns` from the driver's latest
    /// frame (`None`: no driver connected).
    pub fn decide(&mut self, now_ns: u64, frame: Option<StickFrame>) -> Decision {
        let hold = |safety: Safety, age_ms: Option<f64>| Decision {
            stick: StickInput::default(),
            soft_stop: true,
            safety,
            age_ms,
        };
        let Some(f) = frame else {
            self.session = None;
            self.neutral_seen = false;
            self.last_neutrals = 0;
            return hold(Safety::NoClient, None);
        };
        if self.session != Some(f.session) {
            // A new driver: the switch-on inhibit starts again.
            self.session = Some(f.session);
            self.neutral_seen = false;
            self.last_neutrals = 0;
        }
        let neutral_arrived = f.neutrals > self.last_neutrals;
        self.last_neutrals = f.neutrals;
        let age_ns = now_ns.saturating_sub(f.received_ns);
        let age_ms = Some(age_ns as f64 / 1e6);
        if age_ns > self.stale_ns {
            // Motion resumes only through neutral after the gap.
            self.neutral_seen = false;
            return hold(Safety::Stale, age_ms);
        }
        let neutral = neutral_arrived || is_neutral(f.stick);
        if neutral {
            self.neutral_seen = true;
            self.fault = false;
        }
        if self.fault {
            return hold(Safety::Fault, age_ms);
        }
        if !self.neutral_seen {
            return hold(Safety::Inhibited, age_ms);
        }
        Decision {
            stick: f.stick,
            soft_stop: false,
            safety: Safety::Ok,
            age_ms,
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
    fn a_stale_gap_arms_the_inhibit_again() {
        let mut s = Supervisor::new(100.0);
        assert_eq!(s.decide(1_000_000, frame(0.0, 1, 1)).safety, Safety::Ok);
        assert_eq!(s.decide(2_000_000, frame(6.0, 2, 1)).safety, Safety::Ok);
        // Silent for 1.5 s with the stick held: stale.
        assert_eq!(
            s.decide(1_500_000_000, frame(6.0, 2, 1)).safety,
            Safety::Stale
        );
        // Resumed, still deflected: held until neutral.
        let d = s.decide(1_510_000_000, frame(6.0, 1_505, 1));
        assert_eq!(
            (d.safety, d.stick),
            (Safety::Inhibited, StickInput::default())
        );
        assert_eq!(
            s.decide(1_520_000_000, frame(0.0, 1_515, 1)).safety,
            Safety::Ok
        );
        assert_eq!(s.decide(1_530_000_000, frame(6.0, 1_525, 1)).stick.fx, 6.0);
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
        assert_eq!(
            s.decide(310_000_000, f(6.0, 305, 1)).safety,
            Safety::Inhibited
        );
        assert_eq!(s.decide(320_000_000, f(6.0, 315, 2)).safety, Safety::Ok);
        // The base's odometry went stale: inhibited again until neutral.
        s.rearm();
        assert_eq!(
            s.decide(330_000_000, f(6.0, 325, 2)).safety,
            Safety::Inhibited
        );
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
