//! Several hosts over TLS with mutual authentication: the routers of hosts B and C connect
//! to host A's over `tls/...` with `launch/hosts/router-tls.json5` (unchanged; each host's
//! own certificate in its working folder's `certs/`), user/password authentication on top
//! (every router has the users file as dictionary). Certificates are made at test time
//! (tests/netns/certs.rs). With `railcosim router` and with the upstream `zenohd` 1.10.2
//! (skipped loudly where it is not installed).
//!
//! Publishers on host B try the hub's TLS endpoint with no certificate, a certificate of
//! another CA, an expired certificate, and a valid certificate with a wrong password: each
//! one's session never reaches a subscriber and a subscriber on host A receives none of
//! their messages, while the same publisher with a valid certificate and password gets
//! through (the control).
//!
//! A lockstep run over TLS (host C's launcher and recorder straight to the hub with
//! `launch/hosts/session-tls.json5`) gives the same time series as in-process. It needs the
//! workspace's patched `zenoh-link-tls` (vendor/zenoh-link-tls/PATCH.md): upstream 1.10.2's
//! link reads and writes one rustls connection from two tasks at once, and before the patch
//! this run failed within seconds (`TX task failed: handshake not complete`).

mod common;
mod netns;

use common::*;
use netns::certs::{write_secret, Ca, Validity};
use netns::router::{self, RouterBin, RouterSetup};
use netns::{launch_args, Hosts, LOCAL_ROUTER};
use railcosim_runtime::session::Credentials;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The hub's TLS endpoint as host B reaches it; its certificate names this address.
const HUB_FROM_B: &str = "tls/10.77.1.1:7447";
/// The hub's TLS endpoint as host C reaches it.
const HUB_FROM_C: &str = "tls/10.77.2.1:7447";
/// Messages each publisher of the rogue checks sends (after its warm-up).
const COUNT: u64 = 200;

fn users() -> PathBuf {
    repo().join("launch/acl/users.txt")
}

fn password(user: &str) -> String {
    Credentials::from_file(&users(), user).unwrap().password
}

#[test]
fn mutual_tls_refuses_rogue_sessions_and_admits_a_valid_one() {
    let _one_at_a_time = serial();
    let dir = scratch("multihost-tls");
    let ca = Ca::new("railcosim test CA");
    // One router program after the other (never two runs at once on a shared machine).
    for (bin, tag) in router::all().iter().zip(["t", "u"]) {
        let d = dir.join(tag);
        let Some((mut hosts, _)) = tls_hosts(&ca, bin, tag, &d) else {
            return;
        };
        rogues_refused(&mut hosts, bin, &ca, &d);
        eprintln!(
            "multihost tls ({}): routers linked over mutual TLS; no certificate, another CA's, \
             an expired one, a wrong password: refused, nothing received; valid: received",
            bin.name()
        );
    }
}

#[test]
fn three_hosts_lockstep_over_mutual_tls_equals_in_process() {
    let _one_at_a_time = serial();
    let dir = scratch("multihost-tls-lockstep");
    let file = shipped("quarter-bump.toml");
    let sets = ["run.duration=4"];
    let want = in_process_trace(&file, &sets, &dir);
    let ca = Ca::new("railcosim test CA");
    for (bin, tag) in router::all().iter().zip(["l", "m"]) {
        let d = dir.join(tag);
        let Some((mut hosts, folders)) = tls_hosts(&ca, bin, tag, &d) else {
            return;
        };
        let got = lockstep(&mut hosts, bin, tag, &d, &folders, &file, &sets);
        netns::assert_same_trace(bin, &got, &want);
    }
}

