//! Secure by default: per-run credentials and the graph-derived access control of the
//! launcher's embedded router (`railcosim_launch::acl`).
//!
//! Every identity of the run (each node, `monitor`, and the launch file's `[access]`
//! monitors, admins and foreign controllers) gets a random password of
//! [`PASSWORD_BYTES`] bytes from the operating system (`getrandom`), new for every run.
//!
//! **How the secrets travel.**
//! - *To the node processes*: one `user:password` line on the child's **stdin** (a pipe),
//!   read by `railcosim node --credentials-stdin` before it opens its session. A pipe
//!   has no name in the file system and is readable only by the two processes holding it;
//!   a command line is readable by every local user (`/proc/<pid>/cmdline`, `ps`), and a
//!   file would outlive a killed launcher.
//! - *To the router*: Zenoh's `usrpwd` reads its users from a file only
//!   (`dictionary_file`), so the launcher writes it 0600 in the run's `access/` folder
//!   (0700) and deletes it as soon as the router is open.
//! - *To foreign clients* (a Python monitor, a controller under test, an operator sending
//!   admin queries): `access/<identity>.json5` (0600 in the 0700 folder), a complete Zenoh
//!   client config (mode, endpoint, user, password) to open with
//!   `zenoh.Config.from_file(...)`. The files are for the user who started the run (who
//!   could read the launcher's memory anyway); they are removed when the run ends, and
//!   the passwords die with the router, so files a killed launcher left are of no use.
//!
//! - *Between the nodes*: on the embedded router's host the nodes are Zenoh peers that
//!   link to each other directly (one hop instead of two through the router: see
//!   [`crate::launcher`]). Each node also gets, on the same stdin after its own line, the
//!   `user:password` lines of the run's nodes (not of the foreign identities), writes them
//!   to a private temporary file only as long as it takes to open its session
//!   ([`PeerUsers`]), and so accepts a link only from another node of the run. Monitors,
//!   admins and foreign controllers still come in through the router and its ACL.
//!
//! The router's own endpoint (not a secret) is in `<run>/endpoint`.

use anyhow::Context;
use railcosim_launch::{acl, LaunchPlan};
use railcosim_runtime::session::{Credentials, SessionOptions};
use std::collections::BTreeMap;
use std::fs::{DirBuilder, OpenOptions};
use std::io::Write;
use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

/// Random bytes per password (256 bits), written as 64 hexadecimal digits.
pub const PASSWORD_BYTES: usize = 32;

/// Name of the folder of secrets inside the run folder.
pub const ACCESS_DIR: &str = "access";

/// The secrets of one run. Dropping it removes the `access/` folder.
pub struct RunSecrets {
    dir: PathBuf,
    passwords: BTreeMap<String, String>,
    /// Identities that get a client config file (not the nodes: they read stdin).
    foreign: Vec<String>,
}

/// A fresh random password.
pub fn random_password() -> anyhow::Result<String> {
    let mut b = [0u8; PASSWORD_BYTES];
    getrandom::getrandom(&mut b).map_err(|e| anyhow::anyhow!("no randomness from the OS: {e}"))?;
    Ok(b.iter().map(|x| format!("{x:02x}")).collect())
}

/// Writes `text` to a new file readable by its owner only.
fn write_private(path: &Path, text: &str) -> anyhow::Result<()> {
    let mut f = OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(path)
        .with_context(|| format!("creating {}", path.display()))?;
    f.write_all(text.as_bytes())?;
    Ok(())
}

impl RunSecrets {
    /// New passwords for every identity of `plan`; creates `<out>/access/` (0700, must
    /// not exist yet).
    pub fn generate(plan: &LaunchPlan, out_dir: &Path) -> anyhow::Result<Self> {
        let ids = acl::identities(plan)?;
        let mut passwords = BTreeMap::new();
        let mut foreign = Vec::new();
        for (name, role) in &ids {
            match role {
                acl::Role::Launcher => continue,
                acl::Role::Node(_) => {}
                _ => foreign.push(name.clone()),
            }
            passwords.insert(name.clone(), random_password()?);
        }
        let dir = out_dir.join(ACCESS_DIR);
        if dir.exists() {
            std::fs::remove_dir_all(&dir)
                .with_context(|| format!("removing the old {}", dir.display()))?;
        }
        DirBuilder::new()
            .mode(0o700)
            .create(&dir)
            .with_context(|| format!("creating {}", dir.display()))?;
        Ok(Self {
            dir,
            passwords,
            foreign,
        })
    }

    /// `user`'s credentials.
    pub fn credentials(&self, user: &str) -> Option<Credentials> {
        self.passwords.get(user).map(|p| Credentials {
            user: user.to_owned(),
            password: p.clone(),
        })
    }

