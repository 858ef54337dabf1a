//! railcosim plots.
