//! The vector-width choice of the training kernels: [`railcosim_simd::multiversion`].

pub(crate) use railcosim_simd::multiversion;