    /// Settings of the embedded router: the users file (written now, 0600; delete it
    /// with [`RunSecrets::forget_dictionary`] once the router is open) and the ACL.
    pub fn router_settings(
        &self,
        plan: &LaunchPlan,
        run_id: &str,
    ) -> anyhow::Result<Vec<(String, String)>> {
        let dict = self.dictionary_path();
        let text: String = self
            .passwords
            .iter()
            .map(|(u, p)| format!("{u}:{p}\n"))
            .collect();
        write_private(&dict, &text)?;
        let acl = acl::access_control(plan, run_id, &[])?;
        Ok(vec![
            (
                "transport/auth/usrpwd/dictionary_file".into(),
                serde_json::to_string(&dict.display().to_string())?,
            ),
            ("access_control".into(), acl.to_string()),
        ])
    }

    /// The `user:password` lines of the run's nodes (each node's peer users).
    pub fn node_dictionary(&self) -> String {
        self.passwords
            .iter()
            .filter(|(u, _)| !self.foreign.contains(u))
            .map(|(u, p)| format!("{u}:{p}\n"))
            .collect()
    }

    fn dictionary_path(&self) -> PathBuf {
        self.dir.join("router-users.txt")
    }

    /// Deletes the router's users file (the open router keeps its users in memory).
    pub fn forget_dictionary(&self) {
        let _ = std::fs::remove_file(self.dictionary_path());
    }

    /// Writes `access/<identity>.json5` for every foreign identity: a Zenoh client config
    /// joining `endpoint` as that identity.
    pub fn write_client_configs(&self, endpoint: &[String]) -> anyhow::Result<()> {
        for name in &self.foreign {
            let Some(pw) = self.passwords.get(name) else {
                continue;
            };
            let conf = serde_json::json!({
                "mode": "client",
                "connect": { "endpoints": endpoint },
                "scouting": { "multicast": { "enabled": false } },
                "transport": {
                    "link": { "tx": { "lease": 1000, "keep_alive": 4 } },
                    "auth": { "usrpwd": { "user": name, "password": pw } },
                },
            });
            let text = serde_json::to_string_pretty(&conf)?;
            write_private(&self.dir.join(format!("{name}.json5")), &text)?;
        }
        Ok(())
    }
}

impl Drop for RunSecrets {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Writes the router's endpoints to `<out>/endpoint`, one per line (no secret).
pub fn write_endpoint(out_dir: &Path, endpoint: &[String]) -> anyhow::Result<()> {
    let text: String = endpoint.iter().map(|e| format!("{e}\n")).collect();
    std::fs::write(out_dir.join("endpoint"), text).context("writing the endpoint file")
}

/// Prepares `cmd` to receive `creds` on its stdin (`railcosim node --credentials-stdin`).
pub fn pipe_credentials(cmd: &mut Command) {
    cmd.arg("--credentials-stdin").stdin(Stdio::piped());
}

/// Writes `creds` as one `user:password` line to the child's stdin, then the peer users
/// (`user:password` lines, see [`RunSecrets::node_dictionary`]), and closes it.
pub fn send_credentials(child: &mut Child, creds: &Credentials, peers: &str) -> anyhow::Result<()> {
    let mut stdin: ChildStdin = child
        .stdin
        .take()
        .context("the node's stdin is not a pipe")?;
    writeln!(stdin, "{}:{}", creds.user, creds.password)
        .and_then(|()| stdin.write_all(peers.as_bytes()))
        .context("handing the credentials to the node")?;
    Ok(())
}

/// What a node started by a secure launcher reads from its stdin.
pub struct StdinSecrets {
    /// The node's own identity (the first line).
    pub credentials: Credentials,
    /// The other lines: the `user:password` lines of the run's nodes, if any.
    pub peers: String,
}

/// Reads [`StdinSecrets`] for `user` from stdin, to its end.
pub fn read_stdin_secrets(user: &str) -> anyhow::Result<StdinSecrets> {
    let mut text = String::new();
    std::io::Read::read_to_string(&mut std::io::stdin(), &mut text)
        .context("reading the credentials from stdin")?;
    let (first, rest) = text.split_once('\n').unwrap_or((text.as_str(), ""));
    let credentials = Credentials::from_text(first, user)
        .map_err(|e| anyhow::anyhow!("credentials on stdin: {e}"))?;
    Ok(StdinSecrets {
        credentials,
        peers: rest.to_owned(),
    })
}

/// A node's peer users file: Zenoh's `usrpwd` reads users from a file only, so the node
/// writes them to a new temporary file (0600, removed on drop), passes its path in the
/// session's settings and drops it once the session is open (the session keeps its users
/// in memory).
pub struct PeerUsers(tempfile::NamedTempFile);

impl PeerUsers {
    /// Writes `text` (`user:password` lines) to a private temporary file.
    pub fn write(text: &str) -> anyhow::Result<Self> {
        let mut f = tempfile::Builder::new()
            .prefix("railcosim-peers-")
            .tempfile()
            .context("creating the peer users file")?;
        f.write_all(text.as_bytes())
            .context("writing the peer users file")?;
        Ok(Self(f))
    }

