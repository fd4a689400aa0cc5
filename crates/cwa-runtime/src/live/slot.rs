//! A slot of `N` numbers shared between one writer and any readers without
//! a lock: a sequence lock on atomics. The writer never waits; a reader
//! that meets a write in progress gets `None` (and keeps what it had), so
//! the control loop never waits on the network, nor the network on it.

use std::sync::atomic::{fence, AtomicU64, Ordering};

/// `N` `f64` values behind a sequence counter.
#[derive(Debug)]
pub struct Slot<const N: usize> {
    seq: AtomicU64,
    values: [AtomicU64; N],
}

impl<const N: usize> Default for Slot<N> {
    fn default() -> Self {
        Self {
            seq: AtomicU64::new(0),
            values: std::array::from_fn(|_| AtomicU64::new(0)),
        }
    }
}

impl<const N: usize> Slot<N> {
    /// Stores `values` (one writer at a time; the caller keeps it so).
    pub fn write(&self, values: &[f64; N]) {
        let s = self.seq.load(Ordering::Relaxed);
        self.seq.store(s.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        for (a, v) in self.values.iter().zip(values) {
            a.store(v.to_bits(), Ordering::Relaxed);
        }
        self.seq.store(s.wrapping_add(2), Ordering::Release);
    }

    /// The values and their version (even, growing by 2 a write), or `None`
    /// if a write was in progress. Never waits.
    pub fn read(&self) -> Option<([f64; N], u64)> {
        let s1 = self.seq.load(Ordering::Acquire);
        if s1 % 2 == 1 {
            return None;
        }
        let mut out = [0.0; N];
        for (o, a) in out.iter_mut().zip(&self.values) {
            *o = f64::from_bits(a.load(Ordering::Relaxed));
        }
        fence(Ordering::Acquire);
        let s2 = self.seq.load(Ordering::Relaxed);
        (s1 == s2).then_some((out, s1))
    }

    /// Like [`Self::read`], trying a few times before giving up (for the
    /// network side, which may wait a little).
    pub fn read_retry(&self) -> Option<([f64; N], u64)> {
        (0..64).find_map(|_| {
            let r = self.read();
            if r.is_none() {
                std::hint::spin_loop();
            }
            r
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn readers_never_see_a_torn_write() {
        let slot = Arc::new(Slot::<4>::default());
        let w = slot.clone();
        let writer = std::thread::spawn(move || {
            for i in 0..200_000u64 {
                let v = i as f64;
                w.write(&[v, v, v, v]);
            }
        });
        let mut seen = 0;
        while !writer.is_finished() {
            if let Some((v, _)) = slot.read() {
                assert!(v.iter().all(|&x| x == v[0]), "torn: {v:?}");
                seen += 1;
            }
        }
        writer.join().unwrap();
        let (v, ver) = slot.read().unwrap();
        assert_eq!(v, [199_999.0; 4]);
        assert_eq!(ver, 400_000);
        assert!(seen > 0);
    }
}
