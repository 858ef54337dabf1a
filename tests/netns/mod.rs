//! Three "hosts" on one machine: Linux network namespaces joined by veth pairs, each with
//! its own router (`railcosim router`, or the upstream `zenohd`: [`router::RouterBin`]),
//! made and removed by the test (removal in `Drop`, so also after a failed assertion). Traffic stays inside the namespaces: the veth ends live only
//! there (10.77.1.0/24 between A and B, 10.77.2.0/24 between A and C) and each namespace
//! has its own loopback. A is the hub: B's and C's routers connect to A's.
//!
//! Where namespaces cannot be made (not root, no iproute2) [`Hosts::create`] prints why
//! the test is skipped and returns `None`.
#![allow(dead_code)]

pub mod certs;
pub mod router;

use router::{RouterBin, RouterSetup};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Router endpoint every node and launcher of a host joins (inside its namespace).
pub const LOCAL_ROUTER: &str = "tcp/127.0.0.1:7447";

/// Host names used in messages, by index.
pub const HOST: [&str; 3] = ["A", "B", "C"];

/// The nodes each host's launcher starts ([`Hosts::launch_all`]): A the plant, track and
/// damper (the leader), B the controller, C the recorder.
pub const SHARES: [&str; 3] = ["plant,track,damper", "controller", "recorder"];

/// Runs `ip` with `args`.
fn ip(args: &[&str]) -> Result<(), String> {
    let o = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("cannot run ip: {e}"))?;
    if o.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&o.stderr).trim()
        ))
    }
}

/// Three namespaces, their links and routers, and every process started in them.
pub struct Hosts {
    /// Namespace names, A, B, C.
    pub ns: [String; 3],
    /// Veth end inside each of B and C (the link to A), by host index (A has none).
    link: [String; 3],
    children: Vec<(String, Child)>,
    /// Folder for router logs.
    pub dir: PathBuf,
}

impl Hosts {
    /// Makes the namespaces and links and starts a `railcosim router` in each with the
    /// shipped `launch/hosts/router.json5`; `None` (after printing why) where namespaces
    /// cannot be made.
    pub fn create(tag: &str, dir: &Path) -> Option<Hosts> {
        Self::create_on(tag, dir, &RouterBin::Railcosim)
    }

    /// [`Hosts::create`] with `bin` as every host's router.
    pub fn create_on(tag: &str, dir: &Path, bin: &RouterBin) -> Option<Hosts> {
        Self::create_with(
            tag,
            dir,
            bin,
            |_, _| RouterSetup::new(Self::router_config()),
        )
    }

