//! The assembled derivative's sparse products (docs/vehicle-model.md §7.6): a constant
//! sparse matrix times the *gathered vector* `z` of one derivative evaluation, with the
//! rows in groups of four (sliced ELLPACK, "SELL-4").
//!
//! The rows are sorted by length and taken four at a time; a group stores its terms slot
//! by slot, four lanes (one per row) to a slot, each lane padded with zero terms to the
//! group's longest row. A slot is then one four-wide multiply and add over the gathered
//! values, so the four rows' sums run side by side instead of one long chain of additions
//! per row, and the loop has no per-row trip count. Indices are bytes into the 128-entry
//! `z`, masked, so no load needs a bounds check.

use super::geometry::{NDOF, NINPUT};

/// Rows summed side by side in one group.
pub const LANES: usize = 4;
/// Length of the gathered vector, a power of two (indices are masked by `Z_LEN - 1`).
pub const Z_LEN: usize = 128;
/// The gathered vector of one evaluation (see [`at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gathered(pub [f64; Z_LEN]);

impl Default for Gathered {
    fn default() -> Self {
        Gathered([0.0; Z_LEN])
    }
}

impl<I: std::slice::SliceIndex<[f64]>> std::ops::Index<I> for Gathered {
    type Output = I::Output;
    fn index(&self, i: I) -> &I::Output {
        &self.0[i]
    }
}

impl<I: std::slice::SliceIndex<[f64]>> std::ops::IndexMut<I> for Gathered {
    fn index_mut(&mut self, i: I) -> &mut I::Output {
        &mut self.0[i]
    }
}

/// Where each quantity sits in `z`. The rates sit [`RATE`] after their displacements, so
/// an element row's deflection and its rate read the same indices, offset.
pub mod at {
    use super::{NDOF, NINPUT, Z_LEN};
    /// q, the 23 DOFs [m], [rad].
    pub const Q: usize = 0;
    /// u, the 12 track inputs [m], [rad].
    pub const U: usize = Q + NDOF;
    /// Always 0, and so is `ZERO + RATE`: the padding terms read it.
    pub const ZERO: usize = U + NINPUT;
    /// The elements' forces [N], one per element evaluated one by one.
    pub const F: usize = ZERO + 1;
    /// Offset of q' from q and of u' from u.
    pub const RATE: usize = F + super::super::assembled::MAX_NONLINEAR + 1;
    const _: () = assert!(RATE + ZERO < Z_LEN && RATE + ZERO >= RATE + U + NINPUT);
}

/// A constant sparse matrix by groups of [`LANES`] rows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SlicedRows {
    /// Per group, the output index of each lane (a padding lane writes `scratch`).
    out: Vec<[usize; LANES]>,
    /// Group g's slots are `start[g]..start[g + 1]`.
    start: Vec<usize>,
    cols: Vec<[u8; LANES]>,
    vals: Vec<[f64; LANES]>,
    entries: usize,
}

impl SlicedRows {
    /// From `rows[r]` = the terms (index into `z`, coefficient) of output `r`; a padding
    /// lane writes output `scratch` (one past the real ones).
    pub fn new(rows: &[Vec<(usize, f64)>], scratch: usize) -> Self {
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_by_key(|&r| std::cmp::Reverse(rows[r].len()));
        let mut s = SlicedRows {
            start: vec![0],
            entries: rows.iter().map(Vec::len).sum(),
            ..Default::default()
        };
        for group in order.chunks(LANES) {
            let mut out = [scratch; LANES];
            out[..group.len()].copy_from_slice(group);
            s.out.push(out);
            let width = group.iter().map(|&r| rows[r].len()).max().unwrap_or(0);
            for slot in 0..width {
                let (mut c, mut v) = ([at::ZERO as u8; LANES], [0.0; LANES]);
                for (lane, &r) in group.iter().enumerate() {
                    if let Some(&(i, x)) = rows[r].get(slot) {
                        assert!(i < Z_LEN, "gathered index {i} out of range");
                        (c[lane], v[lane]) = (i as u8, x);
                    }
                }
                s.cols.push(c);
                s.vals.push(v);
            }
            s.start.push(s.cols.len());
        }
        s
    }

    /// Terms of the matrix (padding excluded).
    pub fn entries(&self) -> usize {
        self.entries
    }

    /// `out[r] = row r . z` for every row (`out` longer than the scratch index).
    #[inline(always)]
    pub fn apply(&self, z: &Gathered, out: &mut [f64]) {
        self.apply_at(z, 0, out);
    }

    /// [`Self::apply`] with every index moved by `offset`: [`at::RATE`] gives the rate of
    /// a deflection row.
    #[inline(always)]
    pub fn apply_at(&self, z: &Gathered, offset: usize, out: &mut [f64]) {
        for (g, lanes) in self.out.iter().enumerate() {
            let mut sum = [0.0; LANES];
            for (c, v) in self.cols[self.start[g]..self.start[g + 1]]
                .iter()
                .zip(&self.vals[self.start[g]..self.start[g + 1]])
            {
                for l in 0..LANES {
                    sum[l] += v[l] * z.0[(c[l] as usize + offset) & (Z_LEN - 1)];
                }
            }
            for l in 0..LANES {
                out[lanes[l]] = sum[l];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_of_four_sum_each_row_and_padding_lanes_write_only_the_scratch() {
        // Five rows of 0-3 terms: two groups, the second with one row and three padding lanes.
        let rows = vec![
            vec![(1, 2.0)],
            vec![],
            vec![(0, 1.0), (2, -1.0), (3, 0.5)],
            vec![(3, 4.0), (1, 1.0)],
            vec![(2, 3.0)],
        ];
        let s = SlicedRows::new(&rows, 5);
        assert_eq!(s.entries(), 7);
        let mut z = Gathered::default();
        z[0..4].copy_from_slice(&[10.0, 20.0, 30.0, 40.0]);
        z[at::RATE..at::RATE + 4].copy_from_slice(&[1.0, 2.0, 3.0, 4.0]);
        let (mut out, mut rate) = ([f64::NAN; 6], [f64::NAN; 6]);
        s.apply(&z, &mut out);
        s.apply_at(&z, at::RATE, &mut rate);
        assert_eq!(
            out[..5],
            [40.0, 0.0, 10.0 - 30.0 + 20.0, 160.0 + 20.0, 90.0]
        );
        assert_eq!(rate[..5], [4.0, 0.0, 1.0 - 3.0 + 2.0, 16.0 + 2.0, 9.0]);
    }
}
