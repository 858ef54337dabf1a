//! The shipped router configs (`launch/hosts/`, `launch/acl/`) and the ones
//! `railcosim acl` writes load unchanged in the upstream `zenohd` 1.10.2 and in
//! `railcosim router`: each router starts with the file and accepts connections on its
//! endpoint (`tls/...` for the TLS config, with test-time certificates in its folder). A key zenohd refuses ends it at once (`Failed to load config file`), which
//! fails the test with its log.

mod common;
mod netns;

use common::*;
use netns::certs::{Ca, Validity};
use netns::router::{self, RouterBin, RouterSetup};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// A router process, killed on drop.
struct Running(Child);

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts `bin` with `setup` on a free loopback port (`setup.proto`) and waits until it
/// accepts a TCP connection; panics with its log when it exits first or takes more than
/// 20 s.
fn loads(bin: &RouterBin, setup: &RouterSetup, log: &Path) {
    let port = free_port();
    let listen = [format!("{}/127.0.0.1:{port}", setup.proto)];
    let file = std::fs::File::create(log).unwrap();
    let child = bin
        .command(setup, &listen, &[])
        .stdout(file.try_clone().unwrap())
        .stderr(file)
        .stdin(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("starting {}: {e}", bin.name()));
    let mut r = Running(child);
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let exited = r.0.try_wait().unwrap();
        assert!(
            exited.is_none(),
            "{} refused {} ({exited:?}):\n{}",
            bin.name(),
            setup.config.display(),
            std::fs::read_to_string(log).unwrap_or_default()
        );
        if TcpStream::connect(("127.0.0.1", port)).is_ok() {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "{} with {} does not listen after 20 s",
            bin.name(),
            setup.config.display()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn shipped_and_generated_router_configs_load_in_zenohd_and_railcosim_router() {
    let dir = scratch("router-configs");
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let acl = dir.join("acl");
    let o = railcosim(&[
        "acl",
        shipped("quarter-bump.toml").to_str().unwrap(),
        "--out",
        acl.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let tls = dir.join("tls");
    Ca::new("test CA").write_host(
        &tls.join("certs"),
        "router",
        "router",
        &["127.0.0.1"],
        Validity::Current,
    );
    // (config, working folder: the files' relative paths resolve from there).
    let configs = [
        (repo.join("launch/hosts/router-tls.json5"), tls.clone()),
        (repo.join("launch/hosts/router-tls-acl.json5"), tls.clone()),
        (repo.join("launch/hosts/router.json5"), repo.to_path_buf()),
        (repo.join("launch/acl/router.json5"), repo.to_path_buf()),
        (
            repo.join("launch/acl/router-spoke.json5"),
            repo.to_path_buf(),
        ),
        (acl.join("router-hub.json5"), acl.clone()),
        (acl.join("router-spoke.json5"), acl.clone()),
    ];
    let bins = router::all();
    for bin in &bins {
        for (i, (config, cwd)) in configs.iter().enumerate() {
            let mut setup = RouterSetup::new(config);
            setup.cwd = Some(cwd.clone());
            if *cwd == tls {
                setup.proto = "tls";
                // The TLS + ACL file's users are the example's (its dictionary is relative).
                setup.dictionary = Some(repo.join("launch/acl/users.txt"));
            }
            let tag = if *bin == RouterBin::Railcosim {
                "r"
            } else {
                "z"
            };
            loads(bin, &setup, &dir.join(format!("{tag}-{i}.log")));
        }
    }
    eprintln!(
        "router configs: {} files load in {:?}",
        configs.len(),
        bins.iter().map(|b| b.name()).collect::<Vec<_>>()
    );
}
