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
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
