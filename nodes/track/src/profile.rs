//! The profile interface every track generator implements.

/// Rail geometry at one track position, with spatial derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProfileSample {
    /// Left rail vertical irregularity, up positive [m].
    pub z_left: f64,
    /// Right rail vertical irregularity [m].
    pub z_right: f64,
    /// Alignment, left positive [m].
    pub y_align: f64,
    /// d z_left / dx [-].
    pub dz_left: f64,
    /// d z_right / dx [-].
    pub dz_right: f64,
    /// d y_align / dx [-].
    pub dy_align: f64,
}

impl ProfileSample {
    /// Both rails at height `z` with slope `dz`, no alignment.
    pub fn vertical(z: f64, dz: f64) -> Self {
        Self {
            z_left: z,
            z_right: z,
            dz_left: dz,
            dz_right: dz,
            ..Self::default()
        }
    }

    /// Every value multiplied by `w` and slopes by the product rule with `dw` = dw/dx.
    pub fn faded(self, w: f64, dw: f64) -> Self {
        Self {
            z_left: w * self.z_left,
            z_right: w * self.z_right,
            y_align: w * self.y_align,
            dz_left: w * self.dz_left + dw * self.z_left,
            dz_right: w * self.dz_right + dw * self.z_right,
            dy_align: w * self.dy_align + dw * self.y_align,
        }
    }
}

/// A track geometry as a function of position. Implementations do no I/O and allocate
/// nothing in [`Profile::sample`].
pub trait Profile: Send {
    /// Geometry at track position `x` [m].
    fn sample(&self, x: f64) -> ProfileSample;
    /// Short description for run metadata (spectrum, seed, band, ...).
    fn describe(&self) -> String;
}
