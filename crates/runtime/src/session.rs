//! Opening Zenoh sessions: mode, endpoints, a JSON5 config file, the transport lease and
//! congestion bounds, and user/password authentication.
//!
//! Precedence, lowest first: Zenoh's defaults, the project defaults ([`LinkTuning::PROJECT`]
//! and multicast scouting off, only when no config file is given), the config file, then
//! every explicit option of [`SessionOptions`] (mode, endpoints, tuning, credentials,
//! `overrides`). So a shared config file can carry the ACL-side settings of a host while
//! each process still sets its own identity.
//!
//! **Lease.** Zenoh declares a link dead when nothing arrived on it for the *other side's*
//! lease; the default, 10 s, is far too long for a 1 kHz loop. The project default is
//! 1000 ms with 4 keep-alives per lease (one every 250 ms), so a cut link is detected, and
//! the liveliness tokens behind it are dropped, about 1 s after its last message
//! (docs/cosim-protocol.md §6). A killed process closes its TCP connection and is seen at once.
//!
//! **TLS.** `tls/...` endpoints (Zenoh's `transport_tls`) take their certificates from the
//! config file's `transport/link/tls` section (`root_ca_certificate`,
//! `connect_certificate`, `connect_private_key`, `verify_name_on_connect`; relative paths
//! from the process's working folder): `launch/hosts/session-tls.json5` is the session side,
//! `launch/hosts/router-tls.json5` the router side (docs/several-hosts.md, "TLS"). The
//! explicit options above still apply on top, so one file serves every process of a host.

use std::path::{Path, PathBuf};
use zenoh::{Session, Wait};

/// Transport timing of a session. `None` keeps the config file's (or Zenoh's) value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LinkTuning {
    /// Lease announced to the other side of each link [ms]: it closes the link after that
    /// long without traffic (`transport/link/tx/lease`).
    pub lease_ms: Option<u64>,
    /// Keep-alive messages per lease (`transport/link/tx/keep_alive`).
    pub keep_alive: Option<u32>,
    /// Longest wait for queue space before a `Drop` message is dropped [us]
    /// (`.../congestion_control/drop/wait_before_drop`, Zenoh default 1000).
    pub wait_before_drop_us: Option<u64>,
    /// Longest wait for queue space before a `Block` message closes the link [us]
    /// (`.../congestion_control/block/wait_before_close`, Zenoh default 5 000 000).
    pub wait_before_close_us: Option<u64>,
    /// Batches the transmit queue of the data priority holds, 1..=16
    /// (`transport/link/tx/queue/size/data`, Zenoh default 2; allocated lazily).
    pub queue_data: Option<usize>,
}

impl LinkTuning {
    /// Project default for sessions without a config file: 1 s lease, 4 keep-alives, and
    /// a data queue of 16 batches. Every `express` message takes a batch of its own, so
    /// Zenoh's 2 batches drop the third `Drop` message a node publishes while its
    /// transmit thread waits for a CPU (measured: a realtime controller catching up 4
    /// ticks after a stall lost 4 commands on the way to the recorder); 16 hold a catch-up
    /// burst.
    pub const PROJECT: LinkTuning = LinkTuning {
        lease_ms: Some(1000),
        keep_alive: Some(4),
        wait_before_drop_us: None,
        wait_before_close_us: None,
        queue_data: Some(16),
    };

    /// Failure-detection time of a cut link with this lease [ms] (the lease itself: the
    /// link is closed that long after its last received message).
    pub fn detection_ms(&self) -> u64 {
        self.lease_ms.unwrap_or(10_000)
    }
}

/// User/password identity of a session (Zenoh `usrpwd` authentication).
#[derive(Clone, PartialEq, Eq)]
pub struct Credentials {
    /// User name (the ACL subject `usernames` entry).
    pub user: String,
    /// Password.
    pub password: String,
}

