//! Per-input message queues: what arrived, by sender and stamp, until a tick takes it.

use super::admit::QUEUE_MAX;
use crate::inbox::{Payload, Stamped};
use railcosim_msgs::{Envelope, SenderId};
use std::collections::{BTreeMap, HashMap};

/// Per-input message queue, per sender and ordered by stamp: a stamp is held once (the
/// first message with it), and every operation costs O(log n) whatever order a publisher
/// stamps in (the admission gate, [`super::admit`], lets a stamp through once per sender).
/// The messages are boxed: a map node then shifts pointers, not 640-byte payloads, when
/// the oldest is taken (perf put those shifts at about 2 us a tick in a plant whose track
/// runs 64 ticks ahead).
#[derive(Default)]
pub(crate) struct InputQueue {
    by_sender: HashMap<SenderId, Messages>,
    last_used: Option<Stamped<Payload>>,
}

/// One sender's messages by stamp.
type Messages = BTreeMap<u64, Box<Stamped<Payload>>>;

/// Drops the messages of `q` stamped before `tick` (or at `tick`, `inclusive`); returns
/// the newest dropped.
fn drop_older(q: &mut Messages, tick: u64, inclusive: bool) -> Option<Stamped<Payload>> {
    let mut last = None;
    while let Some(e) = q.first_entry() {
        if *e.key() > tick || (*e.key() == tick && !inclusive) {
            break;
        }
        last = Some(*e.remove());
    }
    last
}

impl InputQueue {
    /// Queues `s`; `false` when its sender already has [`QUEUE_MAX`] messages waiting.
    pub(crate) fn push(&mut self, s: Stamped<Payload>) -> bool {
        let q = self.by_sender.entry(s.sender).or_default();
        if q.len() >= QUEUE_MAX {
            return false;
        }
        q.entry(s.tick).or_insert_with(|| Box::new(s));
        true
    }

    /// Whether a message stamped `tick` or later from `sender` (or any sender) is queued:
    /// the realtime gather waits for nothing more once it is.
    pub(crate) fn has(&self, tick: u64, sender: Option<SenderId>) -> bool {
        self.by_sender
            .iter()
            .filter(|(id, _)| sender.is_none_or(|s| s == **id))
            .any(|(_, q)| q.last_key_value().is_some_and(|(t, _)| *t >= tick))
    }

    /// Lockstep: the message stamped exactly `tick` from `sender` (or any sender), dropping
    /// older ones. Messages stamped ahead (a foreign publisher's) cannot hide it.
    pub(crate) fn take_exact(
        &mut self,
        tick: u64,
        sender: Option<SenderId>,
    ) -> Option<Stamped<Payload>> {
        let mut found = None;
        for (id, q) in self.by_sender.iter_mut() {
            drop_older(q, tick, false);
            if sender.is_none_or(|s| s == *id) {
                if let Some(m) = q.remove(&tick) {
                    found = Some(*m);
                }
            }
        }
        if found.is_some() {
            self.last_used = found;
        }
        found
    }

    /// Realtime: the newest message stamped <= `tick`, else the held one marked stale.
    pub(crate) fn take_latest(
        &mut self,
        tick: u64,
        sender: Option<SenderId>,
    ) -> Option<Stamped<Payload>> {
        let mut newest: Option<Stamped<Payload>> = None;
        for (id, q) in self.by_sender.iter_mut() {
            let last = drop_older(q, tick, true);
            if sender.is_none_or(|s| s == *id) {
                if let Some(m) = last {
                    newest = Some(m);
                }
            }
        }
        match newest {
            Some(m) => {
                self.last_used = Some(m);
                Some(m)
            }
            None => self
                .last_used
                .filter(|m| sender.is_none_or(|s| s == m.sender))
                .map(|mut m| {
                    m.stale = true;
                    m
                }),
        }
    }
}

/// A received envelope as a queued message.
pub(crate) fn stamped(env: Envelope<Payload>) -> Stamped<Payload> {
    Stamped {
        tick: env.header.tick,
        sender: env.header.sender,
        stale: false,
        body: env.body,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use railcosim_msgs::PlantState;

    fn msg(tick: u64, sender: &str, x: f64) -> Stamped<Payload> {
        let s = PlantState {
            t: x,
            ..Default::default()
        };
        let id = SenderId::new(sender).unwrap_or_else(|e| panic!("{e}"));
        Stamped::fresh(tick, id, Payload::from(s))
    }

    fn t_of(m: Option<Stamped<Payload>>) -> Option<(u64, f64)> {
        m.map(|m| match m.body {
            Payload::State(s) => (m.tick, s.t),
            _ => panic!("not a state"),
        })
    }

    #[test]
    fn stamps_are_taken_in_order_whatever_order_they_came_in() {
        let mut q = InputQueue::default();
        for t in [5, 3, 4, 7] {
            assert!(q.push(msg(t, "plant", t as f64)));
        }
        // A second message with a taken stamp does not replace the first.
        assert!(q.push(msg(4, "plant", -1.0)));
        assert!(q.has(7, None) && !q.has(8, None));
        assert_eq!(t_of(q.take_exact(3, None)), Some((3, 3.0)));
        assert_eq!(t_of(q.take_exact(4, None)), Some((4, 4.0)));
        assert_eq!(
            t_of(q.take_exact(6, None)),
            None,
            "5 is dropped, 6 never came"
        );
        assert_eq!(t_of(q.take_latest(9, None)), Some((7, 7.0)));
        // Nothing newer: the held value, marked stale.
        let held = q.take_latest(10, None);
        assert!(held.is_some_and(|m| m.stale && m.tick == 7));
    }

    #[test]
    fn a_sender_is_taken_from_only_when_asked_for() {
        let mut q = InputQueue::default();
        assert!(q.push(msg(2, "rogue", 9.0)));
        assert!(q.push(msg(2, "plant", 2.0)));
        let plant = SenderId::new("plant").ok();
        assert_eq!(t_of(q.take_exact(2, plant)), Some((2, 2.0)));
        assert!(
            !q.has(2, plant),
            "the rogue's message counted as the plant's"
        );
    }

    #[test]
    fn a_full_queue_refuses_more_of_that_sender() {
        let mut q = InputQueue::default();
        for t in 0..QUEUE_MAX as u64 {
            assert!(q.push(msg(t, "plant", 0.0)));
        }
        assert!(!q.push(msg(QUEUE_MAX as u64, "plant", 0.0)));
        assert!(
            q.push(msg(0, "other", 0.0)),
            "another sender's queue is its own"
        );
        assert!(q.take_exact(10, None).is_some());
        assert!(
            q.push(msg(QUEUE_MAX as u64, "plant", 0.0)),
            "taking freed no place"
        );
    }
}
