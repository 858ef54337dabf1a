//! Per-input message queues: what arrived, by sender and stamp, until a tick takes it.

use crate::inbox::{Payload, Stamped};
use railcosim_msgs::{Envelope, SenderId};
use std::collections::{HashMap, VecDeque};

/// Per-input message queue (per sender for commands).
#[derive(Default)]
pub(crate) struct InputQueue {
    by_sender: HashMap<SenderId, VecDeque<Stamped<Payload>>>,
    last_used: Option<Stamped<Payload>>,
}

impl InputQueue {
    pub(crate) fn push(&mut self, s: Stamped<Payload>) {
        self.by_sender.entry(s.sender).or_default().push_back(s);
    }

    /// Whether a message stamped `tick` or later from `sender` (or any sender) is queued:
    /// the realtime gather waits for nothing more once it is.
    pub(crate) fn has(&self, tick: u64, sender: Option<SenderId>) -> bool {
        self.by_sender
            .iter()
            .filter(|(id, _)| sender.is_none_or(|s| s == **id))
            .any(|(_, q)| q.iter().any(|m| m.tick >= tick))
    }

    /// Lockstep: the message stamped exactly `tick` from `sender` (or any sender), dropping
    /// older ones. The first one that arrived wins; it is looked for in the whole queue, so
    /// messages stamped ahead (a duplicate, a foreign publisher's) cannot hide it.
    pub(crate) fn take_exact(
        &mut self,
        tick: u64,
        sender: Option<SenderId>,
    ) -> Option<Stamped<Payload>> {
        let mut found = None;
        for (id, q) in self.by_sender.iter_mut() {
            while q.front().is_some_and(|m| m.tick < tick) {
                q.pop_front();
            }
            if sender.is_none_or(|s| s == *id) {
                if let Some(i) = q.iter().position(|m| m.tick == tick) {
                    found = q.remove(i);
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
            let mut last = None;
            while q.front().is_some_and(|m| m.tick <= tick) {
                last = q.pop_front();
            }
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
