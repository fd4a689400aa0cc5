//! Admission: at most `max` clients of a server at a time.
//!
//! A connection is let in as *pending* (it has not yet shown the token)
//! and becomes *welcomed* once it has. Welcomed clients are never pushed
//! out. When the server is full and a new connection comes, the oldest
//! pending one is evicted to make room: strangers who connect and say
//! nothing only push each other out, and a client that shows its token
//! at once (within a round trip) gets in. When every place is held by a
//! welcomed client, the newcomer is refused at once.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use tokio::sync::Notify;

/// A server's places.
#[derive(Debug)]
pub struct Gate {
    max: usize,
    inner: Mutex<Inner>,
}

#[derive(Debug, Default)]
struct Inner {
    next_id: u64,
    pending: VecDeque<(u64, Arc<Notify>)>,
    welcomed: usize,
}

/// The gate is full of welcomed clients.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Full {
    /// The places.
    pub max: usize,
}

/// One admitted connection's place; given back when dropped.
#[derive(Debug)]
pub struct Pass {
    gate: Arc<Gate>,
    id: u64,
    welcomed: bool,
    evicted: Arc<Notify>,
}

impl Gate {
    /// A gate of `max` places (at least 1).
    pub fn new(max: usize) -> Arc<Self> {
        Arc::new(Self {
            max: max.max(1),
            inner: Mutex::new(Inner::default()),
        })
    }

    /// The places.
    pub fn max(&self) -> usize {
        self.max
    }

    /// Clients held now: (pending, welcomed).
    pub fn held(&self) -> (usize, usize) {
        self.inner
            .lock()
            .map(|g| (g.pending.len(), g.welcomed))
            .unwrap_or((0, 0))
    }

    /// Lets a new connection in as pending, evicting the oldest pending
    /// one if the gate is full; refused when every place is welcomed.
    pub fn admit(self: &Arc<Self>) -> Result<Pass, Full> {
        let Ok(mut g) = self.inner.lock() else {
            return Err(Full { max: self.max });
        };
        if g.pending.len() + g.welcomed >= self.max {
            match g.pending.pop_front() {
                Some((_, oldest)) => oldest.notify_one(),
                None => return Err(Full { max: self.max }),
            }
        }
        g.next_id += 1;
        let id = g.next_id;
        let evicted = Arc::new(Notify::new());
        g.pending.push_back((id, evicted.clone()));
        Ok(Pass {
            gate: self.clone(),
            id,
            welcomed: false,
            evicted,
        })
    }
}

impl Pass {
    /// The connection showed its token: it keeps its place until it
    /// ends. Returns false if it had been evicted meanwhile.
    pub fn welcome(&mut self) -> bool {
        if self.welcomed {
            return true;
        }
        let Ok(mut g) = self.gate.inner.lock() else {
            return false;
        };
        let Some(i) = g.pending.iter().position(|(id, _)| *id == self.id) else {
            return false;
        };
        g.pending.remove(i);
        g.welcomed += 1;
        self.welcomed = true;
        true
    }

    /// Completes when this pending connection has been evicted (never,
    /// once welcomed).
    pub async fn evicted(&self) {
        if self.welcomed {
            std::future::pending::<()>().await;
        }
        self.evicted.notified().await;
    }
}

impl Drop for Pass {
    fn drop(&mut self) {
        if let Ok(mut g) = self.gate.inner.lock() {
            if self.welcomed {
                g.welcomed = g.welcomed.saturating_sub(1);
            } else if let Some(i) = g.pending.iter().position(|(id, _)| *id == self.id) {
                g.pending.remove(i);
            }
        }
    }
}

/// A plain cap: at most `max` holders, no eviction (for clients that have
/// shown the token already, such as the web side's watchers).
#[derive(Debug)]
pub struct Cap {
    max: usize,
    held: std::sync::atomic::AtomicUsize,
}

/// A place taken from a [`Cap`]; given back when dropped.
#[derive(Debug)]
pub struct CapGuard(Arc<Cap>);

impl Cap {
    /// A cap of `max` places.
    pub fn new(max: usize) -> Arc<Self> {
        Arc::new(Self {
            max,
            held: std::sync::atomic::AtomicUsize::new(0),
        })
    }

    /// The places.
    pub fn max(&self) -> usize {
        self.max
    }

    /// Places held now.
    pub fn held(&self) -> usize {
        self.held.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// A place, or `None` when all are held.
    pub fn try_take(self: &Arc<Self>) -> Option<CapGuard> {
        use std::sync::atomic::Ordering;
        self.held
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, |n| {
                (n < self.max).then_some(n + 1)
            })
            .ok()
            .map(|_| CapGuard(self.clone()))
    }
}

impl Drop for CapGuard {
    fn drop(&mut self) {
        self.0
            .held
            .fetch_sub(1, std::sync::atomic::Ordering::AcqRel);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cap_holds_at_most_its_places() {
        let cap = Cap::new(2);
        let a = cap.try_take().unwrap();
        let _b = cap.try_take().unwrap();
        assert!(cap.try_take().is_none());
        drop(a);
        assert_eq!(cap.held(), 1);
        assert!(cap.try_take().is_some());
        assert!(Cap::new(0).try_take().is_none());
    }

    #[tokio::test(flavor = "current_thread")]
    async fn strangers_push_each_other_out_and_welcomed_clients_stay() {
        let gate = Gate::new(2);
        let mut a = gate.admit().unwrap();
        assert!(a.welcome());
        let b = gate.admit().unwrap();
        // Full: the oldest pending (b) is evicted for c.
        let c = gate.admit().unwrap();
        tokio::time::timeout(std::time::Duration::from_millis(100), b.evicted())
            .await
            .expect("b was evicted");
        let mut b = b;
        assert!(!b.welcome(), "an evicted connection is not welcomed");
        assert_eq!(gate.held(), (1, 1));
        let mut c = c;
        assert!(c.welcome());
        // Every place welcomed: refused.
        assert_eq!(gate.admit().unwrap_err(), Full { max: 2 });
        drop(a);
        assert_eq!(gate.held(), (0, 1));
        assert!(gate.admit().is_ok());
        drop(b);
        assert_eq!(gate.held(), (0, 1), "the evicted pass gives back nothing");
    }
}
