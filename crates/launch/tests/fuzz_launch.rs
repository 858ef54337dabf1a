//! Property tests of the launch-file parser: arbitrary text, arbitrary TOML, mutated shipped
//! files and arbitrary `--set` overrides never panic in [`LaunchPlan::from_text`] and always
//! give either a valid plan or a typed [`LaunchError`] that names the file.
//!
//! An accepted plan must be a fixed point: its resolved TOML (what the node processes load)
//! parses again, with no override, to the same plan. The number of inputs tried is printed
//! per family (`cargo test --release -p railcosim-launch --test fuzz_launch -- --nocapture`).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use railcosim_launch::{LaunchError, LaunchPlan};
use std::cell::Cell;
use std::path::Path;

/// Cases per family (arbitrary text is cheap: it gets five times as many).
const CASES: u32 = 20_000;

const FILE: &str = "fuzz.toml";

fn shipped() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch");
    let mut v: Vec<String> = std::fs::read_dir(&dir)
        .expect("launch folder")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            p.extension().is_some_and(|x| x == "toml")
                && p.file_name().is_some_and(|n| n != "Cargo.toml")
        })
        .map(|p| std::fs::read_to_string(p).expect("shipped launch file"))
        .collect();
    v.sort();
    assert!(
        v.len() >= 4,
        "shipped launch files not found in {}",
        dir.display()
    );
    v
}

#[derive(Default)]
struct Tally {
    tried: Cell<u64>,
    ok: Cell<u64>,
}

/// Parses `text` with `sets` and checks the outcome; never panics itself.
fn check(t: &Tally, text: &str, sets: &[String]) -> Result<(), TestCaseError> {
    match LaunchPlan::from_text(FILE, text, sets) {
        Ok(plan) => {
            t.ok.set(t.ok.get() + 1);
            prop_assert!(!plan.nodes.is_empty());
            let again = LaunchPlan::from_text(FILE, &plan.resolved_toml, &[]);
            prop_assert!(
                again.is_ok(),
                "resolved TOML of an accepted plan is rejected: {:?}",
                again.err()
            );
            let again = again.map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(&again.nodes, &plan.nodes);
            prop_assert_eq!(&again.launch, &plan.launch);
        }
        Err(e) => check_error(&e)?,
    }
    Ok(())
}

fn check_error(e: &LaunchError) -> Result<(), TestCaseError> {
    prop_assert_eq!(e.file.as_str(), FILE);
    prop_assert!(!e.message.trim().is_empty(), "empty message in {e:?}");
    let shown = e.to_string();
    prop_assert!(shown.starts_with(FILE), "{shown}");
    if let Some(n) = &e.node {
        prop_assert!(shown.contains(&format!("node '{n}'")), "{shown}");
    }
    Ok(())
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    })
}

fn run<S: Strategy>(
    name: &str,
    cases: u32,
    strat: S,
    f: impl Fn(S::Value) -> Result<(), TestCaseError>,
) -> u64
where
    S::Value: std::fmt::Debug,
{
    let t = Tally::default();
    let start = std::time::Instant::now();
    let r = runner(cases).run(&strat, |v| {
        t.tried.set(t.tried.get() + 1);
        f(v)
    });
    if let Err(e) = r {
        panic!("fuzz_launch ({name}): {e}");
    }
    eprintln!(
        "fuzz_launch: {name}: tried {} inputs in {:.2} s",
        t.tried.get(),
        start.elapsed().as_secs_f64()
    );
    t.tried.get()
}

/// Words the parser knows, so that random documents reach deep validation.
const KEYS: &[&str] = &[
    "run",
    "nodes",
    "kind",
    "inputs",
    "config",
    "name",
    "dt",
    "duration",
    "mode",
    "seed",
    "speed_kmh",
    "settle_s",
    "watchdog_s",
    "rt_priority",
    "catch_up_s",
    "profile",
    "amplitude",
    "wavelength",
    "fade_in",
    "t0",
    "sign",
    "model",
    "nonlinear",
    "substeps",
    "damper_mode",
    "strategy",
    "command",
    "active",
    "failsafe_after_ticks",
    "failsafe_command",
    "track",
    "plant",
    "damper",
    "controller",
    "recorder",
    "irregularity",
    "state",
    "force",
    "bump",
    "eq19",
    "random",
    "csv",
    "two-dof",
    "vehicle",
    "passive",
    "mr",
    "lockstep",
    "realtime",
    "x",
];

fn word() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => prop::sample::select(KEYS).prop_map(str::to_owned),
        1 => "[a-z_./-]{0,12}",
    ]
}

