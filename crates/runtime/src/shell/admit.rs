//! The admission gate: what a Zenoh callback lets through to the tick loop, so that a
//! session flooding a node's input keys or its queryables costs the tick thread a bounded
//! amount of work (docs/cosim-protocol.md §10).
//!
//! Each input message is checked in the callback, on Zenoh's receive thread, before it is
//! handed to the loop:
//! - it decodes, and its header names the node of its key as sender (every kind: the key is
//!   what the router's access control vouches for, [`crate::key_identity`]);
//! - its stamp is not past the run's last tick;
//! - at most [`SENDERS_PER_PORT_MAX`] senders publish on one input (a command port hears
//!   every controller; more are refused);
//! - its stamp was not taken before from that sender, and is at most [`REPLAY_WINDOW`]
//!   ticks older than the newest one taken from it (an anti-replay window, RFC 4303
//!   §3.4.3). A genuine publisher stamps every tick once, in order, so this refuses exactly
//!   the repeats: a sender publishing 100 times per tick gets one message per tick through.
//!
//! A refusal is counted per `port:reason` here; the loop hears of it at the 1st, 2nd, 4th
//! ... one (it logs the first and publishes an event each time), and the totals go into the
//! node's report at the end, so a flood of refusals does not flood the loop's channel.
//!
//! Queries (admin requests and summary queries) are answered by the loop at tick
//! boundaries: at most [`QUERIES_PENDING_MAX`] wait at once (more are answered at once with
//! an error, and counted), and at most [`QUERIES_PER_TICK`] of each kind are answered per
//! tick.
//!
//! The loop, for its part, holds at most [`QUEUE_MAX`] messages per sender and input.

use railcosim_msgs::codec::DecodeError;
use railcosim_msgs::{MsgKind, SenderId};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

/// Most senders one input takes messages from: the active controller and its shadows on a
/// command port, one producer elsewhere.
pub const SENDERS_PER_PORT_MAX: usize = 8;
/// Width of a sender's anti-replay window [ticks].
pub const REPLAY_WINDOW: u64 = 1024;
/// Most messages of one sender an input's queue holds [messages]: 65 s of a 1 kHz run
/// that a consumer (a lockstep recorder) may lag behind its producers.
pub const QUEUE_MAX: usize = 1 << 16;
/// Most queries waiting for a tick boundary at once.
pub const QUERIES_PENDING_MAX: usize = 64;
/// Most queries of each kind (admin, summary) answered per tick: each reply is sent from
/// the tick thread.
pub const QUERIES_PER_TICK: usize = 2;

/// Why an input message or a query was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// The payload did not decode, or its sender is not the node of its key.
    #[error(transparent)]
    Decode(#[from] DecodeError),
    /// Stamped after the run's last tick.
    #[error("{kind} from {sender} stamped {tick}, past the run's last tick {end}")]
    PastEnd {
        /// Kind decoded.
        kind: MsgKind,
        /// Sender named in the header.
        sender: SenderId,
        /// Tick in the header.
        tick: u64,
        /// The run's last tick.
        end: u64,
    },
    /// A stamp already taken from this sender, or older than its window.
    #[error(
        "{kind} from {sender} stamped {tick}: a stamp already taken from it, or more than \
         {REPLAY_WINDOW} ticks older than its newest ({newest})"
    )]
    Replayed {
        /// Kind decoded.
        kind: MsgKind,
        /// Sender named in the header.
        sender: SenderId,
        /// Tick in the header.
        tick: u64,
        /// Newest stamp taken from this sender.
        newest: u64,
    },
    /// One sender more than an input takes.
    #[error(
        "{kind} from {sender}: {SENDERS_PER_PORT_MAX} other senders already publish on this input"
    )]
    TooManySenders {
        /// Kind decoded.
        kind: MsgKind,
        /// Sender named in the header.
        sender: SenderId,
    },
    /// The sender's queue is full (the node is [`QUEUE_MAX`] messages behind it).
    #[error("{kind} from {sender} stamped {tick}: {QUEUE_MAX} of its messages already wait")]
    QueueFull {
        /// Kind decoded.
        kind: MsgKind,
        /// Sender named in the header.
        sender: SenderId,
        /// Tick in the header.
        tick: u64,
    },
    /// Too many queries wait for a tick boundary.
    #[error("{QUERIES_PENDING_MAX} queries already wait for a tick boundary")]
    QueriesBusy,
}

