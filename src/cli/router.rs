//! `railcosim router`: a Zenoh router (what `zenohd` runs), one per host of a multi-host run.
//!
//! ```text
//! railcosim router --listen tcp/10.0.0.1:7447 --connect tcp/10.0.0.2:7447 \
//!     --config launch/hosts/router.json5
//! ```
//!
//! Nodes and launchers on the host join it with `--connect tcp/127.0.0.1:7447` (or the host
//! address); routers connected to each other carry the run between hosts and reconnect by
//! themselves after a cut. The config file (JSON5, Zenoh's format) holds everything else:
//! lease, congestion bounds, `usrpwd` dictionary, `access_control` rules.

use anyhow::Context;
use clap::Args;
use railcosim_runtime::session::{parse_cfg, Credentials, LinkTuning, SessionOptions};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `router`.
#[derive(Debug, Args)]
pub struct RouterArgs {
    /// Endpoints to listen on (e.g. `tcp/10.0.0.1:7447`); default: the config file's, else
    /// Zenoh's `tcp/[::]:7447`.
    #[arg(long)]
    pub listen: Vec<String>,
    /// Other routers to connect to (retried until they answer, and again after a cut).
    #[arg(long)]
    pub connect: Vec<String>,
    /// Zenoh configuration file (JSON5): lease, ACL, authentication, ...
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// A further setting `KEY:VALUE` (VALUE in JSON5), applied after the file, as zenohd's
    /// `--cfg` (e.g. `transport/link/tx/lease:1000`).
    #[arg(long = "cfg", value_name = "KEY:VALUE", value_parser = parse_cfg)]
    pub cfg: Vec<(String, String)>,
    /// Transport lease [ms]: links to this router are declared dead after that long
    /// without traffic (default: the file's, else 1000).
    #[arg(long)]
    pub lease_ms: Option<u64>,
    /// Longest wait for queue space before a `Block` message closes a link [us] (Zenoh
    /// default 5 s; bound it in realtime runs so a cut link cannot hold the router).
    #[arg(long)]
    pub wait_before_close_us: Option<u64>,
    /// Longest wait for queue space before a `Drop` message is dropped [us] (Zenoh default
    /// 1000).
    #[arg(long)]
    pub wait_before_drop_us: Option<u64>,
    /// User/password file (`user:password` lines): the users allowed to connect here
    /// (Zenoh's `usrpwd` dictionary).
    #[arg(long)]
    pub dictionary: Option<PathBuf>,
    /// Identity this router presents to the routers it connects to (looked up in
    /// `--credentials`).
    #[arg(long, requires = "credentials")]
    pub user: Option<String>,
    /// File holding this router's own `user:password` (default user: `router`).
    #[arg(long)]
    pub credentials: Option<PathBuf>,
}

/// Runs the router until SIGINT or SIGTERM.
pub fn run(a: RouterArgs) -> anyhow::Result<ExitCode> {
    let auth = match &a.credentials {
        Some(f) => Some(Credentials::from_file(
            f,
            a.user.as_deref().unwrap_or("router"),
        )?),
        None => None,
    };
    let mut overrides = Vec::new();
    if let Some(d) = &a.dictionary {
        let path = d
            .canonicalize()
            .with_context(|| format!("dictionary file {}", d.display()))?;
        overrides.push((
            "transport/auth/usrpwd/dictionary_file".to_owned(),
            serde_json::to_string(&path.display().to_string())?,
        ));
    }
    overrides.extend(a.cfg.iter().cloned());
    let opts = SessionOptions {
        config_file: a.config.clone(),
        mode: "router".into(),
        listen: a.listen.clone(),
        connect: a.connect.clone(),
        link: LinkTuning {
            lease_ms: a.lease_ms,
            keep_alive: None,
            wait_before_drop_us: a.wait_before_drop_us,
            wait_before_close_us: a.wait_before_close_us,
            queue_data: None,
        },
        auth,
        overrides,
    };
    let config = opts.to_config()?;
    let lease = config
        .get_json("transport/link/tx/lease")
        .unwrap_or_default();
    let session = opts.open()?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the signal handler")?;
    // One line on stdout when the router is up: scripts and tests wait for it.
    let mut out = std::io::stdout();
    writeln!(
        out,
        "router {} ready: listen {:?}, connect {:?}, lease {lease} ms",
        session.zid(),
        a.listen,
        a.connect
    )?;
    out.flush()?;
    let why = rt.block_on(async {
        let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())?;
        tokio::select! {
            r = tokio::signal::ctrl_c() => r.map(|_| "SIGINT"),
            _ = term.recv() => Ok("SIGTERM"),
        }
    })?;
    tracing::info!("router stopping on {why}");
    if let Err(e) = zenoh::Wait::wait(session.close()) {
        tracing::warn!("closing the router session: {e}");
    }
    Ok(ExitCode::SUCCESS)
}
