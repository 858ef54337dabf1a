//! Property tests of every decoder: arbitrary bytes never panic and always give the typed
//! outcome that an independent reading of the bytes predicts.
//!
//! Three input families per decoder:
//! - **random**: arbitrary bytes of length 0..600 (almost all fail at the header checks);
//! - **framed**: a valid header of the right kind followed by arbitrary body bytes of the
//!   exact length (reaches the bincode body decode and the value checks: most random
//!   64-bit patterns are finite `f64`s, so both `Ok` and `Invalid` are hit);
//! - **mutated**: a framed input with up to 8 random edits (byte set, bit flip, truncation,
//!   extension), which walks every boundary between the error kinds.
//!
//! The oracle ([`predict`]) reads the bytes with `from_le_bytes` (not with bincode) and
//! says which [`DecodeError`] variant, or `Ok`, the decoder must return; an `Ok` must
//! re-encode to the same bytes. The number of inputs tried is printed per decoder
//! (`cargo test --release -p railcosim-msgs --test fuzz_decoders -- --nocapture`).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use railcosim_msgs::codec::{decode_header, encode_to_vec, HEADER_LEN};
use railcosim_msgs::{
    decode, encoded_len, DamperCommand, DamperForce, DecodeError, Message, MsgKind, PlantState,
    TrackIrregularity, SCHEMA_VERSION,
};

/// Cases per input family and decoder. 3 families x 5 decoders x this = inputs per run.
const CASES: u32 = 100_000;

/// What the decoder must answer for some bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Expect {
    TooShort,
    SchemaVersion,
    WrongKind,
    WrongLength,
    Invalid,
    Ok,
}

fn outcome<T>(r: &Result<T, DecodeError>) -> Expect {
    match r {
        Ok(_) => Expect::Ok,
        Err(DecodeError::TooShort { .. }) => Expect::TooShort,
        Err(DecodeError::SchemaVersion { .. }) => Expect::SchemaVersion,
        Err(DecodeError::WrongKind { .. }) => Expect::WrongKind,
        Err(DecodeError::WrongLength { .. }) => Expect::WrongLength,
        Err(DecodeError::Invalid { .. }) => Expect::Invalid,
        // With the fixed-width layout every byte pattern of the right length decodes, so
        // a `Malformed` answer is itself a finding.
        Err(DecodeError::Malformed { .. }) => Expect::Invalid,
        // Only the Zenoh shell raises it (it needs the key); the decoders never do.
        Err(DecodeError::SenderKeyMismatch { .. }) => Expect::Invalid,
    }
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}

fn f64_at(b: &[u8], i: usize) -> f64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[i..i + 8]);
    f64::from_le_bytes(a)
}

/// Number of leading `f64` fields of each body (every body starts with its floats; the
/// force body then has the 16-byte active id and the u32 status).
fn float_fields(kind: MsgKind) -> usize {
    match kind {
        MsgKind::Track => 3 + 4 * 3 * 6,
        MsgKind::State => 1 + 4 * 3 + 6 * 4,
        MsgKind::Command => 4,
        MsgKind::Force => 8,
    }
}

/// The oracle: the outcome `decode::<T>` must give for `b`, read without bincode.
fn predict<T: Message>(b: &[u8]) -> Expect {
    if b.len() < HEADER_LEN {
        return Expect::TooShort;
    }
    if u16_at(b, 0) != SCHEMA_VERSION {
        return Expect::SchemaVersion;
    }
    if u16_at(b, 2) != T::KIND as u16 {
        return Expect::WrongKind;
    }
    if b.len() != encoded_len::<T>() {
        return Expect::WrongLength;
    }
    let floats: Vec<f64> = (0..float_fields(T::KIND))
        .map(|i| f64_at(b, HEADER_LEN + 8 * i))
        .collect();
    if floats.iter().any(|v| !v.is_finite()) {
        return Expect::Invalid;
    }
    if T::KIND == MsgKind::Track && floats[1] <= 0.0 {
        return Expect::Invalid;
    }
    Expect::Ok
}

