//! The router program of a test's hosts: `railcosim router` or the upstream `zenohd`
//! 1.10.2, started with the same configuration file, dictionary and login, each with its
//! own command line.
//!
//! `zenohd` is found through `RAILCOSIM_ZENOHD` (a path; `.ci/run` installs it and sets
//! it), else on the `PATH`. Where it is absent a zenohd test prints a loud "SKIPPED" and
//! passes (a developer's machine); with `RAILCOSIM_REQUIRE_ZENOHD=1` (set by `.ci/run`)
//! it fails instead, so CI cannot skip it silently.

use railcosim_runtime::session::Credentials;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The upstream router version the project is tested against (the zenoh crate's).
pub const ZENOHD_VERSION: &str = "1.10.2";

/// Which program runs as the router.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RouterBin {
    /// `railcosim router` of this build.
    Railcosim,
    /// The upstream `zenohd` at this path.
    Zenohd(PathBuf),
}

/// What one host's router runs with, whatever the program.
#[derive(Debug, Clone)]
pub struct RouterSetup {
    /// Zenoh config file (JSON5), loaded unchanged.
    pub config: PathBuf,
    /// `usrpwd` dictionary: the users allowed to connect (overrides the file's).
    pub dictionary: Option<PathBuf>,
    /// Identity this router presents to the router it connects to: the credentials
    /// file and the user in it.
    pub login: Option<(PathBuf, String)>,
    /// Working folder of the router: relative paths in the config resolve from there.
    pub cwd: Option<PathBuf>,
    /// Protocol of the links between hosts (`tcp` or `tls`); loopback stays `tcp`.
    pub proto: &'static str,
}

impl RouterSetup {
    /// `config` alone, TCP links between hosts.
    pub fn new(config: impl Into<PathBuf>) -> Self {
        Self {
            config: config.into(),
            dictionary: None,
            login: None,
            cwd: None,
            proto: "tcp",
        }
    }
}

impl RouterBin {
    /// Program and arguments of a router with `setup`, listening on `listen` and
    /// connecting to `connect`.
    pub fn command(&self, setup: &RouterSetup, listen: &[String], connect: &[String]) -> Command {
        let mut c = match self {
            RouterBin::Railcosim => {
                let mut c = Command::new(crate::common::bin());
                c.arg("router").arg("--config").arg(&setup.config);
                if let Some(d) = &setup.dictionary {
                    c.arg("--dictionary").arg(d);
                }
                if let Some((file, user)) = &setup.login {
                    c.arg("--credentials").arg(file).args(["--user", user]);
                }
                for l in listen {
                    c.args(["--listen", l]);
                }
                for e in connect {
                    c.args(["--connect", e]);
                }
                c
            }
            RouterBin::Zenohd(path) => {
                let mut c = Command::new(path);
                c.arg("-c").arg(&setup.config);
                for (k, v) in zenohd_settings(setup) {
                    c.arg(format!("--cfg={k}:{v}"));
                }
                for l in listen {
                    c.args(["-l", l]);
                }
                for e in connect {
                    c.args(["-e", e]);
                }
                c
            }
        };
        if let Some(d) = &setup.cwd {
            c.current_dir(d);
        }
        c
    }

    /// Short name for messages.
    pub fn name(&self) -> &'static str {
        match self {
            RouterBin::Railcosim => "railcosim router",
            RouterBin::Zenohd(_) => "zenohd",
        }
    }
}

/// The `--cfg KEY:VALUE` settings that give zenohd what `railcosim router` takes as
/// `--dictionary` and `--credentials --user`.
fn zenohd_settings(setup: &RouterSetup) -> Vec<(String, String)> {
    let q = |s: &str| serde_json::to_string(s).expect("a string is JSON");
    let mut v = Vec::new();
    if let Some(d) = &setup.dictionary {
        let abs = d.canonicalize().expect("dictionary file");
        v.push((
            "transport/auth/usrpwd/dictionary_file".to_owned(),
            q(&abs.display().to_string()),
        ));
    }
    if let Some((file, user)) = &setup.login {
        let c = Credentials::from_file(file, user).expect("router credentials");
        v.push(("transport/auth/usrpwd/user".to_owned(), q(&c.user)));
        v.push(("transport/auth/usrpwd/password".to_owned(), q(&c.password)));
    }
    v
}

/// The `zenohd` to test with: `RAILCOSIM_ZENOHD`, else `zenohd` on the `PATH`, of version
/// [`ZENOHD_VERSION`]. `None` after a loud skip message when there is none; a panic
/// instead when `RAILCOSIM_REQUIRE_ZENOHD=1`.
pub fn zenohd() -> Option<PathBuf> {
    let path = std::env::var_os("RAILCOSIM_ZENOHD")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("zenohd"));
    let why = match version(&path) {
        Ok(v) if v.contains(ZENOHD_VERSION) => return Some(path),
        Ok(v) => format!("{} is version {v:?}, not {ZENOHD_VERSION}", path.display()),
        Err(e) => format!("{}: {e}", path.display()),
    };
    let required = std::env::var("RAILCOSIM_REQUIRE_ZENOHD").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "RAILCOSIM_REQUIRE_ZENOHD=1 but zenohd {ZENOHD_VERSION} is not usable: {why}"
    );
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED: zenohd not installed ({why}); install it with \
         `cargo install zenohd --version {ZENOHD_VERSION} --locked` and set RAILCOSIM_ZENOHD"
    );
    None
}

/// The `zenohd v...` line of `zenohd --version` (zenohd also logs its version first).
fn version(path: &Path) -> Result<String, String> {
    let o = Command::new(path)
        .arg("--version")
        .output()
        .map_err(|e| format!("cannot run: {e}"))?;
    if !o.status.success() {
        return Err(format!("--version failed: {}", o.status));
    }
    let out = String::from_utf8_lossy(&o.stdout);
    let line = out.lines().find(|l| l.starts_with("zenohd "));
    Ok(line.unwrap_or_default().trim().to_owned())
}

/// Every router program to test with here: `railcosim router`, and `zenohd` when
/// [`zenohd`] finds it.
pub fn all() -> Vec<RouterBin> {
    let mut v = vec![RouterBin::Railcosim];
    v.extend(zenohd().map(RouterBin::Zenohd));
    v
}
