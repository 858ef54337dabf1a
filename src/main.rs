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

mod baseline;
mod cli;
mod compare;
mod inprocess;
mod launcher;
mod local_link;
mod progress;
mod run_dir;
mod secure;
mod stdout;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = cli::Cli::parse();
    let filter = tracing_subscriber::EnvFilter::try_from_env("RAILCOSIM_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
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
