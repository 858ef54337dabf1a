//! The tick loop of one node process, in lockstep and in realtime.

use super::declare::{Declared, Incoming};
use super::monitor::Jitter;
use super::pace::{Pacer, StepCost, WallClock};
use super::state::LoopState;
use super::{ShellConfig, ShellError};
use crate::inbox::{Inbox, Outbox};
use crate::node::{Node, NodeError, TickCtx};
use railcosim_msgs::events::EventKind;
use railcosim_msgs::keys;
use std::time::Instant;
use zenoh::bytes::Encoding;
use zenoh::{Session, Wait};

/// One node's running loop.
pub(crate) struct Ticker<'a> {
    pub session: &'a Session,
    pub node: &'a mut dyn Node,
    pub cfg: &'a ShellConfig,
    pub st: LoopState<'a>,
    pub decl: Declared,
    pub rx: flume::Receiver<Incoming>,
    pub out: Outbox,
    /// Shedding episodes so far (one overrun that shed one or more ticks).
    pub shed_episodes: u64,
}

impl Ticker<'_> {
    pub fn node_err(&self, tick: u64, error: NodeError) -> ShellError {
        ShellError::Node {
            node: self.cfg.node_name.clone(),
            tick,
            error,
        }
    }

    /// The launcher stopped the run; `tick` was the last one stepped.
    pub fn stopped_at(&self, tick: u64) -> ShellError {
        ShellError::Stopped {
            node: self.cfg.node_name.clone(),
            tick,
        }
    }

    /// Handles what arrived, then the admin requests due at `k`. They apply before the
    /// inputs of k are gathered (as in the in-process runner), so that a swap of the
    /// damper's active controller at k takes that controller's command stamped k-1: no
    /// tick is missed.
    fn before_gather(&mut self, k: u64) {
        self.st.drain(&self.rx, self.node);
        let ctx = TickCtx {
            tick: k,
            dt: self.cfg.clock.dt,
        };
        self.st.apply_admin(self.node, &ctx);
    }

    /// Steps tick `k` on `inbox` and publishes its outputs and events.
    fn step(&mut self, k: u64, inbox: &Inbox) -> Result<(), ShellError> {
        let dt = self.cfg.clock.dt;
        self.out.clear();
        let ctx = TickCtx { tick: k, dt };
        if let Err(e) = self.node.step(&ctx, inbox, &mut self.out) {
            return Err(self.node_err(k, e));
        }
        self.decl.outputs.publish(&self.out, k, self.cfg.sender)?;
        self.st.publish_events(&self.decl.events, &self.out, k, dt);
        Ok(())
    }

    /// After the step of `k`: every [`crate::inproc::FLUSH_EVERY`] ticks the node's flush,
    /// publications and the run's progress; summary queries; the launcher's stop.
    fn end_of_tick(&mut self, k: u64) -> Result<(), ShellError> {
        let run = self.cfg.run_id.as_str();
        if k.is_multiple_of(crate::inproc::FLUSH_EVERY) {
            if let Err(e) = self.node.flush() {
                return Err(self.node_err(k, e));
            }
            for (suffix, value) in self.node.publications() {
                let _ = self
                    .session
                    .put(
                        keys::port(run, &self.cfg.node_name, suffix),
                        value.to_string(),
                    )
                    .encoding(Encoding::APPLICATION_JSON)
                    .wait();
            }
            if self.cfg.serves_summary {
                let end = self.cfg.clock.end_tick;
                let p = serde_json::json!({ "tick": k, "end_tick": end, "t": k as f64 * self.cfg.clock.dt });
                let _ = self
                    .session
                    .put(keys::progress(run), p.to_string())
                    .encoding(Encoding::APPLICATION_JSON)
                    .wait();
            }
        }
        self.st.answer_summary_queries(self.node, k);
        self.st.report.ticks = k;
        if self.st.stopped {
            return Err(self.stopped_at(k));
        }
        Ok(())
    }

    /// Lockstep: ticks `first..=end`, each as soon as its inputs stamped k-1 are there.
    pub fn run_lockstep(&mut self, first: u64) -> Result<(), ShellError> {
        for k in first..=self.cfg.clock.end_tick {
            self.before_gather(k);
            let inbox = self.st.gather_lockstep(&self.rx, self.node, k)?;
            self.step(k, &inbox)?;
            self.end_of_tick(k)?;
        }
        Ok(())
    }

    /// Realtime: each tick at its release (catching up a short stall, shedding the ticks
    /// of a longer one, see [`super::pace`]), inputs waited for until the end of the
    /// gather budget ([`Pacer::budget_end`]) minus the step-cost margin, then held.
    pub fn run_realtime(&mut self, mut pacer: Pacer) -> Result<(), ShellError> {
        let dt = self.cfg.clock.dt;
        let dt_d = std::time::Duration::from_secs_f64(dt);
        let mut jitter = Jitter::default();
        let mut cost = StepCost::default();
        while let Some(r) = pacer.next(&WallClock) {
            let k = r.tick;
            if let Some((first, last)) = r.shed {
                self.shed(first, last);
            }
            if r.late >= dt_d {
                self.st.report.ticks_caught_up += 1;
            }
            jitter.record(k, r.late);
            self.before_gather(k);
            let budget = pacer.budget_end(k, Instant::now());
            let until = budget.checked_sub(cost.margin(dt_d)).unwrap_or(budget);
            let inbox = self.st.gather_realtime(&self.rx, self.node, k, until)?;
            let began = Instant::now();
            self.step(k, &inbox)?;
            let ended = Instant::now();
            cost.record(ended - began);
            let deadline = pacer.release(k + 1);
            if ended > deadline {
                self.deadline_miss(k, ended - deadline);
            }
            self.end_of_tick(k)?;
        }
        jitter.write(self.st.report);
        self.st.report.ring_drops = std::mem::take(&mut self.decl.outputs.dropped);
        Ok(())
    }

    /// Counts the shed ticks `first..=last`; an event for the 1st, 2nd, 4th, 8th ...
    /// episode (a host that keeps overrunning must not flood the event topic).
    fn shed(&mut self, first: u64, last: u64) {
        let n = last - first + 1;
        self.st.report.ticks_shed += n;
        self.shed_episodes += 1;
        if !self.shed_episodes.is_power_of_two() {
            return;
        }
        let count = self.st.report.ticks_shed;
        self.st.emit(
            &self.decl.events,
            first,
            self.cfg.clock.dt,
            EventKind::TicksShed { first, last, count },
        );
    }

    /// Counts a step of `k` that ended `late` after the next release; an event at powers
    /// of two.
    fn deadline_miss(&mut self, k: u64, late: std::time::Duration) {
        self.st.report.deadline_misses += 1;
        let count = self.st.report.deadline_misses;
        if count.is_power_of_two() {
            let late_us = late.as_micros() as u64;
            self.st.emit(
                &self.decl.events,
                k,
                self.cfg.clock.dt,
                EventKind::DeadlineMiss { late_us, count },
            );
        }
    }
}