fn scalar() -> impl Strategy<Value = toml::Value> {
    prop_oneof![
        word().prop_map(toml::Value::String),
        (word(), word()).prop_map(|(a, b)| toml::Value::String(format!("{a}/{b}"))),
        any::<i64>().prop_map(toml::Value::Integer),
        (-3i64..3000).prop_map(toml::Value::Integer),
        any::<f64>().prop_map(toml::Value::Float),
        (-10.0f64..500.0).prop_map(toml::Value::Float),
        any::<bool>().prop_map(toml::Value::Boolean),
    ]
}

fn value() -> impl Strategy<Value = toml::Value> {
    scalar().prop_recursive(3, 24, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(toml::Value::Array),
            prop::collection::btree_map(word(), inner, 0..6)
                .prop_map(|m| toml::Value::Table(m.into_iter().collect())),
        ]
    })
}

/// A document shaped like a launch file: `[run]` with random values for real keys, and
/// nodes of real or random kinds with random inputs and config.
fn launch_like() -> impl Strategy<Value = String> {
    let valid_run = || {
        let mut t = toml::Table::new();
        t.insert("duration".into(), toml::Value::Float(1.0));
        t.insert("speed_kmh".into(), toml::Value::Float(36.0));
        t
    };
    let run = prop_oneof![
        prop::collection::btree_map(word(), scalar(), 0..8)
            .prop_map(|m| m.into_iter().collect::<toml::Table>()),
        prop::collection::btree_map(word(), scalar(), 0..2).prop_map(move |m| {
            let mut t = valid_run();
            t.extend(m);
            t
        }),
        Just(valid_run()),
    ];
    let node = (
        prop_oneof![3 => prop::sample::select(&KEYS[29..34]).prop_map(str::to_owned), 1 => word()],
        prop::collection::btree_map(
            prop::sample::select(&["irregularity", "state", "force", "command", "x"][..])
                .prop_map(str::to_owned),
            prop_oneof![
                prop::sample::select(
                    &[
                        "track/irregularity",
                        "plant/state",
                        "damper/force",
                        "controller/command"
                    ][..]
                )
                .prop_map(str::to_owned),
                (word(), word()).prop_map(|(a, b)| format!("{a}/{b}")),
            ],
            0..4,
        ),
        prop::collection::btree_map(word(), value(), 0..5),
        prop::collection::btree_map(word(), scalar(), 0..2),
    );
    let nodes = prop::collection::btree_map(
        prop_oneof![3 => prop::sample::select(&KEYS[29..34]).prop_map(str::to_owned), 1 => word()],
        node,
        0..6,
    );
    (run, nodes).prop_map(|(run, nodes)| {
        let mut doc = toml::Table::new();
        doc.insert("run".into(), toml::Value::Table(run));
        let mut ns = toml::Table::new();
        for (name, (kind, inputs, config, extra)) in nodes {
            let mut t = toml::Table::new();
            t.insert("kind".into(), toml::Value::String(kind));
            t.insert(
                "inputs".into(),
                toml::Value::Table(
                    inputs
                        .into_iter()
                        .map(|(k, v)| (k, toml::Value::String(v)))
                        .collect(),
                ),
            );
            t.insert(
                "config".into(),
                toml::Value::Table(config.into_iter().collect()),
            );
            t.extend(extra);
            ns.insert(name, toml::Value::Table(t));
        }
        doc.insert("nodes".into(), toml::Value::Table(ns));
        toml::to_string(&doc).unwrap_or_default()
    })
}

#[derive(Debug, Clone)]
enum Mutation {
    DropLine(usize),
    DupLine(usize),
    ReplaceValue(usize, toml::Value),
    InsertChar(usize, char),
    DeleteChar(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        2 => any::<usize>().prop_map(Mutation::DropLine),
        1 => any::<usize>().prop_map(Mutation::DupLine),
        4 => (any::<usize>(), value()).prop_map(|(i, v)| Mutation::ReplaceValue(i, v)),
        1 => (any::<usize>(), any::<char>()).prop_map(|(i, c)| Mutation::InsertChar(i, c)),
        1 => any::<usize>().prop_map(Mutation::DeleteChar),
    ]
}