#[test]
fn access_control_applies_over_mutual_tls() {
    let _one_at_a_time = serial();
    let dir = scratch("multihost-tls-acl");
    let ca = Ca::new("railcosim test CA");
    for (bin, tag) in router::all().iter().zip(["x", "y"]) {
        let d = dir.join(tag);
        std::fs::create_dir_all(&d).unwrap();
        let folders = host_folders(&ca, &d);
        let tls = setups(&folders);
        // The hub: the ACL example with the TLS block (launch/hosts/router-tls-acl.json5).
        let hub_acl = |i: usize, h: &str| {
            let mut s = tls(i, h);
            if i == 0 {
                s.config = repo().join("launch/hosts/router-tls-acl.json5");
            }
            s
        };
        let Some(mut hosts) = Hosts::create_with(tag, &d, bin, hub_acl) else {
            return;
        };
        acl_over_tls(&mut hosts, bin, &ca, &d);
    }
}

/// Over the hub's TLS endpoint, with valid certificates and passwords: the `monitor`
/// identity's publications on a controller key never arrive (the ACL drops them), the
/// `controller` identity's do.
fn acl_over_tls(hosts: &mut Hosts, bin: &RouterBin, ca: &Ca, dir: &Path) {
    let received = |hosts: &mut Hosts, sub| -> u64 {
        let got = probe_lines(hosts, sub);
        got.last()
            .and_then(|l| l.strip_prefix("received "))
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("{got:?}"))
    };
    let mut n = Vec::new();
    for user in ["monitor", "controller"] {
        let sub = subscriber(hosts, dir, &format!("sub-acl-{user}"), 8);
        let cert = Some(ca.issue("probe", &["10.77.1.2"], Validity::Current));
        let name = format!("acl-{user}");
        let cfg = rogue_config(&dir.join(&name), &ca.pem, cert, (user, &password(user)));
        let lines = publish(hosts, &name, &cfg);
        assert!(
            !lines.iter().any(|l| l.starts_with("refused")),
            "{}: {user} with a valid certificate and password could not connect: {lines:?}",
            bin.name()
        );
        n.push(received(hosts, sub));
        eprintln!(
            "{} acl over tls, {user}: {}; received {}",
            bin.name(),
            lines.join("; "),
            n[n.len() - 1]
        );
    }
    assert_eq!(
        n[0],
        0,
        "{}: the monitor's publications arrived",
        bin.name()
    );
    assert!(
        n[1] > 0,
        "{}: the controller's publications did not arrive",
        bin.name()
    );
}

/// The tests of this file one at a time: each makes three namespaces and runs every router
/// program in turn, and two of them at once would compete for a 2-core machine. (Their
/// namespace tags differ as well.)
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// The three hosts in `dir` with `bin` as their TLS routers, and each host's folder; `None`
/// where namespaces cannot be made.
fn tls_hosts(ca: &Ca, bin: &RouterBin, tag: &str, dir: &Path) -> Option<(Hosts, [PathBuf; 3])> {
    std::fs::create_dir_all(dir).unwrap();
    let folders = host_folders(ca, dir);
    let hosts = Hosts::create_with(tag, dir, bin, setups(&folders))?;
    Some((hosts, folders))
}

/// Each host's working folder with its `certs/`: the CA, the host's router certificate
/// (subject alternative names: the addresses the other hosts connect to), and on host C a
/// node certificate for the sessions that connect straight to the hub.
fn host_folders(ca: &Ca, dir: &Path) -> [PathBuf; 3] {
    let sans: [&[&str]; 3] = [&["10.77.1.1", "10.77.2.1"], &["10.77.1.2"], &["10.77.2.2"]];
    let folders = ["host-a", "host-b", "host-c"].map(|h| dir.join(h));
    for (i, f) in folders.iter().enumerate() {
        let name = format!("router-{}", netns::HOST[i]);
        ca.write_host(
            &f.join("certs"),
            "router",
            &name,
            sans[i],
            Validity::Current,
        );
    }
    ca.write_host(
        &folders[2].join("certs"),
        "node",
        "node-C",
        &["10.77.2.2"],
        Validity::Current,
    );
    folders
}

