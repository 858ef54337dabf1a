//! The Zenoh access control of a run, derived from the launch file's graph.
//!
//! Every identity is a Zenoh `usrpwd` user name; the router applies these rules to what a
//! session sends it (`ingress`), default deny:
//!
//! - **a node** (user = node name) publishes only its own output ports
//!   (`<run>/<node>/<port>`, [`crate::NodeKind::outputs`]), its events, its own completion report
//!   and its own liveliness token; it subscribes only to its wired inputs (a damper's
//!   `command` input is every node's command port, `<run>/*/command`, so a controller can
//!   be swapped in), its pacing source, and the control keys every node needs (start, stop,
//!   done reports, events, liveliness); it serves its own summary and admin queryables. A
//!   recorder also publishes its JSON side-channels (`<run>/<node>/**`,
//!   `<run>/recorder/{progress,indices,summary}`). A controller may ask for the start
//!   signal (a respawned controller joins with that query).
//! - **a monitor** (`monitor`, and `[access] monitors`) subscribes to everything of the run
//!   and queries summaries; it publishes nothing and sends no admin request.
//! - **an admin** (`[access] admins`) has a monitor's rights plus admin queries
//!   (`<run>/*/admin/*`, the live controller swap). Nobody else may send one.
//! - **a foreign controller** (`[access] controllers`, e.g. a Python controller under test)
//!   reads like a monitor and publishes only its own command port and liveliness token.
//! - **the launcher** (`launcher`; only a router the launcher joins with `--connect` sees
//!   it, the embedded router *is* the launcher's session) publishes start and stop,
//!   answers start queries, and serves and asks for the launchers' manifests (the hosts'
//!   agreement on the launch file).
//! - **routers** of a multi-host run (`router`, and a spoke's uplink interface) relay
//!   everything: each router checks the sessions that connect to it.
//!
//! The router forwards everything of the run to every identity (`egress`): a session only
//! receives what it was allowed to subscribe to or query.

use crate::{LaunchPlan, PlannedNode};
use railcosim_msgs::{keys, MsgKind};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

/// `[access]` of a launch file: identities beyond the nodes. Every name is a Zenoh user
/// name (1-16 characters of `[A-Za-z0-9_-]`, the sender-id alphabet) that is no node name.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccessSection {
    /// Read-only identities besides `monitor`, which every run has.
    #[serde(default)]
    pub monitors: Vec<String>,
    /// Identities that may send admin queries (live swap); they also read everything.
    #[serde(default)]
    pub admins: Vec<String>,
    /// Foreign controllers (a process outside the launch file publishing
    /// `<run>/<id>/command`). The launcher's start barrier waits for their liveliness
    /// token `<run>/alive/<id>` as for a node's.
    #[serde(default)]
    pub controllers: Vec<String>,
}

impl AccessSection {
    /// No extra identity.
    pub fn is_empty(&self) -> bool {
        self.monitors.is_empty() && self.admins.is_empty() && self.controllers.is_empty()
    }
}

/// The read-only identity every run has.
pub const MONITOR: &str = "monitor";
/// The launcher's identity on a router it joins.
pub const LAUNCHER: &str = "launcher";
/// The identity of a router that logs in to another router.
pub const ROUTER: &str = "router";

/// A bad `[access]` entry.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AclError {
    /// Not usable as a Zenoh user and sender id.
    #[error("[access] {list}: {name:?} is not 1-16 characters of [A-Za-z0-9_-]")]
    BadName {
        /// Which list.
        list: &'static str,
        /// The entry.
        name: String,
    },
    /// Two roles, or a role and a node, share a name.
    #[error("[access] {list}: {name:?} is already a node or another identity of the run")]
    Duplicate {
        /// Which list.
        list: &'static str,
        /// The entry.
        name: String,
    },
}

/// What one identity is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Role<'a> {
    /// A node of the launch file.
    Node(&'a PlannedNode),
    /// Read-only.
    Monitor,
    /// Read-only plus admin queries.
    Admin,
    /// A controller outside the launch file.
    ForeignController,
    /// A launcher of the run.
    Launcher,
}

