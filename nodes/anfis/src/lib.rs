//! railcosim anfis.
