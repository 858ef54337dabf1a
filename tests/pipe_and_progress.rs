//! What a user sees on the terminal's edges: `railcosim launch ... | head` (stdout closed
//! early) ends quietly with complete files, and progress written to a file (stderr not a
//! terminal) is plain lines without carriage returns or repeated fragments
//! (`src/stdout.rs`, `src/progress.rs`).

mod common;
use common::*;
use std::process::{Command, Stdio};

fn args(out: &std::path::Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = vec![
        "launch".into(),
        shipped("vehicle-mr.toml").display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--set".into(),
        "run.duration=8".into(),
    ];
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

#[test]
fn a_pipe_closed_early_ends_quietly_with_complete_files() {
    for extra in [&["--in-process"][..], &[][..]] {
        let out = scratch("pipe");
        let mut child = Command::new(bin())
            .args(args(&out, extra))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reader goes away before the first line is printed.
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{extra:?}: {err}");
        assert!(!err.contains("panicked"), "{extra:?}: {err}");
        assert!(!err.contains("Broken pipe"), "{extra:?}: {err}");
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(s["complete"], true, "{extra:?}");
        assert_eq!(s["ticks_recorded"], 8000, "{extra:?}");
        assert_eq!(s["baseline"]["baseline"], "passive", "{extra:?}");
    }
}

#[test]
fn progress_to_a_file_has_no_repeated_fragments() {
    for extra in [&["--in-process"][..], &[][..]] {
        let out = scratch("progress");
        let log = out.join("stderr.txt");
        let o = Command::new(bin())
            .args(args(&out.join("run"), extra))
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).unwrap())
            .status()
            .unwrap();
        assert!(o.success(), "{extra:?}");
        let text = std::fs::read_to_string(&log).unwrap();
        assert!(!text.contains('\r'), "{extra:?}: {text:?}");
        assert!(!text.contains('\x1b'), "{extra:?}: {text:?}");
        let lines: Vec<&str> = text.lines().collect();
        let mut unique = lines.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), lines.len(), "{extra:?}: {text}");
        // The last progress line reports the whole run.
        assert!(text.contains("8000/8000 (100.0 %)"), "{extra:?}: {text}");
    }
}
