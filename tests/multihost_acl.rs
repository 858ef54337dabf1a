//! Several hosts with access control: the hub router (host A) runs `launch/acl/router.json5`,
//! the two spoke routers (B, C) `launch/acl/router-spoke.json5` with their uplink
//! interface filled in, and log in to the hub as `router`; every launcher and node logs in
//! with `launch/acl/users.txt`. The lockstep run across the three hosts gives the
//! in-process time series, and a session without credentials cannot join a spoke router;
//! with `railcosim router` and with the upstream `zenohd` 1.10.2 loading the same files
//! (tests/netns/router.rs: zenohd is skipped loudly where it is not installed).

mod common;
mod netns;

use common::*;
use netns::router::{self, RouterBin, RouterSetup};
use netns::{launch_args, Hosts};
use std::path::{Path, PathBuf};
use std::time::Duration;

#[test]
fn three_hosts_with_access_control() {
    let dir = scratch("multihost-acl");
    let file = shipped("quarter-bump.toml");
    let sets = ["run.duration=4"];
    let want = in_process_trace(&file, &sets, &dir);
    // One router program after the other (never two runs at once on a shared machine).
    for (bin, tag) in router::all().iter().zip(["a", "y"]) {
        let Some(got) = three_hosts(bin, tag, &dir.join(tag), &file, &sets) else {
            return;
        };
        netns::assert_same_trace(bin, &got, &want);
        eprintln!(
            "multihost acl ({}): three authenticated routers with access control, trace identical, intruder refused",
            bin.name()
        );
    }
}

/// Each host's router: the hub config on A, the spoke config (uplink filled in) logging in
/// as `router` on B and C, all with the shipped users file as dictionary.
fn setups(dir: &Path) -> impl Fn(usize, &str) -> RouterSetup {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let users = repo.join("launch/acl/users.txt");
    let spoke = std::fs::read_to_string(repo.join("launch/acl/router-spoke.json5")).unwrap();
    assert!(
        spoke.contains("\"eth0\""),
        "the spoke example names its uplink eth0"
    );
    let (d, hub) = (dir.to_path_buf(), repo.join("launch/acl/router.json5"));
    move |i, uplink| {
        let mut s = if i == 0 {
            RouterSetup::new(&hub)
        } else {
            let f = d.join(format!("spoke-{i}.json5"));
            std::fs::write(&f, spoke.replace("\"eth0\"", &format!("{uplink:?}"))).unwrap();
            let mut s = RouterSetup::new(f);
            s.login = Some((users.clone(), "router".into()));
            s
        };
        s.dictionary = Some(users.clone());
        s
    }
}

/// The run across three hosts with `bin` as their routers and every launcher logged in;
/// an intruder without credentials is refused. The recorder's time series, or `None`
/// where namespaces cannot be made.
fn three_hosts(
    bin: &RouterBin,
    tag: &str,
    dir: &Path,
    file: &Path,
    sets: &[&str],
) -> Option<Vec<u8>> {
    std::fs::create_dir_all(dir).unwrap();
    let mut hosts = Hosts::create_with(tag, dir, bin, setups(dir))?;
    let users = Path::new(env!("CARGO_MANIFEST_DIR")).join("launch/acl/users.txt");
    let run_id = format!("mhacl{tag}-{}", std::process::id());
    let out: Vec<PathBuf> = ["a", "b", "c"].iter().map(|h| dir.join(h)).collect();
    let with_creds = |mut v: Vec<String>| {
        v.extend(["--credentials".into(), users.display().to_string()]);
        v
    };
    // Followers first, then the leader (A).
    let mut idx = [0; 3];
    for i in [2, 1, 0] {
        let args = launch_args(file, netns::SHARES[i], &run_id, &out[i], i != 0, sets);
        idx[i] = hosts.spawn(i, &format!("launch-{}", netns::HOST[i]), &with_creds(args));
    }
    hosts.wait_launchers(&idx, bin.name());
    // Without credentials, nothing joins the spoke router.
    let intruder = hosts.spawn(
        1,
        "intruder",
        &launch_args(file, "recorder", "intruder", &dir.join("x"), true, sets),
    );
    let (ok, _, stderr) = hosts.wait(intruder, Duration::from_secs(30));
    assert!(
        !ok && stderr.contains("cannot open the zenoh session"),
        "{}: {stderr}",
        bin.name()
    );
    Some(std::fs::read(out[2].join("timeseries.csv")).unwrap())
}