/// Every router: the shipped TLS config unchanged, run in its host's folder, the users
/// file as dictionary; B and C log in to the hub as `router`.
fn setups(folders: &[PathBuf; 3]) -> impl Fn(usize, &str) -> RouterSetup {
    let folders = folders.clone();
    move |i, _| {
        let mut s = RouterSetup::new(repo().join("launch/hosts/router-tls.json5"));
        s.cwd = Some(folders[i].clone());
        s.proto = "tls";
        s.dictionary = Some(users());
        if i != 0 {
            s.login = Some((users(), "router".into()));
        }
        s
    }
}

/// The lockstep run: A and B through their own routers, C's launcher and recorder straight
/// to the hub over TLS. The recorder's time series.
fn lockstep(
    hosts: &mut Hosts,
    bin: &RouterBin,
    tag: &str,
    dir: &Path,
    folders: &[PathBuf; 3],
    file: &Path,
    sets: &[&str],
) -> Vec<u8> {
    let run_id = format!("mhtls{tag}-{}", std::process::id());
    let out: Vec<PathBuf> = ["a", "b", "c"].iter().map(|h| dir.join(h)).collect();
    let session = repo().join("launch/hosts/session-tls.json5");
    let mut idx = [0; 3];
    for i in [2, 1, 0] {
        let mut args = launch_args(file, netns::SHARES[i], &run_id, &out[i], i != 0, sets);
        args.extend(["--credentials".into(), users().display().to_string()]);
        if i == 2 {
            for a in args.iter_mut().filter(|a| *a == LOCAL_ROUTER) {
                *a = HUB_FROM_C.into();
            }
            args.extend(["--zenoh-config".into(), session.display().to_string()]);
        }
        let name = format!("launch-{}", netns::HOST[i]);
        idx[i] = hosts.spawn_in(i, &name, &args, Some(&folders[i]));
    }
    hosts.wait_launchers(&idx, bin.name());
    std::fs::read(out[2].join("timeseries.csv")).unwrap()
}

/// A session config for a publisher on host B: trust `ca_pem`, present the certificate
/// in `cert` (none: no certificate), log in as `user` with `password`.
fn rogue_config(
    dir: &Path,
    ca_pem: &str,
    cert: Option<(String, String)>,
    (user, password): (&str, &str),
) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("ca.pem"), ca_pem).unwrap();
    let mut tls = serde_json::json!({
        "root_ca_certificate": "ca.pem",
        "verify_name_on_connect": true,
    });
    if let Some((c, k)) = cert {
        std::fs::write(dir.join("me.pem"), c).unwrap();
        write_secret(&dir.join("me-key.pem"), &k);
        // Zenoh presents a certificate only with enable_mtls on the connecting side too.
        tls["enable_mtls"] = true.into();
        tls["connect_certificate"] = "me.pem".into();
        tls["connect_private_key"] = "me-key.pem".into();
    }
    let conf = serde_json::json!({
        "scouting": { "multicast": { "enabled": false } },
        "transport": {
            "link": { "tx": { "lease": 1000, "keep_alive": 4 }, "tls": tls },
            "auth": { "usrpwd": { "user": user, "password": password } },
        },
    });
    let path = dir.join("session.json5");
    std::fs::write(&path, conf.to_string()).unwrap();
    path
}

/// The environment variable that makes [`probe`] act, and its role (`pub` or `sub`).
const PROBE: &str = "RAILCOSIM_PROBE";
/// Key the probes publish and subscribe on: one of the controller's own under the ACL
/// example (`railcosim/*/controller/**`).
const PROBE_KEY: &str = "railcosim/probe/controller/tls";

