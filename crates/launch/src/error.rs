//! Launch-file errors: every one says which file, which node and which key.

use std::fmt;

/// A launch file that cannot be run, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct LaunchError {
    /// The launch file.
    pub file: String,
    /// Node table, if the error is inside one.
    pub node: Option<String>,
    /// Key (dotted path), if known.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl LaunchError {
    /// Error in `file` with no node or key.
    pub fn file(file: &str, message: impl Into<String>) -> Self {
        Self {
            file: file.to_owned(),
            node: None,
            key: None,
            message: message.into(),
        }
    }

    /// Error in node `node` of `file`.
    pub fn node(file: &str, node: &str, key: Option<&str>, message: impl Into<String>) -> Self {
        Self {
            file: file.to_owned(),
            node: Some(node.to_owned()),
            key: key.map(str::to_owned),
            message: message.into(),
        }
    }
}

impl fmt::Display for LaunchError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(n) = &self.node {
            write!(f, ": node '{n}'")?;
        }
        if let Some(k) = &self.key {
            write!(f, ": key '{k}'")?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Best-effort name of the key a serde "invalid type" message is about, by finding the
/// table entry holding the offending value (internally tagged config enums lose the path).
pub fn locate_bad_key(table: &toml::Table, message: &str) -> Option<String> {
    let rest = message.strip_prefix("invalid type: ")?;
    let (what, _) = rest.split_once(", expected")?;
    let hit = |v: &toml::Value| match v {
        toml::Value::String(s) => what == format!("string {s:?}"),
        toml::Value::Integer(i) => what == format!("integer `{i}`"),
        toml::Value::Float(x) => what == format!("floating point `{x}`"),
        toml::Value::Boolean(b) => what == format!("boolean `{b}`"),
        toml::Value::Array(_) => what == "sequence",
        toml::Value::Table(_) => what == "map",
        toml::Value::Datetime(_) => false,
    };
    table.iter().find(|(_, v)| hit(v)).map(|(k, _)| k.clone())
}
