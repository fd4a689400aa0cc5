//! Stale gaps in the driver's frames: how long each lasted, and whether
//! the chair drove on after it (the resume window) or waits for neutral.
//!
//! A gap begins at a cycle that finds the driver's latest frame older than
//! `stale_ms`. It ends only when the frames flow again: a fresh frame
//! that arrived within `stale_ms` of the one seen before it. It is
//! measured from the arrival of the last frame before it to the arrival
//! of the frame with which they flowed again: the span the chair was held
//! for it, the span the resume window is compared with, so that a gap
//! reported as not resumed is always longer than the window. A link that
//! brings one frame now and then (throttled, lagging ever more) never
//! flows: its gap goes on, and outlasts the window. The supervisor sees
//! one frame a cycle (the latest), so a measured gap is never shorter than
//! the real one (and may be a cycle or a frame longer).

use serde::{Deserialize, Serialize};

/// The longest resume window, s.
pub const MAX_RESUME_WINDOW_S: f64 = 2.0;

/// The last stale gap of the driver's session, as `/state` reports it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinkGap {
    /// From the last frame before the gap to the frame with which the
    /// frames flowed again (the span the chair was held), ms.
    pub ms: f64,
    /// The chair drove on when the frames came back (the gap was within
    /// the resume window); `false`: the switch-on inhibit was armed again
    /// and the chair waits for the stick at neutral.
    pub resumed: bool,
    /// Stale gaps in this driver's session so far (a new gap, even of the
    /// same length, has a new count).
    pub count: u64,
}

/// What a fresh frame means for the gap in progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Fresh {
    /// The gap goes on (the frames do not flow yet): hold the chair.
    pub(crate) held: bool,
    /// The gap has just outlasted the window: arm the inhibit.
    pub(crate) rearm: bool,
}

/// What the supervisor remembers of the gap in progress and the last one.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct GapWatch {
    /// The resume window, ns (0: every stale gap arms the inhibit).
    window_ns: u64,
    /// The staleness limit, ns: frames this close flow.
    stale_ns: u64,
    /// The arrival of the last frame before the gap in progress, ns.
    open_since_ns: Option<u64>,
    /// The arrival of the first fresh frame after it, ns (the frames flow
    /// from there on when the next one comes within `stale_ns`).
    back_ns: Option<u64>,
    /// The arrival of the latest frame seen, ns.
    last_seen_ns: Option<u64>,
    /// The gap in progress has outlasted the window.
    beyond: bool,
    /// The last gap that ended.
    last: Option<LinkGap>,
    /// Gaps counted in this session.
    count: u64,
}

impl GapWatch {
    /// A watch with a resume window of `window_s` seconds (clamped to
    /// `[0, MAX_RESUME_WINDOW_S]`; not a number: 0), for a staleness limit
    /// of `stale_ns`.
    pub(crate) fn new(window_s: f64, stale_ns: u64) -> Self {
        let s = if window_s.is_nan() { 0.0 } else { window_s };
        Self {
            window_ns: (s.clamp(0.0, MAX_RESUME_WINDOW_S) * 1e9) as u64,
            stale_ns,
            ..Self::default()
        }
    }

    /// A new driver's session (or none): nothing seen yet.
    pub(crate) fn reset(&mut self) {
        *self = Self {
            window_ns: self.window_ns,
            stale_ns: self.stale_ns,
            ..Self::default()
        };
    }

    /// The gap in progress at `now_ns` (open since `since`): whether it
    /// has just outlasted the window.
    fn outlasts(&mut self, since: u64, now_ns: u64) -> bool {
        let first = !self.beyond && now_ns.saturating_sub(since) > self.window_ns;
        self.beyond |= first;
        first
    }

    /// A cycle at `now_ns` found the frame that arrived at `received_ns`
    /// stale: a gap is open (since the earliest such frame). Whether it has
    /// outlasted the resume window (the inhibit is to be armed: at every
    /// such cycle, so that a neutral frame that came before a new silence
    /// within the gap does not count for after it).
    pub(crate) fn stale(&mut self, received_ns: u64, now_ns: u64) -> bool {
        self.last_seen_ns = Some(received_ns);
        let since = *self.open_since_ns.get_or_insert(received_ns);
        self.back_ns = None;
        self.outlasts(since, now_ns);
        self.beyond
    }

    /// A cycle at `now_ns` found the frame that arrived at `received_ns`
    /// fresh. With a gap in progress: it ends if the frames flow again
    /// (this one arrived within `stale_ms` of the one seen before it), and
    /// is recorded as lasting until this frame; else it goes on.
    pub(crate) fn fresh(&mut self, received_ns: u64, now_ns: u64) -> Fresh {
        let before = self.last_seen_ns.replace(received_ns);
        let Some(since) = self.open_since_ns else {
            return Fresh {
                held: false,
                rearm: false,
            };
        };
        let back = *self.back_ns.get_or_insert(received_ns);
        let flowing = before
            .is_some_and(|b| received_ns > b && received_ns - b <= self.stale_ns && b >= back);
        if !flowing {
            return Fresh {
                held: true,
                rearm: self.outlasts(since, now_ns),
            };
        }
        // Until this frame: every earlier cycle held the chair for the gap.
        // A gap found beyond the window at a cycle (`beyond`) ends with a
        // frame that arrived after that cycle, so its length is beyond the
        // window too.
        let len_ns = received_ns.saturating_sub(since);
        let rearm = !self.beyond && len_ns > self.window_ns;
        let resumed = !(self.beyond || rearm);
        self.open_since_ns = None;
        self.back_ns = None;
        self.beyond = false;
        self.count += 1;
        self.last = Some(LinkGap {
            ms: len_ns as f64 / 1e6,
            resumed,
            count: self.count,
        });
        Fresh { held: false, rearm }
    }

    /// The last gap that ended in this session.
    pub(crate) fn last(&self) -> Option<LinkGap> {
        self.last
    }
}
