//! Small dense kernels with several partial sums, so the compiler can keep them in
//! vector registers (a single running sum is a serial dependency chain).

/// `Σ a_i b_i` over the common length.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// The `A × B` dot products `a_i · b_j` of equal-length slices, each with [`dot`]'s four
/// partial sums and order, so each equals `dot(a_i, b_j)` to the bit. Every loaded value
/// serves `A` or `B` products instead of one.
///
/// # Panics
/// If the slices differ in length.
#[inline(always)]
pub(crate) fn dot_tile<const A: usize, const B: usize>(
    a: [&[f64]; A],
    b: [&[f64]; B],
) -> [[f64; B]; A] {
    let len = a.first().map_or(0, |s| s.len());
    assert!(
        a.iter().chain(&b).all(|s| s.len() == len),
        "dot_tile: slices of different lengths"
    );
    let chunks = len / 4;
    let ac = a.map(|s| &s.as_chunks::<4>().0[..chunks]);
    let bc = b.map(|s| &s.as_chunks::<4>().0[..chunks]);
    let mut acc = [[[0.0f64; 4]; B]; A];
    for c in 0..chunks {
        for (acc_i, x) in acc.iter_mut().zip(&ac) {
            let x = &x[c];
            for (acc_ij, y) in acc_i.iter_mut().zip(&bc) {
                let y = &y[c];
                for k in 0..4 {
                    acc_ij[k] += x[k] * y[k];
                }
            }
        }
    }
    // Through memory, so that the loop above keeps its lanes in memory order instead of
    // regrouping them for the reduction below (which costs a shuffle per product).
    let acc = std::hint::black_box(acc);
    let mut out = [[0.0f64; B]; A];
    for ((out_i, acc_i), x) in out.iter_mut().zip(&acc).zip(&a) {
        for ((o, s), y) in out_i.iter_mut().zip(acc_i).zip(&b) {
            let mut v = (s[0] + s[1]) + (s[2] + s[3]);
            for (p, q) in x[4 * chunks..].iter().zip(&y[4 * chunks..]) {
                v += p * q;
            }
            *o = v;
        }
    }
    out
}

/// `Σ a_i`.
#[inline]
pub(crate) fn sum(a: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let ca = a.chunks_exact(4);
    let ra = ca.remainder();
    for x in ca {
        acc[0] += x[0];
        acc[1] += x[1];
        acc[2] += x[2];
        acc[3] += x[3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for x in ra {
        s += x;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_match_naive_sums() {
        for n in 0..11 {
            let a: Vec<f64> = (0..n).map(|i| 0.5 + i as f64).collect();
            let b: Vec<f64> = (0..n).map(|i| 2.0 - 0.25 * i as f64).collect();
            let naive: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert!((dot(&a, &b) - naive).abs() < 1e-12, "n = {n}");
            assert!((sum(&a) - a.iter().sum::<f64>()).abs() < 1e-12, "n = {n}");
        }
        assert_eq!(dot(&[1.0, 2.0, 3.0], &[1.0]), 1.0);
    }

    #[test]
    fn a_tile_is_its_dot_products_to_the_bit() {
        for n in 0..11 {
            let v = |s: f64| -> Vec<f64> { (0..n).map(|i| (s + i as f64).sin()).collect() };
            let a = [v(0.1), v(0.7)];
            let b = [v(1.3), v(2.9), v(4.1)];
            let t = dot_tile([&a[0], &a[1]], [&b[0], &b[1], &b[2]]);
            for (ti, ai) in t.iter().zip(&a) {
                for (tij, bj) in ti.iter().zip(&b) {
                    assert_eq!(tij.to_bits(), dot(ai, bj).to_bits(), "n = {n}");
                }
            }
        }
    }
}