/// Runs one decoder on `b` and checks it against the oracle.
fn check<T: Message + PartialEq + std::fmt::Debug>(b: &[u8]) -> Result<(), TestCaseError> {
    let got = decode::<T>(b);
    let want = predict::<T>(b);
    prop_assert_eq!(
        outcome(&got),
        want,
        "{:?} for {} bytes",
        got.as_ref().err(),
        b.len()
    );
    match got {
        Ok(env) => {
            prop_assert_eq!(
                encode_to_vec(&env),
                b.to_vec(),
                "an accepted payload must re-encode to itself"
            );
            prop_assert!(env.body.validate().is_ok());
        }
        Err(e) => {
            // Every rejection explains itself and has a stable counter name.
            prop_assert!(!e.to_string().is_empty());
            prop_assert!(!e.reason_code().is_empty());
        }
    }
    Ok(())
}

/// Header check: short inputs are `TooShort`; anything longer reads back field by field.
fn check_header(b: &[u8]) -> Result<(), TestCaseError> {
    match decode_header(b) {
        Err(DecodeError::TooShort { len }) => prop_assert!(b.len() < HEADER_LEN && len == b.len()),
        Err(e) => prop_assert!(false, "unexpected header error {e} for {} bytes", b.len()),
        Ok(h) => {
            prop_assert!(b.len() >= HEADER_LEN);
            prop_assert_eq!(h.schema, u16_at(b, 0));
            prop_assert_eq!(h.kind, u16_at(b, 2));
            prop_assert_eq!(
                h.tick,
                u64::from_le_bytes(b[4..12].try_into().unwrap_or_default())
            );
            prop_assert_eq!(h.sender.0.as_slice(), &b[12..28]);
            prop_assert_eq!(h.msg_kind().is_some(), (1..=4).contains(&h.kind));
        }
    }
    Ok(())
}

fn random_bytes() -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(any::<u8>(), 0..600)
}

/// A header of `kind` (schema of this build) and arbitrary body bytes of the exact length.
fn framed(kind: MsgKind, len: usize) -> impl Strategy<Value = Vec<u8>> {
    (
        any::<u64>(),
        any::<[u8; 16]>(),
        prop::collection::vec(any::<u8>(), len - HEADER_LEN),
    )
        .prop_map(move |(tick, sender, body)| {
            let mut b = Vec::with_capacity(len);
            b.extend_from_slice(&SCHEMA_VERSION.to_le_bytes());
            b.extend_from_slice(&(kind as u16).to_le_bytes());
            b.extend_from_slice(&tick.to_le_bytes());
            b.extend_from_slice(&sender);
            b.extend_from_slice(&body);
            b
        })
}

#[derive(Debug, Clone)]
enum Edit {
    Set(usize, u8),
    Flip(usize, u8),
    Truncate(usize),
    Extend(Vec<u8>),
}

fn apply(mut b: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        match e {
            Edit::Set(i, v) if !b.is_empty() => {
                let n = b.len();
                b[*i % n] = *v;
            }
            Edit::Flip(i, bit) if !b.is_empty() => {
                let n = b.len();
                b[*i % n] ^= 1 << (bit % 8);
            }
            Edit::Truncate(n) => b.truncate(*n % (b.len() + 1)),
            Edit::Extend(x) => b.extend_from_slice(x),
            _ => {}
        }
    }
    b
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let edit = prop_oneof![
        4 => (any::<usize>(), any::<u8>()).prop_map(|(i, v)| Edit::Set(i, v)),
        4 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        1 => any::<usize>().prop_map(Edit::Truncate),
        1 => prop::collection::vec(any::<u8>(), 1..16).prop_map(Edit::Extend),
    ];
    prop::collection::vec(edit, 1..8)
}

fn runner() -> TestRunner {
    TestRunner::new(Config {
        cases: CASES,
        failure_persistence: None,
        ..Config::default()
    })
}