impl std::fmt::Debug for Credentials {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Credentials {{ user: {:?}, password: <hidden> }}",
            self.user
        )
    }
}

/// Why a session could not be opened or a credentials file not read.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The credentials file is unreadable or has no entry for the user.
    #[error("credentials file {file}: {reason}")]
    Credentials {
        /// The file.
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// A config value was refused.
    #[error("zenoh config {key} = {value}: {reason}")]
    Config {
        /// Config key.
        key: String,
        /// Value (JSON5).
        value: String,
        /// Zenoh's reason.
        reason: String,
    },
    /// The config file was refused.
    #[error("zenoh config file {file}: {reason}")]
    ConfigFile {
        /// The file.
        file: String,
        /// Zenoh's reason.
        reason: String,
    },
    /// Zenoh could not open the session (no router at the endpoints, authentication
    /// refused, port taken, ...).
    #[error(
        "cannot open the zenoh session ({mode}, connect {connect:?}, listen {listen:?}): {reason}"
    )]
    Open {
        /// Session mode.
        mode: String,
        /// Connect endpoints.
        connect: Vec<String>,
        /// Listen endpoints.
        listen: Vec<String>,
        /// Zenoh's reason.
        reason: String,
    },
}

impl Credentials {
    /// Reads `user`'s password from `file`, one `user:password` entry per line (the format
    /// of Zenoh's `usrpwd` dictionary file; blank lines and lines starting with `#` are
    /// skipped here, but Zenoh's own dictionary reader refuses `#` lines, so a file that
    /// also serves a router must have none). A host keeps only the identities of its own
    /// processes in its file.
    pub fn from_file(file: &Path, user: &str) -> Result<Self, SessionError> {
        let err = |reason: String| SessionError::Credentials {
            file: file.display().to_string(),
            reason,
        };
        let text = std::fs::read_to_string(file).map_err(|e| err(format!("cannot read: {e}")))?;
        Self::from_text(&text, user).map_err(err)
    }

    /// [`Credentials::from_file`] on the file's text.
    pub fn from_text(text: &str, user: &str) -> Result<Self, String> {
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let (u, p) = line
                .split_once(':')
                .ok_or_else(|| format!("line {}: expected user:password", i + 1))?;
            if u.trim() == user {
                let password = p.trim();
                if password.is_empty() {
                    return Err(format!("line {}: empty password for user {user:?}", i + 1));
                }
                return Ok(Self {
                    user: user.to_owned(),
                    password: password.to_owned(),
                });
            }
        }
        Err(format!("no entry for user {user:?}"))
    }
}

/// Everything needed to open a session.
#[derive(Debug, Clone, Default)]
pub struct SessionOptions {
    /// Zenoh config file (JSON5).
    pub config_file: Option<PathBuf>,
    /// `router`, `peer` or `client`; empty keeps the file's mode.
    pub mode: String,
    /// Listen endpoints (replace the file's when not empty).
    pub listen: Vec<String>,
    /// Connect endpoints (replace the file's when not empty).
    pub connect: Vec<String>,
    /// Transport timing; [`LinkTuning::PROJECT`] fills the gaps when there is no file.
    pub link: LinkTuning,
    /// User/password identity.
    pub auth: Option<Credentials>,
    /// Further `(key, JSON5 value)` settings, applied last (`railcosim router --cfg`).
    pub overrides: Vec<(String, String)>,
}

