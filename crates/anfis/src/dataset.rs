//! Input/target pairs for training and checking.

use crate::error::{AnfisError, Result};

/// A set of samples: `len()` rows of `n_inputs` inputs (row-major, flat) and one target each.
///
/// All values are finite; the constructors check it, so training and metrics never meet
/// NaN in the data.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    n_inputs: usize,
    inputs: Vec<f64>,
    targets: Vec<f64>,
}

impl Dataset {
    /// Builds a dataset from a flat row-major input buffer (`inputs[p * n_inputs + j]` is
    /// input `j` of sample `p`) and one target per row.
    ///
    /// # Errors
    /// [`AnfisError::NoInputs`], [`AnfisError::EmptyDataset`], [`AnfisError::DatasetShape`]
    /// or [`AnfisError::NonFiniteData`].
    pub fn new(n_inputs: usize, inputs: Vec<f64>, targets: Vec<f64>) -> Result<Self> {
        if n_inputs == 0 {
            return Err(AnfisError::NoInputs);
        }
        if targets.is_empty() {
            return Err(AnfisError::EmptyDataset);
        }
        if Some(inputs.len()) != n_inputs.checked_mul(targets.len()) {
            return Err(AnfisError::DatasetShape {
                n_inputs,
                inputs_len: inputs.len(),
                targets_len: targets.len(),
            });
        }
        for (row, (x, &y)) in inputs.chunks_exact(n_inputs).zip(&targets).enumerate() {
            for (column, &v) in x.iter().chain(std::iter::once(&y)).enumerate() {
                if !v.is_finite() {
                    return Err(AnfisError::NonFiniteData {
                        row,
                        column,
                        value: v,
                    });
                }
            }
        }
        Ok(Self {
            n_inputs,
            inputs,
            targets,
        })
    }

    /// Builds a dataset from rows whose last element is the target
    /// (`[x_1, …, x_n, y]`, the layout of MATLAB's `anfis` training matrix).
    ///
    /// # Errors
    /// As [`Dataset::new`]; rows shorter than 2 give [`AnfisError::NoInputs`], rows of
    /// unequal length [`AnfisError::DatasetShape`].
    pub fn from_rows<R: AsRef<[f64]>>(rows: &[R]) -> Result<Self> {
        let first = rows.first().ok_or(AnfisError::EmptyDataset)?.as_ref();
        let n_inputs = first.len().checked_sub(1).ok_or(AnfisError::NoInputs)?;
        let mut inputs = Vec::with_capacity(rows.len() * n_inputs);
        let mut targets = Vec::with_capacity(rows.len());
        for row in rows {
            let row = row.as_ref();
            if row.len() != n_inputs + 1 {
                return Err(AnfisError::DatasetShape {
                    n_inputs,
                    inputs_len: inputs.len() + row.len().saturating_sub(1),
                    targets_len: targets.len() + 1,
                });
            }
            inputs.extend_from_slice(&row[..n_inputs]);
            targets.push(row[n_inputs]);
        }
        Self::new(n_inputs, inputs, targets)
    }

    /// Parses comma-separated text whose last column is the target. Blank lines are
    /// skipped; a first line that does not parse as numbers is taken as a header.
    ///
    /// # Errors
    /// [`AnfisError::Csv`] with the one-based line number for a bad number or a row of the
    /// wrong width, otherwise as [`Dataset::new`].
    pub fn from_csv(text: &str) -> Result<Self> {
        let mut width: Option<usize> = None;
        let mut inputs = Vec::new();
        let mut targets = Vec::new();
        let mut row = Vec::new();
        let mut first_content_line = true;
        for (k, line) in text.lines().enumerate() {
            let line_no = k + 1;
            let line = line.trim();
            if line.is_empty() {
                continue;
            }
            let may_be_header = std::mem::replace(&mut first_content_line, false);
            row.clear();
            let mut bad_field = None;
            for field in line.split(',') {
                match field.trim().parse::<f64>() {
                    Ok(v) => row.push(v),
                    Err(_) => {
                        bad_field = Some(field.trim().to_owned());
                        break;
                    }
                }
            }
            if let Some(field) = bad_field {
                if may_be_header {
                    continue; // header line
                }
                return Err(AnfisError::Csv {
                    line: line_no,
                    reason: format!("`{field}` is not a number"),
                });
            }
            let w = *width.get_or_insert(row.len());
            if row.len() != w {
                return Err(AnfisError::Csv {
                    line: line_no,
                    reason: format!("{} fields, expected {w}", row.len()),
                });
            }
            if w < 2 {
                return Err(AnfisError::Csv {
                    line: line_no,
                    reason: "need at least one input column and the target column".to_owned(),
                });
            }
            inputs.extend_from_slice(&row[..w - 1]);
            targets.push(row[w - 1]);
        }
        let n_inputs = width.map_or(0, |w| w - 1);
        if n_inputs == 0 {
            return Err(AnfisError::EmptyDataset);
        }
        Self::new(n_inputs, inputs, targets)
    }

