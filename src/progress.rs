//! Progress on stderr, one module for every command (`launch`, `launch --in-process`,
//! `study`).
//!
//! On a terminal it is an [`indicatif`] bar redrawn in place. When stderr is not a terminal
//! (a log file, a pipe, CI) indicatif draws nothing, and this module writes one plain line
//! at most every [`PLAIN_EVERY`] and one when the work ends: no carriage returns, no
//! repeated fragments.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Shortest interval between two plain lines when stderr is not a terminal.
pub const PLAIN_EVERY: Duration = Duration::from_secs(10);

/// A progress display of `total` steps (ticks or cases).
pub struct Progress {
    label: String,
    total: u64,
    bar: Option<ProgressBar>,
    plain: Option<Mutex<Plain>>,
}

struct Plain {
    last: Instant,
    pos: u64,
    msg: String,
}

impl Progress {
    /// A display labelled `label` (`in-process`, `processes`, `study`) of `total` `unit`s;
    /// `show = false` draws nothing at all.
    pub fn new(label: &str, total: u64, unit: &str, show: bool) -> Self {
        let tty = std::io::stderr().is_terminal();
        let bar = (show && tty).then(|| {
            let b = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            let template = format!(
                "  {label}: [{{bar:24}}] {{pos}}/{{len}} {unit} ({{percent}} %) {{elapsed}} {{msg}}"
            );
            if let Ok(style) = ProgressStyle::with_template(&template) {
                b.set_style(style.progress_chars("#>-"));
            }
            b
        });
        let plain = (show && !tty).then(|| {
            Mutex::new(Plain {
                last: Instant::now(),
                pos: 0,
                msg: String::new(),
            })
        });
        Self {
            label: label.to_owned(),
            total,
            bar,
            plain,
        }
    }

    /// Sets the position.
    pub fn set(&self, pos: u64) {
        if let Some(b) = &self.bar {
            b.set_position(pos);
        }
        self.plain_update(|p| p.pos = pos);
    }

    /// Advances by one, with `msg` as the latest news.
    pub fn step(&self, msg: &str) {
        if let Some(b) = &self.bar {
            b.inc(1);
            b.set_message(msg.to_owned());
        }
        self.plain_update(|p| {
            p.pos += 1;
            p.msg = msg.to_owned();
        });
    }

    /// Ends the display (a terminal bar stays on its line; a plain display writes its last
    /// line).
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish();
        }
        if let Some(p) = self.plain.as_ref().and_then(|m| m.lock().ok()) {
            self.write_plain(&p);
        }
    }

    fn plain_update(&self, f: impl FnOnce(&mut Plain)) {
        let Some(mut p) = self.plain.as_ref().and_then(|m| m.lock().ok()) else {
            return;
        };
        f(&mut p);
        if p.last.elapsed() >= PLAIN_EVERY {
            p.last = Instant::now();
            self.write_plain(&p);
        }
    }

    fn write_plain(&self, p: &Plain) {
        let pct = 100.0 * p.pos as f64 / self.total.max(1) as f64;
        let sep = if p.msg.is_empty() { "" } else { " " };
        let _ = writeln!(
            std::io::stderr(),
            "  {}: {}/{} ({pct:.1} %){sep}{}",
            self.label,
            p.pos,
            self.total,
            p.msg
        );
    }
}
