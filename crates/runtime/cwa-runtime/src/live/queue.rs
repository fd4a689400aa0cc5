//! The queue from the control loop to its recorder (and to anything else
//! that takes a stream of values from it): one producer, one consumer,
//! wait-free on the loop's side and never waking anyone.
//!
//! A `std::sync::mpsc` channel wakes a waiting receiver from inside
//! `try_send` (a futex system call, and often an inter-processor
//! interrupt, each cycle). Here the loop only stores the record into a
//! ring of fixed size ([`rtrb`]: two atomic indices, no lock, no system
//! call, no allocation) and the recorder looks for records every
//! [`RECORDER_POLL`], sleeping on its own clock in between. A record the
//! ring has no room for is refused at once and counted by the loop as
//! dropped; it never waits.

use super::record::Record;
use std::time::Duration;

/// How often the recorder looks for records when the ring is empty. At
/// 1 kHz the ring then holds about 5 records at a time; its capacity is
/// the caller's (seconds of records, so that a slow disk is absorbed).
pub const RECORDER_POLL: Duration = Duration::from_millis(5);

/// The loop's end of a queue.
#[derive(Debug)]
pub struct QueueSender<T> {
    ring: rtrb::Producer<T>,
}

/// The taker's end of a queue: an iterator that ends when the loop has
/// dropped its sender and every value has been taken.
#[derive(Debug)]
pub struct QueueReceiver<T> {
    ring: rtrb::Consumer<T>,
}

/// The loop's end of its record queue.
pub type RecordSender = QueueSender<Record>;
/// The recorder's end of the record queue.
pub type RecordReceiver = QueueReceiver<Record>;

/// A queue holding up to `capacity` values (at least 1), allocated here
/// once.
pub fn queue<T>(capacity: usize) -> (QueueSender<T>, QueueReceiver<T>) {
    let (ring, rx) = rtrb::RingBuffer::new(capacity.max(1));
    (QueueSender { ring }, QueueReceiver { ring: rx })
}

impl<T> QueueSender<T> {
    /// Stores `record` if the ring has room (never waits, never wakes a
    /// thread); whether it was stored.
    pub fn try_send(&mut self, value: T) -> bool {
        self.ring.push(value).is_ok()
    }

    /// Whether the recorder has gone (its receiver dropped).
    pub fn is_abandoned(&self) -> bool {
        self.ring.is_abandoned()
    }
}

impl<T> QueueReceiver<T> {
    /// The values waiting now, without waiting for more.
    pub fn try_iter(&mut self) -> impl Iterator<Item = T> + '_ {
        std::iter::from_fn(move || self.ring.pop().ok())
    }

    /// The next value, waiting for it in steps of [`RECORDER_POLL`];
    /// `None` once the sender is dropped and the ring is empty.
    pub fn recv(&mut self) -> Option<T> {
        loop {
            if let Ok(r) = self.ring.pop() {
                return Some(r);
            }
            if self.ring.is_abandoned() {
                // The sender's last pushes happened before it was
                // dropped: one more look takes them.
                return self.ring.pop().ok();
            }
            std::thread::sleep(RECORDER_POLL);
        }
    }
}

impl<T> Iterator for QueueReceiver<T> {
    type Item = T;

    fn next(&mut self) -> Option<T> {
        self.recv()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_arrives_in_order_across_threads_and_the_receiver_ends() {
        let (mut tx, rx) = queue::<u64>(8);
        let producer = std::thread::spawn(move || {
            for k in 0..2_000u64 {
                // The loop's way is one try, then on to the next cycle; a
                // test retries so that every value is sent.
                while !tx.try_send(k) {
                    std::thread::yield_now();
                }
            }
        });
        let got: Vec<u64> = rx.collect();
        let _ = producer.join();
        assert_eq!(got, (0..2_000).collect::<Vec<_>>());
    }

    #[test]
    fn a_full_ring_refuses_at_once_and_keeps_what_it_holds() {
        let (mut tx, mut rx) = queue::<u64>(2);
        assert!(tx.try_send(0));
        assert!(tx.try_send(1));
        assert!(!tx.try_send(2), "a third value has no room");
        let got: Vec<u64> = rx.try_iter().collect();
        assert_eq!(got, vec![0, 1]);
        assert!(tx.try_send(3), "room again once taken");
    }

    #[test]
    fn the_sender_sees_the_taker_gone() {
        let (tx, rx) = queue::<u64>(2);
        assert!(!tx.is_abandoned());
        drop(rx);
        assert!(tx.is_abandoned());
    }
}
