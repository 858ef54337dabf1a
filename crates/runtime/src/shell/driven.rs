//! Lockstep stepped where the last input arrives.
//!
//! A lockstep tick can be stepped as soon as its last awaited input is in. Handing each
//! arrival from Zenoh's receive thread to a tick thread costs a thread wake per hop, and
//! on a small host those wakes, not the models, bound the run: on the 2-core development
//! host, five node processes spent most of their CPU time switching threads (perf: about
//! 40 context switches per tick). So in lockstep the node's loop state lives in a [`Kick`]
//! shared with the callbacks: every callback, after handing its item to the channel as
//! before, *kicks*, and whichever thread gets the lock drains the channel and steps every
//! tick whose inputs are complete, publishing from that thread (as Zenoh's own `z_pong`
//! answers from its subscriber callback). The node's thread only waits for the end, kicks
//! every [`POLL`] (for the watchdog and the lost-source grace, which pass with time and
//! not with an arrival) and takes the loop state back at the end. Realtime keeps its tick
//! thread: there a tick starts at its release, not at an arrival.
//!
//! A kick never blocks on the lock: when another thread holds it, the kick leaves a flag
//! that the holder sees before it lets go, so no arrival is left unhandled.

use super::ticks::Ticker;
use super::ShellError;
use crate::inbox::Inbox;
use std::sync::atomic::{AtomicBool, Ordering::SeqCst};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How often the node's own thread kicks while it waits for the end of a lockstep run.
pub const POLL: Duration = Duration::from_millis(50);

/// The loop state of a lockstep run, shared by the node's thread and the callbacks.
pub(crate) struct Kick {
    /// An arrival (or a poll) not handled yet.
    pending: AtomicBool,
    /// The running loop; `None` before the start barrier, in realtime and after the end.
    slot: Mutex<Option<Driven>>,
}

/// One lockstep run in progress.
struct Driven {
    t: Ticker,
    /// Tick being gathered.
    k: u64,
    /// Its inputs so far.
    inbox: Inbox,
    /// When its gather began (the watchdog's start).
    since: Instant,
    /// Whether tick `k`'s admin requests were applied.
    admin_done: bool,
    /// Where the end goes (taken when it is sent).
    done: Option<flume::Sender<Result<(), ShellError>>>,
}

impl Kick {
    pub fn new() -> Arc<Self> {
        Arc::new(Self {
            pending: AtomicBool::new(false),
            slot: Mutex::new(None),
        })
    }

    /// Handles what arrived and steps every tick whose inputs are complete, on the calling
    /// thread, unless another thread is doing so (it then sees this kick's flag).
    pub fn kick(&self) {
        self.pending.store(true, SeqCst);
        while self.pending.load(SeqCst) {
            let Ok(mut slot) = self.slot.try_lock() else {
                return;
            };
            self.pending.store(false, SeqCst);
            if let Some(d) = slot.as_mut() {
                d.advance();
            }
        }
    }
}

impl Driven {
    /// Steps ticks while their inputs are complete; ends the run at the end tick, on a
    /// failure, a stop or the watchdog.
    fn advance(&mut self) {
        while self.done.is_some() {
            match self.try_tick() {
                Ok(true) => {}
                Ok(false) => return,
                Err(e) => return self.end(Err(e)),
            }
            if self.k > self.t.cfg.clock.end_tick {
                return self.end(Ok(()));
            }
        }
    }

    /// Steps tick `k` if its inputs are in (true); false if it still waits.
    fn try_tick(&mut self) -> Result<bool, ShellError> {
        let k = self.k;
        if !self.admin_done {
            self.t.before_gather(k);
            self.admin_done = true;
        }
        let missing = self.t.poll_lockstep(k, &mut self.inbox);
        if let Some(kind) = missing {
            let waited = self.since.elapsed();
            if waited >= self.t.cfg.watchdog {
                return Err(self.t.st.watchdog(self.t.node.as_ref(), kind, k, waited));
            }
            return Ok(false);
        }
        let inbox = std::mem::take(&mut self.inbox);
        self.t.step(k, &inbox)?;
        self.t.end_of_tick(k)?;
        self.k += 1;
        self.admin_done = false;
        self.since = Instant::now();
        Ok(true)
    }

    fn end(&mut self, r: Result<(), ShellError>) {
        if let Some(tx) = self.done.take() {
            let _ = tx.send(r);
        }
    }
}

/// Lockstep: ticks `first..=end`, each stepped where its last input stamped k-1 arrives;
/// gives the loop state back with the result.
pub(crate) fn run_lockstep(t: Ticker, first: u64, kick: &Kick) -> (Ticker, Result<(), ShellError>) {
    let (tx, rx) = flume::bounded(1);
    let driven = Driven {
        t,
        k: first,
        inbox: Inbox::default(),
        since: Instant::now(),
        admin_done: false,
        done: Some(tx),
    };
    *lock(kick) = Some(driven);
    let result = loop {
        kick.kick();
        match rx.recv_timeout(POLL) {
            Ok(r) => break r,
            Err(flume::RecvTimeoutError::Timeout) if kick.slot.is_poisoned() => {
                break Err(ShellError::Zenoh(
                    "the lockstep loop panicked in a callback".into(),
                ))
            }
            Err(flume::RecvTimeoutError::Timeout) => {}
            Err(flume::RecvTimeoutError::Disconnected) => {
                break Err(ShellError::Zenoh("lockstep loop lost".into()))
            }
        }
    };
    match lock(kick).take() {
        Some(d) => (d.t, result),
        None => unreachable!("the slot is emptied only here"),
    }
}

/// The slot, also after a callback panicked while holding it (the state is taken back to
/// report what it has).
fn lock(kick: &Kick) -> std::sync::MutexGuard<'_, Option<Driven>> {
    kick.slot.lock().unwrap_or_else(|p| p.into_inner())
}
