//! Gathering the inputs of tick k (those stamped k-1).
//!
//! - Lockstep blocks until every awaited input stamped k-1 is there (the watchdog ends
//!   the run when one never comes).
//! - Realtime waits on message arrival (not sleep-then-poll: on the shared-memory plane
//!   the node's doorbell, else its Zenoh channel) for every awaited input
//!   stamped k-1 until a budget inside the tick (`until`: the next release minus the
//!   node's step-cost margin, [`super::pace::StepCost`]), and only then takes the newest
//!   input stamped <= k-1 of each kind; an input older than k-1 is held (zero-order hold)
//!   and counted stale.

use super::declare::Incoming;
use super::state::{sender_in, LoopState};
use super::{ShellError, LOST_GRACE};
use crate::inbox::Inbox;
use crate::node::Node;
use railcosim_msgs::events::EventKind;
use railcosim_msgs::MsgKind;
use std::time::{Duration, Instant};

/// What a lockstep tick still waits for.
#[derive(Debug, Clone, Copy)]
struct Missing {
    /// A kind still missing, or the pacing source's when this node is too far ahead of it.
    kind: MsgKind,
    /// Messages that must come before the tick can go on: one per missing kind, or half
    /// the pacing window when paced (the node then runs on for that many ticks at once).
    rings: u32,
    /// Waiting for a pacing window, not for inputs.
    paced: bool,
}

