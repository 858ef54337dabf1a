//! The one codec module: bincode 2.0.1 with `standard().with_fixed_int_encoding()`.
//!
//! That configuration writes little-endian fixed-width integers, `f64` as 8 bytes, fixed
//! arrays and structs as their fields in order with no length prefix, so every hot-path
//! message has a constant size and a layout a foreign client decodes with `struct`
//! (`docs/byte-layout.md`). bincode 3.0.0 on the registry is a deliberate `compile_error!`:
//! the version is pinned to `=2.0.1` and nothing outside this file names bincode, so moving
//! to a compatible successor is a one-file change.

use crate::envelope::{Envelope, Header, SCHEMA_VERSION};
use crate::kind::{Message, MsgKind};
use crate::SenderId;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

/// Header size on the wire [bytes]: u16 schema, u16 kind, u64 tick, 16-byte sender.
pub const HEADER_LEN: usize = 28;

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_fixed_int_encoding()
}

/// Why a payload was rejected. Every variant says what was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecodeError {
    /// Fewer bytes than a header.
    #[error("payload of {len} bytes is shorter than the {HEADER_LEN}-byte header")]
    TooShort {
        /// Bytes received.
        len: usize,
    },
    /// Schema version other than this build's.
    #[error("schema version {got} from sender {sender}, this build speaks {SCHEMA_VERSION}")]
    SchemaVersion {
        /// Version found in the header.
        got: u16,
        /// Sender named in the header.
        sender: SenderId,
    },
    /// Header kind tag does not match the topic's message type.
    #[error("message kind tag {got} where a {expected} (tag {}) was expected", *.expected as u16)]
    WrongKind {
        /// Tag found.
        got: u16,
        /// Kind the topic carries.
        expected: MsgKind,
    },
    /// Body length is wrong for the kind.
    #[error("{kind} payload is {len} bytes, expected {expected}")]
    WrongLength {
        /// Kind decoded.
        kind: MsgKind,
        /// Bytes received.
        len: usize,
        /// Bytes the layout has.
        expected: usize,
    },
    /// bincode could not read the bytes.
    #[error("undecodable {kind} payload: {reason}")]
    Malformed {
        /// Kind decoded.
        kind: MsgKind,
        /// bincode's reason.
        reason: String,
    },
    /// Decoded, but a value is NaN, infinite or out of range.
    #[error("invalid {kind} from {sender} at tick {tick}: {reason}")]
    Invalid {
        /// Kind decoded.
        kind: MsgKind,
        /// Sender named in the header.
        sender: SenderId,
        /// Tick in the header.
        tick: u64,
        /// Which field, and what was wrong with it.
        reason: String,
    },
    /// Decoded, but published on the key of another node than the sender its header names.
    /// Only the key is vouched for (by the router's access control, which lets each
    /// identity publish on its own keys only); the header's sender is the publisher's
    /// claim, so a mismatch is refused (`railcosim_runtime::key_identity`).
    #[error("{kind} naming sender {sender} arrived on the key of node {key_node:?}")]
    SenderKeyMismatch {
        /// Kind decoded.
        kind: MsgKind,
        /// Sender named in the header.
        sender: SenderId,
        /// Node segment of the key it arrived on.
        key_node: String,
    },
}

impl DecodeError {
    /// Short stable name of the rejection reason, for counters and once-per-kind logging.
    pub fn reason_code(&self) -> &'static str {
        match self {
            DecodeError::TooShort { .. } => "too-short",
            DecodeError::SchemaVersion { .. } => "schema-version",
            DecodeError::WrongKind { .. } => "wrong-kind",
            DecodeError::WrongLength { .. } => "wrong-length",
            DecodeError::Malformed { .. } => "malformed",
            DecodeError::Invalid { .. } => "invalid-value",
            DecodeError::SenderKeyMismatch { .. } => "sender-key-mismatch",
        }
    }
}

/// Encoding failure (only a too-small buffer can cause one).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("cannot encode {kind}: {reason}")]
pub struct EncodeError {
    /// Kind being encoded.
    pub kind: MsgKind,
    /// bincode's reason.
    pub reason: String,
}

/// Encodes `env` into `buf` and returns the bytes written. Allocates nothing.
pub fn encode<T: Message>(env: &Envelope<T>, buf: &mut [u8]) -> Result<usize, EncodeError> {
    bincode::serde::encode_into_slice(env, buf, config()).map_err(|e| EncodeError {
        kind: T::KIND,
        reason: e.to_string(),
    })
}

/// Encodes `env` into a new vector (for shells and tests; the hot path uses [`encode`]).
pub fn encode_to_vec<T: Message>(env: &Envelope<T>) -> Vec<u8> {
    let mut buf = vec![0u8; encoded_len::<T>()];
    let n = encode(env, &mut buf).unwrap_or(0);
    buf.truncate(n);
    buf
}

/// Size of an encoded `Envelope<T>` [bytes]; constant for every hot-path kind (fixed-width
/// integers, fixed arrays), so it is measured once per kind (each kind is one message type,
/// `for_each_message`) and kept: [`decode`] checks it on every message, and measuring
/// encodes a message into a new `Vec`.
pub fn encoded_len<T: Message>() -> usize {
    static LENS: [AtomicUsize; MsgKind::ALL.len()] =
        [const { AtomicUsize::new(0) }; MsgKind::ALL.len()];
    let Some(slot) = MsgKind::ALL.iter().position(|k| *k == T::KIND) else {
        return measured_len::<T>();
    };
    match LENS[slot].load(Relaxed) {
        0 => {
            let n = measured_len::<T>();
            LENS[slot].store(n, Relaxed);
            n
        }
        n => n,
    }
}

