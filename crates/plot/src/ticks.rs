//! Axis ticks: "nice" linear steps (1, 2, 5 x 10^k) and decade ticks for log axes.

/// One tick of an axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    /// Position in data units.
    pub value: f64,
    /// Label, or `None` for a minor (unlabelled) tick.
    pub label: Option<String>,
}

/// The nice step (1, 2 or 5 x 10^k) closest to giving about `target` intervals over `span`.
///
/// Returns 1 for a non-positive or non-finite span.
pub fn nice_step(span: f64, target: usize) -> f64 {
    if !(span.is_finite() && span > 0.0) {
        return 1.0;
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let frac = raw / mag;
    let nice = if frac < 1.5 {
        1.0
    } else if frac < 3.0 {
        2.0
    } else if frac < 7.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

/// Nice ticks covering [min, max] with about `target` intervals: multiples of
/// [`nice_step`] inside the range (a tiny tolerance keeps the end points).
pub fn nice_ticks(min: f64, max: f64, target: usize) -> Vec<Tick> {
    let (lo, hi) = if min <= max { (min, max) } else { (max, min) };
    step_ticks(lo, hi, nice_step(hi - lo, target))
}

/// Ticks at the multiples of `step` inside [min, max], labelled with the decimals the step
/// needs.
pub fn step_ticks(min: f64, max: f64, step: f64) -> Vec<Tick> {
    let (lo, hi) = if min <= max { (min, max) } else { (max, min) };
    if !(lo.is_finite() && hi.is_finite() && step.is_finite() && step > 0.0)
        || (hi - lo) / step > 1e4
    {
        return Vec::new();
    }
    let eps = step * 1e-9;
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let decimals = decimals_for(step);
    (first..=last)
        .map(|i| {
            let mut v = i as f64 * step;
            if v.abs() < eps {
                v = 0.0;
            }
            Tick {
                value: v,
                label: Some(format_tick(v, step, decimals)),
            }
        })
        .collect()
}

/// Ticks of a log axis on [min, max] (both > 0): a labelled tick at every decade; minor
/// ticks at 2..9 x 10^k; when the range spans fewer than two decades the 2 and 5 minor
/// ticks are labelled too. With more than about 12 decades every other (or every n-th)
/// decade is labelled.
pub fn log_ticks(min: f64, max: f64) -> Vec<Tick> {
    let (lo, hi) = if min <= max { (min, max) } else { (max, min) };
    if !(lo > 0.0 && hi.is_finite()) {
        return Vec::new();
    }
    let k0 = (lo.log10() - 1e-9).floor() as i32;
    let k1 = (hi.log10() + 1e-9).ceil() as i32;
    let decades = (hi / lo).log10();
    let label_minor = decades < 2.0;
    let every = (((k1 - k0) as f64) / 12.0).ceil().max(1.0) as i32;
    let mut out = Vec::new();
    for k in k0..=k1 {
        let base = 10f64.powi(k);
        for m in 1..10 {
            let v = base * m as f64;
            if v < lo * (1.0 - 1e-9) || v > hi * (1.0 + 1e-9) {
                continue;
            }
            let label = if m == 1 {
                (k.rem_euclid(every) == 0).then(|| format_decade(k))
            } else if label_minor && (m == 2 || m == 5) {
                Some(format_plain(v))
            } else {
                None
            };
            out.push(Tick { value: v, label });
        }
    }
    out
}

/// Decimal places needed to print multiples of `step`.
fn decimals_for(step: f64) -> usize {
    if step >= 1.0 {
        0
    } else {
        (-step.log10().floor()) as usize
    }
}

/// Label of a linear tick: fixed notation for ordinary magnitudes, exponent notation for
/// very large or very small steps.
fn format_tick(v: f64, step: f64, decimals: usize) -> String {
    if v == 0.0 {
        return "0".to_owned();
    }
    if !(1e-4..1e5).contains(&step) {
        let s = format!("{v:e}");
        return shorten_exp(&s);
    }
    format!("{v:.decimals$}")
}

/// A decade label such as `1e-3`, `0.1`, `1`, `10`, `1e4`.
fn format_decade(k: i32) -> String {
    match k {
        -2..=3 => format_plain(10f64.powi(k)),
        _ => format!("1e{k}"),
    }
}

/// Short plain label of a log tick value.
fn format_plain(v: f64) -> String {
    if (1e-3..1e5).contains(&v) {
        let s = format!("{v:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_owned()
    } else {
        shorten_exp(&format!("{v:e}"))
    }
}

/// Rounds the mantissa of Rust's `{:e}` output to 6 significant digits.
fn shorten_exp(s: &str) -> String {
    match s.split_once('e') {
        Some((m, e)) => {
            let m: f64 = m.parse().unwrap_or(0.0);
            let m = format!("{m:.6}");
            let m = m.trim_end_matches('0').trim_end_matches('.');
            format!("{m}e{e}")
        }
        None => s.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_nice(step: f64) -> bool {
        let mag = 10f64.powf(step.log10().floor());
        let f = step / mag;
        [1.0, 2.0, 5.0, 10.0].iter().any(|n| (f - n).abs() < 1e-9)
    }

    #[test]
    fn steps_are_one_two_five() {
        for &(span, target) in &[
            (1.0, 5),
            (7.3, 6),
            (0.0042, 4),
            (123456.0, 8),
            (3.0e-7, 5),
            (99.0, 10),
        ] {
            let s = nice_step(span, target);
            assert!(is_nice(s), "span {span}: step {s}");
            let n = span / s;
            assert!(
                n > target as f64 / 3.0 && n < target as f64 * 3.0,
                "span {span}: {n} intervals"
            );
        }
        assert_eq!(nice_step(10.0, 5), 2.0);
        assert_eq!(nice_step(1.0, 4), 0.2);
        assert_eq!(nice_step(0.0, 5), 1.0);
    }

    #[test]
    fn linear_ticks_cover_range_with_clean_labels() {
        let t = nice_ticks(-0.3, 2.1, 5);
        let v: Vec<f64> = t.iter().map(|t| t.value).collect();
        assert_eq!(v, vec![0.0, 0.5, 1.0, 1.5, 2.0]);
        let labels: Vec<&str> = t.iter().map(|t| t.label.as_deref().unwrap_or("")).collect();
        assert_eq!(labels, vec!["0", "0.5", "1.0", "1.5", "2.0"]);
        let t = nice_ticks(-1500.0, 1500.0, 6);
        assert_eq!(t.first().map(|t| t.value), Some(-1500.0));
        assert!(t
            .iter()
            .any(|t| t.value == 0.0 && t.label.as_deref() == Some("0")));
        let t = nice_ticks(0.0, 3e-6, 3);
        assert!(t.iter().all(|t| t
            .label
            .as_deref()
            .is_some_and(|l| l == "0" || l.contains('e'))));
    }

    #[test]
    fn log_ticks_handle_decades() {
        let t = log_ticks(0.1, 100.0);
        let majors: Vec<f64> = t
            .iter()
            .filter(|t| t.label.is_some() && (t.value.log10().fract()).abs() < 1e-9)
            .map(|t| t.value)
            .collect();
        assert_eq!(majors.len(), 4);
        for (m, want) in majors.iter().zip([0.1, 1.0, 10.0, 100.0]) {
            assert!((m / want - 1.0).abs() < 1e-12);
        }
        // 3 decades: 9 ticks per decade plus the final decade tick, minors unlabelled.
        assert_eq!(t.len(), 28);
        assert!(t.iter().filter(|t| t.label.is_none()).count() == 24);
        let labels: Vec<String> = t.iter().filter_map(|t| t.label.clone()).collect();
        assert_eq!(labels, vec!["0.1", "1", "10", "100"]);
        // Less than two decades: 2 and 5 are labelled.
        let t = log_ticks(1.0, 20.0);
        let labels: Vec<String> = t.iter().filter_map(|t| t.label.clone()).collect();
        assert_eq!(labels, vec!["1", "2", "5", "10", "20"]);
        // Wide ranges label every n-th decade and use exponent notation.
        let t = log_ticks(1e-12, 1e12);
        let labelled: Vec<String> = t.iter().filter_map(|t| t.label.clone()).collect();
        assert!(labelled.len() <= 13 && labelled.contains(&"1e-12".to_owned()));
        assert!(log_ticks(-1.0, 10.0).is_empty());
    }
}