/// Runs the three families on one decoder; returns the inputs tried and the outcomes seen.
fn fuzz<T: Message + PartialEq + std::fmt::Debug>() -> (u64, Vec<Expect>) {
    let len = encoded_len::<T>();
    let kind = T::KIND;
    let seen = std::cell::RefCell::new(Vec::new());
    let tried = std::cell::Cell::new(0u64);
    let note = |b: &[u8]| {
        tried.set(tried.get() + 1);
        let e = predict::<T>(b);
        let mut s = seen.borrow_mut();
        if !s.contains(&e) {
            s.push(e);
        }
    };
    let run = |name: &str, r: Result<(), proptest::test_runner::TestError<Vec<u8>>>| {
        if let Err(e) = r {
            panic!("decode::<{kind}> ({name} bytes): {e}");
        }
    };
    run(
        "random",
        runner().run(&random_bytes(), |b| {
            note(&b);
            check::<T>(&b)
        }),
    );
    run(
        "framed",
        runner().run(&framed(kind, len), |b| {
            note(&b);
            check::<T>(&b)
        }),
    );
    let mutated = (framed(kind, len), edits()).prop_map(|(b, e)| apply(b, &e));
    run(
        "mutated",
        runner().run(&mutated, |b| {
            note(&b);
            check::<T>(&b)
        }),
    );
    (tried.get(), seen.into_inner())
}

fn report<T: Message + PartialEq + std::fmt::Debug>(name: &str) {
    let t = std::time::Instant::now();
    let (n, seen) = fuzz::<T>();
    eprintln!(
        "fuzz_decoders: decode::<{name}> tried {n} inputs in {:.2} s, outcomes seen: {seen:?}",
        t.elapsed().as_secs_f64()
    );
    assert_eq!(n, 3 * CASES as u64);
    // The families reach every outcome (else the inputs are too tame to mean anything).
    for e in [
        Expect::TooShort,
        Expect::SchemaVersion,
        Expect::WrongKind,
        Expect::WrongLength,
        Expect::Invalid,
        Expect::Ok,
    ] {
        assert!(seen.contains(&e), "decode::<{name}>: no input gave {e:?}");
    }
}

#[test]
fn track_decoder() {
    report::<TrackIrregularity>("TrackIrregularity");
}

#[test]
fn state_decoder() {
    report::<PlantState>("PlantState");
}

#[test]
fn command_decoder() {
    report::<DamperCommand>("DamperCommand");
}

#[test]
fn force_decoder() {
    report::<DamperForce>("DamperForce");
}

#[test]
fn header_decoder() {
    let t = std::time::Instant::now();
    let n = std::cell::Cell::new(0u64);
    let strat = prop_oneof![
        random_bytes(),
        (random_bytes(), edits()).prop_map(|(b, e)| apply(b, &e)),
    ];
    let r = runner().run(&strat, |b| {
        n.set(n.get() + 1);
        check_header(&b)
    });
    if let Err(e) = r {
        panic!("decode_header: {e}");
    }
    let mut r2 = TestRunner::new(Config {
        cases: 2 * CASES,
        failure_persistence: None,
        ..Config::default()
    });
    let framed_any = prop_oneof![
        framed(MsgKind::Track, encoded_len::<TrackIrregularity>()),
        framed(MsgKind::State, encoded_len::<PlantState>()),
        framed(MsgKind::Command, encoded_len::<DamperCommand>()),
        framed(MsgKind::Force, encoded_len::<DamperForce>()),
    ];
    let r = r2.run(&framed_any, |b| {
        n.set(n.get() + 1);
        check_header(&b)?;
        // Whatever the kind tag says, every other decoder rejects it as the wrong kind.
        let tag = u16_at(&b, 2);
        for kind in MsgKind::ALL.into_iter().filter(|k| *k as u16 != tag) {
            let wrong = match kind {
                MsgKind::Track => outcome(&decode::<TrackIrregularity>(&b)),
                MsgKind::State => outcome(&decode::<PlantState>(&b)),
                MsgKind::Command => outcome(&decode::<DamperCommand>(&b)),
                MsgKind::Force => outcome(&decode::<DamperForce>(&b)),
            };
            prop_assert_eq!(wrong, Expect::WrongKind);
        }
        Ok(())
    });
    if let Err(e) = r {
        panic!("decode_header (framed): {e}");
    }
    let n = n.get();
    eprintln!(
        "fuzz_decoders: decode_header tried {n} inputs in {:.2} s",
        t.elapsed().as_secs_f64()
    );
    assert_eq!(n, 3 * CASES as u64);
}
