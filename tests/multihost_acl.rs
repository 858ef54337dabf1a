//! Several hosts with access control: the hub router (host A) runs `launch/acl/router.json5`,
//! the two spoke routers (B, C) `launch/acl/router-spoke.json5` with their uplink
//! interface filled in, and log in to the hub as `router`; every launcher and node logs in
//! with `launch/acl/users.txt`. The lockstep run across the three hosts gives the
//! in-process time series, and a session without credentials cannot join a spoke router.

mod common;
mod netns;

use common::*;
use netns::{launch_args, Hosts};
use std::path::Path;
use std::time::Duration;

#[test]
fn three_hosts_with_access_control() {
    let dir = scratch("multihost-acl");
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let users = repo.join("launch/acl/users.txt").display().to_string();
    let spoke = std::fs::read_to_string(repo.join("launch/acl/router-spoke.json5")).unwrap();
    assert!(
        spoke.contains("\"eth0\""),
        "the spoke example names its uplink eth0"
    );
    let d = dir.clone();
    let (users2, hub) = (
        users.clone(),
        repo.join("launch/acl/router.json5").display().to_string(),
    );
    let hosts = Hosts::create_with("a", &dir, move |i, uplink| {
        let mut v = vec!["--dictionary".to_string(), users2.clone()];
        if i == 0 {
            v.extend(["--config".into(), hub.clone()]);
        } else {
            let f = d.join(format!("spoke-{i}.json5"));
            std::fs::write(&f, spoke.replace("\"eth0\"", &format!("{uplink:?}"))).unwrap();
            v.extend(["--config".into(), f.display().to_string()]);
            v.extend([
                "--credentials".into(),
                users2.clone(),
                "--user".into(),
                "router".into(),
            ]);
        }
        v
    });
    let Some(mut hosts) = hosts else { return };
    let file = shipped("quarter-bump.toml");
    let sets = ["run.duration=4"];
    let run_id = format!("mhacl-{}", std::process::id());
    let out: Vec<_> = ["a", "b", "c"].iter().map(|h| dir.join(h)).collect();
    let with_creds = |mut v: Vec<String>| {
        v.extend(["--credentials".into(), users.clone()]);
        v
    };
    let c = hosts.spawn(
        2,
        "launch-C",
        &with_creds(launch_args(
            &file, "recorder", &run_id, &out[2], true, &sets,
        )),
    );
    let b = hosts.spawn(
        1,
        "launch-B",
        &with_creds(launch_args(
            &file,
            "controller",
            &run_id,
            &out[1],
            true,
            &sets,
        )),
    );
    let a = hosts.spawn(
        0,
        "launch-A",
        &with_creds(launch_args(
            &file,
            "plant,track,damper",
            &run_id,
            &out[0],
            false,
            &sets,
        )),
    );
    for (i, h) in [(a, "A"), (b, "B"), (c, "C")] {
        let (ok, stdout, stderr) = hosts.wait(i, Duration::from_secs(120));
        assert!(ok, "launcher of host {h} failed:\n{stdout}\n{stderr}");
    }
    // Without credentials, nothing joins the spoke router.
    let intruder = hosts.spawn(
        1,
        "intruder",
        &launch_args(&file, "recorder", "intruder", &dir.join("x"), true, &sets),
    );
    let (ok, _, stderr) = hosts.wait(intruder, Duration::from_secs(30));
    assert!(
        !ok && stderr.contains("cannot open the zenoh session"),
        "{stderr}"
    );

    let reference = dir.join("in-process");
    let o = railcosim(&[
        "launch",
        file.to_str().unwrap(),
        "--in-process",
        "--quiet",
        "--set",
        sets[0],
        "--out",
        reference.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let want = std::fs::read(reference.join("timeseries.csv")).unwrap();
    let got = std::fs::read(out[2].join("timeseries.csv")).unwrap();
    assert!(
        got == want,
        "time series differ ({} vs {} bytes)",
        got.len(),
        want.len()
    );
    eprintln!("multihost acl: three authenticated routers with access control, trace identical, intruder refused");
}