impl SessionOptions {
    /// The Zenoh config these options describe.
    pub fn to_config(&self) -> Result<zenoh::Config, SessionError> {
        let mut c = match &self.config_file {
            Some(p) => zenoh::Config::from_file(p).map_err(|e| SessionError::ConfigFile {
                file: p.display().to_string(),
                reason: e.to_string(),
            })?,
            None => zenoh::Config::default(),
        };
        let set = |c: &mut zenoh::Config, key: &str, value: String| {
            c.insert_json5(key, &value)
                .map_err(|e| SessionError::Config {
                    key: key.to_owned(),
                    value: value.clone(),
                    reason: e.to_string(),
                })
        };
        let json = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
        if !self.mode.is_empty() {
            set(&mut c, "mode", format!("{:?}", self.mode))?;
        }
        let mut link = self.link;
        if self.config_file.is_none() {
            set(&mut c, "scouting/multicast/enabled", "false".into())?;
            let d = LinkTuning::PROJECT;
            link.lease_ms = link.lease_ms.or(d.lease_ms);
            link.keep_alive = link.keep_alive.or(d.keep_alive);
            link.queue_data = link.queue_data.or(d.queue_data);
        }
        if !self.listen.is_empty() {
            set(&mut c, "listen/endpoints", json(&self.listen))?;
        }
        if !self.connect.is_empty() {
            set(&mut c, "connect/endpoints", json(&self.connect))?;
        }
        if let Some(v) = link.lease_ms {
            set(&mut c, "transport/link/tx/lease", v.to_string())?;
        }
        if let Some(v) = link.keep_alive {
            set(&mut c, "transport/link/tx/keep_alive", v.to_string())?;
        }
        if let Some(v) = link.queue_data {
            set(&mut c, "transport/link/tx/queue/size/data", v.to_string())?;
        }
        let cc = "transport/link/tx/queue/congestion_control";
        if let Some(v) = link.wait_before_drop_us {
            set(
                &mut c,
                &format!("{cc}/drop/wait_before_drop"),
                v.to_string(),
            )?;
        }
        if let Some(v) = link.wait_before_close_us {
            set(
                &mut c,
                &format!("{cc}/block/wait_before_close"),
                v.to_string(),
            )?;
        }
        if let Some(a) = &self.auth {
            let q = |s: &str| serde_json::to_string(s).unwrap_or_default();
            set(&mut c, "transport/auth/usrpwd/user", q(&a.user))?;
            set(&mut c, "transport/auth/usrpwd/password", q(&a.password))?;
        }
        for (k, v) in &self.overrides {
            set(&mut c, k, v.clone())?;
        }
        Ok(c)
    }

    /// Opens the session.
    pub fn open(&self) -> Result<Session, SessionError> {
        let c = self.to_config()?;
        zenoh::open(c).wait().map_err(|e| SessionError::Open {
            mode: self.mode.clone(),
            connect: self.connect.clone(),
            listen: self.listen.clone(),
            reason: e.to_string(),
        })
    }
}