fn measured_len<T: Message>() -> usize {
    let env = Envelope::new(0, SenderId::default(), T::default());
    bincode::serde::encode_to_vec(env, config())
        .map(|v| v.len())
        .unwrap_or(HEADER_LEN)
}

/// Reads only the header (to route or log a payload of unknown kind).
pub fn decode_header(bytes: &[u8]) -> Result<Header, DecodeError> {
    if bytes.len() < HEADER_LEN {
        return Err(DecodeError::TooShort { len: bytes.len() });
    }
    let (h, _): (Header, usize) = bincode::serde::decode_from_slice(&bytes[..HEADER_LEN], config())
        .map_err(|e| DecodeError::Malformed {
            kind: MsgKind::Track,
            reason: e.to_string(),
        })?;
    Ok(h)
}

/// Decodes and validates an `Envelope<T>`: header, schema version, kind tag, exact length,
/// finite values. Never panics on any input.
pub fn decode<T: Message>(bytes: &[u8]) -> Result<Envelope<T>, DecodeError> {
    let h = decode_header(bytes)?;
    if h.schema != SCHEMA_VERSION {
        return Err(DecodeError::SchemaVersion {
            got: h.schema,
            sender: h.sender,
        });
    }
    if h.kind != T::KIND as u16 {
        return Err(DecodeError::WrongKind {
            got: h.kind,
            expected: T::KIND,
        });
    }
    let expected = encoded_len::<T>();
    if bytes.len() != expected {
        return Err(DecodeError::WrongLength {
            kind: T::KIND,
            len: bytes.len(),
            expected,
        });
    }
    let (env, _): (Envelope<T>, usize) = bincode::serde::decode_from_slice(bytes, config())
        .map_err(|e| DecodeError::Malformed {
            kind: T::KIND,
            reason: e.to_string(),
        })?;
    env.body.validate().map_err(|reason| DecodeError::Invalid {
        kind: T::KIND,
        sender: h.sender,
        tick: h.tick,
        reason,
    })?;
    Ok(env)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DamperCommand, DamperForce, PlantState, TrackIrregularity};

    fn sender() -> SenderId {
        SenderId::new("plant").unwrap()
    }

    #[test]
    fn sizes_are_fixed_and_documented() {
        // These figures are the ones in docs/byte-layout.md.
        assert_eq!(
            encoded_len::<TrackIrregularity>(),
            HEADER_LEN + 24 + 4 * 3 * 6 * 8
        );
        assert_eq!(
            encoded_len::<PlantState>(),
            HEADER_LEN + 8 + 12 * 8 + 6 * 4 * 8
        );
        assert_eq!(encoded_len::<DamperCommand>(), HEADER_LEN + 32);
        assert_eq!(encoded_len::<DamperForce>(), HEADER_LEN + 64 + 16 + 4);
    }

    #[test]
    fn header_layout_is_little_endian_fixed() {
        let env = Envelope::new(
            0x0102030405060708,
            sender(),
            DamperCommand { command: [0.5; 4] },
        );
        let b = encode_to_vec(&env);
        assert_eq!(&b[0..2], &SCHEMA_VERSION.to_le_bytes());
        assert_eq!(&b[2..4], &3u16.to_le_bytes());
        assert_eq!(&b[4..12], &0x0102030405060708u64.to_le_bytes());
        assert_eq!(&b[12..17], b"plant");
        assert_eq!(&b[28..36], &0.5f64.to_le_bytes());
    }

    #[test]
    fn roundtrip_is_exact() {
        let mut st = PlantState {
            t: 1.25,
            acc_vertical: [0.1, -0.2, std::f64::consts::PI],
            ..Default::default()
        };
        st.bogie_velocity[3] = -1e-300;
        let env = Envelope::new(42, sender(), st);
        let back: Envelope<PlantState> = decode(&encode_to_vec(&env)).unwrap();
        assert_eq!(back, env);
    }

    #[test]
    fn rejections_are_typed() {
        let env = Envelope::new(7, sender(), DamperCommand { command: [0.5; 4] });
        let good = encode_to_vec(&env);
        assert!(matches!(
            decode::<DamperCommand>(&good[..10]),
            Err(DecodeError::TooShort { len: 10 })
        ));
        let mut v = good.clone();
        v[0] = 9;
        assert!(matches!(
            decode::<DamperCommand>(&v),
            Err(DecodeError::SchemaVersion { got: 9, .. })
        ));
        assert!(matches!(
            decode::<DamperForce>(&good),
            Err(DecodeError::WrongKind { got: 3, .. })
        ));
        let mut long = good.clone();
        long.push(0);
        assert!(matches!(
            decode::<DamperCommand>(&long),
            Err(DecodeError::WrongLength { .. })
        ));
        let mut nan = good.clone();
        nan[36..44].copy_from_slice(&f64::NAN.to_le_bytes());
        let err = decode::<DamperCommand>(&nan).unwrap_err();
        assert!(err.to_string().contains("command[1]"), "{err}");
    }

    #[test]
    fn arbitrary_bytes_never_panic() {
        // A cheap deterministic sweep; the fuzz targets go further.
        let mut x: u64 = 0x9E3779B97F4A7C15;
        for len in 0..400 {
            let bytes: Vec<u8> = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x as u8
                })
                .collect();
            let _ = decode::<TrackIrregularity>(&bytes);
            let _ = decode::<PlantState>(&bytes);
            let _ = decode::<DamperCommand>(&bytes);
            let _ = decode::<DamperForce>(&bytes);
        }
    }
}
