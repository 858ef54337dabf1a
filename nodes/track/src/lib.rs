//! railcosim track.