    /// The session setting naming the file.
    pub fn setting(&self) -> anyhow::Result<(String, String)> {
        Ok((
            "transport/auth/usrpwd/dictionary_file".into(),
            serde_json::to_string(&self.0.path().display().to_string())?,
        ))
    }
}

/// The secrets of a run on the embedded router: `None` when the launcher joins an
/// external router (`connect` not empty: that router's own ACL applies) or with
/// `--insecure` (which prints [`INSECURE_WARNING`]).
pub fn for_embedded_router(
    plan: &LaunchPlan,
    out_dir: &Path,
    connect: &[String],
    insecure: bool,
) -> anyhow::Result<Option<RunSecrets>> {
    if !connect.is_empty() {
        return Ok(None);
    }
    if insecure {
        eprintln!("{INSECURE_WARNING}");
        tracing::warn!("{INSECURE_WARNING}");
        return Ok(None);
    }
    RunSecrets::generate(plan, out_dir).map(Some)
}

/// `base` with the users file and the ACL of `secrets` (`None`: `--insecure`, any session
/// may publish), and the per-session rate limits of [`railcosim_launch::rate_limit`].
pub fn router_options(
    base: &SessionOptions,
    plan: &LaunchPlan,
    run_id: &str,
    secrets: Option<&RunSecrets>,
) -> anyhow::Result<SessionOptions> {
    let mut o = base.clone();
    if let Some(s) = secrets {
        o.overrides.extend(s.router_settings(plan, run_id)?);
    }
    let limits = railcosim_launch::rate_limit::downsampling(plan, run_id, secrets.is_some());
    o.overrides
        .push(("downsampling".into(), limits.to_string()));
    Ok(o)
}

/// Once the embedded router listens on `endpoint`: deletes its users file, writes the
/// foreign clients' configs and `<out>/endpoint`.
pub fn router_opened(
    secrets: Option<&RunSecrets>,
    out_dir: &Path,
    endpoint: &[String],
) -> anyhow::Result<()> {
    if let Some(s) = secrets {
        s.forget_dictionary();
        s.write_client_configs(endpoint)?;
    }
    write_endpoint(out_dir, endpoint)
}

/// The warning `--insecure` prints.
pub const INSECURE_WARNING: &str = "warning: --insecure: the embedded router accepts any local process without credentials, and any of them can publish commands to the dampers";

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    /// The shipped `launch/quarter-bump.toml` with `extra` appended and `sets` applied.
    fn quarter_bump(extra: &str, sets: &[String]) -> LaunchPlan {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/launch/quarter-bump.toml");
        let text = std::fs::read_to_string(path).unwrap();
        LaunchPlan::from_text("q.toml", &format!("{text}\n{extra}"), sets).unwrap()
    }

    #[test]
    fn passwords_are_random_and_files_private() {
        let a = random_password().unwrap();
        assert_eq!(a.len(), 2 * PASSWORD_BYTES);
        assert_ne!(a, random_password().unwrap());
        let tmp = tempfile::tempdir().unwrap();
        let plan = quarter_bump("[access]\nadmins = [\"operator\"]\n", &[]);
        let s = RunSecrets::generate(&plan, tmp.path()).unwrap();
        let dir = tmp.path().join(ACCESS_DIR);
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&dir), 0o700);
        assert!(s.credentials("plant").is_some() && s.credentials("launcher").is_none());
        let settings = s.router_settings(&plan, "r1").unwrap();
        assert_eq!(mode(&s.dictionary_path()), 0o600);
        assert!(settings[1].1.contains("railcosim/r1/plant/state"));
        s.write_client_configs(&["tcp/127.0.0.1:1".into()]).unwrap();
        let op = dir.join("operator.json5");
        assert_eq!(mode(&op), 0o600);
        assert!(
            !dir.join("plant.json5").exists(),
            "nodes get stdin, not a file"
        );
        assert!(zenoh::Config::from_file(&op).is_ok());
        s.forget_dictionary();
        assert!(!s.dictionary_path().exists());
        drop(s);
        assert!(!dir.exists(), "the secrets outlived the run");
    }

    #[test]
    fn the_router_limits_queries_always_and_puts_without_access_control_in_realtime() {
        let limits = |mode: &str, secure: bool| {
            let plan = quarter_bump("", &[format!("run.mode={mode}")]);
            let tmp = tempfile::tempdir().unwrap();
            let s = secure.then(|| RunSecrets::generate(&plan, tmp.path()).unwrap());
            let o = router_options(&SessionOptions::default(), &plan, "r1", s.as_ref()).unwrap();
            assert_eq!(
                o.overrides.iter().any(|(k, _)| k == "access_control"),
                secure
            );
            let (_, d) = o
                .overrides
                .iter()
                .find(|(k, _)| k == "downsampling")
                .unwrap();
            (d.contains("\"queries\""), d.contains("\"hot-path-puts\""))
        };
        assert_eq!(limits("realtime", false), (true, true));
        assert_eq!(limits("lockstep", false), (true, false));
        assert_eq!(limits("realtime", true), (true, false));
    }
}
