//! The seat is not kept without driving: a stale gap arms the inhibit,
//! a trickle of frames releases the seat.

use super::serve;
use crate::support;
use crate::support::{pose, v};
use std::time::{Duration, Instant};
use support::link::Link;

#[test]
fn a_stale_gap_arms_the_inhibit_again() {
    let (srv, _d) = serve("inhibit", &[]);
    let (mut c, r) = Link::shake(&srv.link, &srv.token, "drive");
    assert!(r.contains("welcome"));
    c.hold(0.0, 0.0, 0.1);
    c.hold(6.0, 0.0, 1.0);
    assert!(v(&srv.state()) > 0.2);
    // Silent for 1.5 s with the stick deflected, then deflected again.
    std::thread::sleep(Duration::from_millis(1500));
    let stopped = srv.state();
    c.hold(6.0, 0.0, 1.0);
    let s = srv.state();
    assert_eq!(s["safety"], "inhibited", "{s}");
    assert_eq!(v(&s), 0.0, "{s}");
    assert_eq!(pose(&s), pose(&stopped), "no motion without neutral");
    c.hold(0.0, 0.0, 0.1);
    c.hold(6.0, 0.0, 0.6);
    assert!(v(&srv.state()) > 0.1, "through neutral it drives again");
}

/// The trickle of the finding: two frames 1 ms apart every 2.9 s, each
/// pair fresh to the loop for a moment, the input stale the rest of the
/// time. It kept the seat for 14.5 s; now the seat is released 3 s after
/// the last fresh input, and another driver is welcomed.
#[test]
fn a_trickle_of_frame_pairs_does_not_keep_the_seat() {
    let (srv, _d) = serve("trickle", &[]);
    let (mut t, r) = Link::shake(&srv.link, &srv.token, "drive");
    assert!(r.contains("welcome"), "{r}");
    let start = Instant::now();
    let mut released = None;
    for _ in 0..6 {
        for _ in 0..2 {
            let r = t.stick(0.0, 0.0);
            if !r.contains("\"feedback\"") {
                released = Some((start.elapsed(), r));
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        if released.is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2900));
    }
    let (after, why) = released.expect("the trickle kept the seat");
    assert!(why.contains("seat is released") || why.is_empty(), "{why}");
    assert!(
        after < Duration::from_secs(9),
        "released only after {after:?}"
    );
    let (_d2, r) = Link::shake(&srv.link, &srv.token, "drive");
    assert!(r.contains("welcome"), "another driver: {r}");
}
