//! railcosim plant.