/// Every identity of the plan, in a stable order: the launcher, the nodes, then the
/// `monitor`, the extra monitors, admins and foreign controllers. Checks the names.
pub fn identities(plan: &LaunchPlan) -> Result<Vec<(String, Role<'_>)>, AclError> {
    let mut out: Vec<(String, Role<'_>)> = vec![(LAUNCHER.to_owned(), Role::Launcher)];
    out.extend(plan.nodes.iter().map(|n| (n.name.clone(), Role::Node(n))));
    out.push((MONITOR.to_owned(), Role::Monitor));
    let a = &plan.launch.access;
    let lists: [(&'static str, &Vec<String>, Role<'_>); 3] = [
        ("monitors", &a.monitors, Role::Monitor),
        ("admins", &a.admins, Role::Admin),
        ("controllers", &a.controllers, Role::ForeignController),
    ];
    for (list, names, role) in lists {
        for name in names {
            let ok = (1..=16).contains(&name.len())
                && name
                    .bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
            if !ok {
                return Err(AclError::BadName {
                    list,
                    name: name.clone(),
                });
            }
            if name == ROUTER || out.iter().any(|(n, _)| n == name) {
                return Err(AclError::Duplicate {
                    list,
                    name: name.clone(),
                });
            }
            out.push((name.clone(), role));
        }
    }
    Ok(out)
}

/// Ingress permissions of one identity: key expressions per group of Zenoh messages.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Grants {
    /// `put`.
    pub put: Vec<String>,
    /// `declare_subscriber`.
    pub subscribe: Vec<String>,
    /// `declare_liveliness_subscriber` and `liveliness_query`.
    pub watch_liveliness: Vec<String>,
    /// `liveliness_token`.
    pub token: Vec<String>,
    /// `declare_queryable` and `reply`.
    pub serve: Vec<String>,
    /// `query`.
    pub query: Vec<String>,
}

/// What `role` may send for run `run` (`*` in a file for any run).
pub fn grants(plan: &LaunchPlan, run: &str, name: &str, role: Role<'_>) -> Grants {
    let all = format!("{}/{run}/**", keys::ROOT);
    let reader = || Grants {
        subscribe: vec![all.clone()],
        watch_liveliness: vec![keys::alive_all(run)],
        query: vec![
            keys::port(run, "*", "summary"),
            keys::summary(run),
            keys::port(run, "*", "indices"),
        ],
        ..Default::default()
    };
    match role {
        Role::Node(n) => node_grants(plan, run, n),
        Role::Monitor => reader(),
        Role::Admin => {
            let mut g = reader();
            g.query.push(keys::admin(run, "*", "*"));
            g
        }
        Role::ForeignController => {
            let mut g = reader();
            g.put = vec![keys::port(run, name, MsgKind::Command.port())];
            g.token = vec![keys::alive(run, name)];
            g
        }
        Role::Launcher => Grants {
            put: vec![keys::start(run), keys::stop(run), keys::done_ack(run, "*")],
            subscribe: vec![
                keys::start(run),
                keys::stop(run),
                keys::done_all(run),
                keys::progress(run),
            ],
            watch_liveliness: vec![keys::alive_all(run)],
            serve: vec![keys::start(run), keys::launchers_all(run)],
            query: vec![keys::launchers_all(run)],
            ..Default::default()
        },
    }
}

