//! Inputs and outputs of one step: one optional slot per message kind (every node kind has
//! at most one input and one output of each kind), all `Copy`, so nothing is allocated.

use crate::event::EventBuf;
use railcosim_msgs::{
    DamperCommand, DamperForce, MsgKind, PlantState, SenderId, TrackIrregularity,
};

/// A received message with its stamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stamped<T> {
    /// Tick the sender stamped it with.
    pub tick: u64,
    /// Who sent it.
    pub sender: SenderId,
    /// Realtime only: true when this is a held (zero-order hold) value older than k-1.
    pub stale: bool,
    /// The message.
    pub body: T,
}

impl<T> Stamped<T> {
    /// A fresh (not stale) message.
    pub fn fresh(tick: u64, sender: SenderId, body: T) -> Self {
        Self {
            tick,
            sender,
            stale: false,
            body,
        }
    }

    /// The same stamp around another body.
    pub fn with<U>(&self, body: U) -> Stamped<U> {
        Stamped {
            tick: self.tick,
            sender: self.sender,
            stale: self.stale,
            body,
        }
    }
}

/// Inputs of one step (stamped k-1, or held in realtime mode).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Inbox {
    /// Track irregularity over [t_{k-1}, t_k].
    pub track: Option<Stamped<TrackIrregularity>>,
    /// Plant state at t_{k-1}.
    pub state: Option<Stamped<PlantState>>,
    /// Damper command from the active controller.
    pub command: Option<Stamped<DamperCommand>>,
    /// Damper force to apply over [t_{k-1}, t_k].
    pub force: Option<Stamped<DamperForce>>,
}

impl Inbox {
    /// Stamp of the input of `kind`, if present.
    pub fn tick_of(&self, kind: MsgKind) -> Option<u64> {
        match kind {
            MsgKind::Track => self.track.map(|m| m.tick),
            MsgKind::State => self.state.map(|m| m.tick),
            MsgKind::Command => self.command.map(|m| m.tick),
            MsgKind::Force => self.force.map(|m| m.tick),
        }
    }

    /// Clears the slot of `kind`.
    pub fn clear(&mut self, kind: MsgKind) {
        match kind {
            MsgKind::Track => self.track = None,
            MsgKind::State => self.state = None,
            MsgKind::Command => self.command = None,
            MsgKind::Force => self.force = None,
        }
    }

    /// Marks the slot of `kind` stale (held value).
    pub fn mark_stale(&mut self, kind: MsgKind) {
        match kind {
            MsgKind::Track => self.track.iter_mut().for_each(|m| m.stale = true),
            MsgKind::State => self.state.iter_mut().for_each(|m| m.stale = true),
            MsgKind::Command => self.command.iter_mut().for_each(|m| m.stale = true),
            MsgKind::Force => self.force.iter_mut().for_each(|m| m.stale = true),
        }
    }
}

/// Outputs of one step (stamped k by the shell) and the events the step raised.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Outbox {
    /// Track irregularity over [t_k, t_{k+1}].
    pub track: Option<TrackIrregularity>,
    /// Plant state at t_k.
    pub state: Option<PlantState>,
    /// Damper command.
    pub command: Option<DamperCommand>,
    /// Damper force to apply over [t_k, t_{k+1}].
    pub force: Option<DamperForce>,
    /// Events raised by this step.
    pub events: EventBuf,
}

impl Outbox {
    /// Empties every slot (the shell calls it before each step).
    pub fn clear(&mut self) {
        self.track = None;
        self.state = None;
        self.command = None;
        self.force = None;
        self.events.clear();
    }

    /// Whether the output of `kind` was written.
    pub fn has(&self, kind: MsgKind) -> bool {
        match kind {
            MsgKind::Track => self.track.is_some(),
            MsgKind::State => self.state.is_some(),
            MsgKind::Command => self.command.is_some(),
            MsgKind::Force => self.force.is_some(),
        }
    }
}
