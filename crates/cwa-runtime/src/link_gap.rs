//! Stale gaps in the driver's frames: how long each lasted, and whether
//! the chair drove on after it (the resume window) or waits for neutral.
//!
//! A gap begins at a cycle that finds the driver's latest frame older than
//! `stale_ms`; it is measured from that frame's arrival (the last one
//! before the gap) to the arrival of the first frame the supervisor finds
//! fresh again. The supervisor sees one frame a cycle (the latest), so a
//! measured gap is never shorter than the real one.

use serde::{Deserialize, Serialize};

/// The longest resume window, s.
pub const MAX_RESUME_WINDOW_S: f64 = 2.0;

/// The last stale gap of the driver's session, as `/state` reports it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinkGap {
    /// From the last frame before the gap to the first after it, ms.
    pub ms: f64,
    /// The chair drove on when the frames came back (the gap was within
    /// the resume window); `false`: the switch-on inhibit was armed again
    /// and the chair waits for the stick at neutral.
    pub resumed: bool,
    /// Stale gaps in this driver's session so far (a new gap, even of the
    /// same length, has a new count).
    pub count: u64,
}

/// What the supervisor remembers of the gap in progress and the last one.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct GapWatch {
    /// The resume window, ns (0: every stale gap arms the inhibit).
    window_ns: u64,
    /// The arrival of the last frame before the gap in progress, ns.
    open_since_ns: Option<u64>,
    /// The gap in progress has outlasted the window.
    beyond: bool,
    /// The last gap that ended.
    last: Option<LinkGap>,
    /// Gaps counted in this session.
    count: u64,
}

impl GapWatch {
    /// A watch with a resume window of `window_s` seconds (clamped to
    /// `[0, MAX_RESUME_WINDOW_S]`; not a number: 0).
    pub(crate) fn new(window_s: f64) -> Self {
        let s = if window_s.is_nan() { 0.0 } else { window_s };
        Self {
            window_ns: (s.clamp(0.0, MAX_RESUME_WINDOW_S) * 1e9) as u64,
            ..Self::default()
        }
    }

    /// A new driver's session (or none): nothing seen yet.
    pub(crate) fn reset(&mut self) {
        *self = Self {
            window_ns: self.window_ns,
            ..Self::default()
        };
    }

    /// A cycle at `now_ns` found the frame that arrived at `received_ns`
    /// stale: a gap is open (since the earliest such frame). Whether it
    /// has now outlasted the resume window (the inhibit is to be armed).
    pub(crate) fn stale(&mut self, received_ns: u64, now_ns: u64) -> bool {
        let since = *self.open_since_ns.get_or_insert(received_ns);
        if now_ns.saturating_sub(since) > self.window_ns {
            self.beyond = true;
        }
        self.beyond
    }

    /// A cycle found the frame that arrived at `received_ns` fresh: the gap
    /// in progress, if any, ends and is recorded. Whether it outlasted the
    /// resume window (the inhibit is to be armed).
    pub(crate) fn fresh(&mut self, received_ns: u64) -> bool {
        let Some(since) = self.open_since_ns.take() else {
            return false;
        };
        let len_ns = received_ns.saturating_sub(since);
        let beyond = self.beyond || len_ns > self.window_ns;
        self.beyond = false;
        self.count += 1;
        self.last = Some(LinkGap {
            ms: len_ns as f64 / 1e6,
            resumed: !beyond,
            count: self.count,
        });
        beyond
    }

    /// The last gap that ended in this session.
    pub(crate) fn last(&self) -> Option<LinkGap> {
        self.last
    }
}