fn node_grants(plan: &LaunchPlan, run: &str, n: &PlannedNode) -> Grants {
    let own = |port: &str| keys::port(run, &n.name, port);
    let mut put: Vec<String> = n.kind.outputs().iter().map(|k| own(k.port())).collect();
    put.push(keys::events(run));
    put.push(keys::done(run, &n.name));
    let mut serve = vec![own("summary"), own("admin/*")];
    if n.kind.spec().caps.summary {
        put.push(own("**"));
        put.extend([keys::progress(run), keys::indices(run), keys::summary(run)]);
        serve.push(keys::summary(run));
    }
    let mut subscribe: Vec<String> = n
        .inputs
        .iter()
        .map(|(kind, src)| match kind {
            MsgKind::Command => keys::any_node_port(run, kind.port()),
            _ => keys::port(run, src, kind.port()),
        })
        .collect();
    if let Some((src, kind)) = plan.pace_source(&n.name) {
        subscribe.push(keys::port(run, &src, kind.port()));
    }
    subscribe.extend([
        keys::start(run),
        keys::stop(run),
        keys::done_all(run),
        keys::done_ack(run, &n.name),
        keys::events(run),
    ]);
    subscribe.sort();
    subscribe.dedup();
    let query = if n.kind.spec().caps.joinable {
        vec![keys::start(run)]
    } else {
        Vec::new()
    };
    Grants {
        put,
        subscribe,
        watch_liveliness: vec![keys::alive_all(run)],
        token: vec![keys::alive(run, &n.name)],
        serve,
        query,
    }
}

/// Every Zenoh message kind the ACL knows.
const EVERY_MESSAGE: [&str; 9] = [
    "put",
    "delete",
    "declare_subscriber",
    "query",
    "reply",
    "declare_queryable",
    "liveliness_token",
    "liveliness_query",
    "declare_liveliness_subscriber",
];

/// A router that relays the run: by user name (`usernames`) or by the interface of a link
/// it opened itself (`interfaces`, a spoke's uplink).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Relay {
    /// A router logging in with this user name.
    User(String),
    /// Links on this network interface.
    Interface(String),
}

