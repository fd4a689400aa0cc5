//! A slot holding one value of a `Copy` type, shared between threads
//! without ever making the control loop wait.
//!
//! A writer or a reader takes the slot's flag with one atomic
//! compare-and-swap, copies the value in or out, and gives the flag back:
//! nobody ever sleeps on it (no mutex, no futex, no wake-up), so giving
//! the flag back is one atomic store. The control loop only *tries*: a
//! write it cannot make (a reader is copying, for a few nanoseconds) is
//! skipped until the next cycle, and a read it cannot make keeps the value
//! it had. The network side, which may wait a little, tries a few times
//! ([`Slot::write`], [`Slot::read`]).

use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// One value of `T` behind a flag, with a version that grows by one a
/// write (0: never written).
#[derive(Debug)]
pub struct Slot<T: Copy> {
    busy: AtomicBool,
    version: AtomicU64,
    value: UnsafeCell<T>,
}

// SAFETY: the value is only touched by the one thread that holds `busy`
// (taken with acquire, given back with release), so a `Copy` value that
// may cross threads may be shared through the slot.
unsafe impl<T: Copy + Send> Sync for Slot<T> {}

impl<T: Copy + Default> Default for Slot<T> {
    fn default() -> Self {
        Self::new(T::default())
    }
}

/// How many times the network side tries before it gives up.
const TRIES: usize = 256;

impl<T: Copy> Slot<T> {
    /// A slot holding `value` (version 0).
    pub fn new(value: T) -> Self {
        Self {
            busy: AtomicBool::new(false),
            version: AtomicU64::new(0),
            value: UnsafeCell::new(value),
        }
    }

    fn take(&self) -> bool {
        self.busy
            .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
            .is_ok()
    }

    fn give_back(&self) {
        self.busy.store(false, Ordering::Release);
    }

    /// Takes the flag as a reader paused mid-copy would hold it (tests of
    /// the writers' side); whether it was free.
    #[cfg(test)]
    pub(crate) fn hold_for_test(&self) -> bool {
        self.take()
    }

    /// Gives back the flag taken by [`Slot::hold_for_test`].
    #[cfg(test)]
    pub(crate) fn release_for_test(&self) {
        self.give_back()
    }

    /// Stores `value` if the slot is free now (one try: the control
    /// loop's side); whether it was stored.
    pub fn try_write(&self, value: T) -> bool {
        if !self.take() {
            return false;
        }
        // SAFETY: `busy` is held: nobody else touches the value.
        unsafe { *self.value.get() = value };
        self.version.fetch_add(1, Ordering::Relaxed);
        self.give_back();
        true
    }

    /// The value and its version if the slot is free now (one try: the
    /// control loop's side).
    pub fn try_read(&self) -> Option<(T, u64)> {
        if !self.take() {
            return None;
        }
        // SAFETY: `busy` is held: nobody else touches the value.
        let v = unsafe { *self.value.get() };
        let version = self.version.load(Ordering::Relaxed);
        self.give_back();
        Some((v, version))
    }

    /// Stores `value`, trying a few times (the network side); whether it
    /// was stored (only a slot held for far longer than a copy refuses).
    pub fn write(&self, value: T) -> bool {
        (0..TRIES).any(|_| {
            let ok = self.try_write(value);
            if !ok {
                std::hint::spin_loop();
            }
            ok
        })
    }

    /// The value and its version, trying a few times (the network side).
    pub fn read(&self) -> Option<(T, u64)> {
        (0..TRIES).find_map(|_| {
            let r = self.try_read();
            if r.is_none() {
                std::hint::spin_loop();
            }
            r
        })
    }

    /// The version: how many writes so far.
    pub fn version(&self) -> u64 {
        self.version.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    struct Four {
        a: f64,
        b: u64,
        c: bool,
        d: [f64; 5],
    }

    #[test]
    fn readers_never_see_a_torn_write() {
        let slot = Arc::new(Slot::new(Four {
            c: true,
            ..Four::default()
        }));
        let seen = Arc::new(AtomicU64::new(0));
        let (w, seen_by_writer) = (slot.clone(), seen.clone());
        // The writer goes on until the reader has read a thousand values
        // (on a loaded machine the reader may not run at first), at most
        // 10⁸ tries.
        let writer = std::thread::spawn(move || {
            let (mut written, mut tries) = (0u64, 0u64);
            while tries < 200_000
                || (seen_by_writer.load(Ordering::Relaxed) < 1_000 && tries < 100_000_000)
            {
                let v = tries as f64;
                if w.try_write(Four {
                    a: v,
                    b: tries,
                    c: tries % 2 == 0,
                    d: [v; 5],
                }) {
                    written += 1;
                }
                tries += 1;
            }
            (written, tries)
        });
        while !writer.is_finished() {
            if let Some((v, _)) = slot.read() {
                assert!(
                    v.d.iter().all(|&x| x == v.a) && v.b as f64 == v.a && v.c == (v.b % 2 == 0),
                    "torn: {v:?}"
                );
                seen.fetch_add(1, Ordering::Relaxed);
            }
            // A pause between reads, as a network reader has: one that
            // reads without pause can hold the flag nearly all the time
            // (a test-and-set flag is not fair), which no reader here does.
            for _ in 0..64 {
                std::hint::spin_loop();
            }
        }
        let (written, tries) = writer.join().unwrap();
        let (v, version) = slot.read().unwrap();
        assert_eq!(version, written, "one version a write");
        assert!(v.a < tries as f64);
        assert!(seen.load(Ordering::Relaxed) > 0);
        assert!(
            written > tries / 2,
            "the writer was refused often: {written} of {tries}"
        );
    }

    #[test]
    fn a_held_slot_refuses_at_once_and_then_takes_the_value() {
        let slot = Slot::new(1u32);
        assert!(slot.take());
        assert!(!slot.try_write(2));
        assert!(slot.try_read().is_none());
        slot.give_back();
        assert!(slot.write(3));
        assert_eq!(slot.read(), Some((3, 1)));
    }
}