fn mutate(text: &str, ms: &[Mutation]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    for m in ms {
        if lines.is_empty() {
            break;
        }
        let n = lines.len();
        match m {
            Mutation::DropLine(i) => {
                lines.remove(i % n);
            }
            Mutation::DupLine(i) => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Mutation::ReplaceValue(i, v) => {
                let l = &mut lines[i % n];
                if let Some((k, _)) = l.split_once('=') {
                    let inline = toml::Value::Array(vec![v.clone()]).to_string();
                    let inner = inline
                        .trim()
                        .trim_start_matches('[')
                        .trim_end_matches(']')
                        .trim();
                    *l = format!("{k}= {inner}");
                }
            }
            Mutation::InsertChar(i, c) => {
                let l = &mut lines[i % n];
                let at = l
                    .char_indices()
                    .map(|(j, _)| j)
                    .nth(i % (l.chars().count() + 1))
                    .unwrap_or(l.len());
                l.insert(at, *c);
            }
            Mutation::DeleteChar(i) => {
                let l = &mut lines[i % n];
                if let Some((at, _)) = l.char_indices().nth(i % (l.chars().count().max(1))) {
                    l.remove(at);
                }
            }
        }
    }
    lines.join("\n")
}

#[test]
fn arbitrary_text_never_panics() {
    let n = run("arbitrary text", 5 * CASES, any::<String>(), |s| {
        let t = Tally::default();
        check(&t, &s, &[])
    });
    assert_eq!(n, 5 * CASES as u64);
}

#[test]
fn arbitrary_toml_never_panics() {
    let strat = prop::collection::btree_map(word(), value(), 0..6).prop_map(|m| {
        let t: toml::Table = m.into_iter().collect();
        toml::to_string(&t).unwrap_or_default()
    });
    let n = run("arbitrary TOML", CASES, strat, |s| {
        let t = Tally::default();
        check(&t, &s, &[])
    });
    assert_eq!(n, CASES as u64);
}

#[test]
fn launch_shaped_toml_never_panics() {
    let ok = Tally::default();
    let n = run("launch-shaped TOML", CASES, launch_like(), |s| {
        check(&ok, &s, &[])
    });
    assert_eq!(n, CASES as u64);
    let accepted = ok.ok.get();
    eprintln!("fuzz_launch: launch-shaped TOML: {accepted} of {n} accepted");
    assert!(accepted > 0 && accepted < n, "{accepted} of {n} accepted");
}

#[test]
fn mutated_shipped_files_never_panic() {
    let files = shipped();
    let ok = Tally::default();
    let strat = (0..files.len(), prop::collection::vec(mutation(), 1..4));
    let n = run("mutated shipped files", 2 * CASES, strat, |(i, ms)| {
        check(&ok, &mutate(&files[i], &ms), &[])
    });
    assert_eq!(n, 2 * CASES as u64);
    // Some mutations are harmless (a dropped comment, a duplicated blank line): the family
    // covers both sides of validation.
    let accepted = ok.ok.get();
    eprintln!("fuzz_launch: mutated shipped files: {accepted} of {n} accepted");
    assert!(accepted > 0 && accepted < n, "{accepted} of {n} accepted");
}

#[test]
fn arbitrary_overrides_never_panic() {
    let files = shipped();
    let ok = Tally::default();
    let key = prop_oneof![
        3 => prop::sample::select(&[
            "run.duration", "speed_kmh", "run.seed", "run.dt", "run.mode", "run.watchdog_s", "settle_s",
            "track.amplitude", "track.profile", "track.fade_in", "plant.model", "damper.model",
            "damper.failsafe_after_ticks", "damper.failsafe_command", "damper.active",
            "controller.strategy", "controller.command", "recorder.settle_s",
        ][..]).prop_map(str::to_owned),
        1 => word(),
        1 => (word(), word()).prop_map(|(a, b)| format!("{a}.{b}")),
        1 => (word(), word(), word()).prop_map(|(a, b, c)| format!("{a}.{b}.{c}")),
        1 => (word(), word()).prop_map(|(a, b)| format!("nodes.{a}.config.{b}")),
        1 => "[ -~]{0,20}",
    ];
    let set = (
        key,
        prop_oneof![value().prop_map(|v| v.to_string()), "[ -~]{0,12}"],
    )
        .prop_map(|(k, v)| format!("{k}={v}"));
    let sets = prop::collection::vec(prop_oneof![9 => set, 1 => "[ -~]{0,16}"], 1..4);
    let strat = (0..files.len(), sets);
    let n = run(
        "arbitrary --set overrides",
        2 * CASES,
        strat,
        |(i, sets)| check(&ok, &files[i], &sets),
    );
    assert_eq!(n, 2 * CASES as u64);
    let accepted = ok.ok.get();
    eprintln!("fuzz_launch: arbitrary --set overrides: {accepted} of {n} accepted");
    assert!(accepted > 0 && accepted < n, "{accepted} of {n} accepted");
}
