//! `railcosim foxglove`: a live view of a running co-simulation in Foxglove.
//!
//! The command joins the run's Zenoh session as a router client with monitor rights (the
//! run's `<out>/access/monitor.json5` with `--config` for a default, secure run; or
//! `--connect <router>` for a run started with `launch --connect <router> --run-id <id>`),
//! subscribes to the plant's `state`, the damper's `force` and the recorder's windowed
//! `indices` of that run, and serves them with the Foxglove SDK's WebSocket server (the
//! `foxglove` crate, MIT; subprotocol `foxglove.sdk.v1`) as JSON channels with JSON
//! schemas ([`channels`]). Open it in Foxglove with *Open connection* -> *Foxglove
//! WebSocket* -> `ws://localhost:8765`. A client may join, leave and join again at any time
//! while the run goes on; it gets what arrives from then on.
//!
//! - The 1 kHz state and force are forwarded every `--every` ticks (default 10: 100 Hz,
//!   more than a plot shows and little enough for a browser); the active controller when it
//!   changes and once a simulated second; the indices as the recorder publishes them (once
//!   a simulated second, after the settling time and the first window).
//! - **Log time = simulated time** (nanoseconds of the run's `t` counted from the Unix
//!   epoch), so Foxglove's timeline and plots read the run's seconds, in lockstep as in
//!   realtime; each message also carries its `tick` and `t` [s].
//! - A sample that does not decode (wrong kind, version, length, NaN, not a live window) is
//!   counted per channel and logged (the first, then every 1000th), never forwarded; the
//!   counts are printed at exit.
//! - **End of run:** when the recorder's final summary arrives, or every node's liveliness
//!   token that was seen has gone (a run that died), the server says so in its log and to
//!   its clients (a Foxglove status message), and exits with success after one second.
//!   Ctrl-C or SIGTERM end it earlier. Nothing is kept to serve after the end: the run's
//!   `run.mcap` is the record to open afterwards.

mod channels;
mod forward;

use anyhow::Context;
use clap::Args;
use forward::{End, Forwarder};
use foxglove::websocket::Status;
use foxglove::WebSocketServer;
use railcosim_msgs::keys;
use railcosim_runtime::session::SessionOptions;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::mpsc;
use std::time::Duration;

/// Arguments of `foxglove`.
#[derive(Debug, Args)]
pub struct FoxgloveArgs {
    /// Run id to view (the launcher's `--run-id`).
    #[arg(long)]
    pub run: String,
    /// Zenoh endpoint of the run's router (a run started with `launch --connect`).
    #[arg(long, default_value = "tcp/127.0.0.1:7447", conflicts_with = "config")]
    pub connect: String,
    /// Zenoh client config of a secure run: its `<out>/access/monitor.json5` (or another
    /// monitor identity's file).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Address the WebSocket server binds.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// WebSocket port (Foxglove's default 8765; 0 picks a free one, printed at start).
    #[arg(long, default_value_t = 8765)]
    pub port: u16,
    /// Forward every n-th tick of the 1 kHz state and force.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..))]
    pub every: u64,
    /// Tick length [s] used for the force's time until a plant state gave the run's own.
    #[arg(long, default_value_t = 1e-3)]
    pub dt: f64,
}

/// Runs the bridge until the run ends or the command is interrupted.
pub fn run(a: FoxgloveArgs) -> anyhow::Result<ExitCode> {
    if !keys::valid_run_id(&a.run) {
        anyhow::bail!("--run {:?} is not a valid run id", a.run);
    }
    if !(a.dt.is_finite() && a.dt > 0.0) {
        anyhow::bail!("--dt {} must be a finite time > 0 s", a.dt);
    }
    let server = WebSocketServer::new()
        .name(format!("railcosim {}", a.run))
        .bind(a.host.clone(), a.port)
        .start_blocking()
        .with_context(|| format!("starting the Foxglove server on {}:{}", a.host, a.port))?;
    let opts = SessionOptions {
        config_file: a.config.clone(),
        mode: "client".into(),
        connect: if a.config.is_some() {
            vec![]
        } else {
            vec![a.connect.clone()]
        },
        ..Default::default()
    };
    let session = opts.open().context("joining the run's Zenoh session")?;
    let (end_tx, end_rx) = mpsc::channel();
    let fwd = Forwarder::new(a.every, a.dt)?;
    let _subs = fwd.subscribe(&session, &a.run, end_tx.clone())?;
    on_signal(end_tx)?;
    // The line a script waits for: the server is up and subscribed.
    eprintln!(
        "foxglove: serving run {} on ws://{}:{} (in Foxglove: Open connection -> Foxglove WebSocket)",
        a.run,
        a.host,
        server.port()
    );
    let end = end_rx.recv().unwrap_or(End::Signal);
    let said = match &end {
        End::Summary(tick) => format!("run {} ended (final summary at tick {tick})", a.run),
        End::NodesGone => format!("run {} ended (every node left without a summary)", a.run),
        End::Signal => format!("interrupted while serving run {}", a.run),
    };
    eprintln!("foxglove: {said}; {}", fwd.counts());
    if !matches!(end, End::Signal) {
        server.publish_status(Status::info(said));
        std::thread::sleep(Duration::from_secs(1));
    }
    drop(_subs);
    server.stop().wait_blocking();
    let _ = session.close();
    Ok(ExitCode::SUCCESS)
}

/// Sends [`End::Signal`] on Ctrl-C or SIGTERM (a thread with its own small runtime).
fn on_signal(tx: mpsc::Sender<End>) -> anyhow::Result<()> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("signal runtime")?;
    std::thread::Builder::new()
        .name("foxglove-signal".into())
        .spawn(move || {
            rt.block_on(async {
                let term = async {
                    use tokio::signal::unix::{signal, SignalKind};
                    match signal(SignalKind::terminate()) {
                        Ok(mut s) => {
                            s.recv().await;
                        }
                        Err(_) => std::future::pending::<()>().await,
                    }
                };
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = term => {}
                }
            });
            let _ = tx.send(End::Signal);
        })
        .context("signal thread")?;
    Ok(())
}