impl Refusal {
    /// Short stable name of the reason, for counters.
    pub fn reason_code(&self) -> &'static str {
        match self {
            Refusal::Decode(e) => e.reason_code(),
            Refusal::PastEnd { .. } => "stamp-past-end",
            Refusal::Replayed { .. } => "stamp-replayed",
            Refusal::TooManySenders { .. } => "too-many-senders",
            Refusal::QueueFull { .. } => "queue-full",
            Refusal::QueriesBusy => "queries-busy",
        }
    }
}

/// The stamps taken from one sender: the newest, and which of the [`REPLAY_WINDOW`]
/// below it (bit `i` of the window is stamp `newest - i`).
#[derive(Debug, Clone, Default)]
struct ReplayWindow {
    newest: Option<u64>,
    /// The first stamp taken, while no other was.
    only: Option<u64>,
    bits: [u64; (REPLAY_WINDOW / 64) as usize],
}

/// What the gate does with a message that passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Admit {
    /// Hand it to the loop.
    Take,
    /// Drop it uncounted: a sender's first stamp again before any later one, which is how
    /// a node publishes its initial outputs until the start ([`super::barrier`]).
    Resent,
    /// Drop it uncounted: a sender's reply to the run's last tick (stamped `end + 1`, what
    /// a controller that answers state k with command k + 1 sends after the last state).
    /// Once per sender: a second one is refused as replayed.
    AfterLast,
}

impl ReplayWindow {
    /// Takes stamp `t` if it was not taken and is inside the window; else the newest.
    fn admit(&mut self, t: u64) -> Result<Admit, u64> {
        let Some(newest) = self.newest else {
            self.newest = Some(t);
            self.only = Some(t);
            self.bits[0] = 1;
            return Ok(Admit::Take);
        };
        if self.only == Some(t) {
            return Ok(Admit::Resent);
        }
        self.only = None;
        if t > newest {
            self.shift(t - newest);
            self.newest = Some(t);
            self.bits[0] |= 1;
            return Ok(Admit::Take);
        }
        let age = newest - t;
        let (word, bit) = ((age / 64) as usize, age % 64);
        if age >= REPLAY_WINDOW || self.bits[word] & (1 << bit) != 0 {
            return Err(newest);
        }
        self.bits[word] |= 1 << bit;
        Ok(Admit::Take)
    }

    /// Ages every bit by `by` ticks (bit `i` becomes bit `i + by`).
    fn shift(&mut self, by: u64) {
        if by >= REPLAY_WINDOW {
            self.bits = Default::default();
            return;
        }
        let (words, bits) = ((by / 64) as usize, (by % 64) as u32);
        for j in (0..self.bits.len()).rev() {
            let hi = j.checked_sub(words).map_or(0, |i| self.bits[i]);
            let lo = j.checked_sub(words + 1).map_or(0, |i| self.bits[i]);
            self.bits[j] = if bits == 0 {
                hi
            } else {
                (hi << bits) | (lo >> (64 - bits))
            };
        }
    }
}

/// A node's refusal counts and waiting queries, shared by its callbacks and its loop.
#[derive(Debug)]
pub(crate) struct Gate {
    end_tick: u64,
    counts: Mutex<BTreeMap<(&'static str, &'static str), u64>>,
    queries: AtomicUsize,
}

impl Gate {
    pub fn new(end_tick: u64) -> Arc<Self> {
        Arc::new(Self {
            end_tick,
            counts: Mutex::new(BTreeMap::new()),
            queries: AtomicUsize::new(0),
        })
    }

    fn counts(&self) -> MutexGuard<'_, BTreeMap<(&'static str, &'static str), u64>> {
        // A panic while counting leaves a consistent map: take it as it is.
        self.counts.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Counts a refusal on `port`; returns the count of its `port:reason` so far.
    pub fn count(&self, port: &'static str, refusal: &Refusal) -> u64 {
        let mut counts = self.counts();
        let c = counts.entry((port, refusal.reason_code())).or_insert(0);
        *c += 1;
        *c
    }

