//! Key expressions. Everything of one run lives under `railcosim/<run>/`, so parallel runs
//! on one router are isolated by their run id.

/// Root of every key.
pub const ROOT: &str = "railcosim";

/// Output port key: `railcosim/<run>/<node>/<port>` (for example `.../plant/state`).
pub fn port(run: &str, node: &str, port: &str) -> String {
    format!("{ROOT}/{run}/{node}/{port}")
}

/// Key of every node's port of one name (`railcosim/<run>/*/<port>`): the damper node
/// listens to every `command` port so that any controller can be made active.
pub fn any_node_port(run: &str, port: &str) -> String {
    format!("{ROOT}/{run}/*/{port}")
}

/// Liveliness token of a node: `railcosim/<run>/alive/<node>`.
pub fn alive(run: &str, node: &str) -> String {
    format!("{ROOT}/{run}/alive/{node}")
}

/// Every liveliness token of a run.
pub fn alive_all(run: &str) -> String {
    format!("{ROOT}/{run}/alive/*")
}

/// Run control (start signal, JSON) from the launcher: `railcosim/<run>/control/start`.
pub fn start(run: &str) -> String {
    format!("{ROOT}/{run}/control/start")
}

/// Stop request from the launcher (Ctrl-C, a failed node): `railcosim/<run>/control/stop`.
pub fn stop(run: &str) -> String {
    format!("{ROOT}/{run}/control/stop")
}

/// Node completion reports (JSON) to the launcher: `railcosim/<run>/control/done/<node>`.
pub fn done(run: &str, node: &str) -> String {
    format!("{ROOT}/{run}/control/done/{node}")
}

/// Every completion report of a run.
pub fn done_all(run: &str) -> String {
    format!("{ROOT}/{run}/control/done/*")
}

/// A launcher's receipt of `node`'s completion report: `railcosim/<run>/control/done-ack/<node>`
/// (the node republishes its report until one arrives, docs/cosim-protocol.md §6).
pub fn done_ack(run: &str, node: &str) -> String {
    format!("{ROOT}/{run}/control/done-ack/{node}")
}

/// What one launcher of a several-hosts run runs (JSON manifest: its nodes, the hash of its
/// resolved launch file, its version), answered as a query:
/// `railcosim/<run>/control/launcher/<id>` (docs/cosim-protocol.md §6).
pub fn launcher(run: &str, id: &str) -> String {
    format!("{ROOT}/{run}/control/launcher/{id}")
}

/// Every launcher's manifest of a run.
pub fn launchers_all(run: &str) -> String {
    format!("{ROOT}/{run}/control/launcher/*")
}

/// Events (JSON): `railcosim/<run>/events`.
pub fn events(run: &str) -> String {
    format!("{ROOT}/{run}/events")
}

/// Windowed ride indices (JSON): `railcosim/<run>/recorder/indices`.
pub fn indices(run: &str) -> String {
    format!("{ROOT}/{run}/recorder/indices")
}

/// Run progress (JSON): `railcosim/<run>/recorder/progress`.
pub fn progress(run: &str) -> String {
    format!("{ROOT}/{run}/recorder/progress")
}

/// Final summary (JSON), published at the end and answered as a query:
/// `railcosim/<run>/recorder/summary`.
pub fn summary(run: &str) -> String {
    format!("{ROOT}/{run}/recorder/summary")
}

/// Admin queryable of a node: `railcosim/<run>/<node>/admin/<what>`
/// (`controller/admin/strategy`, `damper/admin/active-controller`).
pub fn admin(run: &str, node: &str, what: &str) -> String {
    format!("{ROOT}/{run}/{node}/admin/{what}")
}

/// Checks that a run id is usable inside a key expression: one key segment of
/// `[A-Za-z0-9_.-]`, so no id can add a segment (`/`) or widen a key to other runs (`*`,
/// `**`, `$*`, `?`, `#`).
pub fn valid_run_id(run: &str) -> bool {
    !run.is_empty()
        && run
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-' || b == b'.')
}

/// A run id given on a command line (`--run-id`), or the error that names it.
///
/// ```
/// use railcosim_msgs::keys::parse_run_id;
/// assert_eq!(parse_run_id("lab-7.a"), Ok("lab-7.a".to_owned()));
/// assert!(parse_run_id("x/**").unwrap_err().contains("\"x/**\""));
/// ```
pub fn parse_run_id(run: &str) -> Result<String, String> {
    if valid_run_id(run) {
        Ok(run.to_owned())
    } else {
        Err(format!(
            "run id {run:?}: only [A-Za-z0-9_.-] may appear in a run id (it is one segment of \
             every key, {ROOT}/<run>/...; '/', '*', '$', '?' and '#' would split or widen it)"
        ))
    }
}

/// Last segment of a key expression: the node name of a liveliness token, the request of
/// an admin key.
pub fn last_segment(key: &str) -> &str {
    key.rsplit('/').next().unwrap_or("")
}