/// A probe process inside host `i`: this test binary running only [`probe`] as `role`
/// with the session config `cfg` (run in its folder), connecting to `connect`.
fn spawn_probe(
    hosts: &mut Hosts,
    i: usize,
    name: &str,
    role: &str,
    cfg: &Path,
    connect: &str,
) -> usize {
    let mut cmd = std::process::Command::new(std::env::current_exe().unwrap());
    cmd.args([
        "--exact",
        "probe",
        "--ignored",
        "--nocapture",
        "--test-threads=1",
    ])
    .env(PROBE, role)
    .env("RAILCOSIM_PROBE_CONFIG", cfg)
    .env("RAILCOSIM_PROBE_CONNECT", connect);
    if let Some(d) = cfg.parent() {
        cmd.current_dir(d);
    }
    hosts.spawn_cmd(i, name, &cmd)
}

/// The `probe:` lines of process `idx`, once it ended.
fn probe_lines(hosts: &mut Hosts, idx: usize) -> Vec<String> {
    let (ok, stdout, stderr) = hosts.wait(idx, Duration::from_secs(60));
    assert!(ok, "probe failed:\n{stdout}\n{stderr}");
    stdout
        .lines()
        // The harness may print `test probe ... ` in front of the first one.
        .filter_map(|l| l.split_once("probe: ").map(|(_, rest)| rest.to_owned()))
        .collect()
}

/// A subscriber on host A (logged in as `monitor` on the hub's loopback endpoint) that
/// counts for `secs` seconds, started and ready: its index.
fn subscriber(hosts: &mut Hosts, dir: &Path, name: &str, secs: u64) -> usize {
    let d = dir.join(name);
    std::fs::create_dir_all(&d).unwrap();
    let cfg = d.join("session.json5");
    let conf = serde_json::json!({
        "scouting": { "multicast": { "enabled": false } },
        "transport": { "auth": { "usrpwd": { "user": "monitor", "password": password("monitor") } } },
    });
    std::fs::write(&cfg, conf.to_string()).unwrap();
    std::env::set_var("RAILCOSIM_PROBE_SECS", secs.to_string());
    let idx = spawn_probe(hosts, 0, name, "sub", &cfg, LOCAL_ROUTER);
    let out = dir.join(format!("{name}.out"));
    let deadline = Instant::now() + Duration::from_secs(20);
    while !std::fs::read_to_string(&out)
        .unwrap_or_default()
        .contains("probe: ready")
    {
        let err = std::fs::read_to_string(dir.join(format!("{name}.err"))).unwrap_or_default();
        assert!(Instant::now() < deadline, "{name} not ready: {err}");
        std::thread::sleep(Duration::from_millis(50));
    }
    idx
}

/// A publisher on host B to the hub's TLS endpoint with `cfg`: its `probe:` lines.
fn publish(hosts: &mut Hosts, name: &str, cfg: &Path) -> Vec<String> {
    let idx = spawn_probe(hosts, 1, name, "pub", cfg, HUB_FROM_B);
    probe_lines(hosts, idx)
}

