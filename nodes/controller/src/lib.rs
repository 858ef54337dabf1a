//! railcosim controller.
