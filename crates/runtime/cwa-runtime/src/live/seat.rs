//! The driver's seat, beside the input slot it guards: who drives (the
//! session number and the address), and the only way into the loop's
//! input slot ([`Shared::input`]): every write and every clear happens
//! under the seat's lock, for the session that holds it, so that the slot
//! has one writer at a time whichever thread a client's session runs on
//! (the link's, the web side's, ROS 2's). Which client may take the seat,
//! and when it loses it (a duty of fresh frames), is the link's rule
//! (`cwa_link::session`).

use super::clock::monotonic_ns;
use super::live_loop::Shared;
use crate::supervisor::{is_neutral, StickFrame};
use cwa_control::StickInput;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// The driver's seat: who holds it, and the neutral frames it has sent.
#[derive(Debug, Clone, Copy)]
struct Seat {
    id: u64,
    addr: SocketAddr,
    neutrals: u64,
}

/// Who drives now (the session number and the address), and the only way
/// into the loop's input slot: every write and every clear happens under
/// the seat's lock, for the session that holds it, so that the slot has
/// one writer at a time whichever thread a client's session runs on (the
/// link's, the web side's, ROS 2's).
#[derive(Debug, Default)]
pub struct Driver {
    current: Mutex<Option<Seat>>,
    sessions: AtomicU64,
}

impl Driver {
    /// The driving client's address, if any.
    pub fn address(&self) -> Option<SocketAddr> {
        self.current.lock().ok().and_then(|g| g.map(|s| s.addr))
    }

    /// Claims driving for `addr`: its session number, or who drives.
    pub fn claim(&self, addr: SocketAddr) -> Result<u64, SocketAddr> {
        let mut g = self.current.lock().map_err(|_| addr)?;
        if let Some(other) = *g {
            return Err(other.addr);
        }
        let id = self.sessions.fetch_add(1, Ordering::Relaxed) + 1;
        *g = Some(Seat {
            id,
            addr,
            neutrals: 0,
        });
        Ok(id)
    }

    /// Writes `stick` (arrived now, link frame `seq`) into the loop's input
    /// slot for session `id`, if it holds the seat; a neutral stick is
    /// counted. Whether session `id` holds the seat. A slot that stays busy
    /// through every try (the loop's thread paused in the middle of its
    /// copy: a machine that stops a vCPU for 100 ms does that) drops this
    /// frame, as a lost packet would: the driver keeps the seat, and the
    /// loop sees the input go stale if it lasts.
    pub fn write(&self, id: u64, shared: &Shared, stick: StickInput, seq: Option<u64>) -> bool {
        let Ok(mut g) = self.current.lock() else {
            return false;
        };
        let Some(seat) = g.as_mut().filter(|s| s.id == id) else {
            return false;
        };
        if is_neutral(stick) {
            seat.neutrals += 1;
        }
        let _dropped_if_busy = !shared.input.write(Some(StickFrame {
            stick,
            received_ns: monotonic_ns(),
            session: id,
            neutrals: seat.neutrals,
            seq,
        }));
        true
    }

    /// Releases session `id`'s claim and clears the input slot (the chair
    /// stops); whether it held it.
    pub fn release(&self, id: u64, shared: &Shared) -> bool {
        if let Ok(mut g) = self.current.lock() {
            if g.is_some_and(|s| s.id == id) {
                *g = None;
                shared.input.write(None);
                return true;
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One writer at a time: only the session that holds the seat writes
    /// the slot; a second claim is refused naming who drives; a release
    /// clears the slot (the chair stops) and frees the seat.
    #[test]
    fn only_the_seat_holder_writes_the_input_slot() {
        let (shared, seat) = (Shared::default(), Driver::default());
        let a: SocketAddr = "127.0.0.1:1000".parse().unwrap();
        let b: SocketAddr = "127.0.0.1:2000".parse().unwrap();
        let id = seat.claim(a).unwrap();
        assert_eq!(seat.claim(b), Err(a));
        assert_eq!(seat.address(), Some(a));
        assert!(seat.write(id, &shared, StickInput::new(3.0, 0.0), Some(1)));
        assert!(!seat.write(id + 1, &shared, StickInput::new(9.0, 0.0), Some(2)));
        let frame = shared.input.read().and_then(|(f, _)| f).unwrap();
        assert_eq!(
            (frame.stick.fx, frame.session, frame.seq),
            (3.0, id, Some(1))
        );
        // A neutral frame is counted for the switch-on inhibit.
        assert!(seat.write(id, &shared, StickInput::default(), Some(3)));
        let frame = shared.input.read().and_then(|(f, _)| f).unwrap();
        assert_eq!(frame.neutrals, 1);
        assert!(!seat.release(id + 1, &shared));
        assert!(seat.release(id, &shared));
        assert_eq!(shared.input.read().map(|(f, _)| f), Some(None));
        assert!(seat.claim(b).is_ok());
    }

    /// A slot held by a paused reader drops the frame but keeps the seat:
    /// the machine's pause is not the driver's.
    #[test]
    fn a_busy_slot_drops_the_frame_and_keeps_the_seat() {
        let (shared, seat) = (Shared::default(), Driver::default());
        let id = seat.claim("127.0.0.1:1000".parse().unwrap()).unwrap();
        assert!(seat.write(id, &shared, StickInput::new(3.0, 0.0), Some(1)));
        // Hold the slot as a reader paused in its copy would.
        assert!(shared.input.hold_for_test());
        assert!(seat.write(id, &shared, StickInput::new(5.0, 0.0), Some(2)));
        shared.input.release_for_test();
        let frame = shared.input.read().and_then(|(f, _)| f).unwrap();
        assert_eq!(
            frame.seq,
            Some(1),
            "the frame of the busy moment was dropped"
        );
        assert_eq!(seat.address(), "127.0.0.1:1000".parse().ok());
        assert!(seat.write(id, &shared, StickInput::new(5.0, 0.0), Some(3)));
    }
}
