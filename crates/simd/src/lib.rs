//! Runtime choice of the vector width for the numeric kernels (the ANFIS training's dot
//! products, the vehicle plant's derivative).
//!
//! The kernels are plain Rust written in groups of four lanes, which the compiler turns
//! into SSE2 pairs by default (the x86-64 baseline) or into 256-bit AVX2 registers when the
//! code is compiled for AVX2. [`multiversion!`] compiles a kernel both ways and picks the
//! AVX2 copy at run time when the CPU has it. Only the register width changes: every lane
//! does the same multiplications and additions in the same order (AVX2 has no fused
//! multiply-add; that is the separate FMA feature, which is not enabled), so both copies
//! give the same results to the bit.
//!
//! Written here rather than taken from a crate (`multiversion`): it is one
//! `#[target_feature]` wrapper and one `is_x86_feature_detected!` test.

/// `multiversion! { fn name(arg: Type, ...) -> Ret { body } }` defines `name`, which runs
/// `body` compiled for AVX2 if the CPU supports it and for the baseline otherwise.
///
/// ```
/// railcosim_simd::multiversion! {
///     /// Sum of the squares.
///     fn sum_sq(x: &[f64]) -> f64 {
///         x.iter().map(|v| v * v).sum()
///     }
/// }
/// assert_eq!(sum_sq(&[1.0, 2.0, 3.0]), 14.0);
/// ```
#[macro_export]
macro_rules! multiversion {
    ($(#[$attr:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$attr])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn kernel($($arg: $ty),*) $(-> $ret)? $body

            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            fn kernel_avx2($($arg: $ty),*) $(-> $ret)? {
                kernel($($arg),*)
            }

            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2, checked on the line above.
                return unsafe { kernel_avx2($($arg),*) };
            }
            kernel($($arg),*)
        }
    };
}
