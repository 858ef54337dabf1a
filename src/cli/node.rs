//! `railcosim node <kind> ...`: one node of a launch file as its own OS process.

use crate::run_dir;
use anyhow::{bail, Context};
use clap::Args;
use railcosim_launch::{build_node, BuildContext, LaunchPlan, NodeKind};
use railcosim_runtime::plane::PlaneSpec;
use railcosim_runtime::session::{Credentials, SessionOptions};
use railcosim_runtime::zenoh_shell::{run_node_with, Entry, ShellConfig};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Arguments of `node`.
#[derive(Debug, Args)]
pub struct NodeArgs {
    /// Node kind (checked against the launch file).
    pub kind: String,
    /// Node name in the launch file.
    #[arg(long)]
    pub name: String,
    /// Launch file (the launcher passes the resolved copy in the run folder).
    #[arg(long)]
    pub launch: PathBuf,
    /// Run id (key prefix; `[A-Za-z0-9_.-]`).
    #[arg(long, value_parser = railcosim_msgs::keys::parse_run_id)]
    pub run_id: String,
    /// Run folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Zenoh endpoints to connect to (the router).
    #[arg(long)]
    pub connect: Vec<String>,
    /// Zenoh endpoints to listen on.
    #[arg(long)]
    pub listen: Vec<String>,
    /// Zenoh session mode (`client` through the router, or `peer`).
    #[arg(long, default_value = "client")]
    pub zenoh_mode: String,
    /// Zenoh configuration file (JSON5).
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// Override a launch-file value.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// `user:password` file holding this node's Zenoh identity (user: --zenoh-user, default
    /// the node name).
    #[arg(long)]
    pub credentials: Option<PathBuf>,
    /// Zenoh user (default: the node name).
    #[arg(long, requires = "credentials")]
    pub zenoh_user: Option<String>,
    /// Read this node's `user:password` from one line on stdin (how a secure launcher
    /// hands over the per-run credentials: never on a command line or in a file).
    #[arg(long, conflicts_with = "credentials")]
    pub credentials_stdin: bool,
    /// Realtime only: join a run that is already going (a respawned controller), at the
    /// current tick, instead of waiting for the start signal.
    #[arg(long)]
    pub join: bool,
    /// Bench only: step the model once and repeat its outputs after
    /// ([`railcosim_runtime::frozen::Frozen`]), to time the run's shell and transport alone.
    #[arg(long, hide = true)]
    pub frozen: bool,
    /// Lockstep on one host: the folder of the run's shared-memory data plane (the
    /// launcher creates it and passes it when the run is on the plane, `run.data_plane`).
    #[arg(long)]
    pub plane_dir: Option<PathBuf>,
}

/// Runs the node to the end of the run.
pub fn run(a: NodeArgs) -> anyhow::Result<ExitCode> {
    let plan = LaunchPlan::load(&a.launch, &a.set)?;
    let node = plan
        .node(&a.name)
        .with_context(|| format!("{} has no node '{}'", plan.file, a.name))?;
    if node.kind.name() != a.kind {
        bail!(
            "node '{}' is a {} node, not {}",
            a.name,
            node.kind.name(),
            a.kind
        );
    }
    // Before building: a recorder's build would truncate the run's files.
    if a.join && !node.kind.spec().caps.joinable {
        bail!(
            "--join: only a {} can join a running run ('{}' is a {} node, whose state the run cannot lose)",
            NodeKind::names_with(|c| c.joinable),
            a.name,
            node.kind.name()
        );
    }
    let ctx = BuildContext {
        out_dir: a.out.clone(),
        meta: run_dir::meta(&plan, "processes"),
    };
    let mut model = build_node(&plan, node, &ctx)?;
    if a.frozen {
        model = Box::new(railcosim_runtime::frozen::Frozen::new(model));
    }
    let run = &plan.launch.run;
    let cfg = ShellConfig {
        run_id: a.run_id.clone(),
        node_name: a.name.clone(),
        sender: node.sender(),
        mode: run.mode,
        clock: plan.clock(),
        inputs: node.inputs.clone(),
        watchdog: Duration::from_secs_f64(run.watchdog_s),
        start_timeout: Duration::from_secs(120),
        pace: plan.pace_source(&a.name).map(|(n, k)| (n, k, 64)),
        subscribe_events: node.kind.spec().caps.events,
        serves_summary: node.kind.spec().caps.summary,
        rt_priority: run.rt_priority,
        linger: node.config.linger(),
        catch_up: railcosim_runtime::shell::pace::control_catch_up_ticks(run.catch_up_s, run.dt),
        plane: a.plane_dir.clone().map(|dir| PlaneSpec {
            dir,
            rings: plan.plane_rings(),
        }),
    };
    let (auth, peer_users) = match &a.credentials {
        Some(f) => {
            let user = a.zenoh_user.as_deref().unwrap_or(&a.name);
            (Some(Credentials::from_file(f, user)?), None)
        }
        None if a.credentials_stdin => {
            let s = crate::secure::read_stdin_secrets(&a.name)?;
            let peers = (!s.peers.trim().is_empty())
                .then(|| crate::secure::PeerUsers::write(&s.peers))
                .transpose()?;
            (Some(s.credentials), peers)
        }
        None => (None, None),
    };
    let mut opts = SessionOptions {
        config_file: a.zenoh_config.clone(),
        mode: a.zenoh_mode.clone(),
        listen: a.listen.clone(),
        connect: a.connect.clone(),
        auth,
        ..Default::default()
    };
    if let Some(p) = &peer_users {
        opts.overrides.push(p.setting()?);
    }
    if a.zenoh_mode == "peer" {
        crate::launcher::peer_session(&mut opts, &a.listen);
    }
    let session = opts.open()?;
    drop(peer_users);
    let entry = if a.join {
        Entry::Join
    } else {
        Entry::FromStart
    };
    let report = run_node_with(&session, model, &cfg, entry);
    let _ = session.close().wait_compat();
    if report.ok {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("node '{}': {}", a.name, report.error.unwrap_or_default());
        Ok(ExitCode::FAILURE)
    }
}

trait WaitCompat {
    fn wait_compat(self) -> zenoh::Result<()>;
}

impl<T: zenoh::Wait<To = zenoh::Result<()>>> WaitCompat for T {
    fn wait_compat(self) -> zenoh::Result<()> {
        self.wait()
    }
}
