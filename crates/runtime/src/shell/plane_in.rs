//! The inputs a node reads from the shared-memory plane ([`crate::plane`]): each message
//! is checked by the functions that check a Zenoh sample ([`super::declare`]), with the
//! ring's writer as the source its header must name.

use super::admit::{Gate, InputGate};
use super::declare::{input_item, pace_item, Incoming};
use crate::plane::{ring::SLOT_BYTES, Bell, PlaneInput, LOCKSTEP_SPIN};
use railcosim_msgs::SenderId;
use std::sync::Arc;
use std::time::Duration;

/// What a ring brings: an input's messages, or the pacing source's stamps.
enum Use {
    Input(InputGate),
    Pace,
}

/// Rings a sink (a node that writes no ring: the recorder) waits for at least before it
/// wakes in lockstep: it then reads about `SINK_BATCH / inputs` ticks per wake-up instead
/// of waking for each message. Well below [`crate::plane::ring::CAPACITY`], so no writer
/// fills a ring first (and one that does rings urgently, as does a run's last message).
pub const SINK_BATCH: u32 = 256;

/// The rings a node reads and its doorbell.
pub(crate) struct PlaneIn {
    pub bell: Arc<Bell>,
    /// Rings a lockstep wait asks for at least: [`SINK_BATCH`] for a sink, else 1.
    pub batch: u32,
    /// How long a lockstep wait yields before it sleeps: [`LOCKSTEP_SPIN`], none for a
    /// sink (its batch takes far longer to come).
    pub spin: Duration,
    inputs: Vec<(PlaneInput, Use)>,
    buf: Box<[u8]>,
}

impl PlaneIn {
    /// Reads `inputs` with `bell`; a ring whose kind is not among the node's `wired`
    /// inputs is its pacing source. A `sink` waits for batches ([`SINK_BATCH`]).
    pub fn new(
        bell: Arc<Bell>,
        inputs: Vec<PlaneInput>,
        gate: &Arc<Gate>,
        wired: &[(railcosim_msgs::MsgKind, String)],
        sink: bool,
    ) -> Self {
        let inputs = inputs
            .into_iter()
            .map(|i| {
                let u = if wired.iter().any(|(k, _)| *k == i.kind) {
                    Use::Input(InputGate::new(gate, SenderId::new(&i.source).ok()))
                } else {
                    Use::Pace
                };
                (i, u)
            })
            .collect();
        Self {
            bell,
            batch: if sink { SINK_BATCH } else { 1 },
            spin: if sink { Duration::ZERO } else { LOCKSTEP_SPIN },
            inputs,
            buf: vec![0u8; SLOT_BYTES].into_boxed_slice(),
        }
    }

    /// Reads every message waiting in the rings, handing each item to `f`.
    pub fn poll(&mut self, gate: &Gate, mut f: impl FnMut(Incoming)) {
        for (input, u) in &mut self.inputs {
            while let Some(n) = input.ring.pop(input.reader, &mut self.buf) {
                if let Some(m) = check(input, u, gate, &self.buf[..n]) {
                    f(m);
                }
            }
        }
    }
}

/// The item for the loop from one ring message, if any.
fn check(input: &PlaneInput, u: &Use, gate: &Gate, bytes: &[u8]) -> Option<Incoming> {
    match u {
        Use::Input(g) => input_item(input.kind, g, &input.source, bytes),
        Use::Pace => pace_item(gate, input.kind, &input.source, bytes),
    }
}