    /// `Ok` when `tick` is not after the run's last tick.
    pub fn within_run(&self, kind: MsgKind, sender: SenderId, tick: u64) -> Result<(), Refusal> {
        if tick <= self.end_tick {
            return Ok(());
        }
        Err(Refusal::PastEnd {
            kind,
            sender,
            tick,
            end: self.end_tick,
        })
    }

    /// Every `port:reason` count so far.
    pub fn totals(&self) -> BTreeMap<String, u64> {
        self.counts()
            .iter()
            .map(|((port, reason), n)| (format!("{port}:{reason}"), *n))
            .collect()
    }

    /// Reserves a place for one more waiting query; `false` when [`QUERIES_PENDING_MAX`]
    /// already wait.
    pub fn query_in(&self) -> bool {
        let n = self.queries.fetch_add(1, Ordering::AcqRel);
        if n >= QUERIES_PENDING_MAX {
            self.queries.fetch_sub(1, Ordering::AcqRel);
            return false;
        }
        true
    }

    /// Frees the place of a query that was answered.
    pub fn query_out(&self) {
        self.queries.fetch_sub(1, Ordering::AcqRel);
    }
}

/// One input's admission state: the senders heard on it and their replay windows.
#[derive(Debug)]
pub(crate) struct InputGate {
    gate: Arc<Gate>,
    senders: Mutex<Vec<(SenderId, ReplayWindow)>>,
}

impl InputGate {
    /// The gate of one input whose wired source is `wired`: that sender has its place
    /// from the start, so senders that come first cannot take all the places.
    pub fn new(gate: &Arc<Gate>, wired: Option<SenderId>) -> Self {
        let mut senders = Vec::with_capacity(SENDERS_PER_PORT_MAX);
        senders.extend(wired.map(|w| (w, ReplayWindow::default())));
        Self {
            gate: gate.clone(),
            senders: Mutex::new(senders),
        }
    }

    /// Whether a decoded message of `kind` from `sender` stamped `tick` is let through.
    pub fn admit(&self, kind: MsgKind, sender: SenderId, tick: u64) -> Result<Admit, Refusal> {
        let after_last = tick == self.gate.end_tick.saturating_add(1);
        if !after_last {
            self.gate.within_run(kind, sender, tick)?;
        }
        let mut senders = self.senders.lock().unwrap_or_else(|e| e.into_inner());
        let i = match senders.iter().position(|(s, _)| *s == sender) {
            Some(i) => i,
            None if senders.len() < SENDERS_PER_PORT_MAX => {
                senders.push((sender, ReplayWindow::default()));
                senders.len() - 1
            }
            None => return Err(Refusal::TooManySenders { kind, sender }),
        };
        let admitted = senders[i]
            .1
            .admit(tick)
            .map_err(|newest| Refusal::Replayed {
                kind,
                sender,
                tick,
                newest,
            })?;
        Ok(match admitted {
            Admit::Take if after_last => Admit::AfterLast,
            a => a,
        })
    }

