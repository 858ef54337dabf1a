//! `--set key=value` overrides applied to the TOML tree before validation.
//!
//! Keys are dotted paths into the file (`run.speed_kmh=120`,
//! `nodes.track.config.amplitude=0.005`). Short forms: a key without a dot is looked up in
//! `[run]` (`speed_kmh=120`), and `<node>.<key>` means `nodes.<node>.config.<key>`. The value
//! is parsed as a TOML value (number, boolean, quoted string, array) and falls back to a
//! plain string.

use crate::error::LaunchError;

/// Applies one `key=value` override to `doc`.
pub fn apply(doc: &mut toml::Table, file: &str, set: &str) -> Result<(), LaunchError> {
    let (key, raw) = set
        .split_once('=')
        .ok_or_else(|| LaunchError::file(file, format!("--set {set:?}: expected key=value")))?;
    let key = key.trim();
    let value = parse_value(raw.trim());
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(LaunchError::file(
            file,
            format!("--set {set:?}: empty key segment"),
        ));
    }
    let path: Vec<String> = match parts.as_slice() {
        [k] => vec!["run".into(), (*k).into()],
        [first, ..] if *first == "run" || *first == "nodes" => {
            parts.iter().map(|s| s.to_string()).collect()
        }
        [node, rest @ ..] => {
            let mut p = vec!["nodes".to_string(), node.to_string(), "config".to_string()];
            p.extend(rest.iter().map(|s| s.to_string()));
            p
        }
        [] => unreachable!("split gives at least one part"),
    };
    if path[0] == "nodes"
        && path.len() >= 2
        && doc.get("nodes").and_then(|n| n.get(&path[1])).is_none()
    {
        return Err(LaunchError::file(
            file,
            format!("--set {set:?}: there is no node '{}' in the file", path[1]),
        ));
    }
    let mut t = doc;
    for seg in &path[..path.len() - 1] {
        let entry = t
            .entry(seg.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = entry.as_table_mut().ok_or_else(|| {
            LaunchError::file(file, format!("--set {set:?}: '{seg}' is not a table"))
        })?;
    }
    t.insert(path[path.len() - 1].clone(), value);
    Ok(())
}

fn parse_value(raw: &str) -> toml::Value {
    let doc = format!("v = {raw}");
    match toml::from_str::<toml::Table>(&doc) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(raw.into())),
        Err(_) => toml::Value::String(raw.into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms() {
        let mut d: toml::Table =
            toml::from_str("[run]\nspeed_kmh = 60.0\n[nodes.track]\nkind = \"track\"").unwrap();
        apply(&mut d, "f", "speed_kmh=120").unwrap();
        apply(&mut d, "f", "track.amplitude=0.005").unwrap();
        apply(&mut d, "f", "nodes.track.config.profile=eq19").unwrap();
        assert_eq!(d["run"]["speed_kmh"].as_integer(), Some(120));
        assert_eq!(
            d["nodes"]["track"]["config"]["amplitude"].as_float(),
            Some(0.005)
        );
        assert_eq!(
            d["nodes"]["track"]["config"]["profile"].as_str(),
            Some("eq19")
        );
        assert!(apply(&mut d, "f", "nope").is_err());
        assert!(apply(&mut d, "f", "ghost.x=1")
            .unwrap_err()
            .message
            .contains("no node 'ghost'"));
    }
}
