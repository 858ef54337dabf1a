//! `railcosim`: real-time co-simulation of a rail vehicle with MR dampers over Zenoh.

/// `println!` for the whole binary (it shadows std's in every module below): a closed
/// stdout (EPIPE, `railcosim launch ... | head`) ends the printing quietly instead of
/// panicking; the command goes on and its files are complete (see [`stdout`]).
macro_rules! println {
    () => {
        $crate::stdout::write(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::stdout::write(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` with the same EPIPE handling as [`println!`].
macro_rules! print {
    ($($arg:tt)*) => {
        $crate::stdout::write(format_args!($($arg)*))
    };
}

mod agreement;
#[cfg(test)]
mod alloc_probe;
mod baseline;
mod cli;
mod compare;
mod inprocess;
mod launcher;
mod local_link;
mod progress;
mod realtime_figures;
mod run_dir;
mod secure;
mod stdout;

use clap::Parser;

/// The default log filter (`RAILCOSIM_LOG` replaces it). Zenoh 1.10.2's Unix-socket link
/// warns on every connection it opens (a client socket has no path of its own, which is
/// normal): that module is held to errors; a link that really fails still shows in Zenoh's
/// own "Unable to connect" warning.
const DEFAULT_LOG: &str = "warn,zenoh_link_unixsock_stream::unicast=error";

fn main() -> std::process::ExitCode {
    let args = cli::Cli::parse();
    let filter = tracing_subscriber::EnvFilter::try_from_env("RAILCOSIM_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(DEFAULT_LOG));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .init();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", chain_text(&e));
            std::process::ExitCode::FAILURE
        }
    }
}

/// `e` and its causes joined by ": ", as `{:#}` prints them, but a cause whose text already
/// ends the message is not repeated: many of our errors name their source in their own
/// text and also give it as `source()` ("cannot read a.csv: stream did not contain valid
/// UTF-8" had printed the cause twice).
fn chain_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain().map(ToString::to_string) {
        if text.is_empty() {
            text = cause;
        } else if !text.ends_with(&cause) {
            text = format!("{text}: {cause}");
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::chain_text;

    #[derive(Debug, thiserror::Error)]
    #[error("cannot read a.csv: {source}")]
    struct Named {
        #[source]
        source: std::io::Error,
    }

    #[test]
    fn a_cause_already_in_the_message_is_not_repeated() {
        let io = || std::io::Error::new(std::io::ErrorKind::InvalidData, "not UTF-8");
        let e = anyhow::Error::new(Named { source: io() });
        assert_eq!(chain_text(&e), "cannot read a.csv: not UTF-8");
        // A cause the message does not name is still printed, after a context.
        let e = anyhow::Error::new(io()).context("--file a.csv");
        assert_eq!(chain_text(&e), "--file a.csv: not UTF-8");
        let e = anyhow::Error::new(Named { source: io() }).context("ride-index");
        assert_eq!(chain_text(&e), "ride-index: cannot read a.csv: not UTF-8");
    }
}