/// Parses a `KEY:VALUE` setting (zenohd's `--cfg` form; VALUE is JSON5, e.g.
/// `transport/link/tx/lease:1000` or `transport/auth/usrpwd/dictionary_file:"users.txt"`).
pub fn parse_cfg(s: &str) -> Result<(String, String), String> {
    let (k, v) = s
        .split_once(':')
        .ok_or_else(|| format!("--cfg {s:?}: expected KEY:VALUE (VALUE in JSON5)"))?;
    let (k, v) = (k.trim(), v.trim());
    if k.is_empty() || v.is_empty() {
        return Err(format!("--cfg {s:?}: empty key or value"));
    }
    Ok((k.to_owned(), v.to_owned()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn credentials_lookup() {
        let text = "# host A\nplant: pw-plant\n\ntrack:pw-track\n";
        let c = Credentials::from_text(text, "track").unwrap();
        assert_eq!(
            (c.user.as_str(), c.password.as_str()),
            ("track", "pw-track")
        );
        assert_eq!(
            Credentials::from_text(text, "plant").unwrap().password,
            "pw-plant"
        );
        assert!(Credentials::from_text(text, "controller")
            .unwrap_err()
            .contains("no entry"));
        assert!(Credentials::from_text("plant pw", "plant")
            .unwrap_err()
            .contains("line 1"));
        assert!(Credentials::from_text("plant:", "plant")
            .unwrap_err()
            .contains("empty password"));
        assert!(
            !format!("{c:?}").contains("pw-track"),
            "the password must not be logged"
        );
    }

    #[test]
    fn project_defaults_only_without_a_file() {
        let o = SessionOptions {
            mode: "client".into(),
            connect: vec!["tcp/127.0.0.1:7447".into()],
            ..Default::default()
        };
        let c = o.to_config().unwrap();
        assert_eq!(c.get_json("transport/link/tx/lease").unwrap(), "1000");
        assert_eq!(c.get_json("transport/link/tx/keep_alive").unwrap(), "4");
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
        assert_eq!(
            c.get_json("transport/link/tx/queue/size/data").unwrap(),
            "16"
        );
        assert_eq!(c.get_json("mode").unwrap(), "\"client\"");
        let o = SessionOptions {
            link: LinkTuning {
                lease_ms: Some(500),
                wait_before_close_us: Some(2000),
                ..Default::default()
            },
            auth: Some(Credentials {
                user: "plant".into(),
                password: "pw".into(),
            }),
            overrides: vec![("transport/link/tx/batch_size".into(), "8192".into())],
            ..Default::default()
        };
        let c = o.to_config().unwrap();
        assert_eq!(c.get_json("transport/link/tx/lease").unwrap(), "500");
        assert_eq!(
            c.get_json("transport/link/tx/queue/congestion_control/block/wait_before_close")
                .unwrap(),
            "2000"
        );
        assert_eq!(
            c.get_json("transport/auth/usrpwd/user").unwrap(),
            "\"plant\""
        );
        assert_eq!(c.get_json("transport/link/tx/batch_size").unwrap(), "8192");
        assert_eq!(LinkTuning::PROJECT.detection_ms(), 1000);
    }

    #[test]
    fn tls_settings_come_from_the_file_and_options_apply_on_top() {
        let file =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch/hosts/session-tls.json5");
        let o = SessionOptions {
            config_file: Some(file),
            mode: "client".into(),
            connect: vec!["tls/10.0.0.1:7447".into()],
            auth: Some(Credentials {
                user: "recorder".into(),
                password: "pw".into(),
            }),
            ..Default::default()
        };
        let c = o.to_config().unwrap();
        let tls = "transport/link/tls";
        assert_eq!(
            c.get_json(&format!("{tls}/connect_certificate")).unwrap(),
            "\"certs/node.pem\""
        );
        assert_eq!(
            c.get_json(&format!("{tls}/root_ca_certificate")).unwrap(),
            "\"certs/ca.pem\""
        );
        assert_eq!(
            c.get_json(&format!("{tls}/verify_name_on_connect"))
                .unwrap(),
            "true"
        );
        assert_eq!(
            c.get_json("connect/endpoints").unwrap(),
            "[\"tls/10.0.0.1:7447\"]"
        );
        assert_eq!(
            c.get_json("transport/auth/usrpwd/user").unwrap(),
            "\"recorder\""
        );
        assert_eq!(c.get_json("transport/link/tx/lease").unwrap(), "1000");
    }

    #[test]
    fn bad_settings_are_named() {
        let o = SessionOptions {
            overrides: vec![("transport/link/tx/lease".into(), "\"soon\"".into())],
            ..Default::default()
        };
        let e = o.to_config().unwrap_err().to_string();
        assert!(e.contains("transport/link/tx/lease"), "{e}");
        assert_eq!(
            parse_cfg("a/b: 3").unwrap(),
            ("a/b".to_owned(), "3".to_owned())
        );
        assert!(parse_cfg("a/b").is_err());
        let missing = SessionOptions {
            config_file: Some("/nonexistent/zenoh.json5".into()),
            ..Default::default()
        };
        assert!(missing
            .to_config()
            .unwrap_err()
            .to_string()
            .contains("/nonexistent/zenoh.json5"));
    }
}
