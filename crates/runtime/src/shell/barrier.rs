//! The start barrier of a node that runs from tick 0 (docs/cosim-protocol.md §6).
//!
//! A node computes its initial outputs (`Node::init`, stamped 0) before the start and
//! publishes them again every [`PROBE_EVERY`] until the start signal comes. It declares
//! its liveliness token, which is what the launcher's barrier waits for, only once the
//! initial output of every input it waits for has arrived. So when the launcher starts the
//! run, every publisher has seen every subscriber of its outputs (a Zenoh publisher drops
//! a sample it knows no subscriber for, and declarations can trail the liveliness token on
//! another path, for instance when peers connect to each other directly) and every node
//! already holds its inputs of tick 1: tick 0 is never lost, in any topology. On the
//! shared-memory plane the rings exist before any node starts, so a ring takes the initial
//! output once ([`super::declare::Outputs::publish`] never writes a stamp twice into one).

use super::declare::Incoming;
use super::ticks::Ticker;
use super::{declare_token, ShellError, StartSignal};
use crate::node::TickCtx;
use std::time::{Duration, Instant};
use zenoh::liveliness::LivelinessToken;

/// How often the initial outputs are published again while the run has not started.
pub const PROBE_EVERY: Duration = Duration::from_millis(20);

impl Ticker<'_> {
    /// Initialises the node, publishes its initial outputs until the start signal comes and
    /// declares `token` once every awaited input's initial output is in; returns the start.
    pub fn start_barrier(
        &mut self,
        token: &mut Option<LivelinessToken>,
    ) -> Result<StartSignal, ShellError> {
        let dt = self.cfg.clock.dt;
        self.out.clear();
        if let Err(e) = self.node.init(&TickCtx { tick: 0, dt }, &mut self.out) {
            return Err(self.node_err(0, e));
        }
        self.st.publish_events(&self.decl.events, &self.out, 0, dt);
        let deadline = Instant::now() + self.cfg.start_timeout;
        loop {
            self.decl.outputs.publish(&self.out, 0, self.cfg.sender)?;
            let next = (Instant::now() + PROBE_EVERY).min(deadline);
            loop {
                self.declare_when_ready(token)?;
                match self.recv_until(next) {
                    Ok(Some(Incoming::Start(s))) => return Ok(s),
                    Ok(Some(Incoming::Stop)) => return Err(self.stopped_at(0)),
                    Ok(Some(m)) => self.st.handle(m, self.node),
                    Ok(None) => {}
                    Err(flume::RecvTimeoutError::Timeout) => break,
                    Err(flume::RecvTimeoutError::Disconnected) => {
                        return Err(ShellError::Zenoh("input channel closed".into()))
                    }
                }
            }
            if Instant::now() >= deadline {
                return Err(ShellError::NoStart(self.cfg.node_name.clone()));
            }
        }
    }

    /// The next item of the channel by `until`. On the shared-memory plane the wait is on
    /// the doorbell, and messages from the rings are handled meanwhile (`Ok(None)`).
    fn recv_until(&mut self, until: Instant) -> Result<Option<Incoming>, flume::RecvTimeoutError> {
        let Some(bell) = self.st.plane.as_ref().map(|p| p.bell.clone()) else {
            return self.rx.recv_deadline(until).map(Some);
        };
        let seen = bell.seen();
        match self.rx.try_recv() {
            Ok(m) => return Ok(Some(m)),
            Err(flume::TryRecvError::Disconnected) => {
                return Err(flume::RecvTimeoutError::Disconnected)
            }
            Err(flume::TryRecvError::Empty) => {}
        }
        if self.st.poll_plane(self.node) {
            return Ok(None);
        }
        let now = Instant::now();
        if now >= until {
            return Err(flume::RecvTimeoutError::Timeout);
        }
        bell.wait(seen, 1, until - now);
        Ok(None)
    }

    /// Declares the liveliness token once the initial output of every awaited input is in.
    fn declare_when_ready(
        &mut self,
        token: &mut Option<LivelinessToken>,
    ) -> Result<(), ShellError> {
        if token.is_none() && self.st.awaited_realtime(self.node, 0).is_none() {
            *token = Some(declare_token(self.session, self.cfg)?);
            tracing::debug!(node = %self.cfg.node_name, "ready: every initial input is in");
        }
        Ok(())
    }
}
