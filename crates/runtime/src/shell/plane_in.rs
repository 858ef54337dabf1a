//! The inputs a node reads from the shared-memory plane ([`crate::plane`]): each message
//! is checked as a Zenoh sample is ([`super::declare`]): decoded, its header's sender
//! checked against the ring's writer, and passed through the admission gate.

use super::admit::{Admit, Gate, InputGate, Refusal};
use super::declare::{refused, Incoming};
use crate::inbox::Payload;
use crate::key_identity::check_source;
use crate::plane::{ring::SLOT_BYTES, Bell, PlaneInput};
use railcosim_msgs::{codec, SenderId};
use std::sync::Arc;

/// What a ring brings: an input's messages, or the pacing source's stamps.
enum Use {
    Input(InputGate),
    Pace,
}

/// The rings a node reads and its doorbell.
pub(crate) struct PlaneIn {
    pub bell: Arc<Bell>,
    inputs: Vec<(PlaneInput, Use)>,
    buf: Box<[u8]>,
}

impl PlaneIn {
    /// Reads `inputs` with `bell`; a ring whose kind is not among the node's `wired`
    /// inputs is its pacing source.
    pub fn new(
        bell: Arc<Bell>,
        inputs: Vec<PlaneInput>,
        gate: &Arc<Gate>,
        wired: &[(railcosim_msgs::MsgKind, String)],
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
    let kind = input.kind;
    match u {
        Use::Input(g) => {
            let checked = Payload::decode(kind, bytes)
                .and_then(|env| check_source(&input.source, kind, env.header.sender).map(|()| env))
                .map_err(Refusal::from)
                .and_then(|env| {
                    g.admit(kind, env.header.sender, env.header.tick)
                        .map(|a| (a, env))
                });
            match checked {
                Ok((Admit::Take, env)) => Some(Incoming::Msg(env)),
                Ok((Admit::Resent | Admit::AfterLast, _)) => None,
                Err(r) => refused(gate, kind.port(), r),
            }
        }
        Use::Pace => {
            let checked = codec::decode_header(bytes)
                .and_then(|h| check_source(&input.source, kind, h.sender).map(|()| h))
                .map_err(Refusal::from)
                .and_then(|h| gate.within_run(kind, h.sender, h.tick).map(|()| h));
            match checked {
                Ok(h) => Some(Incoming::Pace(h.tick)),
                Err(r) => refused(gate, "pace", r),
            }
        }
    }
}
