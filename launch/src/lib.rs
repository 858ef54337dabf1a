//! railcosim launch files.
