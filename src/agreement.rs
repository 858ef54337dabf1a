//! Hosts that agree on what they run (docs/cosim-protocol.md §6, "Hosts that agree").
//!
//! Every launcher of a several-hosts run serves a [`Manifest`] on
//! `railcosim/<run>/control/launcher/<id>`: the nodes it starts, the SHA-256 of its resolved
//! launch file (every key after `--set`, in a canonical order) and its version. The start
//! barrier of every launcher also waits until, for every node of the file, the manifest of
//! the launcher that starts it has been seen and agrees with its own; one that differs ends
//! the run before its start with an error naming both hosts, both hashes (or versions) and
//! the first key that differs. A launcher that starts every node of the file asks nobody.

use railcosim_launch::LaunchPlan;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::time::Duration;
use zenoh::bytes::Encoding;
use zenoh::Wait;

/// What one launcher runs.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    /// The launcher's id in its key: `<host>-<pid>`.
    pub id: String,
    /// Host name of the launcher (`/etc/hostname`, `HOSTNAME`, or `unknown`).
    pub host: String,
    /// The nodes this launcher starts (`--only`).
    pub nodes: Vec<String>,
    /// `railcosim <package version>, wire schema <msgs::SCHEMA_VERSION>`.
    pub version: String,
    /// SHA-256 of [`Manifest::entries`], one `key = value` line each (hex).
    pub hash: String,
    /// The resolved launch file as sorted `(dotted key, TOML value)` pairs.
    pub entries: Vec<(String, String)>,
}

/// How two launchers disagree.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Disagreement {
    /// Different binaries.
    #[error(
        "launcher versions differ: this host ({me_host}, nodes {me_nodes:?}) runs {me}, host \
         {other_host} (nodes {other_nodes:?}) runs {other}; run the same release on every host"
    )]
    Version {
        /// This launcher's host.
        me_host: String,
        /// This launcher's nodes.
        me_nodes: Vec<String>,
        /// This launcher's version.
        me: String,
        /// The other launcher's host.
        other_host: String,
        /// The other launcher's nodes.
        other_nodes: Vec<String>,
        /// The other launcher's version.
        other: String,
    },
    /// Different resolved launch files.
    #[error(
        "launch files differ between hosts: this host ({me_host}, nodes {me_nodes:?}) has \
         {me_hash}, host {other_host} (nodes {other_nodes:?}) has {other_hash}; first \
         differing key: {key} = {mine} here, {theirs} there"
    )]
    LaunchFile {
        /// This launcher's host.
        me_host: String,
        /// This launcher's nodes.
        me_nodes: Vec<String>,
        /// This launcher's hash.
        me_hash: String,
        /// The other launcher's host.
        other_host: String,
        /// The other launcher's nodes.
        other_nodes: Vec<String>,
        /// The other launcher's hash.
        other_hash: String,
        /// The first key (in sorted order) whose value differs or that one side lacks.
        key: String,
        /// Its value here (`(absent)` if missing).
        mine: String,
        /// Its value there (`(absent)` if missing).
        theirs: String,
    },
}

/// This build's version string.
pub fn version() -> String {
    format!(
        "railcosim {}, wire schema {}",
        env!("CARGO_PKG_VERSION"),
        railcosim_msgs::SCHEMA_VERSION
    )
}

