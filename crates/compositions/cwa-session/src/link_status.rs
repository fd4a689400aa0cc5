//! What `cwa joystick` says about its link, from the feedback replies
//! alone (their `safety` word and when they come): a gap the chair drove
//! on after, a gap after which the stick must return to the centre, and
//! the switch-on inhibit at the start. Pure: the clock is passed in.

/// Replies silent for longer than this are a gap in the link, ms (the
/// server's default staleness limit).
pub const GAP_MS: f64 = 100.0;

/// The state of the words seen so far.
#[derive(Debug, Clone, Default)]
pub struct LinkStatus {
    /// Replies counted at the last look.
    replies: u64,
    /// When the reply count last changed, ns.
    last_reply_ns: Option<u64>,
    /// The longest silence since the chair last drove, ms.
    gap_ms: f64,
    /// The safety word of the last reply looked at.
    safety: String,
    /// The chair has driven (`ok`) in this connection.
    drove: bool,
}

/// A duration in words: "230 ms" or "1.2 s".
fn lasting(ms: f64) -> String {
    if ms < 1000.0 {
        format!("{ms:.0} ms")
    } else {
        format!("{:.1} s", ms / 1e3)
    }
}

impl LinkStatus {
    /// A look at `now_ns`: `replies` counted so far, the last one's
    /// `safety` word. What to say, if anything.
    pub fn look(&mut self, now_ns: u64, replies: u64, safety: &str) -> Option<String> {
        if replies < self.replies {
            // A new connection: its replies are counted afresh.
            *self = Self::default();
        }
        if replies == self.replies {
            return None;
        }
        self.replies = replies;
        if let Some(before) = self.last_reply_ns {
            let silent_ms = now_ns.saturating_sub(before) as f64 / 1e6;
            if silent_ms > GAP_MS {
                self.gap_ms = self.gap_ms.max(silent_ms);
            }
        }
        self.last_reply_ns = Some(now_ns);
        if safety == self.safety {
            return None;
        }
        let was = std::mem::replace(&mut self.safety, safety.to_string());
        match safety {
            "ok" => {
                let gap = std::mem::take(&mut self.gap_ms);
                let resumed = self.drove && (gap > 0.0 || was == "stale");
                self.drove = true;
                resumed.then(|| {
                    let gap = if gap > 0.0 {
                        lasting(gap)
                    } else {
                        "some".to_string()
                    };
                    format!("the link lost {gap} of frames; driving on")
                })
            }
            "inhibited" if self.drove => {
                let gap = std::mem::take(&mut self.gap_ms);
                Some(if gap > 0.0 {
                    format!(
                        "the link was lost for {}: let the stick return to the centre to drive again",
                        lasting(gap)
                    )
                } else {
                    "the link was lost: let the stick return to the centre to drive again".into()
                })
            }
            "inhibited" => Some(
                "the chair waits for the stick at the centre before it drives (switch-on inhibit)"
                    .into(),
            ),
            "stale" => Some("the link is late: the chair slows down".into()),
            "fault" => Some(
                "the chair made an emergency stop: let the stick return to the centre to clear it"
                    .into(),
            ),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    /// Replies every 20 ms saying `safety`, from `t_ms` for `n` replies;
    /// what was said.
    fn replies(
        s: &mut LinkStatus,
        count: &mut u64,
        t_ms: &mut u64,
        n: u64,
        safety: &str,
    ) -> Vec<String> {
        let mut said = Vec::new();
        for _ in 0..n {
            *count += 1;
            said.extend(s.look(*t_ms * MS, *count, safety));
            *t_ms += 20;
        }
        said
    }

    #[test]
    fn a_short_gap_is_driven_on_and_a_long_one_wants_the_centre() {
        let mut s = LinkStatus::default();
        let (mut n, mut t) = (0, 0);
        let said = replies(&mut s, &mut n, &mut t, 5, "inhibited");
        assert_eq!(said.len(), 1);
        assert!(said[0].contains("switch-on inhibit"), "{said:?}");
        assert!(replies(&mut s, &mut n, &mut t, 50, "ok").is_empty());
        // Nothing looked at changes while no reply comes.
        assert_eq!(s.look(t * MS + 100 * MS, n, "ok"), None);
        // 230 ms without a reply, then the chair drives on.
        t += 210;
        let said = replies(&mut s, &mut n, &mut t, 1, "stale");
        assert_eq!(said, ["the link is late: the chair slows down"]);
        let said = replies(&mut s, &mut n, &mut t, 10, "ok");
        assert_eq!(said, ["the link lost 230 ms of frames; driving on"]);
        // 1.2 s without a reply, then held until the centre.
        t += 1180;
        let mut said = replies(&mut s, &mut n, &mut t, 1, "stale");
        said.extend(replies(&mut s, &mut n, &mut t, 10, "inhibited"));
        assert_eq!(
            said[1],
            "the link was lost for 1.2 s: let the stick return to the centre to drive again"
        );
        // Through the centre, on again: nothing more to say.
        assert!(replies(&mut s, &mut n, &mut t, 10, "ok").is_empty());
    }

    #[test]
    fn silences_within_the_gap_limit_say_nothing_and_a_reconnect_starts_over() {
        let mut s = LinkStatus::default();
        let (mut n, mut t) = (0, 0);
        replies(&mut s, &mut n, &mut t, 3, "ok");
        t += 70;
        assert!(replies(&mut s, &mut n, &mut t, 3, "ok").is_empty());
        // A new connection: its first replies are the switch-on's.
        let (mut n, mut t) = (0, t + 5_000);
        let said = replies(&mut s, &mut n, &mut t, 3, "inhibited");
        assert!(said[0].contains("switch-on"), "{said:?}");
    }
}
