//! railcosim damper.