fn host_name() -> String {
    std::fs::read_to_string("/etc/hostname")
        .ok()
        .map(|s| s.trim().to_owned())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

/// `text` reduced to the characters a key segment may hold (`[A-Za-z0-9_.-]`).
fn key_safe(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Every leaf of `v` as `(dotted key, TOML value)`, keys sorted (arrays are leaves).
fn flatten(prefix: &str, v: &toml::Value, out: &mut Vec<(String, String)>) {
    match v {
        toml::Value::Table(t) => {
            let mut keys: Vec<&String> = t.keys().collect();
            keys.sort();
            for k in keys {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, &t[k], out);
            }
        }
        leaf => out.push((prefix.to_owned(), leaf.to_string())),
    }
}

/// The resolved launch file `resolved_toml` as sorted entries.
pub fn entries(resolved_toml: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    if let Ok(v) = resolved_toml.parse::<toml::Table>() {
        flatten("", &toml::Value::Table(v), &mut out);
    }
    out
}

fn hash(entries: &[(String, String)]) -> String {
    let mut h = Sha256::new();
    for (k, v) in entries {
        h.update(k.as_bytes());
        h.update(b" = ");
        h.update(v.as_bytes());
        h.update(b"\n");
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

impl Manifest {
    /// The manifest of this launcher of `plan`, starting `nodes`.
    pub fn new(plan: &LaunchPlan, nodes: &[&str]) -> Self {
        let host = host_name();
        let entries = entries(&plan.resolved_toml);
        Self {
            id: key_safe(&format!("{host}-{}", std::process::id())),
            host,
            nodes: nodes.iter().map(|n| n.to_string()).collect(),
            version: version(),
            hash: hash(&entries),
            entries,
        }
    }

    /// Whether `other` runs what this launcher runs.
    pub fn check(&self, other: &Manifest) -> Result<(), Box<Disagreement>> {
        if self.version != other.version {
            return Err(Box::new(Disagreement::Version {
                me_host: self.host.clone(),
                me_nodes: self.nodes.clone(),
                me: self.version.clone(),
                other_host: other.host.clone(),
                other_nodes: other.nodes.clone(),
                other: other.version.clone(),
            }));
        }
        // The other side's hash is recomputed: a manifest whose entries do not match its
        // own hash is a difference too.
        if self.hash == other.hash && hash(&other.entries) == other.hash {
            return Ok(());
        }
        let (key, mine, theirs) = first_difference(&self.entries, &other.entries)
            .unwrap_or_else(|| ("(none: the hash differs)".into(), "-".into(), "-".into()));
        Err(Box::new(Disagreement::LaunchFile {
            me_host: self.host.clone(),
            me_nodes: self.nodes.clone(),
            me_hash: self.hash.clone(),
            other_host: other.host.clone(),
            other_nodes: other.nodes.clone(),
            other_hash: other.hash.clone(),
            key,
            mine,
            theirs,
        }))
    }
}

/// The first key, in sorted order, whose value differs or that only one side has.
fn first_difference(
    a: &[(String, String)],
    b: &[(String, String)],
) -> Option<(String, String, String)> {
    let absent = || "(absent)".to_owned();
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        match (a.get(i), b.get(j)) {
            (Some(x), Some(y)) if x.0 == y.0 => {
                if x.1 != y.1 {
                    return Some((x.0.clone(), x.1.clone(), y.1.clone()));
                }
                i += 1;
                j += 1;
            }
            (Some(x), Some(y)) if x.0 < y.0 => return Some((x.0.clone(), x.1.clone(), absent())),
            (Some(_), Some(y)) => return Some((y.0.clone(), absent(), y.1.clone())),
            (Some(x), None) => return Some((x.0.clone(), x.1.clone(), absent())),
            (None, Some(y)) => return Some((y.0.clone(), absent(), y.1.clone())),
            (None, None) => break,
        }
    }
    None
}

/// What the barrier knows of the other launchers: the nodes covered by agreeing manifests.
#[derive(Debug, Default)]
pub struct Agreement {
    covered: BTreeSet<String>,
}

impl Agreement {
    /// Starts with this launcher's own nodes.
    pub fn new(mine: &Manifest) -> Self {
        Self {
            covered: mine.nodes.iter().cloned().collect(),
        }
    }

    /// Takes a manifest received from another launcher (its own is ignored).
    pub fn add(&mut self, mine: &Manifest, other: &Manifest) -> Result<(), Box<Disagreement>> {
        if other.id == mine.id {
            return Ok(());
        }
        mine.check(other)?;
        self.covered.extend(other.nodes.iter().cloned());
        Ok(())
    }

    /// Whether every one of `nodes` is started by an agreeing launcher.
    pub fn covers<'a>(&self, mut nodes: impl Iterator<Item = &'a String>) -> bool {
        nodes.all(|n| self.covered.contains(n))
    }
}

/// Answers the queries for this launcher's manifest until the returned queryable drops.
pub fn serve(
    session: &zenoh::Session,
    run_id: &str,
    manifest: &Manifest,
) -> anyhow::Result<zenoh::query::Queryable<()>> {
    let body = serde_json::to_vec(manifest)?;
    let key = railcosim_msgs::keys::launcher(run_id, &manifest.id);
    let reply_key = key.clone();
    session
        .declare_queryable(key)
        .callback(move |q| {
            let r = q
                .reply(reply_key.clone(), body.clone())
                .encoding(Encoding::APPLICATION_JSON)
                .wait();
            if let Err(e) = r {
                tracing::warn!("launcher manifest reply failed: {e}");
            }
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))
}

/// Asks every launcher of `run_id` for its manifest (waiting at most [`ASK_TIMEOUT`]) and
/// adds each to `agreed`; the first disagreement is the error.
pub fn ask(
    session: &zenoh::Session,
    run_id: &str,
    mine: &Manifest,
    agreed: &mut Agreement,
) -> anyhow::Result<()> {
    let replies = session
        .get(railcosim_msgs::keys::launchers_all(run_id))
        .timeout(ASK_TIMEOUT)
        .wait()
        .map_err(|e| anyhow::anyhow!("zenoh: {e}"))?;
    while let Ok(reply) = replies.recv() {
        let Ok(sample) = reply.result() else {
            continue;
        };
        match serde_json::from_slice::<Manifest>(&sample.payload().to_bytes()) {
            Ok(m) => agreed.add(mine, &m)?,
            Err(e) => tracing::warn!("unreadable launcher manifest on {}: {e}", sample.key_expr()),
        }
    }
    Ok(())
}

/// Longest wait for the launchers' answers to one [`ask`].
pub const ASK_TIMEOUT: Duration = Duration::from_millis(500);

/// How long a launcher that found a disagreement keeps serving its manifest before it
/// exits: launchers started at about the same time (the usual way: one command per host)
/// then still find the difference themselves, or get the stop, instead of waiting for a
/// launcher that is gone. Its barrier asks every 200 ms, so 3 s are 15 chances.
pub const LINGER: Duration = Duration::from_secs(3);

/// Waits [`LINGER`] (the caller keeps its [`serve`] queryable alive meanwhile).
pub fn linger() {
    std::thread::sleep(LINGER);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest(sets: &[&str], nodes: &[&str]) -> Manifest {
        let text = include_str!("../launch/quarter-bump.toml");
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let plan = LaunchPlan::from_text("quarter-bump.toml", text, &sets).unwrap();
        Manifest::new(&plan, nodes)
    }

    #[test]
    fn equal_files_agree_and_cover_their_nodes() {
        let a = manifest(&["run.duration=6"], &["plant", "track", "damper"]);
        let mut b = manifest(&["run.duration=6"], &["controller", "recorder"]);
        b.id = "other-1".into();
        b.host = "hostB".into();
        assert_eq!(a.hash, b.hash);
        assert_eq!(a.hash.len(), 64);
        let mut agreed = Agreement::new(&a);
        let all: Vec<String> = ["track", "plant", "damper", "controller", "recorder"]
            .map(String::from)
            .to_vec();
        assert!(!agreed.covers(all.iter()));
        agreed.add(&a, &b).unwrap();
        assert!(agreed.covers(all.iter()));
    }

    #[test]
    fn a_different_file_names_both_hashes_and_the_first_key() {
        let a = manifest(&["run.duration=6"], &["plant"]);
        let mut b = manifest(&["run.duration=6", "run.seed=2"], &["controller"]);
        b.host = "hostB".into();
        let e = a.check(&b).unwrap_err();
        match &*e {
            Disagreement::LaunchFile {
                key, mine, theirs, ..
            } => assert_eq!(
                (key.as_str(), mine.as_str(), theirs.as_str()),
                ("run.seed", "1", "2")
            ),
            other => panic!("{other:?}"),
        }
        let text = e.to_string();
        assert!(text.contains(&a.hash) && text.contains(&b.hash), "{text}");
        assert!(
            text.contains("hostB") && text.contains("controller"),
            "{text}"
        );
    }

    #[test]
    fn a_key_only_one_side_has_is_named() {
        let a = vec![
            ("a".to_owned(), "1".to_owned()),
            ("c".to_owned(), "3".to_owned()),
        ];
        let b = vec![
            ("a".to_owned(), "1".to_owned()),
            ("b".to_owned(), "2".to_owned()),
            ("c".to_owned(), "3".to_owned()),
        ];
        assert_eq!(
            first_difference(&a, &b),
            Some(("b".into(), "(absent)".into(), "2".into()))
        );
        assert_eq!(
            first_difference(&b, &a),
            Some(("b".into(), "2".into(), "(absent)".into()))
        );
        assert_eq!(first_difference(&a, &a), None);
    }

    #[test]
    fn another_version_is_refused_before_the_file_is_compared() {
        let a = manifest(&["run.duration=6"], &["plant"]);
        let mut b = a.clone();
        b.id = "b-2".into();
        b.version = "railcosim 9.9.9, wire schema 1".into();
        let e = a.check(&b).unwrap_err();
        assert!(matches!(*e, Disagreement::Version { .. }), "{e}");
        assert!(e.to_string().contains("9.9.9"), "{e}");
        // A manifest whose entries do not give its hash is refused too.
        let mut c = a.clone();
        c.entries[0].1 = "tampered".into();
        assert!(matches!(
            a.check(&c).map_err(|e| *e),
            Err(Disagreement::LaunchFile { .. })
        ));
    }

    #[test]
    fn key_order_in_the_file_does_not_matter() {
        let x = entries("[run]\ndt = 0.001\nseed = 1\n[nodes.a]\nkind = \"plant\"\n");
        let y = entries("[nodes.a]\nkind = \"plant\"\n[run]\nseed = 1\ndt = 0.001\n");
        assert_eq!(x, y);
        assert_eq!(hash(&x), hash(&y));
        assert_eq!(key_safe("lab host/1"), "lab_host_1");
    }
}
