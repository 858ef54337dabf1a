//! railcosim recorder.