    /// Inputs per sample.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.targets.len()
    }

    /// Always `false`: a dataset holds at least one sample.
    pub fn is_empty(&self) -> bool {
        self.targets.is_empty()
    }

    /// The inputs of sample `p`, or `None` if `p >= len()`.
    pub fn input(&self, p: usize) -> Option<&[f64]> {
        let start = p.checked_mul(self.n_inputs)?;
        self.inputs.get(start..start + self.n_inputs)
    }

    /// The target of sample `p`, or `None` if `p >= len()`.
    pub fn target(&self, p: usize) -> Option<f64> {
        self.targets.get(p).copied()
    }

    /// Flat row-major inputs.
    pub fn inputs(&self) -> &[f64] {
        &self.inputs
    }

    /// Targets, one per sample.
    pub fn targets(&self) -> &[f64] {
        &self.targets
    }

    /// Iterator over `(inputs, target)` pairs.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = (&[f64], f64)> + '_ {
        self.inputs
            .chunks_exact(self.n_inputs)
            .zip(self.targets.iter().copied())
    }

    /// `(min, max)` of every input column.
    pub fn input_ranges(&self) -> Vec<(f64, f64)> {
        let mut ranges = vec![(f64::INFINITY, f64::NEG_INFINITY); self.n_inputs];
        for x in self.inputs.chunks_exact(self.n_inputs) {
            for (r, &v) in ranges.iter_mut().zip(x) {
                r.0 = r.0.min(v);
                r.1 = r.1.max(v);
            }
        }
        ranges
    }

    /// Population standard deviation of the targets (used for NDEI = RMSE / σ).
    pub fn target_std(&self) -> f64 {
        let n = self.targets.len() as f64;
        let mean = self.targets.iter().sum::<f64>() / n;
        let var = self.targets.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / n;
        var.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_with_header_and_blank_lines() {
        let d = Dataset::from_csv("a,b,y\n1,2,3\n\n4,5,6\n").unwrap();
        assert_eq!(d.n_inputs(), 2);
        assert_eq!(d.len(), 2);
        assert_eq!(d.input(1).unwrap(), &[4.0, 5.0]);
        assert_eq!(d.target(1), Some(6.0));
        assert_eq!(d.input_ranges(), vec![(1.0, 4.0), (2.0, 5.0)]);
    }

    #[test]
    fn csv_errors_name_the_line() {
        let e = Dataset::from_csv("1,2,3\n4,x,6\n").unwrap_err();
        assert!(matches!(e, AnfisError::Csv { line: 2, .. }), "{e}");
        let e = Dataset::from_csv("1,2,3\n4,5\n").unwrap_err();
        assert!(matches!(e, AnfisError::Csv { line: 2, .. }), "{e}");
        assert!(e.to_string().contains("2 fields, expected 3"), "{e}");
    }

    #[test]
    fn shape_and_finiteness_are_checked() {
        assert!(matches!(
            Dataset::new(2, vec![1.0; 5], vec![0.0; 3]),
            Err(AnfisError::DatasetShape { .. })
        ));
        let e = Dataset::new(2, vec![1.0, 2.0, 3.0, f64::NAN], vec![0.0, 1.0]).unwrap_err();
        assert!(matches!(
            e,
            AnfisError::NonFiniteData {
                row: 1,
                column: 1,
                ..
            }
        ));
        let e = Dataset::new(1, vec![1.0], vec![f64::INFINITY]).unwrap_err();
        assert!(matches!(
            e,
            AnfisError::NonFiniteData {
                row: 0,
                column: 1,
                ..
            }
        ));
        assert!(matches!(
            Dataset::new(0, vec![], vec![1.0]),
            Err(AnfisError::NoInputs)
        ));
        assert!(matches!(
            Dataset::new(1, vec![], vec![]),
            Err(AnfisError::EmptyDataset)
        ));
    }

    #[test]
    fn rows_layout_matches_flat_layout() {
        let a = Dataset::from_rows(&[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]).unwrap();
        let b = Dataset::new(2, vec![1.0, 2.0, 4.0, 5.0], vec![3.0, 6.0]).unwrap();
        assert_eq!(a, b);
        assert!((a.target_std() - 1.5).abs() < 1e-15);
    }
}