    /// The node's shared gate.
    pub fn gate(&self) -> &Gate {
        &self.gate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id(s: &str) -> SenderId {
        SenderId::new(s).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn each_stamp_is_taken_once_in_any_order_inside_the_window() {
        let mut w = ReplayWindow::default();
        for t in [5, 7, 6, 100, 99, 1100] {
            assert_eq!(w.admit(t), Ok(Admit::Take), "stamp {t}");
        }
        // Repeats of taken stamps, and stamps older than the window, are refused.
        for t in [1100, 100, 99, 76, 5] {
            assert_eq!(w.admit(t), Err(1100), "stamp {t}");
        }
        // Untaken stamps inside the window still pass, down to its last one.
        assert_eq!(w.admit(1100 - (REPLAY_WINDOW - 1)), Ok(Admit::Take));
        assert_eq!(w.admit(1100 - REPLAY_WINDOW), Err(1100));
        assert_eq!(w.admit(1099), Ok(Admit::Take));
        assert_eq!(w.admit(1099), Err(1100));
    }

    #[test]
    fn the_initial_output_resent_before_the_start_is_dropped_uncounted() {
        let mut w = ReplayWindow::default();
        assert_eq!(w.admit(0), Ok(Admit::Take));
        for _ in 0..3 {
            assert_eq!(w.admit(0), Ok(Admit::Resent));
        }
        assert_eq!(w.admit(1), Ok(Admit::Take));
        // Once the run is going, stamp 0 again is a replay.
        assert_eq!(w.admit(0), Err(1));
    }

    #[test]
    fn the_window_shifts_by_any_amount_across_words() {
        // Stamp 1000 is taken, then the newest moves on in steps of 1, 63, 64, 65 and 130:
        // 1000 stays refused while it is inside the window and is never re-admitted.
        for step in [1u64, 63, 64, 65, 130] {
            let mut w = ReplayWindow::default();
            assert_eq!(w.admit(1000), Ok(Admit::Take));
            let mut newest = 1000;
            while newest + step < 1000 + REPLAY_WINDOW {
                newest += step;
                assert_eq!(
                    w.admit(newest),
                    Ok(Admit::Take),
                    "step {step}, stamp {newest}"
                );
                assert_eq!(w.admit(1000), Err(newest), "step {step}: 1000 taken twice");
                // Every stamp taken so far is still marked.
                assert_eq!(w.admit(newest - step), Err(newest), "step {step}");
            }
        }
    }

    #[test]
    fn a_flood_of_repeats_gets_one_message_per_stamp_through() {
        let gate = Gate::new(10_000);
        let input = InputGate::new(&gate, None);
        let plant = id("plant");
        let mut through = 0;
        for k in 1..=1000u64 {
            for _ in 0..100 {
                if input.admit(MsgKind::State, plant, k) == Ok(Admit::Take) {
                    through += 1;
                }
            }
        }
        assert_eq!(through, 1000);
    }

    #[test]
    fn stamps_past_the_end_and_extra_senders_are_refused() {
        let gate = Gate::new(100);
        let input = InputGate::new(&gate, Some(id("controller")));
        let e = input.admit(MsgKind::Command, id("controller"), 102);
        assert!(matches!(e, Err(Refusal::PastEnd { end: 100, .. })), "{e:?}");
        // The wired controller holds one place from the start.
        for i in 1..SENDERS_PER_PORT_MAX {
            let c = id(&format!("c{i}"));
            assert_eq!(input.admit(MsgKind::Command, c, 5), Ok(Admit::Take));
        }
        let e = input.admit(MsgKind::Command, id("one-more"), 5);
        assert_eq!(e.map_err(|r| r.reason_code()), Err("too-many-senders"));
        // The senders already heard still pass, and the wired one, heard last, too.
        assert_eq!(input.admit(MsgKind::Command, id("c1"), 6), Ok(Admit::Take));
        let wired = input.admit(MsgKind::Command, id("controller"), 5);
        assert_eq!(wired, Ok(Admit::Take));
    }

    #[test]
    fn the_reply_to_the_last_tick_is_dropped_uncounted_once_per_sender() {
        let gate = Gate::new(100);
        let input = InputGate::new(&gate, Some(id("controller")));
        let c = id("controller");
        assert_eq!(input.admit(MsgKind::Command, c, 100), Ok(Admit::Take));
        assert_eq!(input.admit(MsgKind::Command, c, 101), Ok(Admit::AfterLast));
        let again = input.admit(MsgKind::Command, c, 101);
        assert_eq!(again.map_err(|r| r.reason_code()), Err("stamp-replayed"));
        let e = input.admit(MsgKind::Command, c, 102);
        assert_eq!(e.map_err(|r| r.reason_code()), Err("stamp-past-end"));
    }

    #[test]
    fn refusals_are_counted_per_port_and_reason() {
        let gate = Gate::new(10);
        let past = Refusal::PastEnd {
            kind: MsgKind::State,
            sender: id("plant"),
            tick: 11,
            end: 10,
        };
        assert_eq!(gate.count("state", &past), 1);
        assert_eq!(gate.count("state", &past), 2);
        assert_eq!(gate.count("command", &Refusal::QueriesBusy), 1);
        let t = gate.totals();
        assert_eq!(t.get("state:stamp-past-end"), Some(&2));
        assert_eq!(t.get("command:queries-busy"), Some(&1));
    }

    #[test]
    fn at_most_so_many_queries_wait() {
        let gate = Gate::new(10);
        for _ in 0..QUERIES_PENDING_MAX {
            assert!(gate.query_in());
        }
        assert!(!gate.query_in(), "one query more than the limit was taken");
        gate.query_out();
        assert!(gate.query_in(), "an answered query did not free its place");
    }
}