    /// [`Hosts::create`] with `bin` as the router and each host's router set up by
    /// `router(host, uplink)`, `uplink` being the host's interface towards A (empty for A).
    pub fn create_with(
        tag: &str,
        dir: &Path,
        bin: &RouterBin,
        router: impl Fn(usize, &str) -> RouterSetup,
    ) -> Option<Hosts> {
        let p = format!("r{}{}", std::process::id() % 1_000_000, tag);
        let ns = [format!("{p}a"), format!("{p}b"), format!("{p}c")];
        let mut h = Hosts {
            ns: ns.clone(),
            link: [String::new(), format!("{p}ba"), format!("{p}ca")],
            children: Vec::new(),
            dir: dir.to_path_buf(),
        };
        if let Err(e) = ip(&["netns", "add", &ns[0]]) {
            // Straight to the process's stderr: the test harness captures `eprintln!` of a
            // passing test, and a skip must show in the test output.
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED: this test needs network namespaces (root and iproute2) to model three hosts, \
                 and they cannot be created here: {e}"
            );
            return None;
        }
        if let Err(e) = h.build(&p) {
            panic!("setting up the namespaces failed: {e}");
        }
        for i in 0..3 {
            let setup = router(i, &h.link[i]);
            h.start_router(i, bin, &setup);
        }
        Some(h)
    }

    fn build(&self, p: &str) -> Result<(), String> {
        let [a, b, c] = &self.ns;
        ip(&["netns", "add", b])?;
        ip(&["netns", "add", c])?;
        for n in &self.ns {
            ip(&["-n", n, "link", "set", "lo", "up"])?;
        }
        // Both ends are created directly inside the namespaces: nothing appears in the
        // machine's own namespace.
        let (ab, ba, ac, ca) = (
            format!("{p}ab"),
            format!("{p}ba"),
            format!("{p}ac"),
            format!("{p}ca"),
        );
        ip(&[
            "-n", a, "link", "add", &ab, "type", "veth", "peer", "name", &ba, "netns", b,
        ])?;
        ip(&[
            "-n", a, "link", "add", &ac, "type", "veth", "peer", "name", &ca, "netns", c,
        ])?;
        ip(&["-n", a, "addr", "add", "10.77.1.1/24", "dev", &ab])?;
        ip(&["-n", b, "addr", "add", "10.77.1.2/24", "dev", &ba])?;
        ip(&["-n", a, "addr", "add", "10.77.2.1/24", "dev", &ac])?;
        ip(&["-n", c, "addr", "add", "10.77.2.2/24", "dev", &ca])?;
        for (n, l) in [(a, &ab), (a, &ac), (b, &ba), (c, &ca)] {
            ip(&["-n", n, "link", "set", l, "up"])?;
        }
        Ok(())
    }

    /// The shipped router configuration.
    pub fn router_config() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("launch/hosts/router.json5")
    }

    /// Starts host `i`'s router: every host listens on [`LOCAL_ROUTER`]; A also on its two
    /// links, B and C connect to A (with `setup.proto`).
    fn start_router(&mut self, i: usize, bin: &RouterBin, setup: &RouterSetup) {
        let p = setup.proto;
        let mut listen = vec![LOCAL_ROUTER.to_owned()];
        let mut connect = Vec::new();
        match i {
            0 => listen.extend([format!("{p}/10.77.1.1:7447"), format!("{p}/10.77.2.1:7447")]),
            _ => connect.push(format!("{p}/10.77.{i}.1:7447")),
        }
        let log = self.dir.join(format!("router-{}.log", HOST[i]));
        let log_file = std::fs::File::create(&log).expect("router log");
        let cmd = bin.command(setup, &listen, &connect);
        let mut netns = Command::new("ip");
        netns
            .args(["netns", "exec", &self.ns[i]])
            .arg(cmd.get_program())
            .args(cmd.get_args())
            .stderr(log_file.try_clone().expect("router log"));
        if let Some(d) = cmd.get_current_dir() {
            netns.current_dir(d);
        }
        let ready = match bin {
            RouterBin::Railcosim => {
                let mut child = netns
                    .stdout(Stdio::piped())
                    .spawn()
                    .expect("starting a router");
                // Wait for its "ready" line.
                let out = child.stdout.take().expect("router stdout");
                let mut line = String::new();
                let n = BufReader::new(out).read_line(&mut line).unwrap_or(0);
                (n > 0 && line.contains("ready"), child)
            }
            // zenohd logs to stdout and says nothing when it is up: wait until its local
            // endpoint accepts a connection (or it exits, e.g. on a refused config).
            RouterBin::Zenohd(_) => {
                let mut child = netns.stdout(log_file).spawn().expect("starting zenohd");
                (self.wait_listening(i, &mut child), child)
            }
        };
        assert!(
            ready.0,
            "{} of host {} did not start: {}",
            bin.name(),
            HOST[i],
            std::fs::read_to_string(&log).unwrap_or_default()
        );
        self.children.push((format!("router-{}", HOST[i]), ready.1));
    }

    /// Whether host `i`'s [`LOCAL_ROUTER`] accepts a TCP connection within 20 s while
    /// `child` runs.
    fn wait_listening(&self, i: usize, child: &mut Child) -> bool {
        let probe = ": </dev/tcp/127.0.0.1/7447";
        let deadline = Instant::now() + Duration::from_secs(20);
        while Instant::now() < deadline {
            if !matches!(child.try_wait(), Ok(None)) {
                return false;
            }
            if self.exec(i, &["bash", "-c", probe]).status.success() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        false
    }

    /// `railcosim <args>` inside host `i`, stdout to `<dir>/<name>.out`, stderr to
    /// `<dir>/<name>.err`; returns its index for [`Hosts::wait`].
    pub fn spawn(&mut self, i: usize, name: &str, args: &[String]) -> usize {
        self.spawn_in(i, name, args, None)
    }

    /// [`Hosts::spawn`] in the working folder `cwd` (relative paths of a Zenoh config,
    /// such as certificates, resolve from there).
    pub fn spawn_in(&mut self, i: usize, name: &str, args: &[String], cwd: Option<&Path>) -> usize {
        let mut cmd = Command::new(crate::common::bin());
        cmd.args(args);
        if let Some(d) = cwd {
            cmd.current_dir(d);
        }
        self.spawn_cmd(i, name, &cmd)
    }

    /// `cmd` (program, arguments, environment, working folder) inside host `i`, output as
    /// [`Hosts::spawn`]'s; returns its index for [`Hosts::wait`].
    pub fn spawn_cmd(&mut self, i: usize, name: &str, cmd: &Command) -> usize {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.ns[i]])
            .arg(cmd.get_program())
            .args(cmd.get_args())
            .stdout(std::fs::File::create(self.dir.join(format!("{name}.out"))).expect("out file"))
            .stderr(std::fs::File::create(self.dir.join(format!("{name}.err"))).expect("err file"));
        for (k, v) in cmd.get_envs() {
            match v {
                Some(v) => c.env(k, v),
                None => c.env_remove(k),
            };
        }
        if let Some(d) = cmd.get_current_dir() {
            c.current_dir(d);
        }
        let child = c.spawn().expect("spawning in a namespace");
        self.children.push((name.to_owned(), child));
        self.children.len() - 1
    }

    /// Starts one launcher per host on `file` with the same `run_id`, host `i`'s run folder
    /// `out[i]` and overrides `sets[i]`, each host starting its [`SHARES`]: the followers C
    /// and B first, then the leader A (the start barrier makes the order irrelevant).
    /// Returns the indices for [`Hosts::wait`], by host.
    pub fn launch_all(
        &mut self,
        file: &Path,
        run_id: &str,
        out: &[PathBuf],
        sets: [&[&str]; 3],
    ) -> [usize; 3] {
        let mut idx = [0; 3];
        for i in [2, 1, 0] {
            let args = launch_args(file, SHARES[i], run_id, &out[i], i != 0, sets[i]);
            idx[i] = self.spawn(i, &format!("launch-{}", HOST[i]), &args);
        }
        idx
    }

    /// Waits for process `idx` (at most `limit`) and returns its exit status, stdout, stderr.
    pub fn wait(&mut self, idx: usize, limit: Duration) -> (bool, String, String) {
        let deadline = Instant::now() + limit;
        let (name, child) = &mut self.children[idx];
        let status = loop {
            if let Some(s) = child.try_wait().expect("waiting") {
                break s;
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                panic!("{name} did not finish within {limit:?}");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let read = |ext: &str| {
            std::fs::read_to_string(self.dir.join(format!("{name}.{ext}"))).unwrap_or_default()
        };
        (status.success(), read("out"), read("err"))
    }

    /// Waits for the three launchers `idx` (by host) for up to 120 s each and asserts that
    /// each succeeded, naming the host and the router program `label`.
    pub fn wait_launchers(&mut self, idx: &[usize; 3], label: &str) {
        for (i, h) in idx.iter().zip(HOST) {
            let (ok, stdout, stderr) = self.wait(*i, Duration::from_secs(120));
            assert!(
                ok,
                "{label}: launcher of host {h} failed:\n{stdout}\n{stderr}"
            );
        }
    }

    /// Cuts host `i`'s link to A (B or C): its veth end goes down.
    pub fn cut(&self, i: usize) {
        ip(&["-n", &self.ns[i], "link", "set", &self.link[i], "down"]).expect("cutting the link");
    }

    /// Restores host `i`'s link to A.
    pub fn restore(&self, i: usize) {
        ip(&["-n", &self.ns[i], "link", "set", &self.link[i], "up"]).expect("restoring the link");
    }

    /// Runs a command to completion inside host `i`.
    pub fn exec(&self, i: usize, cmd: &[&str]) -> Output {
        Command::new("ip")
            .args(["netns", "exec", &self.ns[i]])
            .args(cmd)
            .output()
            .expect("ip netns exec")
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        // Launchers first (they stop their nodes), then the routers; every process by pid.
        for (_, c) in self.children.iter_mut().rev() {
            if matches!(c.try_wait(), Ok(None)) {
                let _ = c.kill();
            }
            let _ = c.wait();
        }
        // Nodes of a killed launcher may outlive it: end whatever still runs inside.
        for n in &self.ns {
            if let Ok(o) = Command::new("ip").args(["netns", "pids", n]).output() {
                for pid in String::from_utf8_lossy(&o.stdout).split_whitespace() {
                    let _ = Command::new("kill").args(["-9", pid]).status();
                }
            }
        }
        for n in &self.ns {
            let _ = ip(&["netns", "del", n]);
        }
    }
}

/// `launch <file> --only <nodes> ...` arguments for one host of a run.
pub fn launch_args(
    file: &Path,
    only: &str,
    run_id: &str,
    out: &Path,
    follower: bool,
    sets: &[&str],
) -> Vec<String> {
    let mut v: Vec<String> = vec![
        "launch".into(),
        file.display().to_string(),
        "--only".into(),
        only.into(),
        "--connect".into(),
        LOCAL_ROUTER.into(),
        "--run-id".into(),
        run_id.into(),
        "--out".into(),
        out.display().to_string(),
        "--json".into(),
        "--quiet".into(),
    ];
    if follower {
        v.push("--follower".into());
    }
    for s in sets {
        v.push("--set".into());
        v.push((*s).into());
    }
    v
}

/// Asserts that the time series `got` of a multi-host run with `bin` as the routers is
/// byte for byte the in-process `want`.
pub fn assert_same_trace(bin: &RouterBin, got: &[u8], want: &[u8]) {
    assert!(
        got == want,
        "{}: time series differ ({} vs {} bytes)",
        bin.name(),
        got.len(),
        want.len()
    );
}