/// The `access_control` section for run `run` (`*`: any run), with `relays` allowed to
/// carry everything.
pub fn access_control(plan: &LaunchPlan, run: &str, relays: &[Relay]) -> Result<Value, AclError> {
    let ids = identities(plan)?;
    let mut rules = vec![json!({
        "id": "receive", "messages": EVERY_MESSAGE, "flows": ["egress"],
        "permission": "allow", "key_exprs": [format!("{}/{run}/**", keys::ROOT)],
    })];
    let mut subjects = Vec::new();
    let mut policies = Vec::new();
    let names: Vec<&str> = ids.iter().map(|(n, _)| n.as_str()).collect();
    policies.push(json!({ "id": "receive", "rules": ["receive"], "subjects": names }));
    for (name, role) in &ids {
        subjects.push(json!({ "id": name, "usernames": [name] }));
        let g = grants(plan, run, name, *role);
        let groups: [(&str, &[&str], &Vec<String>); 6] = [
            ("put", &["put"], &g.put),
            ("subscribe", &["declare_subscriber"], &g.subscribe),
            (
                "liveliness",
                &["declare_liveliness_subscriber", "liveliness_query"],
                &g.watch_liveliness,
            ),
            ("token", &["liveliness_token"], &g.token),
            ("serve", &["declare_queryable", "reply"], &g.serve),
            ("query", &["query"], &g.query),
        ];
        let mut ids_of_rules = Vec::new();
        for (what, messages, key_exprs) in groups {
            if key_exprs.is_empty() {
                continue;
            }
            let id = format!("{name}-{what}");
            rules.push(json!({
                "id": id, "messages": messages, "flows": ["ingress"],
                "permission": "allow", "key_exprs": key_exprs,
            }));
            ids_of_rules.push(id);
        }
        policies.push(json!({ "id": name, "rules": ids_of_rules, "subjects": [name] }));
    }
    if !relays.is_empty() {
        rules.push(json!({
            "id": "relay", "messages": EVERY_MESSAGE, "flows": ["ingress", "egress"],
            "permission": "allow", "key_exprs": ["**"],
        }));
        let mut relay_ids = Vec::new();
        for (i, r) in relays.iter().enumerate() {
            let id = format!("relay-{i}");
            subjects.push(match r {
                Relay::User(u) => json!({ "id": id, "usernames": [u] }),
                Relay::Interface(f) => json!({ "id": id, "interfaces": [f] }),
            });
            relay_ids.push(id);
        }
        policies.push(json!({ "id": "relay", "rules": ["relay"], "subjects": relay_ids }));
    }
    Ok(json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(extra: &str) -> LaunchPlan {
        crate::quarter_bump_plan(extra, &[])
    }

    fn of<'a>(ids: &'a [(String, Role<'a>)], name: &str) -> Role<'a> {
        ids.iter().find(|(n, _)| n == name).unwrap().1
    }

    #[test]
    fn nodes_publish_their_outputs_and_subscribe_their_inputs() {
        let p = plan("");
        let ids = identities(&p).unwrap();
        let plant = grants(&p, "r", "plant", of(&ids, "plant"));
        assert!(plant.put.contains(&"railcosim/r/plant/state".to_owned()));
        assert!(
            !plant.put.iter().any(|k| k.contains("command")),
            "{plant:?}"
        );
        assert!(!plant.put.iter().any(|k| k.ends_with("/**")), "{plant:?}");
        assert!(plant.query.is_empty(), "a plant sends no query");
        let damper = grants(&p, "r", "damper", of(&ids, "damper"));
        assert!(damper
            .subscribe
            .contains(&"railcosim/r/*/command".to_owned()));
        assert!(damper
            .subscribe
            .contains(&"railcosim/r/plant/state".to_owned()));
        assert!(!damper.subscribe.contains(&"railcosim/r/**".to_owned()));
        assert_eq!(damper.put[0], "railcosim/r/damper/force");
        let ctl = grants(&p, "r", "controller", of(&ids, "controller"));
        assert_eq!(ctl.put[0], "railcosim/r/controller/command");
        assert_eq!(ctl.query, vec!["railcosim/r/control/start".to_owned()]);
        // Nobody but an admin sends admin queries.
        for (n, role) in &ids {
            let g = grants(&p, "r", n, *role);
            assert!(!g.query.iter().any(|k| k.contains("admin")), "{n}: {g:?}");
        }
    }

    #[test]
    fn access_section_adds_monitors_admins_and_foreign_controllers() {
        let p = plan("[access]\nadmins = [\"operator\"]\ncontrollers = [\"pyctl\"]\n");
        let ids = identities(&p).unwrap();
        let op = grants(&p, "r", "operator", of(&ids, "operator"));
        assert!(op.query.contains(&"railcosim/r/*/admin/*".to_owned()));
        assert!(op.put.is_empty());
        let py = grants(&p, "r", "pyctl", of(&ids, "pyctl"));
        assert_eq!(py.put, vec!["railcosim/r/pyctl/command".to_owned()]);
        let mon = grants(&p, "r", MONITOR, of(&ids, MONITOR));
        assert!(mon.put.is_empty() && mon.token.is_empty() && mon.serve.is_empty());
        assert_eq!(mon.subscribe, vec!["railcosim/r/**".to_owned()]);
        let acl = access_control(&p, "r", &[Relay::User(ROUTER.into())]).unwrap();
        let text = acl.to_string();
        assert!(text.contains("\"pyctl-put\"") && text.contains("\"relay-0\""));
        // Zenoh accepts the section as it is.
        let mut c = zenoh::Config::default();
        c.insert_json5("access_control", &text).unwrap();
    }

    #[test]
    fn bad_access_names_are_refused() {
        for (extra, want) in [
            ("[access]\nadmins = [\"plant\"]\n", "already a node"),
            ("[access]\nmonitors = [\"a:b\"]\n", "not 1-16"),
            (
                "[access]\nadmins = [\"x\"]\ncontrollers = [\"x\"]\n",
                "already",
            ),
            ("[access]\nmonitors = [\"router\"]\n", "already"),
        ] {
            let e = identities(&plan(extra)).unwrap_err().to_string();
            assert!(e.contains(want), "{extra}: {e}");
        }
    }
}
