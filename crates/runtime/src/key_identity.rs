//! Which publisher a command comes from, as far as a subscriber can know it.
//!
//! **What Zenoh 1.10.2 tells a subscriber about the publisher.** A `Sample` carries its key
//! expression, payload, encoding, timestamp, QoS and an optional attachment; with the
//! `unstable` feature also `source_info()` (the publisher's `EntityGlobalId`: session
//! `ZenohId` plus entity id, and a sequence number). None of these is authenticated: the
//! source info and the attachment are whatever the publisher sets (the source info is only
//! sent when the publisher sets it, `put().source_info(..)`, also unstable), and a session
//! chooses its own `ZenohId` (config key `id`). The user name a session logged in with
//! (`usrpwd`) is known to the router only, never forwarded to subscribers.
//!
//! **Choice.** The one fact a subscriber gets that someone vouches for is the *key* a
//! sample was published on: a router with the run's access control (the launcher's
//! embedded router by default, `railcosim acl` for several hosts) lets each identity put
//! only on its own keys, `<run>/<node>/<port>`, so the key's node segment *is* the
//! authenticated identity. The damper (every subscriber of `command`, which listens to
//! `<run>/*/command`) therefore refuses a command whose header names a sender other than
//! the node of its key, counting it as `command:sender-key-mismatch`; the active-controller
//! filter then takes only the active controller's sender. A spoofed "controller" command
//! needs the `controller` key, which only the `controller` identity may publish on.
//!
//! **Limits.** On a router without access control (`--insecure`, or an external router
//! without an ACL) the key proves nothing either: any client can publish on
//! `<run>/controller/command` with a matching header, and the damper cannot tell. Closing
//! that would take a message authentication code in the attachment (a per-run key shared
//! by the launcher with the controllers and the damper), at a cost on every 1 kHz command.
//! Not done: the graph-derived ACL is the protection; this check is defence in depth against
//! an identity (e.g. a compromised plant, or a hand-written ACL granting `<run>/plant/**`)
//! publishing a command in another's name under its own key.

use railcosim_msgs::{DecodeError, MsgKind, SenderId};

/// Node segment of a port key `railcosim/<run>/<node>/<port>` (the one before the last).
pub fn key_node(key: &str) -> &str {
    key.rsplit('/').nth(1).unwrap_or("")
}

/// `Ok` when the header's `sender` is `node`, the node whose port the message came from:
/// the [`key_node`] of its key, or the writer of its shared-memory ring.
pub fn check_source(node: &str, kind: MsgKind, sender: SenderId) -> Result<(), DecodeError> {
    if sender.as_string() == node {
        Ok(())
    } else {
        Err(DecodeError::SenderKeyMismatch {
            kind,
            sender,
            key_node: node.to_owned(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_names_the_sender() {
        let ctl = SenderId::new("controller").unwrap();
        assert_eq!(key_node("railcosim/r1/controller/command"), "controller");
        assert!(check_source(
            key_node("railcosim/r1/controller/command"),
            MsgKind::Command,
            ctl
        )
        .is_ok());
        let e = check_source(
            key_node("railcosim/r1/plant/command"),
            MsgKind::Command,
            ctl,
        )
        .unwrap_err();
        assert_eq!(e.reason_code(), "sender-key-mismatch");
        assert!(e.to_string().contains("\"plant\""), "{e}");
        assert!(check_source(key_node("command"), MsgKind::Command, ctl).is_err());
    }
}