impl LoopState<'_> {
    /// Lockstep: blocks until every waited-for input stamped `k-1` is there.
    pub fn gather_lockstep(
        &mut self,
        rx: &flume::Receiver<Incoming>,
        node: &mut dyn Node,
        k: u64,
    ) -> Result<Inbox, ShellError> {
        let want = k - 1;
        let mut inbox = Inbox::default();
        let waiting_since = Instant::now();
        loop {
            // Read before looking, so that a ring in between ends the wait at once.
            let seen = self.plane.as_ref().map(|p| p.bell.seen());
            self.drain(rx, node);
            if self.stopped {
                return Ok(inbox);
            }
            let Some(Missing { kind, rings, paced }) = self.take_lockstep(node, want, &mut inbox)
            else {
                return Ok(inbox);
            };
            match (&self.plane, seen) {
                // On the plane every arrival, Zenoh's too, rings the doorbell; the node
                // yields, then sleeps until all it misses can be there (a sink, which
                // waits for a batch of it, sleeps at once, as does a paced node).
                (Some(p), Some(seen)) => {
                    // Yields only while inputs are missing, not for a pacing window (32
                    // ticks of the consumer's, far longer than the yield).
                    let spin = if paced { Duration::ZERO } else { p.spin };
                    let rings = rings.max(p.batch);
                    p.bell
                        .wait_yielding(seen, rings, spin, Duration::from_millis(50))
                }
                _ => match rx.recv_timeout(Duration::from_millis(50)) {
                    Ok(m) => self.handle(m, node),
                    Err(flume::RecvTimeoutError::Timeout) => {}
                    Err(flume::RecvTimeoutError::Disconnected) => {
                        return Err(ShellError::Zenoh("input channel closed".into()))
                    }
                },
            }
            let waited = waiting_since.elapsed();
            if waited >= self.cfg.watchdog {
                return Err(self.watchdog(node, kind, k, waited));
            }
        }
    }

    /// Moves the inputs stamped `want` into `inbox`; returns what this tick still waits
    /// for, if anything.
    fn take_lockstep(&mut self, node: &dyn Node, want: u64, inbox: &mut Inbox) -> Option<Missing> {
        let mut missing: Option<Missing> = None;
        // Called on every arrival while the loop waits: the queues are walked in place,
        // with no allocation per call.
        for (&kind, q) in self.queues.iter_mut() {
            if inbox.tick_of(kind) == Some(want) {
                continue;
            }
            let from = sender_in(&self.wired, node, kind);
            let lost =
                from.is_some_and(|f| self.lost.get(&f).is_some_and(|t| t.elapsed() >= LOST_GRACE));
            if let Some(m) = q.take_exact(want, from) {
                inbox.put(m);
            } else if node.must_wait_for(kind) && !lost {
                // A source whose liveliness token is gone is not waited for: its loss is the
                // launcher's (or the damper's fail-safe's) business. Not at once: the
                // token's undeclaration travels at control priority and can overtake the
                // source's last messages (a node that just finished its run).
                let rings = missing.map_or(1, |m| m.rings + 1);
                missing = Some(Missing {
                    kind,
                    rings,
                    paced: false,
                });
            }
        }
        if let Some((_, _, window)) = self.cfg.pace {
            if want + 1 > self.paced_to + window && missing.is_none() {
                let slack = u32::try_from(window / 2).unwrap_or(u32::MAX);
                missing = Some(Missing {
                    kind: MsgKind::State,
                    rings: slack.max(1),
                    paced: true,
                });
            }
        }
        missing
    }

    fn watchdog(&self, node: &dyn Node, kind: MsgKind, k: u64, waited: Duration) -> ShellError {
        let source = match &self.cfg.pace {
            Some((src, _, _)) if self.cfg.inputs.is_empty() => src.clone(),
            _ => self.sources.get(&kind).cloned().unwrap_or_default(),
        };
        let source = match (kind, node.expected_sender(kind)) {
            (MsgKind::Command, Some(id)) => id.as_string(),
            _ => source,
        };
        ShellError::Watchdog {
            node: self.cfg.node_name.clone(),
            tick: k,
            port: kind.port(),
            source_node: source,
            waited,
        }
    }

    /// Realtime: waits until `until` at the latest for every awaited input stamped `k-1`
    /// (waking on each arrival), then takes the newest input stamped <= k-1 of each kind;
    /// older ones are held and counted stale.
    pub fn gather_realtime(
        &mut self,
        rx: &flume::Receiver<Incoming>,
        node: &mut dyn Node,
        k: u64,
        until: Instant,
    ) -> Result<Inbox, ShellError> {
        loop {
            // Read before looking, so that a ring in between ends the wait at once.
            let seen = self.plane.as_ref().map(|p| p.bell.seen());
            self.drain(rx, node);
            let missing = self.awaited_kinds(node, k - 1).count();
            if self.stopped || missing == 0 {
                break;
            }
            match (&self.plane, seen) {
                // On the plane every arrival rings the doorbell: sleep until all that is
                // missing can be there, or the budget is spent.
                (Some(p), Some(seen)) => {
                    let Some(left) = until.checked_duration_since(Instant::now()) else {
                        break;
                    };
                    let rings = u32::try_from(missing).unwrap_or(u32::MAX);
                    p.bell.wait(seen, rings, left);
                }
                _ => match rx.recv_deadline(until) {
                    Ok(m) => self.handle(m, node),
                    Err(flume::RecvTimeoutError::Timeout) => break,
                    Err(flume::RecvTimeoutError::Disconnected) => {
                        return Err(ShellError::Zenoh("input channel closed".into()))
                    }
                },
            }
        }
        Ok(self.take_realtime(node, k))
    }

    /// Realtime: an input stamped `want` that is awaited and not there yet.
    pub(crate) fn awaited_realtime(&self, node: &dyn Node, want: u64) -> Option<MsgKind> {
        self.awaited_kinds(node, want).next()
    }

    /// Realtime: the kinds of the inputs stamped `want` that are awaited and not there
    /// yet. A source whose liveliness token is gone is not waited for (its loss is the
    /// fail-safe's business).
    fn awaited_kinds<'s>(
        &'s self,
        node: &'s dyn Node,
        want: u64,
    ) -> impl Iterator<Item = MsgKind> + 's {
        self.queues.iter().filter_map(move |(kind, q)| {
            let from = self.sender_of(node, *kind);
            let lost = from.is_some_and(|f| self.lost.contains_key(&f));
            (node.must_wait_for(*kind) && !lost && !q.has(want, from)).then_some(*kind)
        })
    }

    /// Realtime: the newest input stamped <= k-1 of each kind, counting the held ones.
    fn take_realtime(&mut self, node: &dyn Node, k: u64) -> Inbox {
        let mut inbox = Inbox::default();
        let kinds: Vec<MsgKind> = self.queues.keys().copied().collect();
        for kind in kinds {
            let from = self.sender_of(node, kind);
            let taken = self
                .queues
                .get_mut(&kind)
                .and_then(|q| q.take_latest(k - 1, from));
            let stale = match taken {
                Some(m) => {
                    inbox.put(m);
                    m.tick + 1 < k
                }
                None => k > 1,
            };
            if stale {
                self.count_stale(kind, taken.is_some());
            }
        }
        inbox
    }

    /// Counts a stale input on `kind`'s port; an event at powers of two when a held value
    /// was used.
    fn count_stale(&mut self, kind: MsgKind, held: bool) {
        let c = self.report.stale.entry(kind.port().to_owned()).or_insert(0);
        *c += 1;
        if held && c.is_power_of_two() {
            let count = *c;
            self.pending_events.push(EventKind::StaleInput {
                port: kind.port().into(),
                count,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{DoneReport, ShellConfig};
    use super::*;
    use crate::inbox::{Outbox, Payload};
    use crate::node::{NodeError, TickCtx};
    use crate::schedule::{ClockMode, RunClock};
    use railcosim_msgs::{Envelope, PlantState, SenderId};

    /// A node with one input, the plant's state.
    struct Sink;
    impl Node for Sink {
        fn kind(&self) -> &'static str {
            "sink"
        }
        fn inputs(&self) -> &'static [MsgKind] {
            &[MsgKind::State]
        }
        fn outputs(&self) -> &'static [MsgKind] {
            &[]
        }
        fn init(&mut self, _: &TickCtx, _: &mut Outbox) -> Result<(), NodeError> {
            Ok(())
        }
        fn step(&mut self, _: &TickCtx, _: &Inbox, _: &mut Outbox) -> Result<(), NodeError> {
            Ok(())
        }
    }

    fn cfg() -> ShellConfig {
        ShellConfig {
            run_id: "r".into(),
            node_name: "sink".into(),
            sender: SenderId::new("sink").unwrap_or_else(|_| panic!("sender id")),
            mode: ClockMode::Realtime,
            clock: RunClock {
                dt: 1e-3,
                end_tick: 100,
            },
            inputs: vec![(MsgKind::State, "plant".into())],
            watchdog: Duration::from_secs(5),
            start_timeout: Duration::from_secs(5),
            pace: None,
            subscribe_events: false,
            serves_summary: false,
            rt_priority: None,
            linger: Duration::ZERO,
            catch_up: 0,
            plane: None,
        }
    }

    fn state(tick: u64) -> Incoming {
        let plant = SenderId::new("plant").unwrap_or_else(|_| panic!("sender id"));
        Incoming::Msg(Envelope::new(tick, plant, PlantState::default()).map(Payload::from))
    }

    fn tick_of(inbox: &Inbox) -> Option<(u64, bool)> {
        inbox.state.map(|s| (s.tick, s.stale))
    }

    #[test]
    fn an_input_stamped_k_minus_1_is_taken_fresh() {
        let (cfg, mut report) = (cfg(), DoneReport::default());
        let mut st = LoopState::new(&cfg, &mut report);
        let (tx, rx) = flume::unbounded();
        for t in [3, 4] {
            let _ = tx.send(state(t));
        }
        let inbox = st.gather_realtime(&rx, &mut Sink, 5, Instant::now());
        let inbox = inbox.unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(tick_of(&inbox), Some((4, false)));
        assert!(report.stale.is_empty());
    }

    #[test]
    fn a_late_input_is_held_and_counted_once_the_budget_is_spent() {
        let (cfg, mut report) = (cfg(), DoneReport::default());
        let mut st = LoopState::new(&cfg, &mut report);
        let (tx, rx) = flume::unbounded();
        let _ = tx.send(state(3));
        // Budget already spent: tick 5 takes the newest it has, stamped 3 (counted stale).
        let inbox = st.gather_realtime(&rx, &mut Sink, 5, Instant::now());
        let inbox = inbox.unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(tick_of(&inbox), Some((3, false)));
        assert_eq!(st.report.stale.get("state"), Some(&1));
        // Tick 6: nothing new, the held value again, marked as held.
        let inbox = st.gather_realtime(&rx, &mut Sink, 6, Instant::now());
        let inbox = inbox.unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(tick_of(&inbox), Some((3, true)));
        assert_eq!(report.stale.get("state"), Some(&2));
    }

    #[test]
    fn the_gather_waits_for_an_input_that_arrives_within_the_budget() {
        let (cfg, mut report) = (cfg(), DoneReport::default());
        let mut st = LoopState::new(&cfg, &mut report);
        let (tx, rx) = flume::unbounded();
        let _ = tx.send(state(3));
        let sender = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(20));
            let _ = tx.send(state(4));
        });
        // A budget far beyond the sender's delay: the value stamped 4 is waited for.
        let until = Instant::now() + Duration::from_secs(60);
        let inbox = st.gather_realtime(&rx, &mut Sink, 5, until);
        let inbox = inbox.unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(tick_of(&inbox), Some((4, false)));
        assert!(report.stale.is_empty());
        let _ = sender.join();
    }

    #[test]
    fn a_lost_source_is_not_waited_for() {
        let (cfg, mut report) = (cfg(), DoneReport::default());
        let mut st = LoopState::new(&cfg, &mut report);
        let (tx, rx) = flume::unbounded();
        let _ = tx.send(state(3));
        let _ = tx.send(Incoming::Live("plant".into(), false));
        // Were it waited for, this would block for an hour (the test would time out).
        let until = Instant::now() + Duration::from_secs(3600);
        let inbox = st.gather_realtime(&rx, &mut Sink, 5, until);
        let inbox = inbox.unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(tick_of(&inbox), Some((3, false)));
        assert_eq!(report.stale.get("state"), Some(&1));
        drop(tx);
    }
}
