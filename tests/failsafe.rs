//! Losing the controller: kill -9 of the controller process mid-run. The MR damper node
//! falls back to its fail-safe command (Sa-L, 0.25 A) within 5 ticks in lockstep (the token's
//! loss) and, in realtime, by one of its two mechanisms (token loss, or N + 1 ticks without a
//! fresh command: no wall-clock bound, which would measure the host's load); the recorder shows
//! the interval, and the run completes.

mod common;
use common::*;
use std::process::{Command, Stdio};

/// Runs quarter-bump with the MR damper in `mode` on `plane` (`run.data_plane`), kills
/// the controller once the run is stepping, and returns (summary, csv text).
fn run_and_kill_controller(mode: &str, plane: &str, duration: f64) -> (serde_json::Value, String) {
    let dir = scratch(&format!("failsafe-{mode}-{plane}"));
    let out = dir.join("run");
    let child = Command::new(bin())
        .args([
            "launch",
            shipped("quarter-bump.toml").to_str().unwrap(),
            "--quiet",
            "--json",
            "--out",
            out.to_str().unwrap(),
        ])
        .args([
            "--set",
            "damper.model=mr",
            "--set",
            "controller.command=0.5",
        ])
        .args([
            "--set",
            &format!("run.mode={mode}"),
            "--set",
            &format!("run.duration={duration}"),
            "--set",
            &format!("run.data_plane={plane}"),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = pid_of(&out, "controller");
    // Stepping: at least one flushed block (1000 ticks) in the CSV.
    wait_csv_bytes(&out, 200_000);
    signal(pid, "-9");
    let o = child.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "the run must complete without its controller: {}",
        text(&o)
    );
    assert!(
        text(&o).contains("controller 'controller'"),
        "the loss is reported: {}",
        text(&o)
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    (
        summary,
        std::fs::read_to_string(out.join("timeseries.csv")).unwrap(),
    )
}

/// Last tick with a fresh controller command before the first fail-safe tick, from the CSV.
fn last_command_tick(csv: &str, before: u64) -> u64 {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (tick, present) = (col("tick"), col("present"));
    let mut last = 0;
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let t: u64 = f[tick].parse().unwrap();
        let p: u8 = f[present].parse().unwrap();
        // present bit 4: the controller's command stamped for this tick arrived in time.
        if t < before && p & 4 != 0 {
            last = t;
        }
    }
    last
}

/// How the fail-safe's timing is checked.
enum Timing {
    /// Lockstep: the recorder sees every tick, so the interval starts at most this many
    /// ticks after the last command in the time series.
    TicksAfterLastCommand(u64),
    /// Realtime: the recorder's own view of commands depends on the host's scheduling, so
    /// the damper's own event is checked: the fail-safe engaged by one of its two
    /// mechanisms (the controller's token disappeared, or exactly N + 1 ticks without a
    /// fresh command, N the default `failsafe_after_ticks`), never by a clock.
    ByMechanism,
}

fn check(summary: &serde_json::Value, csv: &str, timing: Timing) {
    let fs = summary["failsafe"].as_array().expect("failsafe intervals");
    // The last interval is the controller's loss (a loaded machine may add short realtime
    // ones before it, which the recorder reports too).
    let last_iv = fs.last().expect("a fail-safe interval");
    let from = last_iv["from_tick"].as_u64().unwrap();
    let to = last_iv["to_tick"].as_u64().unwrap();
    assert_eq!(
        to,
        summary["ticks_recorded"].as_u64().unwrap(),
        "fail-safe lasts to the end"
    );
    let events = summary["events"].as_array().unwrap();
    let enters: Vec<&serde_json::Value> = events
        .iter()
        .filter(|e| e["kind"] == "fail-safe-enter")
        .collect();
    let last_enter = enters.last().expect("a fail-safe-enter event");
    match timing {
        Timing::TicksAfterLastCommand(max_ticks) => {
            let last = last_command_tick(csv, from);
            eprintln!(
                "last command at tick {last}, fail-safe from tick {from}: {} ticks",
                from - last
            );
            assert!(
                from > last && from - last <= max_ticks,
                "fail-safe {} ticks after the last command",
                from - last
            );
        }
        Timing::ByMechanism => {
            let reason = last_enter["reason"].as_str().unwrap_or_default();
            eprintln!("fail-safe from tick {from}: {reason}");
            assert!(
                reason.contains("liveliness token disappeared")
                    || reason.contains(&format!(
                        "for {} ticks",
                        railcosim_damper::DEFAULT_FAILSAFE_AFTER_TICKS + 1
                    )),
                "fail-safe engaged by neither mechanism: {last_enter}"
            );
        }
    }
    // The applied command switches from the controller's 0.5 to the fail-safe 0.25 A, and
    // stays there on every recorded row after the interval opened.
    let tick_col = csv
        .lines()
        .next()
        .and_then(|h| h.split(',').position(|c| c == "tick"))
        .expect("a tick column");
    let after: Vec<&str> = csv
        .lines()
        .skip(1)
        .filter(|l| {
            l.split(',')
                .nth(tick_col)
                .and_then(|t| t.parse::<u64>().ok())
                .is_some_and(|t| t > from)
        })
        .collect();
    assert!(
        !after.is_empty(),
        "rows after the fail-safe opened at {from}"
    );
    if let Some(row) = after.iter().find(|l| !l.contains(",0.08333333333333333,")) {
        panic!("fail-safe command not applied after tick {from}: {row}");
    }
    // The recorder reports the controller's command gap.
    let gaps = summary["gaps"]["command"].as_array().unwrap();
    assert!(!gaps.is_empty(), "command gap recorded");
}

#[test]
fn lockstep_fails_safe_within_n_ticks() {
    let (summary, csv) = run_and_kill_controller("lockstep", "zenoh", 12.0);
    check(&summary, &csv, Timing::TicksAfterLastCommand(5));
}

#[test]
fn lockstep_on_the_shared_memory_plane_fails_safe_within_n_ticks() {
    // The plant's state ring, which the dead controller no longer reads, must not hold
    // the run: its writer stops waiting for a reader whose token is gone.
    let (summary, csv) = run_and_kill_controller("lockstep", "shared-memory", 12.0);
    check(&summary, &csv, Timing::TicksAfterLastCommand(5));
}

#[test]
fn realtime_fails_safe_by_its_mechanism() {
    let (summary, csv) = run_and_kill_controller("realtime", "zenoh", 8.0);
    check(&summary, &csv, Timing::ByMechanism);
}

#[test]
fn realtime_on_the_shared_memory_plane_fails_safe_by_its_mechanism() {
    // The dead controller's read position no longer holds the plant's state ring: a
    // realtime writer never waits, and detaches a reader whose token is gone.
    let (summary, csv) = run_and_kill_controller("realtime", "shared-memory", 8.0);
    check(&summary, &csv, Timing::ByMechanism);
}
