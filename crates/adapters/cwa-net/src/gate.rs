//! Admission: at most `max` welcomed clients of a server at a time, and at
//! most `pending_max` connections that have not yet shown the token.
//!
//! A connection is let in as *pending* and becomes *welcomed* once it has
//! shown the token. Welcomed clients are never pushed out. When the
//! pending places are full and a new connection comes, the oldest pending
//! one is evicted to make room: strangers who connect and say nothing only
//! push each other out, and a client that shows its token within the time
//! the flood takes to fill the pending places gets in. When every welcomed
//! place is held, the newcomer is refused at once.

use std::collections::{HashSet, VecDeque};
use std::sync::{Arc, Mutex};
use tokio::sync::Notify;

/// A server's places.
#[derive(Debug)]
pub struct Gate {
    max: usize,
    pending_max: usize,
    inner: Mutex<Inner>,
}

#[derive(Debug, Default)]
struct Inner {
    next_id: u64,
    pending: VecDeque<(u64, Arc<Notify>)>,
    welcomed: HashSet<u64>,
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
    evicted: Arc<Notify>,
}

/// A handle on a [`Pass`] that can welcome it from elsewhere (the HTTP
/// guard, when a request on the connection shows the token).
#[derive(Debug, Clone)]
pub struct Ticket {
    gate: Arc<Gate>,
    id: u64,
}

impl Ticket {
    /// Welcomes the pass (see [`Pass::welcome`]).
    pub fn welcome(&self) -> bool {
        self.gate.welcome_id(self.id)
    }
}

impl Gate {
    /// A gate of `max` welcomed places and `pending_max` pending ones
    /// (each at least 1).
    pub fn new(max: usize, pending_max: usize) -> Arc<Self> {
        Arc::new(Self {
            max: max.max(1),
            pending_max: pending_max.max(1),
            inner: Mutex::new(Inner::default()),
        })
    }

    /// The places.
    pub fn max(&self) -> usize {
        self.max
    }

    /// Whether every welcomed place is held (a newcomer would be
    /// refused).
    pub fn is_full(&self) -> bool {
        self.held().1 >= self.max
    }

    /// Clients held now: (pending, welcomed).
    pub fn held(&self) -> (usize, usize) {
        self.inner
            .lock()
            .map(|g| (g.pending.len(), g.welcomed.len()))
            .unwrap_or((0, 0))
    }

    fn welcome_id(&self, id: u64) -> bool {
        let Ok(mut g) = self.inner.lock() else {
            return false;
        };
        if g.welcomed.contains(&id) {
            return true;
        }
        if g.welcomed.len() >= self.max {
            return false;
        }
        let Some(i) = g.pending.iter().position(|(p, _)| *p == id) else {
            return false;
        };
        g.pending.remove(i);
        g.welcomed.insert(id);
        true
    }

    /// Lets a new connection in as pending, evicting the oldest pending
    /// one if the pending places are full; refused when every welcomed
    /// place is held.
    pub fn admit(self: &Arc<Self>) -> Result<Pass, Full> {
        let Ok(mut g) = self.inner.lock() else {
            return Err(Full { max: self.max });
        };
        if g.welcomed.len() >= self.max {
            return Err(Full { max: self.max });
        }
        if g.pending.len() >= self.pending_max {
            if let Some((_, oldest)) = g.pending.pop_front() {
                oldest.notify_one();
            }
        }
        g.next_id += 1;
        let id = g.next_id;
        let evicted = Arc::new(Notify::new());
        g.pending.push_back((id, evicted.clone()));
        Ok(Pass {
            gate: self.clone(),
            id,
            evicted,
        })
    }
}

impl Pass {
    /// The connection showed its token: it keeps its place until it
    /// ends. Returns false if it had been evicted meanwhile, or if every
    /// welcomed place was taken in the meantime.
    pub fn welcome(&mut self) -> bool {
        self.gate.welcome_id(self.id)
    }

    /// A handle that can welcome this pass from elsewhere.
    pub fn ticket(&self) -> Ticket {
        Ticket {
            gate: self.gate.clone(),
            id: self.id,
        }
    }

    /// Completes when this pending connection has been evicted (never,
    /// once welcomed: a welcomed pass is never evicted).
    pub async fn evicted(&self) {
        self.evicted.notified().await;
    }
}

impl Drop for Pass {
    fn drop(&mut self) {
        if let Ok(mut g) = self.gate.inner.lock() {
            if !g.welcomed.remove(&self.id) {
                if let Some(i) = g.pending.iter().position(|(id, _)| *id == self.id) {
                    g.pending.remove(i);
                }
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
        let gate = Gate::new(2, 1);
        let mut a = gate.admit().unwrap();
        assert!(a.welcome());
        let b = gate.admit().unwrap();
        // The one pending place is full: the oldest pending (b) is
        // evicted for c.
        let c = gate.admit().unwrap();
        tokio::time::timeout(std::time::Duration::from_millis(100), b.evicted())
            .await
            .expect("b was evicted");
        let mut b = b;
        assert!(!b.welcome(), "an evicted connection is not welcomed");
        // A ticket welcomes from elsewhere.
        let t = c.ticket();
        assert_eq!(gate.held(), (1, 1));
        assert!(t.welcome());
        assert!(t.welcome(), "welcoming twice is welcoming once");
        // Every welcomed place held: refused at once.
        assert_eq!(gate.admit().unwrap_err(), Full { max: 2 });
        drop(a);
        assert_eq!(gate.held(), (0, 1));
        let _d = gate.admit().unwrap();
        drop(b);
        assert_eq!(gate.held(), (1, 1), "the evicted pass gives back nothing");
        // Welcomed places are counted at the welcome too.
        let one = Gate::new(1, 2);
        let (mut p, mut q) = (one.admit().unwrap(), one.admit().unwrap());
        assert!(p.welcome());
        assert!(!q.welcome(), "the one welcomed place was taken meanwhile");
    }
}
