//! [`Thinned`]: a time series kept at a bounded resolution.

/// A time series that keeps at most `cap` entries: when full, neighbouring pairs are merged
/// (`merge`, e.g. the larger of two block values) and each entry then stands for twice as
/// many inputs. Below `cap` inputs it is the plain series. Memory is O(`cap`) whatever the
/// length of the run.
#[derive(Clone, Debug)]
pub struct Thinned<T> {
    cap: usize,
    per_entry: usize,
    items: Vec<T>,
    partial: Option<(T, usize)>,
}

impl<T: Copy> Thinned<T> {
    /// An empty series of at most `cap` (>= 2, rounded up to even) entries.
    pub fn new(cap: usize) -> Self {
        let cap = cap.max(2).next_multiple_of(2);
        Self {
            cap,
            per_entry: 1,
            items: Vec::with_capacity(cap),
            partial: None,
        }
    }

    /// Appends one input value.
    pub fn push(&mut self, x: T, merge: impl Fn(T, T) -> T) {
        let (acc, n) = match self.partial.take() {
            Some((a, n)) => (merge(a, x), n + 1),
            None => (x, 1),
        };
        if n < self.per_entry {
            self.partial = Some((acc, n));
            return;
        }
        if self.items.len() == self.cap {
            for i in 0..self.cap / 2 {
                self.items[i] = merge(self.items[2 * i], self.items[2 * i + 1]);
            }
            self.items.truncate(self.cap / 2);
            self.per_entry *= 2;
            self.partial = Some((acc, n));
            return;
        }
        self.items.push(acc);
    }

    /// Inputs behind each entry.
    pub fn per_entry(&self) -> usize {
        self.per_entry
    }

    /// The entries, a trailing partial one (fewer inputs than [`Self::per_entry`]) last.
    pub fn to_vec(&self) -> Vec<T> {
        let mut v = self.items.clone();
        v.extend(self.partial.map(|p| p.0));
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_below_the_cap_then_pairwise_maxima() {
        let mut s = Thinned::new(4);
        for x in [1.0, 5.0, 2.0] {
            s.push(x, f64::max);
        }
        assert_eq!((s.to_vec(), s.per_entry()), (vec![1.0, 5.0, 2.0], 1));
        for x in [3.0, 9.0, 0.0, 4.0] {
            s.push(x, f64::max);
        }
        // 7 inputs, cap 4: pairs (1,5) (2,3) (9,0), then 4 pending alone.
        assert_eq!((s.to_vec(), s.per_entry()), (vec![5.0, 3.0, 9.0, 4.0], 2));
        for x in 0..100 {
            s.push(x as f64, f64::max);
        }
        assert!(s.to_vec().len() <= 5);
        assert_eq!(s.to_vec().iter().copied().fold(0.0, f64::max), 99.0);
    }
}