/// The four rogues are refused and nothing of theirs arrives; the control gets through.
fn rogues_refused(hosts: &mut Hosts, bin: &RouterBin, ca: &Ca, dir: &Path) {
    let other = Ca::new("another CA");
    let pw = password("controller");
    let cert = |ca: &Ca, v| Some(ca.issue("rogue", &["10.77.1.2"], v));
    let cases = [
        ("no-certificate", None, pw.as_str()),
        ("other-ca", cert(&other, Validity::Current), pw.as_str()),
        ("expired", cert(ca, Validity::Expired), pw.as_str()),
        (
            "wrong-password",
            cert(ca, Validity::Current),
            "not-the-password",
        ),
    ];
    let sub = subscriber(hosts, dir, "sub-rogues", 8);
    for (name, c, p) in cases {
        let cfg = rogue_config(&dir.join(name), &ca.pem, c, ("controller", p));
        let lines = publish(hosts, name, &cfg);
        assert!(
            lines.iter().any(|l| l.starts_with("refused")),
            "{}: the {name} session was not refused: {lines:?}",
            bin.name()
        );
        eprintln!("{} {name}: {}", bin.name(), lines.join("; "));
    }
    let got = probe_lines(hosts, sub);
    assert_eq!(
        got.last().map(String::as_str),
        Some("received 0"),
        "{}: {got:?}",
        bin.name()
    );
    // The hub refused the three certificates itself (not the rogue its own): its log
    // names each reason (rustls's words).
    let log = std::fs::read_to_string(dir.join("router-A.log")).unwrap();
    for reason in [
        "peer sent no certificates",
        "UnknownIssuer",
        "certificate expired",
    ] {
        assert!(
            log.contains(reason),
            "{}: the hub's log does not name {reason:?}",
            bin.name()
        );
    }
    // The control: the same publisher with a valid certificate and password.
    let sub = subscriber(hosts, dir, "sub-control", 6);
    let cfg = rogue_config(
        &dir.join("valid"),
        &ca.pem,
        cert(ca, Validity::Current),
        ("controller", &pw),
    );
    let lines = publish(hosts, "valid", &cfg);
    assert!(
        lines.iter().any(|l| l == &format!("sent {COUNT}")),
        "{}: the valid session did not publish: {lines:?}",
        bin.name()
    );
    let got = probe_lines(hosts, sub);
    let n: u64 = got
        .last()
        .and_then(|l| l.strip_prefix("received "))
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{got:?}"));
    assert!(
        n > 0,
        "{}: the valid session's messages did not arrive",
        bin.name()
    );
    eprintln!(
        "{} valid: {}; subscriber received {n}",
        bin.name(),
        lines.join("; ")
    );
}

/// Not a test: the client session the tests above start inside a namespace
/// ([`spawn_probe`]); without `RAILCOSIM_PROBE` it does nothing. `pub` opens a client
/// session with `RAILCOSIM_PROBE_CONFIG` to `RAILCOSIM_PROBE_CONNECT` and, once a
/// subscriber matches (at most 10 s), puts [`COUNT`] samples; `sub` counts the samples
/// it receives for `RAILCOSIM_PROBE_SECS` seconds. Each prints `probe: ...` lines.
#[test]
#[ignore = "helper process of the TLS tests (started by them inside a namespace)"]
fn probe() {
    use zenoh::Wait;
    let Ok(role) = std::env::var(PROBE) else {
        return;
    };
    let var = |k: &str| std::env::var(k).unwrap_or_else(|_| panic!("{k} not set"));
    let mut c = zenoh::Config::from_file(var("RAILCOSIM_PROBE_CONFIG")).unwrap();
    c.insert_json5("mode", "\"client\"").unwrap();
    let connect = serde_json::to_string(&[var("RAILCOSIM_PROBE_CONNECT")]).unwrap();
    c.insert_json5("connect/endpoints", &connect).unwrap();
    let session = match zenoh::open(c).wait() {
        Ok(s) => s,
        Err(e) => {
            println!("probe: refused: {e}");
            return;
        }
    };
    println!("probe: opened");
    if role == "sub" {
        let n = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
        let m = n.clone();
        let _sub = session
            .declare_subscriber(PROBE_KEY)
            .callback(move |_| {
                m.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            })
            .wait()
            .unwrap();
        println!("probe: ready");
        let secs: u64 = var("RAILCOSIM_PROBE_SECS").parse().unwrap();
        std::thread::sleep(Duration::from_secs(secs));
        println!(
            "probe: received {}",
            n.load(std::sync::atomic::Ordering::Relaxed)
        );
        return;
    }
    let p = session.declare_publisher(PROBE_KEY).wait().unwrap();
    let deadline = Instant::now() + Duration::from_secs(10);
    while !p.matching_status().wait().unwrap().matching() {
        if Instant::now() > deadline {
            println!("probe: no subscriber within 10 s");
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    for k in 0..COUNT {
        p.put(k.to_le_bytes().to_vec()).wait().unwrap();
        std::thread::sleep(Duration::from_millis(1));
    }
    println!("probe: sent {COUNT}");
}
