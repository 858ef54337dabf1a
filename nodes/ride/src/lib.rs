//! railcosim ride.
