//! What the plots need, gathered tick by tick in bounded memory: each time history thinned
//! on the fly to about [`MAX_DRAWN`] points (per bucket the first, smallest and largest
//! sample, as [`crate::plots::thin`] does on a whole record; the bucket length comes from
//! the run's planned length, so a complete run draws exactly the points the whole-record
//! thinning would) and the acceleration PSDs as streaming Welch estimates.

use crate::plots::MAX_DRAWN;
use railcosim_msgs::POINTS;
use railcosim_ride::psd::{Psd, WelchConfig};
use railcosim_ride::WelchStream;

/// One signal thinned to about [`MAX_DRAWN`] points while it is recorded.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    per: usize,
    start: usize,
    n: usize,
    first: (usize, f64),
    lo: (usize, f64),
    hi: (usize, f64),
    /// Kept sample indices.
    pub k: Vec<usize>,
    /// Kept values.
    pub y: Vec<f64>,
    /// Whether any sample was non-zero.
    pub excited: bool,
}

impl Trace {
    /// A trace of a record planned to last `planned` samples.
    pub fn new(planned: usize) -> Self {
        let buckets = MAX_DRAWN / 3;
        let per = if planned <= MAX_DRAWN {
            1
        } else {
            planned.div_ceil(buckets)
        };
        Self {
            per,
            // Room for the most points kept before halving: nothing grows per tick.
            k: Vec::with_capacity(2 * MAX_DRAWN + 4),
            y: Vec::with_capacity(2 * MAX_DRAWN + 4),
            ..Default::default()
        }
    }

    /// Appends one sample.
    pub fn push(&mut self, y: f64) {
        let i = self.n;
        self.n += 1;
        self.excited |= y != 0.0;
        if i == self.start {
            (self.first, self.lo, self.hi) = ((i, y), (i, y), (i, y));
        } else {
            if y < self.lo.1 {
                self.lo = (i, y);
            }
            if y > self.hi.1 {
                self.hi = (i, y);
            }
        }
        if self.n - self.start == self.per {
            self.close();
        }
        // Past the planned length the buckets double so the trace stays bounded.
        if self.k.len() > 2 * MAX_DRAWN {
            self.halve();
        }
    }

    fn close(&mut self) {
        let mut idx = [self.first, self.lo, self.hi];
        idx.sort_unstable_by_key(|p| p.0);
        let mut last = usize::MAX;
        for (i, y) in idx {
            if i != last {
                self.k.push(i);
                self.y.push(y);
                last = i;
            }
        }
        self.start = self.n;
    }

    /// Keeps every other point, in place (no allocation).
    fn halve(&mut self) {
        let kept = self.k.len().div_ceil(2);
        for i in 0..kept {
            self.k[i] = self.k[2 * i];
            self.y[i] = self.y[2 * i];
        }
        self.k.truncate(kept);
        self.y.truncate(kept);
        self.per *= 2;
    }

    /// Times [s] and values of the kept points, a bucket still open included.
    pub fn points(&self, dt: f64) -> (Vec<f64>, Vec<f64>) {
        let mut t = self.clone();
        if t.n > t.start {
            t.close();
        }
        (t.k.iter().map(|&k| k as f64 * dt).collect(), t.y)
    }
}

/// Thinned histories of the four carbody quantities at the three points and the Welch PSDs
/// of the accelerations after settling.
#[derive(Debug)]
pub struct PlotData {
    /// Vertical acceleration, lateral acceleration, vertical and lateral displacement, per
    /// point.
    pub traces: [[Trace; POINTS]; 4],
    psd: [Vec<WelchStream>; 2],
    n: usize,
    n0: usize,
    /// Tick length [s].
    pub dt: f64,
}

impl PlotData {
    /// Plot data of a run of `planned` ticks of `dt` [s], PSDs after `settle_s` [s] with the
    /// segment the whole-record plot used: half the record, between 0.5 and 10 s.
    pub fn new(planned: usize, dt: f64, settle_s: f64) -> Self {
        let fs = 1.0 / dt;
        let n0 = (settle_s * fs).round() as usize;
        let record = planned.saturating_sub(n0) as f64 / fs;
        let cfg = WelchConfig {
            segment_s: (record / 2.0).clamp(0.5, 10.0),
            ..WelchConfig::default()
        };
        let welch = || {
            (0..POINTS)
                .filter_map(|_| WelchStream::new(fs, &cfg).ok())
                .collect::<Vec<_>>()
        };
        Self {
            traces: std::array::from_fn(|_| std::array::from_fn(|_| Trace::new(planned))),
            psd: [welch(), welch()],
            n: 0,
            n0,
            dt,
        }
    }

    /// One tick: accelerations [m/s^2] and displacements [m] per point.
    pub fn push(&mut self, q: [&[f64; POINTS]; 4]) {
        for (traces, v) in self.traces.iter_mut().zip(q) {
            for (t, y) in traces.iter_mut().zip(v) {
                t.push(*y);
            }
        }
        if self.n >= self.n0 {
            for (streams, v) in self.psd.iter_mut().zip(q) {
                for (s, y) in streams.iter_mut().zip(v) {
                    s.push(*y);
                }
            }
        }
        self.n += 1;
    }

    /// Ticks pushed.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether nothing was pushed.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// PSDs of the vertical (`0`) or lateral (`1`) acceleration per point (`None` before one
    /// full segment).
    pub fn psd(&self, axis: usize) -> Vec<Option<Psd>> {
        self.psd[axis].iter().map(|s| s.psd().ok()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::thin;

    #[test]
    fn streamed_thinning_equals_whole_record_thinning() {
        let n = 100_000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
        let mut y: Vec<f64> = (0..n).map(|k| (k as f64 * 1e-3).sin()).collect();
        y[54_321] = 9.0;
        let mut tr = Trace::new(n);
        for &v in &y {
            tr.push(v);
        }
        let (st, sy) = tr.points(1e-3);
        let (bt, by) = thin(&t, &y);
        assert_eq!((sy, st.len()), (by, bt.len()));
        // A run longer than planned stays bounded.
        let mut long = Trace::new(1000);
        for k in 0..1_000_000 {
            long.push(k as f64);
        }
        assert!(long.points(1.0).0.len() <= 2 * MAX_DRAWN + 3);
    }
}
