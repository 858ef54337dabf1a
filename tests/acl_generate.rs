//! `railcosim acl FILE.toml --out DIR`: the generated hub config and users file start a
//! router that admits the file's identities with their generated passwords and nobody
//! else; the users file is 0600 and never overwritten; the plant may publish its state but
//! not a command (what the monitor hears).

mod common;

use common::*;
use railcosim_runtime::session::Credentials;
use std::io::{BufRead, BufReader};
use std::os::unix::fs::PermissionsExt;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;
use zenoh::Wait;

struct Router(Child);

impl Drop for Router {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn client(ep: &str, user: Option<&Credentials>) -> zenoh::Result<zenoh::Session> {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"client\"")?;
    c.insert_json5("connect/endpoints", &format!("[\"{ep}\"]"))?;
    c.insert_json5("scouting/multicast/enabled", "false")?;
    if let Some(u) = user {
        c.insert_json5("transport/auth/usrpwd/user", &format!("{:?}", u.user))?;
        c.insert_json5(
            "transport/auth/usrpwd/password",
            &format!("{:?}", u.password),
        )?;
    }
    zenoh::open(c).wait()
}

#[test]
fn generated_acl_admits_the_graph_and_nobody_else() {
    let dir = scratch("acl-generate");
    let out = dir.join("acl");
    let file = shipped("quarter-bump.toml");
    let args = [
        "acl",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--run-id",
        "r1",
    ];
    let o = railcosim(&args);
    assert!(o.status.success(), "{}", text(&o));
    let users = out.join("users.txt");
    let mode = std::fs::metadata(&users).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600, "the users file is readable by others");
    let again = railcosim(&args);
    assert!(!again.status.success(), "the users file was overwritten");
    assert!(
        text(&again).contains("never overwritten"),
        "{}",
        text(&again)
    );

    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let mut c = Command::new(bin())
        .arg("router")
        .arg("--config")
        .arg(out.join("router-hub.json5"))
        .arg("--dictionary")
        .arg(&users)
        .args(["--listen", &ep])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(c.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let _router = Router(c);
    assert!(line.contains("ready"), "router: {line}");

    let id = |u: &str| Credentials::from_file(&users, u).unwrap();
    assert!(client(&ep, None).is_err(), "no credentials connected");
    let wrong = Credentials {
        user: "plant".into(),
        password: "guess".into(),
    };
    assert!(
        client(&ep, Some(&wrong)).is_err(),
        "a wrong password connected"
    );
    let listener = client(&ep, Some(&id("monitor"))).expect("monitor login");
    let monitor = client(&ep, Some(&id("monitor"))).expect("a second monitor session");
    let plant = client(&ep, Some(&id("plant"))).expect("plant login");
    let controller = client(&ep, Some(&id("controller"))).expect("controller login");

    // Heard per (payload byte = who, command key or not).
    let heard: Arc<[AtomicU64; 8]> = Arc::default();
    let h2 = heard.clone();
    let _sub = listener
        .declare_subscriber("railcosim/r1/**")
        .callback(move |s| {
            let who = s.payload().to_bytes().first().copied().unwrap_or(0) as usize & 3;
            let command = s.key_expr().as_str().ends_with("/command") as usize;
            h2[who * 2 + command].fetch_add(1, Ordering::SeqCst);
        })
        .wait()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let put = |s: &zenoh::Session, key: &str, who: u8| {
        s.put(format!("railcosim/r1/{key}"), vec![who])
            .wait()
            .unwrap()
    };
    for _ in 0..20 {
        put(&plant, "plant/state", 1);
        put(&plant, "controller/command", 1);
        put(&plant, "plant/command", 1);
        put(&monitor, "controller/command", 2);
        put(&monitor, "monitor/state", 2);
        put(&controller, "controller/command", 3);
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(500));
    let n = |who: usize, command: bool| heard[who * 2 + command as usize].load(Ordering::SeqCst);
    assert_eq!(n(1, false), 20, "the plant's states did not all arrive");
    assert_eq!(
        n(3, true),
        20,
        "the controller's commands did not all arrive"
    );
    assert_eq!(n(1, true), 0, "the plant published a command");
    assert_eq!(n(2, true) + n(2, false), 0, "a monitor published");
}
