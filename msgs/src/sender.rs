//! Sender identity carried in every envelope.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Fixed-size sender id: up to 16 ASCII bytes, zero padded (no `String` on the hot path).
///
/// For a controller it is the controller id the damper node checks against the active one.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize)]
pub struct SenderId(pub [u8; 16]);

/// Error for a name that does not fit a [`SenderId`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("sender id {name:?} must be 1 to 16 ASCII characters from [A-Za-z0-9_-]")]
pub struct BadSenderId {
    /// The rejected name.
    pub name: String,
}

impl SenderId {
    /// Builds an id from a node name (1 to 16 characters of `[A-Za-z0-9_-]`).
    pub fn new(name: &str) -> Result<Self, BadSenderId> {
        let ok = !name.is_empty()
            && name.len() <= 16
            && name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if !ok {
            return Err(BadSenderId {
                name: name.to_owned(),
            });
        }
        let mut id = [0u8; 16];
        id[..name.len()].copy_from_slice(name.as_bytes());
        Ok(Self(id))
    }

    /// The id as text (up to the first zero byte; non-ASCII bytes from the wire are shown
    /// as `?`).
    pub fn as_string(&self) -> String {
        self.0
            .iter()
            .take_while(|&&b| b != 0)
            .map(|&b| if b.is_ascii_graphic() { b as char } else { '?' })
            .collect()
    }
}

impl fmt::Debug for SenderId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "SenderId({:?})", self.as_string())
    }
}

impl fmt::Display for SenderId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.as_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roundtrip_and_limits() {
        let id = SenderId::new("controller-2").unwrap();
        assert_eq!(id.as_string(), "controller-2");
        assert!(SenderId::new("").is_err());
        assert!(SenderId::new("seventeen-chars-x").is_err());
        assert!(SenderId::new("bad name").is_err());
    }
}
