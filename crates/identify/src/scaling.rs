//! Training in normalised units: every input and the target mapped min-max onto [0, 1]
//! (docs/anfis.md §2.3: it helps the conditioning of the LSE, whose S_0 = 10⁶ I ridge would
//! otherwise weigh coefficients of very different magnitudes — metres against kilonewtons —
//! unequally), then the trained model rewritten exactly in physical units, so that the
//! saved file and every evaluation need no scaling.
//!
//! With u_j = (v_j − lo_j)/s_j and y = y_lo + y_s o_u, a bell (a, b, c) on u_j is the bell
//! (s_j a, b, lo_j + s_j c) on v_j, and a consequent [p, r] on u becomes
//! [y_s p_j / s_j, y_lo + y_s (r − Σ_j p_j lo_j / s_j)] on v (the normalised firing strengths
//! sum to 1, so the offset y_lo passes through).

use super::IdentifyError;
use railcosim_anfis::{Anfis, Dataset, GBell, InputRange};

/// u = (v − lo) / span.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    /// Value mapped to 0.
    pub lo: f64,
    /// Value range mapped to 1.
    pub span: f64,
}

impl Affine {
    /// The map of `values` onto [0, 1].
    pub fn fit(values: impl Iterator<Item = f64>) -> Result<Self, IdentifyError> {
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
        if !(hi > lo && lo.is_finite() && hi.is_finite()) {
            return Err(IdentifyError::Config(format!(
                "a data column is constant or empty ([{lo}, {hi}])"
            )));
        }
        Ok(Self { lo, span: hi - lo })
    }
    /// Normalised value.
    #[inline]
    pub fn to_unit(&self, v: f64) -> f64 {
        (v - self.lo) / self.span
    }
}

/// Rows `[x_1, …, x_n, y]` in physical units, normalised, with the maps used.
pub fn normalise(rows: &[Vec<f64>]) -> Result<(Dataset, Vec<Affine>, Affine), IdentifyError> {
    let width = rows.first().map_or(0, Vec::len);
    if width < 2 {
        return Err(IdentifyError::Config(
            "training rows need at least one input and a target".into(),
        ));
    }
    let maps: Vec<Affine> = (0..width)
        .map(|j| Affine::fit(rows.iter().map(|r| r[j])))
        .collect::<Result<_, _>>()?;
    let unit: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| r.iter().zip(&maps).map(|(v, m)| m.to_unit(*v)).collect())
        .collect();
    let data = Dataset::from_rows(&unit)?;
    let (inputs, out) = maps.split_at(width - 1);
    Ok((data, inputs.to_vec(), out[0]))
}

/// The normalised `model` rewritten in physical units (see the module docs); input ranges
/// set to the physical data ranges.
pub fn to_physical(
    model: &Anfis,
    inputs: &[Affine],
    output: Affine,
) -> Result<Anfis, IdentifyError> {
    let n = model.n_inputs();
    if inputs.len() != n {
        return Err(IdentifyError::Config(format!(
            "{} input maps for a {n}-input model",
            inputs.len()
        )));
    }
    let mut mfs = Vec::with_capacity(n);
    for (j, m) in inputs.iter().enumerate() {
        let unit = model.memberships(j).unwrap_or(&[]);
        mfs.push(
            unit.iter()
                .map(|g| GBell::new(m.span * g.a, g.b, m.lo + m.span * g.c))
                .collect(),
        );
    }
    let mut cons = Vec::with_capacity(model.n_rules());
    for i in 0..model.n_rules() {
        let row = model.consequent(i).unwrap_or(&[]);
        let mut out = Vec::with_capacity(n + 1);
        let mut r = row[n];
        for (j, m) in inputs.iter().enumerate() {
            out.push(output.span * row[j] / m.span);
            r -= row[j] * m.lo / m.span;
        }
        out.push(output.lo + output.span * r);
        cons.push(out);
    }
    let mut phys = Anfis::from_parts(mfs, cons)?;
    let ranges: Vec<InputRange> = inputs
        .iter()
        .map(|m| InputRange {
            min: m.lo,
            max: m.lo + m.span,
        })
        .collect();
    phys.set_input_ranges(&ranges)?;
    Ok(phys)
}

#[cfg(test)]
mod tests {
    use super::*;
    use railcosim_anfis::TrainOptions;

    #[test]
    fn physical_model_evaluates_like_the_normalised_one() {
        // y = 3000 x1 − 0.2 x2² on very different input scales.
        let rows: Vec<Vec<f64>> = (0..200)
            .map(|k| {
                let x1 = 0.04 * ((k as f64) * 0.37).sin();
                let x2 = 8000.0 * ((k as f64) * 0.11).cos();
                vec![x1, x2, 3000.0 * x1 - 0.2e-6 * x2 * x2]
            })
            .collect();
        let (data, inputs, out) = normalise(&rows).unwrap();
        let mut m = Anfis::new_genparam(&[2, 2], &data).unwrap();
        m.train(
            &data,
            None,
            &TrainOptions {
                epochs: 5,
                ..Default::default()
            },
            None,
        )
        .unwrap();
        let p = to_physical(&m, &inputs, out).unwrap();
        let (mut s1, mut s2) = (m.scratch(), p.scratch());
        for r in &rows {
            let u: Vec<f64> = r[..2]
                .iter()
                .zip(&inputs)
                .map(|(v, a)| a.to_unit(*v))
                .collect();
            let yu = out.lo + out.span * m.eval(&u, &mut s1);
            let yp = p.eval(&r[..2], &mut s2);
            assert!((yu - yp).abs() < 1e-9 * (1.0 + yu.abs()), "{yu} vs {yp}");
        }
        assert_eq!(p.input_ranges()[1].max, inputs[1].lo + inputs[1].span);
        assert!(Affine::fit([1.0, 1.0].into_iter()).is_err());
    }
}
