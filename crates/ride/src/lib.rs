//! railcosim ride: ride indices of carbody accelerations.
//!
//! Implements the ride indices of `docs/ride-indices.md`, whose sections the modules cite.
//!
//! - [`sperling`]: Sperling Wz, ride quality (RQ) and ride comfort (RC), vertical and lateral, in
//!   the rms/filter form (default, spec eq. 3) and the classic spectral-sum form (option, eqs. 1+2);
//! - [`weighting`] and [`filter`]: ISO 8041 weightings (Wb in both parameter sets, Wc, Wd, We, Wf,
//!   Wj, Wk, Wp) as analog sections, bilinear biquad cascades and exact FFT weighting;
//! - [`iso2631`]: weighted rms, running rms/MTVV, VDV, crest factor, vibration total value;
//! - [`en12299`]: mean comfort standard method N_MV;
//! - [`stats`]: rms, percentiles, percentage reduction index PRI;
//! - [`psd`]: Welch PSD;
//! - [`indices`]: [`RideIndices::compute`] over a whole record;
//! - [`monitor`]: [`RideMonitor`], the incremental form for live windows;
//! - [`stream`]: [`RideStream`], the whole-record indices in O(1) memory (long runs);
//! - [`csv`]: [`ride_index_csv`] for `railcosim ride-index <file.csv>`;
//! - [`report`]: `Display` tables and [`PriTable`].
//!
//! Units: accelerations \[m/s²\], frequencies \[Hz\], times \[s\]; Sperling's B(f) and 0.896 work on
//! \[cm/s²\] internally (the factor 100 is applied by the library).
//!
//! # Example: a live monitor fed sample by sample
//!
//! ```
//! use railcosim_ride::{MonitorConfig, RideMonitor};
//!
//! let fs = 1000.0;
//! let mut mon = RideMonitor::new(fs, MonitorConfig { settle_s: 5.0, ..Default::default() })?;
//! let mut published = Vec::new();
//! for k in 0..15_000 {
//!     let t = k as f64 / fs;
//!     // 0.1 m/s² peak at 1 Hz vertical, nothing lateral.
//!     let az = 0.1 * (2.0 * std::f64::consts::PI * t).sin();
//!     mon.push(az, 0.0);
//!     // Every 1 s over the last 5 s once settled.
//!     if mon.is_ready() && (k + 1) % 1000 == 0 {
//!         published.push(mon.window()?);
//!     }
//! }
//! assert_eq!(published.len(), 6);
//! let last = published.last().expect("six windows");
//! // docs/ride-indices.md §3.1: vertical ride comfort 0.1 m/s² at 1 Hz, filter form = 1.6100.
//! assert!((last.sperling_vertical.ride_comfort - 1.6100).abs() < 1e-3);
//! # Ok::<(), railcosim_ride::RideError>(())
//! ```

pub mod csv;
pub mod en12299;
mod error;
pub mod filter;
pub mod indices;
pub mod iso2631;
pub mod monitor;
pub mod psd;
pub mod report;
pub mod series;
pub mod sperling;
pub mod stats;
pub mod stream;
mod stream_parts;
mod weighted;
pub mod weighting;
pub mod welch_stream;

pub use csv::{ride_index_csv, ColumnSpec, CsvOptions, CsvReport};
pub use en12299::{En12299Config, NmvResult};
pub use error::RideError;
pub use filter::Discretization;
pub use indices::{RideConfig, RideIndices, SignalSet};
pub use iso2631::{IsoConfig, WeightingMethod};
pub use monitor::{MonitorConfig, RideMonitor, WindowIndices};
pub use report::PriTable;
pub use sperling::{Direction, SperlingConfig, SperlingIndex};
pub use stats::{pri, PercentileMethod};
pub use stream::RideStream;
pub use stream_parts::SECTIONS_MAX;
pub use weighting::{WbVariant, Weighting};
pub use welch_stream::WelchStream;

/// `len` copies of `value` in memory the kernel may back with 2 MiB transparent huge pages
/// (Linux `madvise(MADV_HUGEPAGE)` on the vector's whole pages before they are first
/// written; elsewhere, or when refused, an ordinary vector).
///
/// For the record-long buffers of an offline record: an hour at 200 Hz faults in some
/// 38 000 pages of 4 KiB, at 1-2 µs each, a quarter of the CPU time of
/// `railcosim ride-index` on it; glibc's `malloc` advises its pages so only when told by
/// `GLIBC_TUNABLES=glibc.malloc.hugetlb=1`.
pub(crate) fn huge_vec<T: Clone>(len: usize, value: T) -> Vec<T> {
    let mut v: Vec<T> = Vec::with_capacity(len);
    #[cfg(target_os = "linux")]
    advise_huge(v.as_mut_ptr().cast(), len * std::mem::size_of::<T>());
    v.resize(len, value);
    v
}

/// `len` zeros as [`huge_vec`] gives them, but the pages untouched: zeroed by the kernel
/// on first write, by the thread that writes them (for buffers that threads fill in parts).
pub(crate) fn huge_zeros(len: usize) -> Vec<f64> {
    // `vec![0.0; len]` allocates zeroed memory (calloc: fresh pages, not written).
    #[allow(unused_mut)]
    let mut v = vec![0.0; len];
    #[cfg(target_os = "linux")]
    advise_huge(v.as_mut_ptr().cast(), len * std::mem::size_of::<f64>());
    v
}

/// Advises the whole 4 KiB pages inside `bytes` bytes at `start` (an allocation of ours) for
/// transparent huge pages; the advice changes no byte, and a refusal is ignored.
#[cfg(target_os = "linux")]
fn advise_huge(start: *mut u8, bytes: usize) {
    const PAGE: usize = 4096;
    const HUGE: usize = 2 << 20;
    if bytes < HUGE {
        return;
    }
    let first = (start as usize).next_multiple_of(PAGE);
    let end = (start as usize + bytes) / PAGE * PAGE;
    if end > first {
        // SAFETY: madvise only reads the range, pages of an allocation this process owns;
        // MADV_HUGEPAGE changes how they are backed, never their contents.
        unsafe {
            libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
        }
    }
}
